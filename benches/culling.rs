//! Light culling's speed for docs/culling.md: the median frame time (record, submit, fence; no
//! readback) of a ground plane lit by N small, dim point and spot lights (the scene of
//! tests/culling.rs) with culling off and on, and the mean lights kept per tile.
//!
//! `cargo bench --bench culling` prints the markdown table. Under `cargo test --all-targets` it
//! runs one small point under the validation layer.

use std::time::{Duration, Instant};

use illum::gpu::{Context, ContextOptions};
use illum::render::Renderer;
use illum::scene::{Light, OutputFormat, Scene};

#[path = "../tests/common/scattered.rs"]
mod scattered;

/// `count` lights of tests/culling.rs's generator and seed, every one of finite range.
fn lights(count: usize) -> Vec<Light> {
    scattered::scattered_lights(count, 7, false)
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// Median frame time in ms, and the mean lights kept per surface tile when culled.
fn time(renderer: &mut Renderer, scene: &Scene, budget: Duration) -> (f64, Option<f64>) {
    let prepared = renderer
        .prepare(scene, OutputFormat::Rgba8)
        .expect("prepare");
    renderer.draw(&prepared, true).expect("frame with readback");
    let kept = prepared
        .tile_bins()
        .map(|bins| bins.expect("tile bins").mean_kept());
    let start = Instant::now();
    let mut times = Vec::new();
    while times.len() < 5 || (start.elapsed() < budget && times.len() < 400) {
        let t = Instant::now();
        renderer.draw(&prepared, false).expect("frame");
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    (median(&mut times), kept)
}

fn main() {
    // As the illum binary does: keep lavapipe's per-draw allocations in the heap (src/host_heap.rs).
    illum::host_heap::keep_freed_memory();
    let full = std::env::args().any(|a| a == "--bench");
    let context = Context::new(&ContextOptions {
        validation: !full,
        device: None,
    })
    .expect("a Vulkan device");
    let messages = context.validation_messages();
    let toml = format!(
        "{}[[lights]]\ntype = \"directional\"\n",
        scattered::ground_toml(640, 480)
    );
    let base = Scene::from_str(&toml, std::path::Path::new("benches/culling.toml")).expect("scene");
    // `-- --counts 1,1024` picks the light counts.
    let args: Vec<String> = std::env::args().collect();
    let picked: Option<Vec<usize>> = args
        .iter()
        .position(|a| a == "--counts")
        .and_then(|i| args.get(i + 1))
        .map(|list| {
            list.split(',')
                .map(|n| n.parse().expect("--counts N,N,..."))
                .collect()
        });
    let (counts, budget): (Vec<usize>, _) = match (full, picked) {
        (true, Some(picked)) => (picked, Duration::from_secs(3)),
        (true, None) => (vec![1, 16, 64, 256, 1024], Duration::from_secs(3)),
        (false, _) => (vec![16], Duration::from_millis(50)),
    };
    let mut renderer = Renderer::new(&context).expect("renderer");
    // The mean kept per tile is read from the tile lists of the first frame.
    renderer.set_tile_readback(true);
    println!(
        "640x480 ground plane and sphere, 1 directional + N point/spot lights on {}\n",
        context.device_info().name
    );
    println!("| N | epsilon | unculled ms | culled ms | culled / unculled | mean kept per tile |");
    println!("|---:|---|---:|---:|---:|---:|");
    for &n in &counts {
        let mut scene = base.clone();
        scene.lights.extend(lights(n));
        scene.culling.enabled = false;
        let (unculled, _) = time(&mut renderer, &scene, budget);
        scene.culling.enabled = true;
        scene.culling.min_lights = 1;
        let epsilons: &[(f64, &str)] = if n == *counts.last().expect("a count") {
            &[(0.0, "0"), (0.5 / 255.0, "0.5/255"), (2.0 / 255.0, "2/255")]
        } else {
            &[(0.5 / 255.0, "0.5/255")]
        };
        for &(epsilon, label) in epsilons {
            scene.culling.epsilon = Some(epsilon);
            let (culled, kept) = time(&mut renderer, &scene, budget);
            println!(
                "| {n} | {label} | {unculled:.2} | {culled:.2} | {:.2} | {:.1} |",
                culled / unculled,
                kept.unwrap_or(f64::NAN)
            );
        }
    }
    // The goal, side by side: 1024 range-limited lights drawn as the renderer draws them
    // (culled at the default epsilon) against one light drawn as it draws one (unculled: below
    // min_lights). Alternating rounds, so both see the same machine load.
    let rounds = if full { 7 } else { 1 };
    let round_budget = if full {
        Duration::from_millis(1500)
    } else {
        Duration::from_millis(50)
    };
    let mut one = base.clone();
    one.lights.extend(lights(1));
    let mut many = base.clone();
    many.lights.extend(lights(1024));
    let mut ratios = Vec::new();
    println!("\n| round | one light (unculled) ms | 1024 lights (culled, 0.5/255) ms | ratio |");
    println!("|---:|---:|---:|---:|");
    for round in 1..=rounds {
        let (one_ms, _) = time(&mut renderer, &one, round_budget);
        let (many_ms, _) = time(&mut renderer, &many, round_budget);
        ratios.push(many_ms / one_ms);
        println!(
            "| {round} | {one_ms:.2} | {many_ms:.2} | {:.2} |",
            many_ms / one_ms
        );
    }
    println!(
        "\nmedian ratio over {rounds} rounds: {:.2} (goal: at most 3)",
        median(&mut ratios)
    );
    drop(renderer);
    drop(context);
    if !full {
        assert_eq!(messages.count(), 0, "validation: {:#?}", messages.texts());
    }
}
