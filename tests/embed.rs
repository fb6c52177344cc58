//! illum embedded in a host engine on raw ash (`examples/embed.rs`, compiled into this test), with
//! the validation layer and synchronisation validation on in the engine's own instance: no message
//! at all, device and instance destruction included; every frame within 1 LSB (8-bit) of illum's
//! headless render of the same scene away from edges; a moved light changes the image; value
//! updates rebuild nothing, a new shading model builds one pipeline, once; two frames recorded into
//! one command buffer (where layer 1.3.239's synchronisation validation sees both) are hazard-free.

mod common;

#[path = "common/scattered.rs"]
mod scattered;

#[path = "../examples/embed.rs"]
#[allow(dead_code)] // the example's `main` is not called here
mod embed;

use std::path::Path;

use glam::{DMat4, DVec3};
use illum::output::quantize_image;
use illum::reference::render_reference_as;
use illum::scene::{OutputFormat, Scene, ShadingModel};

fn showcase() -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/showcase.toml");
    Scene::load(&path).expect("examples/showcase.toml")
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

#[test]
fn embedded_frames_match_headless_renders_and_the_moving_light_changes_them() {
    let base = showcase();
    let frames = 3;
    let run = embed::run(&base, frames, embed::move_light).expect("embedded run");
    assert_no_messages(&run);
    assert_eq!(run.frames.len(), frames as usize);
    // The engine's target is R8G8B8A8_UNORM: the GPU quantises, the headless path quantises on
    // the host, and both resolve 4x MSAA (in 8 bits vs in f32), so edges are left out.
    assert_eq!(embed::COLOR_FORMAT, illum::ash::vk::Format::R8G8B8A8_UNORM);
    for (frame, image) in run.frames.iter().enumerate() {
        let mut scene = base.clone();
        let (index, light) = embed::light_at(&scene, frame as u64).expect("a point light");
        scene.lights[index] = light;
        let headless = common::render_validated(&scene, OutputFormat::Rgba8);
        let expected = quantize_image(&headless.rgba, OutputFormat::Rgba8);
        let reference = render_reference_as(&scene, OutputFormat::Rgba8);
        let mask = reference.edge_mask();
        let lsb = pixel_lsb(image, &expected);
        let compared: Vec<u8> = lsb
            .iter()
            .zip(&mask)
            .filter(|(_, &edge)| !edge)
            .map(|(&d, _)| d)
            .collect();
        let worst = compared.iter().copied().max().unwrap_or(0);
        println!(
            "frame {frame}: {} pixels compared, max {worst} LSB",
            compared.len()
        );
        assert!(
            worst <= 1,
            "frame {frame}: {worst} LSB from the headless render"
        );
        assert!(
            compared.len() * 2 >= lsb.len(),
            "frame {frame}: only {} of {} pixels compared",
            compared.len(),
            lsb.len()
        );
    }
    // The light moved 4 units between frame 0 and frame 2: a visible part of the image changed.
    let changed = pixel_lsb(&run.frames[0], &run.frames[2])
        .iter()
        .filter(|&&d| d > 8)
        .count();
    let pixels = run.frames[0].len() / 4;
    assert!(
        changed * 50 >= pixels,
        "only {changed} of {pixels} pixels changed by more than 8 LSB"
    );
}

#[test]
fn value_updates_rebuild_nothing_and_a_new_shading_model_builds_one_pipeline() {
    let base = showcase();
    let run = embed::run(&base, 6, |live, frame| {
        let mut shading = live.scene().shading.clone();
        match frame {
            0 => {
                // Bad updates are refused by key and change nothing.
                let light = live.scene().lights[0].clone();
                let error = live.set_light(9, light).unwrap_err().to_string();
                assert!(error.contains("lights[9]"), "{error}");
                let flat = DMat4::from_scale(DVec3::new(1.0, 0.0, 1.0));
                let error = live.set_transform(1, flat).unwrap_err().to_string();
                assert!(error.contains("objects[1].transform"), "{error}");
                assert_eq!(live.scene().objects[1].transform, base.objects[1].transform);
            }
            1 => {
                embed::move_light(live, frame)?;
                let mut gold = live.scene().materials[1].clone();
                gold.diffuse = DVec3::new(0.2, 0.3, 0.9);
                live.set_material(1, gold)?;
                live.set_transform(1, DMat4::from_translation(DVec3::new(-2.0, 0.5, 0.0)))?;
            }
            2 => {
                let mut sun = live.scene().lights[0].clone();
                sun.color = DVec3::new(1.0, 0.2, 0.2);
                live.set_light(0, sun)?;
                live.set_object_material(3, 0)?;
            }
            3 => {
                shading.model = ShadingModel::Phong;
                live.set_shading(shading)?;
            }
            4 => embed::move_light(live, frame)?,
            _ => {
                shading.model = ShadingModel::BlinnPhong;
                live.set_shading(shading)?;
            }
        }
        Ok(())
    })
    .expect("embedded run");
    assert_no_messages(&run);
    let pipelines: Vec<u64> = run.stats.iter().map(|s| s.pipelines_created).collect();
    assert_eq!(
        pipelines,
        [1, 1, 1, 2, 2, 2],
        "pipelines created after each frame"
    );
    for stats in &run.stats {
        assert_eq!(stats.render_passes_created, 1, "{stats:?}");
        assert_eq!(stats.framebuffers_created, 1, "{stats:?}");
    }
    // Each update is visible in the frame it was made for.
    for frame in 1..run.frames.len() {
        let changed = pixel_lsb(&run.frames[frame - 1], &run.frames[frame])
            .iter()
            .filter(|&&d| d > 1)
            .count();
        assert!(
            changed > 100,
            "frame {frame}: only {changed} pixels changed"
        );
    }
}

#[test]
fn two_frames_in_one_command_buffer_are_hazard_free_and_render_the_same() {
    // Validation layer 1.3.239 checks synchronisation within a command buffer only, so this is
    // where the pass's incoming dependency is checked against the previous frame's resolve
    // writes and the engine's copy of them.
    let base = showcase();
    let batched = embed::run_batched(&base, 4, 2, embed::move_light).expect("batched run");
    assert_no_messages(&batched);
    let single = embed::run(&base, 4, embed::move_light).expect("run");
    assert_no_messages(&single);
    assert_eq!(batched.frames, single.frames);
}

/// 64 dim point lights on a ring above the scene, in addition to its own lights.
fn with_ring_of_lights(scene: &Scene, radius: f64) -> Vec<illum::scene::Light> {
    let mut lights = scene.lights.clone();
    let template = scene
        .lights
        .iter()
        .find(|l| l.kind == illum::scene::LightKind::Point)
        .expect("the showcase has a point light")
        .clone();
    for k in 0..64 {
        let angle = k as f64 / 64.0 * std::f64::consts::TAU;
        let mut light = template.clone();
        light.position = DVec3::new(radius * angle.cos(), 3.0, radius * angle.sin());
        light.color = DVec3::splat(0.01);
        lights.push(light);
    }
    lights
}

#[test]
fn more_lights_grow_the_light_buffer_and_rebuild_only_for_the_new_counts() {
    let base = showcase();
    let run = embed::run(&base, 3, |live, frame| match frame {
        0 => Ok(()),
        // 64 more point lights than the slots were made for: bigger buffers, new light counts.
        1 => live.set_lights(&with_ring_of_lights(&base, 3.0)),
        // The same counts, moved: a buffer write only.
        _ => live.set_lights(&with_ring_of_lights(&base, 2.0)),
    })
    .expect("embedded run");
    assert_no_messages(&run);
    let pipelines: Vec<u64> = run.stats.iter().map(|s| s.pipelines_created).collect();
    assert_eq!(pipelines, [1, 2, 2], "pipelines created after each frame");
    for (frame, radius) in [(1usize, 3.0), (2, 2.0)] {
        let mut scene = base.clone();
        scene.lights = with_ring_of_lights(&base, radius);
        let headless = common::render_validated(&scene, OutputFormat::Rgba8);
        let expected = quantize_image(&headless.rgba, OutputFormat::Rgba8);
        let mask = render_reference_as(&scene, OutputFormat::Rgba8).edge_mask();
        let worst = pixel_lsb(&run.frames[frame], &expected)
            .iter()
            .zip(&mask)
            .filter(|(_, &edge)| !edge)
            .map(|(&d, _)| d)
            .max()
            .unwrap_or(u8::MAX);
        assert!(
            worst <= 1,
            "frame {frame}: {worst} LSB from the headless render"
        );
    }
}

/// The culling tests' scene at 160x96 with 64 scattered lights, a directional light and a bright
/// point light (the one `embed::move_light` moves): one the headless renderer draws culled.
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

/// A scene the headless renderer draws culled (64 range-limited point and spot lights and a
/// bright one, one sample) is culled in the engine's frames too: two graphics pipelines (the
/// depth pre-pass and the culled lit pass) where the unculled frame has one, built once while a
/// light moves and once more for a new light count; every pixel of every frame within 1 LSB
/// (8-bit) of the headless culled render of that frame's scene; two frames per command buffer,
/// so synchronisation validation sees each frame's pre-pass and culling pass against the
/// previous frame's.
#[test]
fn culled_live_scenes_match_headless_culled_renders() {
    let base = culled_ground("embed_culled");
    assert!(base.culling.enabled && base.image.samples == 1);
    assert!(base.lights.len() > base.culling.min_lights);
    // Frame k's scene: the bright light moved; from frame 2 on, one scattered light fewer.
    let scene_at = |frame: u64| {
        let mut scene = base.clone();
        let (index, light) = embed::light_at(&scene, frame).expect("a point light");
        scene.lights[index] = light;
        if frame >= 2 {
            scene.lights.pop();
        }
        scene
    };
    let frames = 4;
    let run = embed::run_batched(&base, frames, 2, |live, frame| {
        live.set_lights(&scene_at(frame).lights)
    })
    .expect("embedded run");
    assert_no_messages(&run);
    let pipelines: Vec<u64> = run.stats.iter().map(|s| s.pipelines_created).collect();
    assert_eq!(
        pipelines,
        [2, 2, 4, 4],
        "pipelines created after each frame"
    );
    for (frame, image) in run.frames.iter().enumerate() {
        let headless = common::render_validated(&scene_at(frame as u64), OutputFormat::Rgba8);
        let expected = quantize_image(&headless.rgba, OutputFormat::Rgba8);
        let lsb = pixel_lsb(image, &expected);
        let worst = lsb.iter().copied().max().unwrap_or(0);
        let off = lsb.iter().filter(|&&d| d > 0).count();
        println!("frame {frame}: max {worst} LSB, {off} pixels off by 1");
        assert!(
            worst <= 1,
            "frame {frame}: {worst} LSB from the headless culled render"
        );
    }
    // The moving light (2 units per frame) shows.
    let changed = pixel_lsb(&run.frames[0], &run.frames[1])
        .iter()
        .filter(|&&d| d > 1)
        .count();
    assert!(changed > 20, "only {changed} pixels changed");
}

/// One live scene recorded into two targets of different sizes in each frame (one command
/// buffer, one frame number, so one slot of the scene): each size keeps its own culling objects
/// over the same pipelines, none is destroyed while the other's recording still uses it, both
/// views match their headless culled renders, and a moving light rebuilds nothing.
#[test]
fn culled_live_scene_in_two_views_per_frame() {
    let base = culled_ground("embed_culled_views");
    let thumbnail = illum::ash::vk::Extent2D {
        width: 96,
        height: 64,
    };
    let run = embed::run_views(&base, 3, 1, &[thumbnail], embed::move_light).expect("run");
    assert_no_messages(&run);
    let pipelines: Vec<u64> = run.stats.iter().map(|s| s.pipelines_created).collect();
    // The depth pre-pass and the culled lit pipeline, shared by both sizes (the tile grid is
    // read at run time; before, each size built its own two).
    assert_eq!(pipelines, [2, 2, 2], "pipelines created after each frame");
    for frame in 0..run.frames.len() {
        let mut scene = base.clone();
        let (index, light) = embed::light_at(&scene, frame as u64).expect("a point light");
        scene.lights[index] = light;
        let mut small = scene.clone();
        small.image.width = thumbnail.width;
        small.image.height = thumbnail.height;
        for (name, image, scene) in [
            ("main", &run.frames[frame], &scene),
            ("thumbnail", &run.extra_views[0][frame], &small),
        ] {
            let headless = common::render_validated(scene, OutputFormat::Rgba8);
            let expected = quantize_image(&headless.rgba, OutputFormat::Rgba8);
            let worst = pixel_lsb(image, &expected).into_iter().max().unwrap_or(0);
            assert!(
                worst <= 1,
                "frame {frame}, {name}: {worst} LSB from headless"
            );
        }
    }
}

/// A culled live scene whose light buffer grows in frame after frame (each growth frees the old
/// buffer, whose handle value the driver may hand out again to the next one): every frame's
/// culling objects view the buffer that frame's lights are in, never a freed one whose handle
/// came back, so every frame stays within 1 LSB (8-bit) of its headless culled render and the
/// validation layer reports nothing.
#[test]
fn culled_live_scene_whose_light_buffer_keeps_growing() {
    let base = culled_ground("embed_culled_growing");
    let lights_at = |frame: u64| {
        let mut lights = base.lights.clone();
        // 0, 24, 48, ... more ranged lights: a bigger buffer in every frame from frame 1.
        lights.extend(scattered::scattered_lights(24 * frame as usize, 11, true));
        lights
    };
    let frames = 5;
    let run = embed::run_batched(&base, frames, 1, |live, frame| {
        live.set_lights(&lights_at(frame))
    })
    .expect("embedded run");
    assert_no_messages(&run);
    for (frame, image) in run.frames.iter().enumerate() {
        let mut scene = base.clone();
        scene.lights = lights_at(frame as u64);
        let headless = common::render_validated(&scene, OutputFormat::Rgba8);
        let expected = quantize_image(&headless.rgba, OutputFormat::Rgba8);
        let worst = pixel_lsb(image, &expected).into_iter().max().unwrap_or(0);
        assert!(
            worst <= 1,
            "frame {frame}: {worst} LSB from the headless culled render"
        );
    }
}

/// A textured scene (examples/textured.toml: diffuse and normal maps, a nearest-filtered floor)
/// embedded as any other: its maps uploaded on the engine's queue, its material sets bound per
/// draw inside the engine's pass, every frame within 1 LSB of the headless render away from edges.
#[test]
fn a_textured_scene_embedded_matches_its_headless_render() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/textured.toml");
    let scene = Scene::load(&path).expect("examples/textured.toml");
    assert!(illum::render::is_textured(&scene));
    let run = embed::run(&scene, 2, |_, _| Ok(())).expect("embedded run");
    assert_no_messages(&run);
    let headless = common::render_validated(&scene, OutputFormat::Rgba8);
    let expected = quantize_image(&headless.rgba, OutputFormat::Rgba8);
    let mask = render_reference_as(&scene, OutputFormat::Rgba8).edge_mask();
    for (frame, image) in run.frames.iter().enumerate() {
        let lsb = pixel_lsb(image, &expected);
        let compared: Vec<u8> = lsb
            .iter()
            .zip(&mask)
            .filter(|(_, &edge)| !edge)
            .map(|(&d, _)| d)
            .collect();
        let worst = compared.iter().copied().max().unwrap_or(0);
        println!(
            "frame {frame}: max {worst} LSB over {} pixels",
            compared.len()
        );
        assert!(
            worst <= 1,
            "frame {frame}: {worst} LSB from the headless render"
        );
        assert!(
            compared.len() * 2 >= lsb.len(),
            "frame {frame}: too few pixels compared"
        );
    }
}
