//! `illum check [SCENES...] [--device D]`: the device's conformance to the lighting model. Every
//! case renders under the validation layer (synchronisation validation on) and is held to the f64
//! reference at the contract's tolerance (`illum::check`); a table per scene on stdout. Exit
//! status 0 when every case passes, 1 when one fails (or the layer reports anything, leaks at
//! shutdown included), 2 when the check cannot run (a bad scene, no device, no layer).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Context as _, Result};
use clap::Args;
use illum::check::{bundled, bundled_names, check_case, table, Case, CheckRow};
use illum::gpu::{Context, ContextOptions};
use illum::render::Renderer;
use illum::scene::ModelOptions;

use super::{load_scene, InputArgs};

#[derive(Args)]
pub(super) struct CheckArgs {
    /// Scene or model files to check instead of the bundled hard cases.
    scenes: Vec<PathBuf>,
    /// Device index or part of its name (see `illum info`). Also ILLUM_DEVICE.
    #[arg(long)]
    device: Option<String>,
    /// Write each failing case's artifacts (actual, expected, difference, mask, report.json)
    /// into DIR/CASE/.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// List the bundled cases and exit.
    #[arg(long)]
    list: bool,
    /// Test-only (feature "testing"): draw with the specular exponent off by one, a planted
    /// shader fault `check` must catch.
    #[cfg(feature = "testing")]
    #[arg(long, hide = true)]
    plant_specular_exponent_error: bool,
}

pub(super) fn run(args: &CheckArgs) -> ExitCode {
    if args.list {
        for name in bundled_names() {
            println!("{name}");
        }
        return ExitCode::SUCCESS;
    }
    #[cfg(feature = "testing")]
    illum::gpu::shader::plant_specular_exponent_error(args.plant_specular_exponent_error);
    match check(args) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(error) => {
            eprintln!("error: {error:#}");
            ExitCode::from(2)
        }
    }
}

/// Runs every case; whether all passed. Errors are for a check that cannot run.
fn check(args: &CheckArgs) -> Result<bool> {
    let cases = if args.scenes.is_empty() {
        bundled().context("the bundled cases")?
    } else {
        args.scenes
            .iter()
            .map(|path| {
                Ok(Case {
                    name: path.display().to_string(),
                    scene: load_scene(path, &ModelOptions::default(), &InputArgs::default())?,
                })
            })
            .collect::<Result<Vec<_>>>()?
    };
    let env = ContextOptions::from_env();
    let options = ContextOptions {
        validation: true,
        device: args.device.clone().or(env.device),
    };
    let messages;
    let mut rows = Vec::new();
    let mut errors = Vec::new();
    {
        let context = Context::new(&options).context("cannot set up Vulkan")?;
        messages = context.validation_messages();
        let info = context.device_info();
        println!(
            "device: {} ({} {}), validation layer with synchronisation validation",
            info.name, info.driver_name, info.driver_info
        );
        let mut renderer = Renderer::new(&context)?;
        for case in &cases {
            match check_case(&mut renderer, &messages, case) {
                Ok(row) => rows.push(row),
                Err(error) => errors.push(format!("{}: {error}", case.name)),
            }
        }
    }
    print!("{}", table(&rows));
    let failed: Vec<&CheckRow> = rows.iter().filter(|r| !r.passed()).collect();
    for row in &failed {
        for failure in &row.failures {
            println!("FAIL {}: {failure}", row.name);
        }
    }
    for error in &errors {
        println!("FAIL {error}");
    }
    if let Some(dir) = &args.out {
        for row in &failed {
            let case_dir = dir.join(row.name.replace(['/', '\\'], "_"));
            row.report
                .write_artifacts(&case_dir)
                .with_context(|| format!("{}: cannot write the artifacts", row.name))?;
            println!("artifacts of {}: {}", row.name, case_dir.display());
        }
    }
    // The device is gone: leaks and shutdown messages have been reported too.
    if !messages.instance_destroyed() {
        bail!("internal error: a Vulkan object outlived the check");
    }
    let shutdown = messages.count() - rows.iter().map(|r| r.validation_messages).sum::<usize>();
    if shutdown > 0 {
        println!(
            "FAIL the validation layer reported {shutdown} message(s) outside the rows above \
             (at shutdown, a leak; or in a case that could not run)"
        );
    }
    let passed = rows.len() - failed.len();
    println!("{passed} of {} case(s) passed", rows.len() + errors.len());
    Ok(failed.is_empty() && errors.is_empty() && shutdown == 0)
}
