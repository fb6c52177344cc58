//! `illum batch` as a batch user meets it, through the real binary under the validation layer:
//! predictable names, a manifest, every image holding exactly the pixels a single render of its
//! scene gives (`illum render` for a scene file, the library's render of each sweep frame), bad
//! scenes skipped with a non-zero exit, `--resume`, a SIGKILL mid-batch leaving no partial image and
//! a resume finishing exactly the missing frames, Ctrl-C stopping after the frames in flight, and
//! shards that are disjoint and cover the batch.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use illum::gpu::{Context, ContextOptions};
use illum::output::quantize_image;
use illum::render::{ColorTarget, FrameOptions, Renderer};
use illum::scene::{OutputFormat, SceneLoader};

fn illum() -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_illum"));
    command
        .env("ILLUM_VALIDATION", "1")
        .env_remove("ILLUM_DEVICE");
    for var in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
        "JOB_COMPLETION_INDEX",
        "ILLUM_SHARD_COUNT",
    ] {
        command.env_remove(var);
    }
    command
}

fn run(command: &mut Command) -> Output {
    command.output().expect("illum runs")
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

const SCENE: &str = "[image]\nwidth = 48\nheight = 32\n[[objects]]\nmesh = \"sphere\"\n[[lights]]\ntype = \"point\"\nposition = [2, 2, 2]\n";

/// A folder with `scene.toml` and a sweep `orbit.toml` of `frames` frames at `size` pixels.
fn workspace(frames: usize, size: u32) -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("scene.toml"), SCENE).expect("scene");
    let base = SCENE.replace(
        "width = 48\nheight = 32",
        &format!("width = {size}\nheight = {size}"),
    );
    std::fs::write(dir.path().join("base.toml"), base).expect("base");
    let sweep = format!(
        "[sweep]\nbase = \"base.toml\"\nframes = {frames}\n[[sweep.vary]]\nkey = \"camera.eye\"\n\
         orbit = {{ center = [0, 0, 0], radius = 5, height = 1, turns = 1 }}\n"
    );
    std::fs::write(dir.path().join("orbit.toml"), sweep).expect("sweep");
    dir
}

fn outputs(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default()
}

/// `illum batch SWEEP --out OUT --resume --json JSON`.
fn resume(sweep: &Path, out: &Path, json: &Path) -> Output {
    run(illum()
        .arg("batch")
        .arg(sweep)
        .arg("--out")
        .arg(out)
        .arg("--resume")
        .arg("--json")
        .arg(json))
}

fn manifest(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).expect("manifest written"))
        .expect("manifest is JSON")
}

fn statuses(manifest: &serde_json::Value, status: &str) -> BTreeSet<String> {
    manifest["frames"]
        .as_array()
        .expect("frames")
        .iter()
        .filter(|f| f["status"] == status)
        .map(|f| {
            Path::new(f["output"].as_str().expect("output"))
                .file_name()
                .expect("name")
                .to_string_lossy()
                .into_owned()
        })
        .collect()
}

/// Every file in `dir` is a complete image (decodes in full) and none is a temporary file.
fn assert_all_complete(dir: &Path) {
    for name in outputs(dir) {
        assert!(
            !name.starts_with('.'),
            "temporary file left visible: {name}"
        );
        let image = image::open(dir.join(&name))
            .unwrap_or_else(|e| panic!("{name} is not a complete image: {e}"));
        assert!(image.width() > 0);
    }
}

#[test]
fn renders_scenes_and_sweeps_with_predictable_names_and_a_manifest() {
    let dir = workspace(4, 32);
    let out = dir.path().join("out");
    let json = dir.path().join("manifest.json");
    let inputs = [dir.path().join("scene.toml"), dir.path().join("orbit.toml")];
    let output = run(illum()
        .arg("batch")
        .args(&inputs)
        .arg("--out")
        .arg(&out)
        .arg("--json")
        .arg(&json));
    assert!(output.status.success(), "{}", stderr(&output));
    let expected: BTreeSet<String> = [
        "scene.png",
        "orbit_00000.png",
        "orbit_00001.png",
        "orbit_00002.png",
        "orbit_00003.png",
    ]
    .map(String::from)
    .into();
    assert_eq!(outputs(&out), expected);
    assert_all_complete(&out);
    let manifest = manifest(&json);
    assert_eq!(manifest["written"], 5);
    assert_eq!(statuses(&manifest, "written"), expected);
    let first = &manifest["frames"][0];
    assert!(first["ms"].as_f64().is_some_and(|ms| ms > 0.0), "{first}");
    assert!(first["input"]
        .as_str()
        .is_some_and(|i| i.ends_with("scene.toml")));
    assert_eq!(manifest["frames"][1]["frame"], 0);

    // The scene file's image is byte for byte what `illum render` writes for it alone.
    let single = dir.path().join("single.png");
    let output = run(illum()
        .arg("render")
        .arg(&inputs[0])
        .arg("-o")
        .arg(&single)
        .arg("--validate"));
    assert!(output.status.success(), "{}", stderr(&output));
    let decoded = |path: &Path| {
        image::open(path)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
            .to_rgba8()
    };
    assert!(
        decoded(&out.join("scene.png")) == decoded(&single),
        "batch and single render of scene.toml differ"
    );
    assert_same_as_single_renders(&inputs, &out);
}

/// Every job of the batch of `inputs` (the batch's own plan: the same names and the same frame
/// scenes) rendered alone by the library, as `illum render` would render that scene to PNG, is
/// byte for byte the image the batch wrote to `out`.
fn assert_same_as_single_renders(inputs: &[PathBuf], out: &Path) {
    let inputs: Vec<String> = inputs.iter().map(|p| p.display().to_string()).collect();
    let batch = illum::batch::plan(&inputs, out, illum::batch::default_ext).expect("plan");
    let context = Context::new(&ContextOptions {
        validation: true,
        device: None,
    })
    .expect("a Vulkan device with the validation layer");
    let messages = context.validation_messages();
    {
        let mut renderer = Renderer::new(&context).expect("renderer");
        let mut loader = SceneLoader::new();
        for job in batch.jobs() {
            let scene = batch.source.scene_for(&job, &mut loader).expect("scene");
            let format = OutputFormat::Rgba8;
            let single = renderer
                .render_as(
                    &scene,
                    format,
                    &FrameOptions::on(ColorTarget::for_output(format)),
                )
                .expect("render");
            let expected = quantize_image(&single.rgba, format);
            let written = image::open(&job.output)
                .unwrap_or_else(|e| panic!("{}: {e}", job.output.display()))
                .to_rgba8();
            assert_eq!(
                written.dimensions(),
                (single.width, single.height),
                "{}",
                job.describe()
            );
            let differing = written
                .as_raw()
                .chunks_exact(4)
                .zip(expected.chunks_exact(4))
                .filter(|(a, b)| a != b)
                .count();
            assert_eq!(
                differing,
                0,
                "{}: {differing} pixels differ from a single render",
                job.describe()
            );
        }
    }
    drop(context);
    assert!(messages.instance_destroyed());
    assert_eq!(messages.count(), 0, "{:#?}", messages.texts());
}

#[test]
fn a_bad_scene_is_reported_and_skipped_and_the_batch_goes_on() {
    let dir = workspace(3, 32);
    std::fs::write(
        dir.path().join("broken.toml"),
        "[[objects]]\nmesh = \"missing.obj\"\n",
    )
    .expect("broken");
    let out = dir.path().join("out");
    let json = dir.path().join("manifest.json");
    let output = run(illum()
        .arg("batch")
        .arg(dir.path().join("broken.toml"))
        .arg(dir.path().join("orbit.toml"))
        .arg("--out")
        .arg(&out)
        .arg("--json")
        .arg(&json));
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(1), "{message}");
    assert!(
        message.contains("broken.toml")
            && message.contains("objects[0].mesh")
            && message.contains("missing.obj"),
        "{message}"
    );
    assert!(!message.contains("panicked"), "{message}");
    assert_eq!(
        outputs(&out).len(),
        3,
        "the sweep's frames are written: {:?}",
        outputs(&out)
    );
    let manifest = manifest(&json);
    assert_eq!(manifest["failed"], 1);
    assert_eq!(manifest["written"], 3);
    let failed = &manifest["frames"][0];
    assert_eq!(failed["status"], "failed");
    assert!(
        failed["error"]
            .as_str()
            .is_some_and(|e| e.contains("missing.obj")),
        "{failed}"
    );
}

#[test]
fn resume_renders_only_what_is_missing() {
    let dir = workspace(6, 32);
    let out = dir.path().join("out");
    let sweep = dir.path().join("orbit.toml");
    let output = run(illum().arg("batch").arg(&sweep).arg("--out").arg(&out));
    assert!(output.status.success(), "{}", stderr(&output));
    for frame in [1, 4] {
        std::fs::remove_file(out.join(format!("orbit_{frame:05}.png"))).expect("remove");
    }
    let json = dir.path().join("manifest.json");
    let output = resume(&sweep, &out, &json);
    assert!(output.status.success(), "{}", stderr(&output));
    let manifest = manifest(&json);
    assert_eq!(
        statuses(&manifest, "written"),
        ["orbit_00001.png", "orbit_00004.png"]
            .map(String::from)
            .into()
    );
    assert_eq!(manifest["skipped"], 4);
    assert_eq!(outputs(&out).len(), 6);
    assert_all_complete(&out);
    // The resumed frames are the single renders of their scenes, as the first run's are.
    assert_same_as_single_renders(&[sweep], &out);
}

/// Starts a long sweep, waits until `at_least` frames exist, then signals the process.
fn interrupt_mid_batch(
    out: &Path,
    sweep: &Path,
    signal: &str,
    at_least: usize,
) -> std::process::ExitStatus {
    let mut child = illum()
        .arg("batch")
        .arg(sweep)
        .arg("--out")
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn illum batch");
    let deadline = Instant::now() + Duration::from_secs(120);
    while outputs(out).iter().filter(|n| !n.starts_with('.')).count() < at_least {
        assert!(Instant::now() < deadline, "the batch wrote nothing in time");
        assert!(
            child.try_wait().expect("poll").is_none(),
            "the batch ended before it could be interrupted"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let status = Command::new("kill")
        .arg(signal)
        .arg(child.id().to_string())
        .status()
        .expect("kill");
    assert!(status.success());
    child.wait().expect("wait")
}

#[test]
fn sigkill_mid_batch_leaves_no_partial_image_and_resume_finishes_exactly_the_rest() {
    let frames = 400;
    let dir = workspace(frames, 96);
    let out = dir.path().join("out");
    let sweep = dir.path().join("orbit.toml");
    let status = interrupt_mid_batch(&out, &sweep, "-KILL", 5);
    assert!(!status.success());
    let done_before: BTreeSet<String> = outputs(&out)
        .into_iter()
        .filter(|n| !n.starts_with('.'))
        .collect();
    assert!(
        done_before.len() < frames,
        "the batch finished before the kill"
    );
    assert_all_complete_ignoring_hidden(&out);

    let json = dir.path().join("manifest.json");
    let output = resume(&sweep, &out, &json);
    assert!(output.status.success(), "{}", stderr(&output));
    let manifest = manifest(&json);
    let written = statuses(&manifest, "written");
    let skipped = statuses(&manifest, "skipped");
    assert_eq!(
        skipped, done_before,
        "resume skips exactly the finished frames"
    );
    assert_eq!(written.len() + skipped.len(), frames);
    assert!(written.is_disjoint(&skipped));
    // The killed run's temporary files are gone, and every frame is a complete image.
    assert_eq!(
        outputs(&out).len(),
        frames,
        "{:?}",
        outputs(&out)
            .iter()
            .filter(|n| n.starts_with('.'))
            .collect::<Vec<_>>()
    );
    assert_all_complete(&out);
}

fn assert_all_complete_ignoring_hidden(dir: &Path) {
    for name in outputs(dir).into_iter().filter(|n| !n.starts_with('.')) {
        assert!(
            image::open(dir.join(&name)).is_ok(),
            "{name} is partial or corrupt"
        );
    }
}

#[test]
fn ctrl_c_stops_after_the_frames_in_flight() {
    let frames = 400;
    let dir = workspace(frames, 96);
    let out = dir.path().join("out");
    let status = interrupt_mid_batch(&out, &dir.path().join("orbit.toml"), "-INT", 3);
    assert_eq!(status.code(), Some(1), "a stopped batch exits non-zero");
    let written = outputs(&out);
    assert!(written.len() < frames, "stopped early");
    // A clean stop leaves no temporary file at all.
    assert_all_complete(&out);
}

#[test]
fn shards_are_disjoint_and_cover_the_batch() {
    let dir = workspace(10, 24);
    let out = dir.path().join("out");
    let inputs = [dir.path().join("scene.toml"), dir.path().join("orbit.toml")];
    let mut union = BTreeSet::new();
    for k in 0..3 {
        let json = dir.path().join(format!("shard{k}.json"));
        let mut command = illum();
        command
            .arg("batch")
            .args(&inputs)
            .arg("--out")
            .arg(&out)
            .arg("--json")
            .arg(&json);
        // Shard 1 comes from Slurm's variables, the others from --shard.
        if k == 1 {
            command
                .env("SLURM_ARRAY_TASK_ID", "1")
                .env("SLURM_ARRAY_TASK_COUNT", "3");
        } else {
            command.arg("--shard").arg(format!("{k}/3"));
        }
        let output = run(&mut command);
        assert!(output.status.success(), "{}", stderr(&output));
        let written = statuses(&manifest(&json), "written");
        assert!(
            union.is_disjoint(&written),
            "shard {k} overlaps: {written:?}"
        );
        union.extend(written);
    }
    assert_eq!(union.len(), 11);
    assert_eq!(union, outputs(&out));
    // Three processes' shards together: each image the single render of its scene.
    assert_same_as_single_renders(&inputs, &out);
    // Kubernetes Indexed Jobs: JOB_COMPLETION_INDEX with the count given.
    let json = dir.path().join("k8s.json");
    let output = run(illum()
        .arg("batch")
        .args(&inputs)
        .arg("--out")
        .arg(dir.path().join("k8s"))
        .arg("--json")
        .arg(&json)
        .env("JOB_COMPLETION_INDEX", "2")
        .env("ILLUM_SHARD_COUNT", "3"));
    assert!(output.status.success(), "{}", stderr(&output));
    let k8s: Vec<PathBuf> = statuses(&manifest(&json), "written")
        .into_iter()
        .map(PathBuf::from)
        .collect();
    let shard2 = statuses(&manifest(&dir.path().join("shard2.json")), "written");
    assert_eq!(
        k8s.iter()
            .map(|p| p.display().to_string())
            .collect::<BTreeSet<_>>(),
        shard2
    );
}
