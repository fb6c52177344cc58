//! The texture oracle: textured glTF files made here (every map of the glTF mapping, vertex
//! colours, every wrap mode, texture transforms, two UV sets, JPEG, alpha MASK, unlit; images as
//! files, `data:` URIs and GLB buffer views), rendered on lavapipe under validation and held to
//! the f64 reference, which samples the same texels by Vulkan's rules at the G-buffer's UVs
//! (`illum::reference::shade_textured_gbuffer`). NEAREST and magnified LINEAR sampling are exact,
//! so every pixel away from a geometric edge is within 1 LSB (8-bit).

mod common;
#[path = "common/gltf_writer.rs"]
mod gltf_writer;
#[path = "common/texture_fixtures.rs"]
mod texture_fixtures;

use std::path::Path;

use common::with_validated_context;
use illum::reference::{compare, render_reference_as, shade_textured_gbuffer, SurfaceBuffers};
use illum::render::Renderer;
use illum::scene::{OutputFormat, Scene};

/// The scene that frames the quad of `texture_fixtures` in `model` (a file in `dir`): the quad
/// fills most of a 64x64 image, lit by one directional light and the global ambient.
fn framing(dir: &Path, model: &Path) -> Scene {
    let toml = format!(
        "include = {:?}\n[image]\nwidth = 64\nheight = 64\n[camera]\neye = [0, 0, 2.6]\n\
         fov_y = 50\n[[lights]]\ntype = \"directional\"\ndirection = [-0.3, -0.4, -1]\n",
        model
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default()
    );
    let path = dir.join("framing.toml");
    Scene::from_str(&toml, &path).unwrap_or_else(|e| panic!("{}: {e}", model.display()))
}

/// The outcome of one fixture: the largest error in 8-bit LSB outside the geometric edges, the
/// pixels compared and in all, and how many compared pixels the maps and vertex colours change by
/// more than 4 LSB in the reference (so that the check cannot pass with the maps ignored).
struct Outcome {
    max_lsb: u32,
    compared: usize,
    total: usize,
    changed: usize,
}

/// `scene` with nothing varying over the surface: no maps, no vertex colours, no alpha test.
fn flattened(scene: &Scene) -> Scene {
    let mut flat = scene.clone();
    for m in &mut flat.materials {
        m.surface.maps = Default::default();
        m.surface.alpha_cutoff = None;
    }
    for mesh in &mut flat.meshes {
        mesh.attributes.colors = None;
    }
    flat
}

/// Renders `scene` and its G-buffer and compares the render with the f64 reference.
fn against_reference(name: &str, scene: &Scene) -> Outcome {
    let format = OutputFormat::Rgba8;
    let (image, gbuffer) = with_validated_context(|context| {
        let mut renderer = Renderer::new(context).expect("renderer");
        let image = renderer.render(scene, format).expect("render");
        let gbuffer = renderer.gbuffer(scene).expect("G-buffer");
        (image, gbuffer)
    });
    let surface = gbuffer.surface.as_ref().expect("a textured G-buffer");
    let buffers = SurfaceBuffers {
        width: gbuffer.width as usize,
        uv: &surface.uv,
        color: &surface.color,
        tangent: &surface.tangent,
    };
    let truth =
        shade_textured_gbuffer(scene, &gbuffer.position, &gbuffer.normal_material, &buffers)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
    let reference = render_reference_as(scene, format).with_colors(&truth);
    // Geometric edges, and pixels the G-buffer does not cover (alpha MASK holes show the
    // background in both, but the ray cast does not know them).
    let mask: Vec<bool> = reference
        .edge_mask()
        .iter()
        .zip(&truth)
        .map(|(&edge, t)| edge || t.is_none())
        .collect();
    let stats = compare(&image.rgba, &reference, format, &mask);
    let compared = mask.iter().filter(|m| !**m).count();
    // The reference of the same surfaces without their maps and vertex colours (white), at the
    // same points.
    let white = vec![1.0; surface.color.len()];
    let plain_buffers = SurfaceBuffers {
        color: &white,
        ..buffers
    };
    let plain = shade_textured_gbuffer(
        &flattened(scene),
        &gbuffer.position,
        &gbuffer.normal_material,
        &plain_buffers,
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"));
    let lsb = |c: f64| (c.clamp(0.0, 1.0) * 255.0).round();
    let changed = truth
        .iter()
        .zip(&plain)
        .zip(&mask)
        .filter(|((t, p), &edge)| match (t, p) {
            (Some(t), Some(p)) if !edge => (0..3).any(|k| (lsb(t[k]) - lsb(p[k])).abs() > 4.0),
            _ => false,
        })
        .count();
    println!("{name}: {stats}; the maps change {changed} pixels by more than 4 LSB");
    Outcome {
        max_lsb: u32::from(stats.max_lsb),
        compared,
        total: truth.len(),
        changed,
    }
}

#[test]
fn every_textured_fixture_is_within_one_lsb_of_the_f64_reference() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut failures = Vec::new();
    for (name, fixture, images) in texture_fixtures::all() {
        let path = fixture.write(dir.path(), name, images);
        let scene = framing(dir.path(), &path);
        assert!(
            scene.warnings.is_empty(),
            "{name}: unexpected warnings {:?}",
            scene.warnings
        );
        let o = against_reference(name, &scene);
        // The quad covers about half the image; a mask cannot hide the subject, and the maps
        // change at least a tenth of what is compared.
        let enough = o.compared * 4 >= o.total;
        let matters = o.changed * 10 >= o.compared;
        if o.max_lsb > 1 || !enough || !matters {
            failures.push(format!(
                "{name}: max {} LSB over {} of {} pixels; the maps change {}",
                o.max_lsb, o.compared, o.total, o.changed
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
