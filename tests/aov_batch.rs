//! `illum batch` with extra outputs (`image.outputs`, `docs/outputs.md`), through the real binary
//! under the validation layer: a sweep writes every output of every frame, in files named by the
//! template; a SIGKILL mid-batch leaves only complete files, and `--resume` treats a frame as done
//! only when every one of its files exists, so it finishes exactly the rest; the Python example
//! of docs/outputs.md loads a frame's OpenEXR file and overlays its mask.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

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

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// The outputs of every frame, one file each (`aov_files = "separate"`).
const AOVS: [&str; 3] = ["depth.exr", "normal.exr", "object_id.png"];

/// A sweep `orbit.toml` of `frames` frames of a sphere and a cube, each frame writing its colour,
/// depth, normal and object IDs into files of their own.
fn workspace(frames: usize, size: u32) -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temp dir");
    let base = format!(
        "[image]\nwidth = {size}\nheight = {size}\n\
         outputs = [\"color\", \"depth\", \"normal\", \"object_id\"]\n\
         aov_files = \"separate\"\naov_name = \"{{scene}}_{{frame}}_{{aov}}\"\n\
         [[objects]]\nmesh = \"sphere\"\ntranslate = [-0.8, 0, 0]\n\
         [[objects]]\nmesh = \"cube\"\nscale = 0.5\ntranslate = [1, 0, 0]\n\
         [[lights]]\ntype = \"point\"\nposition = [2, 2, 2]\n"
    );
    std::fs::write(dir.path().join("base.toml"), base).expect("base");
    let sweep = format!(
        "[sweep]\nbase = \"base.toml\"\nframes = {frames}\n[[sweep.vary]]\nkey = \"camera.eye\"\n\
         orbit = {{ center = [0, 0, 0], radius = 5, height = 1, turns = 1 }}\n"
    );
    std::fs::write(dir.path().join("orbit.toml"), sweep).expect("sweep");
    dir
}

fn names(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default()
}

/// Every file of frame `frame`: its colour image and its outputs.
fn frame_files(frame: usize) -> Vec<String> {
    let mut files = vec![format!("orbit_{frame:05}.png")];
    files.extend(AOVS.iter().map(|aov| format!("orbit_{frame:05}_{aov}")));
    files
}

/// Every visible file decodes in full: PNGs with `image`, OpenEXR files with `exr`.
fn assert_complete(dir: &Path) {
    for name in names(dir).into_iter().filter(|n| !n.starts_with('.')) {
        let path = dir.join(&name);
        if name.ends_with(".exr") {
            exr::prelude::read_all_flat_layers_from_file(&path)
                .unwrap_or_else(|e| panic!("{name} is partial or corrupt: {e}"));
        } else {
            image::open(&path).unwrap_or_else(|e| panic!("{name} is partial or corrupt: {e}"));
        }
    }
}

fn batch(sweep: &Path, out: &Path) -> Command {
    let mut command = illum();
    command.arg("batch").arg(sweep).arg("--out").arg(out);
    command
}

fn statuses(json: &Path, status: &str) -> BTreeSet<String> {
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(json).expect("manifest")).expect("JSON");
    manifest["frames"]
        .as_array()
        .expect("frames")
        .iter()
        .filter(|f| f["status"] == status)
        .map(|f| {
            let output = PathBuf::from(f["output"].as_str().expect("output"));
            output
                .file_name()
                .expect("name")
                .to_string_lossy()
                .into_owned()
        })
        .collect()
}

#[test]
fn sigkill_then_resume_loses_no_output_and_leaves_no_partial_file() {
    let frames = 300;
    let dir = workspace(frames, 64);
    let out = dir.path().join("out");
    let sweep = dir.path().join("orbit.toml");
    let mut child = batch(&sweep, &out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn illum batch");
    let deadline = Instant::now() + Duration::from_secs(180);
    let colours = |dir: &Path| {
        names(dir)
            .into_iter()
            .filter(|n| !n.starts_with('.') && n.ends_with(".png") && !n.contains("_object_id"))
            .count()
    };
    while colours(&out) < 5 {
        assert!(Instant::now() < deadline, "the batch wrote nothing in time");
        assert!(child.try_wait().expect("poll").is_none(), "ended too soon");
        std::thread::sleep(Duration::from_millis(5));
    }
    let killed = Command::new("kill")
        .arg("-KILL")
        .arg(child.id().to_string())
        .status()
        .expect("kill");
    assert!(killed.success());
    assert!(!child.wait().expect("wait").success());

    let before = names(&out);
    assert_complete(&out);
    // A frame's outputs are written before its colour image: a colour image means all of them.
    let done: BTreeSet<String> = (0..frames)
        .filter(|&f| before.contains(&frame_files(f)[0]))
        .inspect(|&f| {
            for file in frame_files(f) {
                assert!(before.contains(&file), "frame {f} lacks {file}");
            }
        })
        .map(|f| frame_files(f)[0].clone())
        .collect();
    assert!(done.len() < frames, "the batch finished before the kill");
    // A frame whose colour image exists but one of whose outputs is gone is not done.
    let first = done.iter().next().expect("a finished frame").clone();
    let depth = out.join(first.replace(".png", "_depth.exr"));
    std::fs::remove_file(&depth).expect("remove one output");

    let json = dir.path().join("manifest.json");
    let output = batch(&sweep, &out)
        .arg("--resume")
        .arg("--json")
        .arg(&json)
        .output()
        .expect("resume");
    assert!(output.status.success(), "{}", stderr(&output));
    let skipped = statuses(&json, "skipped");
    let written = statuses(&json, "written");
    let mut expected = done.clone();
    expected.remove(&first);
    assert_eq!(
        skipped, expected,
        "resume skips exactly the complete frames"
    );
    assert!(
        written.contains(&first),
        "the frame missing an output is drawn again"
    );
    assert_eq!(skipped.len() + written.len(), frames);

    // Every frame has every file, each complete, and no temporary file is left.
    let after = names(&out);
    let all: BTreeSet<String> = (0..frames).flat_map(frame_files).collect();
    assert_eq!(after, all);
    assert_complete(&out);
}

#[test]
fn layers_hold_every_output_and_the_python_example_reads_them() {
    let dir = workspace(1, 48);
    let base = dir.path().join("base.toml");
    let text = std::fs::read_to_string(&base).expect("base").replace(
        "aov_files = \"separate\"\naov_name = \"{scene}_{frame}_{aov}\"\n",
        "",
    );
    std::fs::write(&base, text).expect("base");
    let out = dir.path().join("out");
    let output = batch(&dir.path().join("orbit.toml"), &out)
        .arg("--aov")
        .arg("position,material_id")
        .output()
        .expect("batch");
    assert!(output.status.success(), "{}", stderr(&output));
    assert_eq!(
        names(&out),
        ["orbit_00000.png", "orbit_00000_aovs.exr"]
            .map(String::from)
            .into()
    );
    let exr = out.join("orbit_00000_aovs.exr");
    let read = exr::prelude::read_all_flat_layers_from_file(&exr).expect("EXR");
    let channels: BTreeSet<String> = read.layer_data[0]
        .channel_data
        .list
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    let expected: BTreeSet<String> = [
        "depth",
        "material_id",
        "normal.X",
        "normal.Y",
        "normal.Z",
        "object_id",
        "position.X",
        "position.Y",
        "position.Z",
    ]
    .map(String::from)
    .into();
    assert_eq!(channels, expected);
    python_example(&exr, &out.join("orbit_00000.png"), dir.path());
}

/// Runs the Python example of docs/outputs.md on a frame (with OpenEXR and numpy from PyPI,
/// installed by scripts/setup.sh into target/tools/python) and checks what it writes.
fn python_example(exr: &Path, color: &Path, dir: &Path) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let doc = std::fs::read_to_string(root.join("docs/outputs.md")).expect("docs/outputs.md");
    let start = doc.find("```python\n").expect("a Python example") + "```python\n".len();
    let end = start + doc[start..].find("```").expect("its end");
    let script = dir.join("overlay.py");
    std::fs::write(&script, &doc[start..end]).expect("script");
    let python = root.join("target/tools/python/bin/python");
    assert!(
        python.exists(),
        "{} is missing: run scripts/setup.sh (it installs OpenEXR and numpy from PyPI there)",
        python.display()
    );
    let overlay = dir.join("overlay.png");
    let output = Command::new(&python)
        .arg(&script)
        .arg(exr)
        .arg(color)
        .arg("1")
        .arg(&overlay)
        .output()
        .expect("python runs");
    assert!(output.status.success(), "{}", stderr(&output));
    // The overlay tints exactly the pixels of object 1 (the sphere) and leaves the others.
    let read = exr::prelude::read_all_flat_layers_from_file(exr).expect("EXR");
    let ids = read.layer_data[0]
        .channel_data
        .list
        .iter()
        .find(|c| c.name.to_string() == "object_id")
        .map(|c| match &c.sample_data {
            exr::prelude::FlatSamples::U32(v) => v.clone(),
            other => panic!("object_id is {other:?}"),
        })
        .expect("object_id");
    let before = image::open(color).expect("colour").to_rgb8();
    let after = image::open(&overlay).expect("overlay").to_rgb8();
    let mut tinted = 0;
    for (i, (a, b)) in after.pixels().zip(before.pixels()).enumerate() {
        if ids[i] == 1 {
            assert_ne!(a, b, "pixel {i} of object 1 is tinted");
            tinted += 1;
        } else {
            assert_eq!(a, b, "pixel {i} outside object 1 is unchanged");
        }
    }
    assert!(tinted > 100, "object 1 covers {tinted} pixels");
}
