//! glTF light cases on the GPU against the f64 reference, under validation: the range window, the
//! smooth cone, intensity on every light type, and a directional light, each within 1 LSB (8-bit)
//! away from geometric and cone edges; and ranged lights through the culled (tiled) pass, where a
//! range is what makes a constant-attenuation light cullable. Each case also shows that its subject
//! is visible: the reference without the range (or the inner cone) differs, so a renderer that
//! ignored it would fail.

mod common;
#[path = "common/gltf_fixtures.rs"]
mod gltf_fixtures;
#[path = "common/gltf_writer.rs"]
mod gltf_writer;

use gltf_fixtures::{dielectric, lit_ground, Form};
use illum::gpu::{Context, ContextOptions};
use illum::reference::{compare, render_reference_as, save_failure_artifacts, ReferenceImage};
use illum::render::Renderer;
use illum::scene::{ModelOptions, OutputFormat, Scene, SceneLoader};
use serde_json::{json, Value};

const SIZE: (u32, u32) = (160, 120);

/// The GPU image of `scene` in rgba8 and whether it was drawn culled, on a validated context that
/// must report nothing (leaks included).
fn render(scene: &Scene) -> (Vec<f32>, bool) {
    let context = Context::new(&ContextOptions {
        validation: true,
        device: None,
    })
    .expect("a Vulkan device with the validation layer");
    let messages = context.validation_messages();
    let result = {
        let mut renderer = Renderer::new(&context).expect("renderer");
        let prepared = renderer
            .prepare(scene, OutputFormat::Rgba8)
            .expect("prepare");
        renderer.draw(&prepared, true).expect("draw");
        let image = renderer.read(&prepared).expect("read");
        (image.rgba, prepared.tile_bins().is_some())
    };
    drop(context);
    assert!(
        messages.instance_destroyed(),
        "a GPU object outlived its context"
    );
    assert_eq!(messages.count(), 0, "validation: {:#?}", messages.texts());
    result
}

/// Asserts `scene` renders within 1 LSB of the f64 reference away from edges, with at least a
/// quarter of the image compared surface; returns the reference and whether it was culled.
fn assert_within_1_lsb(name: &str, scene: &Scene) -> (ReferenceImage, bool) {
    let (image, culled) = render(scene);
    let reference = render_reference_as(scene, OutputFormat::Rgba8);
    let mask = reference.edge_mask();
    let stats = compare(&image, &reference, OutputFormat::Rgba8, &mask);
    let compared = reference
        .pixels
        .iter()
        .zip(&mask)
        .filter(|(p, &edge)| !edge && p.surface.is_some())
        .count();
    println!("{name}: {stats}; {compared} surface pixels compared; culled: {culled}");
    if stats.max_lsb > 1 || stats.non_finite > 0 {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/test-artifacts");
        let _ = save_failure_artifacts(&dir, name, &image, &reference, &mask, OutputFormat::Rgba8);
        panic!("{name}: {stats} (artifacts in {})", dir.display());
    }
    assert!(
        compared * 4 >= reference.pixels.len(),
        "{name}: {compared} compared"
    );
    // Most compared pixels lie inside the 8-bit range, so the comparison is not won by clamping.
    let unclamped = reference
        .pixels
        .iter()
        .zip(&mask)
        .filter(|(p, &edge)| !edge && p.surface.is_some() && p.color.max_element() < 0.98)
        .count();
    assert!(
        unclamped * 2 >= compared,
        "{name}: only {unclamped} of {compared} unclamped"
    );
    (reference, culled)
}

/// Pixels whose 8-bit reference values differ between two references.
fn differing(a: &ReferenceImage, b: &ReferenceImage) -> usize {
    let q = |x: f64| (x.clamp(0.0, 1.0) * 255.0).round() as i64;
    a.pixels
        .iter()
        .zip(&b.pixels)
        .filter(|(p, r)| (0..3).any(|c| q(p.color[c]) != q(r.color[c])))
        .count()
}

/// The lit ground of `lights` (light, position, direction) written as GLB and loaded as a model.
fn model(name: &str, lights: &[(Value, [f64; 3], [f64; 3])]) -> (Scene, tempfile::TempDir) {
    let dir = tempfile::tempdir().expect("temp dir");
    let g = lit_ground(lights, dielectric([0.7, 0.7, 0.7], 0.4, false));
    let path = Form::Glb.write(&g, dir.path(), name);
    let scene = SceneLoader::new()
        .load_model(
            &path,
            &ModelOptions {
                size: Some(SIZE),
                ..ModelOptions::default()
            },
        )
        .unwrap_or_else(|e| panic!("{e}"));
    (scene, dir)
}

#[test]
fn a_point_light_with_a_range_matches_the_reference_and_its_window_shows() {
    let (scene, _dir) = model(
        "point_range",
        &[(
            json!({"type": "point", "color": [1.0, 0.9, 0.8], "intensity": 1.2, "range": 3.0}),
            [0.5, 1.0, 0.0],
            [0.0, 0.0, -1.0],
        )],
    );
    let (reference, _) = assert_within_1_lsb("point_range", &scene);
    let mut unbounded = scene.clone();
    unbounded.lights[0].range = None;
    let without = render_reference_as(&unbounded, OutputFormat::Rgba8);
    assert!(
        differing(&reference, &without) > 1000,
        "the window changes the image"
    );
}

#[test]
fn a_spot_with_a_smooth_cone_matches_the_reference_and_its_ramp_shows() {
    let (scene, _dir) = model(
        "spot_smooth",
        &[(
            json!({"type": "spot", "color": [0.9, 1.0, 0.7], "intensity": 3.0, "range": 7.0,
                  "spot": {"innerConeAngle": 0.15, "outerConeAngle": 0.45}}),
            [0.0, 2.5, 0.0],
            [0.1, -1.0, 0.05],
        )],
    );
    let (reference, _) = assert_within_1_lsb("spot_smooth", &scene);
    let mut hard = scene.clone();
    hard.lights[0].inner_cutoff_deg = None;
    let without = render_reference_as(&hard, OutputFormat::Rgba8);
    assert!(
        differing(&reference, &without) > 300,
        "the smooth cone changes the image"
    );
}

#[test]
fn intensities_of_every_light_type_and_a_directional_light_match_the_reference() {
    let (scene, _dir) = model(
        "intensity",
        &[
            (
                json!({"type": "directional", "color": [1.0, 0.6, 0.3], "intensity": 0.5}),
                [0.0, 5.0, 0.0],
                [0.3, -1.0, -0.4],
            ),
            (
                json!({"type": "point", "color": [0.2, 0.4, 1.0], "intensity": 0.8}),
                [-2.0, 1.5, 0.5],
                [0.0, 0.0, -1.0],
            ),
            // Its range turns the window on for every light: the others, unbounded, take the
            // shader's exact-1 path.
            (
                json!({"type": "spot", "intensity": 1.5, "range": 6.0, "spot": {"outerConeAngle": 0.6}}),
                [2.0, 2.0, -1.0],
                [0.0, -1.0, 0.0],
            ),
        ],
    );
    assert_eq!(scene.lights[0].color.x, 0.5);
    let (reference, _) = assert_within_1_lsb("intensity", &scene);
    let mut dim = scene.clone();
    dim.lights[0].color *= 0.5;
    assert!(differing(&reference, &render_reference_as(&dim, OutputFormat::Rgba8)) > 1000);
}

#[test]
fn ranged_lights_are_culled_by_their_range_and_match_the_reference() {
    // Sixteen point lights of constant attenuation: only their range lets the culled pass drop
    // them from the tiles beyond it.
    let mut text = format!(
        "[image]\nwidth = {}\nheight = {}\n[camera]\neye = [0, 8, 6]\ntarget = [0, 0, 0]\nfov_y = 60\n\
         [materials.floor]\ndiffuse = [0.6, 0.6, 0.6]\nspecular = [0.3, 0.3, 0.3]\nshininess = 20\n\
         [[objects]]\nmesh = \"plane\"\nscale = 8\nmaterial = \"floor\"\n",
        SIZE.0, SIZE.1
    );
    for i in 0..16 {
        let (x, z) = (f64::from(i % 4) * 4.0 - 6.0, f64::from(i / 4) * 4.0 - 6.0);
        // Points, smooth spots and hard spots (which take the shader's exact-1 path of the
        // smooth cone).
        let (kind, inner) = match i % 4 {
            0 | 2 => ("point", ""),
            1 => ("spot", "inner_cutoff = 30\n"),
            _ => ("spot", ""),
        };
        text += &format!(
            "[[lights]]\ntype = \"{kind}\"\nposition = [{x}, 0.7, {z}]\ndirection = [0, -1, 0]\n\
             cutoff = 60\n{inner}color = [0.3, 0.25, 0.2]\nrange = 2.5\n"
        );
    }
    let scene = Scene::from_str(&text, std::path::Path::new("ranged.toml")).expect("valid scene");
    let (reference, culled) = assert_within_1_lsb("ranged_culled", &scene);
    assert!(culled, "sixteen ranged lights are drawn by the culled pass");
    let mut unbounded = scene.clone();
    unbounded.lights.iter_mut().for_each(|l| l.range = None);
    assert!(
        differing(
            &reference,
            &render_reference_as(&unbounded, OutputFormat::Rgba8)
        ) > 1000
    );
}

/// The contract's smooth factor also applies to a spot without a cone (cutoff 180): spot = 1
/// times a^2 with cos(cutoff) = -1, the exponent ignored as for any cone-less spot. Scene-file
/// keys, drawn unculled and culled.
#[test]
fn a_coneless_spot_with_an_inner_cutoff_is_smooth_everywhere() {
    for (name, extra) in [("coneless_smooth", ""), ("coneless_smooth_culled", "many")] {
        let mut toml = String::from(
            "[image]\nwidth = 160\nheight = 120\n[camera]\neye = [0, 6, 6]\ntarget = [0, 0, 0]\n\
             [materials.ground]\ndiffuse = [0.7, 0.7, 0.7]\nspecular = [0.3, 0.3, 0.3]\n\
             shininess = 20\n[[objects]]\nmesh = \"plane\"\nmaterial = \"ground\"\n\
             scale = [6, 1, 6]\n[[lights]]\ntype = \"spot\"\nposition = [0, 2, 0]\n\
             direction = [0.3, -1, 0]\ncutoff = 180\ninner_cutoff = 40\nexponent = 5\n\
             attenuation = [1, 0, 0.05]\n",
        );
        if extra == "many" {
            // Enough ranged point lights for the culled pass, dim enough to keep the spot visible.
            for k in 0..10 {
                let x = -5.0 + f64::from(k);
                toml.push_str(&format!(
                    "[[lights]]\ntype = \"point\"\nposition = [{x}, 1, -4]\ncolor = [0.05, 0.05, 0.05]\n\
                     range = 3\n"
                ));
            }
        }
        let scene = common::scene(name, &toml);
        assert_eq!(scene.lights[0].cos_cutoff(), Some(-1.0));
        let (reference, culled) = assert_within_1_lsb(name, &scene);
        assert_eq!(culled, extra == "many", "{name}: culled");
        let mut plain = scene.clone();
        plain.lights[0].inner_cutoff_deg = None;
        let without = render_reference_as(&plain, OutputFormat::Rgba8);
        assert!(
            differing(&reference, &without) > 300,
            "{name}: the smooth factor changes the image"
        );
    }
}
