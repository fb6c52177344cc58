//! The batch plan: the command line's inputs (scene files, model files, sweep files, and globs of
//! them) expanded into jobs, one per image, each with its place in the whole batch and its output
//! path; and the [`JobSource`] that gives a job its scene when it is rendered.
//!
//! Planning reads every input once: a `.toml` file is a sweep when it has a top-level `sweep` table
//! (a scene cannot: its schema rejects the key), and a scene's `image.format` is peeked at to pick
//! the extension. Scenes are not validated while planning: a broken scene is one failed job when it
//! is rendered, not a batch that cannot start. Sweeps are checked as a whole, since their frame
//! count is part of the plan.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde_json::Value;

use super::document;
use super::sweep::Sweep;
use crate::scene::{OutputFormat, Scene, SceneLoader};
use crate::{Error, Result};

/// One image to render.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Job {
    /// Position in the whole batch (before sharding), from 0.
    pub index: usize,
    /// The scene file, or the sweep file for a frame of a sweep.
    pub input: PathBuf,
    /// The sweep frame, from 0; `None` for a scene file.
    pub frame: Option<usize>,
    /// `OUT/<stem>.<ext>`, or `OUT/<stem>_<frame:05>.<ext>` for a sweep frame.
    pub output: PathBuf,
}

impl Job {
    /// The input, with the frame for a sweep (`orbit.toml frame 42`), for messages.
    pub fn describe(&self) -> String {
        match self.frame {
            Some(frame) => format!("{} frame {frame}", self.input.display()),
            None => self.input.display().to_string(),
        }
    }
}

/// A planned batch: every job, and what produces their scenes.
#[derive(Debug)]
pub struct Batch {
    /// Every job, in batch order.
    pub jobs: Vec<Job>,
    /// Builds each job's scene.
    pub source: JobSource,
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

/// Plans a batch: expands `inputs` ([`expand`]), reads each, and gives every image a job with its
/// output in `out_dir`, named with the extension `ext_for` picks for its `image.format` (usually
/// [`default_ext`]). Two jobs writing the same file are an error naming both.
pub fn plan(
    inputs: &[String],
    out_dir: &Path,
    ext_for: impl Fn(Option<OutputFormat>) -> &'static str,
) -> Result<Batch> {
    let mut jobs = Vec::new();
    let mut sweeps = HashMap::new();
    let mut by_output: HashMap<PathBuf, usize> = HashMap::new();
    for path in expand(inputs)? {
        let stem = path.file_stem().ok_or_else(|| Error::Batch {
            what: path.display().to_string(),
            message: "has no file name".into(),
        })?;
        let mut add = |frame: Option<usize>, format: Option<OutputFormat>| -> Result<()> {
            let mut name = stem.to_os_string();
            if let Some(frame) = frame {
                name.push(format!("_{frame:05}"));
            }
            name.push(".");
            name.push(ext_for(format));
            let job = Job {
                index: jobs.len(),
                input: path.clone(),
                frame,
                output: out_dir.join(name),
            };
            if let Some(&other) = by_output.get(&job.output) {
                return Err(duplicate(&jobs[other], &job));
            }
            by_output.insert(job.output.clone(), job.index);
            jobs.push(job);
            Ok(())
        };
        match classify(&path)? {
            Input::Scene(format) => add(None, format)?,
            Input::Sweep(sweep) => {
                for frame in 0..sweep.frames() {
                    add(Some(frame), sweep.format(frame))?;
                }
                sweeps.insert(path.clone(), sweep);
            }
        }
    }
    Ok(Batch {
        jobs,
        source: JobSource { sweeps },
    })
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

/// Reads an input to tell a sweep from a scene, and a scene's format. A model file (`.gltf`,
/// `.glb`, `.obj`) is a scene of the default format, checked when its job loads it.
fn classify(path: &Path) -> Result<Input> {
    if crate::scene::is_model_path(path) {
        return Ok(Input::Scene(None));
    }
    let text = crate::input::read_text(path, &crate::input::ReadPolicy::default())?;
    if document::is_json(path) {
        let doc = serde_json::from_str::<Value>(&text).ok();
        return Ok(Input::Scene(doc.as_ref().and_then(document::format_of)));
    }
    // A syntax error here is the scene's, reported when its job loads it.
    let Ok(table) = toml::from_str::<toml::Table>(&text) else {
        return Ok(Input::Scene(None));
    };
    if table.contains_key("sweep") {
        return Ok(Input::Sweep(Sweep::from_str(&text, path)?));
    }
    let format = table
        .get("image")
        .and_then(|image| image.get("format"))
        .and_then(|format| format.as_str())
        .and_then(document::format_named);
    Ok(Input::Scene(format))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

    /// A scratch folder with the given files (relative path, contents).
    fn folder(files: &[(&str, &str)]) -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap();
        for (rel, text) in files {
            let path = dir.path().join(rel);
            fs::create_dir_all(path.parent().unwrap()).unwrap();
            fs::write(path, text).unwrap();
        }
        dir
    }

    fn input(dir: &tempfile::TempDir, rel: &str) -> String {
        dir.path().join(rel).to_string_lossy().into_owned()
    }

    /// The outputs' file names.
    fn names(batch: &Batch) -> Vec<String> {
        let name = |j: &Job| j.output.file_name().unwrap().to_string_lossy().into_owned();
        batch.jobs.iter().map(name).collect()
    }

    const SCENE: &str = "[[objects]]\nmesh = \"sphere\"\n";
    const HDR: &str = "[image]\nformat = \"rgba32f\"\n[[objects]]\nmesh = \"sphere\"\n";

    #[test]
    fn scenes_are_named_by_stem_with_the_format_extension() {
        let dir = folder(&[
            ("a.toml", SCENE),
            (
                "b.json",
                r#"{"image": {"format": "rgba32f"}, "objects": [{"mesh": "cube"}]}"#,
            ),
            ("c.toml", HDR),
            ("d.toml", "[image]\nformat = \"srgb8\"\n"),
        ]);
        let inputs: Vec<String> = ["a.toml", "b.json", "c.toml", "d.toml"]
            .iter()
            .map(|f| input(&dir, f))
            .collect();
        let out = Path::new("renders");
        let batch = plan(&inputs, out, default_ext).unwrap();
        assert_eq!(names(&batch), ["a.png", "b.exr", "c.exr", "d.png"]);
        for (i, job) in batch.jobs.iter().enumerate() {
            assert_eq!((job.index, job.frame), (i, None));
            assert_eq!(job.input, Path::new(&inputs[i]));
            assert_eq!(job.output.parent(), Some(out));
        }
        let always_tiff = plan(&inputs[..1], out, |_| "tiff").unwrap();
        assert_eq!(names(&always_tiff), ["a.tiff"]);
    }

    #[test]
    fn sweeps_give_one_job_per_frame_numbered_in_five_digits() {
        let dir = folder(&[
            ("scenes/base.toml", SCENE),
            ("scenes/hdr.toml", HDR),
            ("first.toml", SCENE),
            (
                "sweeps/orbit.toml",
                "[sweep]\nbase = \"../scenes/base.toml\"\nframes = 50\n",
            ),
            (
                "sweeps/hdr.toml",
                "[sweep]\nbase = \"../scenes/hdr.toml\"\nframes = 2\n",
            ),
        ]);
        let inputs = [
            input(&dir, "first.toml"),
            input(&dir, "sweeps/orbit.toml"),
            input(&dir, "sweeps/hdr.toml"),
        ];
        let batch = plan(&inputs, Path::new("out"), default_ext).unwrap();
        let names = names(&batch);
        assert_eq!(names.len(), 1 + 50 + 2);
        assert_eq!(names[0], "first.png");
        assert_eq!(names[1], "orbit_00000.png");
        assert_eq!(names[1 + 42], "orbit_00042.png");
        assert_eq!(names[50], "orbit_00049.png");
        assert_eq!(names[51..], ["hdr_00000.exr", "hdr_00001.exr"]);
        let job = &batch.jobs[43];
        assert_eq!((job.index, job.frame), (43, Some(42)));
        assert_eq!(job.input, Path::new(&inputs[1]));
        assert_eq!(job.describe(), format!("{} frame 42", inputs[1]));
        assert_eq!(batch.source.sweep(&job.input).map(Sweep::frames), Some(50));
    }

    #[test]
    fn a_swept_format_changes_the_extension_per_frame() {
        let sweep = "[sweep]\nbase = \"base.toml\"\nframes = 3\n\
                     [[sweep.vary]]\nkey = \"image.format\"\nvalues = [\"rgba8\", \"rgba32f\"]\n";
        let dir = folder(&[("base.toml", SCENE), ("s.toml", sweep)]);
        let batch = plan(&[input(&dir, "s.toml")], Path::new("o"), default_ext).unwrap();
        assert_eq!(names(&batch), ["s_00000.png", "s_00001.exr", "s_00002.png"]);
    }

    #[test]
    fn globs_expand_sorted_and_must_match() {
        let dir = folder(&[
            ("scenes/b.toml", SCENE),
            ("scenes/a.toml", SCENE),
            ("scenes/c.json", "{}"),
            ("scenes/.hidden.toml", SCENE),
            ("scenes/sub.toml/x.toml", SCENE), // a folder that matches is skipped
            ("z.toml", SCENE),
        ]);
        let inputs = [
            input(&dir, "z.toml"),
            input(&dir, "scenes/*.toml"),
            input(&dir, "scenes/?.json"),
        ];
        let batch = plan(&inputs, Path::new("o"), default_ext).unwrap();
        assert_eq!(names(&batch), ["z.png", "a.png", "b.png", "c.png"]);
        assert_eq!(batch.jobs[1].input, dir.path().join("scenes/a.toml"));

        let none = input(&dir, "scenes/*.obj");
        let err = plan(std::slice::from_ref(&none), Path::new("o"), default_ext).unwrap_err();
        assert_eq!(err.to_string(), format!("{none}: matches no files"));
        let bad = input(&dir, "scenes/[.toml");
        let err = plan(std::slice::from_ref(&bad), Path::new("o"), default_ext).unwrap_err();
        assert!(
            err.to_string()
                .starts_with(&format!("{bad}: is not a valid pattern")),
            "{err}"
        );
    }

    #[test]
    fn missing_files_are_errors_and_broken_scenes_fail_only_their_job() {
        let dir = folder(&[
            ("broken.toml", "[camera\n"),
            ("fov.toml", "[camera]\nfov_y = 400\n"),
        ]);
        let missing = input(&dir, "missing.toml");
        let err = plan(std::slice::from_ref(&missing), Path::new("o"), default_ext).unwrap_err();
        assert!(
            matches!(&err, Error::Io { path, .. } if path == Path::new(&missing)),
            "{err}"
        );

        let inputs = [input(&dir, "broken.toml"), input(&dir, "fov.toml")];
        let batch = plan(&inputs, Path::new("o"), default_ext).unwrap();
        assert_eq!(names(&batch), ["broken.png", "fov.png"]);
        let mut loader = SceneLoader::new();
        let syntax = batch
            .source
            .scene_for(&batch.jobs[0], &mut loader)
            .unwrap_err();
        assert!(syntax.to_string().contains("TOML parse error"), "{syntax}");
        let value = batch
            .source
            .scene_for(&batch.jobs[1], &mut loader)
            .unwrap_err();
        assert!(value.to_string().contains("camera.fov_y: 400"), "{value}");
    }

    #[test]
    fn two_jobs_writing_one_file_are_an_error_naming_both() {
        let dir = folder(&[
            ("x/a.toml", SCENE),
            ("y/a.toml", SCENE),
            ("s.toml", "[sweep]\nbase = \"x/a.toml\"\nframes = 3\n"),
            ("s_00002.toml", SCENE),
        ]);
        let (xa, ya) = (input(&dir, "x/a.toml"), input(&dir, "y/a.toml"));
        let err = plan(&[xa.clone(), ya.clone()], Path::new("o"), default_ext).unwrap_err();
        assert_eq!(
            err.to_string(),
            format!(
                "{}: written by both {xa} and {ya} (each input's file name names its images: rename one)",
                Path::new("o/a.png").display()
            )
        );
        let (s, s2) = (input(&dir, "s.toml"), input(&dir, "s_00002.toml"));
        let err = plan(&[s.clone(), s2.clone()], Path::new("o"), default_ext).unwrap_err();
        assert!(
            err.to_string()
                .contains(&format!("both {s} frame 2 and {s2}")),
            "{err}"
        );
        let err = plan(&[xa.clone(), xa.clone()], Path::new("o"), default_ext).unwrap_err();
        assert!(
            err.to_string().contains(&format!("{xa} is given twice")),
            "{err}"
        );
    }

    #[test]
    fn the_source_builds_each_frames_scene() {
        let sweep = "[sweep]\nbase = \"base.toml\"\nframes = 3\n\
                     [[sweep.vary]]\nkey = \"camera.eye\"\nrange = [[0, 0, 4], [0, 0, 8]]\n";
        let dir = folder(&[("base.toml", SCENE), ("s.toml", sweep)]);
        let batch = plan(
            &[input(&dir, "s.toml"), input(&dir, "base.toml")],
            Path::new("o"),
            default_ext,
        )
        .unwrap();
        let mut loader = SceneLoader::new();
        let eyes: Vec<f64> = batch
            .jobs
            .iter()
            .map(|job| {
                batch
                    .source
                    .scene_for(job, &mut loader)
                    .unwrap()
                    .camera
                    .eye
                    .z
            })
            .collect();
        assert_eq!(eyes, [4.0, 6.0, 8.0, 5.0]);

        let stray = Job {
            index: 0,
            input: dir.path().join("base.toml"),
            frame: Some(0),
            output: PathBuf::from("o/x.png"),
        };
        let err = batch.source.scene_for(&stray, &mut loader).unwrap_err();
        assert!(
            err.to_string().ends_with("is not a sweep of this batch"),
            "{err}"
        );
    }

    #[test]
    fn an_invalid_sweep_stops_the_plan() {
        let dir = folder(&[
            ("base.toml", SCENE),
            ("s.toml", "[sweep]\nbase = \"base.toml\"\nframes = 0\n"),
        ]);
        let err = plan(&[input(&dir, "s.toml")], Path::new("o"), default_ext).unwrap_err();
        assert!(
            err.to_string()
                .ends_with("sweep.frames: 0 is out of range: must be 1..=100000"),
            "{err}"
        );
    }
}
