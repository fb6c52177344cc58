//! The G-buffer reference and `illum bench`: the G-buffer holds what the lit pass shaded (checked
//! against the ray cast), per-fragment shading is within 1 LSB and 5e-5 relative of the f64
//! evaluation at those points, and the bench reports every variant with its time and error.

mod common;

use common::scene;
use illum::bench::{run, BenchOptions};
use illum::gpu::{Context, ContextOptions};
use illum::reference::{compare, render_reference_as, shade_gbuffer};
use illum::render::Renderer;
use illum::scene::OutputFormat;

const SCENE: &str = r#"
[image]
width = 96
height = 72
[camera]
eye = [0.5, 1, 3]
[materials.shiny]
diffuse = [0.7, 0.3, 0.2]
specular = [0.9, 0.9, 0.9]
shininess = 40
[[objects]]
mesh = "sphere"
material = "shiny"
scale = 0.9
[[objects]]
mesh = "plane"
translate = [0, -0.9, 0]
scale = 3
[[lights]]
type = "point"
position = [1, 2, 2]
attenuation = [1, 0.1, 0.05]
[[lights]]
type = "spot"
position = [-1, 2, 1]
direction = [0.4, -1, -0.4]
cutoff = 30
exponent = 6
"#;

fn validated() -> Context {
    Context::new(&ContextOptions {
        validation: true,
        device: None,
    })
    .expect("validated context")
}

#[test]
fn gbuffer_holds_the_ray_cast_surface_points() {
    let scene = scene("bench_gbuffer", SCENE);
    let context = validated();
    let messages = context.validation_messages();
    let gbuffer = Renderer::new(&context)
        .expect("renderer")
        .gbuffer(&scene)
        .expect("g-buffer");
    drop(context);
    assert!(messages.instance_destroyed());
    assert_eq!(messages.count(), 0, "{:#?}", messages.texts());

    let reference = render_reference_as(&scene, OutputFormat::Rgba8);
    let mask = reference.edge_mask();
    let mut checked = 0;
    for (i, pixel) in reference.pixels.iter().enumerate() {
        let covered = gbuffer.position[i * 4 + 3] == 1.0;
        if mask[i] {
            continue;
        }
        assert_eq!(covered, pixel.surface.is_some(), "coverage at pixel {i}");
        let Some(surface) = &pixel.surface else {
            continue;
        };
        let p = glam::DVec3::new(
            gbuffer.position[i * 4].into(),
            gbuffer.position[i * 4 + 1].into(),
            gbuffer.position[i * 4 + 2].into(),
        );
        let n = glam::DVec3::new(
            gbuffer.normal_material[i * 4].into(),
            gbuffer.normal_material[i * 4 + 1].into(),
            gbuffer.normal_material[i * 4 + 2].into(),
        );
        // f32 interpolation against an f64 ray cast: 1e-5 of the distance, 1e-4 on unit normals.
        assert!(
            (p - surface.position).length() <= 1e-5 * surface.position.length(),
            "position at {i}"
        );
        assert!(
            (n - surface.normal).length() <= 1e-4,
            "normal at {i}: {n} vs {}",
            surface.normal
        );
        assert_eq!(
            gbuffer.normal_material[i * 4 + 3] as usize,
            surface.material
        );
        checked += 1;
    }
    assert!(checked > 2000, "only {checked} surface pixels checked");
}

#[test]
fn per_fragment_arithmetic_error_is_within_1_lsb_and_5e_5_relative() {
    let scene = scene("bench_arithmetic", SCENE);
    let context = validated();
    let messages = context.validation_messages();
    let (gbuffer, image) = {
        let mut renderer = Renderer::new(&context).expect("renderer");
        (
            renderer.gbuffer(&scene).expect("g-buffer"),
            renderer
                .render(&scene, OutputFormat::Rgba8)
                .expect("render"),
        )
    };
    drop(context);
    assert_eq!(messages.count(), 0, "{:#?}", messages.texts());
    let reference = render_reference_as(&scene, OutputFormat::Rgba8);
    let mask = reference.edge_mask();
    let truth = reference.with_colors(&shade_gbuffer(
        &scene,
        &gbuffer.position,
        &gbuffer.normal_material,
    ));
    let stats = compare(&image.rgba, &truth, OutputFormat::Rgba8, &mask);
    println!("{stats}");
    assert!(stats.compared > 4000, "{stats}");
    assert!(stats.max_lsb <= 1 && stats.non_finite == 0, "{stats}");
    assert!(stats.max_relative <= 5e-5, "{stats}");
}

#[test]
fn bench_reports_every_variant_with_time_and_error() {
    let scene = scene("bench_report", SCENE);
    let context = validated();
    let messages = context.validation_messages();
    let dir = tempfile::tempdir().expect("temp dir");
    let options = BenchOptions {
        frames: 3,
        warmup: 1,
        readback: false,
        frames_in_flight: 1,
        only: Vec::new(),
        heatmaps: Some(dir.path().to_path_buf()),
        timing_only: false,
    };
    let report = run(&context, &scene, &options).expect("bench");
    let fp16 = context.device_info().shader_float16;
    drop(context);
    assert!(messages.instance_destroyed());
    assert_eq!(messages.count(), 0, "{:#?}", messages.texts());

    let names: Vec<&str> = report.variants.iter().map(|v| v.name.as_str()).collect();
    for expected in [
        "as given",
        "as given, generic pipeline",
        "depth pre-pass, EQUAL",
        "file triangle order",
        "front-to-back triangle order",
        "no back-face culling",
        "blinn-phong per fragment (baseline)",
        "phong",
        "per vertex (Gouraud)",
        "standard-z",
        "reversed-z",
    ] {
        assert!(
            names.contains(&expected),
            "missing variant {expected}: {names:?}"
        );
    }
    for v in &report.variants {
        assert!(
            v.min_ms > 0.0 && v.min_ms <= v.median_ms && v.median_ms <= v.max_ms,
            "{v:?}"
        );
        let error = v.error.as_ref().expect("errors measured");
        assert_eq!(error.non_finite, 0, "{v:?}");
        let heatmap = v.heatmap.as_ref().expect("heat map written");
        assert_eq!(
            image::image_dimensions(heatmap).expect("heat map PNG"),
            (96, 72)
        );
    }
    let row = |name: &str| {
        report
            .variants
            .iter()
            .find(|v| v.name == name)
            .and_then(|v| v.error.as_ref())
            .expect("row with errors")
    };
    assert!(row("blinn-phong per fragment (baseline)").max_lsb <= 1);
    // The generic pipeline computes what the specialised one does, only with more work.
    assert!(row("as given, generic pipeline").max_lsb <= row("as given").max_lsb.max(1));
    // Reordering whole triangles, or drawing the hidden back faces too, changes no visible point.
    for name in [
        "file triangle order",
        "front-to-back triangle order",
        "no back-face culling",
    ] {
        assert!(
            row(name).max_lsb <= row("as given").max_lsb.max(1),
            "{name}"
        );
    }
    // The pre-pass frame shades the same fragments with the same code, once each.
    assert!(row("depth pre-pass, EQUAL").max_lsb <= row("as given").max_lsb.max(1));
    assert!(
        row("phong").max_lsb <= 1,
        "phong is measured against phong truth"
    );
    // Gouraud misses the spot cone and highlights between vertices: a real model error.
    assert!(row("per vertex (Gouraud)").mean_lsb > 10.0 * row("phong").mean_lsb.max(0.001));
    if fp16 {
        // Half precision (11-bit significand) cannot reach the f32 rows' accuracy on highlights.
        let half = row("fp16");
        assert!(
            half.max_lsb >= row("blinn-phong per fragment (baseline)").max_lsb,
            "{half:?}"
        );
        assert!(half.max_relative > 1e-4, "{half:?}");
    }
    assert_eq!(report.frames, 3);
    assert!((report.fps - 1e3 / report.median_ms).abs() < 1e-9);

    let json: serde_json::Value = serde_json::to_value(&report).expect("serialises");
    for key in ["frames", "median_ms", "fps", "variants"] {
        assert!(json.get(key).is_some(), "JSON lacks {key}");
    }
    assert!(report.to_markdown().lines().count() >= 2 + report.variants.len());
}

#[test]
fn pipelined_frames_are_timed_and_leave_the_same_image() {
    let scene = scene("bench_pipelined", SCENE);
    let context = validated();
    let messages = context.validation_messages();
    {
        let mut renderer = Renderer::new(&context).expect("renderer");
        let alone = renderer
            .render(&scene, OutputFormat::Rgba8)
            .expect("render");
        let prepared = renderer
            .prepare(&scene, OutputFormat::Rgba8)
            .expect("prepare");
        // 9 frames, 3 in flight: the 4th..9th submissions wait for a fence, the first wait starts
        // the clock, so 5 intervals.
        let intervals = renderer
            .draw_pipelined(&prepared, 9, 3)
            .expect("pipelined frames");
        assert_eq!(intervals.len(), 5, "{intervals:?}");
        assert!(
            intervals.iter().all(|t| t.is_finite() && *t >= 0.0),
            "{intervals:?}"
        );
        renderer.draw(&prepared, true).expect("frame with readback");
        let after = renderer.read(&prepared).expect("read");
        assert!(
            alone.rgba == after.rgba,
            "pipelined frames changed the image"
        );
    }
    drop(context);
    assert!(messages.instance_destroyed());
    assert_eq!(messages.count(), 0, "{:#?}", messages.texts());
}

/// glmark2's cat scene's light, material and viewer (scripts/glmark2-compare.sh) on a sphere: what
/// the walk's glmark2 shaders hard-code.
const GLMARK2_LIKE: &str = r#"
[image]
width = 96
height = 72
format = "rgba8"
[camera]
eye = [0, 0, 3]
[shading]
model = "blinn-phong"
ambient = [0.1, 0.1, 0.1]
local_viewer = false
[materials.glmark2]
ambient = [1, 1, 1]
diffuse = [0, 0, 1]
specular = [1, 1, 1]
shininess = 100
[[objects]]
mesh = "sphere"
material = "glmark2"
cull = "back"
[[lights]]
type = "directional"
direction = [-20, -20, -10]
color = [0.8, 0.8, 0.8]
"#;

fn bench_options(only: &[&str], timing_only: bool) -> BenchOptions {
    BenchOptions {
        frames: 2,
        warmup: 1,
        readback: false,
        frames_in_flight: 1,
        only: only.iter().map(|s| s.to_string()).collect(),
        heatmaps: None,
        timing_only,
    }
}

#[test]
fn timing_only_runs_time_every_variant_and_measure_no_error() {
    let scene = scene("bench_timing_only", SCENE);
    let context = validated();
    let messages = context.validation_messages();
    let only = ["as-given", "phong"];
    let timed = run(&context, &scene, &bench_options(&only, true)).expect("bench");
    let measured = run(&context, &scene, &bench_options(&only, false)).expect("bench");
    drop(context);
    assert!(messages.instance_destroyed());
    assert_eq!(messages.count(), 0, "{:#?}", messages.texts());
    assert!(timed.timing_only && !measured.timing_only);
    let names = |r: &illum::bench::BenchReport| {
        r.variants
            .iter()
            .map(|v| v.name.clone())
            .collect::<Vec<_>>()
    };
    assert_eq!(names(&timed), ["as given", "phong"]);
    assert_eq!(names(&timed), names(&measured));
    for v in &timed.variants {
        assert!(
            v.error.is_none() && v.min_ms > 0.0 && v.median_ms.is_finite(),
            "{v:?}"
        );
    }
    assert!(measured.variants.iter().all(|v| v.error.is_some()));
    // The table says so instead of printing numbers.
    let table = timed.to_markdown();
    assert!(
        table
            .lines()
            .last()
            .is_some_and(|l| l.ends_with("| – | – | – | – | – | – |")),
        "{table}"
    );
    let json: serde_json::Value = serde_json::to_value(&timed).expect("serialises");
    assert!(json["variants"][0]["error"].is_null());
}

#[test]
fn heat_maps_need_the_error_measured() {
    let scene = scene("bench_timing_only_heatmaps", SCENE);
    let context = validated();
    let mut options = bench_options(&["as-given"], true);
    options.heatmaps = Some(std::env::temp_dir());
    let error = run(&context, &scene, &options).expect_err("refused");
    assert!(error.to_string().contains("timing-only"), "{error}");
}

#[test]
fn the_walk_from_glmark2_shaders_is_timed_and_within_the_contract() {
    let context = validated();
    let messages = context.validation_messages();
    let cat = scene("bench_walk", GLMARK2_LIKE);
    let walk = run(&context, &cat, &bench_options(&["walk"], false)).expect("bench");
    // A positional light: glmark2's shaders and the walk steps do not apply; the walk back does.
    let point = GLMARK2_LIKE.replace(
        "type = \"directional\"",
        "type = \"point\"\nposition = [2, 2, 2]",
    );
    let point = run(
        &context,
        &scene("bench_walk_point", &point),
        &bench_options(&["walk"], false),
    )
    .expect("bench");
    drop(context);
    assert!(messages.instance_destroyed());
    assert_eq!(messages.count(), 0, "{:#?}", messages.texts());

    let names: Vec<&str> = walk.variants.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names.len(), 9, "{names:?}");
    assert!(names[0].starts_with("walk 0") && names[8].starts_with("walk back 3"));
    for v in &walk.variants {
        let e = v.error.as_ref().expect("measured");
        println!("{}: {e:?}", v.name);
        assert_eq!(e.non_finite, 0, "{}", v.name);
        // glmark2's shaders (constants to 6 digits, no [n.L > 0] gate) and its arithmetic on
        // illum's data (no gate) may miss by a little more; every other step is the contract's.
        let bound = if v.name.starts_with("walk 0") || v.name.starts_with("walk 1") {
            2
        } else {
            1
        };
        assert!(e.max_lsb <= bound, "{}: {e:?}", v.name);
    }
    for v in &point.variants {
        println!("point light, {}: {:?}", v.name, v.error);
    }
    let names: Vec<&str> = point.variants.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names.len(), 3, "{names:?}");
    assert!(names.iter().all(|n| n.starts_with("walk back")));
    assert!(point
        .variants
        .iter()
        .all(|v| v.error.as_ref().is_some_and(|e| e.max_lsb <= 1)));
}
