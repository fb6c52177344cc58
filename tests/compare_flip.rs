//! FLIP through `illum::compare` and `illum compare` gives the figures the `nv-flip` crate's own
//! end-to-end test holds it to on its test pair (tests/data/flip/README.md): figures NVIDIA's FLIP
//! command-line tool printed, within that test's tolerance of 1e-4.

use std::path::{Path, PathBuf};
use std::process::Command;

use illum::compare::{compare, FlipPercentile, Image, Tolerance};

/// nv-flip's end-to-end test: "These numbers pulled directly from the command line tool".
const MEAN: f64 = 0.133285;
const WEIGHTED_QUARTILES: [(f64, f64); 3] = [(25.0, 0.184924), (50.0, 0.333241), (75.0, 0.503441)];
const TOLERANCE: f64 = 1e-4;

fn pair() -> (PathBuf, PathBuf) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/flip");
    (dir.join("tree-test.png"), dir.join("tree-ref.png"))
}

#[test]
fn flip_figures_match_nv_flip_on_its_test_pair() {
    let (test, reference) = pair();
    let actual = Image::load(&test).expect("tree-test.png");
    let expected = Image::load(&reference).expect("tree-ref.png");
    assert_eq!((expected.width, expected.height), (640, 960));
    for (percentile, value) in WEIGHTED_QUARTILES {
        let tolerance = Tolerance {
            flip_percentile: Some(FlipPercentile {
                percentile,
                max: 1.0,
            }),
            ..Tolerance::default()
        };
        let report = compare(&actual, &expected, &tolerance).expect("same size");
        assert!(
            (report.flip.mean - MEAN).abs() <= TOLERANCE,
            "mean {}",
            report.flip.mean
        );
        let (p, got) = report.flip.percentile.expect("asked for");
        assert_eq!(p, percentile);
        assert!(
            (got - value).abs() <= TOLERANCE,
            "p{percentile}: {got}, nv-flip {value}"
        );
        // The p99 lies between the third quartile and the maximum, 0.983044.
        assert!(report.flip.p99 > 0.503441 && report.flip.p99 <= 0.983044 + TOLERANCE);
    }
}

#[test]
fn flip_limits_decide_the_exit_status() {
    let (test, reference) = pair();
    let out_dir = tempfile::tempdir().expect("a temporary folder");
    let run = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_illum"))
            .arg("compare")
            .arg(&test)
            .arg(&reference)
            .args(["--tolerance", "1", "--max-failing", "100%", "--out"])
            .arg(out_dir.path())
            .args(args)
            .output()
            .expect("run illum");
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        (out.status.code(), text)
    };
    let (code, text) = run(&["--flip-mean", "0.14"]);
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("FLIP: mean 0.133"), "{text}");
    let (code, text) = run(&["--flip-mean", "0.13"]);
    assert_eq!(code, Some(1), "{text}");
    assert!(text.contains("FLIP mean 0.133"), "{text}");
    let (code, text) = run(&["--flip-percentile", "50:0.33"]);
    assert_eq!(code, Some(1), "{text}");
    assert!(text.contains("FLIP p50 0.333"), "{text}");
    let (code, text) = run(&["--flip-percentile", "50:0.34"]);
    assert_eq!(code, Some(0), "{text}");
}
