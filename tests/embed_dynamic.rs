//! illum drawn inside the host engine's own `vkCmdBeginRendering` scope (`examples/embed.rs`
//! with `DrawPath::Dynamic`), and the depth convention taken from the engine's target: every frame
//! within 1 LSB (8-bit) of illum's headless render away from edges, with the validation layer and
//! synchronisation validation on in the engine's instance and no message at all. Layer 1.3.239
//! does not track dynamic-rendering attachments, so each dynamic case is also run through the
//! render-pass path (`Renderer::record`), where synchronisation validation sees the same work.

mod common;

#[path = "common/scattered.rs"]
mod scattered;

#[path = "../examples/embed.rs"]
#[allow(dead_code)] // the example's `main` is not called here
mod embed;

use std::path::Path;

use illum::output::quantize_image;
use illum::reference::render_reference_as;
use illum::render::DepthTest;
use illum::scene::{OutputFormat, Scene};

fn showcase() -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/showcase.toml");
    Scene::load(&path).expect("examples/showcase.toml")
}

/// 64 range-limited lights over a ground plane: a scene the headless renderer draws culled.
fn culled_ground(name: &str) -> Scene {
    let toml = format!(
        "{}[[lights]]\ntype = \"directional\"\n\
         [[lights]]\ntype = \"point\"\nposition = [3, 1, 2]\nattenuation = [1, 0, 0.5]\n",
        scattered::ground_toml(160, 96)
    );
    let mut scene = common::scene(name, &toml);
    scene
        .lights
        .extend(scattered::scattered_lights(64, 7, true));
    scene
}

fn assert_no_messages(run: &embed::Run) {
    assert!(
        run.validation_messages.is_empty(),
        "validation messages: {:#?}",
        run.validation_messages
    );
}

/// The largest channel difference of each pixel, in 8-bit LSB.
fn pixel_lsb(a: &[u8], b: &[u8]) -> Vec<u8> {
    a.chunks_exact(4)
        .zip(b.chunks_exact(4))
        .map(|(p, q)| (0..4).map(|c| p[c].abs_diff(q[c])).max().unwrap_or(0))
        .collect()
}

/// Every frame of `run` (frame k showing `scene_at(k)`) within 1 LSB of the headless render away
/// from edges, with at least half of the pixels compared.
fn assert_matches_headless(run: &embed::Run, scene_at: impl Fn(u64) -> Scene, what: &str) {
    assert_matches(run, scene_at, what, true);
}

/// [`assert_matches_headless`], every pixel compared where `!away_from_edges` (a culled frame
/// against the headless culled frame: the same rasterisation of the same geometry).
fn assert_matches(
    run: &embed::Run,
    scene_at: impl Fn(u64) -> Scene,
    what: &str,
    away_from_edges: bool,
) {
    assert_no_messages(run);
    for (frame, image) in run.frames.iter().enumerate() {
        let scene = scene_at(frame as u64);
        let headless = common::render_validated(&scene, OutputFormat::Rgba8);
        let expected = quantize_image(&headless.rgba, OutputFormat::Rgba8);
        let mask = if away_from_edges {
            render_reference_as(&scene, OutputFormat::Rgba8).edge_mask()
        } else {
            vec![false; image.len() / 4]
        };
        let lsb = pixel_lsb(image, &expected);
        let compared: Vec<u8> = lsb
            .iter()
            .zip(&mask)
            .filter(|(_, &edge)| !edge)
            .map(|(&d, _)| d)
            .collect();
        let worst = compared.iter().copied().max().unwrap_or(u8::MAX);
        println!(
            "{what}, frame {frame}: {} pixels compared, max {worst} LSB",
            compared.len()
        );
        assert!(
            worst <= 1,
            "{what}, frame {frame}: {worst} LSB from the headless render"
        );
        assert!(compared.len() * 2 >= lsb.len(), "{what}: too few pixels");
    }
}

fn moved(base: &Scene, frame: u64) -> Scene {
    let mut scene = base.clone();
    let (index, light) = embed::light_at(&scene, frame).expect("a point light");
    scene.lights[index] = light;
    scene
}

/// The showcase (4x MSAA, resolved by the engine's rendering scope) drawn inside the engine's
/// scope, frame after frame with a moving light, and the same through illum's render pass: both
/// match the headless renders.
#[test]
fn dynamic_rendering_frames_match_headless_renders() {
    let base = showcase();
    assert!(base.image.samples > 1, "the showcase is multisampled");
    let dynamic = embed::run_with(
        &base,
        3,
        1,
        &[],
        embed::Options::dynamic(),
        embed::move_light,
    )
    .expect("dynamic-rendering run");
    assert_matches_headless(&dynamic, |f| moved(&base, f), "dynamic rendering");
    assert_eq!(
        dynamic
            .stats
            .last()
            .map(|s| (s.render_passes_created, s.framebuffers_created)),
        Some((0, 0)),
        "a dynamic-rendering host gets no render pass or framebuffer"
    );
    // Two frames per command buffer through the render pass: synchronisation validation checks
    // the same draws against the previous frame's.
    let passes = embed::run_batched(&base, 4, 2, embed::move_light).expect("render-pass run");
    assert_matches_headless(&passes, |f| moved(&base, f), "render pass");
}

/// A culled scene in the engine's scope: the depth pre-pass and the culling pass are recorded by
/// `prepare_frame`, before the scope; the draws inside it read the tile lists.
#[test]
fn culled_scene_inside_a_dynamic_rendering_scope() {
    let base = culled_ground("embed_dynamic_culled");
    let scene_at = |frame: u64| moved(&base, frame);
    let run = embed::run_with(
        &base,
        3,
        2,
        &[],
        embed::Options::dynamic(),
        |live, frame| live.set_lights(&scene_at(frame).lights),
    )
    .expect("dynamic-rendering run");
    let pipelines: Vec<u64> = run.stats.iter().map(|s| s.pipelines_created).collect();
    assert_eq!(
        pipelines,
        [2, 2, 2],
        "the pre-pass and the culled lit pass, once"
    );
    assert_matches(&run, scene_at, "culled, dynamic rendering", false);
}

/// A culled scene drawn at a non-zero viewport offset of a larger attachment (its tile grid starts
/// at the viewport's offset, `TileGridBlock.origin`): the viewport's pixels match the headless
/// culled render within 1 LSB at every pixel, under validation. The offset is not a multiple of
/// the 16-pixel tile, so a grid left at (0, 0) would read neighbouring tiles' lists.
#[test]
fn culled_scene_in_an_offset_viewport_matches_its_headless_render() {
    let base = culled_ground("embed_dynamic_culled_offset");
    let scene_at = |frame: u64| moved(&base, frame);
    let options = embed::Options {
        viewport_offset: illum::ash::vk::Offset2D { x: 37, y: 21 },
        ..embed::Options::dynamic()
    };
    let run = embed::run_with(&base, 2, 1, &[], options, |live, frame| {
        live.set_lights(&scene_at(frame).lights)
    })
    .expect("dynamic-rendering run in an offset viewport");
    assert_matches(&run, scene_at, "culled, offset viewport", false);
}

/// After `Renderer::warm`, a culled live scene drawn at other sizes (views of 160x96, 100x60 and
/// 48x32 of the same scene every frame, as a resize draws it) builds no pipeline: the culled
/// pipelines do not depend on the image size. Each size matches its headless render.
#[test]
fn a_culled_scene_at_another_size_after_warm_builds_no_pipeline() {
    use illum::ash::vk::Extent2D;
    let base = culled_ground("embed_dynamic_culled_resize");
    let sizes = [
        Extent2D {
            width: 100,
            height: 60,
        },
        Extent2D {
            width: 48,
            height: 32,
        },
    ];
    let options = embed::Options {
        warm: true,
        ..embed::Options::dynamic()
    };
    let run = embed::run_with(&base, 3, 1, &sizes, options, |_, _| Ok(()))
        .expect("dynamic-rendering run at three sizes");
    let warmed: Vec<u64> = run.stats.iter().map(|s| s.pipelines_warmed).collect();
    let in_frame: Vec<u64> = run
        .stats
        .iter()
        .map(|s| s.frame_pipelines_created)
        .collect();
    println!("warmed {warmed:?}, built per frame {in_frame:?}");
    assert_eq!(
        warmed,
        [2, 2, 2],
        "warm builds the pre-pass and the culled lit pipeline"
    );
    assert_eq!(
        in_frame,
        [0, 0, 0],
        "no pipeline built in a frame, at any size"
    );
    assert_matches(&run, |_| base.clone(), "culled, warmed", false);
    for (size, frames) in sizes.iter().zip(&run.extra_views) {
        let mut scene = base.clone();
        scene.image.width = size.width;
        scene.image.height = size.height;
        let resized = embed::Run {
            width: size.width,
            height: size.height,
            frames: frames.clone(),
            extra_views: Vec::new(),
            stats: Vec::new(),
            validation_messages: run.validation_messages.clone(),
        };
        let what = format!("culled, warmed, {}x{}", size.width, size.height);
        assert_matches(&resized, |_| scene.clone(), &what, false);
    }
}

/// A standard-Z engine (depth cleared to 1, compare LESS): the projection follows the target, so
/// the frames match the headless reversed-Z render, in both paths.
#[test]
fn the_targets_depth_convention_decides() {
    let base = showcase();
    for options in [embed::Options::default(), embed::Options::dynamic()] {
        let options = embed::Options {
            depth_test: DepthTest::standard(),
            ..options
        };
        let run =
            embed::run_with(&base, 2, 1, &[], options, embed::move_light).expect("standard-Z run");
        assert_matches_headless(
            &run,
            |f| moved(&base, f),
            &format!("{:?}, standard Z", options.path),
        );
    }
}

/// A scene file that asks for reversed-Z, drawn into a standard-Z target, is refused with a
/// message naming the target's field and the scene's key; so is a compare op of the other
/// convention. Neither panics, and nothing reaches the validation layer.
#[test]
fn depth_mismatches_are_errors() {
    let mut explicit = showcase();
    explicit.camera.depth_explicit = true;
    for options in [embed::Options::default(), embed::Options::dynamic()] {
        let standard = embed::Options {
            depth_test: DepthTest::standard(),
            ..options
        };
        let error = match embed::run_with(&explicit, 1, 1, &[], standard, embed::move_light) {
            Ok(_) => panic!(
                "{:?}: a contradicting depth convention was drawn",
                options.path
            ),
            Err(error) => format!("{error:#}"),
        };
        assert!(
            error.contains("depth_test.mode") && error.contains("contradicts camera.depth"),
            "{error}"
        );
        let wrong_op = embed::Options {
            depth_test: DepthTest {
                compare_op: illum::ash::vk::CompareOp::LESS,
                ..DepthTest::reversed()
            },
            ..options
        };
        let error = match embed::run_with(&showcase(), 1, 1, &[], wrong_op, embed::move_light) {
            Ok(_) => panic!("{:?}: LESS with reversed-Z was accepted", options.path),
            Err(error) => format!("{error:#}"),
        };
        assert!(
            error.contains("depth_test.compare_op") && error.contains("GREATER"),
            "{error}"
        );
    }
}
