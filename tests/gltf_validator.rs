//! The glTF files the project writes are valid glTF 2.0 by the Khronos glTF-Validator (npm
//! `gltf-validator`, run with node through scripts/gltf-validate.cjs; scripts/setup.sh installs it
//! into target/tools/gltf-validator). Every fixture of tests/common/gltf_fixtures.rs is checked in
//! each form it is written in (`data:` URI, external `.bin`, `.glb`), every textured fixture of
//! tests/common/texture_fixtures.rs with its images, the geometry extensions' files of
//! tests/common/extension_fixtures.rs, and so is the README's model,
//! examples/models/showcase.gltf, which must also be exactly what the fixture writes. A missing
//! validator fails the test; it never skips.

#[path = "common/extension_fixtures.rs"]
mod extension_fixtures;
#[path = "common/gltf_fixtures.rs"]
mod gltf_fixtures;
#[path = "common/gltf_writer.rs"]
mod gltf_writer;
#[path = "common/texture_fixtures.rs"]
mod texture_fixtures;

use std::path::{Path, PathBuf};
use std::process::Command;

use gltf_fixtures::Form;

/// One file's report from scripts/gltf-validate.cjs.
#[derive(Debug, serde::Deserialize)]
struct Report {
    file: String,
    errors: u64,
    warnings: u64,
    messages: Vec<String>,
}

fn validate(files: &[PathBuf]) -> Vec<Report> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let output = Command::new("node")
        .arg(root.join("scripts/gltf-validate.cjs"))
        .arg("--validator")
        .arg(root.join("target/tools/gltf-validator"))
        .args(files)
        .output()
        .unwrap_or_else(|e| panic!("node is required (Debian nodejs; run scripts/setup.sh): {e}"));
    assert!(
        output.status.success(),
        "the glTF-Validator did not run (run scripts/setup.sh): {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let reports: Vec<Report> = String::from_utf8_lossy(&output.stdout)
        .lines()
        .map(|line| serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {line}")))
        .collect();
    assert_eq!(reports.len(), files.len(), "one report per file");
    reports
}

fn showcase_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/models/showcase.gltf")
}

#[test]
fn every_file_the_tests_write_is_valid_gltf() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut files = Vec::new();
    for (name, gltf) in gltf_fixtures::all() {
        for form in [Form::Embedded, Form::Bin, Form::Glb] {
            let stem = format!("{name}_{form:?}");
            files.push(form.write(&gltf, dir.path(), &stem));
        }
    }
    // The texture oracle's files (tests/textures.rs), in the image storage each is tested with.
    for (name, fixture, images) in texture_fixtures::all() {
        files.push(fixture.write(dir.path(), name, images));
    }
    // The geometry extensions' files (tests/gltf_extensions.rs) and their plain twins.
    for (name, extended, plain) in extension_fixtures::all() {
        for form in [Form::Embedded, Form::Glb] {
            files.push(form.write(&extended, dir.path(), &format!("{name}_ext_{form:?}")));
            files.push(form.write(&plain, dir.path(), &format!("{name}_plain_{form:?}")));
        }
    }
    files.push(showcase_path());
    let reports = validate(&files);
    // The one warning a file may have on purpose: the fixture that tests MikkTSpace tangents has
    // a normal map and no TANGENT, which the validator notes as runtime-generated tangent space.
    let expected = |r: &Report| {
        r.file.ends_with("normal_map_mikktspace.gltf")
            && r.errors == 0
            && r.warnings == 1
            && r.messages[0].starts_with("MESH_PRIMITIVE_GENERATED_TANGENT_SPACE")
    };
    let bad: Vec<&Report> = reports
        .iter()
        .filter(|r| (r.errors > 0 || r.warnings > 0) && !expected(r))
        .collect();
    let flagged: Vec<String> = bad
        .iter()
        .map(|r| {
            format!(
                "{}: {} errors, {} warnings: {:?}",
                r.file, r.errors, r.warnings, r.messages
            )
        })
        .collect();
    assert!(
        flagged.is_empty(),
        "files the validator flags: {flagged:#?}"
    );
    // The validator does find errors: a file with an accessor past its buffer is flagged.
    let mut broken = gltf_fixtures::cube_flat();
    broken.doc["accessors"][0]["count"] = serde_json::json!(100000);
    let broken_path = Form::Glb.write(&broken, dir.path(), "broken_on_purpose");
    let report = &validate(&[broken_path])[0];
    assert!(report.errors > 0, "{report:?}");
    println!(
        "{} files valid; {}: {} errors",
        reports.len(),
        report.file,
        report.errors
    );
}

/// With ILLUM_BLESS=1 set, writes the model first (scripts/readme-gltf.sh does, then renders it).
#[test]
fn the_readme_model_is_what_the_fixture_writes() {
    let written = gltf_fixtures::showcase().embedded();
    if std::env::var_os("ILLUM_BLESS").is_some() {
        std::fs::create_dir_all(showcase_path().parent().expect("folder")).expect("mkdir");
        std::fs::write(showcase_path(), &written).expect("write the model");
    }
    let committed =
        std::fs::read_to_string(showcase_path()).expect("examples/models/showcase.gltf");
    assert!(
        committed == written,
        "examples/models/showcase.gltf differs from gltf_fixtures::showcase(): regenerate it and \
         the README image with scripts/readme-gltf.sh"
    );
}
