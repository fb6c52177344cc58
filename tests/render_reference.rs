//! GPU renders against the f64 reference, under validation: every pixel away from a geometric or cone
//! edge is within 1 LSB (8-bit) of the contract's equation evaluated in f64 at the same surface point.
//! Covers each light type, each model, both viewers, both rates, both depth modes, MSAA, sRGB and EXR,
//! culling, two-sided lighting, mirrored transforms, OBJ/MTL and a scene 1e6 units from the origin.

mod common;

use common::{assert_within_1_lsb, render_validated, scene};
use illum::scene::OutputFormat;

const SHINY: &str = r#"
[materials.shiny]
ambient = [0.2, 0.1, 0.1]
diffuse = [0.7, 0.3, 0.2]
specular = [0.9, 0.9, 0.9]
shininess = 32
"#;

/// A directional light from the upper left, in front.
const SUN: &str = "[[lights]]\ntype = \"directional\"\ndirection = [-1, -1, -2]\n";
/// A point light of colour 3: values far above 1 on the highlight.
const BRIGHT_POINT: &str =
    "[[lights]]\ntype = \"point\"\nposition = [1, 1, 2]\ncolor = [3, 3, 3]\n";

/// The shiny sphere filling a 128x128 image; `image` and `shading` add keys to those tables.
fn shiny_sphere(image: &str, shading: &str, lights: &str) -> String {
    format!(
        "[image]\nwidth = 128\nheight = 128\n{image}\n[camera]\neye = [0, 0, 3]\n[shading]\n{shading}\n\
         {SHINY}\n[[objects]]\nmesh = \"sphere\"\nmaterial = \"shiny\"\n{lights}"
    )
}

#[test]
fn directional_light_blinn_phong() {
    assert_within_1_lsb("directional_blinn_phong", &shiny_sphere("", "", SUN));
}

#[test]
fn phong_reflection_model() {
    assert_within_1_lsb("phong", &shiny_sphere("", "model = \"phong\"", SUN));
}

#[test]
fn lambert_model_on_flat_cube_faces() {
    assert_within_1_lsb(
        "lambert_cube",
        r#"
[image]
width = 128
height = 128
[camera]
eye = [2.2, 1.8, 2.6]
[shading]
model = "lambert"
ambient = [0.3, 0.3, 0.3]
[[objects]]
mesh = "cube"
rotate = [10, 20, 0]
[[lights]]
type = "point"
position = [3, 3, 3]
color = [1, 0.8, 0.6]
[[lights]]
type = "directional"
direction = [1, -0.5, -1]
color = [0.2, 0.3, 0.5]
"#,
    );
}

#[test]
fn point_light_with_attenuation() {
    let result = assert_within_1_lsb(
        "point_attenuation",
        r#"
[image]
width = 128
height = 96
[camera]
eye = [0, 0, 2.5]
[materials.wall]
diffuse = [0.9, 0.9, 0.9]
specular = [0.5, 0.5, 0.5]
shininess = 10
[[objects]]
mesh = "plane"
material = "wall"
rotate = [90, 0, 0]
scale = 3
[[lights]]
type = "point"
position = [0.3, 0.2, 0.6]
color = [2, 2, 2]
attenuation = [0.2, 0.5, 1.5]
"#,
    );
    // The fall-off is visible: the brightest and darkest compared pixels differ a lot.
    let lum: Vec<f32> = result.image.rgba.chunks(4).map(|p| p[1]).collect();
    let (lo, hi) = lum
        .iter()
        .fold((f32::MAX, f32::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    assert!(hi - lo > 0.5, "attenuation range {lo}..{hi}");
}

#[test]
fn spot_light_cone_and_exponent() {
    let result = assert_within_1_lsb(
        "spot",
        r#"
[image]
width = 128
height = 128
[camera]
eye = [0, 0, 2.5]
[[objects]]
mesh = "plane"
rotate = [90, 0, 0]
scale = 3
[[lights]]
type = "spot"
position = [0, 0, 1.5]
direction = [0.1, 0, -1]
cutoff = 25
exponent = 10
color = [1.5, 1.5, 1.5]
"#,
    );
    // Both sides of the cone are compared: some pixels are lit by it and some are only ambient.
    let ambient_only = 0.2 * 0.2;
    let (inside, outside) = result
        .reference
        .pixels
        .iter()
        .zip(&result.mask)
        .filter(|(_, &m)| !m)
        .fold((0, 0), |(i, o), (p, _)| {
            if (p.color.x - ambient_only).abs() < 1e-9 {
                (i, o + 1)
            } else {
                (i + 1, o)
            }
        });
    assert!(
        inside > 1000 && outside > 1000,
        "inside {inside}, outside {outside}"
    );
}

#[test]
fn infinite_viewer() {
    let light = "[[lights]]\ntype = \"point\"\nposition = [2, 2, 3]\n";
    assert_within_1_lsb(
        "infinite_viewer",
        &shiny_sphere("", "local_viewer = false", light),
    );
}

#[test]
fn msaa_4x_resolved() {
    assert_within_1_lsb("msaa4", &shiny_sphere("samples = 4", "", SUN));
}

#[test]
fn srgb8_output() {
    assert_within_1_lsb("srgb8", &shiny_sphere("format = \"srgb8\"", "", SUN));
}

#[test]
fn rgba32f_output_keeps_values_above_one() {
    let result = assert_within_1_lsb(
        "rgba32f",
        &shiny_sphere("format = \"rgba32f\"", "", BRIGHT_POINT),
    );
    let brightest = result.image.rgba.iter().cloned().fold(0.0f32, f32::max);
    assert!(
        brightest > 1.5,
        "float output is unclamped: brightest {brightest}"
    );
    // f32 arithmetic against f64, relative to max(|expected|, 1e-3).
    assert!(result.stats.max_relative < 1e-4, "{}", result.stats);
}

#[test]
fn gouraud_vertex_rate_clamps_at_vertices() {
    let toml = shiny_sphere("", "rate = \"vertex\"", BRIGHT_POINT);
    let vertex = assert_within_1_lsb("gouraud", &toml);
    // The same scene per fragment differs: the reference really models per-vertex shading.
    let fragment = render_validated(
        &scene("gouraud_fragment", &shiny_sphere("", "", BRIGHT_POINT)),
        OutputFormat::Rgba8,
    );
    let differing = vertex
        .image
        .rgba
        .chunks(4)
        .zip(fragment.rgba.chunks(4))
        .filter(|(a, b)| (a[0].clamp(0.0, 1.0) - b[0].clamp(0.0, 1.0)).abs() > 2.0 / 255.0)
        .count();
    assert!(
        differing > 100,
        "Gouraud and per-fragment differ on {differing} pixels only"
    );
}

#[test]
fn gouraud_rgba32f_is_not_clamped() {
    let toml = shiny_sphere("format = \"rgba32f\"", "rate = \"vertex\"", BRIGHT_POINT);
    let result = assert_within_1_lsb("gouraud_rgba32f", &toml);
    let brightest = result.image.rgba.iter().cloned().fold(0.0f32, f32::max);
    assert!(
        brightest > 1.5,
        "Gouraud float output is unclamped: brightest {brightest}"
    );
}

/// Two spheres, the far one drawn last: only the depth test keeps the near one in front.
fn occlusion_scene(depth: &str) -> String {
    format!(
        r#"
[image]
width = 128
height = 96
[camera]
eye = [0, 0, 4]
near = 0.5
far = 20
depth = "{depth}"
{SHINY}
[[objects]]
mesh = "sphere"
material = "shiny"
translate = [0.4, 0, 1]
scale = 0.7
[[objects]]
mesh = "cube"
translate = [-0.3, 0, -1]
rotate = [0, 30, 0]
scale = 1.2
[[lights]]
type = "directional"
direction = [-1, -1, -2]
"#
    )
}

#[test]
fn reversed_depth_resolves_occlusion() {
    assert_within_1_lsb("reversed_depth", &occlusion_scene("reversed"));
}

#[test]
fn standard_depth_resolves_occlusion() {
    assert_within_1_lsb("standard_depth", &occlusion_scene("standard"));
}

#[test]
fn two_sided_plane_seen_from_below() {
    // A plane is open, so cull = "auto" draws both sides; from below the normal is flipped to face the
    // viewer and a light below lights it.
    let result = assert_within_1_lsb(
        "two_sided",
        r#"
[image]
width = 128
height = 96
[camera]
eye = [0, -2, 0.5]
target = [0, 0, 0]
[[objects]]
mesh = "plane"
scale = 3
[[lights]]
type = "point"
position = [0, -1, 0]
"#,
    );
    let centre = ((48 * 128 + 64) * 4) as usize;
    assert!(
        result.image.rgba[centre] > 0.5,
        "the underside is lit: {}",
        result.image.rgba[centre]
    );
}

#[test]
fn mirrored_transform_keeps_outward_faces_front() {
    assert_within_1_lsb(
        "mirrored",
        r#"
[image]
width = 128
height = 128
[camera]
eye = [2.2, 1.8, 2.6]
[[objects]]
mesh = "cube"
scale = [-1, 1, 1]
rotate = [0, 25, 0]
[[lights]]
type = "point"
position = [3, 2, 1]
"#,
    );
}

#[test]
fn obj_with_mtl_materials() {
    assert_within_1_lsb(
        "obj_mtl",
        r#"
[image]
width = 128
height = 128
[camera]
eye = [0, 2.2, 2.2]
[[objects]]
mesh = "../examples/meshes/torus.obj"
[[lights]]
type = "directional"
direction = [-1, -2, -1]
[[lights]]
type = "point"
position = [0, 2, 1]
color = [0.5, 0.5, 0.5]
"#,
    );
}

#[test]
fn emission_ambient_and_every_light_type_together() {
    assert_within_1_lsb(
        "all_lights",
        r#"
[image]
width = 128
height = 128
[camera]
eye = [0, 0, 3]
[shading]
ambient = [0.1, 0.15, 0.2]
[materials.m]
ambient = [0.5, 0.5, 0.5]
diffuse = [0.6, 0.5, 0.4]
specular = [0.4, 0.4, 0.4]
shininess = 20
emission = [0.05, 0.02, 0.0]
[[objects]]
mesh = "sphere"
material = "m"
[[lights]]
type = "directional"
direction = [1, 0, -1]
color = [0.3, 0.3, 0.3]
[[lights]]
type = "point"
position = [-2, 1, 2]
color = [0.6, 0.4, 0.2]
attenuation = [1, 0.1, 0.05]
[[lights]]
type = "spot"
position = [0, 3, 1]
direction = [0, -1, -0.3]
cutoff = 40
exponent = 4
color = [0.4, 0.6, 0.9]
"#,
    );
}

#[test]
fn shininess_zero_gives_full_specular_where_lit() {
    // 0^0 = 1 (OpenGL), although lavapipe's pow(0, 0) is 0: specular is k_s * c wherever n.L > 0.
    let result = assert_within_1_lsb(
        "shininess_zero",
        r#"
[image]
width = 96
height = 96
[camera]
eye = [0, 0, 3]
[materials.m]
diffuse = [0.2, 0.2, 0.2]
specular = [0.5, 0.5, 0.5]
shininess = 0
[[objects]]
mesh = "sphere"
material = "m"
[[lights]]
type = "directional"
direction = [0, 0, -1]
"#,
    );
    let centre = ((48 * 96 + 48) * 4) as usize;
    // ambient 0.04 + diffuse 0.2 * n.L (about 1) + specular 0.5.
    assert!(
        (result.image.rgba[centre] - 0.74).abs() < 0.01,
        "centre {}",
        result.image.rgba[centre]
    );
}

#[test]
fn scene_far_from_the_origin_shades_like_one_at_the_origin() {
    let at = |offset: f64| {
        format!(
            r#"
[image]
width = 128
height = 128
[camera]
eye = [{e}, {o}, {f}]
target = [{o}, {o}, {o}]
{SHINY}
[[objects]]
mesh = "sphere"
material = "shiny"
translate = [{o}, {o}, {o}]
[[lights]]
type = "point"
position = [{l}, {l}, {f}]
"#,
            o = offset,
            e = offset,
            f = offset + 3.0,
            l = offset + 1.5,
        )
    };
    let near = assert_within_1_lsb("origin", &at(0.0));
    let far = assert_within_1_lsb("far_1e6", &at(1.0e6));
    let worst = near
        .image
        .rgba
        .iter()
        .zip(&far.image.rgba)
        .zip(near.mask.iter().flat_map(|&m| [m; 4]))
        .filter(|(_, edge)| !edge)
        .map(|((a, b), _)| (a.clamp(0.0, 1.0) - b.clamp(0.0, 1.0)).abs() * 255.0)
        .fold(0.0f32, f32::max);
    assert!(
        worst <= 1.0,
        "1e6 from the origin differs by {worst} LSB from the same scene at the origin"
    );
}
