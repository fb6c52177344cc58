//! An engine's crate in miniature, outside illum's workspace: illum's lean core (default features
//! off: no scene files, no codecs, no C++ beyond shaderc) and `shaderc`, each a plain dependency.
//!
//! 1. It compiles a GLSL shader of its own with shaderc at run time, optimised and disassembled,
//!    which calls into glslang and SPIRV-Tools: the libraries Debian leaves out of
//!    `libshaderc_combined.a`, which link only because illum carries `illum-glslang-link`.
//! 2. It builds a scene in code with illum's own glam (`illum::glam`): a sphere, a cube with a
//!    normal map (MikkTSpace tangents from `Mesh::generate_tangents`) and a floor with a checker
//!    diffuse map, both maps given as RGBA8 texels, as the lean core takes them. An encoded PNG is
//!    refused, by the feature's name.
//! 3. It renders the scene headless on the default device under the validation layer and holds it
//!    to illum's f64 reference: every pixel away from edges within 1 LSB (8-bit), the maps changing
//!    at least a tenth of them by more than 4 LSB.
//!
//! Exit status 0 only if all of that holds and the layer said nothing.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

// shaderc named before illum, on purpose: the order in which a crate first names its dependencies
// decides where rustc puts their libraries on the link line, and in this order the archives
// illum-glslang-link names would come before shaderc-sys's rlib, where GNU ld cannot use them,
// were they not put after every rlib (crates/glslang-link/build.rs).
use shaderc::{CompileOptions, Compiler, OptimizationLevel, ShaderKind};

use illum::glam::{DMat4, DVec2, DVec3};
use illum::gpu::{Context, ContextOptions};
use illum::reference::{compare, render_reference_as, shade_textured_gbuffer, SurfaceBuffers};
use illum::render::Renderer;
use illum::scene::texture::{
    decode, Filter, MaterialMaps, Sampler, TextureImage, TextureMap, TexturePixels, UvTransform,
};
use illum::scene::{
    Camera, Cull, Culling, DepthMode, ImageSettings, Light, LightKind, Material, Mesh, Object,
    ObjectIds, OutputFormat, Outputs, Scene, Shading, ShadingModel, ShadingRate, SurfaceMaterial,
};

const WIDTH: u32 = 128;
const HEIGHT: u32 = 96;

/// The engine's own shader: a fragment stage it would draw beside illum's.
const ENGINE_SHADER: &str = r#"#version 450
layout(location = 0) in vec2 uv;
layout(location = 0) out vec4 colour;
layout(set = 0, binding = 0) uniform sampler2D hdr;
void main() {
    vec3 c = texture(hdr, uv).rgb;
    colour = vec4(c / (1.0 + c), 1.0);
}
"#;

fn main() -> ExitCode {
    match run() {
        Ok(summary) => {
            println!("{summary}");
            ExitCode::SUCCESS
        }
        Err(error) => {
            eprintln!("illum-dependent: {error}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<String, String> {
    let words = compile_engine_shader()?;
    refuses_encoded_images()?;
    let scene = scene()?;
    let context = Context::new(&ContextOptions {
        validation: true,
        device: None,
    })
    .map_err(|e| e.to_string())?;
    let messages = context.validation_messages();
    let format = OutputFormat::Rgba8;
    let (image, gbuffer) = {
        let mut renderer = Renderer::new(&context).map_err(|e| e.to_string())?;
        let image = renderer.render(&scene, format).map_err(|e| e.to_string())?;
        let gbuffer = renderer.gbuffer(&scene).map_err(|e| e.to_string())?;
        (image, gbuffer)
    };
    drop(context);
    if messages.count() != 0 || !messages.instance_destroyed() {
        return Err(format!(
            "{} validation message(s); instance destroyed: {}",
            messages.count(),
            messages.instance_destroyed()
        ));
    }

    // The f64 reference at the G-buffer's surface points (textured scenes are held this way).
    let surface = gbuffer.surface.as_ref().ok_or("no textured G-buffer")?;
    let buffers = SurfaceBuffers {
        width: gbuffer.width as usize,
        uv: &surface.uv,
        color: &surface.color,
        tangent: &surface.tangent,
    };
    let truth = shade_textured_gbuffer(
        &scene,
        &gbuffer.position,
        &gbuffer.normal_material,
        &buffers,
    )?;
    let reference = render_reference_as(&scene, format).with_colors(&truth);
    let mask: Vec<bool> = reference
        .edge_mask()
        .iter()
        .zip(&truth)
        .map(|(&edge, t)| edge || t.is_none())
        .collect();
    let stats = compare(&image.rgba, &reference, format, &mask);
    let compared = mask.iter().filter(|m| !**m).count();
    if stats.max_lsb > 1 {
        return Err(format!("more than 1 LSB from the reference: {stats}"));
    }
    if compared * 2 < (WIDTH * HEIGHT) as usize {
        return Err(format!(
            "only {compared} of {} pixels compared",
            WIDTH * HEIGHT
        ));
    }

    // The maps matter: the same surface points without them (white texels) differ.
    let mut plain_scene = scene.clone();
    for material in &mut plain_scene.materials {
        material.surface.maps = MaterialMaps::default();
    }
    let white = vec![1.0; surface.color.len()];
    let plain = shade_textured_gbuffer(
        &plain_scene,
        &gbuffer.position,
        &gbuffer.normal_material,
        &SurfaceBuffers {
            color: &white,
            ..buffers
        },
    )?;
    let lsb = |c: f64| (c.clamp(0.0, 1.0) * 255.0).round();
    let changed = truth
        .iter()
        .zip(&plain)
        .zip(&mask)
        .filter(|((t, p), &masked)| match (t, p) {
            (Some(t), Some(p)) if !masked => (0..3).any(|k| (lsb(t[k]) - lsb(p[k])).abs() > 4.0),
            _ => false,
        })
        .count();
    if changed * 10 < compared {
        return Err(format!(
            "the maps change only {changed} of {compared} pixels"
        ));
    }
    Ok(format!(
        "ok: shaderc compiled {words} words; {compared} pixels within 1 LSB of the reference \
         ({stats}); the maps change {changed}"
    ))
}

/// Compiles [`ENGINE_SHADER`] to optimised SPIR-V and to SPIR-V assembly, and returns the
/// binary's length in words.
fn compile_engine_shader() -> Result<usize, String> {
    let compiler = Compiler::new().ok_or("shaderc has no compiler")?;
    let mut options = CompileOptions::new().ok_or("shaderc has no options")?;
    options.set_optimization_level(OptimizationLevel::Performance);
    let kind = ShaderKind::Fragment;
    let binary = compiler
        .compile_into_spirv(ENGINE_SHADER, kind, "tonemap.frag", "main", Some(&options))
        .map_err(|e| format!("shaderc: {e}"))?;
    if binary.as_binary().first() != Some(&0x0723_0203) {
        return Err("shaderc's output is not SPIR-V".to_string());
    }
    let assembly = compiler
        .compile_into_spirv_assembly(ENGINE_SHADER, kind, "tonemap.frag", "main", Some(&options))
        .map_err(|e| format!("shaderc: {e}"))?;
    // Optimised, ids lose their names: `OpEntryPoint Fragment %4 "main" ...`.
    let entry = assembly.as_text().lines().any(|line| {
        let line = line.trim_start();
        line.starts_with("OpEntryPoint Fragment ") && line.contains(" \"main\"")
    });
    if !entry {
        return Err(format!(
            "no fragment entry point in the assembly:\n{}",
            assembly.as_text()
        ));
    }
    Ok(binary.len())
}

/// Without the `images` feature an encoded image cannot be decoded, and the message says why.
fn refuses_encoded_images() -> Result<(), String> {
    let png = TextureImage {
        name: "albedo.png".to_string(),
        pixels: TexturePixels::Encoded(Arc::from(&b"\x89PNG\r\n\x1a\n"[..])),
        width: 1,
        height: 1,
    };
    match decode(&png, 16) {
        Err(message) if message.contains("`images` cargo feature") => Ok(()),
        other => Err(format!("an encoded image in the lean core: {other:?}")),
    }
}

/// `width` x `height` RGBA8 texels of `texel(x, y)`.
fn texels(
    name: &str,
    width: u32,
    height: u32,
    texel: impl Fn(u32, u32) -> [u8; 4],
) -> TextureImage {
    let rgba: Vec<u8> = (0..height)
        .flat_map(|y| (0..width).map(move |x| (x, y)))
        .flat_map(|(x, y)| texel(x, y))
        .collect();
    match TextureImage::from_rgba8(name, width, height, rgba) {
        Ok(image) => image,
        // The sizes above are fixed and valid.
        Err(e) => unreachable!("{e}"),
    }
}

fn map(image: usize, filter: Filter, scale: f64) -> TextureMap {
    TextureMap {
        image,
        sampler: Sampler {
            mag: filter,
            min: filter,
            mipmap: None,
            ..Sampler::default()
        },
        uv_set: 0,
        transform: UvTransform {
            scale: DVec2::splat(scale),
            ..UvTransform::default()
        },
    }
}

fn material(name: &str, diffuse: DVec3, specular: f64, maps: MaterialMaps) -> Material {
    Material {
        diffuse,
        ambient: diffuse,
        specular: DVec3::splat(specular),
        shininess: 32.0,
        surface: SurfaceMaterial {
            maps,
            ..SurfaceMaterial::default()
        },
        ..Material::opengl_default(name)
    }
}

fn object(mesh: usize, material: usize, transform: DMat4, cull: Cull) -> Object {
    Object {
        mesh,
        transform,
        cull,
        part_materials: vec![material],
        // One object per mesh here, each placed once.
        ids: ObjectIds::single(mesh),
    }
}

/// The scene, in code: a sphere, a normal-mapped cube and a checkered floor, one point light and
/// one directional light.
fn scene() -> Result<Scene, String> {
    let checker = texels("checker", 8, 8, |x, y| {
        if (x + y) % 2 == 0 {
            [230, 220, 200, 255]
        } else {
            [40, 60, 90, 255]
        }
    });
    // Bumps along x: the normal leans -x then +x in each texel pair (tangent space, +Y up).
    let bumps = texels("bumps", 4, 4, |x, _| {
        if x % 2 == 0 {
            [60, 128, 230, 255]
        } else {
            [196, 128, 230, 255]
        }
    });
    let mut cube = Mesh::cube();
    cube.generate_tangents(0).map_err(|e| e.to_string())?;
    if cube.attributes.tangents.is_none() {
        return Err("the cube got no tangents".to_string());
    }
    let floor_maps = MaterialMaps {
        diffuse: Some(map(0, Filter::Nearest, 3.0)),
        ..MaterialMaps::default()
    };
    let cube_maps = MaterialMaps {
        normal: Some(map(1, Filter::Nearest, 1.0)),
        ..MaterialMaps::default()
    };
    Ok(Scene {
        source: PathBuf::from("programmatic scene"),
        image: ImageSettings {
            width: WIDTH,
            height: HEIGHT,
            format: Some(OutputFormat::Rgba8),
            samples: 1,
            background: DVec3::new(0.05, 0.05, 0.08),
            outputs: Outputs::default(),
        },
        camera: Camera {
            eye: DVec3::new(0.0, 1.6, 4.5),
            target: DVec3::new(0.0, 0.2, 0.0),
            up: DVec3::Y,
            fov_y_deg: 45.0,
            near: 0.1,
            far: None,
            depth: DepthMode::Reversed,
            depth_explicit: false,
            matrices: None,
        },
        shading: Shading {
            model: ShadingModel::BlinnPhong,
            rate: ShadingRate::Fragment,
            ambient: DVec3::splat(0.2),
            local_viewer: true,
        },
        culling: Culling::default(),
        materials: vec![
            material(
                "red",
                DVec3::new(0.8, 0.1, 0.1),
                0.5,
                MaterialMaps::default(),
            ),
            material("bumps", DVec3::new(0.2, 0.5, 0.8), 0.3, cube_maps),
            material("floor", DVec3::splat(0.9), 0.0, floor_maps),
        ],
        meshes: vec![Mesh::sphere(), cube, Mesh::plane()],
        images: vec![checker, bumps],
        objects: vec![
            object(
                0,
                0,
                DMat4::from_translation(DVec3::new(-0.9, 0.6, 0.0))
                    * DMat4::from_scale(DVec3::splat(0.6)),
                Cull::Back,
            ),
            object(
                1,
                1,
                DMat4::from_translation(DVec3::new(0.9, 0.5, 0.0))
                    * DMat4::from_rotation_y(0.6)
                    * DMat4::from_scale(DVec3::splat(0.5)),
                Cull::Back,
            ),
            object(2, 2, DMat4::from_scale(DVec3::splat(3.0)), Cull::None),
        ],
        lights: vec![
            Light {
                kind: LightKind::Point,
                position: DVec3::new(2.0, 3.0, 3.0),
                attenuation: DVec3::new(1.0, 0.05, 0.01),
                ..Light::directional(DVec3::NEG_Y, DVec3::ONE)
            },
            Light::directional(DVec3::new(-0.3, -1.0, -0.5).normalize(), DVec3::splat(0.4)),
        ],
        warnings: Vec::new(),
    })
}
