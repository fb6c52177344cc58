//! `illum compare ACTUAL EXPECTED`: one image against another within a tolerance, the figures on
//! stdout, the artifacts with `--out DIR` or on failure. Exit status 0 (pass), 1 (fail), 2 (bad
//! input: an unreadable image, a size mismatch, a NaN in the expected image).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context as _, Result};
use clap::Args;
use illum::compare::{compare, Channel, FlipPercentile, Image, MaxFailing, Report, Tolerance};

#[derive(Args)]
pub(super) struct CompareArgs {
    /// The image under test: PNG (8 or 16 bits) or OpenEXR.
    actual: PathBuf,
    /// The expected (golden) image: PNG or OpenEXR, the same size.
    expected: PathBuf,
    /// The largest difference a channel may have: 8-bit steps (`1lsb`) or a number on the stored
    /// scale (`0.004`; an EXR's own units).
    #[arg(long, default_value = "1lsb")]
    tolerance: Channel,
    /// How many compared pixels may be over the tolerance: `0.1%`, a fraction `0.001`, or `12px`.
    #[arg(long, default_value = "0px")]
    max_failing: MaxFailing,
    /// Leave out this many pixels at each side.
    #[arg(long, default_value_t = 0)]
    border: u32,
    /// Leave out the pixels at a step of the expected image: where a neighbour (3x3) differs in a
    /// channel by more than STEP (default 0.05, about 13 LSB), so a shifted edge passes.
    /// Written `--edge-mask=STEP`, so that an image path after it is not taken for STEP.
    #[arg(long, value_name = "STEP", num_args = 0..=1, require_equals = true, default_missing_value = "0.05", value_parser = parse_step)]
    edge_mask: Option<f64>,
    /// The largest mean FLIP error allowed (NVIDIA FLIP, as wgpu's image tests use it).
    #[arg(long, value_parser = parse_unit)]
    flip_mean: Option<f64>,
    /// A FLIP percentile and its largest value, `PERCENTILE:MAX` (e.g. `99:0.1`).
    #[arg(long)]
    flip_percentile: Option<FlipPercentile>,
    /// Write actual.png, expected.png, difference.png (FLIP, magma), mask.png (green within, red
    /// over, blue ignored, magenta NaN) and report.json here. Without it they are written only on
    /// failure, into `ACTUAL-compare/` beside ACTUAL.
    #[arg(long)]
    out: Option<PathBuf>,
}

pub(super) fn run(args: &CompareArgs) -> ExitCode {
    let report = match compare_files(args) {
        Ok(report) => report,
        Err(error) => {
            eprintln!("error: {error:#}");
            return ExitCode::from(2);
        }
    };
    print!("{report}");
    let dir = match (&args.out, report.passed) {
        (Some(dir), _) => Some(dir.clone()),
        (None, false) => Some(beside(&args.actual)),
        (None, true) => None,
    };
    if let Some(dir) = dir {
        if let Err(error) = report.write_artifacts(&dir) {
            eprintln!("error: cannot write the artifacts: {error}");
            return ExitCode::from(2);
        }
        println!("artifacts: {}", dir.display());
    }
    if report.passed {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

fn compare_files(args: &CompareArgs) -> Result<Report> {
    let actual = Image::load(&args.actual)?;
    let expected = Image::load(&args.expected)?;
    let tolerance = Tolerance {
        channel: args.tolerance,
        max_failing: args.max_failing,
        border: args.border,
        edge_step: args.edge_mask,
        flip_mean: args.flip_mean,
        flip_percentile: args.flip_percentile,
    };
    compare(&actual, &expected, &tolerance).context("cannot compare")
}

/// `dir/name-compare` for `dir/name.ext`.
fn beside(actual: &Path) -> PathBuf {
    let stem = actual
        .file_stem()
        .map_or_else(|| "image".into(), |s| s.to_string_lossy().into_owned());
    actual.with_file_name(format!("{stem}-compare"))
}

/// A step on the [0, 1] scale: finite, at least 0.
fn parse_step(text: &str) -> std::result::Result<f64, String> {
    text.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite() && *v >= 0.0)
        .ok_or_else(|| format!("\"{text}\" is not a step: give a number of at least 0 (0.05)"))
}

/// A FLIP value: in [0, 1].
fn parse_unit(text: &str) -> std::result::Result<f64, String> {
    text.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| (0.0..=1.0).contains(v))
        .ok_or_else(|| format!("\"{text}\" is not a FLIP value: give a number in [0, 1]"))
}
