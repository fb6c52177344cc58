//! Untrusted input at the device and on the command line (issue 19, docs/untrusted-input.md):
//! an image too large for the device is refused before anything is allocated, naming the scene,
//! the key and the amount; scenes as bright as f32 allows render with every value finite; and
//! `illum render` / `illum batch` refuse special files, escapes from `--confine` and budgets with
//! exit status 1, one message and no output file, in bounded time. Every GPU run is validated.

mod common;

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::with_validated_context;
use illum::render::Renderer;
use illum::scene::{OutputFormat, Scene};
use illum::Error;

#[test]
fn an_image_too_large_for_the_device_is_refused_before_allocating() {
    // 16384 x 16384 rgba32f at 4 samples: a 17 GB colour attachment, over lavapipe's 4 GiB
    // maxResourceSize for one image (and over most GPUs' heaps too).
    let text = "[image]\nwidth = 16384\nheight = 16384\nsamples = 4\nformat = \"rgba32f\"\n\
                [[objects]]\nmesh = \"sphere\"\n[[lights]]\ntype = \"directional\"\n";
    let scene = Scene::from_str(text, Path::new("huge.toml")).expect("valid scene");
    let error = with_validated_context(|context| {
        let mut renderer = Renderer::new(context).expect("renderer");
        let start = Instant::now();
        let error = renderer
            .prepare(&scene, OutputFormat::Rgba32f)
            .expect_err("refused");
        // Refused by arithmetic, not by an allocation that fails after minutes of paging.
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "{:?}",
            start.elapsed()
        );
        error
    });
    assert!(matches!(error, Error::DeviceLimit { .. }), "{error:?}");
    let message = error.to_string();
    for needle in [
        "huge.toml: image: 16384x16384 at 4 sample(s)",
        "bytes",
        "image.samples",
    ] {
        assert!(message.contains(needle), "{message} lacks {needle}");
    }
    assert!(message.len() < 400, "{message}");
}

/// Renders `text` as rgba32f under validation and returns the count of non-finite values and the
/// largest value.
fn render_extremes(text: &str) -> (usize, f32) {
    let scene = Scene::from_str(text, Path::new("bright.toml")).expect("valid scene");
    let image = with_validated_context(|context| {
        let mut renderer = Renderer::new(context).expect("renderer");
        renderer
            .render(&scene, OutputFormat::Rgba32f)
            .expect("render")
    });
    let bad = image.rgba.iter().filter(|v| !v.is_finite()).count();
    let largest = image.rgba.iter().copied().fold(0.0f32, f32::max);
    (bad, largest)
}

#[test]
fn scenes_as_bright_as_f32_allows_render_finite() {
    let sphere = "[image]\nwidth = 48\nheight = 32\n[camera]\neye = [0, 0, 4]\n\
                  [[objects]]\nmesh = \"sphere\"\n";
    for (what, lights, at_least) in [
        // A directional light of 1e38: k_d = 0.8 gives up to 8e37 a pixel.
        (
            "directional 1e38",
            "[[lights]]\ntype = \"directional\"\ndirection = [0, 0, -1]\ncolor = [1e38, 1e38, 1e38]\n",
            1e37,
        ),
        // A point light whose 1/k_c is 1e30, colour 1e7: up to 8e36.
        (
            "point light with k_c = 1e-30",
            "[[lights]]\ntype = \"point\"\nposition = [0, 0, 1.5]\ncolor = [1e7, 1e7, 1e7]\n\
             attenuation = [1e-30, 0, 0]\n",
            1e20,
        ),
        // Two lights, each bright, together still within f32.
        (
            "two lights of 1.5e38",
            "[[lights]]\ntype = \"directional\"\ndirection = [0, 0, -1]\ncolor = [1.5e38, 0, 0]\n\
             [[lights]]\ntype = \"directional\"\ndirection = [0, -1, -1]\ncolor = [1.5e38, 0, 0]\n",
            1e37,
        ),
    ] {
        let (bad, largest) = render_extremes(&format!("{sphere}{lights}"));
        assert_eq!(bad, 0, "{what}: {bad} non-finite values");
        assert!(largest >= at_least, "{what}: largest value {largest}");
    }
}

fn illum(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_illum"))
        .args(args)
        .current_dir(dir)
        .env_remove("ILLUM_DEVICE")
        .env("ILLUM_VALIDATION", "1")
        .stdin(Stdio::null())
        .output()
        .expect("the illum binary runs")
}

/// Runs `illum args` in `dir`, ending it (by its id) if it runs past `limit`: a hang fails the
/// test instead of stalling the suite.
fn illum_within(dir: &Path, args: &[&str], limit: Duration) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_illum"))
        .args(args)
        .current_dir(dir)
        .env_remove("ILLUM_DEVICE")
        .env("ILLUM_VALIDATION", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the illum binary runs");
    let start = Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("illum {args:?} still ran after {limit:?}: it hangs");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().expect("output")
}

fn refused(output: &Output, needles: &[&str]) {
    let message = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{message}");
    for needle in needles {
        assert!(message.contains(needle), "{message} lacks {needle:?}");
    }
    assert!(!message.contains("panicked"), "{message}");
}

fn mkfifo(path: &Path) {
    let c = std::ffi::CString::new(path.to_str().expect("UTF-8")).expect("path");
    // SAFETY: `c` is a NUL-terminated path that outlives the call.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0, "mkfifo");
}

const LIGHT: &str = "[[lights]]\ntype = \"directional\"\ndirection = [-1, -1, -1]\n";

#[test]
fn special_files_are_refused_at_once_by_render_and_batch() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    mkfifo(&d.join("pipe.obj"));
    mkfifo(&d.join("pipe.toml"));
    std::fs::write(
        d.join("s.toml"),
        format!("[[objects]]\nmesh = \"pipe.obj\"\n{LIGHT}"),
    )
    .expect("scene");
    let limit = Duration::from_secs(30);
    let output = illum_within(d, &["render", "s.toml", "-o", "out.png"], limit);
    refused(
        &output,
        &[
            "s.toml: objects[0].mesh",
            "pipe.obj",
            "is a FIFO (named pipe)",
        ],
    );
    let output = illum_within(d, &["render", "pipe.toml", "-o", "out.png"], limit);
    refused(
        &output,
        &["pipe.toml: is a FIFO (named pipe), not a regular file"],
    );
    let output = illum_within(d, &["batch", "pipe.toml", "s.toml", "--out", "out"], limit);
    refused(&output, &["pipe.toml: is a FIFO (named pipe)"]);
    assert!(!d.join("out.png").exists() && !d.join("out").exists());
}

#[test]
fn confine_refuses_escapes_and_allows_the_folder() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    std::fs::create_dir(d.join("up")).expect("folder");
    let triangle = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    std::fs::write(d.join("outside.obj"), triangle).expect("obj");
    std::fs::write(d.join("up/inside.obj"), triangle).expect("obj");
    std::os::unix::fs::symlink("../outside.obj", d.join("up/link.obj")).expect("link");
    for (mesh, allowed) in [
        ("inside.obj", true),
        ("../outside.obj", false),
        ("link.obj", false),
    ] {
        let scene = format!(
            "[image]\nwidth = 32\nheight = 32\n[camera]\neye = [0.3, 0.3, 3]\n\
             [[objects]]\nmesh = \"{mesh}\"\n{LIGHT}"
        );
        std::fs::write(d.join("up/s.toml"), scene).expect("scene");
        let output = illum(
            d,
            &["render", "up/s.toml", "-o", "out.png", "--confine", "up"],
        );
        if allowed {
            assert!(
                output.status.success(),
                "{}",
                String::from_utf8_lossy(&output.stderr)
            );
            assert!(d.join("out.png").exists());
            std::fs::remove_file(d.join("out.png")).expect("remove");
        } else {
            refused(
                &output,
                &[
                    "objects[0].mesh",
                    "outside the confinement folder",
                    "--confine",
                ],
            );
            assert!(!d.join("out.png").exists(), "{mesh}: an output was written");
        }
    }
    // The scene file itself must lie inside too.
    std::fs::write(
        d.join("s.toml"),
        format!("[[objects]]\nmesh = \"sphere\"\n{LIGHT}"),
    )
    .expect("scene");
    let output = illum(d, &["render", "s.toml", "-o", "out.png", "--confine", "up"]);
    refused(
        &output,
        &["s.toml: resolves to", "outside the confinement folder"],
    );
    let output = illum(d, &["batch", "s.toml", "--out", "out", "--confine", "up"]);
    refused(
        &output,
        &["s.toml: resolves to", "outside the confinement folder"],
    );
}

#[test]
fn budgets_refuse_by_name_and_options_raise_them() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let scene = format!(
        "[image]\nwidth = 32\nheight = 32\n[[objects]]\nmesh = \"cube\"\n\
         [[objects]]\nmesh = \"cube\"\ntranslate = [2, 0, 0]\n{LIGHT}"
    );
    std::fs::write(d.join("s.toml"), scene).expect("scene");
    // Two cubes are 24 triangles.
    let output = illum(
        d,
        &["render", "s.toml", "-o", "out.png", "--max-triangles", "23"],
    );
    refused(
        &output,
        &[
            "s.toml: objects: 24 triangles drawn per frame",
            "budget of 23",
            "--max-triangles",
        ],
    );
    assert!(!d.join("out.png").exists());
    let output = illum(
        d,
        &["render", "s.toml", "-o", "out.png", "--max-triangles", "24"],
    );
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let output = illum(
        d,
        &[
            "render",
            "s.toml",
            "-o",
            "out2.png",
            "--max-file-bytes",
            "10",
        ],
    );
    refused(
        &output,
        &[
            "s.toml",
            "bytes to read exceed the budget of 10",
            "--max-file-bytes",
        ],
    );
    // Frames: this process's share of the batch.
    std::fs::write(d.join("w.toml"), "[sweep]\nbase = \"s.toml\"\nframes = 5\n").expect("sweep");
    let output = illum(
        d,
        &["batch", "w.toml", "--out", "frames", "--max-frames", "4"],
    );
    refused(
        &output,
        &[
            "w.toml: brings the batch to 5 frames",
            "budget of 4",
            "--max-frames",
        ],
    );
    assert!(!d.join("frames").exists());
    let output = illum(
        d,
        &[
            "batch",
            "w.toml",
            "--out",
            "frames",
            "--max-frames",
            "3",
            "--shard",
            "0/2",
        ],
    );
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let written = std::fs::read_dir(d.join("frames")).expect("frames").count();
    assert_eq!(written, 3, "shard 0 of 2 renders frames 0, 2 and 4");
}
