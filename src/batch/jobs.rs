//! The batch plan: the command line's inputs (scene files, model files, sweep files, and globs of
//! them) expanded into jobs, one per image, each with its place in the whole batch and its output
//! path; and the [`JobSource`] that gives a job its scene when it is rendered.
//!
//! Planning reads every input once (through [`crate::input`]): a `.toml` file is a sweep when it
//! has a top-level `sweep` table (a scene cannot: its schema rejects the key), and a scene's
//! `image.format` is peeked at to pick the extension. Scenes are not validated while planning: a
//! broken scene is one failed job when it is rendered, not a batch that cannot start. Sweeps are
//! checked as a whole, since their frame count is part of the plan.
//!
//! **Streaming.** A plan holds its inputs, not its jobs: a job is made when it is asked for
//! ([`Batch::job`], [`Batch::shard_jobs`]), so planning takes time and memory in the number of
//! inputs, whatever their frame count, and a shard walks only its own jobs. Two inputs whose
//! images would share a name are found by their names' patterns (`stem.ext`, `stem_NNNNN.ext`),
//! not by listing every name. The frames this process renders (its shard's share) are held to a
//! budget ([`PlanOptions::max_frames`], `--max-frames`), checked input by input, so a batch of a
//! billion frames is refused after reading the inputs that exceed it.

use std::collections::HashMap;
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use serde_json::Value;

use super::document;
pub use super::job::Job;
use super::shard::Shard;
use super::sweep::{SharedBase, Sweep};
use crate::input::ReadPolicy;
use crate::scene::{OutputFormat, Scene, SceneLoader};
use crate::{Error, Result};

/// How a batch is planned.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlanOptions {
    /// How inputs (and the sweeps' base scenes) are read.
    pub policy: ReadPolicy,
    /// The shard this process renders, whose share the budget holds.
    pub shard: Shard,
    /// The most frames this process may render (its shard's share); `None`: no limit.
    pub max_frames: Option<usize>,
}

impl PlanOptions {
    /// The default frame budget: a million frames, whose records (about 300 bytes each, with the
    /// manifest's) fit a 24 GB machine many times over.
    pub const DEFAULT_MAX_FRAMES: usize = 1_000_000;
}

impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions {
            policy: ReadPolicy::default(),
            shard: Shard::WHOLE,
            max_frames: Some(PlanOptions::DEFAULT_MAX_FRAMES),
        }
    }
}

/// One input of a plan: where its jobs start and what names them.
#[derive(Debug)]
struct Planned {
    path: PathBuf,
    stem: OsString,
    /// The batch index of its first job.
    first: usize,
    /// `Some` for a sweep: its frame count.
    frames: Option<usize>,
    /// The extension of every image, or `None` when a sweep varies it frame by frame.
    ext: Option<&'static str>,
}

/// A planned batch: its inputs, from which each job is made on demand, and what produces their
/// scenes.
#[derive(Debug)]
pub struct Batch {
    inputs: Vec<Planned>,
    total: usize,
    out_dir: PathBuf,
    ext_for: fn(Option<OutputFormat>) -> &'static str,
    /// Builds each job's scene.
    pub source: JobSource,
}

impl Batch {
    /// Jobs in the whole batch.
    pub fn len(&self) -> usize {
        self.total
    }

    /// Whether the batch has no job.
    pub fn is_empty(&self) -> bool {
        self.total == 0
    }

    /// The job at `index` in the whole batch.
    pub fn job(&self, index: usize) -> Option<Job> {
        if index >= self.total {
            return None;
        }
        let at = self.inputs.partition_point(|p| p.first <= index) - 1;
        let planned = &self.inputs[at];
        let frame = planned.frames.map(|_| index - planned.first);
        let ext = planned.ext.unwrap_or_else(|| {
            let format = frame.and_then(|f| self.source.sweep(&planned.path)?.format(f));
            (self.ext_for)(format)
        });
        let mut name = planned.stem.clone();
        if let Some(frame) = frame {
            name.push(format!("_{frame:05}"));
        }
        name.push(".");
        name.push(ext);
        Some(Job {
            index,
            input: planned.path.clone(),
            frame,
            output: self.out_dir.join(name),
        })
    }

    /// Every job, in batch order, made one at a time.
    pub fn jobs(&self) -> impl Iterator<Item = Job> + '_ {
        (0..self.total).filter_map(|i| self.job(i))
    }

    /// The jobs of `shard`, in batch order: every `shard.count`-th from `shard.index`.
    pub fn shard_jobs(&self, shard: Shard) -> impl Iterator<Item = Job> + '_ {
        shard.indices(self.total).filter_map(|i| self.job(i))
    }

    /// How many jobs `shard` renders.
    pub fn share(&self, shard: Shard) -> usize {
        shard.share(self.total)
    }

    /// The extension of frame `frame` of input `at` (a sweep's frame, or the scene's image).
    fn ext_of(&self, at: usize, frame: usize) -> &'static str {
        let planned = &self.inputs[at];
        planned.ext.unwrap_or_else(|| {
            let format = self
                .source
                .sweep(&planned.path)
                .and_then(|s| s.format(frame));
            (self.ext_for)(format)
        })
    }

    /// The job of input `at`, frame `frame` (0 for a scene).
    fn job_of(&self, at: usize, frame: usize) -> Job {
        let index = self.inputs[at].first + frame;
        self.job(index).unwrap_or_else(|| Job {
            index,
            input: self.inputs[at].path.clone(),
            frame: Some(frame),
            output: PathBuf::new(),
        })
    }
}

/// Produces a job's scene on demand: a scene file is loaded, a sweep frame is built from its sweep
/// (each parsed once, while planning) and validated.
#[derive(Debug, Default)]
pub struct JobSource {
    sweeps: HashMap<PathBuf, Sweep>,
}

impl JobSource {
    /// The validated scene of `job`. `loader` shares OBJ files across the batch's scenes.
    pub fn scene_for(&self, job: &Job, loader: &mut SceneLoader) -> Result<Scene> {
        match job.frame {
            None => loader.load(&job.input),
            Some(frame) => match self.sweeps.get(&job.input) {
                Some(sweep) => sweep.scene(frame, loader),
                None => Err(Error::Batch {
                    what: job.input.display().to_string(),
                    message: "is not a sweep of this batch".into(),
                }),
            },
        }
    }

    /// The sweep of a sweep input.
    pub fn sweep(&self, input: &Path) -> Option<&Sweep> {
        self.sweeps.get(input)
    }
}

/// The output extension for a scene's `image.format`: `exr` for `rgba32f`, `png` otherwise (an
/// omitted format then means rgba8, as for `illum render -o X.png`).
pub fn default_ext(format: Option<OutputFormat>) -> &'static str {
    match format {
        Some(OutputFormat::Rgba32f) => "exr",
        _ => "png",
    }
}

/// Plans a batch with the default [`PlanOptions`] but no frame budget: [`plan_with`].
pub fn plan(
    inputs: &[String],
    out_dir: &Path,
    ext_for: fn(Option<OutputFormat>) -> &'static str,
) -> Result<Batch> {
    let options = PlanOptions {
        max_frames: None,
        ..PlanOptions::default()
    };
    plan_with(inputs, out_dir, ext_for, &options)
}

/// Plans a batch: expands `inputs` ([`expand`]), reads each, and gives every image a job with its
/// output in `out_dir`, named with the extension `ext_for` picks for its `image.format` (usually
/// [`default_ext`]). Two jobs writing the same file are an error naming both; so is a share of
/// the batch over `options.max_frames`, as soon as the inputs read exceed it.
pub fn plan_with(
    inputs: &[String],
    out_dir: &Path,
    ext_for: fn(Option<OutputFormat>) -> &'static str,
    options: &PlanOptions,
) -> Result<Batch> {
    let mut batch = Batch {
        inputs: Vec::new(),
        total: 0,
        out_dir: out_dir.to_path_buf(),
        ext_for,
        source: JobSource::default(),
    };
    let mut names = Names::default();
    let mut bases: HashMap<PathBuf, SharedBase> = HashMap::new();
    for path in expand(inputs)? {
        let stem = path.file_stem().ok_or_else(|| Error::Batch {
            what: path.display().to_string(),
            message: "has no file name".into(),
        })?;
        let (frames, ext) = match classify(&path, &options.policy, &mut bases)? {
            Input::Scene(format) => (None, Some(ext_for(format))),
            Input::Sweep(sweep) => {
                let ext = (!sweep.varies_image()).then(|| ext_for(sweep.format(0)));
                let frames = sweep.frames();
                batch.source.sweeps.insert(path.clone(), sweep);
                (Some(frames), ext)
            }
        };
        let count = frames.unwrap_or(1);
        batch.inputs.push(Planned {
            path: path.clone(),
            stem: stem.to_os_string(),
            first: batch.total,
            frames,
            ext,
        });
        batch.total = batch
            .total
            .checked_add(count)
            .ok_or_else(|| budget_err(&path, usize::MAX, 0, options.shard))?;
        names.add(&batch, batch.inputs.len() - 1)?;
        if let Some(max) = options.max_frames {
            if batch.share(options.shard) > max {
                return Err(budget_err(&path, batch.total, max, options.shard));
            }
        }
    }
    Ok(batch)
}

fn budget_err(path: &Path, total: usize, max: usize, shard: Shard) -> Error {
    let share = shard.share(total);
    let whose = if shard == Shard::WHOLE {
        String::new()
    } else {
        format!(", {share} of them shard {shard}'s")
    };
    Error::Batch {
        what: path.display().to_string(),
        message: format!(
            "brings the batch to {total} frames{whose}, more than the budget of {max} frames a \
             process renders (--max-frames raises it, or split the batch with --shard)"
        ),
    }
}

/// The output names planned so far, by pattern: `stem.ext` for a scene, `stem_NNNNN.ext` for a
/// sweep's frames. A name is keyed by its bytes, so non-UTF-8 names compare exactly.
#[derive(Debug, Default)]
struct Names {
    /// A scene's `stem.ext` and its input.
    scenes: HashMap<(Vec<u8>, &'static str), usize>,
    /// Scenes whose stem reads `T_NNNNN`, by `T`: (frame N, extension, input).
    frame_like: HashMap<Vec<u8>, Vec<(usize, &'static str, usize)>>,
    /// Sweeps by stem.
    sweeps: HashMap<Vec<u8>, Vec<usize>>,
}

impl Names {
    /// Adds input `at` of `batch`, refusing a name an earlier input writes too.
    fn add(&mut self, batch: &Batch, at: usize) -> Result<()> {
        let planned = &batch.inputs[at];
        let stem = planned.stem.as_encoded_bytes().to_vec();
        let Some(frames) = planned.frames else {
            let ext = planned.ext.unwrap_or("");
            if let Some(&other) = self.scenes.get(&(stem.clone(), ext)) {
                return Err(duplicate(&batch.job_of(other, 0), &batch.job_of(at, 0)));
            }
            if let Some((prefix, frame)) = frame_name(&stem) {
                for &sweep in self.sweeps.get(prefix).into_iter().flatten() {
                    let in_range = batch.inputs[sweep].frames.is_some_and(|f| frame < f);
                    if in_range && batch.ext_of(sweep, frame) == ext {
                        return Err(duplicate(&batch.job_of(sweep, frame), &batch.job_of(at, 0)));
                    }
                }
                self.frame_like
                    .entry(prefix.to_vec())
                    .or_default()
                    .push((frame, ext, at));
            }
            self.scenes.insert((stem, ext), at);
            return Ok(());
        };
        for &(frame, ext, scene) in self.frame_like.get(&stem).into_iter().flatten() {
            if frame < frames && batch.ext_of(at, frame) == ext {
                return Err(duplicate(&batch.job_of(scene, 0), &batch.job_of(at, frame)));
            }
        }
        for &other in self.sweeps.get(&stem).into_iter().flatten() {
            let shared = frames.min(batch.inputs[other].frames.unwrap_or(0));
            // Both fixed: frame 0 decides; a sweep that varies its format is walked.
            let clash = (0..shared).find(|&f| batch.ext_of(other, f) == batch.ext_of(at, f));
            if let Some(frame) = clash {
                return Err(duplicate(
                    &batch.job_of(other, frame),
                    &batch.job_of(at, frame),
                ));
            }
        }
        self.sweeps.entry(stem).or_default().push(at);
        Ok(())
    }
}

/// `T` and `N` of a stem `T_NNNNN` (five digits), the form of a sweep frame's name.
fn frame_name(stem: &[u8]) -> Option<(&[u8], usize)> {
    let split = stem.len().checked_sub(6)?;
    let (prefix, tail) = stem.split_at(split);
    let digits = tail.strip_prefix(b"_")?;
    if !digits.iter().all(u8::is_ascii_digit) {
        return None;
    }
    let frame = std::str::from_utf8(digits).ok()?.parse().ok()?;
    Some((prefix, frame))
}

fn duplicate(first: &Job, second: &Job) -> Error {
    let message = if first.input == second.input {
        format!(
            "{} is given twice (each input's file name names its images)",
            first.input.display()
        )
    } else {
        format!(
            "written by both {} and {} (each input's file name names its images: rename one)",
            first.describe(),
            second.describe()
        )
    };
    Error::Batch {
        what: second.output.display().to_string(),
        message,
    }
}

/// Expands the command line's inputs into files, in order: a name of an existing file is that file;
/// otherwise a name with `*`, `?` or `[` is a glob, whose matches (files only, and a leading `.`
/// matched only literally, as in a shell) come sorted. A glob matching no file is an error; a missing
/// file is reported when it is read.
pub fn expand(inputs: &[String]) -> Result<Vec<PathBuf>> {
    let options = glob::MatchOptions {
        require_literal_leading_dot: true,
        ..glob::MatchOptions::new()
    };
    let mut files = Vec::new();
    for input in inputs {
        let path = Path::new(input);
        if path.is_file() || !input.contains(['*', '?', '[']) {
            files.push(path.to_path_buf());
            continue;
        }
        let pattern_err = |message: String| Error::Batch {
            what: input.clone(),
            message,
        };
        let entries = glob::glob_with(input, options)
            .map_err(|e| pattern_err(format!("is not a valid pattern: {e}")))?;
        let mut matched = Vec::new();
        for entry in entries {
            let found = entry.map_err(|e| Error::Io {
                path: e.path().to_path_buf(),
                source: e.into(),
            })?;
            if found.is_file() {
                matched.push(found);
            }
        }
        if matched.is_empty() {
            return Err(pattern_err("matches no files".into()));
        }
        matched.sort();
        files.extend(matched);
    }
    Ok(files)
}

enum Input {
    Scene(Option<OutputFormat>),
    Sweep(Sweep),
}

/// Reads an input under `policy` to tell a sweep from a scene, and a scene's format. A model file
/// (`.gltf`, `.glb`, `.obj`) is a scene of the default format, checked when its job loads it.
/// Sweeps over one base read and parse it once (`bases`).
fn classify(
    path: &Path,
    policy: &ReadPolicy,
    bases: &mut HashMap<PathBuf, SharedBase>,
) -> Result<Input> {
    if crate::scene::is_model_path(path) {
        return Ok(Input::Scene(None));
    }
    let text = crate::input::read_text(path, policy)?;
    if document::is_json(path) {
        let doc = serde_json::from_str::<Value>(&text).ok();
        return Ok(Input::Scene(doc.as_ref().and_then(document::format_of)));
    }
    // A syntax error here is the scene's, reported when its job loads it.
    let Ok(table) = toml::from_str::<toml::Table>(&text) else {
        return Ok(Input::Scene(None));
    };
    if table.contains_key("sweep") {
        let sweep = Sweep::parse_shared(&text, path, |base_path| {
            if let Some(base) = bases.get(base_path) {
                return Ok(Arc::clone(base));
            }
            let base = Arc::new(Mutex::new(Sweep::read_base(path, base_path, policy)?));
            bases.insert(base_path.to_path_buf(), Arc::clone(&base));
            Ok(base)
        })?;
        return Ok(Input::Sweep(sweep));
    }
    let format = table
        .get("image")
        .and_then(|image| image.get("format"))
        .and_then(|format| format.as_str())
        .and_then(document::format_named);
    Ok(Input::Scene(format))
}

#[cfg(test)]
mod tests;
