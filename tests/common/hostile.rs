//! Hostile inputs built by the test, one per class of issue 19 (docs/untrusted-input.md): special
//! files and links in every place a file is referenced, escapes from a confinement folder, reads
//! past a declared length, amplification (shared accessors, many placements of one mesh, decoded
//! and drawn budgets), batch plans of a billion frames, long sweeps and OBJ files of many groups,
//! values that overflow f32, and inputs whose messages would be megabytes. Each case says what it
//! must give: a refusal whose message holds some words, or a scene that loads (and what it holds).
//! tests/fuzz_import.rs runs them under its watchdog and its heap meter.

#![allow(dead_code)] // used by tests/fuzz_import.rs only

use std::path::{Path, PathBuf};

use illum::batch::{default_ext, plan_with, PlanOptions, Shard};
use illum::input::ReadPolicy;
use illum::scene::{Budgets, Scene, SceneLoader};
use serde_json::json;

use super::gltf_writer::Gltf;

/// What a case must give.
pub enum Expect {
    /// An error whose message holds every one of these, and is at most `max_len` bytes.
    Refused(&'static [&'static str], usize),
    /// Success; the check returns what is wrong, if anything.
    Loads(fn(&Outcome) -> Option<String>),
}

/// What a case produced.
pub enum Outcome {
    Scene(Box<Scene>),
    /// A batch plan: its jobs, and a shard's share walked whole.
    Plan {
        jobs: usize,
        walked: usize,
    },
}

/// How a case runs in its folder: the bytes of input it declares (for the heap allowance), and
/// what it gave.
pub type Run = Box<dyn Fn(&Path) -> (usize, Result<Outcome, String>)>;

/// One case: a name, the bytes of input it writes (for the heap allowance), how to run it in its
/// folder, and what it must give.
pub struct Case {
    pub name: &'static str,
    pub run: Run,
    pub expect: Expect,
}

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> usize {
    let path = dir.join(name);
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).expect("folder");
    }
    std::fs::write(&path, bytes.as_ref()).expect("write case file");
    bytes.as_ref().len()
}

fn fifo(path: &Path) {
    let c = std::ffi::CString::new(path.to_str().expect("UTF-8 path")).expect("path");
    // SAFETY: `c` is a NUL-terminated path that outlives the call.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0, "mkfifo");
}

fn link(target: &str, at: &Path) {
    std::os::unix::fs::symlink(target, at).expect("symlink");
}

fn load(path: &Path, loader: &mut SceneLoader) -> Result<Outcome, String> {
    loader
        .load(path)
        .map(|s| Outcome::Scene(Box::new(s)))
        .map_err(|e| e.to_string())
}

/// A one-triangle glTF document whose buffer is `uri`.
fn triangle(uri: &str) -> String {
    json!({
        "asset": {"version": "2.0"},
        "buffers": [{"uri": uri, "byteLength": 36}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 0]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
        "scene": 0
    })
    .to_string()
}

const TRIANGLE_BIN: [f32; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];

fn triangle_bin() -> Vec<u8> {
    TRIANGLE_BIN.iter().flat_map(|c| c.to_le_bytes()).collect()
}

const LIGHT: &str = "[[lights]]\ntype = \"directional\"\ndirection = [-1, -1, -1]\n";
const OBJ_TRIANGLE: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

/// A glTF model file at `name` with one buffer file, loaded with the default loader.
fn gltf_with_buffer(uri: &'static str, prepare: fn(&Path)) -> Run {
    Box::new(move |dir| {
        prepare(dir);
        let bytes = write(dir, "m.gltf", triangle(uri));
        (bytes, load(&dir.join("m.gltf"), &mut SceneLoader::new()))
    })
}

/// A grid of `n` x `n` quads: positions and indices.
fn grid(n: u32) -> (Vec<[f32; 3]>, Vec<u32>) {
    let positions = (0..=n)
        .flat_map(|y| (0..=n).map(move |x| [x as f32 / n as f32, y as f32 / n as f32, 0.0]))
        .collect();
    let indices = (0..n)
        .flat_map(|y| {
            (0..n).flat_map(move |x| {
                let a = y * (n + 1) + x;
                [a, a + 1, a + n + 2, a, a + n + 2, a + n + 1]
            })
        })
        .collect();
    (positions, indices)
}

fn scene_of(outcome: &Outcome) -> Option<&Scene> {
    match outcome {
        Outcome::Scene(s) => Some(s),
        Outcome::Plan { .. } => None,
    }
}

/// `count` sweep files of `frames` frames each over one base, as a glob.
fn sweeps(dir: &Path, count: usize, frames: usize) -> (usize, String) {
    let mut bytes = write(dir, "base.toml", "[[objects]]\nmesh = \"sphere\"\n");
    for i in 0..count {
        let text = format!("[sweep]\nbase = \"../base.toml\"\nframes = {frames}\n");
        bytes += write(dir, &format!("s/s{i:05}.toml"), text);
    }
    (bytes, dir.join("s/*.toml").display().to_string())
}

pub fn cases() -> Vec<Case> {
    let mut cases = vec![
        // Special files, wherever a file is referenced.
        Case {
            name: "buffer uri ../../dev/zero",
            run: gltf_with_buffer("../../../../../../../../../../dev/zero", |_| {}),
            expect: Expect::Refused(
                &[
                    "buffers[0].uri",
                    "is a character device",
                    "not a regular file",
                ],
                300,
            ),
        },
        Case {
            name: "buffer symlink to /dev/zero",
            run: gltf_with_buffer("b.bin", |dir| link("/dev/zero", &dir.join("b.bin"))),
            expect: Expect::Refused(&["buffers[0].uri", "b.bin", "is a character device"], 300),
        },
        Case {
            name: "buffer symlink to /dev/urandom",
            run: gltf_with_buffer("b.bin", |dir| link("/dev/urandom", &dir.join("b.bin"))),
            expect: Expect::Refused(&["buffers[0].uri", "is a character device"], 300),
        },
        Case {
            name: "buffer is a FIFO",
            run: gltf_with_buffer("b.bin", |dir| fifo(&dir.join("b.bin"))),
            expect: Expect::Refused(&["buffers[0].uri", "is a FIFO (named pipe)"], 300),
        },
        Case {
            name: "buffer is a folder",
            run: gltf_with_buffer("b.bin", |dir| {
                std::fs::create_dir(dir.join("b.bin")).expect("dir")
            }),
            expect: Expect::Refused(&["buffers[0].uri", "is a folder"], 300),
        },
        Case {
            name: "buffer file longer than byteLength: only byteLength read",
            run: Box::new(|dir| {
                // 32 MiB past the declared 36 bytes (a sparse tail, so that writing it takes no
                // heap): reading them would show on the heap meter, whose allowance counts only
                // the bytes the file declares.
                write(dir, "b.bin", triangle_bin());
                let file = std::fs::OpenOptions::new()
                    .write(true)
                    .open(dir.join("b.bin"))
                    .expect("open");
                file.set_len(36 + (32 << 20)).expect("extend");
                let bytes = write(dir, "m.gltf", triangle("b.bin")) + 36;
                (bytes, load(&dir.join("m.gltf"), &mut SceneLoader::new()))
            }),
            expect: Expect::Loads(|o| {
                let s = scene_of(o)?;
                (s.meshes[0].positions.len() != 3).then(|| "not the triangle".into())
            }),
        },
        Case {
            name: "mesh = \"/dev/zero\"",
            run: Box::new(|dir| {
                let bytes = write(
                    dir,
                    "s.toml",
                    format!("[[objects]]\nmesh = \"/dev/zero\"\n{LIGHT}"),
                );
                (bytes, load(&dir.join("s.toml"), &mut SceneLoader::new()))
            }),
            expect: Expect::Refused(
                &["objects[0].mesh", "/dev/zero", "is a character device"],
                300,
            ),
        },
        Case {
            name: "mesh is a FIFO",
            run: Box::new(|dir| {
                fifo(&dir.join("m.obj"));
                let bytes = write(
                    dir,
                    "s.toml",
                    format!("[[objects]]\nmesh = \"m.obj\"\n{LIGHT}"),
                );
                (bytes, load(&dir.join("s.toml"), &mut SceneLoader::new()))
            }),
            expect: Expect::Refused(&["objects[0].mesh", "is a FIFO"], 400),
        },
        Case {
            name: "include = a GLB whose buffer links to /dev/zero",
            run: Box::new(|dir| {
                link("/dev/zero", &dir.join("b.bin"));
                let mut bytes = write(dir, "m.gltf", triangle("b.bin"));
                bytes += write(dir, "s.toml", format!("include = \"m.gltf\"\n{LIGHT}"));
                (bytes, load(&dir.join("s.toml"), &mut SceneLoader::new()))
            }),
            expect: Expect::Refused(&["include", "buffers[0].uri", "is a character device"], 400),
        },
        Case {
            name: "mtllib /dev/zero",
            run: Box::new(|dir| {
                let bytes = write(dir, "m.obj", format!("mtllib /dev/zero\n{OBJ_TRIANGLE}"));
                (bytes, load(&dir.join("m.obj"), &mut SceneLoader::new()))
            }),
            expect: Expect::Refused(
                &["m.obj", "mtllib", "/dev/zero", "is a character device"],
                300,
            ),
        },
        Case {
            name: "MTL is a FIFO",
            run: Box::new(|dir| {
                fifo(&dir.join("m.mtl"));
                let bytes = write(dir, "m.obj", format!("mtllib m.mtl\n{OBJ_TRIANGLE}"));
                (bytes, load(&dir.join("m.obj"), &mut SceneLoader::new()))
            }),
            expect: Expect::Refused(&["mtllib", "m.mtl", "is a FIFO"], 300),
        },
        Case {
            name: "a missing MTL stays a warning",
            run: Box::new(|dir| {
                let bytes = write(dir, "m.obj", format!("mtllib gone.mtl\n{OBJ_TRIANGLE}"));
                (bytes, load(&dir.join("m.obj"), &mut SceneLoader::new()))
            }),
            expect: Expect::Loads(|o| {
                let s = scene_of(o)?;
                (!s.warnings.iter().any(|w| w.message.contains("gone.mtl")))
                    .then(|| "no warning for the missing MTL".into())
            }),
        },
        Case {
            name: "the scene file is a FIFO",
            run: Box::new(|dir| {
                fifo(&dir.join("s.toml"));
                (0, load(&dir.join("s.toml"), &mut SceneLoader::new()))
            }),
            expect: Expect::Refused(&["s.toml", "is a FIFO"], 200),
        },
        Case {
            name: "a batch input is a FIFO",
            run: Box::new(|dir| {
                fifo(&dir.join("a.toml"));
                let inputs = [dir.join("a.toml").display().to_string()];
                let planned = plan_with(
                    &inputs,
                    &dir.join("out"),
                    default_ext,
                    &PlanOptions::default(),
                );
                (
                    0,
                    planned
                        .map(|b| Outcome::Plan {
                            jobs: b.len(),
                            walked: 0,
                        })
                        .map_err(|e| e.to_string()),
                )
            }),
            expect: Expect::Refused(&["a.toml", "is a FIFO"], 200),
        },
        Case {
            name: "a texture map that is a FIFO",
            run: Box::new(|dir| {
                fifo(&dir.join("albedo.png"));
                let text = format!(
                    "[materials.m]\ndiffuse_map = \"albedo.png\"\n[[objects]]\nmesh = \"sphere\"\n\
                     material = \"m\"\n{LIGHT}"
                );
                let bytes = write(dir, "s.toml", text);
                (bytes, load(&dir.join("s.toml"), &mut SceneLoader::new()))
            }),
            expect: Expect::Refused(&["albedo.png", "is a FIFO (named pipe)"], 400),
        },
        Case {
            name: "--confine: a texture map outside the folder",
            run: Box::new(|dir| {
                let mut bytes = write(dir, "albedo.png", b"not read");
                let text = format!(
                    "[materials.m]\ndiffuse_map = \"../albedo.png\"\n[[objects]]\nmesh = \"sphere\"\n\
                     material = \"m\"\n{LIGHT}"
                );
                bytes += write(dir, "up/s.toml", text);
                let policy = ReadPolicy::new().confined(&dir.join("up")).expect("folder");
                (
                    bytes,
                    load(
                        &dir.join("up/s.toml"),
                        &mut SceneLoader::with_policy(policy),
                    ),
                )
            }),
            expect: Expect::Refused(&["albedo.png", "outside the confinement folder"], 400),
        },
        // Confinement.
        Case {
            name: "--confine: ../secret.bin",
            run: Box::new(|dir| {
                let mut bytes = write(dir, "secret.bin", triangle_bin());
                bytes += write(dir, "up/m.gltf", triangle("../secret.bin"));
                let policy = ReadPolicy::new().confined(&dir.join("up")).expect("folder");
                (
                    bytes,
                    load(
                        &dir.join("up/m.gltf"),
                        &mut SceneLoader::with_policy(policy),
                    ),
                )
            }),
            expect: Expect::Refused(
                &[
                    "buffers[0].uri",
                    "outside the confinement folder",
                    "--confine",
                ],
                400,
            ),
        },
        Case {
            name: "--confine: a symlink out of the folder",
            run: Box::new(|dir| {
                let mut bytes = write(dir, "secret.bin", triangle_bin());
                bytes += write(dir, "up/m.gltf", triangle("b.bin"));
                link("../secret.bin", &dir.join("up/b.bin"));
                let policy = ReadPolicy::new().confined(&dir.join("up")).expect("folder");
                (
                    bytes,
                    load(
                        &dir.join("up/m.gltf"),
                        &mut SceneLoader::with_policy(policy),
                    ),
                )
            }),
            expect: Expect::Refused(&["buffers[0].uri", "outside the confinement folder"], 400),
        },
        Case {
            name: "--confine: a scene naming a mesh outside",
            run: Box::new(|dir| {
                let mut bytes = write(dir, "m.obj", OBJ_TRIANGLE);
                bytes += write(
                    dir,
                    "up/s.toml",
                    format!("[[objects]]\nmesh = \"../m.obj\"\n{LIGHT}"),
                );
                let policy = ReadPolicy::new().confined(&dir.join("up")).expect("folder");
                (
                    bytes,
                    load(
                        &dir.join("up/s.toml"),
                        &mut SceneLoader::with_policy(policy),
                    ),
                )
            }),
            expect: Expect::Refused(&["objects[0].mesh", "outside the confinement folder"], 400),
        },
        Case {
            name: "--confine: links inside the folder load",
            run: Box::new(|dir| {
                let mut bytes = write(dir, "up/data/b.bin", triangle_bin());
                bytes += write(dir, "up/m.gltf", triangle("b.bin"));
                link("data/b.bin", &dir.join("up/b.bin"));
                let policy = ReadPolicy::new().confined(&dir.join("up")).expect("folder");
                (
                    bytes,
                    load(
                        &dir.join("up/m.gltf"),
                        &mut SceneLoader::with_policy(policy),
                    ),
                )
            }),
            expect: Expect::Loads(|o| {
                scene_of(o).and_then(|s| (s.meshes.len() != 1).then(|| "no mesh".into()))
            }),
        },
        Case {
            name: "--max-file-bytes: a buffer over the budget",
            run: Box::new(|dir| {
                let mut doc: serde_json::Value =
                    serde_json::from_str(&triangle("b.bin")).expect("JSON");
                doc["buffers"][0]["byteLength"] = json!(2000);
                let mut bin = triangle_bin();
                bin.resize(2000, 0);
                let bytes = write(dir, "m.gltf", doc.to_string()) + write(dir, "b.bin", bin);
                let policy = ReadPolicy::new().with_max_file_bytes(1000);
                (
                    bytes,
                    load(&dir.join("m.gltf"), &mut SceneLoader::with_policy(policy)),
                )
            }),
            expect: Expect::Refused(
                &[
                    "buffers[0].uri",
                    "2000 bytes to read exceed the budget of 1000",
                    "--max-file-bytes",
                ],
                300,
            ),
        },
        // Amplification.
        Case {
            name: "2,000 primitives share one 1,681-vertex accessor: one copy of the vertices",
            run: Box::new(|dir| {
                let mut g = Gltf::new();
                let (positions, indices) = grid(40);
                let p = g.vec3(&positions);
                // Each primitive draws two triangles of the shared vertices, by its own indices.
                let primitives: Vec<serde_json::Value> = (0..2000)
                    .map(|k| {
                        let quad = &indices[(k % 1600) * 6..(k % 1600) * 6 + 6];
                        let i = g.indices(quad, 5125);
                        json!({"attributes": {"POSITION": p, "NORMAL": p}, "indices": i})
                    })
                    .collect();
                let mesh = g.add("meshes", json!({ "primitives": primitives }));
                let node = g.node(json!({"mesh": mesh}));
                g.scene(&[node]);
                let bytes = write(dir, "m.glb", g.glb());
                (bytes, load(&dir.join("m.glb"), &mut SceneLoader::new()))
            }),
            expect: Expect::Loads(|o| {
                let s = scene_of(o)?;
                let m = &s.meshes[0];
                (m.positions.len() != 41 * 41 || m.parts.len() != 2000 || m.indices.len() != 12_000)
                    .then(|| format!("{} vertices, {} parts", m.positions.len(), m.parts.len()))
            }),
        },
        Case {
            name: "20,000 primitives share one 65,536-index accessor: refused before decoding",
            run: Box::new(|dir| {
                let mut g = Gltf::new();
                let (positions, indices) = grid(105);
                let p = g.vec3(&positions);
                let i = g.indices(&indices[..65_535], 5125);
                let primitive = json!({"attributes": {"POSITION": p}, "indices": i});
                let mesh = g.add("meshes", json!({"primitives": vec![primitive; 20_000]}));
                let node = g.node(json!({"mesh": mesh}));
                g.scene(&[node]);
                let bytes = write(dir, "m.glb", g.glb());
                (bytes, load(&dir.join("m.glb"), &mut SceneLoader::new()))
            }),
            expect: Expect::Refused(&["declares 436900000 triangles", "--max-triangles"], 300),
        },
        Case {
            name: "one mesh under 200,000 nodes: refused before decoding",
            run: Box::new(|dir| {
                let mut g = Gltf::new();
                let (positions, indices) = grid(100);
                let p = g.vec3(&positions);
                let i = g.indices(&indices, 5125);
                let mesh = g.add(
                    "meshes",
                    json!({"primitives": [{"attributes": {"POSITION": p}, "indices": i}]}),
                );
                let nodes: Vec<usize> = (0..200_000)
                    .map(|k| g.node(json!({"mesh": mesh, "translation": [k % 1000, k / 1000, 0]})))
                    .collect();
                g.scene(&nodes);
                let bytes = write(dir, "m.glb", g.glb());
                (bytes, load(&dir.join("m.glb"), &mut SceneLoader::new()))
            }),
            expect: Expect::Refused(
                &[
                    "declares 4000000000 triangles",
                    "200000 mesh placements",
                    "--max-triangles",
                ],
                300,
            ),
        },
        Case {
            name: "--max-decoded-bytes: a mesh over the budget",
            run: Box::new(|dir| {
                let mut g = Gltf::new();
                let (positions, indices) = grid(60);
                let p = g.vec3(&positions);
                let i = g.indices(&indices, 5125);
                let mesh = g.add(
                    "meshes",
                    json!({"primitives": [{"attributes": {"POSITION": p}, "indices": i}]}),
                );
                let node = g.node(json!({"mesh": mesh}));
                g.scene(&[node]);
                let bytes = write(dir, "m.glb", g.glb());
                let budgets = Budgets {
                    max_decoded_bytes: 64 << 10,
                    ..Budgets::default()
                };
                (
                    bytes,
                    load(
                        &dir.join("m.glb"),
                        &mut SceneLoader::new().with_budgets(budgets),
                    ),
                )
            }),
            expect: Expect::Refused(
                &["65536 bytes of mesh data per file", "--max-decoded-bytes"],
                300,
            ),
        },
        Case {
            name: "--max-triangles: a scene placing a mesh too often",
            run: Box::new(|dir| {
                let objects = "[[objects]]\nmesh = \"sphere\"\n".repeat(20);
                let bytes = write(dir, "s.toml", format!("{objects}{LIGHT}"));
                let budgets = Budgets {
                    max_triangles: 50_000,
                    ..Budgets::default()
                };
                (
                    bytes,
                    load(
                        &dir.join("s.toml"),
                        &mut SceneLoader::new().with_budgets(budgets),
                    ),
                )
            }),
            expect: Expect::Refused(
                &[
                    "s.toml: objects:",
                    "triangles drawn per frame",
                    "20 objects",
                    "--max-triangles",
                ],
                300,
            ),
        },
        Case {
            name: "OBJ of 40,000 o groups loads",
            run: Box::new(|dir| {
                let text: String = (0..40_000)
                    .map(|g| {
                        format!(
                            "o g{g}\nv {g} 0 0\nv {} 0 0\nv {g} 1 0\nf -3 -2 -1\n",
                            g + 1
                        )
                    })
                    .collect();
                let bytes = write(dir, "m.obj", text);
                (bytes, load(&dir.join("m.obj"), &mut SceneLoader::new()))
            }),
            expect: Expect::Loads(|o| {
                let s = scene_of(o)?;
                (s.meshes[0].parts.len() != 40_000).then(|| "not 40,000 parts".into())
            }),
        },
        // Batch planning.
        Case {
            name: "100 sweeps of 100,000 frames: refused by the frame budget",
            run: Box::new(|dir| {
                let (bytes, glob) = sweeps(dir, 100, 100_000);
                let planned = plan_with(
                    &[glob],
                    &dir.join("out"),
                    default_ext,
                    &PlanOptions::default(),
                );
                (
                    bytes,
                    planned
                        .map(|b| Outcome::Plan {
                            jobs: b.len(),
                            walked: 0,
                        })
                        .map_err(|e| e.to_string()),
                )
            }),
            expect: Expect::Refused(
                &[
                    "s00010.toml",
                    "brings the batch to 1100000 frames",
                    "--max-frames",
                ],
                300,
            ),
        },
        Case {
            name: "1e7 frames planned in the memory of their inputs; a shard of 1e6 walked",
            run: Box::new(|dir| {
                let (bytes, glob) = sweeps(dir, 100, 100_000);
                let shard = Shard {
                    index: 3,
                    count: 10,
                };
                let options = PlanOptions {
                    shard,
                    max_frames: Some(1_000_000),
                    ..PlanOptions::default()
                };
                let planned = plan_with(&[glob], &dir.join("out"), default_ext, &options);
                let outcome = planned.map(|b| Outcome::Plan {
                    jobs: b.len(),
                    walked: b.shard_jobs(shard).count(),
                });
                (bytes, outcome.map_err(|e| e.to_string()))
            }),
            expect: Expect::Loads(|o| match o {
                Outcome::Plan {
                    jobs: 10_000_000,
                    walked: 1_000_000,
                } => None,
                Outcome::Plan { jobs, walked } => Some(format!("{jobs} jobs, {walked} walked")),
                Outcome::Scene(_) => Some("not a plan".into()),
            }),
        },
        Case {
            name: "a sweep of 20,000 vary entries parses",
            run: Box::new(|dir| {
                let mut bytes = write(dir, "base.toml", "[[objects]]\nmesh = \"sphere\"\n");
                let mut text = String::from("[sweep]\nbase = \"base.toml\"\nframes = 2\n");
                for i in 0..20_000 {
                    text.push_str(&format!(
                        "[[sweep.vary]]\nkey = \"materials.m{i}.shininess\"\nvalues = [{i}]\n"
                    ));
                }
                bytes += write(dir, "s.toml", text);
                let inputs = [dir.join("s.toml").display().to_string()];
                let planned = plan_with(
                    &inputs,
                    &dir.join("out"),
                    default_ext,
                    &PlanOptions::default(),
                );
                (
                    bytes,
                    planned
                        .map(|b| Outcome::Plan {
                            jobs: b.len(),
                            walked: 0,
                        })
                        .map_err(|e| e.to_string()),
                )
            }),
            expect: Expect::Loads(|o| match o {
                Outcome::Plan { jobs: 2, .. } => None,
                _ => Some("not a 2-frame plan".into()),
            }),
        },
    ];
    cases.extend(finite_cases());
    cases.extend(message_cases());
    cases
}

/// A scene file of `text`, loaded.
fn scene_text(text: String) -> Run {
    Box::new(move |dir| {
        let bytes = write(dir, "s.toml", &text);
        (bytes, load(&dir.join("s.toml"), &mut SceneLoader::new()))
    })
}

fn finite_cases() -> Vec<Case> {
    let sphere = "[[objects]]\nmesh = \"sphere\"\n";
    vec![
        Case {
            name: "light colour 1e300",
            run: scene_text(format!("{sphere}[[lights]]\ntype = \"directional\"\ncolor = [1e300, 1, 1]\n")),
            expect: Expect::Refused(&["lights[0].color", "[1e300, 1, 1]", "not finite once rounded to f32"], 300),
        },
        Case {
            name: "attenuation [1e-300, 0, 0]",
            run: scene_text(format!("{sphere}[[lights]]\ntype = \"point\"\nposition = [0, 0, 3]\nattenuation = [1e-300, 0, 0]\n")),
            expect: Expect::Refused(&["lights[0].attenuation", "k_c = 1e-300 rounds to 0", "1/attenuation"], 400),
        },
        Case {
            name: "a light bright past f32 through 1/k_c",
            run: scene_text(format!("{sphere}[[lights]]\ntype = \"point\"\nposition = [0, 0, 3]\ncolor = [1e20, 1e20, 1e20]\nattenuation = [1e-20, 0, 0]\n")),
            expect: Expect::Refused(&["lights[0].color", "reaches 1e40 (colour / k_c)", "f32 range"], 400),
        },
        Case {
            name: "lights each finite, together past f32",
            run: scene_text(format!("{sphere}{}", "[[lights]]\ntype = \"directional\"\ncolor = [2e38, 2e38, 2e38]\n".repeat(3))),
            expect: Expect::Refused(&["s.toml: lights:", "the 3 lights together", "f32 range"], 400),
        },
        Case {
            name: "a material over f32",
            run: scene_text(format!("[materials.hot]\nemission = [1e39, 0, 0]\n[[objects]]\nmesh = \"sphere\"\nmaterial = \"hot\"\n{LIGHT}")),
            expect: Expect::Refused(&["materials.hot.emission", "not finite once rounded to f32"], 300),
        },
        Case {
            name: "background over f32",
            run: scene_text(format!("[image]\nbackground = [0, 1e39, 0]\n{sphere}{LIGHT}")),
            expect: Expect::Refused(&["image.background", "not finite once rounded to f32"], 300),
        },
        Case {
            name: "a scale whose normal matrix overflows f32",
            run: scene_text(format!("[[objects]]\nmesh = \"sphere\"\nscale = 1e-39\n{LIGHT}")),
            expect: Expect::Refused(&["objects (sphere, object 0 of the scene)", "scale is too small or too large"], 300),
        },
        Case {
            name: "an object 1e20 from the camera",
            run: scene_text(format!("[[objects]]\nmesh = \"sphere\"\ntranslate = [0, 0, -1e20]\n{LIGHT}")),
            expect: Expect::Refused(&["objects (sphere, object 0 of the scene)", "beyond 1e18 of the camera"], 400),
        },
        Case {
            name: "OBJ coordinates of +-3e38 with the auto camera",
            run: Box::new(|dir| {
                let bytes = write(dir, "m.obj", "v -3e38 -3e38 0\nv 3e38 -3e38 0\nv 0 3e38 0\nf 1 2 3\n");
                (bytes, load(&dir.join("m.obj"), &mut SceneLoader::new()))
            }),
            expect: Expect::Refused(&["m.obj: camera:", "too large for the auto camera", "1e18"], 400),
        },
        Case {
            name: "glTF light colour x intensity over f32",
            run: Box::new(|dir| {
                let mut g = super::gltf_fixtures::cube_flat();
                let light = g.light(json!({"type": "directional", "color": [1e30, 1e30, 1e30], "intensity": 1e30}));
                let node = g.node(json!({"extensions": {"KHR_lights_punctual": {"light": light}}}));
                let first = g.doc["scenes"][0]["nodes"][0].clone();
                g.doc["scenes"][0]["nodes"] = json!([first, node]);
                let bytes = write(dir, "m.glb", g.glb());
                (bytes, load(&dir.join("m.glb"), &mut SceneLoader::new()))
            }),
            expect: Expect::Refused(&["extensions.KHR_lights_punctual.lights[0]", "times intensity", "f32"], 300),
        },
        Case {
            name: "bright but finite lights load",
            run: scene_text(format!("{sphere}[[lights]]\ntype = \"point\"\nposition = [0, 0, 3]\ncolor = [1e30, 1e30, 1e30]\n")),
            expect: Expect::Loads(|o| scene_of(o).and_then(|s| (s.lights[0].color.x != 1e30).then(|| "colour changed".into()))),
        },
    ]
}

fn message_cases() -> Vec<Case> {
    vec![
        Case {
            // Found by fuzz/'s glTF target: the gltf crate's validation indexed the accessors
            // with POSITION unchecked, and panicked.
            name: "POSITION naming an accessor that does not exist",
            run: Box::new(|dir| {
                let mut doc: serde_json::Value =
                    serde_json::from_str(&triangle("b.bin")).expect("JSON");
                doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(7);
                let bytes =
                    write(dir, "b.bin", triangle_bin()) + write(dir, "m.gltf", doc.to_string());
                (bytes, load(&dir.join("m.gltf"), &mut SceneLoader::new()))
            }),
            expect: Expect::Refused(
                &[
                    "meshes[0].primitives[0].attributes.POSITION",
                    "accessors[7] does not exist",
                ],
                300,
            ),
        },
        Case {
            name: "a 100,000-node cycle is a short message",
            run: Box::new(|dir| {
                let mut doc: serde_json::Value =
                    serde_json::from_str(&triangle("b.bin")).expect("JSON");
                let n = 100_000;
                let mut nodes: Vec<serde_json::Value> =
                    (0..n).map(|i| json!({"children": [(i + 1) % n]})).collect();
                nodes.push(json!({"mesh": 0}));
                doc["nodes"] = json!(nodes);
                doc["scenes"] = json!([{"nodes": [n]}]);
                let bytes =
                    write(dir, "b.bin", triangle_bin()) + write(dir, "m.gltf", doc.to_string());
                (bytes, load(&dir.join("m.gltf"), &mut SceneLoader::new()))
            }),
            expect: Expect::Refused(&["a cycle of 100000 node(s)", "more -> nodes["], 300),
        },
        Case {
            name: "a TOML parse error on a 0.6 MB line is a short message",
            run: scene_text(format!("[camera]\neye = [{}@]\n", "1, ".repeat(200_000))),
            expect: Expect::Refused(&["TOML parse error at line 2, column 600008", "…"], 400),
        },
        Case {
            name: "a JSON type error quoting a 0.5 MB string is a short message",
            run: Box::new(|dir| {
                let text = format!("{{\"camera\": {{\"fov_y\": \"{}\"}}}}", "x".repeat(500_000));
                let bytes = write(dir, "s.json", text);
                (bytes, load(&dir.join("s.json"), &mut SceneLoader::new()))
            }),
            expect: Expect::Refused(
                &["s.json", "JSON parse error at line 1", "invalid type"],
                600,
            ),
        },
    ]
}

/// Runs `case` in `dir`: what it read and what it gave, checked against what it must give.
pub fn check(case: &Case, dir: &Path) -> (usize, Result<(), String>) {
    let (bytes, outcome) = (case.run)(dir);
    let verdict = match (&case.expect, outcome) {
        (Expect::Refused(needles, max), Err(message)) => {
            let missing: Vec<&&str> = needles.iter().filter(|n| !message.contains(**n)).collect();
            if !missing.is_empty() {
                Err(format!("the message lacks {missing:?}: {message}"))
            } else if message.len() > *max {
                Err(format!(
                    "a message of {} bytes (at most {max}): {message}",
                    message.len()
                ))
            } else {
                Ok(())
            }
        }
        (Expect::Refused(..), Ok(_)) => Err("loaded; it must be refused".into()),
        (Expect::Loads(check), Ok(outcome)) => match check(&outcome) {
            None => Ok(()),
            Some(why) => Err(why),
        },
        (Expect::Loads(_), Err(message)) => Err(format!("refused: {message}")),
    };
    (bytes, verdict)
}

/// A scratch folder per case, under `root`.
pub fn folder(root: &Path, index: usize) -> PathBuf {
    let dir = root.join(format!("hostile-{index}"));
    std::fs::create_dir_all(&dir).expect("case folder");
    dir
}
