//! Scaling curves for docs/performance.md: frame time (record, submit, fence; no readback) against
//! light count, resolution and triangle count, and the lighting overhead (the lit frame divided by
//! the same geometry with no lights, i.e. flat emission + ambient colour, whose specialised fragment
//! stage has no light code at all).
//!
//! `cargo bench --bench scaling` prints markdown tables and writes JSON to
//! `$CARGO_TARGET_TMPDIR/scaling.json`; `-- --plots DIR` also writes SVG plots there (needs
//! `--features report`). Under `cargo test --all-targets` it runs a small smoke version under the
//! validation layer.

mod common;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use common::torus_obj;
use illum::gpu::{Context, ContextOptions};
use illum::render::Renderer;
use illum::scene::{OutputFormat, Scene};
use serde::Serialize;

/// One measured point of a curve.
#[derive(Debug, Clone, Serialize)]
struct Point {
    /// The swept quantity (lights, pixels per side, triangles).
    x: f64,
    /// Median frame time, ms.
    median_ms: f64,
    /// Frames timed.
    frames: usize,
}

#[derive(Debug, Clone, Serialize)]
struct Curve {
    name: String,
    x_label: String,
    /// What `Point::median_ms` holds: "median ms", or "ratio" for the lighting overhead.
    y_label: String,
    points: Vec<Point>,
}

struct Settings {
    full: bool,
    /// Time spent per point (at least `min_frames` frames).
    budget: Duration,
    min_frames: usize,
    max_frames: usize,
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

/// Median frame time of `scene`: two warm-up frames, then frames until the budget is spent.
fn time_scene(renderer: &mut Renderer, scene: &Scene, settings: &Settings) -> (f64, usize) {
    let prepared = renderer
        .prepare(scene, OutputFormat::Rgba8)
        .expect("prepare");
    for _ in 0..2 {
        renderer.draw(&prepared, false).expect("warm-up frame");
    }
    let start = Instant::now();
    let mut times = Vec::new();
    while times.len() < settings.max_frames
        && (times.len() < settings.min_frames || start.elapsed() < settings.budget)
    {
        let t = Instant::now();
        renderer.draw(&prepared, false).expect("frame");
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    // The smoke run checks the frame is what the contract says, not only that it ran.
    if !settings.full {
        let image = renderer.render(scene, OutputFormat::Rgba8).expect("render");
        assert!(
            image.rgba.iter().all(|v| v.is_finite()),
            "non-finite pixels"
        );
    }
    (median(&mut times), times.len())
}

fn scene(dir: &Path, name: &str, text: &str) -> Scene {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).expect("write scene");
    Scene::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// A floor with a 4x4 grid of spheres, lit by `lights` point lights on a jittered grid just above
/// it, each with quadratic attenuation so its reach is a few sphere widths.
fn lights_scene(dir: &Path, lights: usize, size: u32, culled: bool) -> Scene {
    let mut text = format!(
        "[image]\nwidth = {size}\nheight = {size}\n\
         [camera]\neye = [0, 9, 9]\ntarget = [0, 0, 0]\n\
         [shading]\nambient = [0.05, 0.05, 0.05]\n\
         [culling]\nenabled = {culled}\nmin_lights = 0\n\
         [materials.floor]\ndiffuse = [0.6, 0.6, 0.6]\nspecular = [0.2, 0.2, 0.2]\nshininess = 20\n\
         [materials.ball]\ndiffuse = [0.7, 0.4, 0.2]\nspecular = [0.5, 0.5, 0.5]\nshininess = 60\n\
         [[objects]]\nmesh = \"plane\"\nmaterial = \"floor\"\nscale = [6, 1, 6]\n"
    );
    for i in 0..4 {
        for j in 0..4 {
            let (x, z) = (-4.5 + 3.0 * i as f64, -4.5 + 3.0 * j as f64);
            text.push_str(&format!(
                "[[objects]]\nmesh = \"sphere\"\nmaterial = \"ball\"\ntranslate = [{x}, 0.7, {z}]\nscale = [0.7, 0.7, 0.7]\n"
            ));
        }
    }
    let side = (lights as f64).sqrt().ceil() as usize;
    let intensity = 1.5 / (lights as f64).sqrt().max(1.0);
    for k in 0..lights {
        let (i, j) = (k % side, k / side);
        // A fixed jitter, so runs are comparable.
        let jitter = ((k * 7919) % 97) as f64 / 97.0 - 0.5;
        let x = -5.5 + 11.0 * (i as f64 + 0.5 + 0.3 * jitter) / side as f64;
        let z = -5.5 + 11.0 * (j as f64 + 0.5 - 0.3 * jitter) / side as f64;
        text.push_str(&format!(
            "[[lights]]\ntype = \"point\"\nposition = [{x:.4}, 1.6, {z:.4}]\n\
             color = [{intensity:.4}, {intensity:.4}, {intensity:.4}]\nattenuation = [1, 0, 4]\n"
        ));
    }
    scene(
        dir,
        &format!(
            "lights-{lights}-{}",
            if culled { "culled" } else { "unculled" }
        ),
        &text,
    )
}

/// The showcase scene at `size` x `size`.
fn resolution_scene(dir: &Path, size: u32) -> Scene {
    let showcase = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/showcase.toml");
    let text = std::fs::read_to_string(&showcase).expect("examples/showcase.toml");
    let mut scene = Scene::from_str(&text, &showcase).expect("showcase");
    scene.image.width = size;
    scene.image.height = size;
    let _ = dir;
    scene
}

/// A torus of about `triangles` triangles (OBJ with normals), one directional and one point light.
fn triangles_scene(dir: &Path, triangles: usize, size: u32, lit: bool) -> Scene {
    let quads = (triangles / 2).max(8);
    let rings = ((quads as f64 * 2.0).sqrt().round() as usize).max(4);
    let segments = (quads / rings).max(3);
    let obj = dir.join(format!("torus-{rings}x{segments}.obj"));
    if !obj.exists() {
        std::fs::write(&obj, torus_obj(rings, segments)).expect("write torus");
    }
    let lights = if lit {
        "[[lights]]\ntype = \"directional\"\ndirection = [-1, -1, -1]\n\
         [[lights]]\ntype = \"point\"\nposition = [2, 3, 2]\n"
    } else {
        ""
    };
    let text = format!(
        "[image]\nwidth = {size}\nheight = {size}\n[camera]\neye = [0, 1.8, 2.6]\n\
         [materials.m]\ndiffuse = [0.7, 0.5, 0.3]\nspecular = [0.6, 0.6, 0.6]\nshininess = 40\nemission = [0.05, 0.05, 0.05]\n\
         [[objects]]\nmesh = \"{}\"\nmaterial = \"m\"\n{lights}",
        obj.file_name().and_then(|n| n.to_str()).expect("utf-8 name")
    );
    scene(
        dir,
        &format!(
            "torus-{rings}x{segments}-{}",
            if lit { "lit" } else { "flat" }
        ),
        &text,
    )
}

fn markdown(curve: &Curve) -> String {
    let mut out = format!(
        "{}\n\n| {} | {} | frames |\n|---:|---:|---:|\n",
        curve.name, curve.x_label, curve.y_label
    );
    for p in &curve.points {
        out.push_str(&format!(
            "| {} | {:.3} | {} |\n",
            p.x, p.median_ms, p.frames
        ));
    }
    out
}

#[cfg(feature = "report")]
fn plot(curve: &Curve, path: &Path) {
    use plotters::prelude::*;
    let (x_max, y_max) = curve.points.iter().fold((1.0f64, 0.1f64), |(x, y), p| {
        (x.max(p.x), y.max(p.median_ms))
    });
    let x_min = curve
        .points
        .iter()
        .map(|p| p.x)
        .fold(f64::INFINITY, f64::min)
        .max(1e-3);
    let root = SVGBackend::new(path, (640, 400)).into_drawing_area();
    root.fill(&WHITE).expect("fill");
    let mut chart = ChartBuilder::on(&root)
        .caption(&curve.name, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d((x_min..x_max * 1.1).log_scale(), 0.0..y_max * 1.1)
        .expect("chart");
    chart
        .configure_mesh()
        .x_desc(curve.x_label.as_str())
        .y_desc(curve.y_label.as_str())
        .draw()
        .expect("mesh");
    let points: Vec<(f64, f64)> = curve.points.iter().map(|p| (p.x, p.median_ms)).collect();
    chart
        .draw_series(LineSeries::new(points.clone(), &BLUE))
        .expect("line");
    chart
        .draw_series(points.iter().map(|&p| Circle::new(p, 3, BLUE.filled())))
        .expect("points");
    root.present().expect("write SVG");
}

#[cfg(not(feature = "report"))]
fn plot(_: &Curve, path: &Path) {
    panic!("--plots {} needs --features report", path.display());
}

fn main() {
    // As the illum binary does: keep lavapipe's per-draw allocations in the heap (src/host_heap.rs).
    illum::host_heap::keep_freed_memory();
    let args: Vec<String> = std::env::args().collect();
    let full = args.iter().any(|a| a == "--bench");
    let plots: Option<PathBuf> = args
        .iter()
        .position(|a| a == "--plots")
        .and_then(|i| args.get(i + 1))
        .map(PathBuf::from);
    let settings = if full {
        Settings {
            full,
            budget: Duration::from_millis(1500),
            min_frames: 3,
            max_frames: 200,
        }
    } else {
        Settings {
            full,
            budget: Duration::ZERO,
            min_frames: 2,
            max_frames: 2,
        }
    };
    let context = Context::new(&ContextOptions {
        // Timed runs measure without the layer; the smoke run under `cargo test` is validated.
        validation: !full,
        device: None,
    })
    .expect("a Vulkan device");
    let messages = context.validation_messages();
    let info = context.device_info().clone();
    let dir = tempfile::tempdir().expect("temp dir");
    let mut curves = Vec::new();
    {
        let mut renderer = Renderer::new(&context).expect("renderer");

        let light_counts: &[usize] = if full {
            &[1, 4, 16, 64, 256, 1024, 4096]
        } else {
            &[1, 16]
        };
        let size = if full { 256 } else { 32 };
        for culled in [false, true] {
            let mut points = Vec::new();
            for &lights in light_counts {
                let scene = lights_scene(dir.path(), lights, size, culled);
                let (median_ms, frames) = time_scene(&mut renderer, &scene, &settings);
                points.push(Point {
                    x: lights as f64,
                    median_ms,
                    frames,
                });
            }
            curves.push(Curve {
                name: format!(
                    "frame time against point-light count ({size}x{size}, floor + 16 spheres, {})",
                    if culled {
                        "culled, default epsilon"
                    } else {
                        "unculled"
                    }
                ),
                x_label: "lights".into(),
                y_label: "median ms".into(),
                points,
            });
        }

        let sizes: &[u32] = if full {
            &[256, 512, 1024, 2048]
        } else {
            &[16, 32]
        };
        let mut points = Vec::new();
        for &size in sizes {
            let (median_ms, frames) = time_scene(
                &mut renderer,
                &resolution_scene(dir.path(), size),
                &settings,
            );
            points.push(Point {
                x: f64::from(size),
                median_ms,
                frames,
            });
        }
        curves.push(Curve {
            name: "frame time against resolution (examples/showcase.toml, size x size)".into(),
            x_label: "pixels per side".into(),
            y_label: "median ms".into(),
            points,
        });

        let counts: &[usize] = if full {
            &[1_000, 10_000, 100_000, 1_000_000]
        } else {
            &[200, 800]
        };
        let size = if full { 512 } else { 32 };
        let (mut lit_points, mut flat_points, mut ratio_points) =
            (Vec::new(), Vec::new(), Vec::new());
        for &triangles in counts {
            let lit = triangles_scene(dir.path(), triangles, size, true);
            let actual = lit.meshes[0].triangle_count() as f64;
            let (lit_ms, lit_frames) = time_scene(&mut renderer, &lit, &settings);
            let flat = triangles_scene(dir.path(), triangles, size, false);
            let (flat_ms, flat_frames) = time_scene(&mut renderer, &flat, &settings);
            lit_points.push(Point {
                x: actual,
                median_ms: lit_ms,
                frames: lit_frames,
            });
            flat_points.push(Point {
                x: actual,
                median_ms: flat_ms,
                frames: flat_frames,
            });
            ratio_points.push(Point {
                x: actual,
                median_ms: lit_ms / flat_ms,
                frames: lit_frames.min(flat_frames),
            });
        }
        curves.push(Curve {
            name: format!("frame time against triangle count (torus, {size}x{size}, 2 lights, Blinn-Phong per fragment)"),
            x_label: "triangles".into(),
            y_label: "median ms".into(),
            points: lit_points,
        });
        curves.push(Curve {
            name: "frame time against triangle count, flat (same torus, no lights: emission + ambient only)".into(),
            x_label: "triangles".into(),
            y_label: "median ms".into(),
            points: flat_points,
        });
        curves.push(Curve {
            name: "lighting overhead: lit frame / flat frame (ratio, not ms)".into(),
            x_label: "triangles".into(),
            y_label: "lit / flat".into(),
            points: ratio_points,
        });
    }
    drop(context);
    if !full {
        assert!(
            messages.instance_destroyed(),
            "a GPU object outlived its context"
        );
        assert_eq!(
            messages.count(),
            0,
            "validation messages: {:#?}",
            messages.texts()
        );
    }
    println!(
        "scaling on {} ({} {})\n",
        info.name, info.driver_name, info.driver_info
    );
    for curve in &curves {
        println!("{}", markdown(curve));
        assert!(
            curve
                .points
                .iter()
                .all(|p| p.median_ms.is_finite() && p.median_ms > 0.0),
            "{}: every point must be measured",
            curve.name
        );
    }
    let json = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("scaling.json");
    std::fs::write(&json, serde_json::to_string_pretty(&curves).expect("JSON"))
        .expect("write JSON");
    println!("JSON: {}", json.display());
    if let Some(dir) = plots {
        std::fs::create_dir_all(&dir).expect("plots folder");
        for (i, curve) in curves.iter().enumerate() {
            let path = dir.join(format!("scaling-{i}.svg"));
            plot(curve, &path);
            println!("plot: {}", path.display());
        }
    }
}
