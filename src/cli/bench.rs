//! `illum bench SCENE`: every variant timed, with its error against the f64 reference.

use std::path::PathBuf;

use anyhow::{Context as _, Result};
use clap::Args;
use illum::gpu::Context;
use illum::scene::Scene;

use super::{check_validation, show_warnings, GpuArgs};

#[derive(Args)]
pub(super) struct BenchArgs {
    /// The scene file.
    scene: PathBuf,
    /// Timed frames per variant (a frame: record, submit, wait for the fence).
    #[arg(long, default_value_t = 100)]
    frames: usize,
    /// Untimed frames before the timed ones.
    #[arg(long, default_value_t = 10)]
    warmup: usize,
    /// Include the copy of the image to the host in every frame.
    #[arg(long)]
    readback: bool,
    /// Above 1, every variant is also timed pipelined with this many submissions outstanding
    /// (the interval between completed frames, as `illum batch` renders); 1 times each frame
    /// alone only. Not with --readback.
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=8), conflicts_with = "readback")]
    frames_in_flight: u32,
    /// Run only this variant (its name or slug, e.g. `as-given`, `per-vertex-gouraud`);
    /// repeat for several. Default: all.
    #[arg(long = "variant")]
    variants: Vec<String>,
    /// Print JSON instead of a markdown table.
    #[arg(long)]
    json: bool,
    /// Write a per-variant error heat map (PNG) into this folder.
    #[arg(long)]
    heatmaps: Option<PathBuf>,
    /// Time only: skip the G-buffer, the f64 reference and the error columns, so timing
    /// starts at once (the error columns print as "–", `error` is null in the JSON).
    #[arg(long, conflicts_with = "heatmaps")]
    timing_only: bool,
    #[command(flatten)]
    gpu: GpuArgs,
}

pub(super) fn run(args: &BenchArgs) -> Result<()> {
    let options = illum::bench::BenchOptions {
        frames: args.frames,
        warmup: args.warmup,
        readback: args.readback,
        frames_in_flight: args.frames_in_flight as usize,
        only: args.variants.clone(),
        heatmaps: args.heatmaps.clone(),
        timing_only: args.timing_only,
    };
    let scene = Scene::load(&args.scene)?;
    show_warnings(&scene);
    let messages;
    let report = {
        let context = Context::new(&args.gpu.options()).context("cannot set up Vulkan")?;
        messages = context.validation_messages();
        illum::bench::run(&context, &scene, &options)?
    };
    check_validation(&messages, "while benchmarking")?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", report.to_markdown());
    }
    Ok(())
}
