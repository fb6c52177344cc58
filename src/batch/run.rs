//! The batch loop: one device, one renderer whose pipelines and meshes are reused, several frames in
//! flight (`FrameQueue`), and an encoder pool writing finished frames while later ones render. A bad
//! scene or mesh fails its own frame and the batch goes on; only a device failure stops it. With
//! `resume`, outputs that already exist (always complete: every write is a rename) are skipped. A
//! stop request (Ctrl-C) ends the batch after the frames already in flight.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use serde::Serialize;

use super::encode::{EncodePool, EncodeResult, EncodeTask, Pixels};
use super::job::Job;
use crate::gpu::Context;
use crate::output::aov::{is_complete as aov_complete, AovImages, AovWrite};
use crate::output::{format_for_path, quantize_image};
use crate::render::{FrameOptions, FramePixels, FrameQueue};
use crate::scene::outputs::FrameName;
use crate::scene::{Aov, OutputFormat, Scene};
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
    /// Keep every job's record for [`BatchSummary::frames`] (the manifest). Without it the
    /// summary counts, and memory stays flat however many jobs the batch has.
    pub records: bool,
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
    /// One record per job, in order ([`BatchOptions::records`]; empty without it).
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

/// The files of `job`'s extra outputs (`image.outputs`), named after its colour image.
fn aov_files(job: &Job, scene: &Scene) -> Vec<(Option<Aov>, PathBuf)> {
    let stem = job.input.file_stem().unwrap_or_default().to_string_lossy();
    scene.image.outputs.files(&FrameName {
        color: &job.output,
        scene: &stem,
        frame: job.frame.unwrap_or(0),
    })
}

struct InFlight {
    pos: usize,
    format: OutputFormat,
    output: PathBuf,
    aov_files: Vec<(Option<Aov>, PathBuf)>,
}

/// What a finished frame hands the encoders: its size, pixels and extra outputs with their files.
type Finished = (u32, u32, Pixels, Option<Box<AovWrite>>);

/// A finished frame's pixels as the encoders take them. 8-bit formats are quantised straight from
/// the mapped readback memory on the render thread: a quarter of the bytes to move, no f32 copy.
fn take_pixels(
    done: &InFlight,
    width: u32,
    height: u32,
    frame: FramePixels<'_>,
    aovs: Option<AovImages>,
) -> Finished {
    let pixels = match frame {
        // The GPU already quantised rgba8 (ColorTarget::Unorm8): the bytes are the PNG's.
        FramePixels::Rgba8(bytes) => Pixels::Bytes(bytes.to_vec()),
        FramePixels::Linear(rgba) if done.format.is_8bit() => {
            Pixels::Bytes(quantize_image(rgba, done.format))
        }
        FramePixels::Linear(rgba) => Pixels::Floats(rgba.to_vec()),
    };
    let aovs = aovs.map(|images| {
        Box::new(AovWrite {
            images,
            files: done.aov_files.clone(),
        })
    });
    (width, height, pixels, aovs)
}

/// The records of the jobs not yet decided, and the outcomes so far, reported to `on_record` as
/// each is decided. Only undecided jobs (at most the frames in flight and the encoders' queue) are
/// held, unless every record is kept for the manifest.
struct Ledger<'a> {
    pending: HashMap<usize, (FrameRecord, Option<Instant>)>,
    kept: Option<Vec<FrameRecord>>,
    counts: [usize; 4],
    on_record: &'a mut dyn FnMut(&FrameRecord),
}

fn slot(status: FrameStatus) -> usize {
    match status {
        FrameStatus::Written => 0,
        FrameStatus::Skipped => 1,
        FrameStatus::Failed => 2,
        FrameStatus::Cancelled => 3,
    }
}

impl Ledger<'_> {
    fn open(&mut self, pos: usize, job: &Job, started: Option<Instant>) {
        let record = FrameRecord {
            index: job.index,
            input: job.input.clone(),
            frame: job.frame,
            output: job.output.clone(),
            status: FrameStatus::Cancelled,
            ms: None,
            error: None,
        };
        self.pending.insert(pos, (record, started));
    }

    fn decide(&mut self, pos: usize, status: FrameStatus, error: Option<String>) {
        let Some((mut record, started)) = self.pending.remove(&pos) else {
            return;
        };
        record.status = status;
        record.ms = started.map(|s| s.elapsed().as_secs_f64() * 1e3);
        record.error = error;
        self.counts[slot(status)] += 1;
        (self.on_record)(&record);
        if let Some(kept) = &mut self.kept {
            kept.push(record);
        }
    }

    fn encoded(&mut self, result: EncodeResult) {
        match result.result {
            Ok(()) => self.decide(result.id, FrameStatus::Written, None),
            Err(message) => self.decide(result.id, FrameStatus::Failed, Some(message)),
        }
    }
}

/// Runs `jobs` (`count` of them) in order. `scene_for` builds each job's scene (a scene file, or
/// a sweep frame); `on_record` sees every record as it is decided (for progress). Returns the
/// summary; `Err` only when the device itself fails. Jobs are taken from the iterator one at a
/// time, so a batch of any length starts at once.
pub fn run(
    context: &Context,
    jobs: &mut dyn Iterator<Item = Job>,
    count: usize,
    scene_for: &mut dyn FnMut(&Job) -> Result<Scene>,
    options: &BatchOptions,
    stop: &AtomicBool,
    on_record: &mut dyn FnMut(&FrameRecord),
) -> Result<BatchSummary> {
    let started = Instant::now();
    let mut ledger = Ledger {
        pending: HashMap::new(),
        kept: options.records.then(Vec::new),
        counts: [0; 4],
        on_record,
    };
    let pool = EncodePool::new(options.encoders, options.encoders.max(1) * 2)?;
    let mut queue: FrameQueue<InFlight> = FrameQueue::new(context, options.frames_in_flight)?;
    let send = |pool: &EncodePool, done: InFlight, (width, height, pixels, aovs): Finished| {
        let task = EncodeTask {
            id: done.pos,
            output: done.output,
            width,
            height,
            pixels,
            format: done.format,
            aovs,
        };
        // Blocks while the encoders are behind: backpressure on the render loop.
        pool.send(task)
            .map_err(|_| crate::Error::Internal("the encoder pool stopped"))
    };

    let mut pos = 0usize;
    for job in &mut *jobs {
        if stop.load(Ordering::SeqCst) {
            // This job and the rest are cancelled.
            ledger.open(pos, &job, None);
            ledger.decide(pos, FrameStatus::Cancelled, None);
            pos += 1;
            break;
        }
        let started = Instant::now();
        let scene = if options.resume && is_complete(&job.output) {
            // Done only when every output of the frame exists: its scene says which.
            match scene_for(&job) {
                Ok(scene) if aov_files(&job, &scene).iter().all(|(_, p)| aov_complete(p)) => {
                    ledger.open(pos, &job, None);
                    ledger.decide(pos, FrameStatus::Skipped, None);
                    pos += 1;
                    continue;
                }
                other => other,
            }
        } else {
            scene_for(&job)
        };
        ledger.open(pos, &job, Some(started));
        let prepared = scene.and_then(|scene| {
            let format = format_for_path(&job.output, scene.image.format)?;
            let color = crate::render::ColorTarget::for_output(format);
            Ok((
                queue
                    .renderer()
                    .prepare_as(&scene, format, &FrameOptions::on(color))?,
                format,
                aov_files(&job, &scene),
            ))
        });
        let (prepared, format, aov_files) = match prepared {
            Ok(p) => p,
            Err(error) => {
                ledger.decide(pos, FrameStatus::Failed, Some(error.to_string()));
                pos += 1;
                continue;
            }
        };
        if let Some((done, pixels)) = queue.reclaim_with_outputs(take_pixels)? {
            send(&pool, done, pixels)?;
        }
        let output = job.output;
        queue.submit(
            prepared,
            InFlight {
                pos,
                format,
                output,
                aov_files,
            },
        )?;
        pos += 1;
        for result in pool.ready() {
            ledger.encoded(result);
        }
    }
    for (done, pixels) in queue.drain_with_outputs(take_pixels)? {
        send(&pool, done, pixels)?;
    }
    drop(queue);
    for result in pool.finish() {
        ledger.encoded(result);
    }
    // Jobs never started (a stop): each is recorded when records are kept, else only counted.
    if ledger.kept.is_some() {
        for job in jobs {
            ledger.open(pos, &job, None);
            ledger.decide(pos, FrameStatus::Cancelled, None);
            pos += 1;
        }
    }
    let not_started = count.saturating_sub(pos);

    let seconds = started.elapsed().as_secs_f64();
    let [written, skipped, failed, cancelled] = ledger.counts;
    let mut frames = ledger.kept.unwrap_or_default();
    frames.sort_by_key(|r| r.index);
    Ok(BatchSummary {
        jobs: count,
        written,
        skipped,
        failed,
        cancelled: cancelled + if options.records { 0 } else { not_started },
        seconds,
        fps: written as f64 / seconds.max(1e-9),
        peak_rss_kib: peak_rss_kib(),
        frames,
    })
}
