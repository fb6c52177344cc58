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
use illum::scene::texture::{decode, TextureImage, TexturePixels};
use illum::scene::{OutputFormat, Scene, MAX_IMAGE_SIZE};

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

/// Writes `png` bytes to `dir/name`.
fn write_png(dir: &Path, name: &str, bytes: &[u8]) {
    std::fs::write(dir.join(name), bytes).expect("write image");
}

/// Asserts one scene file's render within 1 LSB of the reference, with the maps mattering.
fn assert_scene_within_one_lsb(name: &str, dir: &Path, toml: &str) {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, toml).expect("write scene");
    let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert!(scene.warnings.is_empty(), "{name}: {:?}", scene.warnings);
    let o = against_reference(name, &scene);
    assert!(
        o.max_lsb <= 1 && o.compared * 4 >= o.total && o.changed * 10 >= o.compared,
        "{name}: max {} LSB over {} of {} pixels; the maps change {}",
        o.max_lsb,
        o.compared,
        o.total,
        o.changed
    );
}

/// The scene-file keys: every map of an OpenGL material, the sampler (nearest, per-axis wrap),
/// the UV transform and the alpha cutoff, on the built-in plane turned to face the camera.
#[test]
fn scene_file_maps_are_within_one_lsb() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    write_png(d, "albedo.png", &texture_fixtures::palette());
    write_png(
        d,
        "spec.png",
        &texture_fixtures::png(2, 2, |x, y| {
            [(x * 200 + 40) as u8, (y * 200 + 40) as u8, 90, 255]
        }),
    );
    write_png(
        d,
        "glow.png",
        &texture_fixtures::png(4, 4, |x, _| [0, (x * 40) as u8, (x * 20) as u8, 255]),
    );
    write_png(
        d,
        "normal.png",
        &texture_fixtures::png(4, 4, |x, y| {
            [(90 + x * 25) as u8, (170 - y * 25) as u8, 240, 255]
        }),
    );
    write_png(
        d,
        "ao.png",
        &texture_fixtures::png(4, 4, |x, y| [((x * 4 + y) * 15) as u8, 0, 0, 255]),
    );
    write_png(
        d,
        "holes.png",
        &texture_fixtures::png(4, 4, |x, y| {
            [180, 160, 140, if (x + y) % 2 == 0 { 255 } else { 0 }]
        }),
    );
    let common = "[image]\nwidth = 64\nheight = 64\n[camera]\neye = [0, 0, 2.6]\nfov_y = 50\n\
                  [[lights]]\ntype = \"directional\"\ndirection = [-0.3, -0.4, -1]\n\
                  [[lights]]\ntype = \"point\"\nposition = [0.5, 0.8, 1.5]\ncolor = [0.6, 0.6, 0.6]\n";
    let plane = "[[objects]]\nmesh = \"plane\"\nmaterial = \"m\"\nrotate = [90, 0, 0]\n";
    assert_scene_within_one_lsb(
        "every_map",
        d,
        &format!(
            "{common}{plane}[materials.m]\nambient = [0.3, 0.3, 0.3]\ndiffuse = [0.9, 0.8, 0.7]\n\
             specular = [0.8, 0.8, 0.8]\nshininess = 24\nemission = [0.5, 0.5, 0.5]\n\
             diffuse_map = \"albedo.png\"\nspecular_map = \"spec.png\"\nemission_map = \"glow.png\"\n\
             normal_map = \"normal.png\"\nnormal_scale = 0.7\nocclusion_map = \"ao.png\"\n\
             occlusion_strength = 0.6\nsampler = {{ filter = \"nearest\", wrap = [\"repeat\", \"clamp\"] }}\n\
             uv_transform = {{ offset = [0.1, -0.2], rotation = 0.3, scale = [1.4, 1.1] }}\n"
        ),
    );
    assert_scene_within_one_lsb(
        "alpha_cutoff",
        d,
        &format!(
            "{common}{plane}cull = \"none\"\n[materials.m]\ndiffuse_map = \"holes.png\"\n\
             alpha_cutoff = 0.5\nsampler = {{ filter = \"nearest\" }}\n"
        ),
    );
}

/// A map given as RGBA8 texels (`TextureImage::from_rgba8`, how a programmatic scene of the lean
/// core is textured, with no codec) draws exactly as the PNG it was decoded from: every pixel the
/// same f32 value, and the maps still matter (over a tenth of the pixels move by more than 4 LSB
/// without them).
#[test]
fn rgba8_texels_draw_exactly_as_the_encoded_image() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/textured.toml");
    let mut scene = Scene::load(&path).expect("examples/textured.toml");
    (scene.image.width, scene.image.height) = (160, 100);
    let mut texels = scene.clone();
    for image in &mut texels.images {
        assert!(
            matches!(image.pixels, TexturePixels::Encoded(_)),
            "{}",
            image.name
        );
        let level = decode(image, MAX_IMAGE_SIZE).expect("a PNG");
        *image =
            TextureImage::from_rgba8(image.name.clone(), level.width, level.height, level.rgba)
                .expect("its own texels");
    }
    assert_eq!(
        texels.images.len(),
        4,
        "planet, bricks, their normal map, checker"
    );
    let format = OutputFormat::Rgba8;
    let (encoded, rgba8, plain) = with_validated_context(|context| {
        let mut renderer = Renderer::new(context).expect("renderer");
        let mut render = |s: &Scene| renderer.render(s, format).expect("render").rgba;
        (render(&scene), render(&texels), render(&flattened(&scene)))
    });
    assert!(
        encoded == rgba8,
        "RGBA8 texels draw differently from their PNG"
    );
    let lsb = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round();
    let moved = rgba8
        .chunks_exact(4)
        .zip(plain.chunks_exact(4))
        .filter(|(t, p)| (0..3).any(|k| (lsb(t[k]) - lsb(p[k])).abs() > 4.0))
        .count();
    assert!(moved * 10 >= 160 * 100, "the maps move only {moved} pixels");
}

/// MTL's map statements: map_Kd with -o and -s, map_Ks, map_Ke, bump with -bm, and map_d on the
/// diffuse map's own file (its alpha cut at 0.5), on an OBJ quad with `vt` coordinates.
#[test]
fn mtl_maps_are_within_one_lsb() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    // The palette's colours with every other texel cut out.
    write_png(
        d,
        "albedo.png",
        &texture_fixtures::png(4, 4, |x, y| {
            let alpha = if (x + y) % 2 == 0 { 255 } else { 0 };
            [
                (x * 60 + 20) as u8,
                (y * 60 + 30) as u8,
                ((x + y) * 25 + 40) as u8,
                alpha,
            ]
        }),
    );
    write_png(
        d,
        "bump.png",
        &texture_fixtures::png(4, 4, |x, y| {
            [(100 + x * 20) as u8, (160 - y * 20) as u8, 235, 255]
        }),
    );
    write_png(
        d,
        "glow.png",
        &texture_fixtures::png(2, 2, |x, y| [(x * 90) as u8, 0, (y * 90) as u8, 255]),
    );
    std::fs::write(
        d.join("quad.obj"),
        "mtllib quad.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
         vn 0 0 1\nusemtl m\nf 1/1/1 2/2/1 3/3/1 4/4/1\n",
    )
    .expect("write OBJ");
    std::fs::write(
        d.join("quad.mtl"),
        "newmtl m\nKd 0.9 0.9 0.9\nKs 0.6 0.6 0.6\nNs 16\nKe 0.4 0.4 0.4\n\
         map_Kd -o 0.25 0 -s 1.5 1.5 albedo.png\nmap_Ks glow.png\nmap_Ke -clamp on glow.png\n\
         map_d -o 0.25 0 -s 1.5 1.5 albedo.png\nbump -bm 0.6 bump.png\n",
    )
    .expect("write MTL");
    assert_scene_within_one_lsb(
        "mtl",
        d,
        "[image]\nwidth = 64\nheight = 64\n[camera]\neye = [0, 0, 2.6]\nfov_y = 50\n\
         [[lights]]\ntype = \"directional\"\ndirection = [-0.3, -0.4, -1]\n\
         [[objects]]\nmesh = \"quad.obj\"\n",
    );
}

/// Minified, mipmapped sampling: a plane seen at a grazing angle, its map (a 64x64 pattern of
/// smooth stripes) tiled eight times, trilinear. Vulkan lets the implementation choose the level
/// of detail, so the render is held to a bound measured against the reference (whose level of
/// detail comes from its own finite differences) rather than to 1 LSB: on lavapipe, measured
/// 2026-12-22, p99 3 LSB and max 4 LSB; held to p99 <= 4 and max <= 8.
#[test]
fn minified_mipmapped_sampling_is_within_its_measured_bound() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    write_png(
        d,
        "stripes.png",
        &texture_fixtures::png(64, 64, |x, y| {
            let s = |t: f64| ((t * std::f64::consts::TAU).sin() * 0.5 + 0.5) * 255.0;
            let (u, v) = (f64::from(x) / 64.0, f64::from(y) / 64.0);
            [
                s(u * 2.0) as u8,
                s(v * 3.0) as u8,
                s((u + v) * 1.5) as u8,
                255,
            ]
        }),
    );
    let toml =
        "[image]\nwidth = 96\nheight = 64\n[camera]\neye = [0, 0.35, 3]\ntarget = [0, 0, -2]\n\
                fov_y = 50\n[[lights]]\ntype = \"directional\"\ndirection = [0, -1, -0.2]\n\
                [[objects]]\nmesh = \"plane\"\nscale = 4\nmaterial = \"m\"\n[materials.m]\n\
                diffuse_map = \"stripes.png\"\nuv_transform = { scale = [8, 8] }\n";
    let path = d.join("minified.toml");
    std::fs::write(&path, toml).expect("write scene");
    let scene = Scene::load(&path).expect("scene");
    let format = OutputFormat::Rgba8;
    let (image, gbuffer) = with_validated_context(|context| {
        let mut renderer = Renderer::new(context).expect("renderer");
        let image = renderer.render(&scene, format).expect("render");
        (image, renderer.gbuffer(&scene).expect("G-buffer"))
    });
    let surface = gbuffer.surface.as_ref().expect("textured");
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
    )
    .expect("reference");
    let reference = render_reference_as(&scene, format).with_colors(&truth);
    let mask: Vec<bool> = reference
        .edge_mask()
        .iter()
        .zip(&truth)
        .map(|(&edge, t)| edge || t.is_none())
        .collect();
    let stats = compare(&image.rgba, &reference, format, &mask);
    println!("minified: {stats}; p99 {} LSB", stats.p99_lsb);
    let compared = mask.iter().filter(|m| !**m).count();
    assert!(compared * 3 >= truth.len(), "{compared} pixels compared");
    assert!(
        stats.p99_lsb <= 4 && stats.max_lsb <= 8,
        "minified sampling beyond its bound: {stats}"
    );
}

/// A missing map file is a warning naming the file (the map left out, the scene drawn); a file
/// that is not a PNG or JPEG, and an image larger than 16384 texels on a side, are errors naming
/// the file, the key and the limit.
#[test]
fn missing_broken_and_oversized_maps() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let scene = |map: &str| {
        let toml = format!(
            "[materials.m]\ndiffuse_map = \"{map}\"\n[[objects]]\nmesh = \"plane\"\nmaterial = \"m\"\n"
        );
        let path = d.join("scene.toml");
        std::fs::write(&path, toml).expect("write scene");
        Scene::load(&path)
    };
    let missing = scene("gone.png").expect("a missing map is not an error");
    assert_eq!(missing.warnings.len(), 1, "{:?}", missing.warnings);
    let warning = missing.warnings[0].to_string();
    assert!(
        warning.contains("materials.m.diffuse_map") && warning.contains("gone.png"),
        "{warning}"
    );
    assert!(missing.materials[0].surface.maps.diffuse.is_none());
    std::fs::write(d.join("text.png"), "not an image").expect("write");
    let broken = scene("text.png").expect_err("not an image").to_string();
    assert!(
        broken.contains("materials.m.diffuse_map") && broken.contains("text.png"),
        "{broken}"
    );
    write_png(
        d,
        "wide.png",
        &texture_fixtures::png(16385, 1, |_, _| [9, 9, 9, 255]),
    );
    let wide = scene("wide.png").expect_err("too wide").to_string();
    assert!(
        wide.contains("wide.png") && wide.contains("16385 x 1") && wide.contains("16384"),
        "{wide}"
    );
}
