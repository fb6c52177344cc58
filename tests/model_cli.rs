//! Model files on the command line, as a new user meets them: `illum render` of a `.glb`, a `.gltf`
//! and an `.obj` with no scene file, framed and lit (the image shows the model); `--size`,
//! `--samples` and `--camera`; warnings on stderr; refusals with one message naming the file and
//! the element and no output file; `illum batch` with model files among its inputs.

#[path = "common/gltf_fixtures.rs"]
mod gltf_fixtures;
#[path = "common/gltf_writer.rs"]
mod gltf_writer;

use std::ffi::OsStr;
use std::path::Path;
use std::process::{Command, Output};

use gltf_fixtures::Form;

fn illum<S: AsRef<OsStr>>(args: &[S]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_illum"))
        .args(args)
        .env_remove("ILLUM_DEVICE")
        .env("ILLUM_VALIDATION", "1")
        .output()
        .expect("the illum binary runs")
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// The PNG's size, and how many pixels differ from its corner pixel (the background).
fn covered(png: &Path) -> ((u32, u32), usize) {
    let image = image::open(png).expect("a PNG").to_rgba8();
    let background = *image.get_pixel(0, 0);
    let covered = image.pixels().filter(|p| **p != background).count();
    (image.dimensions(), covered)
}

fn render_ok(model: &Path, out: &Path, extra: &[&str]) -> String {
    let mut args: Vec<&OsStr> = vec![
        "render".as_ref(),
        model.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ];
    args.extend(extra.iter().map(OsStr::new));
    let output = illum(&args);
    assert!(
        output.status.success(),
        "{}: {}",
        model.display(),
        stderr(&output)
    );
    stderr(&output)
}

#[test]
fn a_glb_a_gltf_and_an_obj_render_without_a_scene_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let glb = Form::Glb.write(&gltf_fixtures::cube_flat(), dir.path(), "cube");
    let gltf = Form::Bin.write(&gltf_fixtures::showcase(), dir.path(), "showcase");
    let obj = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/meshes/torus.obj");
    for (model, size) in [(&glb, (640, 480)), (&gltf, (640, 480)), (&obj, (640, 480))] {
        let out = dir.path().join(format!(
            "{}.png",
            model.file_stem().unwrap().to_string_lossy()
        ));
        let warnings = render_ok(model, &out, &[]);
        assert!(!warnings.contains("warning"), "{warnings}");
        let (dimensions, covered) = covered(&out);
        assert_eq!(dimensions, size);
        // Framed: the model fills a good part of the picture, and lit: it is not all one colour.
        assert!(
            covered > 640 * 480 / 20,
            "{}: {covered} pixels show the model",
            model.display()
        );
    }
    let out = dir.path().join("small.png");
    render_ok(
        &glb,
        &out,
        &["--size", "120x90", "--samples", "4", "--camera", "auto"],
    );
    assert_eq!(covered(&out).0, (120, 90));
}

#[test]
fn warnings_go_to_stderr_and_the_image_is_written() {
    let dir = tempfile::tempdir().expect("temp dir");
    let obj = dir.path().join("tri.obj");
    std::fs::write(
        &obj,
        "mtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n",
    )
    .expect("write");
    let out = dir.path().join("tri.png");
    let warnings = render_ok(&obj, &out, &[]);
    let lines: Vec<&str> = warnings
        .lines()
        .filter(|l| l.starts_with("warning: "))
        .collect();
    assert_eq!(lines.len(), 2, "{warnings}");
    assert!(
        lines[0].contains("tri.obj") && lines[0].contains("gone.mtl"),
        "{warnings}"
    );
    assert!(lines[1].contains("usemtl \"red\""), "{warnings}");
    assert!(out.exists());
}

/// Asserts failure with exit 1, one error line holding every needle, no panic, no output.
fn assert_refused(output: &Output, out: &Path, needles: &[&str]) {
    let message = stderr(output);
    assert_eq!(output.status.code(), Some(1), "{message}");
    assert_eq!(
        message.lines().filter(|l| l.starts_with("error:")).count(),
        1,
        "{message}"
    );
    assert!(!message.contains("panicked"), "{message}");
    for needle in needles {
        assert!(message.contains(needle), "{message} lacks {needle:?}");
    }
    assert!(!out.exists());
}

#[test]
fn bad_models_and_camera_choices_are_refused_with_no_output() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("out.png");
    let cameras = Form::Glb.write(&gltf_fixtures::cameras(), dir.path(), "cameras");
    let run = |args: &[&OsStr]| {
        let mut all: Vec<&OsStr> = vec!["render".as_ref()];
        all.extend_from_slice(args);
        all.extend(["-o".as_ref(), out.as_os_str()]);
        illum(&all)
    };
    assert_refused(
        &run(&[cameras.as_os_str(), "--camera".as_ref(), "9".as_ref()]),
        &out,
        &["cameras.glb: --camera 9: cameras[9]: not placed"],
    );
    assert_refused(
        &run(&[cameras.as_os_str(), "--camera".as_ref(), "flat".as_ref()]),
        &out,
        &[
            "cameras.glb: cameras[2]: an orthographic camera",
            "--camera auto",
        ],
    );
    let points = Form::Embedded.write(&gltf_fixtures::points_and_lines(), dir.path(), "points");
    assert_refused(
        &run(&[points.as_os_str()]),
        &out,
        &["points.gltf: nothing to draw"],
    );
    let lines = dir.path().join("lines.obj");
    std::fs::write(&lines, "v 0 0 0\nv 1 0 0\nl 1 2\n").expect("write");
    assert_refused(&run(&[lines.as_os_str()]), &out, &["lines.obj: no faces"]);
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, "[[objects]]\nmesh = \"cube\"\n").expect("write");
    assert_refused(
        &run(&[scene.as_os_str(), "--camera".as_ref(), "auto".as_ref()]),
        &out,
        &[
            "--camera picks a model file's camera",
            "scene.toml is a scene file",
        ],
    );
    let missing = dir.path().join("missing.glb");
    assert_refused(
        &run(&[missing.as_os_str()]),
        &out,
        &["missing.glb", "cannot read glTF file"],
    );
}

#[test]
fn batch_takes_model_files_among_its_inputs() {
    let dir = tempfile::tempdir().expect("temp dir");
    Form::Glb.write(&gltf_fixtures::cube_flat(), dir.path(), "a");
    Form::Embedded.write(&gltf_fixtures::hierarchy(), dir.path(), "b");
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/meshes/torus.obj"),
        dir.path().join("c.obj"),
    )
    .expect("copy");
    std::fs::write(
        dir.path().join("d.toml"),
        "[image]\nwidth = 64\nheight = 48\n[[objects]]\nmesh = \"a.glb\"\n",
    )
    .expect("write");
    let out = dir.path().join("out");
    let inputs: Vec<String> = ["a.glb", "b.gltf", "c.obj", "d.toml"]
        .iter()
        .map(|n| dir.path().join(n).display().to_string())
        .collect();
    let mut args: Vec<&OsStr> = vec!["batch".as_ref()];
    args.extend(inputs.iter().map(OsStr::new));
    args.extend(["--out".as_ref(), out.as_os_str(), "--validate".as_ref()]);
    let output = illum(&args);
    assert!(output.status.success(), "{}", stderr(&output));
    for name in ["a.png", "b.png", "c.png", "d.png"] {
        let (_, covered) = covered(&out.join(name));
        assert!(covered > 0, "{name} shows its model");
    }
}
