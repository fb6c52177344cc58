//! Error-bounded tiled light culling (`docs/culling.md`), under the validation layer with
//! synchronisation validation.
//!
//! The compute pass alone: over the depth image of a ground plane seen at a slant (background above
//! the horizon), with 1024 overlapping point and spot lights of range-limited attenuation, the GPU's
//! tile lists are checked against the f64 bounds of `reference::culling` for the same tiles: every
//! dropped light's exact bound sums to at most epsilon per tile, nothing that can never be culled is
//! dropped, and the GPU keeps few more lights than the f64 statement of its two-stage rule.
//!
//! The whole culled frame: against the unculled frame and the f64 equation with every light, at
//! the G-buffer's points.

mod common;
#[path = "common/scattered.rs"]
mod scattered;

use glam::{DVec3, DVec4};
use illum::gpu::{Context, ContextOptions};
use illum::reference::culling::{
    block_bounds, block_of, select, select_crude, select_two_level, tile_bounds, tile_counts,
    CullLights, LightBound,
};
use illum::reference::shade_gbuffer;
use illum::render::cull_pass::{bin_depth_image, clear_depth, TileBins, EMPTY_TILE};
use illum::render::{FrameOptions, FrameShape, Renderer};
use illum::scene::{OutputFormat, Scene};
use scattered::scattered_lights;

fn ground_scene(lights: usize) -> Scene {
    let mut scene = common::scene(
        "culling_ground",
        &format!(
            "{}[[lights]]\ntype = \"directional\"\n",
            scattered::ground_toml(192, 128)
        ),
    );
    scene.lights.extend(scattered_lights(lights, 7, true));
    scene
}

/// The depth image of the plane (y = 0, |x|, |z| <= 40) alone (the sphere is left out: the pass only needs some
/// depth image), f64 ray-plane intersections rounded to f32; the clear value above the horizon.
fn ground_depth(scene: &Scene) -> Vec<f32> {
    let (w, h) = (scene.image.width, scene.image.height);
    let projection = scene.camera.projection(scene.aspect());
    let inverse = projection.inverse();
    let view = scene.camera.view();
    // The plane in eye space: a point and the normal.
    let origin = view.transform_point3(DVec3::ZERO);
    let normal = view.transform_vector3(DVec3::Y);
    let clear = clear_depth(scene.camera.depth);
    let mut depth = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let ndc_x = 2.0 * (f64::from(x) + 0.5) / f64::from(w) - 1.0;
            let ndc_y = 2.0 * (f64::from(y) + 0.5) / f64::from(h) - 1.0;
            let far = inverse * DVec4::new(ndc_x, ndc_y, 0.5, 1.0);
            let dir = (far.truncate() / far.w).normalize();
            let denom = dir.dot(normal);
            let t = origin.dot(normal) / denom;
            if denom >= 0.0 || t <= 0.0 || t > 1e4 {
                depth.push(clear);
                continue;
            }
            let p = dir * t;
            let world = view.inverse().transform_point3(p);
            if world.x.abs() > 40.0 || world.z.abs() > 40.0 {
                depth.push(clear);
                continue;
            }
            let clip = projection * p.extend(1.0);
            depth.push((clip.z / clip.w) as f32);
        }
    }
    depth
}

fn validated_context() -> Context {
    Context::new(&ContextOptions {
        validation: true,
        device: None,
    })
    .expect("a Vulkan device with the validation layer")
}

/// Runs the pass on a fresh validated context and asserts the layer stayed silent (leaks included).
fn bin_validated(scene: &Scene, depth: &[f32], epsilon: f64) -> TileBins {
    let context = validated_context();
    let messages = context.validation_messages();
    let bins = bin_depth_image(&context, scene, depth, epsilon).expect("binning");
    drop(context);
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
    bins
}

/// Per tile, the f64 sum of the exact bounds of the lights the GPU dropped; panics if it dropped
/// a light that may never be dropped.
fn dropped_exact(bins: &TileBins, bounds: &[Option<Vec<LightBound>>]) -> Vec<f64> {
    bounds
        .iter()
        .enumerate()
        .map(|(tile, b)| {
            let kept = bins.kept(tile);
            let Some(b) = b else {
                assert!(
                    kept.is_empty(),
                    "tile {tile} has no surface but keeps {kept:?}"
                );
                return 0.0;
            };
            let mut is_kept = vec![false; b.len()];
            kept.iter().for_each(|&j| is_kept[j] = true);
            b.iter()
                .enumerate()
                .filter(|(j, _)| !is_kept[*j])
                .map(|(j, bound)| match bound {
                    LightBound::Zero => 0.0,
                    LightBound::At(x) => *x,
                    LightBound::Always => {
                        panic!("tile {tile} dropped light {j}, which has no range")
                    }
                })
                .sum()
        })
        .collect()
}

#[test]
fn gpu_binning_keeps_the_bound_and_culls_near_the_f64_optimum() {
    let scene = ground_scene(1024);
    let depth = ground_depth(&scene);
    let lights = CullLights::new(&scene);
    assert_eq!(lights.lights.len(), 1024);
    let clear = clear_depth(scene.camera.depth);
    let bounds = tile_bounds(&scene, &lights, &depth, clear);
    let blocks = block_bounds(&scene, &lights, &depth, clear);
    let (width, height) = (scene.image.width, scene.image.height);
    let (tiles_x, tiles_y) = tile_counts(width, height);
    let surface_tiles = bounds.iter().filter(|b| b.is_some()).count();
    assert!(surface_tiles > 0 && surface_tiles < (tiles_x * tiles_y) as usize);

    for epsilon in [0.5 / 255.0, 2.0 / 255.0] {
        let bins = bin_validated(&scene, &depth, epsilon);
        // The guarantee: per tile, the exact bounds of every light the GPU did not keep sum to
        // at most epsilon.
        let dropped = dropped_exact(&bins, &bounds);
        let worst = dropped.iter().copied().fold(0.0, f64::max);
        assert!(
            worst <= epsilon,
            "epsilon {epsilon}: a tile dropped {worst} in exact bounds"
        );

        let (mut gpu_kept, mut two_level_kept, mut f64_kept, mut crude_kept) = (0, 0, 0, 0);
        for (tile, b) in bounds.iter().enumerate() {
            let stats = bins.stats[tile];
            let kept = bins.kept(tile);
            assert_eq!(
                stats.kept as usize,
                kept.len(),
                "tile {tile}: count and list disagree"
            );
            assert!(
                kept.windows(2).all(|w| w[0] < w[1]),
                "tile {tile}: list not in increasing order: {kept:?}"
            );
            let Some(b) = b else {
                assert_eq!(stats.tau, EMPTY_TILE);
                assert!(kept.is_empty());
                continue;
            };
            assert!(
                f64::from(stats.dropped_bound) <= epsilon,
                "tile {tile}: {stats:?}"
            );
            let (tx, ty) = (tile as u32 % tiles_x, tile as u32 / tiles_x);
            let block = blocks[block_of(tx, ty, width, height)]
                .as_ref()
                .expect("a tile with surface lies in a block with surface");
            let two_level = select_two_level(block, b, epsilon);
            // The GPU drops whole histogram bins (8 per octave of bound / epsilon) at both stages
            // and its f32 margins add about 1e-3, so it keeps a little more than the f64 rule:
            // per tile at most 25% more, plus 2.
            assert!(
                kept.len() as f64 <= two_level.kept.len() as f64 * 1.25 + 2.0,
                "tile {tile}: GPU keeps {}, f64 two-level rule {}",
                kept.len(),
                two_level.kept.len()
            );
            gpu_kept += kept.len();
            two_level_kept += two_level.kept.len();
            f64_kept += select(b, epsilon).kept.len();
            crude_kept += select_crude(b, epsilon, lights.cullable_count()).kept.len();
        }
        let n = surface_tiles as f64;
        let (gpu, two_level, f64_opt, crude) = (
            gpu_kept as f64 / n,
            two_level_kept as f64 / n,
            f64_kept as f64 / n,
            crude_kept as f64 / n,
        );
        println!(
            "epsilon {:.2}/255: mean kept per surface tile: GPU {gpu:.2}, f64 two-level rule {two_level:.2}, \
             f64 per-tile rule {f64_opt:.2}, crude epsilon/N split {crude:.1} (of 1024; {surface_tiles} surface tiles)",
            epsilon * 255.0,
        );
        // Near the f64 statement of the same rule, and culling: a small fraction of the 1024
        // lights, and fewer than the crude split keeps.
        assert!(gpu <= two_level * 1.1 + 0.1, "GPU {gpu} vs f64 {two_level}");
        assert!(two_level >= f64_opt, "the per-tile rule is the optimum");
        assert!(gpu < 1024.0 / 4.0, "mean kept {gpu}");
        assert!(gpu < crude, "per-tile rule {gpu} vs crude split {crude}");
    }
}

#[test]
fn epsilon_zero_keeps_every_light_that_can_reach_the_tile() {
    let scene = ground_scene(256);
    let depth = ground_depth(&scene);
    let lights = CullLights::new(&scene);
    let bounds = tile_bounds(&scene, &lights, &depth, clear_depth(scene.camera.depth));
    let bins = bin_validated(&scene, &depth, 0.0);
    for (tile, b) in bounds.iter().enumerate() {
        let Some(b) = b else { continue };
        let kept = bins.kept(tile);
        let reachable: Vec<usize> = (0..b.len()).filter(|&j| b[j] != LightBound::Zero).collect();
        // The GPU keeps every light the f64 bound says can reach the tile; at most the few the
        // cone margin keeps besides.
        assert!(
            reachable.iter().all(|j| kept.contains(j)),
            "tile {tile}: reachable {reachable:?}, kept {kept:?}"
        );
        assert!(
            kept.len() <= reachable.len() + 2,
            "tile {tile}: {} vs {}",
            kept.len(),
            reachable.len()
        );
        assert_eq!(bins.stats[tile].dropped_bound, 0.0);
    }
}

/// Point and spot lights of constant attenuation with a `range`: only the range makes them
/// cullable. The bound holds per tile at epsilon 0.5/255, and at epsilon 0 a tile drops exactly the
/// lights whose range ends before it (the f64 bound's exact zeros), keeping every light that reaches
/// it.
#[test]
fn ranged_lights_are_cut_off_at_their_range() {
    let mut scene = ground_scene(256);
    for (i, light) in scene.lights.iter_mut().skip(1).enumerate() {
        light.attenuation = DVec3::X;
        light.color *= 20.0;
        light.range = Some(1.5 + f64::from(i as u32 % 8) * 0.5);
    }
    let depth = ground_depth(&scene);
    let lights = CullLights::new(&scene);
    assert_eq!(lights.cullable_count(), 256);
    let bounds = tile_bounds(&scene, &lights, &depth, clear_depth(scene.camera.depth));
    let surface: Vec<&Vec<LightBound>> = bounds.iter().flatten().collect();
    let zeros = surface
        .iter()
        .flat_map(|b| b.iter())
        .filter(|b| **b == LightBound::Zero)
        .count();
    // Most lights are out of range of most tiles.
    assert!(zeros > surface.len() * 256 / 2, "{zeros} exact zeros");
    for epsilon in [0.0, 0.5 / 255.0] {
        let bins = bin_validated(&scene, &depth, epsilon);
        let dropped = dropped_exact(&bins, &bounds);
        let worst = dropped.iter().copied().fold(0.0, f64::max);
        assert!(
            worst <= epsilon,
            "epsilon {epsilon}: a tile dropped {worst}"
        );
        let mut kept_total = 0;
        for (tile, b) in bounds.iter().enumerate() {
            let Some(b) = b else { continue };
            let kept = bins.kept(tile);
            kept_total += kept.len();
            if epsilon == 0.0 {
                let reachable: Vec<usize> =
                    (0..b.len()).filter(|&j| b[j] != LightBound::Zero).collect();
                assert!(
                    reachable.iter().all(|j| kept.contains(j)),
                    "tile {tile}: reachable {reachable:?}, kept {kept:?}"
                );
                // The range's margin keeps at most a few lights whose range ends just short.
                assert!(
                    kept.len() <= reachable.len() + 4,
                    "tile {tile}: {} vs {}",
                    kept.len(),
                    reachable.len()
                );
            }
        }
        let mean = kept_total as f64 / surface.len() as f64;
        println!(
            "epsilon {:.1}/255: mean kept {mean:.2} of 256 ranged lights",
            epsilon * 255.0
        );
        assert!(mean < 256.0 / 4.0, "mean kept {mean}");
    }
}

/// Tiles cut by the image's edges (150 x 97: the last column of tiles is 6 pixels wide, the last
/// row 1 pixel high) in blocks only partly inside the image: the bound holds in every tile, epsilon
/// 0 keeps every light that can reach a tile, and the culled frame at epsilon 0 is the unculled one.
#[test]
fn partial_tiles_and_blocks_keep_the_bound() {
    let mut scene = ground_scene(512);
    scene.image.width = 150;
    scene.image.height = 97;
    let depth = ground_depth(&scene);
    let lights = CullLights::new(&scene);
    let bounds = tile_bounds(&scene, &lights, &depth, clear_depth(scene.camera.depth));
    assert_eq!(bounds.len(), 10 * 7);
    for epsilon in [0.0, 0.5 / 255.0] {
        let bins = bin_validated(&scene, &depth, epsilon);
        let dropped = dropped_exact(&bins, &bounds);
        for (tile, &d) in dropped.iter().enumerate() {
            assert!(d <= epsilon, "epsilon {epsilon}, tile {tile}: dropped {d}");
        }
        if epsilon == 0.0 {
            for (tile, b) in bounds.iter().enumerate() {
                let Some(b) = b else { continue };
                let kept = bins.kept(tile);
                assert!(
                    (0..b.len())
                        .filter(|&j| b[j] != LightBound::Zero)
                        .all(|j| kept.contains(&j)),
                    "tile {tile} dropped a light that reaches it"
                );
            }
        }
    }
    scene.culling.min_lights = 1;
    scene.culling.epsilon = Some(0.0);
    let (culled, bins) = render_culled(&scene);
    assert!(bins.is_some(), "drawn culled");
    scene.culling.enabled = false;
    let (unculled, _) = render_culled(&scene);
    assert!(
        culled == unculled,
        "epsilon 0 changed the image at the edges"
    );
}

/// Two exactly coincident planes, red drawn first and blue second: the single pass keeps the first
/// surface drawn at equal depth (the depth test is strict). The EQUAL pass after a depth pre-pass
/// passes both, so a stencil test keeps only the first fragment per pixel: the culled frame and the
/// pre-pass frame show red, bit for bit as the single pass does.
#[test]
fn coincident_surfaces_keep_the_first_drawn_under_equal() {
    let toml = "[image]\nwidth = 64\nheight = 48\nformat = \"rgba32f\"\n\
        [camera]\neye = [0, 3, 3]\ntarget = [0, 0, 0]\n\
        [materials.red]\ndiffuse = [0.9, 0.1, 0.1]\n\
        [materials.blue]\ndiffuse = [0.1, 0.1, 0.9]\n\
        [[objects]]\nmesh = \"plane\"\nmaterial = \"red\"\nscale = 4\n\
        [[objects]]\nmesh = \"plane\"\nmaterial = \"blue\"\nscale = 4\n\
        [[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\nattenuation = [1, 0, 1]\n\
        [culling]\nmin_lights = 1\nepsilon = 0\n";
    let mut scene = common::scene("culling_coincident", toml);
    let (culled, bins) = render_culled(&scene);
    assert!(bins.is_some(), "drawn culled");
    scene.culling.enabled = false;
    let (single, none) = render_culled(&scene);
    assert!(none.is_none());
    let red = single.chunks_exact(4).filter(|p| p[0] > p[2]).count();
    assert!(
        red > 1000,
        "the single pass shows the first plane: {red} red pixels"
    );
    assert!(culled == single, "the culled frame shows the second plane");

    let context = validated_context();
    let messages = context.validation_messages();
    let pre_pass = {
        let mut renderer = Renderer::new(&context).expect("renderer");
        let prepared = renderer
            .prepare_as(
                &scene,
                OutputFormat::Rgba32f,
                &FrameOptions {
                    shape: FrameShape::PrePass,
                    ..FrameOptions::default()
                },
            )
            .expect("prepare");
        // The depth pre-pass's and the EQUAL pass's pipelines: no plain pass.
        assert_eq!(renderer.stats().pipelines_created, 2);
        renderer.draw(&prepared, true).expect("draw");
        renderer.read(&prepared).expect("read").rgba
    };
    drop(context);
    assert_eq!(messages.count(), 0, "validation: {:#?}", messages.texts());
    assert!(
        pre_pass == single,
        "the pre-pass frame shows the second plane"
    );
}

/// Culled frames of one key, size and light count share their render passes and pipelines (a
/// sweep compiles them once): moving a light builds nothing, a light fewer builds the culled
/// frame's two graphics pipelines again. The plain pass, which a culled frame never draws, is
/// never built.
#[test]
fn culled_frames_share_their_pipelines() {
    let context = validated_context();
    let messages = context.validation_messages();
    let mut scene = ground_scene(64);
    scene.culling.min_lights = 1;
    let images = {
        let mut renderer = Renderer::new(&context).expect("renderer");
        let mut render = |scene: &Scene| {
            let prepared = renderer
                .prepare(scene, OutputFormat::Rgba32f)
                .expect("prepare");
            assert!(prepared.tile_bins().is_some(), "drawn culled");
            renderer.draw(&prepared, true).expect("draw");
            let image = renderer.read(&prepared).expect("read").rgba;
            (image, renderer.stats().pipelines_created)
        };
        let (first, built) = render(&scene);
        // The tiled frame's depth and lit pipelines, and no plain pass.
        assert_eq!(built, 2);
        scene.lights[1].position.x += 0.25;
        let (moved, again) = render(&scene);
        assert_eq!(again, built, "moving a light rebuilt pipelines");
        scene.lights.pop();
        let (_, fewer) = render(&scene);
        assert_eq!(fewer, built + 2, "a light fewer is another specialisation");
        [first, moved]
    };
    drop(context);
    assert_eq!(messages.count(), 0, "validation: {:#?}", messages.texts());
    assert!(images[0] != images[1], "the moved light changed the image");
}

/// A culled headless frame copies its tile lists to the host only when asked: by default it has
/// no host copy of them (only the image's readback buffer) and `tile_bins` says how to ask; asked
/// for, the lists come back, one per tile, and the image is the same to the bit.
#[test]
fn tile_lists_are_read_back_only_when_asked() {
    let context = validated_context();
    let messages = context.validation_messages();
    let mut scene = ground_scene(64);
    scene.culling.min_lights = 1;
    let image_bytes = u64::from(scene.image.width) * u64::from(scene.image.height) * 16;
    let (plain, asked) = {
        let mut renderer = Renderer::new(&context).expect("renderer");
        let frame = |renderer: &mut Renderer| {
            let prepared = renderer
                .prepare(&scene, OutputFormat::Rgba32f)
                .expect("prepare");
            renderer.draw(&prepared, true).expect("draw");
            let image = renderer.read(&prepared).expect("read").rgba;
            let bins = prepared.tile_bins().expect("drawn culled");
            (image, prepared.host_readback_bytes(), bins)
        };
        let plain = frame(&mut renderer);
        renderer.set_tile_readback(true);
        (plain, frame(&mut renderer))
    };
    drop(context);
    assert_eq!(messages.count(), 0, "validation: {:#?}", messages.texts());

    let (plain_image, plain_bytes, plain_bins) = plain;
    assert_eq!(plain_bytes, image_bytes, "only the image is read back");
    let message = plain_bins
        .expect_err("no tile lists without asking")
        .to_string();
    assert!(message.contains("set_tile_readback"), "{message}");

    let (asked_image, asked_bytes, asked_bins) = asked;
    let bins = asked_bins.expect("tile lists read back when asked");
    let tiles = bins.tiles_x as usize * bins.tiles_y as usize;
    assert_eq!(
        (bins.tiles_x, bins.tiles_y),
        (
            scene.image.width.div_ceil(16),
            scene.image.height.div_ceil(16)
        )
    );
    assert_eq!(bins.lists.len(), tiles * (1 + bins.list_capacity));
    assert_eq!(bins.stats.len(), tiles);
    let copies = (bins.lists.len() * 4 + std::mem::size_of_val(bins.stats.as_slice())) as u64;
    assert_eq!(asked_bytes, image_bytes + copies);
    let kept = bins.mean_kept();
    assert!(
        kept > 0.0 && kept < bins.light_count as f64,
        "mean kept {kept} of {} lights",
        bins.light_count
    );
    assert!(asked_image == plain_image, "asking changed the image");
}

/// Renders `scene` on a fresh validated context: the image and, when it was drawn culled, the
/// tile bins; asserts the layer stayed silent.
fn render_culled(scene: &Scene) -> (Vec<f32>, Option<TileBins>) {
    let context = validated_context();
    let messages = context.validation_messages();
    let result = {
        let mut renderer = Renderer::new(&context).expect("renderer");
        renderer.set_tile_readback(true);
        let prepared = renderer
            .prepare(scene, OutputFormat::Rgba32f)
            .expect("prepare");
        renderer.draw(&prepared, true).expect("draw");
        let image = renderer.read(&prepared).expect("read").rgba;
        let bins = prepared.tile_bins().map(|b| b.expect("tile bins"));
        (image, bins)
    };
    drop(context);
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
    result
}

/// The f64 equation at the G-buffer's points (where the lit pass shaded), with every light.
fn gbuffer_truth(scene: &Scene) -> Vec<Option<DVec3>> {
    let context = validated_context();
    let messages = context.validation_messages();
    let gbuffer = Renderer::new(&context)
        .expect("renderer")
        .gbuffer(scene)
        .expect("g-buffer");
    drop(context);
    assert_eq!(
        messages.count(),
        0,
        "validation messages: {:#?}",
        messages.texts()
    );
    shade_gbuffer(scene, &gbuffer.position, &gbuffer.normal_material)
}

/// The renderer's own f32 error at a linear value (docs/accuracy.md: 1.25e-5 relative per light
/// evaluation, plus 6.1e-5 for the f32 sum of up to 1025 non-negative terms), with an absolute
/// floor.
fn f32_budget(value: f64) -> f64 {
    1e-4 * value.abs() + 1e-6
}

struct Errors {
    /// Largest |culled - unculled| over every pixel, channel by channel.
    against_unculled: f64,
    /// Largest |culled - f64| minus the f32 budget, over the pixels where the unculled render is
    /// within the budget of f64 (elsewhere an f32 branch flip, not culling, decides).
    against_f64: f64,
    /// Pixels left out of `against_f64`.
    flipped: usize,
    compared: usize,
}

fn errors(culled: &[f32], unculled: &[f32], truth: &[Option<DVec3>]) -> Errors {
    let mut e = Errors {
        against_unculled: 0.0,
        against_f64: 0.0,
        flipped: 0,
        compared: 0,
    };
    for (i, t) in truth.iter().enumerate() {
        for c in 0..3 {
            let (a, b) = (f64::from(culled[i * 4 + c]), f64::from(unculled[i * 4 + c]));
            e.against_unculled = e.against_unculled.max((a - b).abs());
        }
        let Some(t) = t else { continue };
        let t = t.to_array();
        if (0..3).any(|c| (f64::from(unculled[i * 4 + c]) - t[c]).abs() > f32_budget(t[c])) {
            e.flipped += 1;
            continue;
        }
        e.compared += 1;
        for c in 0..3 {
            let excess = (f64::from(culled[i * 4 + c]) - t[c]).abs() - f32_budget(t[c]);
            e.against_f64 = e.against_f64.max(excess);
        }
    }
    e
}

/// The whole culled frame (pre-pass, culling, lit pass with EQUAL) against the same scene drawn
/// with every light and against the f64 equation with every light: within epsilon plus the f32
/// budget per pixel, with most lights culled. A large epsilon shows the comparison can fail.
#[test]
fn culled_frames_stay_within_epsilon_of_every_light() {
    let lights = 1024;
    let mut scene = ground_scene(lights);
    let truth = gbuffer_truth(&scene);
    scene.culling.enabled = false;
    let (unculled, none) = render_culled(&scene);
    assert!(none.is_none());
    scene.culling.enabled = true;
    let small = 0.5 / 255.0;
    let mut measured = Vec::new();
    for epsilon in [0.0, small, 2.0 / 255.0, 40.0 / 255.0] {
        scene.culling.epsilon = Some(epsilon);
        let (culled, bins) = render_culled(&scene);
        let bins = bins.expect("drawn culled");
        let e = errors(&culled, &unculled, &truth);
        let worst_dropped = bins
            .stats
            .iter()
            .map(|s| f64::from(s.dropped_bound))
            .fold(0.0, f64::max);
        println!(
            "epsilon {:.1}/255: mean kept {:.1} of {lights} per surface tile; max |culled - unculled| {:.3e}, \
             max |culled - f64| beyond the f32 budget {:.3e} ({} pixels compared, {} left out), \
             largest dropped bound {worst_dropped:.3e}",
            epsilon * 255.0,
            bins.mean_kept(),
            e.against_unculled,
            e.against_f64,
            e.compared,
            e.flipped,
        );
        assert!(
            e.compared > 10_000 && e.flipped * 1000 < e.compared,
            "{} / {}",
            e.flipped,
            e.compared
        );
        assert!(worst_dropped <= epsilon);
        assert!(
            e.against_unculled <= epsilon + 2.0 * f32_budget(1.0),
            "{}",
            e.against_unculled
        );
        assert!(e.against_f64 <= epsilon, "{}", e.against_f64);
        if epsilon == 0.0 {
            // Only exact zeros go, and the kept lights are summed in the same order.
            assert!(culled == unculled, "epsilon 0 changed the image");
        }
        measured.push((epsilon, bins.mean_kept(), e.against_f64));
    }
    // Culling culls at the default epsilon...
    assert!(measured[1].1 < lights as f64 / 16.0, "{measured:?}");
    // ...and the comparison is sensitive: with epsilon = 40/255 the error exceeds the default's.
    assert!(measured[3].2 > small, "{measured:?}");
}

/// The `[culling]` table: defaults, the checks that name the key, and `min_lights` deciding
/// whether a scene is drawn culled.
#[test]
fn culling_table_is_parsed_and_checked() {
    let path = std::path::Path::new("culling.toml");
    let defaults = Scene::from_str("", path).expect("empty scene");
    assert!(defaults.culling.enabled && defaults.culling.epsilon.is_none());
    assert_eq!(
        defaults.culling.epsilon_for(OutputFormat::Rgba8),
        0.5 / 255.0
    );
    assert_eq!(
        defaults.culling.epsilon_for(OutputFormat::Srgb8),
        0.5 / 255.0 / 12.92
    );
    let set = Scene::from_str(
        "[culling]\nepsilon = 0\nmin_lights = 3\nenabled = false\n",
        path,
    )
    .expect("culling table");
    assert_eq!(
        (
            set.culling.epsilon,
            set.culling.min_lights,
            set.culling.enabled
        ),
        (Some(0.0), 3, false)
    );
    for (toml, key) in [
        ("[culling]\nepsilon = -0.1\n", "culling.epsilon"),
        ("[culling]\nmin_lights = -1\n", "culling.min_lights"),
        ("[culling]\nradius = 1\n", "radius"),
    ] {
        let message = Scene::from_str(toml, path).expect_err(toml).to_string();
        assert!(message.contains(key), "{toml}: {message}");
    }
    // Two point lights are below the default min_lights: drawn unculled; with min_lights = 2, culled.
    let mut scene = ground_scene(2);
    assert!(render_culled(&scene).1.is_none());
    scene.culling.min_lights = 2;
    assert!(render_culled(&scene).1.is_some());
}
