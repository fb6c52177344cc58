//! How planning and loading scale with what an input claims (issue 19, docs/untrusted-input.md):
//!
//! - a batch of 10,000 sweep files of 100,000 frames each (1e9 frames), planned with the frame
//!   budget raised: time to plan, to make the first job, and the heap it holds; and a shard of
//!   1e6 of its frames, walked whole;
//! - sweep files of 5,000 to 100,000 `[[sweep.vary]]` entries: parse time per entry;
//! - a sweep frame over a base of 20,000 lights: its scene built from the shared base (the keys
//!   set in place and put back) against a copy of the base, alternated in one run;
//! - OBJ files of 10,000 to 40,000 `o` groups: load and prepare (upload, per-part triangle order)
//!   on the device, time per group.
//!
//! Medians of `rounds` runs; growth is the time per item at the largest size over that at the
//! smallest (1.0 is linear). `cargo bench --bench input_scale`; under `cargo test --all-targets`
//! it runs small sizes once, under the validation layer.

use std::path::Path;
use std::time::{Duration, Instant};

use illum::batch::{default_ext, plan_with, PlanOptions, Shard, Sweep};
use illum::gpu::{Context, ContextOptions};
use illum::render::Renderer;
use illum::scene::{OutputFormat, SceneLoader};

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

fn time<T>(f: impl FnOnce() -> T) -> (Duration, T) {
    let start = Instant::now();
    let out = f();
    (start.elapsed(), out)
}

const SCENE: &str = "[[objects]]\nmesh = \"sphere\"\n[[lights]]\ntype = \"directional\"\n";

/// Planning a batch of `files` sweeps of `frames` frames each.
fn plan_scale(dir: &Path, files: usize, frames: usize, rounds: usize) {
    let sweeps = dir.join("s");
    std::fs::create_dir_all(&sweeps).expect("folder");
    std::fs::write(dir.join("base.toml"), SCENE).expect("base");
    for i in 0..files {
        let text = format!("[sweep]\nbase = \"../base.toml\"\nframes = {frames}\n");
        std::fs::write(sweeps.join(format!("s{i:05}.toml")), text).expect("sweep");
    }
    let inputs = [sweeps.join("*.toml").display().to_string()];
    let out = dir.join("out");
    let whole = PlanOptions {
        max_frames: None,
        ..PlanOptions::default()
    };
    let shard = Shard {
        index: 0,
        count: 1000,
    };
    let (mut planning, mut first, mut walk) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..rounds {
        let (took, batch) = time(|| plan_with(&inputs, &out, default_ext, &whole).expect("plan"));
        planning.push(took.as_secs_f64());
        assert_eq!(batch.len(), files * frames);
        let (took, job) = time(|| batch.shard_jobs(Shard::WHOLE).next());
        first.push(took.as_secs_f64());
        assert_eq!(job.map(|j| j.index), Some(0));
        let (took, count) = time(|| batch.shard_jobs(shard).count());
        walk.push(took.as_secs_f64());
        assert_eq!(count, batch.share(shard));
    }
    let share = shard.share(files * frames);
    println!(
        "plan {files} sweeps x {frames} frames = {} frames: {:.3} s to plan, {:.1} us to the first \
         job; shard {shard} ({share} jobs) walked in {:.3} s ({:.0} ns a job)",
        files * frames,
        median(planning),
        median(first) * 1e6,
        median(walk.clone()),
        median(walk) / share as f64 * 1e9,
    );
}

/// Parsing sweeps of `sizes` vary entries each.
fn vary_scale(dir: &Path, sizes: &[usize], rounds: usize) {
    std::fs::write(dir.join("base.toml"), SCENE).expect("base");
    let mut per_entry = Vec::new();
    for &n in sizes {
        let mut text = String::from("[sweep]\nbase = \"base.toml\"\nframes = 2\n");
        for i in 0..n {
            text.push_str(&format!(
                "[[sweep.vary]]\nkey = \"materials.m{i}.shininess\"\nvalues = [{i}]\n"
            ));
        }
        let path = dir.join(format!("vary{n}.toml"));
        let times: Vec<f64> = (0..rounds)
            .map(|_| {
                let (took, sweep) = time(|| Sweep::from_str(&text, &path).expect("sweep"));
                assert_eq!(sweep.frames(), 2);
                took.as_secs_f64()
            })
            .collect();
        let t = median(times);
        per_entry.push(t / n as f64);
        println!(
            "sweep of {n} vary entries: parsed in {t:.3} s, {:.2} us an entry",
            t / n as f64 * 1e6
        );
    }
    println!(
        "  growth of the time per entry from {} to {} entries: {:.2} (1.0 is linear)",
        sizes[0],
        sizes[sizes.len() - 1],
        per_entry[per_entry.len() - 1] / per_entry[0]
    );
}

/// A frame's scene over a base of `lights` lights: shared base against a copy, alternated.
fn frame_scene(dir: &Path, lights: usize, rounds: usize) {
    let mut base = String::from("[[objects]]\nmesh = \"sphere\"\n");
    for i in 0..lights {
        base.push_str(&format!(
            "[[lights]]\ntype = \"point\"\nposition = [{}, {}, 5]\ncolor = [0.001, 0.001, 0.001]\n",
            i % 100,
            i / 100
        ));
    }
    std::fs::write(dir.join("lights.toml"), base).expect("base");
    let text = "[sweep]\nbase = \"lights.toml\"\nframes = 100\n[[sweep.vary]]\n\
                key = \"image.background\"\nrange = [[0, 0, 0], [1, 1, 1]]\n";
    let sweep = Sweep::from_str(text, &dir.join("s.toml")).expect("sweep");
    let mut loader = SceneLoader::new();
    let (mut shared, mut copied) = (Vec::new(), Vec::new());
    for round in 0..rounds {
        let frame = round % 100;
        let (took, scene) = time(|| sweep.scene(frame, &mut loader).expect("scene"));
        shared.push(took.as_secs_f64());
        let (took, copy) = time(|| {
            let doc = sweep.document(frame).expect("document");
            loader.from_value(doc, sweep.base_path()).expect("scene")
        });
        copied.push(took.as_secs_f64());
        assert_eq!(scene.lights.len(), lights);
        assert_eq!(scene.image.background, copy.image.background);
    }
    let (shared, copied) = (median(shared), median(copied));
    println!(
        "sweep frame over {lights} lights: {:.1} ms from the shared base, {:.1} ms from a copy \
         ({:.2} x)",
        shared * 1e3,
        copied * 1e3,
        shared / copied
    );
}

/// `groups` one-triangle `o` groups.
fn obj_groups(groups: usize) -> String {
    (0..groups)
        .map(|g| {
            let x = g as f64;
            format!(
                "o g{g}\nv {x} 0 0\nv {} 0 0\nv {x} 1 0\nf -3 -2 -1\n",
                x + 1.0
            )
        })
        .collect()
}

/// Loading and preparing OBJ files of `sizes` groups.
fn obj_scale(dir: &Path, sizes: &[usize], rounds: usize, validate: bool) {
    let context = Context::new(&ContextOptions {
        validation: validate,
        device: None,
    })
    .expect("Vulkan");
    let messages = context.validation_messages();
    {
        let mut renderer = Renderer::new(&context).expect("renderer");
        let mut per_group = Vec::new();
        for &n in sizes {
            let path = dir.join(format!("groups{n}.obj"));
            std::fs::write(&path, obj_groups(n)).expect("obj");
            let times: Vec<f64> = (0..rounds)
                .map(|_| {
                    let (took, _) = time(|| {
                        let scene = SceneLoader::new().load(&path).expect("load");
                        assert_eq!(scene.meshes[0].parts.len(), n);
                        renderer
                            .prepare(&scene, OutputFormat::Rgba8)
                            .expect("prepare")
                    });
                    took.as_secs_f64()
                })
                .collect();
            let t = median(times);
            per_group.push(t / n as f64);
            println!(
                "OBJ of {n} groups: loaded and prepared in {t:.3} s, {:.1} us a group",
                t / n as f64 * 1e6
            );
        }
        println!(
            "  growth of the time per group from {} to {} groups: {:.2} (1.0 is linear)",
            sizes[0],
            sizes[sizes.len() - 1],
            per_group[per_group.len() - 1] / per_group[0]
        );
    }
    drop(context);
    assert_eq!(messages.count(), 0, "validation: {:?}", messages.texts());
}

fn main() {
    let full = std::env::args().any(|a| a == "--bench");
    let dir = tempfile::tempdir().expect("temp dir");
    if full {
        plan_scale(&dir.path().join("plan"), 10_000, 100_000, 3);
        vary_scale(dir.path(), &[5_000, 10_000, 20_000, 100_000], 3);
        frame_scene(dir.path(), 20_000, 9);
        obj_scale(dir.path(), &[10_000, 20_000, 40_000], 3, false);
    } else {
        plan_scale(&dir.path().join("plan"), 20, 1_000, 1);
        vary_scale(dir.path(), &[50, 100], 1);
        frame_scene(dir.path(), 50, 2);
        obj_scale(dir.path(), &[50, 100], 1, true);
    }
}
