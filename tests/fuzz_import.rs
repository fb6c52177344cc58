//! Hostile input, on stable Rust: thousands of seeded mutations of valid TOML scenes, OBJ and MTL
//! files, glTF JSON and GLB files go through parsing and import (`Scene::from_str`,
//! `SceneLoader::load`), in a bounded time. The rule for every input: no panic, no hang, and no
//! allocation proportional to a claimed size rather than to the bytes present — each case's peak
//! heap growth is measured by a counting global allocator and held to a constant plus a multiple of
//! the bytes of the case's files.
//!
//! Mutations: bit flips, bytes overwritten with characters that matter to the formats, inserted,
//! deleted, duplicated and truncated ranges, numbers replaced by extreme ones (TOML, OBJ, MTL), and
//! for glTF a JSON value anywhere in the document replaced by an extreme number, a wrong type or
//! another part of the document; GLB files get the same JSON mutations re-packed, or header and
//! chunk lengths changed. A failing case is saved under target/test-artifacts/fuzz/ with its seed.
//!
//! Then the hostile classes of issue 19, each input built here (tests/common/hostile.rs): special
//! files (devices, FIFOs, folders, links to them) as buffers, meshes, MTL files, includes, scene
//! files and batch inputs; escapes from a confinement folder; reads past a declared length; shared
//! accessors, one mesh under 200,000 nodes and the decoded and drawn budgets; batch plans of 1e7
//! frames, a shard of 1e6 and sweeps of 20,000 keys; OBJ files of 40,000 groups; values that
//! overflow f32; and inputs whose messages used to be megabytes. Each must be refused with its
//! message or load, under the same watchdog and heap meter.
//! This file holds one test so that the allocator counts only its work.

#[path = "common/gltf_fixtures.rs"]
mod gltf_fixtures;
#[path = "common/gltf_writer.rs"]
mod gltf_writer;
#[path = "common/hostile.rs"]
mod hostile;

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

use illum::scene::{Scene, SceneLoader};
use serde_json::{json, Value};

/// Counts live heap bytes and their peak since the last reset.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every method forwards to the system allocator with the caller's arguments; the counters
// are only statistics.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract for `alloc` is passed on unchanged.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let live = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(live, Ordering::Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as for `alloc`.
        unsafe { System.dealloc(ptr, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: as for `alloc`.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            if new_size >= layout.size() {
                let grown = new_size - layout.size();
                let live = LIVE.fetch_add(grown, Ordering::Relaxed) + grown;
                PEAK.fetch_max(live, Ordering::Relaxed);
            } else {
                LIVE.fetch_sub(layout.size() - new_size, Ordering::Relaxed);
            }
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Where the last panic happened, for one the harness does not catch.
static LAST_PANIC: std::sync::Mutex<String> = std::sync::Mutex::new(String::new());

/// Cases per format, and the time all of them may take.
const CASES_PER_FORMAT: u64 = 800;
const TIME_LIMIT: Duration = Duration::from_secs(90);
/// The watchdog's number for hostile case `i` (mutation cases are numbered by their seed).
const HOSTILE: u64 = 0xdead_0000;
/// A case's peak heap growth may be this much plus `BYTES_FACTOR` times its input's bytes.
const BASE_ALLOWANCE: usize = 16 << 20;
const BYTES_FACTOR: usize = 512;

/// xorshift64*: a small, seeded, reproducible generator.
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

const INTERESTING_BYTES: &[u8] = b"\x00\xff\x80-+.eE0123456789%\"[]{},:#/\\\n\r \t=";
const INTERESTING_NUMBERS: &[&str] = &[
    "-1",
    "0",
    "-0",
    "1e39",
    "-1e39",
    "4294967295",
    "4294967296",
    "18446744073709551616",
    "1e-45",
    "NaN",
    "nan",
    "inf",
    "-inf",
    "999999999",
    "2147483647",
    "1e308",
    "0x1p99",
    "3.",
];

/// Byte-level mutations, 1 to 4 of them.
fn mutate_bytes(rng: &mut Rng, input: &[u8]) -> Vec<u8> {
    let mut out = input.to_vec();
    for _ in 0..1 + rng.below(4) {
        if out.is_empty() {
            out.push(*rng.pick(INTERESTING_BYTES));
            continue;
        }
        let at = rng.below(out.len());
        match rng.below(7) {
            0 => out[at] ^= 1 << rng.below(8),
            1 => out[at] = *rng.pick(INTERESTING_BYTES),
            2 => {
                let bytes: Vec<u8> = (0..1 + rng.below(8))
                    .map(|_| *rng.pick(INTERESTING_BYTES))
                    .collect();
                out.splice(at..at, bytes);
            }
            3 => {
                let end = (at + 1 + rng.below(64)).min(out.len());
                out.drain(at..end);
            }
            4 => {
                let end = (at + 1 + rng.below(256)).min(out.len());
                let copy = out[at..end].to_vec();
                let to = rng.below(out.len());
                out.splice(to..to, copy);
            }
            5 => out.truncate(at),
            _ => out = replace_number(rng, &out),
        }
    }
    out
}

/// Replaces one number in the text with an extreme one.
fn replace_number(rng: &mut Rng, input: &[u8]) -> Vec<u8> {
    let starts: Vec<usize> = (0..input.len())
        .filter(|&i| input[i].is_ascii_digit() && (i == 0 || !input[i - 1].is_ascii_alphanumeric()))
        .collect();
    if starts.is_empty() {
        return input.to_vec();
    }
    let start = *rng.pick(&starts);
    let end = (start..input.len())
        .find(|&i| !(input[i].is_ascii_digit() || b".eE-+".contains(&input[i])))
        .unwrap_or(input.len());
    let mut out = input[..start].to_vec();
    out.extend_from_slice(rng.pick(INTERESTING_NUMBERS).as_bytes());
    out.extend_from_slice(&input[end..]);
    out
}

/// Every (path to) value of a JSON document.
fn paths(value: &Value, at: &mut Vec<Value>, out: &mut Vec<Vec<Value>>) {
    out.push(at.clone());
    match value {
        Value::Array(items) => items.iter().enumerate().for_each(|(i, v)| {
            at.push(json!(i));
            paths(v, at, out);
            at.pop();
        }),
        Value::Object(map) => map.iter().for_each(|(k, v)| {
            at.push(json!(k));
            paths(v, at, out);
            at.pop();
        }),
        _ => {}
    }
}

fn at_mut<'a>(value: &'a mut Value, path: &[Value]) -> Option<&'a mut Value> {
    path.iter().try_fold(value, |v, key| match key {
        Value::String(k) => v.get_mut(k.as_str()),
        Value::Number(i) => v.get_mut(i.as_u64()? as usize),
        _ => None,
    })
}

/// Structural JSON mutations, 1 to 3 of them.
fn mutate_json(rng: &mut Rng, doc: &Value) -> Value {
    let mut doc = doc.clone();
    for _ in 0..1 + rng.below(3) {
        let mut all = Vec::new();
        paths(&doc, &mut Vec::new(), &mut all);
        let target = rng.pick(&all).clone();
        let donor = {
            let from = rng.pick(&all).clone();
            at_mut(&mut doc.clone(), &from)
                .map(|v| v.clone())
                .unwrap_or(Value::Null)
        };
        let replacement = match rng.below(10) {
            0 => json!(-1),
            1 => json!(0),
            2 => json!(u32::MAX),
            3 => json!(1u64 << 40),
            4 => json!(1e39),
            5 => json!(-0.5),
            6 => json!("%FF"),
            7 => json!(null),
            8 => json!([]),
            _ => donor,
        };
        if let Some(slot) = at_mut(&mut doc, &target) {
            *slot = replacement;
        }
    }
    doc
}

/// One case: the file loaded (name, bytes).
type Case = (String, Vec<u8>);

/// The seed inputs of one format, how to mutate them into a case, and the files its cases name
/// (written once, next to every case).
struct Format {
    name: &'static str,
    support: Vec<(String, Vec<u8>)>,
    make: Box<dyn Fn(&mut Rng) -> Case + Send>,
}

fn formats() -> Vec<Format> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let read = |p: &str| std::fs::read(root.join(p)).expect("seed file");
    let toml_seeds: Vec<Vec<u8>> = vec![
        read("examples/showcase.toml"),
        read("examples/spot.toml"),
        b"include = \"m.glb\"\n[[objects]]\nmesh = \"m.obj\"\nscale = [1, 2, 3]\n\
          [[lights]]\ntype = \"spot\"\ncutoff = 40\ninner_cutoff = 20\nrange = 5\n"
            .to_vec(),
    ];
    let cube_obj = b"mtllib m.mtl\nv -1 -1 -1\nv -1 1 -1\nv 1 1 -1\nv 1 -1 -1\nv -1 -1 1\n\
                     v -1 1 1\nv 1 1 1\nv 1 -1 1\nvn 0 0 1\nusemtl red\nf 1 2 3 4\nf 5//1 8//1 7//1 6//1\n\
                     usemtl \nf 1 5 6 2\nf 4 3 7 8\nf 2 6 7 3\nf 1 4 8 5\n"
        .to_vec();
    let obj_seeds = vec![read("examples/meshes/torus.obj"), cube_obj];
    let mtl = b"newmtl red\nKa 0.1 0 0\nKd 0.7 0.1 0.1\nKs 0.5\nNs 32\nKe 0 0.05 0\nd -halo 0.5\n"
        .to_vec();
    let mtl_seeds = vec![read("examples/meshes/torus.mtl"), mtl.clone()];
    let gltf_docs: Vec<Value> = [
        gltf_fixtures::cube_flat(),
        gltf_fixtures::sparse(),
        gltf_fixtures::hierarchy(),
        gltf_fixtures::cameras(),
        gltf_fixtures::strips_and_fans(),
        gltf_fixtures::lit_ground(
            &[(
                json!({"type": "spot", "range": 4.0, "spot": {"innerConeAngle": 0.1}}),
                [0.0, 2.0, 0.0],
                [0.0, -1.0, 0.0],
            )],
            gltf_fixtures::dielectric([0.5, 0.5, 0.5], 0.5, true),
        ),
    ]
    .iter()
    .map(|g| serde_json::from_str(&g.embedded()).expect("JSON"))
    .collect();
    let glbs: Vec<gltf_writer::Gltf> = vec![gltf_fixtures::cube_flat(), gltf_fixtures::materials()];
    // Scenes name m.glb and m.obj; they are in every TOML case's folder.
    let glb = gltf_fixtures::cube_flat().glb();
    let support = vec![
        ("m.glb".to_string(), glb),
        ("m.obj".to_string(), obj_seeds[1].clone()),
        ("m.mtl".to_string(), mtl.clone()),
    ];
    let obj_support = vec![
        ("m.mtl".to_string(), mtl.clone()),
        ("torus.mtl".to_string(), read("examples/meshes/torus.mtl")),
    ];
    let obj_for_mtl = obj_seeds[1].clone();
    vec![
        Format {
            name: "toml",
            support,
            make: Box::new(move |rng| {
                let seed = rng_pick(rng, &toml_seeds);
                ("case.toml".to_string(), mutate_bytes(rng, seed))
            }),
        },
        Format {
            name: "obj",
            support: obj_support,
            make: Box::new(move |rng| {
                let seed = rng_pick(rng, &obj_seeds);
                ("case.obj".to_string(), mutate_bytes(rng, seed))
            }),
        },
        Format {
            name: "mtl",
            // The OBJ names m.mtl: each case is that MTL file, loaded through the OBJ.
            support: vec![("m.obj".to_string(), obj_for_mtl)],
            make: Box::new(move |rng| {
                let seed = rng_pick(rng, &mtl_seeds);
                ("m.mtl".to_string(), mutate_bytes(rng, seed))
            }),
        },
        Format {
            name: "gltf",
            support: Vec::new(),
            make: Box::new(move |rng| {
                let doc = rng_pick(rng, &gltf_docs).clone();
                let bytes = if rng.below(2) == 0 {
                    serde_json::to_vec(&mutate_json(rng, &doc)).expect("JSON")
                } else {
                    mutate_bytes(rng, &serde_json::to_vec_pretty(&doc).expect("JSON"))
                };
                ("case.gltf".to_string(), bytes)
            }),
        },
        Format {
            name: "glb",
            support: Vec::new(),
            make: Box::new(move |rng| {
                let g = rng_pick(rng, &glbs);
                let bytes = match rng.below(3) {
                    0 => {
                        let mut mutated = g.clone();
                        mutated.doc = mutate_json(rng, &g.doc);
                        mutated.glb()
                    }
                    1 => {
                        // A length in the header or a chunk header.
                        let mut bytes = g.glb();
                        let at = *rng.pick(&[8usize, 12, 16, 20]);
                        let at = at.min(bytes.len().saturating_sub(4));
                        let value = *rng.pick(&[0u32, 1, 7, 12, 13, u32::MAX, 1 << 30]);
                        bytes[at..at + 4].copy_from_slice(&value.to_le_bytes());
                        bytes
                    }
                    _ => mutate_bytes(rng, &g.glb()),
                };
                ("case.glb".to_string(), bytes)
            }),
        },
    ]
}

fn rng_pick<'a, T>(rng: &mut Rng, items: &'a [T]) -> &'a T {
    rng.pick(items)
}

/// Writes `case` in `dir` and loads it: a scene file through `Scene::from_str`, a model through
/// the loader, an MTL file through the OBJ that names it. Returns whether it loaded.
fn run_case(dir: &Path, case: &Case) -> bool {
    let (name, bytes) = case;
    std::fs::write(dir.join(name), bytes).expect("write case file");
    if name.ends_with(".toml") {
        let text = String::from_utf8_lossy(bytes).into_owned();
        Scene::from_str(&text, &dir.join(name)).is_ok()
    } else if name.ends_with(".mtl") {
        SceneLoader::new().load(&dir.join("m.obj")).is_ok()
    } else {
        SceneLoader::new().load(&dir.join(name)).is_ok()
    }
}

struct Outcome {
    cases: u64,
    loaded: u64,
    worst_ratio: (f64, String),
    slowest: (Duration, String),
    per_format: Vec<(&'static str, Duration)>,
    failures: Vec<String>,
    hostile: usize,
    slowest_hostile: (Duration, String),
}

fn save(format: &Format, case: &Case, label: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target/test-artifacts/fuzz")
        .join(label);
    std::fs::create_dir_all(&dir).expect("artifact dir");
    for (name, bytes) in format.support.iter().chain(std::iter::once(case)) {
        std::fs::write(dir.join(name), bytes).expect("save case");
    }
    dir
}

fn fuzz(current: Arc<AtomicUsize>) -> Outcome {
    let root = tempfile::tempdir().expect("temp dir");
    let mut outcome = Outcome {
        cases: 0,
        loaded: 0,
        worst_ratio: (0.0, String::new()),
        slowest: (Duration::ZERO, String::new()),
        per_format: Vec::new(),
        failures: Vec::new(),
        hostile: 0,
        slowest_hostile: (Duration::ZERO, String::new()),
    };
    // The meter measures: a 40 MiB allocation shows as at least that much growth.
    let baseline = LIVE.load(Ordering::SeqCst);
    PEAK.store(baseline, Ordering::SeqCst);
    drop(std::hint::black_box(vec![1u8; 40 << 20]));
    assert!(
        PEAK.load(Ordering::SeqCst) - baseline >= 40 << 20,
        "the allocator counts"
    );
    // A claim of 2^22 zero-filled positions in a file of a few hundred bytes is refused without
    // allocating them.
    let mut claim = gltf_fixtures::sparse();
    claim.doc["accessors"][1]["count"] = json!(1 << 22);
    let claim_case = ("claim.gltf".to_string(), claim.embedded().into_bytes());
    let baseline = LIVE.load(Ordering::SeqCst);
    PEAK.store(baseline, Ordering::SeqCst);
    assert!(!run_case(root.path(), &claim_case), "the claim is refused");
    let grown = PEAK.load(Ordering::SeqCst) - baseline;
    assert!(
        grown < BASE_ALLOWANCE,
        "the refused claim allocated {grown} bytes"
    );
    let previous_hook = std::panic::take_hook();
    // Quiet: a case's panic is reported with its seed; the last one's place is kept for a panic
    // of the harness itself.
    std::panic::set_hook(Box::new(|info| {
        if let Ok(mut last) = LAST_PANIC.lock() {
            *last = info.to_string();
        }
    }));
    for (f, format) in formats().into_iter().enumerate() {
        let format_start = Instant::now();
        let dir = root.path().join(format.name);
        std::fs::create_dir_all(&dir).expect("case dir");
        for (name, bytes) in &format.support {
            std::fs::write(dir.join(name), bytes).expect("write support file");
        }
        let support_bytes: usize = format.support.iter().map(|(_, b)| b.len()).sum();
        for i in 0..CASES_PER_FORMAT {
            let seed = (f as u64) << 32 | i;
            current.store(seed as usize, Ordering::SeqCst);
            let case = (format.make)(&mut Rng::new(seed));
            let label = format!("{}-{seed:#x}", format.name);
            let bytes = case.1.len() + support_bytes;
            let baseline = LIVE.load(Ordering::SeqCst);
            PEAK.store(baseline, Ordering::SeqCst);
            let start = Instant::now();
            let result =
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run_case(&dir, &case)));
            let elapsed = start.elapsed();
            let grown = PEAK.load(Ordering::SeqCst).saturating_sub(baseline);
            outcome.cases += 1;
            match result {
                Ok(loaded) => outcome.loaded += u64::from(loaded),
                Err(panic) => {
                    let message = panic
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                        .unwrap_or_default();
                    let saved = save(&format, &case, &label);
                    outcome.failures.push(format!(
                        "{label}: panic {message:?} (saved in {})",
                        saved.display()
                    ));
                }
            }
            if grown > BASE_ALLOWANCE + BYTES_FACTOR * bytes {
                let saved = save(&format, &case, &label);
                outcome.failures.push(format!(
                    "{label}: heap grew by {grown} bytes for {bytes} bytes of input (saved in {})",
                    saved.display()
                ));
            }
            let ratio = grown as f64 / bytes.max(1) as f64;
            if ratio > outcome.worst_ratio.0 {
                outcome.worst_ratio = (ratio, format!("{label} ({grown} bytes for {bytes})"));
            }
            if elapsed > outcome.slowest.0 {
                outcome.slowest = (elapsed, label);
            }
        }
        outcome
            .per_format
            .push((format.name, format_start.elapsed()));
    }
    for (i, case) in hostile::cases().iter().enumerate() {
        current.store((HOSTILE + i as u64) as usize, Ordering::SeqCst);
        let dir = hostile::folder(root.path(), i);
        let baseline = LIVE.load(Ordering::SeqCst);
        PEAK.store(baseline, Ordering::SeqCst);
        let start = Instant::now();
        let result =
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| hostile::check(case, &dir)));
        let elapsed = start.elapsed();
        let grown = PEAK.load(Ordering::SeqCst).saturating_sub(baseline);
        outcome.hostile += 1;
        match result {
            Ok((bytes, verdict)) => {
                if let Err(why) = verdict {
                    outcome
                        .failures
                        .push(format!("hostile case {:?}: {why}", case.name));
                }
                if grown > BASE_ALLOWANCE + BYTES_FACTOR * bytes {
                    outcome.failures.push(format!(
                        "hostile case {:?}: heap grew by {grown} bytes for {bytes} bytes of input",
                        case.name
                    ));
                }
            }
            Err(_) => outcome
                .failures
                .push(format!("hostile case {:?}: panicked", case.name)),
        }
        if elapsed > outcome.slowest_hostile.0 {
            outcome.slowest_hostile = (elapsed, case.name.to_string());
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
    std::panic::set_hook(previous_hook);
    outcome
}

#[test]
fn mutated_inputs_never_panic_hang_or_allocate_beyond_their_bytes() {
    let current = Arc::new(AtomicUsize::new(usize::MAX));
    let (send, receive) = mpsc::channel();
    let worker_current = Arc::clone(&current);
    let start = Instant::now();
    std::thread::spawn(move || {
        let _ = send.send(fuzz(worker_current));
    });
    // A hang never returns: the watchdog names the case instead of waiting for CI's timeout.
    let outcome = match receive.recv_timeout(TIME_LIMIT) {
        Ok(outcome) => outcome,
        Err(mpsc::RecvTimeoutError::Timeout) => {
            let _ = std::panic::take_hook();
            let at = current.load(Ordering::SeqCst) as u64;
            let case = match at.checked_sub(HOSTILE) {
                Some(i) => hostile::cases()
                    .get(i as usize)
                    .map_or(String::new(), |c| format!(" (hostile case {:?})", c.name)),
                None => String::new(),
            };
            panic!("the fuzz run took over {TIME_LIMIT:?}; it was at case seed {at:#x}{case}")
        }
        Err(mpsc::RecvTimeoutError::Disconnected) => {
            let _ = std::panic::take_hook();
            panic!(
                "the fuzz harness itself panicked at case seed {:#x}: {}",
                current.load(Ordering::SeqCst),
                LAST_PANIC.lock().map(|m| m.clone()).unwrap_or_default()
            )
        }
    };
    let elapsed = start.elapsed();
    println!(
        "{} cases in {elapsed:.2?} ({} loaded, {} refused); slowest {:?} ({}); largest heap \
         growth per input byte {:.1} ({})",
        outcome.cases,
        outcome.loaded,
        outcome.cases - outcome.loaded,
        outcome.slowest.0,
        outcome.slowest.1,
        outcome.worst_ratio.0,
        outcome.worst_ratio.1
    );
    println!("per format: {:?}", outcome.per_format);
    println!(
        "{} hostile cases; slowest {:?} ({})",
        outcome.hostile, outcome.slowest_hostile.0, outcome.slowest_hostile.1
    );
    assert!(outcome.failures.is_empty(), "{:#?}", outcome.failures);
    assert_eq!(outcome.hostile, hostile::cases().len());
    assert_eq!(outcome.cases, 5 * CASES_PER_FORMAT);
    // The mutations reach past the parsers: some cases still load, most do not.
    assert!(
        outcome.loaded > outcome.cases / 20 && outcome.loaded < outcome.cases,
        "{}",
        outcome.loaded
    );
}
