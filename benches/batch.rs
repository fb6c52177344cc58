//! Batch throughput: 1000 frames at 512x512 of a 14,400-triangle mesh orbit, through
//! `illum batch` (the release binary), against the render-only rate (the same frames through the
//! frame queue on the 8-bit target `illum batch` uses, read back but not encoded) and the
//! encode-only rate (the encoder pool writing a rendered frame 1000 times), measured side by side in one run; and peak RSS after 100 against
//! 1000 frames. Goal: batch rate >= 0.8 x min(render-only, encode-only); RSS within 10%.
//!
//! `cargo bench --bench batch`. Under `cargo test --all-targets` it runs a 12-frame smoke version.

mod common;

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use common::torus_obj;
use illum::batch::{default_ext, plan, EncodePool, EncodeTask, Pixels};
use illum::gpu::{Context, ContextOptions};
use illum::render::{ColorTarget, FrameOptions, FrameQueue, RenderedImage};
use illum::scene::{OutputFormat, SceneLoader};

fn write_workload(dir: &Path, frames: usize, size: u32) {
    std::fs::write(dir.join("torus.obj"), torus_obj(120, 60)).expect("obj");
    let scene = format!(
        "[image]\nwidth = {size}\nheight = {size}\n[camera]\neye = [0, 1.5, 3]\n\
         [materials.m]\ndiffuse = [0.7, 0.5, 0.3]\nspecular = [0.6, 0.6, 0.6]\nshininess = 40\n\
         [[objects]]\nmesh = \"torus.obj\"\nmaterial = \"m\"\n\
         [[lights]]\ntype = \"point\"\nposition = [2, 3, 2]\n[[lights]]\ntype = \"directional\"\ndirection = [-1, -1, 0]\n"
    );
    std::fs::write(dir.join("base.toml"), scene).expect("scene");
    let sweep = format!(
        "[sweep]\nbase = \"base.toml\"\nframes = {frames}\n[[sweep.vary]]\nkey = \"camera.eye\"\n\
         orbit = {{ center = [0, 0, 0], radius = 3, height = 1.5, turns = 1 }}\n"
    );
    std::fs::write(dir.join(format!("orbit{frames}.toml")), sweep).expect("sweep");
}

/// Frames per second of `illum batch` on the sweep, and its peak RSS in KiB.
fn batch_rate(dir: &Path, frames: usize) -> (f64, u64) {
    let out = dir.join(format!("out{frames}"));
    let json = dir.join(format!("manifest{frames}.json"));
    let status = Command::new(env!("CARGO_BIN_EXE_illum"))
        .arg("batch")
        .arg(dir.join(format!("orbit{frames}.toml")))
        .arg("--out")
        .arg(&out)
        .arg("--json")
        .arg(&json)
        // The smoke run under `cargo test` is validated like every GPU test; timed runs are not.
        .env("ILLUM_VALIDATION", if validate() { "1" } else { "0" })
        .status()
        .expect("illum batch runs");
    assert!(status.success(), "illum batch failed");
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&json).expect("manifest")).expect("JSON");
    assert_eq!(manifest["written"], frames as u64);
    let _ = std::fs::remove_dir_all(&out);
    (
        manifest["fps"].as_f64().unwrap_or(0.0),
        manifest["peak_rss_kib"].as_u64().unwrap_or(0),
    )
}

/// Timed runs (`cargo bench` passes --bench) measure without the validation layer; the smoke run
/// that `cargo test --all-targets` makes of this file runs under it.
fn validate() -> bool {
    !std::env::args().any(|a| a == "--bench")
}

fn main() {
    let full = std::env::args().any(|a| a == "--bench");
    let (frames, small_frames, size) = if full { (1000, 100, 512) } else { (12, 4, 64) };
    let dir = tempfile::tempdir().expect("temp dir");
    write_workload(dir.path(), frames, size);
    write_workload(dir.path(), small_frames, size);
    let workers = std::thread::available_parallelism().map_or(2, |n| n.get());

    let sweep = dir
        .path()
        .join(format!("orbit{frames}.toml"))
        .display()
        .to_string();
    let rounds = if full { 5 } else { 1 };
    let (mut render, mut encode, mut batch, mut ratios) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    // Alternate the three measurements, so that a noisy spell on the shared machine hits all alike.
    for round in 0..rounds {
        let (render_fps, image) = render_only(dir.path(), &sweep, frames);
        let encode_fps = encode_only(dir.path(), &image, frames, workers);
        let (batch_fps, _) = batch_rate(dir.path(), frames);
        let ratio = batch_fps / render_fps.min(encode_fps);
        println!("round {round}: render only {render_fps:.1}, encode only {encode_fps:.1}, batch {batch_fps:.1} frames/s: {ratio:.2} x");
        render.push(render_fps);
        encode.push(encode_fps);
        batch.push(batch_fps);
        ratios.push(ratio);
    }
    let (_, rss_large) = batch_rate(dir.path(), frames);
    let (_, rss_small) = batch_rate(dir.path(), small_frames);
    println!("batch throughput, {frames} frames at {size}x{size}, 14,400 triangles, {workers} encoder threads, medians of {rounds} rounds:");
    println!(
        "  render only (3 frames in flight, readback): {:8.1} frames/s",
        median(&mut render)
    );
    println!(
        "  encode only (quantise + PNG, {workers} threads):  {:8.1} frames/s",
        median(&mut encode)
    );
    println!(
        "  illum batch:                                {:8.1} frames/s",
        median(&mut batch)
    );
    println!(
        "  batch / min(render, encode), per round:     {:8.2} (goal >= 0.8)",
        median(&mut ratios)
    );
    println!(
        "  peak RSS: {:.1} MiB after {small_frames} frames, {:.1} MiB after {frames} frames = {:.3} x (goal <= 1.10)",
        rss_small as f64 / 1024.0,
        rss_large as f64 / 1024.0,
        rss_large as f64 / rss_small.max(1) as f64
    );
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

/// The same frames through the frame queue (3 in flight), read back, not encoded: frames/s and the
/// last frame.
fn render_only(dir: &Path, sweep: &str, frames: usize) -> (f64, RenderedImage) {
    let context = Context::new(&ContextOptions {
        validation: validate(),
        device: None,
    })
    .expect("Vulkan");
    let messages = context.validation_messages();
    let batch = plan(&[sweep.to_string()], dir, default_ext).expect("plan");
    let mut loader = SceneLoader::new();
    let mut queue: FrameQueue<usize> = FrameQueue::new(&context, 3).expect("queue");
    let mut last = None;
    let start = Instant::now();
    for job in batch.jobs() {
        let scene = batch.source.scene_for(&job, &mut loader).expect("scene");
        let prepared = queue
            .renderer()
            .prepare_as(
                &scene,
                OutputFormat::Rgba8,
                &FrameOptions::on(ColorTarget::Unorm8),
            )
            .expect("prepare");
        if let Some(done) = queue.reclaim().expect("reclaim") {
            last = Some(done.1);
        }
        queue.submit(prepared, job.index).expect("submit");
    }
    for done in queue.drain().expect("drain") {
        last = Some(done.1);
    }
    let fps = frames as f64 / start.elapsed().as_secs_f64();
    drop(queue);
    drop(context);
    assert!(messages.instance_destroyed());
    assert_eq!(
        messages.count(),
        0,
        "validation messages: {:?}",
        messages.texts()
    );
    (fps, last.expect("a frame"))
}

/// A rendered frame written `frames` times by the pool the batch uses: frames/s.
fn encode_only(dir: &Path, image: &RenderedImage, frames: usize, workers: usize) -> f64 {
    let encode_dir = dir.join("encode");
    std::fs::create_dir_all(&encode_dir).expect("dir");
    let pool = EncodePool::new(workers, workers * 2).expect("pool");
    let start = Instant::now();
    for i in 0..frames {
        // Quantisation included: the batch does it too (on its render thread).
        let task = EncodeTask {
            id: i,
            output: encode_dir.join(format!("f{i:05}.png")),
            width: image.width,
            height: image.height,
            pixels: Pixels::Floats(image.rgba.clone()),
            format: OutputFormat::Rgba8,
            aovs: None,
        };
        pool.send(task).expect("send");
    }
    let results = pool.finish();
    assert!(results.iter().all(|r| r.result.is_ok()));
    frames as f64 / start.elapsed().as_secs_f64()
}
