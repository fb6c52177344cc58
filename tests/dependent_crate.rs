//! illum as a plain dependency: `tests/dependent/`, a crate that depends on illum by path with
//! default features off (the lean core) and on `shaderc`, is copied to a folder outside this
//! repository (so none of illum's `.cargo/config.toml` applies, as for any engine's crate), built
//! there with its own target dir and a clean environment, and run: it compiles a GLSL shader with
//! shaderc, renders a scene built in code on lavapipe under the validation layer and holds the
//! image to illum's f64 reference (`tests/dependent/src/main.rs`). Its binary is then linked again
//! with GNU ld in place of rust-lld (`-C linker-features=-lld`) and run again: GNU ld reads the
//! link line once, in order, so it fails where the glslang and SPIRV-Tools archives come before
//! shaderc-sys (crates/glslang-link). Nothing is copied into the dependent crate but its own two
//! files and illum's `Cargo.lock` (so it resolves the versions illum was tested with).

use std::path::Path;
use std::process::Command;

#[test]
fn a_crate_that_depends_on_illum_and_shaderc_builds_and_runs_with_no_config_of_its_own() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let outside = tempfile::tempdir().expect("a temporary folder");
    assert!(
        !outside.path().starts_with(root),
        "the dependent crate must be built outside the repository"
    );
    let crate_dir = outside.path().join("illum-dependent");
    std::fs::create_dir_all(crate_dir.join("src")).expect("create the crate");
    let manifest = std::fs::read_to_string(root.join("tests/dependent/Cargo.toml"))
        .expect("tests/dependent/Cargo.toml");
    let illum_path = format!("path = {:?}", root.display().to_string());
    assert!(manifest.contains(r#"path = "../..""#), "{manifest}");
    std::fs::write(
        crate_dir.join("Cargo.toml"),
        manifest.replace(r#"path = "../..""#, &illum_path),
    )
    .expect("write Cargo.toml");
    std::fs::copy(
        root.join("tests/dependent/src/main.rs"),
        crate_dir.join("src/main.rs"),
    )
    .expect("copy main.rs");
    std::fs::copy(root.join("Cargo.lock"), crate_dir.join("Cargo.lock")).expect("copy the lock");

    let target = root.join("target/dependent");
    let run = |args: &[&str]| {
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let mut command = Command::new(cargo);
        // Only what any user's shell would have: no CARGO_* of this test run (cargo's own
        // environment for build scripts and tests), no illum variables.
        for (key, _) in std::env::vars_os() {
            let key_text = key.to_string_lossy();
            if (key_text.starts_with("CARGO") && key_text != "CARGO_HOME")
                || key_text.starts_with("ILLUM_")
                || key_text.starts_with("RUSTC")
            {
                command.env_remove(&key);
            }
        }
        let output = command
            .current_dir(&crate_dir)
            .arg(args[0])
            .arg("--target-dir")
            .arg(&target)
            .args(&args[1..])
            .env("ILLUM_PIPELINE_CACHE", "off")
            .output()
            .expect("cargo runs");
        let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
        let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
        println!("cargo {}:\n{stdout}", args.join(" "));
        assert!(
            output.status.success(),
            "cargo {} failed ({}):\n{stderr}\n{stdout}",
            args.join(" "),
            output.status
        );
        stdout
    };
    let stdout = run(&["run", "--quiet"]);
    assert!(stdout.contains("ok: shaderc compiled"), "{stdout}");
    let binary = target.join("debug/illum-dependent");
    // rust-lld, the toolchain's default linker here, names itself in the binary's .comment
    // section; GNU ld writes nothing there. Which linked it tells the two runs apart.
    let linked_by_lld = || {
        let bytes = std::fs::read(&binary).expect("the binary");
        bytes.windows(11).any(|w| w == b"Linker: LLD")
    };
    let default_lld = linked_by_lld();

    // The same binary linked by GNU ld, which takes from an archive only what is undefined when
    // it reads it; then run as built.
    run(&[
        "rustc",
        "--quiet",
        "--bin",
        "illum-dependent",
        "--",
        "-C",
        "linker-features=-lld",
    ]);
    assert!(
        !linked_by_lld(),
        "{} was still linked by rust-lld (default linker was lld: {default_lld})",
        binary.display()
    );
    let output = Command::new(&binary)
        .env("ILLUM_PIPELINE_CACHE", "off")
        .output()
        .expect("the GNU-ld binary runs");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success() && stdout.contains("ok: shaderc compiled"),
        "{} ({}): {stdout}{}",
        binary.display(),
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
}
