//! docs/ci.md's CI jobs and README's "In your CI" example, run on this machine so that neither can
//! drift from the tools: the GitHub Actions and GitLab CI jobs list the same commands; the packages
//! they install are installed here (scripts/setup.sh installs them); `illum check` and the jobs'
//! image-test script run as written, in a project of scenes with goldens made by the f64 oracle,
//! and fail when a golden is changed; the engine test's code is the one in tests/compare_engine.rs.
//!
//! Two commands are not run: `apt-get update` (network, and root) and `cargo install --path
//! vendor/illum` (a release build of minutes). In their place the packages are checked with
//! dpkg-query and the `illum` that cargo built for this test, from this source tree, is on PATH.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn read(path: &str) -> String {
    std::fs::read_to_string(root().join(path)).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The fenced block right after the line `marker` in `text`.
fn block_after<'a>(text: &'a str, marker: &str) -> &'a str {
    let start = text
        .find(marker)
        .unwrap_or_else(|| panic!("no {marker} marker"));
    let rest = &text[start..];
    let open = rest.find("```").expect("a fenced block after the marker");
    let body = &rest[open..];
    let body = &body[body.find('\n').expect("a fence line") + 1..];
    &body[..body.find("\n```").expect("a closing fence")]
}

/// The GitHub job's `run:` commands, `sudo ` dropped (GitLab's image runs as root).
fn github_commands(yaml: &str) -> Vec<String> {
    yaml.lines()
        .filter_map(|l| l.trim().strip_prefix("- run: "))
        .map(|c| c.trim_start_matches("sudo ").to_string())
        .collect()
}

/// The GitLab job's `script:` items.
fn gitlab_commands(yaml: &str) -> Vec<String> {
    let mut commands = Vec::new();
    let mut in_script = false;
    for line in yaml.lines() {
        if line.trim() == "script:" {
            in_script = true;
        } else if in_script {
            match line.trim().strip_prefix("- ") {
                Some(command) if line.starts_with("    ") => commands.push(command.to_string()),
                _ => in_script = false,
            }
        }
    }
    commands
}

/// PATH with the directory of the `illum` cargo built for this test first.
fn path_with_illum() -> String {
    let bin = Path::new(env!("CARGO_BIN_EXE_illum"))
        .parent()
        .expect("the binary's folder");
    format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    )
}

/// Runs `command` with bash in `dir`: (exit status, stdout and stderr).
fn sh(dir: &Path, command: &str) -> (Option<i32>, String) {
    let out = Command::new("bash")
        .args(["-c", command])
        .current_dir(dir)
        .env("PATH", path_with_illum())
        .output()
        .expect("run bash");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.code(), text)
}

/// A user's project: scenes/ (three bundled examples), golden/ made by the f64 oracle
/// (`illum render --reference`), and ci/image-tests.sh as docs/ci.md writes it.
fn project(script: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("a temporary folder");
    for sub in ["scenes", "golden", "ci"] {
        std::fs::create_dir(dir.path().join(sub)).expect("mkdir");
    }
    for name in ["spot", "phong", "showcase"] {
        let scene = dir.path().join(format!("scenes/{name}.toml"));
        std::fs::copy(root().join(format!("examples/{name}.toml")), &scene).expect("copy a scene");
        let golden = format!("golden/{name}.png");
        let (code, text) = sh(
            dir.path(),
            &format!("illum render scenes/{name}.toml --reference {golden}"),
        );
        assert_eq!(code, Some(0), "{text}");
    }
    std::fs::write(dir.path().join("ci/image-tests.sh"), script).expect("write the script");
    dir
}

fn json(path: PathBuf) -> serde_json::Value {
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).expect("JSON")
}

#[test]
fn the_ci_jobs_run_here_and_fail_on_a_changed_golden() {
    let doc = read("docs/ci.md");
    let github = github_commands(block_after(&doc, "<!-- ci-recipe: github -->"));
    let gitlab = gitlab_commands(block_after(&doc, "<!-- ci-recipe: gitlab -->"));
    assert_eq!(github, gitlab, "the two jobs run the same commands");
    assert_eq!(github.len(), 5, "{github:?}");
    let dir = project(block_after(&doc, "<!-- ci-recipe: script -->"));
    for command in &github {
        if command == "apt-get update" {
            continue;
        }
        if let Some(packages) = command.strip_prefix("apt-get install -y --no-install-recommends ")
        {
            for package in packages.split_whitespace() {
                let out = Command::new("dpkg-query")
                    .args(["-W", "-f=${Status}", package])
                    .output()
                    .expect("run dpkg-query");
                let status = String::from_utf8_lossy(&out.stdout);
                assert_eq!(
                    status, "install ok installed",
                    "{package} (scripts/setup.sh installs it)"
                );
            }
            continue;
        }
        if command == "cargo install --locked --path vendor/illum" {
            continue;
        }
        let (code, text) = sh(dir.path(), command);
        println!("$ {command}\n{text}");
        assert_eq!(code, Some(0), "{command}: {text}");
    }
    for name in ["spot", "phong", "showcase"] {
        let report = json(dir.path().join(format!("artifacts/{name}/report.json")));
        assert_eq!(report["passed"], true, "{name}: {report}");
        assert!(dir.path().join(format!("out/{name}.png")).is_file());
    }
    assert!(
        !dir.path().join("artifacts/check").exists(),
        "check wrote no artifacts"
    );

    // A changed golden: a box painted into phong's.
    let golden = dir.path().join("golden/phong.png");
    let mut image = image::open(&golden).expect("golden").into_rgba8();
    for y in 100..120 {
        for x in 150..170 {
            image.put_pixel(x, y, image::Rgba([255, 0, 255, 255]));
        }
    }
    image.save(&golden).expect("save the changed golden");
    let (code, text) = sh(dir.path(), "bash ci/image-tests.sh");
    assert_eq!(code, Some(1), "{text}");
    let report = json(dir.path().join("artifacts/phong/report.json"));
    assert_eq!(report["passed"], false, "{report}");
    assert!(
        report["over_tolerance"]
            .as_u64()
            .is_some_and(|n| n >= 18 * 18),
        "{report}"
    );
    let mask = image::open(dir.path().join("artifacts/phong/mask.png"))
        .expect("mask.png")
        .into_rgba8();
    assert_eq!(mask.get_pixel(160, 110).0, illum::compare::MASK_OVER);
    // The other scenes still pass: the loop goes on after a failure.
    assert_eq!(
        json(dir.path().join("artifacts/spot/report.json"))["passed"],
        true
    );
}

#[test]
fn the_readme_example_runs() {
    let readme = read("README.md");
    let example = block_after(&readme, "<!-- readme: in-your-ci -->");
    let dir = tempfile::tempdir().expect("a temporary folder");
    std::fs::copy(
        root().join("examples/spot.toml"),
        dir.path().join("scene.toml"),
    )
    .expect("copy");
    let (code, text) = sh(dir.path(), &format!("set -euo pipefail\n{example}"));
    println!("{text}");
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("PASS"), "{text}");
    assert!(text.contains("of 14 case(s) passed"), "{text}");
    for file in ["golden.png", "frame.png"] {
        assert!(dir.path().join(file).is_file(), "{file}");
    }
}

#[test]
fn the_engine_example_is_the_tested_code() {
    let doc = read("docs/ci.md");
    let documented = block_after(&doc, "<!-- ci-recipe: rust -->");
    let test = read("tests/compare_engine.rs");
    let start =
        test.find("// <docs/ci.md>\n").expect("the start marker") + "// <docs/ci.md>\n".len();
    let end = test.find("// </docs/ci.md>").expect("the end marker");
    assert_eq!(documented.trim(), test[start..end].trim());
}
