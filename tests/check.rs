//! `illum check` on lavapipe under the validation layer: every bundled hard case passes; a shader
//! with the specular exponent off by one (the test-only `--plant-specular-exponent-error`, feature
//! `testing`) fails, with the failing scenes named; the user's scenes are checked the same way.
//! And the oracle for a user's own scene: `illum render --reference` and `--error-map`.

use std::path::Path;
use std::process::{Command, Output};

use illum::reference::render_reference_as;
use illum::scene::{OutputFormat, Scene};

fn illum(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_illum"))
        .args(args)
        .output()
        .expect("run illum")
}

fn stdout(output: &Output) -> String {
    String::from_utf8_lossy(&output.stdout).into_owned()
}

fn printed(output: &Output) -> String {
    format!(
        "{}{}",
        stdout(output),
        String::from_utf8_lossy(&output.stderr)
    )
}

/// The table row of `name`: its cells.
fn row<'a>(table: &'a str, name: &str) -> Vec<&'a str> {
    let line = table
        .lines()
        .find(|l| l.starts_with(&format!("| {name} |")))
        .unwrap_or_else(|| panic!("no row for {name} in:\n{table}"));
    line.trim_matches('|').split('|').map(str::trim).collect()
}

fn example(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name)
        .display()
        .to_string()
}

#[test]
fn every_bundled_case_passes_on_lavapipe_under_validation() {
    let list = illum(&["check", "--list"]);
    let names: Vec<String> = stdout(&list).lines().map(str::to_string).collect();
    assert!(names.len() >= 14, "{names:?}");
    let out = illum(&["check", "--device", "llvmpipe"]);
    let text = printed(&out);
    println!("{text}");
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert!(
        text.contains("validation layer with synchronisation validation"),
        "{text}"
    );
    for name in &names {
        let cells = row(&text, name);
        // scene, format, size, compared, max LSB, over 1 LSB, NaN/Inf, validation, times, result
        assert_eq!(cells[10], "pass", "{name}: {cells:?}");
        assert_eq!(cells[5], "0", "{name}: {cells:?}");
        assert_eq!(cells[6], "0", "{name}: {cells:?}");
        assert_eq!(cells[7], "0", "{name}: {cells:?}");
        let max: f64 = cells[4].parse().expect("max LSB");
        assert!(max <= 1.0, "{name}: {cells:?}");
    }
    assert!(
        text.contains(&format!("{0} of {0} case(s) passed", names.len())),
        "{text}"
    );
}

#[test]
fn a_planted_specular_exponent_error_fails_naming_the_scenes() {
    let artifacts = tempfile::tempdir().expect("a temporary folder");
    let dir = artifacts.path().to_str().expect("UTF-8");
    let out = illum(&["check", "--plant-specular-exponent-error", "--out", dir]);
    let text = printed(&out);
    println!("{text}");
    assert_eq!(out.status.code(), Some(1), "{text}");
    // The 0^0 case: shininess 0 became 1, so n.h = 0 gives no specular instead of k_s c.
    let line = "FAIL shininess-zero-n-dot-h-zero: 1089 of 1089 compared pixels";
    assert!(text.contains(line), "{text}");
    assert_eq!(row(&text, "shininess-zero-n-dot-h-zero")[10], "FAIL");
    assert_eq!(row(&text, "highlights")[10], "FAIL");
    // Cases without a specular term cannot see it, and the per-vertex stage has no plant.
    assert_eq!(row(&text, "light-behind")[10], "pass");
    assert_eq!(row(&text, "per-vertex-clamp")[10], "pass");
    let report = std::fs::read_to_string(
        artifacts
            .path()
            .join("shininess-zero-n-dot-h-zero/report.json"),
    )
    .expect("the failing case's report");
    let json: serde_json::Value = serde_json::from_str(&report).expect("JSON");
    assert_eq!(json["passed"], false);
    assert_eq!(json["over_tolerance"], 1089);
    assert!(artifacts.path().join("highlights/mask.png").is_file());
    assert!(
        !artifacts.path().join("light-behind").exists(),
        "only failing cases"
    );
}

#[test]
fn the_users_scenes_are_checked_and_a_bad_one_cannot_run() {
    let out = illum(&["check", &example("spot.toml"), &example("showcase.toml")]);
    let text = printed(&out);
    println!("{text}");
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert_eq!(row(&text, &example("showcase.toml"))[10], "pass");
    let dir = tempfile::tempdir().expect("a temporary folder");
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[[lights]]\ntype = \"spot\"\ncutoff = 120\n").expect("write");
    let out = illum(&["check", bad.to_str().expect("UTF-8")]);
    assert_eq!(out.status.code(), Some(2), "{}", printed(&out));
    assert!(printed(&out).contains("bad.toml"), "{}", printed(&out));
}

#[test]
fn render_writes_the_f64_reference_and_the_error_map() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let at = |name: &str| dir.path().join(name).display().to_string();
    let scene_path = example("spot.toml");
    // The reference alone needs no GPU and no -o.
    let out = illum(&["render", &scene_path, "--reference", &at("ref.exr")]);
    assert_eq!(out.status.code(), Some(0), "{}", printed(&out));
    let scene = Scene::load(Path::new(&scene_path)).expect("examples/spot.toml");
    let expected = render_reference_as(&scene, OutputFormat::Rgba8).to_rgba32f();
    let written = image::open(at("ref.exr")).expect("ref.exr").into_rgba32f();
    assert_eq!(
        written.as_raw(),
        &expected,
        "the EXR holds the f64 reference rounded to f32"
    );

    let out = illum(&[
        "render",
        &scene_path,
        "-o",
        &at("out.png"),
        "--error-map",
        &at("err.png"),
        "--validate",
    ]);
    let text = printed(&out);
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert!(text.contains("against the f64 reference: Rgba8:"), "{text}");
    assert!(
        text.contains("max 0 LSB") || text.contains("max 1 LSB"),
        "{text}"
    );
    // The heat map: black (0 LSB), green (1) or blue (edge) everywhere; no red.
    let map = image::open(at("err.png")).expect("err.png").into_rgba8();
    let (w, h) = (scene.image.width, scene.image.height);
    assert_eq!(map.dimensions(), (w, h));
    assert!(map.pixels().all(|p| p.0[0] == 0), "a pixel over 1 LSB");
    assert!(map.pixels().filter(|p| p.0 == [0, 0, 0, 255]).count() * 2 > (w * h) as usize);

    // A PNG render against the EXR oracle: within 1 LSB away from the steps of the reference but
    // for a few pixels at low-contrast edges (the step mask sees no geometry, unlike `check`'s).
    let out = illum(&[
        "compare",
        &at("out.png"),
        &at("ref.exr"),
        "--edge-mask",
        "--max-failing",
        "0.1%",
        "--out",
        &at("cmp"),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", printed(&out));
    let json = std::fs::read_to_string(at("cmp/report.json")).expect("report.json");
    let json: serde_json::Value = serde_json::from_str(&json).expect("JSON");
    assert!(
        json["flip"]["mean"].as_f64().is_some_and(|m| m < 0.01),
        "{json}"
    );

    // --error-map needs a render.
    let out = illum(&[
        "render",
        &scene_path,
        "--reference",
        &at("r.exr"),
        "--error-map",
        &at("e.png"),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", printed(&out));
}
