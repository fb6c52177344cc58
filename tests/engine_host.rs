//! The multi-view engine host (`tests/engine-host/`): a crate outside illum's workspace with its
//! own Vulkan 1.3 instance, device, allocator and window, which draws two illum scenes and a
//! second view of one of them, each in its own viewport, in one dynamic-rendering scope per frame,
//! over six frames with two in flight, a resize and a light added. It is copied to a folder
//! outside this repository (so none of illum's `.cargo/config.toml` applies), built there with
//! its own target dir and a clean environment, and run for each of its checks:
//! - `views`: draws recorded inline;
//! - `secondary`: each view in its own secondary command buffer
//!   (`VkCommandBufferInheritanceRenderingInfo` from `RenderingDesc::inheritance`);
//! - `attachments`: three colour attachments, illum writing the middle one;
//! - `errors`: bad viewports, scissors, matrices and attachment lists are errors naming them.
//!
//! Each passes only with 0 validation messages (synchronisation validation on), every view of
//! every frame within 1 LSB of illum's headless render of the same scene with the same matrices
//! away from edges, 0 pipelines built after the warm-up, and (attachments) the engine's other
//! attachments exactly at their clear values.

use std::path::Path;
use std::process::Command;

#[test]
fn the_engine_host_draws_many_views_in_one_scope_with_no_hitch_and_no_message() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let outside = tempfile::tempdir().expect("a temporary folder");
    assert!(
        !outside.path().starts_with(root),
        "built outside the repository"
    );
    let crate_dir = outside.path().join("illum-engine-host");
    std::fs::create_dir_all(crate_dir.join("src")).expect("create the crate");
    let manifest = std::fs::read_to_string(root.join("tests/engine-host/Cargo.toml"))
        .expect("tests/engine-host/Cargo.toml");
    assert!(manifest.contains(r#"path = "../..""#), "{manifest}");
    let illum_path = format!("path = {:?}", root.display().to_string());
    std::fs::write(
        crate_dir.join("Cargo.toml"),
        manifest.replace(r#"path = "../..""#, &illum_path),
    )
    .expect("write Cargo.toml");
    for file in ["main.rs", "engine.rs"] {
        std::fs::copy(
            root.join("tests/engine-host/src").join(file),
            crate_dir.join("src").join(file),
        )
        .expect("copy the host's sources");
    }
    std::fs::copy(root.join("Cargo.lock"), crate_dir.join("Cargo.lock")).expect("copy the lock");

    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut command = Command::new(cargo);
    // Only what any user's shell would have: no CARGO_* of this test run, no illum variables.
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
        .args(["run", "--quiet", "--target-dir"])
        // Shared with tests/dependent_crate.rs: illum is built once for both.
        .arg(root.join("target/dependent"))
        .args(["--", "views", "secondary", "attachments", "errors"])
        .env("ILLUM_PIPELINE_CACHE", "off")
        .output()
        .expect("cargo runs");
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    println!("{stdout}");
    assert!(
        output.status.success(),
        "the engine host failed ({}):\n{stderr}\n{stdout}",
        output.status
    );
    for check in ["views", "secondary", "attachments", "errors"] {
        assert!(
            stdout.contains(&format!("ok: {check}: ")),
            "{check}: {stdout}"
        );
    }
}
