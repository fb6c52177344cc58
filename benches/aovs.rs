//! What the extra outputs cost (docs/outputs.md, docs/performance.md "AOVs"): a frame of a scene
//! drawn and read back (and its outputs decoded on the host) with colour alone, with each output
//! alone, with all of them, and the way to get them before (the colour frame, then the G-buffer
//! pass `Renderer::gbuffer`: a second pass over the geometry), alternated round by round on one
//! device; per variant the median over rounds of each round's median frame time, and its ratio
//! to colour alone.
//!
//! `cargo bench --bench aovs [-- SCENE [ROUNDS [FRAMES]]]` (default examples/showcase.toml, 7
//! rounds of 15 frames). Under `cargo test --all-targets` it runs a validated 2-round smoke version.

use std::path::{Path, PathBuf};
use std::time::Instant;

use illum::gpu::{Context, ContextOptions};
use illum::render::{FrameOptions, Renderer};
use illum::scene::{Aov, AovSet, OutputFormat, Scene};

/// A way to get a frame: its name, and the outputs asked for (`None`: colour, then the G-buffer
/// pass).
struct Variant {
    name: String,
    aovs: Option<AovSet>,
}

/// The variants a scene draws: colour alone, each output alone, all but uv, all, and colour then
/// the G-buffer pass.
fn variants() -> Vec<Variant> {
    let mut out = vec![Variant {
        name: "colour alone".to_string(),
        aovs: Some(AovSet::NONE),
    }];
    for aov in Aov::ALL {
        out.push(Variant {
            name: format!("+ {}", aov.name()),
            aovs: Some(AovSet::NONE.with(aov)),
        });
    }
    out.push(Variant {
        name: "+ all but uv".to_string(),
        aovs: Some(Aov::ALL.into_iter().filter(|a| *a != Aov::Uv).collect()),
    });
    out.push(Variant {
        name: "+ all".to_string(),
        aovs: Some(Aov::ALL.into_iter().collect()),
    });
    out.push(Variant {
        name: "colour, then the G-buffer pass".to_string(),
        aovs: None,
    });
    out
}

/// The median of `values` (not empty).
fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

/// `frames` frames of `scene` with `variant`, each drawn, read back and (with outputs) decoded;
/// the median frame time in ms, and the median of its part spent decoding on the host.
fn round(renderer: &mut Renderer, scene: &Scene, variant: &Variant, frames: usize) -> [f64; 2] {
    let format = OutputFormat::Rgba8;
    let mut scene = scene.clone();
    scene.image.outputs.aovs = variant.aovs.unwrap_or(AovSet::NONE);
    // As a batch draws: flat constants on the 8-bit target.
    let options = FrameOptions::on(illum::render::ColorTarget::Unorm8);
    let prepared = renderer
        .prepare_as(&scene, format, &options)
        .expect("prepare");
    let mut times = Vec::with_capacity(frames);
    let mut decoding = Vec::with_capacity(frames);
    for _ in 0..frames {
        let start = Instant::now();
        renderer.draw(&prepared, true).expect("draw");
        let drawn = Instant::now();
        let decoded = prepared.aovs().expect("read back");
        std::hint::black_box(decoded);
        decoding.push(drawn.elapsed().as_secs_f64() * 1e3);
        if variant.aovs.is_none() {
            std::hint::black_box(renderer.gbuffer(&scene).expect("G-buffer"));
        }
        times.push(start.elapsed().as_secs_f64() * 1e3);
    }
    [median(&mut times), median(&mut decoding)]
}

fn main() {
    let full = std::env::args().any(|a| a == "--bench");
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let path = args
        .first()
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("examples/showcase.toml"));
    let (rounds, frames) = if full {
        let number =
            |k: usize, default: usize| args.get(k).and_then(|a| a.parse().ok()).unwrap_or(default);
        (number(1, 7), number(2, 15))
    } else {
        (2, 2)
    };
    let mut scene = Scene::load(&path).expect("scene");
    if !full {
        scene.image.width = 64;
        scene.image.height = 48;
    }
    let context = Context::new(&ContextOptions {
        validation: !full,
        device: None,
    })
    .expect("Vulkan");
    let messages = context.validation_messages();
    let device = context.device_info().name.clone();
    let variants = variants();
    let mut medians = vec![Vec::new(); variants.len()];
    {
        let mut renderer = Renderer::new(&context).expect("renderer");
        // One warm-up round builds every pipeline.
        for variant in &variants {
            round(&mut renderer, &scene, variant, 1);
        }
        for r in 0..rounds {
            // Alternated, and in reverse every other round, so drift hits every variant alike.
            let order: Vec<usize> = if r % 2 == 0 {
                (0..variants.len()).collect()
            } else {
                (0..variants.len()).rev().collect()
            };
            for k in order {
                medians[k].push(round(&mut renderer, &scene, &variants[k], frames));
            }
        }
    }
    drop(context);
    assert_eq!(messages.count(), 0, "{:#?}", messages.texts());
    println!(
        "{} at {}x{}, {} sample(s), {} rounds of {} frames, {device}; frame: draw + readback + \
         decode",
        path.display(),
        scene.image.width,
        scene.image.height,
        scene.image.samples,
        rounds,
        frames
    );
    println!(
        "| variant | median ms | vs colour alone | of which decoding on the host, ms |\n\
         |---|---:|---:|---:|"
    );
    let part = |rounds: &[[f64; 2]], k: usize| {
        median(&mut rounds.iter().map(|r| r[k]).collect::<Vec<_>>())
    };
    let colour = part(&medians[0], 0);
    for (variant, rounds) in variants.iter().zip(&medians) {
        let ms = part(rounds, 0);
        println!(
            "| {} | {ms:.2} | {:.2}x | {:.2} |",
            variant.name,
            ms / colour,
            part(rounds, 1)
        );
    }
}
