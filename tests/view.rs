//! `illum view` in a real window: an Xvfb server of its own, the viewer binary on lavapipe under the
//! validation layer, and the presented image (copied from the swapchain before its present, written
//! by `--screenshot`) held to the headless render of the same scene at the window's size: within
//! 1 LSB away from geometric and cone edges (the edge mask of the f64 reference). Three sessions: a
//! resize (swapchain recreation), a reload (a bad edit, then an sRGB one), and mouse input through
//! `xdotool` (orbit and zoom, compared at the eye the viewer reports).

#![cfg(feature = "viewer")]

mod common;
#[path = "common/gltf_fixtures.rs"]
mod gltf_fixtures;
#[path = "common/gltf_writer.rs"]
mod gltf_writer;

#[path = "common/xvfb.rs"]
mod xvfb;

use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use illum::output::quantize_image;
use illum::reference::render_reference_as;
use illum::scene::{ModelOptions, OutputFormat, Scene, SceneLoader};
use xvfb::Xvfb;

/// Generous: debug builds on a loaded two-core CI machine.
const TIMEOUT: Duration = Duration::from_secs(180);

/// A running viewer with its output lines on channels.
struct Viewer {
    child: Child,
    stdout: mpsc::Receiver<String>,
    stderr: mpsc::Receiver<String>,
    seen_out: Vec<String>,
    seen_err: Vec<String>,
}

fn forward(stream: impl Read + Send + 'static) -> mpsc::Receiver<String> {
    let (send, receive) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stream).lines() {
            let Ok(line) = line else { break };
            if send.send(line).is_err() {
                break;
            }
        }
    });
    receive
}

impl Viewer {
    fn start(xvfb: &Xvfb, args: &[&std::ffi::OsStr]) -> Viewer {
        let mut child = Command::new(env!("CARGO_BIN_EXE_illum"))
            .arg("view")
            .args(args)
            .arg("--validate")
            .env("DISPLAY", &xvfb.display)
            // One physical pixel per logical pixel whatever the X resources say.
            .env("WINIT_X11_SCALE_FACTOR", "1")
            .env_remove("WAYLAND_DISPLAY")
            .env_remove("ILLUM_DEVICE")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the illum binary runs");
        let stdout = forward(child.stdout.take().expect("piped stdout"));
        let stderr = forward(child.stderr.take().expect("piped stderr"));
        Viewer {
            child,
            stdout,
            stderr,
            seen_out: Vec::new(),
            seen_err: Vec::new(),
        }
    }

    fn drain(&mut self) {
        self.seen_out.extend(self.stdout.try_iter());
        self.seen_err.extend(self.stderr.try_iter());
    }

    fn transcript(&self) -> String {
        format!(
            "stdout:\n{}\nstderr:\n{}",
            self.seen_out.join("\n"),
            self.seen_err.join("\n")
        )
    }

    /// Waits until a line of stdout (or stderr) contains `text`.
    fn wait_for(&mut self, text: &str, on_stderr: bool) {
        let deadline = Instant::now() + TIMEOUT;
        loop {
            self.drain();
            let seen = if on_stderr {
                &self.seen_err
            } else {
                &self.seen_out
            };
            if seen.iter().any(|l| l.contains(text)) {
                return;
            }
            if let Ok(Some(status)) = self.child.try_wait() {
                std::thread::sleep(Duration::from_millis(200));
                self.drain();
                panic!(
                    "the viewer exited ({status}) before printing {text:?}\n{}",
                    self.transcript()
                );
            }
            assert!(
                Instant::now() < deadline,
                "no {text:?} within {TIMEOUT:?}\n{}",
                self.transcript()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Waits for the exit (killing the viewer after the timeout); returns the status.
    /// Waits for the viewer and asserts it exited successfully.
    fn finish_successfully(&mut self) {
        let status = self.finish();
        assert!(
            status.success(),
            "the viewer failed ({status})\n{}",
            self.transcript()
        );
    }

    /// [`Viewer::finish_successfully`], and the validation layer reported nothing; the transcript.
    fn finish_without_validation_messages(&mut self) -> String {
        self.finish_successfully();
        let messages = self.transcript();
        assert!(
            !messages.contains("validation layer reported"),
            "validation messages:\n{messages}"
        );
        messages
    }

    fn finish(&mut self) -> ExitStatus {
        let deadline = Instant::now() + TIMEOUT;
        let status = loop {
            if let Some(status) = self.child.try_wait().expect("wait for the viewer") {
                break status;
            }
            if Instant::now() > deadline {
                let _ = self.child.kill();
                let _ = self.child.wait();
                self.drain();
                panic!("the viewer ran past {TIMEOUT:?}\n{}", self.transcript());
            }
            std::thread::sleep(Duration::from_millis(50));
        };
        // The reader threads end with the pipes.
        self.seen_out.extend(self.stdout.iter());
        self.seen_err.extend(self.stderr.iter());
        status
    }
}

impl Drop for Viewer {
    fn drop(&mut self) {
        // A failed assertion must not leave the viewer running.
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name)
}

fn artifact_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target")
        .join("test-artifacts")
}

/// Replaces `path`'s contents the way editors save: a new file renamed over it, so the viewer never
/// reads a half-written scene.
fn save(path: &Path, text: &str) {
    let temp = path.with_extension("saving");
    std::fs::write(&temp, text).expect("write the scene");
    std::fs::rename(&temp, path).expect("rename the scene into place");
}

/// Holds the window's image to the headless render of `scene` at the window's size: every pixel
/// away from edges within 1 LSB, and at least a quarter of the image compared surface. Returns the
/// largest difference and the number of pixels compared.
fn assert_matches_headless(name: &str, window_png: &Path, scene: &Scene) -> (u8, usize) {
    let window = image::open(window_png)
        .unwrap_or_else(|e| panic!("{}: {e}", window_png.display()))
        .to_rgba8();
    let (width, height) = window.dimensions();
    assert_eq!(
        (width, height),
        (scene.image.width, scene.image.height),
        "{name}: the screenshot has the window's size"
    );
    let format = scene.image.format.unwrap_or(OutputFormat::Rgba8);
    let headless = quantize_image(&common::render_validated(scene, format).rgba, format);
    let reference = render_reference_as(scene, format);
    let mask = reference.edge_mask();

    let mut max_lsb = 0u8;
    let (mut compared, mut surface, mut differing) = (0usize, 0usize, 0usize);
    for (((w, h), &edge), truth) in window
        .as_raw()
        .chunks_exact(4)
        .zip(headless.chunks_exact(4))
        .zip(&mask)
        .zip(&reference.pixels)
    {
        if edge {
            continue;
        }
        compared += 1;
        surface += usize::from(truth.surface.is_some());
        let lsb = w
            .iter()
            .zip(h)
            .map(|(a, b)| a.abs_diff(*b))
            .max()
            .unwrap_or(0);
        differing += usize::from(lsb > 0);
        max_lsb = max_lsb.max(lsb);
    }
    println!(
        "{name}: {width}x{height}, {compared} pixels compared ({surface} surface), \
         max {max_lsb} LSB, {differing} differ"
    );
    if max_lsb > 1 {
        let dir = artifact_dir();
        let _ = std::fs::create_dir_all(&dir);
        let _ = std::fs::copy(window_png, dir.join(format!("{name}-window.png")));
        let _ = illum::output::write_rgba8(
            &dir.join(format!("{name}-headless.png")),
            &headless,
            width,
            height,
        );
    }
    assert!(
        max_lsb <= 1,
        "{name}: the window differs from the headless render by {max_lsb} LSB away from edges \
         (images in {})",
        artifact_dir().display()
    );
    assert!(
        surface * 4 >= mask.len(),
        "{name}: only {surface} of {} pixels are compared surface",
        mask.len()
    );
    (max_lsb, compared)
}

/// The number before `label` in the viewer's summary line ("... 1 swapchain recreations ...").
fn summary_count(viewer: &Viewer, label: &str) -> u64 {
    let line = viewer
        .seen_err
        .iter()
        .find(|l| l.starts_with("illum view:") && l.contains(label))
        .unwrap_or_else(|| panic!("no summary line\n{}", viewer.transcript()));
    let before = &line[..line.find(label).expect("label in line")];
    before
        .split_whitespace()
        .last()
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no count before {label:?} in {line:?}"))
}

#[test]
fn presents_the_headless_image_and_survives_a_resize() {
    let xvfb = Xvfb::start();
    let dir = tempfile::tempdir().expect("temp dir");
    let shot = dir.path().join("window.png");
    let scene_path = example("showcase.toml");
    // Another aspect ratio after the resize, so the camera's projection changes too.
    let mut viewer = Viewer::start(
        &xvfb,
        &[
            scene_path.as_os_str(),
            "--size".as_ref(),
            "400x250".as_ref(),
            "--frames".as_ref(),
            "6".as_ref(),
            "--resize".as_ref(),
            "360x270".as_ref(),
            "--screenshot".as_ref(),
            shot.as_os_str(),
        ],
    );
    let messages = viewer.finish_without_validation_messages();
    assert!(
        summary_count(&viewer, "swapchain recreations") >= 1,
        "the resize recreated the swapchain\n{messages}"
    );
    assert!(
        summary_count(&viewer, "frames presented") >= 6,
        "{messages}"
    );
    // The resize made a target at the new size; the scene was uploaded once.
    assert!(summary_count(&viewer, "targets") >= 2, "{messages}");
    assert_eq!(summary_count(&viewer, "scene uploads"), 1, "{messages}");

    let mut scene = Scene::load(&scene_path).expect("showcase loads");
    scene.image.width = 360;
    scene.image.height = 270;
    assert_matches_headless("view-showcase-resized", &shot, &scene);
}

/// A scene with 16 point lights, single-sampled: drawn culled (depth pre-pass, culling pass, lit
/// pass over the tile lists), and the window shows that frame like the headless render.
#[test]
fn presents_a_culled_scene() {
    let xvfb = Xvfb::start();
    let dir = tempfile::tempdir().expect("temp dir");
    let shot = dir.path().join("window.png");
    let scene_path = dir.path().join("lights.toml");
    let mut toml = String::from(
        "[image]\nwidth = 320\nheight = 200\n[camera]\neye = [0, 4, 5]\ntarget = [0, 0, 0]\n\
         [materials.m]\ndiffuse = [0.7, 0.6, 0.5]\nspecular = [0.3, 0.3, 0.3]\nshininess = 20\n\
         [[objects]]\nmesh = \"plane\"\nmaterial = \"m\"\nscale = 6\n\
         [[objects]]\nmesh = \"sphere\"\nmaterial = \"m\"\ntranslate = [0, 0.8, 0]\n",
    );
    for i in 0..16 {
        let (x, z) = (f64::from(i % 4) * 2.0 - 3.0, f64::from(i / 4) * 2.0 - 3.0);
        toml.push_str(&format!(
            "[[lights]]\ntype = \"point\"\nposition = [{x}, 0.6, {z}]\ncolor = [0.4, 0.35, 0.3]\n\
             attenuation = [1, 0, 8]\n"
        ));
    }
    save(&scene_path, &toml);
    let scene = Scene::load(&scene_path).expect("the scene loads");
    assert!(scene.image.samples == 1 && scene.lights.len() >= scene.culling.min_lights);
    let mut viewer = Viewer::start(
        &xvfb,
        &[
            scene_path.as_os_str(),
            "--size".as_ref(),
            "320x200".as_ref(),
            "--frames".as_ref(),
            "3".as_ref(),
            "--screenshot".as_ref(),
            shot.as_os_str(),
        ],
    );
    viewer.finish_without_validation_messages();
    assert_matches_headless("view-culled", &shot, &scene);
}

/// Model files in place of a scene: a GLB with its own camera and lights (a smooth-cone spot, a
/// ranged point light), and an OBJ framed by the auto camera at the window's size; each window
/// shows what the headless render of the same model at that size does.
#[test]
fn presents_model_files() {
    let xvfb = Xvfb::start();
    let dir = tempfile::tempdir().expect("temp dir");
    let glb = gltf_fixtures::Form::Glb.write(&gltf_fixtures::showcase(), dir.path(), "showcase");
    // A sphere, which the auto camera's bounding sphere frames closely.
    let ball = gltf_writer::sphere(1.0, 32, 16);
    let mut text: String = ball
        .positions
        .iter()
        .map(|p| format!("v {} {} {}\n", p[0], p[1], p[2]))
        .collect();
    for t in ball.indices.chunks_exact(3) {
        text += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    let obj = dir.path().join("ball.obj");
    std::fs::write(&obj, text).expect("write the OBJ");
    for (name, model) in [("view-glb", &glb), ("view-obj", &obj)] {
        let shot = dir.path().join(format!("{name}.png"));
        let mut viewer = Viewer::start(
            &xvfb,
            &[
                model.as_os_str(),
                "--size".as_ref(),
                "320x200".as_ref(),
                "--frames".as_ref(),
                "3".as_ref(),
                "--screenshot".as_ref(),
                shot.as_os_str(),
            ],
        );
        viewer.finish_without_validation_messages();
        let options = ModelOptions {
            size: Some((320, 200)),
            ..ModelOptions::default()
        };
        let scene = SceneLoader::new()
            .load_model(model, &options)
            .expect("the model loads");
        assert_matches_headless(name, &shot, &scene);
    }
}

/// Runs `xdotool` on `xvfb`'s display (synthetic input through the XTEST extension).
fn xdotool(xvfb: &Xvfb, args: &[&str]) {
    let status = Command::new("xdotool")
        .args(args)
        .env("DISPLAY", &xvfb.display)
        .status()
        .expect("xdotool runs (Debian: xdotool; scripts/setup.sh installs it)");
    assert!(status.success(), "xdotool {args:?}: {status}");
}

#[test]
fn orbits_and_zooms_with_the_mouse() {
    let xvfb = Xvfb::start();
    let dir = tempfile::tempdir().expect("temp dir");
    let shot = dir.path().join("window.png");
    let scene_path = example("showcase.toml");
    let mut viewer = Viewer::start(
        &xvfb,
        &[
            scene_path.as_os_str(),
            "--size".as_ref(),
            "320x200".as_ref(),
            "--screenshot".as_ref(),
            shot.as_os_str(),
        ],
    );
    viewer.wait_for("illum view: showing", false);
    // No window manager: give the window the keyboard focus by hand.
    xdotool(
        &xvfb,
        &[
            "search",
            "--sync",
            "--name",
            "^illum: ",
            "windowfocus",
            "--sync",
        ],
    );
    // Two wheel notches toward the scene, then a drag to the right and down.
    let mut input = vec!["mousemove", "160", "100", "click", "4", "click", "4"];
    input.extend(["mousedown", "1"]);
    for (x, y) in [("180", "104"), ("200", "108"), ("220", "112")] {
        input.extend(["mousemove", x, y]);
    }
    input.extend(["mouseup", "1"]);
    xdotool(&xvfb, &input);
    viewer.wait_for("camera moved", false);
    xdotool(&xvfb, &["key", "q"]);
    viewer.finish_successfully();
    // Orbit and zoom moved the live scene's camera: one upload, one target.
    assert_eq!(
        summary_count(&viewer, "scene uploads"),
        1,
        "{}",
        viewer.transcript()
    );
    assert_eq!(
        summary_count(&viewer, "targets"),
        1,
        "{}",
        viewer.transcript()
    );

    // The last frame's camera, as the viewer printed it (shortest round-trip decimals).
    let line = viewer
        .seen_out
        .iter()
        .find(|l| l.contains("last view: eye = ["))
        .unwrap_or_else(|| panic!("no last view\n{}", viewer.transcript()));
    let inside = &line[line.find('[').expect("[") + 1..line.find(']').expect("]")];
    let eye: Vec<f64> = inside
        .split(',')
        .map(|c| c.trim().parse().expect("a number"))
        .collect();
    let mut scene = Scene::load(&scene_path).expect("showcase loads");
    let eye = glam::DVec3::new(eye[0], eye[1], eye[2]);
    assert!(
        (eye - scene.camera.eye).length() > 0.01,
        "the mouse moved the camera: {eye} vs the file's {}",
        scene.camera.eye
    );
    // Orbit and zoom keep the target and `up`; only the eye moved.
    scene.camera.eye = eye;
    scene.image.width = 320;
    scene.image.height = 200;
    assert_matches_headless("view-orbited", &shot, &scene);
}

#[test]
fn reloads_the_scene_when_its_file_changes() {
    let xvfb = Xvfb::start();
    let dir = tempfile::tempdir().expect("temp dir");
    let scene_path = dir.path().join("scene.toml");
    let shot = dir.path().join("window.png");
    let showcase = std::fs::read_to_string(example("showcase.toml")).expect("showcase");
    save(&scene_path, &showcase);
    let mut viewer = Viewer::start(
        &xvfb,
        &[
            scene_path.as_os_str(),
            "--size".as_ref(),
            "320x200".as_ref(),
            "--exit-after-reloads".as_ref(),
            "1".as_ref(),
            "--screenshot".as_ref(),
            shot.as_os_str(),
        ],
    );
    viewer.wait_for("illum view: showing", false);

    // A bad edit: the viewer names the file and the key and keeps the last good scene.
    save(
        &scene_path,
        &showcase.replace("cutoff = 25", "cutoff = 120"),
    );
    viewer.wait_for("still showing the last scene that loaded", true);
    let error = viewer
        .seen_err
        .iter()
        .find(|l| l.starts_with("error:"))
        .cloned()
        .unwrap_or_default();
    assert!(
        error.contains("scene.toml: lights[2].cutoff: 120 is out of range"),
        "{error}"
    );

    // A good edit that changes the encoding (sRGB: the swapchain is recreated with an _SRGB
    // format), the background and a material.
    let edited = showcase
        .replace("samples = 4", "samples = 4\nformat = \"srgb8\"")
        .replace(
            "background = [0.02, 0.02, 0.03]",
            "background = [0.1, 0.12, 0.2]",
        )
        .replace("diffuse = [0.75, 0.12, 0.1]", "diffuse = [0.1, 0.3, 0.75]");
    assert_ne!(edited, showcase);
    save(&scene_path, &edited);
    viewer.finish_successfully();
    assert!(
        viewer.seen_out.iter().any(|l| l.contains("reloaded")),
        "{}",
        viewer.transcript()
    );
    assert_eq!(
        summary_count(&viewer, "reloads"),
        1,
        "{}",
        viewer.transcript()
    );
    // The first scene and the good edit; the bad edit uploaded nothing.
    assert_eq!(
        summary_count(&viewer, "scene uploads"),
        2,
        "{}",
        viewer.transcript()
    );

    let mut scene = Scene::load(&scene_path).expect("the edited scene loads");
    assert_eq!(scene.image.format, Some(OutputFormat::Srgb8));
    scene.image.width = 320;
    scene.image.height = 200;
    assert_matches_headless("view-reloaded-srgb", &shot, &scene);
}
