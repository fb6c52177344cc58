//! The command line as a user meets it: exit codes, one clear message naming the file and the key (or
//! line and limit), no output file on failure, and every bundled example rendering under validation.
//! What `illum render` writes is checked pixel by pixel: a PNG against the f64 reference (within 1 LSB
//! away from edges) and, exactly, against the library's render of the same scene; an EXR's float
//! values likewise; every bundled example against the library's render.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use illum::gpu::{Context, ContextOptions};
use illum::output::{format_for_path, quantize_image};
use illum::reference::{compare, render_reference_as};
use illum::render::{FrameOptions, RenderedImage, Renderer};
use illum::scene::{OutputFormat, Scene};

fn illum(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_illum"))
        .args(args)
        .env_remove("ILLUM_DEVICE")
        // Every GPU run is under the validation layer; any message makes illum fail.
        .env("ILLUM_VALIDATION", "1")
        .output()
        .expect("the illum binary runs")
}

fn render(scene: &Path, out: &Path) -> Output {
    illum(&[
        "render".as_ref(),
        scene.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
        "--validate".as_ref(),
    ])
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// Writes `text` as `name` in a fresh temp dir and renders it to `out_name` there; returns the
/// process output, the output path and the dir (kept alive by the caller).
fn render_text(name: &str, text: &str, out_name: &str) -> (Output, PathBuf, tempfile::TempDir) {
    let dir = tempfile::tempdir().expect("temp dir");
    let scene = dir.path().join(name);
    std::fs::write(&scene, text).expect("write scene");
    let out = dir.path().join(out_name);
    let output = render(&scene, &out);
    (output, out, dir)
}

/// Asserts failure with one message containing every `needle`, and no output file.
fn assert_refused(output: &Output, out: &Path, needles: &[&str]) {
    let message = stderr(output);
    assert!(
        !output.status.success(),
        "expected failure, got success; stderr: {message}"
    );
    assert_eq!(
        output.status.code(),
        Some(1),
        "exit code; stderr: {message}"
    );
    for needle in needles {
        assert!(
            message.contains(needle),
            "message lacks {needle:?}: {message}"
        );
    }
    assert!(!message.contains("panicked"), "panic: {message}");
    assert_eq!(
        message.lines().filter(|l| l.starts_with("error:")).count(),
        1,
        "one error line: {message}"
    );
    assert!(!out.exists(), "{} must not be created", out.display());
    let leftovers: Vec<_> = std::fs::read_dir(out.parent().expect("has a parent"))
        .expect("list dir")
        .filter_map(|e| e.ok())
        .filter(|e| {
            e.path()
                .extension()
                .is_some_and(|x| x != "toml" && x != "json" && x != "obj")
        })
        .collect();
    assert!(
        leftovers.is_empty(),
        "temporary files left behind: {leftovers:?}"
    );
}

const GOOD: &str = r#"
[image]
width = 48
height = 32
[[objects]]
mesh = "sphere"
[[lights]]
type = "directional"
"#;

/// What the library renders for `scene` written as `format`, as `illum render` does it: the colour
/// target the output format asks for, on a validated context (which must report nothing).
fn library_render(scene: &Scene, format: OutputFormat) -> RenderedImage {
    let context = Context::new(&ContextOptions {
        validation: true,
        device: None,
    })
    .expect("a Vulkan device with the validation layer");
    let messages = context.validation_messages();
    let image = Renderer::new(&context)
        .expect("renderer")
        .render_as(scene, format, &FrameOptions::for_one_scene(format))
        .expect("render");
    drop(context);
    assert!(
        messages.instance_destroyed(),
        "a GPU object outlived its context"
    );
    assert_eq!(messages.count(), 0, "validation: {:#?}", messages.texts());
    image
}

/// Holds `values` (linear RGBA, as decoded from the file: k / 255 for a PNG) to the f64 reference of
/// `scene` away from edges: at most 1 LSB in `format` (and for rgba32f at most 1.5e-5 relative),
/// nothing non-finite, and enough surface compared (a quarter of the image) that the sphere cannot
/// hide behind the edge mask.
fn assert_matches_reference(scene: &Scene, values: &[f32], format: OutputFormat) {
    let reference = render_reference_as(scene, format);
    let mask = reference.edge_mask();
    let stats = compare(values, &reference, format, &mask);
    let surface = reference
        .pixels
        .iter()
        .zip(&mask)
        .filter(|(p, &edge)| !edge && p.surface.is_some())
        .count();
    println!("{stats}; {surface} surface pixels compared");
    assert!(stats.max_lsb <= 1 && stats.non_finite == 0, "{stats}");
    if format == OutputFormat::Rgba32f {
        // The float values themselves, not only their 8-bit steps: within the relative bound
        // tests/hard_cases.rs holds the lit pass to (measured here: 2.0e-6).
        assert!(stats.max_relative <= 1.5e-5, "{stats}");
    }
    assert!(
        surface * 4 >= reference.pixels.len(),
        "only {surface} of {} pixels are compared surface",
        reference.pixels.len()
    );
}

/// A sphere that fills a good part of the image, for the pixel checks.
const CONTENT: &str = r#"
[image]
width = 96
height = 80
[camera]
eye = [0, 0, 3]
[[objects]]
mesh = "sphere"
[[lights]]
type = "directional"
direction = [-1, -1, -2]
"#;

#[test]
fn renders_a_png_with_exit_zero() {
    let (output, out, dir) = render_text("content.toml", CONTENT, "content.png");
    assert!(output.status.success(), "stderr: {}", stderr(&output));
    let image = image::open(&out).expect("a readable PNG").to_rgba8();
    assert_eq!(image.dimensions(), (96, 80));
    let scene = Scene::from_str(CONTENT, &dir.path().join("content.toml")).expect("valid");
    let values: Vec<f32> = image
        .as_raw()
        .iter()
        .map(|&b| f32::from(b) / 255.0)
        .collect();
    assert_matches_reference(&scene, &values, OutputFormat::Rgba8);
    // Byte for byte what the library renders (the background included).
    let rendered = library_render(&scene, OutputFormat::Rgba8);
    assert!(
        image.as_raw() == &quantize_image(&rendered.rgba, OutputFormat::Rgba8),
        "the PNG differs from the library's render"
    );
}

#[test]
fn renders_an_exr_when_asked() {
    let (output, out, dir) = render_text("content.toml", CONTENT, "content.exr");
    assert!(output.status.success(), "stderr: {}", stderr(&output));
    let image = image::open(&out).expect("a readable EXR").to_rgba32f();
    assert_eq!(image.dimensions(), (96, 80));
    let scene = Scene::from_str(CONTENT, &dir.path().join("content.toml")).expect("valid");
    assert_matches_reference(&scene, image.as_raw(), OutputFormat::Rgba32f);
    // The file keeps the float values exactly as rendered: bit for bit, alpha included.
    let rendered = library_render(&scene, OutputFormat::Rgba32f);
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert!(
        bits(image.as_raw()) == bits(&rendered.rgba),
        "the EXR's values differ from the library's render"
    );
    // Unclamped linear values: some channel is neither 0 nor a k / 255 step.
    assert!(
        image
            .as_raw()
            .iter()
            .any(|&v| v > 0.0 && ((v * 255.0).round() - v * 255.0).abs() > 1e-3),
        "the EXR holds only 8-bit steps"
    );
}

#[test]
fn every_bundled_example_renders_under_validation() {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let dir = tempfile::tempdir().expect("temp dir");
    // One library context renders every example again, for the pixels the files must hold.
    let context = Context::new(&ContextOptions {
        validation: true,
        device: None,
    })
    .expect("a Vulkan device with the validation layer");
    let messages = context.validation_messages();
    let mut renderer = Renderer::new(&context).expect("renderer");
    let mut rendered = 0;
    let mut entries: Vec<PathBuf> = std::fs::read_dir(&examples)
        .expect("examples/")
        .map(|entry| entry.expect("entry").path())
        .collect();
    entries.sort();
    for path in entries {
        let Some(ext) = path.extension().and_then(|e| e.to_str()) else {
            continue;
        };
        if ext != "toml" && ext != "json" {
            continue;
        }
        let text = std::fs::read_to_string(&path).expect("read example");
        let out_ext = if text.contains("rgba32f") {
            "exr"
        } else {
            "png"
        };
        let stem = path
            .file_stem()
            .expect("stem")
            .to_string_lossy()
            .into_owned();
        let out = dir.path().join(format!("{stem}.{out_ext}"));
        let output = render(&path, &out);
        assert!(
            output.status.success(),
            "{}: {}",
            path.display(),
            stderr(&output)
        );
        let scene = Scene::load(&path).expect("the example is valid");
        let format = format_for_path(&out, scene.image.format).expect("a format for the file");
        let expected = renderer
            .render_as(&scene, format, &FrameOptions::for_one_scene(format))
            .expect("render");
        let file = image::open(&out).unwrap_or_else(|e| panic!("{} decodes: {e}", out.display()));
        assert_eq!(
            (file.width(), file.height()),
            (expected.width, expected.height),
            "{}",
            out.display()
        );
        let same = match format {
            OutputFormat::Rgba32f => {
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                bits(file.to_rgba32f().as_raw()) == bits(&expected.rgba)
            }
            OutputFormat::Rgba8 | OutputFormat::Srgb8 => {
                file.to_rgba8().as_raw() == &quantize_image(&expected.rgba, format)
            }
        };
        assert!(
            same,
            "{} differs from the library's render of {}",
            out.display(),
            path.display()
        );
        rendered += 1;
    }
    assert!(rendered >= 8, "only {rendered} examples found");
    drop(renderer);
    drop(context);
    assert!(
        messages.instance_destroyed(),
        "a GPU object outlived its context"
    );
    assert_eq!(messages.count(), 0, "validation: {:#?}", messages.texts());
}

#[test]
fn unknown_key_names_file_key_and_line() {
    let text = "[image]\nwidth = 10\nheigth = 10\n[[objects]]\nmesh = \"sphere\"\n";
    let (output, out, _dir) = render_text("typo.toml", text, "typo.png");
    assert_refused(&output, &out, &["typo.toml", "heigth", "line 3"]);
}

#[test]
fn malformed_json_names_line_and_column() {
    let text = "{ \"image\": { \"width\": 10, }\n";
    let (output, out, _dir) = render_text("bad.json", text, "bad.png");
    assert_refused(&output, &out, &["bad.json", "line 1", "column"]);
}

#[test]
fn nan_parameter_is_refused() {
    let text = format!("{GOOD}\n[[lights]]\ntype = \"point\"\ncolor = [nan, 1, 1]\n");
    let (output, out, _dir) = render_text("nan.toml", &text, "nan.png");
    assert_refused(&output, &out, &["nan.toml", "lights[1].color"]);
}

#[test]
fn negative_parameter_is_refused() {
    let text = format!("{GOOD}\n[materials.m]\nshininess = -3\n");
    let (output, out, _dir) = render_text("neg.toml", &text, "neg.png");
    assert_refused(&output, &out, &["neg.toml", "materials.m.shininess", "-3"]);
}

#[test]
fn missing_mesh_names_the_obj_path() {
    let text = "[[objects]]\nmesh = \"meshes/nowhere.obj\"\n";
    let (output, out, _dir) = render_text("missing.toml", text, "missing.png");
    assert_refused(
        &output,
        &out,
        &["missing.toml", "objects[0].mesh", "nowhere.obj"],
    );
}

#[test]
fn oversized_image_is_refused_with_the_limit() {
    let text = "[image]\nwidth = 100000\nheight = 10\n[[objects]]\nmesh = \"sphere\"\n";
    let (output, out, _dir) = render_text("huge.toml", text, "huge.png");
    assert_refused(
        &output,
        &out,
        &["huge.toml", "image.width", "100000", "16384"],
    );
}

#[test]
fn unsupported_sample_count_names_the_device_limit() {
    // lavapipe offers 1 and 4 samples; 8 is valid in the schema but not on this device.
    let info = illum(&["info".as_ref()]);
    let info_text = String::from_utf8_lossy(&info.stdout).into_owned();
    let counts_line = info_text
        .lines()
        .find(|l| l.contains("MSAA sample counts"))
        .expect("info lists MSAA counts");
    let unsupported = [2, 8].into_iter().find(|n| {
        !counts_line
            .split([':', ','])
            .any(|c| c.trim() == n.to_string())
    });
    let Some(samples) = unsupported else {
        // A device with every count: the schema bound is then the only limit, checked elsewhere.
        assert!(counts_line.contains('2') && counts_line.contains('8'));
        return;
    };
    let text = format!(
        "[image]\nwidth = 16\nheight = 16\nsamples = {samples}\n[[objects]]\nmesh = \"sphere\"\n"
    );
    let (output, out, _dir) = render_text("msaa.toml", &text, "msaa.png");
    assert_refused(
        &output,
        &out,
        &[
            "msaa.toml",
            "image.samples",
            &samples.to_string(),
            "framebufferColorSampleCounts",
        ],
    );
}

#[test]
fn format_and_extension_must_agree() {
    let text = "[image]\nformat = \"rgba32f\"\n[[objects]]\nmesh = \"sphere\"\n";
    let (output, out, _dir) = render_text("fmt.toml", text, "fmt.png");
    assert_refused(&output, &out, &["fmt.png", "rgba32f"]);
}

#[test]
fn unwritable_output_leaves_nothing() {
    let dir = tempfile::tempdir().expect("temp dir");
    let scene = dir.path().join("good.toml");
    std::fs::write(&scene, GOOD).expect("write scene");
    let out = dir.path().join("no-such-dir").join("out.png");
    let output = render(&scene, &out);
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(1), "{message}");
    assert!(message.contains("no-such-dir"), "{message}");
    assert!(!out.exists());
}

#[test]
fn missing_scene_file_is_a_clear_error() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("out.png");
    let output = render(&dir.path().join("absent.toml"), &out);
    assert_refused(&output, &out, &["absent.toml"]);
}

#[test]
fn info_names_the_device_and_limits() {
    let output = illum(&["info".as_ref(), "--validate".as_ref()]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = String::from_utf8_lossy(&output.stdout);
    for needle in [
        "chosen:",
        "driver:",
        "maxImageDimension2D",
        "MSAA sample counts",
        "validation:           on",
    ] {
        assert!(text.contains(needle), "info lacks {needle}: {text}");
    }
}

#[test]
fn unknown_device_choice_is_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    let scene = dir.path().join("good.toml");
    std::fs::write(&scene, GOOD).expect("write scene");
    let out = dir.path().join("out.png");
    let output = illum(&[
        "render".as_ref(),
        scene.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
        "--device".as_ref(),
        "no-such-gpu".as_ref(),
    ]);
    assert_refused(&output, &out, &["no-such-gpu", "available"]);
}

#[test]
fn bench_prints_json_with_frames_median_fps_and_variants() {
    let dir = tempfile::tempdir().expect("temp dir");
    let scene = dir.path().join("bench.toml");
    std::fs::write(&scene, GOOD).expect("write scene");
    let output = illum(&[
        "bench".as_ref(),
        scene.as_os_str(),
        "--frames".as_ref(),
        "2".as_ref(),
        "--warmup".as_ref(),
        "1".as_ref(),
        "--json".as_ref(),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let json: serde_json::Value =
        serde_json::from_slice(&output.stdout).expect("bench --json prints JSON");
    assert_eq!(json["frames"], 2);
    assert!(
        json["median_ms"].as_f64().is_some_and(|ms| ms > 0.0),
        "{json}"
    );
    assert!(json["fps"].as_f64().is_some_and(|fps| fps > 0.0), "{json}");
    let variants = json["variants"].as_array().expect("variants array");
    assert!(variants.len() >= 6, "{json}");
    assert!(variants.iter().all(|v| v["error"]["max_lsb"].is_u64()));
}

#[test]
fn bench_prints_a_markdown_table() {
    let dir = tempfile::tempdir().expect("temp dir");
    let scene = dir.path().join("bench.toml");
    std::fs::write(&scene, GOOD).expect("write scene");
    let output = illum(&[
        "bench".as_ref(),
        scene.as_os_str(),
        "--frames".as_ref(),
        "2".as_ref(),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let table = String::from_utf8_lossy(&output.stdout);
    assert!(table.contains("| variant | median ms |"), "{table}");
    assert!(table.contains("| per vertex (Gouraud) |"), "{table}");
}

#[test]
fn bench_runs_only_the_chosen_variants_pipelined() {
    let dir = tempfile::tempdir().expect("temp dir");
    let scene = dir.path().join("bench.toml");
    std::fs::write(&scene, GOOD).expect("write scene");
    let output = illum(&[
        "bench".as_ref(),
        scene.as_os_str(),
        "--frames".as_ref(),
        "3".as_ref(),
        "--variant".as_ref(),
        "as-given".as_ref(),
        "--variant".as_ref(),
        "per vertex (Gouraud)".as_ref(),
        "--frames-in-flight".as_ref(),
        "2".as_ref(),
        "--json".as_ref(),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).expect("JSON");
    let names: Vec<&str> = json["variants"]
        .as_array()
        .expect("variants")
        .iter()
        .filter_map(|v| v["name"].as_str())
        .collect();
    assert_eq!(names, ["as given", "per vertex (Gouraud)"], "{json}");
    assert_eq!(json["frames_in_flight"], 2);
}

#[test]
fn bench_refuses_an_unknown_variant_and_readback_with_frames_in_flight() {
    let dir = tempfile::tempdir().expect("temp dir");
    let scene = dir.path().join("bench.toml");
    std::fs::write(&scene, GOOD).expect("write scene");
    let output = illum(&[
        "bench".as_ref(),
        scene.as_os_str(),
        "--variant".as_ref(),
        "warp-speed".as_ref(),
    ]);
    assert!(!output.status.success());
    let message = stderr(&output);
    assert!(
        message.contains("warp-speed") && message.contains("as-given"),
        "{message}"
    );
    let output = illum(&[
        "bench".as_ref(),
        scene.as_os_str(),
        "--readback".as_ref(),
        "--frames-in-flight".as_ref(),
        "2".as_ref(),
    ]);
    assert!(!output.status.success());
    assert!(
        stderr(&output).contains("--frames-in-flight"),
        "{}",
        stderr(&output)
    );
}

#[test]
fn a_reader_that_goes_away_stops_illum_without_a_panic() {
    use std::io::Read;
    use std::os::unix::process::ExitStatusExt;
    let dir = tempfile::tempdir().expect("temp dir");
    let scene = dir.path().join("bench.toml");
    std::fs::write(&scene, GOOD).expect("write scene");
    let mut child = Command::new(env!("CARGO_BIN_EXE_illum"))
        .args([
            "bench".as_ref(),
            scene.as_os_str(),
            "--frames".as_ref(),
            "2".as_ref(),
        ])
        .env("ILLUM_VALIDATION", "1")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("illum runs");
    // Close the read end before illum prints its table.
    drop(child.stdout.take());
    let mut errors = String::new();
    child
        .stderr
        .take()
        .expect("stderr")
        .read_to_string(&mut errors)
        .expect("read stderr");
    let status = child.wait().expect("illum exits");
    assert!(!errors.contains("panicked"), "{errors}");
    assert_eq!(
        status.signal(),
        Some(libc_sigpipe()),
        "{status:?}: {errors}"
    );
}

/// SIGPIPE's number on Linux (and every other Unix illum builds on).
fn libc_sigpipe() -> i32 {
    13
}
