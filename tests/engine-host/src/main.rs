//! An engine's frame loop with illum inside: two illum scenes and a second view of one of them,
//! each in its own viewport of one window, drawn in one dynamic-rendering scope per frame, two
//! frames in flight, the camera given as the engine's own view and projection matrices (a jittered,
//! off-centre stereo pair and a top view), a resize on frame 3 and a light added on frame 4.
//!
//! ```text
//! illum-engine-host [views | secondary | attachments]...
//! ```
//! - `views`: the draws recorded inline;
//! - `secondary`: each view recorded into its own secondary command buffer;
//! - `attachments`: the scope has three colour attachments, illum writes the middle one;
//! - `errors`: what an engine gets wrong is an error that names it, recorded nothing, and is
//!   seen by no validation message.
//!
//! Each check prints `ok: …` and the process exits 0 only if: the engine's validation layer
//! (with synchronisation validation) said nothing; every view of every frame is within 1 LSB of
//! illum's headless render of the same scene with the same matrices at the viewport's size
//! (away from edges, found by illum's f64 reference); no pipeline was built after the warm-up;
//! and, with `attachments`, the engine's other attachments hold exactly their clear values.

mod engine;

use std::process::ExitCode;
use std::sync::Arc;

use anyhow::{anyhow, bail};
use engine::{Engine, EngineMemory, Window, DEPTH_FORMAT, FRAMES_IN_FLIGHT};
use illum::ash::vk;
use illum::glam::{DMat4, DVec3};
use illum::gpu::{Context, ContextOptions, DeviceAllocator, EnabledFeatures, ExternalContext};
use illum::render::{
    ColorAttachments, DepthTest, LiveScene, PreparedView, Renderer, RenderingDesc, StaticMemory,
    View,
};
use illum::scene::{Camera, DepthMode, Light, OutputFormat, Scene};

const FRAMES: u64 = 6;
const RESIZE_AT: u64 = 3;
const LIGHT_ADDED_AT: u64 = 4;
const ILLUM_FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Views,
    Secondary,
    Attachments,
    Errors,
}

const CITY: &str = r#"
[image]
background = [0.1, 0.12, 0.15]
[materials.stone]
diffuse = [0.7, 0.6, 0.5]
specular = [0.4, 0.4, 0.4]
shininess = 40
[materials.grass]
diffuse = [0.2, 0.5, 0.2]
[[objects]]
mesh = "sphere"
material = "stone"
[[objects]]
mesh = "plane"
material = "grass"
translate = [0, -1, 0]
scale = 6
[[lights]]
type = "point"
position = [2, 3, 3]
attenuation = [1, 0.05, 0.01]
[[lights]]
type = "directional"
direction = [-0.3, -1, -0.4]
color = [0.3, 0.3, 0.35]
"#;

/// Culled: eight range-limited point lights around the cube (tiled culling from 8 on).
const MAP: &str = r#"
[image]
background = [0.25, 0.2, 0.2]
[materials.red]
diffuse = [0.8, 0.1, 0.1]
specular = [0.5, 0.5, 0.5]
shininess = 16
[[objects]]
mesh = "cube"
material = "red"
rotate = [0, 30, 0]
[[lights]]
type = "directional"
direction = [0.2, -1, -0.5]
[[lights]]
type = "point"
position = [1.600, 0.8, 0.000]
attenuation = [1, 0.5, 2.0]
color = [0.40, 0.5, 0.90]
[[lights]]
type = "point"
position = [1.131, 0.8, 1.131]
attenuation = [1, 0.5, 2.0]
color = [0.47, 0.5, 0.83]
[[lights]]
type = "point"
position = [0.000, 0.8, 1.600]
attenuation = [1, 0.5, 2.0]
color = [0.54, 0.5, 0.76]
[[lights]]
type = "point"
position = [-1.131, 0.8, 1.131]
attenuation = [1, 0.5, 2.0]
color = [0.61, 0.5, 0.69]
[[lights]]
type = "point"
position = [-1.600, 0.8, 0.000]
attenuation = [1, 0.5, 2.0]
color = [0.68, 0.5, 0.62]
[[lights]]
type = "point"
position = [-1.131, 0.8, -1.131]
attenuation = [1, 0.5, 2.0]
color = [0.75, 0.5, 0.55]
[[lights]]
type = "point"
position = [-0.000, 0.8, -1.600]
attenuation = [1, 0.5, 2.0]
color = [0.82, 0.5, 0.48]
[[lights]]
type = "point"
position = [1.131, 0.8, -1.131]
attenuation = [1, 0.5, 2.0]
color = [0.89, 0.5, 0.41]
"#;

/// The city's lights at `frame`: the point light moves; from [`LIGHT_ADDED_AT`] on a spot joins.
fn city_lights(base: &Scene, frame: u64) -> Vec<Light> {
    let mut lights = base.lights.clone();
    lights[0].position.x = 2.0 - 0.7 * frame as f64;
    if frame >= LIGHT_ADDED_AT {
        let mut spot = lights[0].clone();
        spot.kind = illum::scene::LightKind::Spot;
        spot.position = DVec3::new(-2.0, 3.0, 1.0);
        spot.direction = DVec3::new(0.5, -1.0, -0.2).normalize();
        spot.cutoff_deg = 35.0;
        lights.push(spot);
    }
    lights
}

/// The engine's cameras at `frame` for a `size` viewport: a stereo pair around an orbiting eye
/// (off-centre frusta, jittered by a sub-pixel TAA offset), and the map's top view.
fn matrices(frame: u64, eye: usize, size: vk::Extent2D) -> (DMat4, DMat4) {
    use illum::glam::dcamera::rh::proj::vulkan;
    let aspect = f64::from(size.width) / f64::from(size.height);
    let mut projection = vulkan::perspective_infinite_reverse(0.9, aspect, 0.1);
    if eye == 2 {
        let view = illum::glam::dcamera::rh::view::look_at_mat4(
            DVec3::new(0.0, 5.0, 2.0),
            DVec3::ZERO,
            DVec3::Y,
        );
        return (view, projection);
    }
    let angle = 0.15 * frame as f64;
    let centre = DVec3::new(4.5 * angle.sin(), 1.5, 4.5 * angle.cos());
    let side = if eye == 0 { -0.06 } else { 0.06 };
    let view = DMat4::from_translation(DVec3::new(-side, 0.0, 0.0))
        * illum::glam::dcamera::rh::view::look_at_mat4(centre, DVec3::ZERO, DVec3::Y);
    let jitter = [0.25, -0.25, 0.125, -0.375][frame as usize % 4];
    projection.z_axis.x += side * 0.5 + jitter * 2.0 / f64::from(size.width);
    projection.z_axis.y += jitter * 2.0 / f64::from(size.height);
    (view, projection)
}

/// Three viewports: the stereo pair side by side on top, the map below left.
fn viewports(extent: vk::Extent2D) -> [vk::Rect2D; 3] {
    let (w, h) = (extent.width / 2, extent.height / 2);
    let rect = |x: u32, y: u32| vk::Rect2D {
        offset: vk::Offset2D {
            x: x as i32,
            y: y as i32,
        },
        extent: vk::Extent2D {
            width: w,
            height: h,
        },
    };
    [rect(0, 0), rect(w, 0), rect(0, h)]
}

/// One view of one frame as the engine drew it, and the scene illum's headless render must match.
struct Shot {
    what: String,
    scene: Scene,
    pixels: Vec<u8>,
}

fn main() -> ExitCode {
    let mut modes: Vec<String> = std::env::args().skip(1).collect();
    if modes.is_empty() {
        modes = vec!["views".to_string()];
    }
    for name in modes {
        let mode = match name.as_str() {
            "views" => Mode::Views,
            "secondary" => Mode::Secondary,
            "attachments" => Mode::Attachments,
            "errors" => Mode::Errors,
            other => {
                eprintln!("illum-engine-host: unknown check {other:?}");
                return ExitCode::FAILURE;
            }
        };
        match check(mode) {
            Ok(summary) => println!("ok: {name}: {summary}"),
            Err(error) => {
                eprintln!("illum-engine-host: {name}: {error:#}");
                return ExitCode::FAILURE;
            }
        }
    }
    ExitCode::SUCCESS
}

fn check(mode: Mode) -> anyhow::Result<String> {
    let engine = Engine::new()?;
    if mode == Mode::Errors {
        let result = errors(&engine);
        // SAFETY: as below.
        unsafe { engine.device.device_wait_idle() }?;
        let messages = engine.messages();
        drop(engine);
        let summary = result?;
        if !messages.is_empty() {
            bail!("{} validation message(s): {:#?}", messages.len(), messages);
        }
        return Ok(summary);
    }
    let result = run(&engine, mode);
    // SAFETY: the engine's own device, idle before anything is destroyed.
    unsafe { engine.device.device_wait_idle() }?;
    let (shots, others_ok) = result?;
    if !others_ok {
        bail!("illum wrote to an attachment it was not given");
    }
    let messages = engine.messages();
    drop(engine);
    if !messages.is_empty() {
        bail!("{} validation message(s): {:#?}", messages.len(), messages);
    }
    let compared = compare_with_headless(&shots)?;
    Ok(format!(
        "{} views over {FRAMES} frames, {compared} pixels within 1 LSB of the headless renders, \
         0 validation messages, 0 pipelines built after warm-up (the light added on frame \
         {LIGHT_ADDED_AT} drawn by the warmed generic-light pipeline){}",
        shots.len(),
        if mode == Mode::Attachments && others_ok {
            ", the other attachments untouched"
        } else {
            ""
        }
    ))
}

fn run(engine: &Engine, mode: Mode) -> anyhow::Result<(Vec<Shot>, bool)> {
    let background = [0.5, 0.5, 0.5, 1.0];
    let float_clear = |c: [f32; 4]| vk::ClearValue {
        color: vk::ClearColorValue { float32: c },
    };
    let ids_clear = vk::ClearValue {
        color: vk::ClearColorValue {
            uint32: [7, 0, 0, 0],
        },
    };
    let normals_clear = float_clear([0.25, 0.5, 0.75, 1.0]);
    let (formats, illum_index): (Vec<(vk::Format, vk::ClearValue)>, usize) = match mode {
        Mode::Attachments => (
            vec![
                (vk::Format::R32_UINT, ids_clear),
                (ILLUM_FORMAT, float_clear(background)),
                (vk::Format::R16G16B16A16_SFLOAT, normals_clear),
            ],
            1,
        ),
        _ => (vec![(ILLUM_FORMAT, float_clear(background))], 0),
    };
    let mut extent = vk::Extent2D {
        width: 320,
        height: 200,
    };
    let mut window = Some(Window::new(engine, extent, &formats, 0.0)?);
    let cmds = engine.command_buffers(vk::CommandBufferLevel::PRIMARY, FRAMES_IN_FLIGHT)?;
    let secondaries =
        engine.command_buffers(vk::CommandBufferLevel::SECONDARY, 3 * FRAMES_IN_FLIGHT)?;
    let fences = (0..FRAMES_IN_FLIGHT)
        .map(|_| engine.fence())
        .collect::<anyhow::Result<Vec<_>>>()?;
    let city_base = Scene::from_str(CITY, "city.toml".as_ref())?;
    let map_base = Scene::from_str(MAP, "map.toml".as_ref())?;

    // illum on the engine's device, queue and memory.
    let memory = Arc::new(EngineMemory::new(engine));
    // SAFETY: live handles that belong together, for Vulkan 1.3 with dynamic rendering; the
    // engine outlives illum's objects (dropped below, after the last fence).
    let context = unsafe {
        Context::from_external(ExternalContext {
            queue: Some(Arc::clone(&engine.queue)),
            allocator: Some(Arc::clone(&memory) as Arc<dyn DeviceAllocator>),
            debug_utils: true,
            features: EnabledFeatures {
                dynamic_rendering: true,
                shader_float16: false,
                independent_blend: true,
            },
            ..ExternalContext::new(
                engine.entry.clone(),
                engine.instance.clone(),
                engine.physical,
                engine.device.clone(),
                engine.queue_family,
            )
        })
    }?;
    let mut renderer = Renderer::with_frames_in_flight(&context, FRAMES_IN_FLIGHT)?;
    // The discrete GPU's path on any device: meshes in device-local memory, copied once.
    renderer.set_static_memory(StaticMemory::DeviceLocal);
    let mut city = renderer.prepare_live(&city_base)?;
    let mut map = renderer.prepare_live(&map_base)?;
    let mut desc = RenderingDesc::new(ILLUM_FORMAT, DEPTH_FORMAT, DepthTest::reversed());
    if mode == Mode::Attachments {
        let all: Vec<vk::Format> = formats.iter().map(|(f, _)| *f).collect();
        desc.colors = ColorAttachments::new(&all, illum_index)?;
    }
    // Off the frame: every pipeline both scenes need in this scope.
    renderer.warm(&mut city, &desc)?;
    renderer.warm(&mut map, &desc)?;
    let staged_once = renderer.stats().static_bytes_staged;

    let mut shots = Vec::new();
    let mut others_ok = true;
    let mut pending: Vec<Option<(u64, vk::Extent2D)>> = vec![None; FRAMES_IN_FLIGHT];
    let mut collect = |window: &Window, slot: usize, frame: u64, shots: &mut Vec<Shot>| {
        let image = window.read(slot, illum_index)?;
        for (index, rect) in viewports(window.extent).iter().enumerate() {
            let (view, projection) = matrices(frame, index, rect.extent);
            let mut scene = if index == 2 {
                map_base.clone()
            } else {
                let mut city = city_base.clone();
                city.lights = city_lights(&city_base, frame);
                city
            };
            scene.camera = Camera::from_matrices(view, projection, DepthMode::Reversed);
            scene.image.width = rect.extent.width;
            scene.image.height = rect.extent.height;
            shots.push(Shot {
                what: format!("frame {frame}, view {index}"),
                pixels: crop(&image, window.extent.width, rect),
                scene,
            });
        }
        for (color, (format, clear)) in formats.iter().enumerate() {
            if color != illum_index {
                others_ok &= untouched(&window.read(slot, color)?, *format, clear);
            }
        }
        anyhow::Ok(())
    };
    for frame in 0..FRAMES {
        let slot = (frame % FRAMES_IN_FLIGHT as u64) as usize;
        // The frame rule: frame F - N is complete before frame F is recorded.
        if let Some((done, _)) = pending[slot].take() {
            engine.wait(fences[slot])?;
            collect(
                window.as_ref().ok_or(anyhow!("no window"))?,
                slot,
                done,
                &mut shots,
            )?;
        }
        if frame == RESIZE_AT {
            // The engine waits for its frames before it replaces the window's images.
            for (other, entry) in pending.iter_mut().enumerate() {
                if let Some((done, _)) = entry.take() {
                    engine.wait(fences[other])?;
                    let current = window.as_ref().ok_or(anyhow!("no window"))?;
                    collect(current, other, done, &mut shots)?;
                }
            }
            if let Some(old) = window.take() {
                old.destroy(engine);
            }
            extent = vk::Extent2D {
                width: 256,
                height: 176,
            };
            window = Some(Window::new(engine, extent, &formats, 0.0)?);
        }
        let window = window.as_ref().ok_or(anyhow!("no window"))?;
        city.set_lights(&city_lights(&city_base, frame))?;
        let cmd = cmds[slot];
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: the slot's previous submission has completed (its fence was waited).
        unsafe { engine.device.begin_command_buffer(cmd, &begin) }?;

        // Every view is prepared before the scope.
        let rects = viewports(extent);
        let views: Vec<View> = rects
            .iter()
            .enumerate()
            .map(|(i, rect)| {
                let (view, projection) = matrices(frame, i, rect.extent);
                View::at(*rect).with_matrices(view, projection)
            })
            .collect();
        let mut prepared: Vec<(PreparedView, [f32; 4])> = Vec::new();
        for (i, view) in views.iter().enumerate() {
            let scene: &mut LiveScene = if i == 2 { &mut map } else { &mut city };
            // SAFETY: cmd is recording outside any scope; the frame rule holds (waited above).
            let ready = unsafe { renderer.prepare_view(cmd, scene, &desc, view, frame) }?;
            prepared.push((ready, scene.clear_color()));
        }
        let stats = renderer.stats();
        if stats.frame_pipelines_created != 0 {
            bail!("frame {frame} built pipelines after the warm-up: {stats:?}");
        }
        // Both views of the city, the resize and the added light upload no mesh again.
        if stats.static_bytes_staged != staged_once {
            bail!("frame {frame} uploaded meshes again ({staged_once} bytes before): {stats:?}");
        }
        // The spot added on frame 4 is drawn by the warmed pipeline that reads light counts.
        if (frame >= LIGHT_ADDED_AT) != (stats.frame_fallback_draws == 2) {
            bail!("frame {frame}: unexpected fallback draws: {stats:?}");
        }

        let flags = match mode {
            Mode::Secondary => vk::RenderingFlags::CONTENTS_SECONDARY_COMMAND_BUFFERS,
            _ => vk::RenderingFlags::empty(),
        };
        window.begin_scope(engine, cmd, flags);
        if mode == Mode::Secondary {
            let inheritance = desc.inheritance();
            let mut rendering = inheritance.info();
            let inherit = vk::CommandBufferInheritanceInfo::default().push_next(&mut rendering);
            let begin = vk::CommandBufferBeginInfo::default()
                .flags(
                    vk::CommandBufferUsageFlags::RENDER_PASS_CONTINUE
                        | vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT,
                )
                .inheritance_info(&inherit);
            let recorded = &secondaries[slot * 3..slot * 3 + 3];
            for ((view, clear), (&secondary, rect)) in
                prepared.iter().zip(recorded.iter().zip(rects))
            {
                // SAFETY: the secondary's previous submission completed with its primary's.
                unsafe { engine.device.begin_command_buffer(secondary, &begin) }?;
                window.clear_rect(engine, secondary, illum_index, *clear, rect);
                // SAFETY: a secondary begun for this scope's formats, executed inside it.
                unsafe { view.draw(secondary) };
                // SAFETY: as above.
                unsafe { engine.device.end_command_buffer(secondary) }?;
            }
            // SAFETY: inside a scope begun for secondary command buffers.
            unsafe { engine.device.cmd_execute_commands(cmd, recorded) };
        } else {
            for ((view, clear), rect) in prepared.iter().zip(rects) {
                window.clear_rect(engine, cmd, illum_index, *clear, rect);
                // SAFETY: inside the scope, whose attachments are the ones `desc` describes.
                unsafe { view.draw(cmd) };
            }
        }
        window.end_scope_and_copy(engine, cmd, slot);
        engine.submit(cmd, fences[slot])?;
        pending[slot] = Some((frame, extent));
    }
    for (slot, entry) in pending.iter_mut().enumerate() {
        if let Some((done, _)) = entry.take() {
            engine.wait(fences[slot])?;
            collect(
                window.as_ref().ok_or(anyhow!("no window"))?,
                slot,
                done,
                &mut shots,
            )?;
        }
    }
    let stats = renderer.stats();
    if stats.pipelines_created != stats.pipelines_warmed {
        bail!("pipelines built outside the warm-up: {stats:?}");
    }
    if stats.static_bytes_staged == 0 {
        bail!("the meshes were not staged into device-local memory: {stats:?}");
    }
    // The map has 8 point lights, so it is culled: each frame records its depth pre-pass, a
    // render pass of illum's own, before the scope.
    if stats.render_passes_recorded != FRAMES {
        bail!("the culled map's {FRAMES} depth pre-passes are not counted: {stats:?}");
    }
    // Every fence has been waited: illum's objects go, then the engine's.
    drop((city, map, renderer, context));
    let lent = memory.allocated.load(std::sync::atomic::Ordering::Relaxed);
    if lent == 0 || memory.live() != 0 {
        bail!(
            "illum took {lent} blocks of the engine's memory and still holds {}",
            memory.live()
        );
    }
    if let Some(window) = window {
        window.destroy(engine);
    }
    for fence in fences {
        // SAFETY: waited above.
        unsafe { engine.device.destroy_fence(fence, None) };
    }
    shots.sort_by(|a, b| a.what.cmp(&b.what));
    Ok((shots, others_ok))
}

/// The `rect` of an RGBA8 image `width` pixels wide.
fn crop(image: &[u8], width: u32, rect: &vk::Rect2D) -> Vec<u8> {
    let (x, y) = (rect.offset.x as usize, rect.offset.y as usize);
    let (w, h) = (rect.extent.width as usize, rect.extent.height as usize);
    (y..y + h)
        .flat_map(|row| {
            let start = (row * width as usize + x) * 4;
            image[start..start + w * 4].iter().copied()
        })
        .collect()
}

/// Whether every pixel of an engine attachment still holds its clear value.
fn untouched(pixels: &[u8], format: vk::Format, clear: &vk::ClearValue) -> bool {
    // SAFETY: reading the union as the member the host wrote for this format.
    let expected: Vec<u8> = unsafe {
        match format {
            vk::Format::R32_UINT => clear.color.uint32[0].to_le_bytes().to_vec(),
            _ => clear
                .color
                .float32
                .iter()
                .flat_map(|&c| f16_bits(c).to_le_bytes())
                .collect(),
        }
    };
    pixels.chunks_exact(expected.len()).all(|p| p == expected)
}

/// The binary16 bits of `value`, for the values the host clears to (exact in half precision).
fn f16_bits(value: f32) -> u16 {
    let bits = value.to_bits();
    let sign = ((bits >> 16) & 0x8000) as u16;
    let exponent = ((bits >> 23) & 0xff) as i32 - 127 + 15;
    let mantissa = ((bits >> 13) & 0x3ff) as u16;
    if value == 0.0 {
        sign
    } else {
        sign | ((exponent as u16) << 10) | mantissa
    }
}

/// Every shot against illum's headless render of its scene at its size on illum's own validated
/// context, away from edges: the number of pixels compared.
fn compare_with_headless(shots: &[Shot]) -> anyhow::Result<usize> {
    let context = Context::new(&ContextOptions {
        validation: true,
        device: None,
    })?;
    let messages = context.validation_messages();
    let mut renderer = Renderer::new(&context)?;
    let mut compared = 0;
    for shot in shots {
        let image = renderer.render(&shot.scene, OutputFormat::Rgba8)?;
        let expected = illum::output::quantize_image(&image.rgba, OutputFormat::Rgba8);
        let edges =
            illum::reference::render_reference_as(&shot.scene, OutputFormat::Rgba8).edge_mask();
        let b = shot.scene.image.background;
        let background = [b.x, b.y, b.z].map(|c| (c * 255.0).round() as u8);
        let mut lit = 0;
        for (i, edge) in edges.iter().enumerate() {
            if *edge {
                continue;
            }
            let (got, want) = (&shot.pixels[i * 4..i * 4 + 4], &expected[i * 4..i * 4 + 4]);
            let off = (0..4).map(|c| got[c].abs_diff(want[c])).max().unwrap_or(0);
            if off > 1 {
                bail!(
                    "{}: pixel {i} is {got:?}, the headless render {want:?}",
                    shot.what
                );
            }
            compared += 1;
            lit += usize::from((0..3).any(|c| got[c].abs_diff(background[c]) > 2));
        }
        if lit * 20 < edges.len() {
            bail!("{}: only {lit} lit pixels: the scene is missing", shot.what);
        }
    }
    drop(renderer);
    if messages.count() != 0 {
        bail!(
            "{} validation message(s) on the headless context",
            messages.count()
        );
    }
    Ok(compared)
}

/// illum on the engine's device, declaring `independent_blend` as the engine enabled it (or not).
fn illum_context(engine: &Engine, independent_blend: bool) -> anyhow::Result<Context> {
    // SAFETY: live handles that belong together; the engine outlives the context.
    Ok(unsafe {
        Context::from_external(ExternalContext {
            queue: Some(Arc::clone(&engine.queue)),
            allocator: Some(Arc::new(EngineMemory::new(engine)) as Arc<dyn DeviceAllocator>),
            debug_utils: true,
            features: EnabledFeatures {
                dynamic_rendering: true,
                shader_float16: false,
                independent_blend,
            },
            ..ExternalContext::new(
                engine.entry.clone(),
                engine.instance.clone(),
                engine.physical,
                engine.device.clone(),
                engine.queue_family,
            )
        })
    }?)
}

/// Each mistake is refused with an error naming the field; the command buffer given is still
/// empty (ended and submitted, the layer sees nothing).
fn errors(engine: &Engine) -> anyhow::Result<String> {
    let context = illum_context(engine, true)?;
    let mut renderer = Renderer::with_frames_in_flight(&context, FRAMES_IN_FLIGHT)?;
    let mut city = renderer.prepare_live(&Scene::from_str(CITY, "city.toml".as_ref())?)?;
    let desc = RenderingDesc::new(ILLUM_FORMAT, DEPTH_FORMAT, DepthTest::reversed());
    let size = vk::Extent2D {
        width: 64,
        height: 48,
    };
    let (view, projection) = matrices(0, 0, size);
    let rect = |x: i32, y: i32, width: u32, height: u32| vk::Rect2D {
        offset: vk::Offset2D { x, y },
        extent: vk::Extent2D { width, height },
    };
    let scaled = view * DMat4::from_scale(DVec3::splat(2.0));
    let orthographic =
        illum::glam::dcamera::rh::proj::vulkan::orthographic(-1.0, 1.0, -1.0, 1.0, 0.1, 10.0);
    let mut scissored = View::full(size);
    scissored.scissor = Some(rect(-1, 0, 8, 8));
    let cases: Vec<(&str, View, &str)> = vec![
        (
            "an empty viewport",
            View::at(rect(0, 0, 0, 48)),
            "View.viewport",
        ),
        ("a negative scissor", scissored, "View.scissor"),
        (
            "a scaling view matrix",
            View::full(size).with_matrices(scaled, projection),
            "camera.matrices.view",
        ),
        (
            "an orthographic projection",
            View::full(size).with_matrices(view, orthographic),
            "camera.matrices.projection",
        ),
    ];
    let cmd = engine.command_buffers(vk::CommandBufferLevel::PRIMARY, 1)?[0];
    let begin =
        vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
    // SAFETY: a fresh command buffer of the engine's pool.
    unsafe { engine.device.begin_command_buffer(cmd, &begin) }?;
    let mut refused = 0;
    for (what, view, field) in cases {
        // SAFETY: cmd is recording outside any scope; nothing is pending.
        match unsafe { renderer.prepare_view(cmd, &mut city, &desc, &view, 0) } {
            Ok(_) => bail!("{what} was accepted"),
            Err(error) if error.to_string().contains(field) => refused += 1,
            Err(error) => bail!("{what}: the error does not name {field}: {error}"),
        }
    }
    if ColorAttachments::new(&[ILLUM_FORMAT; 9], 0).is_ok()
        || ColorAttachments::new(&[ILLUM_FORMAT; 2], 2).is_ok()
    {
        bail!("nine colour attachments, or illum's index past the last, were accepted");
    }
    refused += 2;
    let fence = engine.fence()?;
    engine.submit(cmd, fence)?;
    engine.wait(fence)?;
    drop((city, renderer, context));
    // Several attachments on a context that did not declare independentBlend.
    let context = illum_context(engine, false)?;
    let mut renderer = Renderer::new(&context)?;
    let mut city = renderer.prepare_live(&Scene::from_str(CITY, "city.toml".as_ref())?)?;
    let mut desc = desc;
    desc.colors = ColorAttachments::new(&[vk::Format::R32_UINT, ILLUM_FORMAT], 1)?;
    match renderer.warm(&mut city, &desc) {
        Ok(_) => bail!("two colour attachments without independentBlend were accepted"),
        Err(error) if error.to_string().contains("independentBlend") => refused += 1,
        Err(error) => bail!("the error does not name independentBlend: {error}"),
    }
    drop((city, renderer, context));
    // SAFETY: the fence was waited.
    unsafe { engine.device.destroy_fence(fence, None) };
    Ok(format!("{refused} mistakes refused, each naming its field"))
}
