//! The encoder pool: worker threads that quantise and write finished frames (PNG/EXR, atomically)
//! while the renderer goes on. Tasks travel through a bounded channel, so when encoding falls behind
//! the render loop blocks instead of queueing frames without limit: memory stays bounded by
//! `queue_depth + workers` images whatever the batch's length.

use std::path::PathBuf;
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Instant;

use crate::output::aov::{write_aovs, AovWrite};
use crate::output::{write_image, write_rgba8};
use crate::scene::OutputFormat;

/// A frame's pixels, row 0 at the top, RGBA.
#[derive(Debug, Clone)]
pub enum Pixels {
    /// Already quantised for the (8-bit) format: written as they are.
    Bytes(Vec<u8>),
    /// Linear f32: quantised here for an 8-bit format, or written as they are for rgba32f.
    Floats(Vec<f32>),
}

/// A frame to write.
#[derive(Debug)]
pub struct EncodeTask {
    /// The caller's identifier, handed back in the result.
    pub id: usize,
    /// Path to write, atomically.
    pub output: PathBuf,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The frame's pixels.
    pub pixels: Pixels,
    /// The output format.
    pub format: OutputFormat,
    /// The frame's extra outputs and the files they go to (`image.outputs`), written before the
    /// colour image: a frame whose colour image exists has all its files (`--resume`).
    pub aovs: Option<Box<AovWrite>>,
}

/// A written (or failed) frame.
#[derive(Debug)]
pub struct EncodeResult {
    /// The task's `id`.
    pub id: usize,
    /// The task's output path.
    pub output: PathBuf,
    /// The error's message, naming the file.
    pub result: Result<(), String>,
    /// Time spent encoding and writing, ms.
    pub encode_ms: f64,
}

/// A fixed pool of encoder threads.
#[derive(Debug)]
pub struct EncodePool {
    sender: Option<SyncSender<EncodeTask>>,
    results: Receiver<EncodeResult>,
    workers: Vec<JoinHandle<()>>,
}

impl EncodePool {
    /// `workers` threads (at least 1); at most `queue_depth` tasks wait for a free worker.
    pub fn new(workers: usize, queue_depth: usize) -> crate::Result<EncodePool> {
        let (sender, tasks) = mpsc::sync_channel::<EncodeTask>(queue_depth);
        let tasks = Arc::new(Mutex::new(tasks));
        let (done, results) = mpsc::channel();
        let workers = (0..workers.max(1))
            .map(|i| {
                let tasks = Arc::clone(&tasks);
                let done = done.clone();
                std::thread::Builder::new()
                    .name(format!("illum-encode-{i}"))
                    .spawn(move || loop {
                        // Hold the lock only to take a task, not while encoding it.
                        let task = match tasks.lock() {
                            Ok(receiver) => receiver.recv(),
                            Err(_) => return,
                        };
                        let Ok(task) = task else { return };
                        let start = Instant::now();
                        let (w, h) = (task.width, task.height);
                        let aovs = match &task.aovs {
                            Some(aovs) => write_aovs(&aovs.images, &aovs.files, &task.output),
                            None => Ok(()),
                        };
                        let result = aovs
                            .and_then(|()| match &task.pixels {
                                Pixels::Bytes(bytes) => write_rgba8(&task.output, bytes, w, h),
                                Pixels::Floats(rgba) => {
                                    write_image(&task.output, rgba, w, h, task.format)
                                }
                            })
                            .map_err(|e| e.to_string());
                        let encode_ms = start.elapsed().as_secs_f64() * 1e3;
                        if done
                            .send(EncodeResult {
                                id: task.id,
                                output: task.output,
                                result,
                                encode_ms,
                            })
                            .is_err()
                        {
                            return;
                        }
                    })
                    .map_err(|_| {
                        crate::Error::Internal("the OS refused to start an encoder thread")
                    })
            })
            .collect::<crate::Result<Vec<_>>>()?;
        Ok(EncodePool {
            sender: Some(sender),
            results,
            workers,
        })
    }

    /// Queues a frame, blocking while the queue is full (backpressure).
    pub fn send(&self, task: EncodeTask) -> Result<(), EncodeTask> {
        match &self.sender {
            Some(sender) => sender.send(task).map_err(|e| e.0),
            None => Err(task),
        }
    }

    /// Results that are ready, without waiting.
    pub fn ready(&self) -> Vec<EncodeResult> {
        self.results.try_iter().collect()
    }

    /// Waits for every queued frame and stops the workers; returns the remaining results.
    pub fn finish(mut self) -> Vec<EncodeResult> {
        self.sender = None;
        for worker in self.workers.drain(..) {
            let _ = worker.join();
        }
        self.results.try_iter().collect()
    }
}

impl Drop for EncodePool {
    fn drop(&mut self) {
        self.sender = None;
        for worker in self.workers.drain(..) {
            let _ = worker.join();
        }
    }
}
