//! The batch loop: one device, one renderer whose pipelines and meshes are reused, several frames in
//! flight (`FrameQueue`), and an encoder pool writing finished frames while later ones render. A bad
//! scene or mesh fails its own frame and the batch goes on; only a device failure stops it. With
//! `resume`, outputs that already exist (always complete: every write is a rename) are skipped. A
//! stop request (Ctrl-C) ends the batch after the frames already in flight.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use serde::Serialize;

use super::encode::{EncodePool, EncodeResult, EncodeTask, Pixels};
use super::jobs::Job;
use crate::gpu::Context;
use crate::output::{format_for_path, quantize_image};
use crate::render::{FrameOptions, FramePixels, FrameQueue};
use crate::scene::{OutputFormat, Scene};
use crate::Result;

/// How to run a batch.
#[derive(Debug, Clone)]
pub struct BatchOptions {
    /// Frames submitted before the oldest is waited for (at least 1).
    pub frames_in_flight: usize,
    /// Encoder threads (at least 1).
    pub encoders: usize,
    /// Skip jobs whose output already exists.
    pub resume: bool,
}

/// What happened to one job.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FrameStatus {
    /// Its output was written.
    Written,
    /// Its output existed (`resume`).
    Skipped,
    /// Its scene, mesh or output failed; see `error`.
    Failed,
    /// Not started: the batch was stopped first.
    Cancelled,
}

/// One record of the manifest.
#[derive(Debug, Clone, Serialize)]
pub struct FrameRecord {
    /// The job's position in the whole batch, 0-based.
    pub index: usize,
    /// The scene or sweep file.
    pub input: PathBuf,
    /// The sweep frame, 0-based; `None` for a scene file.
    pub frame: Option<usize>,
    /// The output path.
    pub output: PathBuf,
    /// What happened.
    pub status: FrameStatus,
    /// From the start of the job to its file being written.
    pub ms: Option<f64>,
    /// The failure's message, for a failed job.
    pub error: Option<String>,
}

/// The batch's outcome.
#[derive(Debug, Clone, Serialize)]
pub struct BatchSummary {
    /// Jobs in this run.
    pub jobs: usize,
    /// Jobs written.
    pub written: usize,
    /// Jobs skipped (`resume`).
    pub skipped: usize,
    /// Jobs failed.
    pub failed: usize,
    /// Jobs cancelled.
    pub cancelled: usize,
    /// Wall time of the batch, seconds.
    pub seconds: f64,
    /// Written frames per second of wall time.
    pub fps: f64,
    /// Peak resident set size of the process (VmHWM), KiB, where the OS reports it.
    pub peak_rss_kib: Option<u64>,
    /// One record per job, in order.
    pub frames: Vec<FrameRecord>,
}

/// The process's peak resident set size in KiB (Linux `VmHWM`).
pub fn peak_rss_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// True when `path` holds a complete image (a readable header; writes are atomic, so an existing
/// output is never partial).
fn is_complete(path: &Path) -> bool {
    image::image_dimensions(path).is_ok()
}

struct InFlight {
    pos: usize,
    format: OutputFormat,
}

/// A finished frame's pixels as the encoders take them. 8-bit formats are quantised straight from
/// the mapped readback memory on the render thread: a quarter of the bytes to move, no f32 copy.
fn take_pixels(
    done: &InFlight,
    width: u32,
    height: u32,
    frame: FramePixels<'_>,
) -> (u32, u32, Pixels) {
    let pixels = match frame {
        // The GPU already quantised rgba8 (ColorTarget::Unorm8): the bytes are the PNG's.
        FramePixels::Rgba8(bytes) => Pixels::Bytes(bytes.to_vec()),
        FramePixels::Linear(rgba) if done.format.is_8bit() => {
            Pixels::Bytes(quantize_image(rgba, done.format))
        }
        FramePixels::Linear(rgba) => Pixels::Floats(rgba.to_vec()),
    };
    (width, height, pixels)
}

/// The records, and when each job started, reported to `on_record` as each is decided.
struct Ledger<'a> {
    records: Vec<FrameRecord>,
    starts: Vec<Option<Instant>>,
    on_record: &'a mut dyn FnMut(&FrameRecord),
}

impl Ledger<'_> {
    fn decide(&mut self, pos: usize, status: FrameStatus, error: Option<String>) {
        let record = &mut self.records[pos];
        record.status = status;
        record.ms = self.starts[pos].map(|s| s.elapsed().as_secs_f64() * 1e3);
        record.error = error;
        (self.on_record)(record);
    }

    fn encoded(&mut self, result: EncodeResult) {
        match result.result {
            Ok(()) => self.decide(result.id, FrameStatus::Written, None),
            Err(message) => self.decide(result.id, FrameStatus::Failed, Some(message)),
        }
    }
}

/// Runs `jobs` in order. `scene_for` builds each job's scene (a scene file, or a sweep frame);
/// `on_record` sees every record as it is decided (for progress). Returns the summary; `Err` only
/// when the device itself fails.
pub fn run(
    context: &Context,
    jobs: &[Job],
    scene_for: &mut dyn FnMut(&Job) -> Result<Scene>,
    options: &BatchOptions,
    stop: &AtomicBool,
    on_record: &mut dyn FnMut(&FrameRecord),
) -> Result<BatchSummary> {
    let started = Instant::now();
    let records = jobs
        .iter()
        .map(|job| FrameRecord {
            index: job.index,
            input: job.input.clone(),
            frame: job.frame,
            output: job.output.clone(),
            status: FrameStatus::Cancelled,
            ms: None,
            error: None,
        })
        .collect();
    let mut ledger = Ledger {
        records,
        starts: vec![None; jobs.len()],
        on_record,
    };
    let pool = EncodePool::new(options.encoders, options.encoders.max(1) * 2)?;
    let mut queue: FrameQueue<InFlight> = FrameQueue::new(context, options.frames_in_flight)?;
    let send = |pool: &EncodePool, done: InFlight, (width, height, pixels): (u32, u32, Pixels)| {
        let output = jobs[done.pos].output.clone();
        let task = EncodeTask {
            id: done.pos,
            output,
            width,
            height,
            pixels,
            format: done.format,
        };
        // Blocks while the encoders are behind: backpressure on the render loop.
        pool.send(task)
            .map_err(|_| crate::Error::Internal("the encoder pool stopped"))
    };

    for (pos, job) in jobs.iter().enumerate() {
        if stop.load(Ordering::SeqCst) {
            break;
        }
        if options.resume && is_complete(&job.output) {
            ledger.decide(pos, FrameStatus::Skipped, None);
            continue;
        }
        ledger.starts[pos] = Some(Instant::now());
        let prepared = scene_for(job).and_then(|scene| {
            let format = format_for_path(&job.output, scene.image.format)?;
            let color = crate::render::ColorTarget::for_output(format);
            Ok((
                queue
                    .renderer()
                    .prepare_as(&scene, format, &FrameOptions::on(color))?,
                format,
            ))
        });
        let (prepared, format) = match prepared {
            Ok(p) => p,
            Err(error) => {
                ledger.decide(pos, FrameStatus::Failed, Some(error.to_string()));
                continue;
            }
        };
        if let Some((done, pixels)) = queue.reclaim_with(take_pixels)? {
            send(&pool, done, pixels)?;
        }
        queue.submit(prepared, InFlight { pos, format })?;
        for result in pool.ready() {
            ledger.encoded(result);
        }
    }
    for (done, pixels) in queue.drain_with(take_pixels)? {
        send(&pool, done, pixels)?;
    }
    drop(queue);
    for result in pool.finish() {
        ledger.encoded(result);
    }

    let records = ledger.records;
    let count = |status| records.iter().filter(|r| r.status == status).count();
    let seconds = started.elapsed().as_secs_f64();
    let written = count(FrameStatus::Written);
    Ok(BatchSummary {
        jobs: jobs.len(),
        written,
        skipped: count(FrameStatus::Skipped),
        failed: count(FrameStatus::Failed),
        cancelled: count(FrameStatus::Cancelled),
        seconds,
        fps: written as f64 / seconds.max(1e-9),
        peak_rss_kib: peak_rss_kib(),
        frames: records,
    })
}
