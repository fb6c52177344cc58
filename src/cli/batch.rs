//! `illum batch INPUTS... --out DIR`: many scenes and sweeps on one device, with frames in flight,
//! a pool of encoder threads, atomic outputs, `--resume` and shards (docs/batch.md).

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{bail, Context as _, Result};
use clap::Args;
use illum::batch::{FrameStatus, Shard};
use illum::gpu::Context;

use super::{check_validation, GpuArgs, InputArgs};

#[derive(Args)]
pub(super) struct BatchArgs {
    /// Scene files, sweep files (a `[sweep]` table) or globs of them.
    #[arg(required = true)]
    inputs: Vec<String>,
    /// The output folder (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Write a JSON manifest: one record per frame (input, output, ms, status or error) and a
    /// summary.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Skip frames whose output already exists (outputs are written atomically, so an existing
    /// file is complete).
    #[arg(long)]
    resume: bool,
    /// Render shard K of N (0-based): jobs whose batch index is K mod N. Default: from
    /// SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT or JOB_COMPLETION_INDEX, else the whole batch.
    #[arg(long)]
    shard: Option<String>,
    /// The shard count for JOB_COMPLETION_INDEX (Kubernetes Indexed Jobs); also ILLUM_SHARD_COUNT.
    #[arg(long)]
    shard_count: Option<usize>,
    /// Frames submitted before the oldest is waited for.
    #[arg(long, default_value_t = 3)]
    frames_in_flight: usize,
    /// Encoder threads (default: the number of cores).
    #[arg(long)]
    encoders: Option<usize>,
    /// Also write these outputs for every frame (added to each scene's `image.outputs`):
    /// depth, position, normal, uv, object_id (or id), material_id, instance_id, coverage.
    #[arg(long, value_name = "LIST", value_parser = super::parse_aovs)]
    aov: Option<illum::scene::AovSet>,
    /// The most frames this process renders (its shard's share), checked while planning.
    #[arg(long, value_name = "N", default_value_t = illum::batch::PlanOptions::DEFAULT_MAX_FRAMES)]
    max_frames: usize,
    #[command(flatten)]
    input: InputArgs,
    #[command(flatten)]
    gpu: GpuArgs,
}

pub(super) fn run(args: &BatchArgs) -> Result<()> {
    let gpu = &args.gpu;
    let explicit = args.shard.as_deref().map(Shard::parse).transpose()?;
    let shard = Shard::from_env(explicit, args.shard_count)?;
    let plan_options = illum::batch::PlanOptions {
        policy: args.input.policy()?,
        shard,
        max_frames: Some(args.max_frames),
    };
    let planned = illum::batch::plan_with(
        &args.inputs,
        &args.out,
        illum::batch::default_ext,
        &plan_options,
    )?;
    let share = planned.share(shard);
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    if args.resume {
        illum::output::remove_stale_temp_files(&args.out)?;
    }

    // Ctrl-C: stop after the frames in flight; a second Ctrl-C exits at once.
    let stop = std::sync::Arc::new(AtomicBool::new(false));
    let handler_stop = std::sync::Arc::clone(&stop);
    ctrlc::set_handler(move || {
        if handler_stop.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    })
    .context("cannot install the Ctrl-C handler")?;

    // Hidden when stderr is not a terminal.
    let bar = indicatif::ProgressBar::new(share as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} frames  {per_sec}  ETA {eta}  {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let options = illum::batch::BatchOptions {
        frames_in_flight: args.frames_in_flight.max(1),
        encoders: args
            .encoders
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get())),
        resume: args.resume,
        records: args.json.is_some(),
    };
    let mut loader = args.input.loader()?;
    let messages;
    let summary = {
        let context = Context::new(&gpu.options()).context("cannot set up Vulkan")?;
        messages = context.validation_messages();
        // Each warning once per batch: scenes sharing a mesh file would repeat its warnings.
        let mut warned = std::collections::HashSet::new();
        let mut scene_for = |job: &illum::batch::Job| {
            let mut scene = planned.source.scene_for(job, &mut loader)?;
            if let Some(aovs) = args.aov {
                scene.request_outputs(aovs)?;
            }
            for warning in &scene.warnings {
                if warned.insert(warning.clone()) {
                    bar.suspend(|| eprintln!("warning: {warning}"));
                }
            }
            Ok(scene)
        };
        let mut on_record = |record: &illum::batch::FrameRecord| {
            if record.status == FrameStatus::Failed {
                bar.suspend(|| {
                    eprintln!("error: {}", record.error.as_deref().unwrap_or("failed"));
                });
            }
            bar.inc(1);
        };
        illum::batch::run(
            &context,
            &mut planned.shard_jobs(shard),
            share,
            &mut scene_for,
            &options,
            &stop,
            &mut on_record,
        )?
    };
    bar.finish_and_clear();
    check_validation(&messages, "during the batch")?;
    if let Some(path) = &args.json {
        let manifest = serde_json::to_vec_pretty(&summary)?;
        illum::output::write_bytes_atomically(path, &manifest)?;
    }
    eprintln!(
        "{} written, {} skipped, {} failed, {} not started of {} frames (shard {}/{}) in {:.1} s, {:.1} frames/s{}",
        summary.written,
        summary.skipped,
        summary.failed,
        summary.cancelled,
        summary.jobs,
        shard.index,
        shard.count,
        summary.seconds,
        summary.fps,
        summary.peak_rss_kib.map_or(String::new(), |k| format!(", peak RSS {:.1} MiB", k as f64 / 1024.0)),
    );
    if stop.load(Ordering::SeqCst) {
        bail!("stopped by Ctrl-C after the frames in flight; rerun with --resume to finish");
    }
    if summary.failed > 0 {
        bail!("{} of {} frames failed", summary.failed, summary.jobs);
    }
    Ok(())
}
