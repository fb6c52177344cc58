//! Planning: names, sweeps, globs, duplicates, budgets and shards, on files in scratch folders.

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
    batch.jobs().map(|j| name(&j)).collect()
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
    for (i, job) in batch.jobs().enumerate() {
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
    let job = batch.job(43).unwrap();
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
    assert_eq!(
        batch.job(1).unwrap().input,
        dir.path().join("scenes/a.toml")
    );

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
        .scene_for(&batch.job(0).unwrap(), &mut loader)
        .unwrap_err();
    assert!(syntax.to_string().contains("TOML parse error"), "{syntax}");
    let value = batch
        .source
        .scene_for(&batch.job(1).unwrap(), &mut loader)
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
        .jobs()
        .map(|job| {
            batch
                .source
                .scene_for(&job, &mut loader)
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

/// `count` sweep files `s/sNNNNN.toml` of `frames` frames each over one base.
fn many_sweeps(count: usize, frames: usize) -> tempfile::TempDir {
    let dir = folder(&[("base.toml", SCENE)]);
    fs::create_dir(dir.path().join("s")).unwrap();
    for i in 0..count {
        fs::write(
            dir.path().join(format!("s/s{i:05}.toml")),
            format!("[sweep]\nbase = \"../base.toml\"\nframes = {frames}\n"),
        )
        .unwrap();
    }
    dir
}

#[test]
fn the_frame_budget_holds_this_process_share_and_stops_reading_early() {
    let dir = many_sweeps(30, 100_000);
    let inputs = [input(&dir, "s/*.toml")];
    let options = |shard, max| PlanOptions {
        shard,
        max_frames: Some(max),
        ..PlanOptions::default()
    };
    // Three million frames; the default budget is a million: refused at the eleventh sweep.
    let err = plan_with(
        &inputs,
        Path::new("o"),
        default_ext,
        &PlanOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.starts_with(&format!(
            "{}: brings the batch to 1100000 frames, more than the budget of 1000000",
            dir.path().join("s/s00010.toml").display()
        )),
        "{err}"
    );
    assert!(err.contains("--max-frames"), "{err}");
    // A shard of 1/3 of them fits: a million frames of its own.
    let third = Shard { index: 2, count: 3 };
    let batch = plan_with(
        &inputs,
        Path::new("o"),
        default_ext,
        &options(third, 1_000_000),
    )
    .unwrap();
    assert_eq!((batch.len(), batch.share(third)), (3_000_000, 1_000_000));
    let mut jobs = batch.shard_jobs(third);
    let first = jobs.next().unwrap();
    assert_eq!((first.index, first.frame), (2, Some(2)));
    assert_eq!(first.output, Path::new("o/s00000_00002.png"));
    let last = jobs.last().unwrap();
    assert_eq!((last.index, last.frame), (2_999_999, Some(99_999)));
    assert_eq!(last.output, Path::new("o/s00029_99999.png"));
    let err = plan_with(
        &inputs,
        Path::new("o"),
        default_ext,
        &options(third, 999_999),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains(", 1000000 of them shard 2/3's, more than"),
        "{err}"
    );
}

#[test]
fn lazy_jobs_are_the_jobs_a_full_listing_gives() {
    let dir = folder(&[
        ("base.toml", SCENE),
        ("a.toml", SCENE),
        ("s.toml", "[sweep]\nbase = \"base.toml\"\nframes = 7\n"),
        (
            "f.toml",
            "[sweep]\nbase = \"base.toml\"\nframes = 5\n[[sweep.vary]]\nkey = \"image.format\"\n\
             values = [\"rgba32f\", \"rgba8\"]\n",
        ),
        ("z.json", "{}"),
    ]);
    let inputs: Vec<String> = ["a.toml", "s.toml", "f.toml", "z.json"]
        .iter()
        .map(|f| input(&dir, f))
        .collect();
    let batch = plan(&inputs, Path::new("o"), default_ext).unwrap();
    assert_eq!(batch.len(), 1 + 7 + 5 + 1);
    let all: Vec<Job> = batch.jobs().collect();
    assert_eq!(all.len(), batch.len());
    for (i, job) in all.iter().enumerate() {
        assert_eq!(job.index, i);
        assert_eq!(batch.job(i).as_ref(), Some(job));
    }
    assert_eq!(batch.job(batch.len()), None);
    assert_eq!(
        names(&batch)[8..13],
        [
            "f_00000.exr",
            "f_00001.png",
            "f_00002.exr",
            "f_00003.png",
            "f_00004.exr"
        ]
    );
    for count in 1..=5 {
        let mut seen: Vec<usize> = (0..count)
            .flat_map(|index| batch.shard_jobs(Shard { index, count }).map(|j| j.index))
            .collect();
        seen.sort_unstable();
        assert_eq!(seen, (0..batch.len()).collect::<Vec<_>>(), "{count} shards");
        for index in 0..count {
            let shard = Shard { index, count };
            assert_eq!(batch.shard_jobs(shard).count(), batch.share(shard));
        }
    }
}

#[test]
fn names_clash_by_pattern_without_listing_frames() {
    let varying = "[sweep]\nbase = \"../base.toml\"\nframes = 4\n[[sweep.vary]]\n\
                   key = \"image.format\"\nvalues = [\"rgba32f\", \"rgba8\"]\n";
    let dir = folder(&[
        ("base.toml", SCENE),
        ("x/s.toml", "[sweep]\nbase = \"../base.toml\"\nframes = 4\n"),
        ("y/s.toml", varying),
        ("s_00003.toml", SCENE),
        ("s_00004.toml", SCENE),
        ("s_00002.json", r#"{"image": {"format": "rgba32f"}}"#),
    ]);
    let plan_of = |files: &[&str]| {
        let inputs: Vec<String> = files.iter().map(|f| input(&dir, f)).collect();
        plan(&inputs, Path::new("o"), default_ext).map(|b| names(&b))
    };
    // x/s writes only PNGs, y/s PNGs at odd frames: they meet at frame 1.
    let err = plan_of(&["x/s.toml", "y/s.toml"]).unwrap_err().to_string();
    assert!(
        err.starts_with(&format!(
            "{}: written by both",
            Path::new("o/s_00001.png").display()
        )),
        "{err}"
    );
    assert!(
        err.contains("x/s.toml frame 1 and ") && err.contains("y/s.toml frame 1"),
        "{err}"
    );
    // A scene named like a frame clashes with it, in either order; past the last frame or with
    // another extension it does not.
    for order in [["x/s.toml", "s_00003.toml"], ["s_00003.toml", "x/s.toml"]] {
        let err = plan_of(&order).unwrap_err().to_string();
        assert!(err.contains("frame 3"), "{order:?}: {err}");
    }
    assert_eq!(plan_of(&["x/s.toml", "s_00004.toml"]).unwrap().len(), 5);
    assert_eq!(plan_of(&["x/s.toml", "s_00002.json"]).unwrap().len(), 5);
    let err = plan_of(&["y/s.toml", "s_00002.json"])
        .unwrap_err()
        .to_string();
    assert!(err.contains("y/s.toml frame 2"), "{err}");
}
