//! Hard cases of the lighting contract (`shared/scene-format.md`): the special cases of the equation
//! (0^0 = 1, n.L = 0, n.L < 0, L = -e, d = 0, a zero normal, the spot cone's limits, attenuation),
//! output clamping (8-bit, EXR, per-vertex), f32 precision (pow, depth, 1e6 from the origin,
//! non-uniform scale, grazing angles with shininess 10,000), degenerate geometry and a light inside a
//! closed mesh.
//!
//! Every render goes through `common::render_validated` (validation layer with synchronisation
//! validation, no message, no leak) and, unless the case is about 8-bit output, reads back rgba32f.
//! Every pixel is checked for finiteness, and every pixel the case is about against the contract's
//! value computed in f64: in closed form from the case's geometry, with `illum::reference::shade` at
//! the exact surface point, and against the f64 ray-cast reference away from its edge mask.
//!
//! Most cases look at an OBJ square written for the test into a temporary folder: it lies in the
//! plane z = 0 and the camera sits on the +z axis at distance 4 ([`FACING_DEPTH`]), so the view
//! matrix is an exact translation and the object's transform the identity. The square's `vn`
//! normals are chosen freely (they need not be the geometric normal), so n, L, e and h are the same,
//! exactly known, f32-representable vectors at every pixel. With an odd image size the centre
//! pixel's ray is the optical axis. The eye depth 4 is a power of two, so 1/w = 0.25 is exact and
//! attributes that are the same at every vertex interpolate to exactly that value.
//!
//! Tolerances are numbers with their reason next to them: 8-bit comparisons in LSB, float ones as
//! relative errors derived from the precision Vulkan requires of f32 operations (`docs/accuracy.md`).

mod common;

use std::f64::consts::{FRAC_1_SQRT_2, LN_2};
use std::path::Path;

use common::{render_validated, scene};
use glam::{DMat3, DVec3};
use illum::output::{quantize_pixel, write_image};
use illum::reference::{
    compare, eye_lights, render_reference_as, save_failure_artifacts, shade, ErrorStats, EyeLight,
    ReferenceImage,
};
use illum::render::RenderedImage;
use illum::scene::{LightKind, Material, OutputFormat, Scene};

// ---------------------------------------------------------------------------------------------
// Tolerances
// ---------------------------------------------------------------------------------------------

/// One ULP relative to the value, at its largest: 2^-23 (the spacing of f32 numbers in [1, 2)). The
/// Vulkan precision rules are stated in ULP of the result.
const ULP: f64 = f32::EPSILON as f64;

/// Relative tolerance for a colour the GPU computes in f32 along a path without cancellation and with
/// shininess 0 or 1. Per light, `illuminate` takes about 40 f32 operations from the uploaded inputs
/// to the colour. Vulkan allows 0.5 ULP for add, sub and mul (correctly rounded) and fma, 2.5 ULP
/// for division, 2 for inversesqrt (normalize) and 4.5 for sqrt (inherited from 1/inversesqrt;
/// length uses it). Without cancellation relative errors add: even at 2.5 ULP for every operation
/// and 4.5 for the square roots the bound is about 105 ULP = 1.25e-5. Interpolation of varyings is
/// not covered by the spec's ULP rules; the remaining 0.25e-5 leaves room for a few ULP there. For
/// shininess 1, pow adds 2^-21 ln 2 = 3.3e-7 (see [`pow_relative_bound`]), which the margin
/// absorbs. Measured: at most 1.3e-6.
const REL_TOL: f64 = 1.5e-5;

/// 8-bit comparisons: rounding two values that differ by far less than a step may still land on
/// neighbouring steps, so 1 LSB is the tightest meaningful bound.
const MAX_LSB: u8 = 1;

/// Absolute error of log2(x) for x in [0.5, 2] allowed by Vulkan (2^-21).
const LOG2_ABS: f64 = 1.0 / 2_097_152.0;

/// The relative error Vulkan allows for pow(x, s) = exp2(s log2 x) with x in [0.5, 2], given a
/// relative error `input` already in x: the input error is raised to the power s (s times
/// `input`); log2's absolute error 2^-21 times s, and the rounding of the product s log2 x (half a
/// ULP of it), shift the argument of exp2 by `delta`, a relative change of 2^delta - 1 <= delta ln 2
/// (to first order); exp2 itself may be off by 3 + 2 |s log2 x| ULP.
fn pow_relative_bound(x: f64, s: f64, input: f64) -> f64 {
    let argument = (s * x.log2()).abs();
    let delta = s * LOG2_ABS + 0.5 * ULP * argument;
    s * input + delta * LN_2 + (3.0 + 2.0 * argument) * ULP
}

// ---------------------------------------------------------------------------------------------
// Scenes
// ---------------------------------------------------------------------------------------------

/// Distance from the camera to the plane z = 0 in the facing layout; a power of two, so 1/w is
/// exact.
const FACING_DEPTH: f64 = 4.0;

/// The default odd image size: the centre pixel's ray is the optical axis.
const SIZE: u32 = 33;

/// `[image]` (rgba32f), `[camera]` on the +z axis at [`FACING_DEPTH`] looking at the origin, and
/// `[shading]` with the given keys.
fn facing(width: u32, height: u32, shading: &str) -> String {
    format!(
        "[image]\nwidth = {width}\nheight = {height}\nformat = \"rgba32f\"\nbackground = [0.1, 0.2, 0.3]\n\
         [camera]\neye = [0, 0, {FACING_DEPTH}]\n[shading]\n{shading}\n"
    )
}

/// Material `m`: k_a, k_d, k_s and emission differ per channel, so a dropped or swapped term shows.
fn material(shininess: f64) -> String {
    format!(
        "[materials.m]\nambient = [0.2, 0.3, 0.4]\ndiffuse = [0.5, 0.4, 0.3]\n\
         specular = [0.4, 0.5, 0.6]\nshininess = {shininess}\nemission = [0.01, 0.02, 0.03]\n"
    )
}

/// An `[[objects]]` entry for `mesh` with material `m`.
fn object(mesh: &str) -> String {
    format!("[[objects]]\nmesh = \"{mesh}\"\nmaterial = \"m\"\n")
}

/// A square in the plane z = 0 with corners (-h, -h), (h, -h), (h, h), (-h, h), counter-clockwise
/// seen from +z (it faces the camera), split along the diagonal from (-h, -h) to (h, h), with the
/// given `vn` at each corner in that order.
fn quad_obj(half: f64, normals: [[f64; 3]; 4]) -> String {
    let corners = [(-half, -half), (half, -half), (half, half), (-half, half)];
    let mut text = String::new();
    for (x, y) in corners {
        text += &format!("v {x} {y} 0\n");
    }
    for [x, y, z] in normals {
        text += &format!("vn {x} {y} {z}\n");
    }
    text + "f 1//1 2//2 3//3\nf 1//1 3//3 4//4\n"
}

/// Writes an OBJ file into `dir` and returns its absolute path for a scene's `mesh` key.
fn write_obj(dir: &tempfile::TempDir, name: &str, text: &str) -> String {
    let path = dir.path().join(name);
    std::fs::write(&path, text).expect("write the test OBJ");
    path.to_str().expect("a UTF-8 temporary path").to_string()
}

fn temp_dir() -> tempfile::TempDir {
    tempfile::tempdir().expect("a temporary folder")
}

/// The scene's material called `name`.
fn material_named<'a>(scene: &'a Scene, name: &str) -> &'a Material {
    scene
        .materials
        .iter()
        .find(|m| m.name == name)
        .unwrap_or_else(|| panic!("material {name}"))
}

/// emission + k_a c_a: what every lit pixel has before any light.
fn base(scene: &Scene, m: &Material) -> DVec3 {
    m.emission + m.ambient * scene.shading.ambient
}

/// The eye-space point where pixel (x, y)'s centre ray meets the plane z = -depth, with z set to
/// exactly -depth.
fn plane_point(scene: &Scene, x: u32, y: u32, depth: f64) -> DVec3 {
    let (w, h) = (scene.image.width, scene.image.height);
    let ray = scene.camera.eye_ray(f64::from(x), f64::from(y), w, h);
    let s = depth / -ray.z;
    DVec3::new(ray.x * s, ray.y * s, -depth)
}

/// A point light in eye space, built by hand (independently of `eye_lights`).
fn eye_point_light(position: DVec3, color: DVec3, attenuation: DVec3) -> EyeLight {
    EyeLight {
        kind: LightKind::Point,
        color,
        position,
        direction: DVec3::NEG_Z,
        attenuation,
        cos_cutoff: None,
        exponent: 0.0,
        range: None,
        cos_inner: None,
    }
}

// ---------------------------------------------------------------------------------------------
// Checks
// ---------------------------------------------------------------------------------------------

fn pixel(image: &RenderedImage, x: u32, y: u32) -> [f32; 4] {
    let i = ((y * image.width + x) * 4) as usize;
    [
        image.rgba[i],
        image.rgba[i + 1],
        image.rgba[i + 2],
        image.rgba[i + 3],
    ]
}

fn assert_all_finite(name: &str, image: &RenderedImage) {
    let bad = image.rgba.iter().filter(|v| !v.is_finite()).count();
    assert_eq!(bad, 0, "{name}: {bad} non-finite values");
}

/// |a - e| / max(|e|, 1e-3), the relative error `compare` reports (values near 0 are judged by
/// their absolute error).
fn relative_error(actual: f32, expected: f64) -> f64 {
    (f64::from(actual) - expected).abs() / expected.abs().max(1e-3)
}

/// Asserts that every value of the image is finite and that every pixel for which `expected`
/// returns a colour matches it within `tolerance` (relative) in each channel and has alpha 1.
/// Returns the largest relative error and how many pixels were checked.
fn assert_pixels(
    name: &str,
    image: &RenderedImage,
    tolerance: f64,
    expected: impl Fn(u32, u32) -> Option<DVec3>,
) -> (f64, usize) {
    assert_all_finite(name, image);
    let (mut worst, mut checked) = (0.0f64, 0);
    for y in 0..image.height {
        for x in 0..image.width {
            let Some(e) = expected(x, y) else { continue };
            let a = pixel(image, x, y);
            for (c, e) in [e.x, e.y, e.z, 1.0].into_iter().enumerate() {
                let error = relative_error(a[c], e);
                worst = worst.max(error);
                assert!(
                    error <= tolerance,
                    "{name}: pixel ({x}, {y}) channel {c}: {} instead of {e} (relative error {error:.3e} > {tolerance:.1e})",
                    a[c]
                );
            }
            checked += 1;
        }
    }
    println!("{name}: {checked} pixels within {worst:.3e} (relative) of the closed form");
    (worst, checked)
}

/// The f64 ray-cast reference of a render, its edge mask and the comparison outside the mask.
struct Checked {
    reference: ReferenceImage,
    mask: Vec<bool>,
    stats: ErrorStats,
}

/// Compares `image` (rendered for `format`) with the f64 reference of `scene` outside the edge
/// mask: no non-finite value anywhere, at most `max_lsb` 8-bit steps, and for rgba32f a relative
/// error of at most `tolerance` (pass `f64::INFINITY` where only LSB count). Saves the images under
/// `target/test-artifacts/` on failure.
fn against_reference(
    name: &str,
    scene: &Scene,
    image: &RenderedImage,
    format: OutputFormat,
    max_lsb: u8,
    tolerance: f64,
) -> Checked {
    let reference = render_reference_as(scene, format);
    let mask = reference.edge_mask();
    let stats = compare(&image.rgba, &reference, format, &mask);
    println!("{name}: {stats}");
    let relative_ok = format != OutputFormat::Rgba32f || stats.max_relative <= tolerance;
    let ok = stats.non_finite == 0 && stats.max_lsb <= max_lsb && relative_ok && stats.compared > 0;
    if !ok {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/test-artifacts");
        let _ = save_failure_artifacts(&dir, name, &image.rgba, &reference, &mask, format);
    }
    assert!(
        ok,
        "{name}: against the f64 reference: {stats} (allowed: {max_lsb} LSB, relative {tolerance:.1e})"
    );
    Checked {
        reference,
        mask,
        stats,
    }
}

/// Every pixel of the reference shows a surface: the square fills the picture.
fn assert_covers_image(name: &str, reference: &ReferenceImage) {
    let empty = reference
        .pixels
        .iter()
        .filter(|p| p.surface.is_none())
        .count();
    assert_eq!(empty, 0, "{name}: {empty} background pixels");
}

fn render(name: &str, toml: &str) -> (Scene, RenderedImage) {
    let scene = scene(name, toml);
    let format = scene.image.format.unwrap_or(OutputFormat::Rgba32f);
    let image = render_validated(&scene, format);
    (scene, image)
}

// ---------------------------------------------------------------------------------------------
// 1-4: the equation's special cases with every pixel sharing n, L, e and h
// ---------------------------------------------------------------------------------------------

/// Shininess 0 with n.L > 0 while n.h = 0 or n.h < 0: max(n.h, 0)^0 = 0^0 = 1 (OpenGL), so the
/// specular term is k_s c in full (lavapipe's own `pow(0, 0)` is 0). Phong's R.e is negative in the
/// same geometry, with the same outcome.
#[test]
fn shininess_zero_gives_full_specular_where_n_dot_h_is_zero_or_negative() {
    let dir = temp_dir();
    // Directional light travelling along -x: L = (1, 0, 0); infinite viewer e = (0, 0, 1), so
    // h = (1, 0, 1)/sqrt(2) everywhere. The normals lean away from the viewer (the square itself
    // faces the camera):
    // - vn (1, 0, -1): n.L = 1/sqrt(2) and n.h = (1 - 1)/2 = 0 exactly (in f64 too: the normalised
    //   components are equal and opposite). Phong: R = 2(n.L)n - L = (0, 0, -1), R.e = -1.
    // - vn (1, 0, -2): n.L = 1/sqrt(5), n.h = (1 - 2)/sqrt(10) < 0. Phong: R.e = -0.8.
    let cases = [
        ("zero", [1.0, 0.0, -1.0], FRAC_1_SQRT_2),
        ("negative", [1.0, 0.0, -2.0], 1.0 / 5f64.sqrt()),
    ];
    for (label, vn, n_dot_l) in cases {
        let mesh = write_obj(&dir, &format!("{label}.obj"), &quad_obj(2.0, [vn; 4]));
        let n = DVec3::from_array(vn).normalize();
        let l = DVec3::X;
        let h = (l + DVec3::Z).normalize();
        assert!((n.dot(l) - n_dot_l).abs() < 1e-15);
        if label == "zero" {
            assert_eq!(n.dot(h), 0.0, "n.h is exactly 0 in f64");
        } else {
            assert!(n.dot(h) < -0.3, "n.h = {}", n.dot(h));
        }
        for model in ["blinn-phong", "phong"] {
            let name = format!("shininess0_n_dot_h_{label}_{model}");
            let toml = facing(
                SIZE,
                SIZE,
                &format!("model = \"{model}\"\nlocal_viewer = false"),
            ) + &material(0.0)
                + &object(&mesh)
                + "[[lights]]\ntype = \"directional\"\ndirection = [-1, 0, 0]\n";
            let (s, image) = render(&name, &toml);
            let m = material_named(&s, "m");
            // The contract by hand: c = 1, att = spot = 1, specular k_s * 1.
            let expected = base(&s, m) + m.diffuse * n_dot_l + m.specular;
            let p = DVec3::new(0.3, -0.2, -FACING_DEPTH);
            let lights = eye_lights(&s);
            assert!(
                (shade(p, n, m, &lights, &s.shading) - expected)
                    .abs()
                    .max_element()
                    < 1e-12
            );
            // Without 0^0 = 1 the specular k_s (0.4..0.6) would be missing: thousands of times the
            // tolerance.
            assert_pixels(&name, &image, REL_TOL, |_, _| Some(expected));
            let checked =
                against_reference(&name, &s, &image, OutputFormat::Rgba32f, MAX_LSB, REL_TOL);
            assert_covers_image(&name, &checked.reference);
        }
    }
}

/// n.L exactly 0 (a light in the tangent plane) removes the specular term through [n.L > 0], even
/// though n.h > 0 and, with shininess 0, (n.h)^0 = 1 would otherwise add k_s c.
#[test]
fn grazing_light_with_n_dot_l_zero_gives_no_specular() {
    let dir = temp_dir();
    let mesh = write_obj(&dir, "flat.obj", &quad_obj(2.0, [[0.0, 0.0, 1.0]; 4]));
    // n = (0, 0, 1) and L = (1, 0, 0) are exact in f32: n.L = 0 exactly at every pixel. Infinite
    // viewer: h = (1, 0, 1)/sqrt(2), n.h = 0.71; local viewer: n.h = e_z / |L + e| > 0.5 here;
    // Phong: R = -L, R.e = 0 (0^0 = 1 as well).
    for (label, shading) in [
        ("infinite", "local_viewer = false"),
        ("local", "local_viewer = true"),
        ("phong", "model = \"phong\"\nlocal_viewer = false"),
    ] {
        let name = format!("n_dot_l_zero_{label}");
        let toml = facing(SIZE, SIZE, shading)
            + &material(0.0)
            + &object(&mesh)
            + "[[lights]]\ntype = \"directional\"\ndirection = [-1, 0, 0]\ncolor = [2, 2, 2]\n";
        let (s, image) = render(&name, &toml);
        let m = material_named(&s, "m");
        let expected = base(&s, m);
        for (x, y) in [(0, 0), (SIZE / 2, SIZE / 2), (SIZE - 1, 3)] {
            let p = plane_point(&s, x, y, FACING_DEPTH);
            let e = if label == "local" {
                (-p).normalize()
            } else {
                DVec3::Z
            };
            assert!(DVec3::Z.dot((DVec3::X + e).normalize()) > 0.5, "n.h > 0");
        }
        assert_pixels(&name, &image, REL_TOL, |_, _| Some(expected));
        against_reference(&name, &s, &image, OutputFormat::Rgba32f, MAX_LSB, REL_TOL);
    }
}

/// A light behind the surface (n.L < 0) adds neither diffuse nor specular, even where the halfway
/// vector still leans toward the normal (n.h > 0) and shininess 0 would make any n.h count fully.
#[test]
fn light_behind_the_surface_adds_nothing_even_with_n_dot_h_positive() {
    let dir = temp_dir();
    let mesh = write_obj(&dir, "flat.obj", &quad_obj(2.0, [[0.0, 0.0, 1.0]; 4]));
    // L = (0.6, 0, -0.8): n.L = -0.8. Infinite viewer: h ~ (0.6, 0, 0.2), n.h = 0.32. Local viewer:
    // e_z >= 0.86 over the picture, so n.h ~ e_z - 0.8 > 0 too.
    for (label, shading) in [
        ("infinite", "local_viewer = false"),
        ("local", "local_viewer = true"),
    ] {
        let name = format!("n_dot_l_negative_{label}");
        let toml = facing(SIZE, SIZE, shading)
            + &material(0.0)
            + &object(&mesh)
            + "[[lights]]\ntype = \"directional\"\ndirection = [-0.6, 0, 0.8]\ncolor = [2, 2, 2]\n";
        let (s, image) = render(&name, &toml);
        let m = material_named(&s, "m");
        let l = -eye_lights(&s)[0].direction;
        assert!((l - DVec3::new(0.6, 0.0, -0.8)).length() < 1e-15);
        for y in 0..SIZE {
            for x in 0..SIZE {
                let p = plane_point(&s, x, y, FACING_DEPTH);
                let e = if label == "local" {
                    (-p).normalize()
                } else {
                    DVec3::Z
                };
                assert!(
                    DVec3::Z.dot((l + e).normalize()) > 0.02,
                    "n.h > 0 at ({x}, {y})"
                );
            }
        }
        assert_pixels(&name, &image, REL_TOL, |_, _| Some(base(&s, m)));
        against_reference(&name, &s, &image, OutputFormat::Rgba32f, MAX_LSB, REL_TOL);
    }
}

/// L = -e has no halfway vector: the light contributes nothing (no NaN from normalising zero), even
/// with n.L > 0; the next light still counts.
#[test]
fn zero_halfway_vector_contributes_nothing() {
    let dir = temp_dir();
    // vn (1, 0, -1): n.L = 1/sqrt(2) > 0 for L = (0, 0, -1) = -e (infinite viewer), so without the
    // rule the light would add k_d c / sqrt(2) and NaN from normalize(0).
    let mesh = write_obj(&dir, "leaning.obj", &quad_obj(2.0, [[1.0, 0.0, -1.0]; 4]));
    let name = "zero_halfway";
    // Light 0 travels along +z: L = -e. Light 1 (colour 0.5) has L = (1, 0, 0): n.L = 1/sqrt(2),
    // n.h = 0, shininess 0: it adds 0.5 (k_d / sqrt(2) + k_s).
    let toml = facing(SIZE, SIZE, "local_viewer = false")
        + &material(0.0)
        + &object(&mesh)
        + "[[lights]]\ntype = \"directional\"\ndirection = [0, 0, 1]\ncolor = [3, 3, 3]\n\
           [[lights]]\ntype = \"directional\"\ndirection = [-1, 0, 0]\ncolor = [0.5, 0.5, 0.5]\n";
    let (s, image) = render(name, &toml);
    let m = material_named(&s, "m");
    let lights = eye_lights(&s);
    assert_eq!(-lights[0].direction, DVec3::NEG_Z, "L = -e exactly");
    let expected = base(&s, m) + 0.5 * (m.diffuse * FRAC_1_SQRT_2 + m.specular);
    assert_pixels(name, &image, REL_TOL, |_, _| Some(expected));
    against_reference(name, &s, &image, OutputFormat::Rgba32f, MAX_LSB, REL_TOL);
}

// ---------------------------------------------------------------------------------------------
// 5: a light at the surface point, a zero-length normal
// ---------------------------------------------------------------------------------------------

/// A point light exactly at a surface point (d = 0) contributes nothing there and yields no NaN.
///
/// An exact d = 0 needs the f32 surface point to equal the light's position bit for bit. Vertex
/// positions are exact (model-view is an exact translation here), interpolated fragment positions
/// need not be, so the exact case is tested per vertex: the light sits on corner (1, 1) of the
/// square, in its plane, so at that corner d = 0 and at the other three n.L = 0 exactly; a second,
/// directional light lights every vertex the same. A NaN at the corner would spread over both
/// triangles, a light taken as fully lit would make a bright corner. Per fragment, the light sits at
/// the square's centre, the reference's centre pixel (d = 0 in f64): every pixel must be finite and,
/// the centre and its neighbours included, get nothing from the point light.
#[test]
fn light_at_the_surface_point_contributes_nothing() {
    let dir = temp_dir();
    let mesh = write_obj(&dir, "small.obj", &quad_obj(1.0, [[0.0, 0.0, 1.0]; 4]));
    let lights = "[[lights]]\ntype = \"point\"\nposition = [1, 1, 0]\ncolor = [3, 3, 3]\n\
                  [[lights]]\ntype = \"directional\"\ndirection = [0, 0, -1]\ncolor = [0.3, 0.3, 0.3]\n";
    let name = "light_at_vertex";
    let toml = facing(SIZE, SIZE, "rate = \"vertex\"\nlocal_viewer = false")
        + &material(0.0)
        + &object(&mesh)
        + lights;
    let (s, image) = render(name, &toml);
    let m = material_named(&s, "m");
    let eye = eye_lights(&s);
    assert_eq!(eye[0].position, DVec3::new(1.0, 1.0, -FACING_DEPTH));
    assert_eq!(
        s.model_view(0).transform_point3(DVec3::new(1.0, 1.0, 0.0)),
        eye[0].position,
        "the corner is exactly at the light"
    );
    // Directional: n.L = 1, h = (0, 0, 1), (n.h)^0 = 1.
    let expected = base(&s, m) + 0.3 * (m.diffuse + m.specular);
    let checked = against_reference(name, &s, &image, OutputFormat::Rgba32f, MAX_LSB, REL_TOL);
    let w = s.image.width;
    let (_, covered) = assert_pixels(name, &image, REL_TOL, |x, y| {
        let i = (y * w + x) as usize;
        let p = &checked.reference.pixels[i];
        (!checked.mask[i] && p.surface.is_some()).then_some(expected)
    });
    assert!(covered > 200, "{covered} pixels of the square checked");

    let name = "light_at_fragment";
    let toml = facing(SIZE, SIZE, "local_viewer = false")
        + &material(0.0)
        + &object(&mesh)
        + &lights.replace("position = [1, 1, 0]", "position = [0, 0, 0]");
    let (s, image) = render(name, &toml);
    assert_all_finite(name, &image);
    let checked = against_reference(name, &s, &image, OutputFormat::Rgba32f, MAX_LSB, REL_TOL);
    let centre = (SIZE / 2 * SIZE + SIZE / 2) as usize;
    let centre_surface = checked.reference.pixels[centre].surface.as_ref().unwrap();
    assert_eq!(
        centre_surface.position,
        DVec3::new(0.0, 0.0, -FACING_DEPTH),
        "the reference's centre pixel is at the light"
    );
    assert_eq!(
        centre_surface.lights[0],
        illum::reference::LightState::AtSurface
    );
    // On the GPU the centre fragment gets nothing from the point light either: its interpolated z is
    // exactly -4 (module doc), so v lies in the plane and n.L = 0 even if its x, y are not exactly 0
    // (and d = 0 if they are). The same holds at every other pixel of the square; the mask only
    // leaves out the coverage edges and the centre's neighbourhood, which are checked here too.
    let m = material_named(&s, "m");
    let expected = base(&s, m) + 0.3 * (m.diffuse + m.specular);
    let (_, covered) = assert_pixels(name, &image, REL_TOL, |x, y| {
        let near_centre = x.abs_diff(SIZE / 2) <= 1 && y.abs_diff(SIZE / 2) <= 1;
        let i = (y * SIZE + x) as usize;
        let p = &checked.reference.pixels[i];
        (near_centre || (!checked.mask[i] && p.surface.is_some())).then_some(expected)
    });
    assert!(covered > 200, "{covered} pixels of the square checked");
}

/// A zero-length normal (`vn 0 0 0`) leaves emission + k_a c_a only, per fragment and per vertex,
/// without NaN; where only one corner's normal is zero the interpolated normal is renormalised and
/// lit as usual.
#[test]
fn zero_length_normal_gives_emission_and_ambient_only() {
    let dir = temp_dir();
    // Left square: every normal zero. Right square: corner (0.2, -1) zero, the others (0, 0, 1).
    let mut text = String::new();
    for (x0, x1) in [(-2.2, -0.2), (0.2, 2.2)] {
        for (x, y) in [(x0, -1.0), (x1, -1.0), (x1, 1.0), (x0, 1.0)] {
            text += &format!("v {x} {y} 0\n");
        }
    }
    text += "vn 0 0 0\nvn 0 0 1\n";
    text += "f 1//1 2//1 3//1\nf 1//1 3//1 4//1\n";
    text += "f 5//1 6//2 7//2\nf 5//1 7//2 8//2\n";
    let mesh = write_obj(&dir, "zero_normals.obj", &text);
    let lights = "[[lights]]\ntype = \"directional\"\ndirection = [0, 0, -1]\n\
                  [[lights]]\ntype = \"point\"\nposition = [0, 0, 2]\ncolor = [2, 2, 2]\n\
                  [[lights]]\ntype = \"spot\"\nposition = [0, 1, 2]\ndirection = [0, -0.5, -1]\n\
                  cutoff = 60\nexponent = 1\n";
    for rate in ["fragment", "vertex"] {
        let name = format!("zero_normal_{rate}");
        let toml = facing(65, SIZE, &format!("rate = \"{rate}\""))
            + &material(1.0)
            + &object(&mesh)
            + lights;
        let (s, image) = render(&name, &toml);
        let m = material_named(&s, "m");
        let checked = against_reference(&name, &s, &image, OutputFormat::Rgba32f, MAX_LSB, REL_TOL);
        let (w, expected) = (s.image.width, base(&s, m));
        // Every compared pixel of the left square (object part with zero normals: x < the gap).
        let (_, left) = assert_pixels(&name, &image, REL_TOL, |x, y| {
            let i = (y * w + x) as usize;
            let surface = checked.reference.pixels[i].surface.as_ref()?;
            (!checked.mask[i] && surface.position.x < 0.0).then_some(expected)
        });
        assert!(left > 200, "{left} pixels with a zero normal checked");
        // The right square is lit (the zero corner does not darken it): its centre is far above
        // the unlit colour.
        let lit = pixel(&image, 48, SIZE / 2);
        assert!(
            f64::from(lit[0]) > expected.x + 0.3,
            "{name}: right square {lit:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 6-9: spot cones and attenuation
// ---------------------------------------------------------------------------------------------

/// Cutoff 180 means no cone: the spot factor is 1 whatever the exponent, also behind the spot's
/// direction (t < 0, where t^128 would be 0 or NaN).
#[test]
fn spot_cutoff_180_is_a_point_light_even_behind_its_direction() {
    let dir = temp_dir();
    let mesh = write_obj(&dir, "flat.obj", &quad_obj(2.0, [[0.0, 0.0, 1.0]; 4]));
    // The light is 1 in front of the square and shines away from it, toward the camera: every
    // surface point is behind it (t = -L_z < 0).
    let light = |kind: &str| {
        format!(
            "[[lights]]\ntype = \"{kind}\"\nposition = [0, 0, 1]\ndirection = [0, 0, 1]\n\
             cutoff = 180\nexponent = 128\ncolor = [1.5, 1.5, 1.5]\nattenuation = [1, 0.2, 0]\n"
        )
    };
    let toml = |kind: &str| facing(SIZE, SIZE, "") + &material(1.0) + &object(&mesh) + &light(kind);
    let name = "spot_cutoff_180";
    let (s, image) = render(name, &toml("spot"));
    let m = material_named(&s, "m");
    let point = [eye_point_light(
        DVec3::new(0.0, 0.0, -3.0),
        DVec3::splat(1.5),
        DVec3::new(1.0, 0.2, 0.0),
    )];
    let n = DVec3::Z;
    let (worst, _) = assert_pixels(name, &image, REL_TOL, |x, y| {
        let p = plane_point(&s, x, y, FACING_DEPTH);
        let to_light = (point[0].position - p).normalize();
        assert!(-to_light.dot(DVec3::Z) < -0.35, "behind the spot: t < 0");
        let c = shade(p, n, m, &point, &s.shading);
        assert!(c.x > base(&s, m).x + 0.3, "lit");
        Some(c)
    });
    against_reference(name, &s, &image, OutputFormat::Rgba32f, MAX_LSB, REL_TOL);
    // The same light as a point light renders the same bits.
    let (_, as_point) = render("spot_cutoff_180_point", &toml("point"));
    assert!(
        image.rgba == as_point.rgba,
        "cutoff 180 renders exactly like a point light"
    );
    println!("{name}: max relative error {worst:.3e}");
}

/// Cutoff 90 puts the cone's boundary at t = 0, and the boundary is inside: exponent 0 gives
/// spot = 0^0 = 1, exponent 2 gives 0^2 = 0.
///
/// t = 0 exactly needs -L perpendicular to the spot direction at every point: the light sits in the
/// square's plane (at x = 3, off to the right) and shines along -z, and the square's normals lean
/// toward it (vn (1, 0, 1)), so n.L > 0 while t = L_z = 0 exactly, per vertex (exact positions) and
/// per fragment (the interpolated z is exactly -4, see the module doc). The fragment-rate check is
/// against the closed form at the exact plane point: the ray-cast reference interpolates z with
/// barycentrics that need not sum to exactly 1, which on this boundary flips pixels at random.
#[test]
fn spot_cutoff_90_includes_its_boundary() {
    let dir = temp_dir();
    let mesh = write_obj(&dir, "leaning.obj", &quad_obj(2.0, [[1.0, 0.0, 1.0]; 4]));
    for rate in ["fragment", "vertex"] {
        for exponent in [0.0, 2.0] {
            let name = format!("spot_cutoff_90_{rate}_exponent_{exponent}");
            let toml = facing(
                SIZE,
                SIZE,
                &format!("rate = \"{rate}\"\nlocal_viewer = false"),
            ) + &material(1.0)
                + &object(&mesh)
                + &format!(
                    "[[lights]]\ntype = \"spot\"\nposition = [3, 0, 0]\ndirection = [0, 0, -1]\n\
                     cutoff = 90\nexponent = {exponent}\ncolor = [1.5, 1.5, 1.5]\n"
                );
            let (s, image) = render(&name, &toml);
            let m = material_named(&s, "m");
            let lights = eye_lights(&s);
            assert_eq!(lights[0].cos_cutoff, Some(0.0));
            let n = DVec3::new(1.0, 0.0, 1.0).normalize();
            let unlit = base(&s, m);
            if rate == "fragment" {
                assert_pixels(&name, &image, REL_TOL, |x, y| {
                    let p = plane_point(&s, x, y, FACING_DEPTH);
                    let l = (lights[0].position - p).normalize();
                    assert_eq!((-l).dot(lights[0].direction), 0.0, "t = 0 at ({x}, {y})");
                    assert!(n.dot(l) > 0.4, "n.L > 0 at ({x}, {y})");
                    let c = shade(p, n, m, &lights, &s.shading);
                    if exponent == 0.0 {
                        assert!(c.x > unlit.x + 0.2, "lit on the boundary");
                    } else {
                        assert_eq!(c, unlit, "0^2 = 0");
                    }
                    Some(c)
                });
            } else {
                let checked =
                    against_reference(&name, &s, &image, OutputFormat::Rgba32f, MAX_LSB, REL_TOL);
                assert_covers_image(&name, &checked.reference);
                let centre = pixel(&image, SIZE / 2, SIZE / 2);
                if exponent == 0.0 {
                    assert!(f64::from(centre[0]) > unlit.x + 0.2, "{name}: {centre:?}");
                } else {
                    assert_pixels(&name, &image, REL_TOL, |_, _| Some(unlit));
                }
            }
        }
    }
}

/// Cutoff 0: the cone is its axis alone (t >= cos 0 = 1). The pixel on the axis is lit, every other
/// pixel is not.
///
/// The camera looks straight down at the floor (the built-in plane), the spot hangs 3 above the
/// pixel on the optical axis and shines straight down, direction (0, -1, 0). In eye space the light
/// is at (0, 0, -1), its direction (0, 0, -1) and the axis pixel's point (e, e', -4) with |e|, |e'|
/// at most a few 1e-7 (interpolation): v = (-e, -e', 3), and e^2 + e'^2 < 2^-24 * 9 vanishes next to
/// 9 in f32, so dot(v, v) = 9, d = sqrt(9) = 3 and L_z = 3/3 = 1 exactly (sqrt and division are
/// correctly rounded on lavapipe; sqrt(fl(x^2)) = |x| in binary floating point), so t = 1. The
/// renderer does not widen the cone (no tolerance): a direction or offset that is not exact in f32
/// can leave t at 0.99999994 and the pixel dark, which is the contract evaluated at the f32 inputs.
/// The neighbouring pixels are 0.1 off the axis: t = 0.9994, dark.
#[test]
fn spot_cutoff_0_lights_only_its_axis() {
    let name = "spot_cutoff_0";
    let toml = format!(
        "[image]\nwidth = {SIZE}\nheight = {SIZE}\nformat = \"rgba32f\"\n\
         [camera]\neye = [0, 4, 0]\ntarget = [0, 0, 0]\nup = [0, 0, -1]\n\
         [shading]\nlocal_viewer = false\n{}\
         [[objects]]\nmesh = \"plane\"\nmaterial = \"m\"\nscale = 4\n\
         [[lights]]\ntype = \"spot\"\nposition = [0, 3, 0]\ndirection = [0, -1, 0]\ncutoff = 0\n\
         exponent = 5\ncolor = [1.5, 1.5, 1.5]\n",
        material(1.0)
    );
    let (s, image) = render(name, &toml);
    let m = material_named(&s, "m");
    let lights = eye_lights(&s);
    assert_eq!(lights[0].position, DVec3::new(0.0, 0.0, -1.0));
    assert_eq!(lights[0].direction, DVec3::NEG_Z);
    assert_eq!(lights[0].cos_cutoff, Some(1.0));
    let unlit = base(&s, m);
    // On the axis: L = (0, 0, 1) = h, n.L = n.h = 1, t^5 = 1.
    let on_axis = unlit + 1.5 * (m.diffuse + m.specular);
    let centre = SIZE / 2;
    let p = plane_point(&s, centre, centre, FACING_DEPTH);
    assert_eq!(p, DVec3::new(0.0, 0.0, -FACING_DEPTH));
    assert_eq!(shade(p, DVec3::Z, m, &lights, &s.shading), on_axis);
    assert_pixels(name, &image, REL_TOL, |x, y| {
        Some(if (x, y) == (centre, centre) {
            on_axis
        } else {
            unlit
        })
    });
    let checked = against_reference(name, &s, &image, OutputFormat::Rgba32f, MAX_LSB, REL_TOL);
    assert_covers_image(name, &checked.reference);
}

/// Attenuation (0, 0, 1) at d = 2 is exactly 1/4. The camera looks down at the floor with a point
/// light 2 above the axis pixel (d = 2 exactly there, by the argument of the cutoff-0 case); every
/// other pixel gets 1/d^2 at its own distance.
#[test]
fn quadratic_attenuation_at_distance_two_is_a_quarter() {
    let name = "attenuation_quadratic";
    let toml = format!(
        "[image]\nwidth = {SIZE}\nheight = {SIZE}\nformat = \"rgba32f\"\n\
         [camera]\neye = [0, 4, 0]\ntarget = [0, 0, 0]\nup = [0, 0, -1]\n\
         [shading]\nlocal_viewer = false\n{}\
         [[objects]]\nmesh = \"plane\"\nmaterial = \"m\"\nscale = 4\n\
         [[lights]]\ntype = \"point\"\nposition = [0, 2, 0]\nattenuation = [0, 0, 1]\n\
         color = [2, 2, 2]\n",
        material(1.0)
    );
    let (s, image) = render(name, &toml);
    let m = material_named(&s, "m");
    let light = [eye_point_light(
        DVec3::new(0.0, 0.0, -2.0),
        DVec3::splat(2.0),
        DVec3::Z,
    )];
    // On the axis: att = 1/4, n.L = n.h = 1.
    let on_axis = base(&s, m) + 0.25 * 2.0 * (m.diffuse + m.specular);
    let centre = SIZE / 2;
    assert_eq!(
        shade(
            plane_point(&s, centre, centre, FACING_DEPTH),
            DVec3::Z,
            m,
            &light,
            &s.shading
        ),
        on_axis
    );
    let c = pixel(&image, centre, centre);
    for (channel, e) in on_axis.to_array().into_iter().enumerate() {
        assert!(
            relative_error(c[channel], e) <= REL_TOL,
            "{name}: centre {c:?}, expected {on_axis}"
        );
    }
    assert_pixels(name, &image, REL_TOL, |x, y| {
        Some(shade(
            plane_point(&s, x, y, FACING_DEPTH),
            DVec3::Z,
            m,
            &light,
            &s.shading,
        ))
    });
    against_reference(name, &s, &image, OutputFormat::Rgba32f, MAX_LSB, REL_TOL);
}

// ---------------------------------------------------------------------------------------------
// 10-11: values above 1 in 8-bit and float output
// ---------------------------------------------------------------------------------------------

/// Colours far above 1: an 8-bit image clamps them to 255 (and keeps values below 1 as computed);
/// rgba32f and the EXR file keep them as computed.
#[test]
fn colours_far_above_one_clamp_in_8bit_and_stay_in_exr() {
    let dir = temp_dir();
    let mesh = write_obj(&dir, "flat.obj", &quad_obj(2.0, [[0.0, 0.0, 1.0]; 4]));
    // Red reaches 40, green crosses 1 inside the picture (1.12 at the centre, 0.88 in the corners),
    // blue stays below 1.
    let toml = facing(SIZE, SIZE, "local_viewer = false")
        + "[materials.m]\nambient = [0.1, 0.1, 0.1]\ndiffuse = [0.5, 0.5, 0.5]\n\
           specular = [0.5, 0.5, 0.5]\nshininess = 1\n"
        + &object(&mesh)
        + "[[lights]]\ntype = \"point\"\nposition = [0, 0, 2]\ncolor = [40, 1.1, 0.5]\n";
    let name = "hdr";
    let s = scene(name, &toml);
    let hdr = render_validated(&s, OutputFormat::Rgba32f);
    let ldr = render_validated(&s, OutputFormat::Rgba8);
    // Per fragment the format changes nothing on the GPU: clamping is the output's job.
    assert!(hdr.rgba == ldr.rgba, "rgba8 and rgba32f renders differ");
    let float = against_reference(name, &s, &hdr, OutputFormat::Rgba32f, MAX_LSB, REL_TOL);
    against_reference(name, &s, &ldr, OutputFormat::Rgba8, MAX_LSB, REL_TOL);
    let brightest = hdr.rgba.iter().cloned().fold(0.0f32, f32::max);
    assert!(brightest > 30.0, "brightest {brightest}");
    let greens: Vec<f64> = float.reference.pixels.iter().map(|p| p.color.y).collect();
    let above = greens.iter().filter(|&&g| g > 1.02).count();
    let below = greens.iter().filter(|&&g| g < 0.98).count();
    assert!(
        above > 50 && below > 50,
        "green above 1: {above}, below: {below}"
    );

    // The 8-bit values: 255 wherever the contract's value is at least 1, else the nearest step.
    let (w, h) = (s.image.width, s.image.height);
    let bytes: Vec<u8> = ldr
        .rgba
        .chunks_exact(4)
        .flat_map(|p| quantize_pixel([p[0], p[1], p[2], p[3]], OutputFormat::Rgba8))
        .collect();
    for (i, p) in float.reference.pixels.iter().enumerate() {
        for (c, e) in p.color.to_array().into_iter().enumerate() {
            let byte = bytes[i * 4 + c];
            if e >= 1.0 {
                assert_eq!(byte, 255, "pixel {i} channel {c}: {e} must clamp to 255");
            } else {
                let step = (e * 255.0).round();
                assert!(
                    (f64::from(byte) - step).abs() <= f64::from(MAX_LSB),
                    "pixel {i} channel {c}: {byte} for {e}"
                );
            }
        }
    }
    assert!(bytes.chunks_exact(4).all(|p| p[0] == 255), "red saturates");

    // Through the files: the PNG holds the clamped bytes, the EXR the float values bit for bit.
    let png = dir.path().join("hdr.png");
    write_image(&png, &ldr.rgba, w, h, OutputFormat::Rgba8).expect("write PNG");
    let read = image::open(&png).expect("read PNG").to_rgba8();
    assert_eq!(read.dimensions(), (w, h));
    assert!(
        read.into_raw() == bytes,
        "the PNG holds the quantised bytes"
    );
    let exr = dir.path().join("hdr.exr");
    write_image(&exr, &hdr.rgba, w, h, OutputFormat::Rgba32f).expect("write EXR");
    let read = image::open(&exr).expect("read EXR").into_rgba32f();
    assert_eq!(read.dimensions(), (w, h));
    let values = read.into_raw();
    let same_bits = values
        .iter()
        .zip(&hdr.rgba)
        .all(|(a, b)| a.to_bits() == b.to_bits());
    assert!(same_bits, "the EXR holds the rendered values exactly");
    assert!(values.iter().cloned().fold(0.0f32, f32::max) > 30.0);
}

/// Per-vertex shading clamps the vertex colours to [0, 1] before interpolation for 8-bit output (as
/// OpenGL clamps the vertex colour), and does not clamp for rgba32f.
///
/// A bright point light just above corner (1, 1) of the square makes that corner's colour about 4
/// while the opposite corner (-1, -1) stays near 0.4. The centre pixel lies on the diagonal between
/// them (barycentrics 1/2, 0, 1/2): clamped first it is (1 + 0.4)/2, unclamped (4 + 0.4)/2.
#[test]
fn per_vertex_colours_clamp_at_the_vertices_for_8bit_only() {
    let dir = temp_dir();
    let mesh = write_obj(&dir, "small.obj", &quad_obj(1.0, [[0.0, 0.0, 1.0]; 4]));
    let toml = facing(SIZE, SIZE, "rate = \"vertex\"\nlocal_viewer = false")
        + "[materials.m]\nambient = [0.2, 0.2, 0.2]\ndiffuse = [0.8, 0.8, 0.8]\n"
        + &object(&mesh)
        + "[[lights]]\ntype = \"point\"\nposition = [1, 1, 0.25]\ncolor = [5, 1, 0.2]\n";
    let name = "vertex_clamp";
    let s = scene(name, &toml);
    let m = material_named(&s, "m");
    let lights = eye_lights(&s);
    let at = |x: f64, y: f64| {
        shade(
            DVec3::new(x, y, -FACING_DEPTH),
            DVec3::Z,
            m,
            &lights,
            &s.shading,
        )
    };
    let (c0, c2) = (at(-1.0, -1.0), at(1.0, 1.0));
    assert!(c2.x > 3.5 && c0.x < 0.5, "corners {c0} and {c2}");
    let clamp = |c: DVec3| c.clamp(DVec3::ZERO, DVec3::ONE);
    let centre = SIZE / 2;
    for (format, expected) in [
        (OutputFormat::Rgba8, (clamp(c0) + clamp(c2)) / 2.0),
        (OutputFormat::Rgba32f, (c0 + c2) / 2.0),
    ] {
        let image = render_validated(&s, format);
        let label = format!("{name}_{format:?}");
        against_reference(&label, &s, &image, format, MAX_LSB, REL_TOL);
        assert_pixels(&label, &image, REL_TOL, |x, y| {
            ((x, y) == (centre, centre)).then_some(expected)
        });
        let brightest = image.rgba.iter().cloned().fold(0.0f32, f32::max);
        if format == OutputFormat::Rgba8 {
            // Interpolating values in [0, 1] stays in [0, 1] up to rounding (a few ULP).
            assert!(brightest <= 1.0 + 1e-6, "{label}: brightest {brightest}");
        } else {
            assert!(brightest > 3.0, "{label}: brightest {brightest}");
        }
    }
    // Clamping at the vertices is not clamping the interpolated pixel: the two 8-bit pictures differ
    // by many steps over much of the square.
    let ldr = render_validated(&s, OutputFormat::Rgba8);
    let hdr = render_validated(&s, OutputFormat::Rgba32f);
    let q = |img: &RenderedImage, i: usize| {
        quantize_pixel(
            [img.rgba[i], img.rgba[i + 1], img.rgba[i + 2], 1.0],
            OutputFormat::Rgba8,
        )
    };
    let differing = (0..ldr.rgba.len())
        .step_by(4)
        .filter(|&i| q(&ldr, i)[0].abs_diff(q(&hdr, i)[0]) > 20)
        .count();
    assert!(
        differing > 100,
        "{differing} pixels differ by more than 20 LSB"
    );
}

// ---------------------------------------------------------------------------------------------
// 12-16: f32 precision
// ---------------------------------------------------------------------------------------------

/// pow's precision: n.h = 0.99 with shininess 128 gives 0.99^128 = 0.2762517 within the error
/// Vulkan allows.
///
/// n = (0, 0, 1), infinite viewer, one directional light with L = (sin a, 0, cos a), a = 2 acos
/// 0.99, so h = (sin a/2, 0, cos a/2) and n.h = 0.99; the material is pure specular (k_s = 1,
/// everything else 0) and c = 1, so the pixel is pow(n.h, 128) itself (the other operations on it
/// are exact: 0 * n.L + 1 * x, times 1). The expected value is x^128 for the x that the f32-rounded
/// inputs give, evaluated in f64 (it differs from 0.99 by about 1e-8).
///
/// Bound: the GPU's f32 n.h is within 10 ULP of x: L + e (0.5 ULP), dot(h, h) (1.5 ULP, halved
/// by the square root), inversesqrt (2), the product (0.5), the normal renormalised in both stages
/// (2 x 2.5) and the final dot (0.5) make 9.25 ULP. pow(x, 128) = exp2(128 log2 x) then has
/// relative error at most 128 x 10 ULP (input) + (128 x 2^-21 + 0.5 ULP x 1.86) ln 2 (log2's
/// absolute error and the product's rounding, shifting exp2's argument) + (3 + 2 x 1.86) ULP
/// (exp2) = 1.53e-4 + 4.24e-5 + 8.0e-7 = 1.96e-4. The input term dominates: shininess multiplies
/// every relative error of n.h.
#[test]
fn pow_of_0_99_to_the_128_is_within_the_vulkan_bound() {
    let dir = temp_dir();
    let mesh = write_obj(&dir, "flat.obj", &quad_obj(2.0, [[0.0, 0.0, 1.0]; 4]));
    let a = 2.0 * 0.99f64.acos();
    let toml = facing(SIZE, SIZE, "local_viewer = false\nambient = [0, 0, 0]")
        + "[materials.m]\nambient = [0, 0, 0]\ndiffuse = [0, 0, 0]\nspecular = [1, 1, 1]\n\
           shininess = 128\n"
        + &object(&mesh)
        + &format!(
            "[[lights]]\ntype = \"directional\"\ndirection = [{}, 0, {}]\n",
            -a.sin(),
            -a.cos()
        );
    let name = "pow_0_99_128";
    let (s, image) = render(name, &toml);
    // x from the inputs as uploaded (f32), in f64.
    let l = -eye_lights(&s)[0].direction.as_vec3().as_dvec3();
    let x = (l + DVec3::Z).normalize().z;
    assert!((x - 0.99).abs() < 1e-7, "n.h from the f32 inputs: {x}");
    let expected = x.powf(128.0);
    let ideal = 0.99f64.powf(128.0);
    assert!((ideal - 0.276_251_7).abs() < 1e-7, "0.99^128 = {ideal}");
    let bound = pow_relative_bound(x, 128.0, 10.0 * ULP);
    assert!((bound - 1.96e-4).abs() < 0.01e-4, "bound {bound:e}");
    let (worst, _) = assert_pixels(name, &image, bound, |_, _| Some(DVec3::splat(expected)));
    let centre = pixel(&image, SIZE / 2, SIZE / 2)[0];
    println!(
        "{name}: x = {x:.10}, x^128 = {expected:.9}, 0.99^128 = {ideal:.9}, GPU {centre:.9}: \
         relative error {worst:.3e} (bound {bound:.3e})"
    );
}

/// Which quad the depth test keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Winner {
    Nearer,
    Farther,
    /// Equal depths: the strict compare (GREATER, LESS) keeps the first quad drawn.
    FirstDrawn,
}

/// The f32 depth written for object `i`, a camera-facing square whose vertices have z = 0, under
/// each plausible evaluation order on the device: clip.z = P22 z + P32 rounded twice or fused
/// (fma), and the division by w as a division or as a multiplication by 1/w. The viewport maps
/// depth 0..1 to itself (exact), and a constant depth interpolates to itself.
fn f32_depths(scene: &Scene, i: usize) -> [f32; 4] {
    let p = scene.camera.projection(scene.aspect()).as_mat4();
    let z = scene.model_view(i).as_mat4().w_axis.z;
    let (zz, tz) = (p.z_axis.z, p.w_axis.z);
    let w = p.z_axis.w * z;
    let separate = zz * z + tz;
    let fused = zz.mul_add(z, tz);
    [
        separate / w,
        separate * (1.0 / w),
        fused / w,
        fused * (1.0 / w),
    ]
}

fn winner(reversed: bool, nearer: f32, farther: f32) -> Winner {
    // Reversed-Z keeps the greater depth, standard the less.
    let (nearer, farther) = if reversed {
        (nearer, farther)
    } else {
        (-nearer, -farther)
    };
    if nearer > farther {
        Winner::Nearer
    } else if nearer == farther {
        Winner::FirstDrawn
    } else {
        Winner::Farther
    }
}

/// Renders two camera-facing squares at eye distances `d[0] < d[1]` (red the nearer, blue the
/// farther) in both draw orders and asserts that every pixel shows the winner the f32 depths predict.
/// Returns the prediction.
fn depth_case(
    dir: &tempfile::TempDir,
    near: f64,
    d: [f64; 2],
    standard_far: Option<f64>,
) -> Winner {
    let mesh = write_obj(dir, "unit.obj", &quad_obj(1.0, [[0.0, 0.0, 1.0]; 4]));
    let reversed = standard_far.is_none();
    let mut predictions = Vec::new();
    for nearer_first in [true, false] {
        let order = if nearer_first { [0, 1] } else { [1, 0] };
        let camera = match standard_far {
            None => format!("near = {near}\ndepth = \"reversed\"\n"),
            Some(far) => format!("near = {near}\nfar = {far}\ndepth = \"standard\"\n"),
        };
        let mut toml = format!(
            "[image]\nwidth = 16\nheight = 16\nformat = \"rgba32f\"\n\
             [camera]\neye = [0, 0, 0]\ntarget = [0, 0, -1]\n{camera}\
             [materials.nearer]\nambient = [0, 0, 0]\ndiffuse = [0, 0, 0]\nemission = [1, 0, 0]\n\
             [materials.farther]\nambient = [0, 0, 0]\ndiffuse = [0, 0, 0]\nemission = [0, 0, 1]\n"
        );
        for k in order {
            // Scale d: half-size d at distance d covers the 45 degree view (0.41 d).
            let material = ["nearer", "farther"][k];
            toml += &format!(
                "[[objects]]\nmesh = \"{mesh}\"\nmaterial = \"{material}\"\n\
                 translate = [0, 0, {}]\nscale = {}\n",
                -d[k], d[k]
            );
        }
        let name = format!(
            "depth_{}_{}_{}_{}",
            if reversed { "reversed" } else { "standard" },
            d[0],
            d[1],
            if nearer_first {
                "nearer_first"
            } else {
                "farther_first"
            }
        );
        let s = scene(&name, &toml);
        // Object index of the nearer and farther square in this order.
        let (i_near, i_far) = if nearer_first { (0, 1) } else { (1, 0) };
        let (dn, df) = (f32_depths(&s, i_near), f32_depths(&s, i_far));
        let outcomes: Vec<Winner> = (0..4).map(|v| winner(reversed, dn[v], df[v])).collect();
        assert!(
            outcomes.iter().all(|&o| o == outcomes[0]),
            "{name}: the prediction depends on the evaluation order: {outcomes:?} ({dn:?}, {df:?})"
        );
        let predicted = outcomes[0];
        predictions.push(predicted);
        let shown_nearer = match predicted {
            Winner::Nearer => true,
            Winner::Farther => false,
            Winner::FirstDrawn => nearer_first,
        };
        let colour = if shown_nearer { DVec3::X } else { DVec3::Z };
        let image = render_validated(&s, OutputFormat::Rgba32f);
        // Emission only: the colour is exactly 0 or 1 per channel.
        assert_pixels(&name, &image, 0.0, |_, _| Some(colour));
        println!("{name}: depths nearer {dn:?} farther {df:?}: {predicted:?}");
    }
    assert_eq!(predictions[0], predictions[1]);
    predictions[0]
}

/// Depth precision with near = 0.01: two squares 0.01 apart at distance 1000.
///
/// Reversed-Z (D32_SFLOAT, infinite far: depth = near / d) gives 1.0e-5 and 0.99999e-5, about 110
/// f32 steps apart: the nearer square wins whatever the draw order. Standard-Z with far = 2000
/// gives (far/(far - near))(1 - near/d), 0.999995 for both, differing by 1e-10 where f32 steps are
/// 6e-8: the f32 depths are equal (under every evaluation order, computed here from the projection),
/// so the strict LESS keeps whichever square is drawn first, and the farther one shows when drawn
/// first. Controls that both modes resolve: 10 and 10.01 with near 0.01, and 100 and 100.01 with
/// near 1. (100 and 100.01 with near 0.01 are 1e-8 apart in standard depth, less than one f32
/// step: whether they resolve depends on how the device rounds, so that pair is no control.)
#[test]
fn reversed_z_resolves_what_standard_z_cannot() {
    let dir = temp_dir();
    let far = [1000.0, 1000.01];
    assert_eq!(depth_case(&dir, 0.01, far, None), Winner::Nearer);
    assert_eq!(
        depth_case(&dir, 0.01, far, Some(2000.0)),
        Winner::FirstDrawn,
        "standard-Z cannot tell 1000 from 1000.01 with near = 0.01"
    );
    for (near, d) in [(0.01, [10.0, 10.01]), (1.0, [100.0, 100.01])] {
        assert_eq!(depth_case(&dir, near, d, None), Winner::Nearer);
        assert_eq!(depth_case(&dir, near, d, Some(2000.0)), Winner::Nearer);
    }
}

/// The scene of [`far_from_the_origin_shades_like_at_the_origin`], moved by `o`.
fn offset_scene(o: DVec3) -> String {
    let at = |v: DVec3| {
        let p = o + v;
        format!("[{}, {}, {}]", p.x, p.y, p.z)
    };
    format!(
        "[image]\nwidth = 96\nheight = 96\nformat = \"rgba32f\"\n\
         [camera]\neye = {}\ntarget = {}\n\
         [materials.shiny]\nambient = [0.2, 0.1, 0.1]\ndiffuse = [0.7, 0.3, 0.2]\n\
         specular = [0.9, 0.9, 0.9]\nshininess = 32\n\
         [[objects]]\nmesh = \"sphere\"\nmaterial = \"shiny\"\ntranslate = {}\nscale = 0.8\n\
         [[objects]]\nmesh = \"cube\"\ntranslate = {}\nrotate = [20, 30, 0]\nscale = 0.5\n\
         [[lights]]\ntype = \"point\"\nposition = {}\ncolor = [1.5, 1.5, 1.5]\nattenuation = [1, 0.1, 0]\n\
         [[lights]]\ntype = \"spot\"\nposition = {}\ndirection = [0.3, -1, -0.2]\ncutoff = 30\n\
         exponent = 8\n\
         [[lights]]\ntype = \"directional\"\ndirection = [-1, -0.5, -1]\ncolor = [0.3, 0.3, 0.3]\n",
        at(DVec3::new(1.5, 1.0, 3.5)),
        at(DVec3::ZERO),
        at(DVec3::new(-0.3, 0.0, 0.0)),
        at(DVec3::new(0.9, -0.4, -0.8)),
        at(DVec3::new(2.0, 2.0, 2.0)),
        at(DVec3::new(-1.0, 3.0, 1.0)),
    )
}

/// A scene 1e6 units from the origin shades like the same scene at the origin: lighting is
/// camera-relative, so the f32 inputs of both renders are the same up to f64 rounding (1e6 x 2^-53
/// = 1e-10). (In f32 world coordinates, 1e6 would round positions to steps of 1/16.)
#[test]
fn far_from_the_origin_shades_like_at_the_origin() {
    assert_eq!(f32::from_bits((1.0e6f32).to_bits() + 1) - 1.0e6, 0.0625);
    let (origin, near) = render("offset_origin", &offset_scene(DVec3::ZERO));
    let offset = DVec3::new(1.0e6, -1.0e6, 1.0e6);
    let (moved, far) = render("offset_1e6", &offset_scene(offset));
    // Shininess 32 and three lights: judged in LSB against the reference.
    let a = against_reference(
        "offset_origin",
        &origin,
        &near,
        OutputFormat::Rgba32f,
        MAX_LSB,
        f64::INFINITY,
    );
    let b = against_reference(
        "offset_1e6",
        &moved,
        &far,
        OutputFormat::Rgba32f,
        MAX_LSB,
        f64::INFINITY,
    );
    assert!(
        a.stats.compared > 3000,
        "{} pixels compared",
        a.stats.compared
    );
    let (mut worst_lsb, mut worst_relative, mut identical, mut compared) = (0u8, 0.0f64, 0, 0);
    for i in 0..a.mask.len() {
        let (p, q) = (&near.rgba[i * 4..i * 4 + 4], &far.rgba[i * 4..i * 4 + 4]);
        if p.iter().zip(q).all(|(x, y)| x.to_bits() == y.to_bits()) {
            identical += 1;
        }
        if a.mask[i] || b.mask[i] {
            continue;
        }
        compared += 1;
        let qp = quantize_pixel([p[0], p[1], p[2], p[3]], OutputFormat::Rgba8);
        let qq = quantize_pixel([q[0], q[1], q[2], q[3]], OutputFormat::Rgba8);
        for c in 0..4 {
            worst_lsb = worst_lsb.max(qp[c].abs_diff(qq[c]));
            worst_relative = worst_relative.max(relative_error(q[c], f64::from(p[c])));
        }
    }
    println!(
        "1e6 vs origin: {compared} pixels compared, max {worst_lsb} LSB, max relative {worst_relative:.3e}; \
         {identical} of {} pixels bit-identical",
        a.mask.len()
    );
    assert!(worst_lsb <= MAX_LSB, "1e6 from the origin: {worst_lsb} LSB");
}

/// A non-uniform scale needs the inverse transpose for normals. A sphere squashed to [1, 0.25, 1]
/// (and tilted) matches the f64 reference within 1 LSB; the naive normal M n would differ by many
/// LSB over much of it.
#[test]
fn non_uniform_scale_transforms_normals_by_the_inverse_transpose() {
    let name = "non_uniform_scale";
    let toml = "[image]\nwidth = 128\nheight = 128\nformat = \"rgba32f\"\n\
                [camera]\neye = [0, 0.8, 3]\n\
                [materials.m]\ndiffuse = [0.7, 0.5, 0.3]\nspecular = [0.5, 0.5, 0.5]\nshininess = 16\n\
                [[objects]]\nmesh = \"sphere\"\nmaterial = \"m\"\nscale = [1, 0.25, 1]\nrotate = [0, 0, 30]\n\
                [[lights]]\ntype = \"directional\"\ndirection = [-1, -1, -2]\n\
                [[lights]]\ntype = \"point\"\nposition = [1, 1.5, 2]\ncolor = [0.6, 0.6, 0.6]\n";
    let (s, image) = render(name, toml);
    let checked = against_reference(
        name,
        &s,
        &image,
        OutputFormat::Rgba32f,
        MAX_LSB,
        f64::INFINITY,
    );
    // The naive normal from the reference's: n_object ~ N^-1 n = M^T n (N = M^-T), so M n_object ~
    // M M^T n.
    let mv = DMat3::from_mat4(s.model_view(0));
    let m = material_named(&s, "m");
    let lights = eye_lights(&s);
    let q = |c: DVec3| {
        quantize_pixel(
            [c.x as f32, c.y as f32, c.z as f32, 1.0],
            OutputFormat::Rgba8,
        )
    };
    // Independently of `normal_matrix` (which the renderer and the reference share): the ellipsoid
    // is F(p) = |MV^-1 p|^2 - 1 = 0, whose gradient at p is 2 MV^-T q with q = MV^-1 p, the object
    // point; the mesh's interpolated normal must follow it up to the tessellation error.
    let mv4 = s.model_view(0);
    let (to_object, gradient) = (mv4.inverse(), mv.inverse().transpose());
    let (mut surface, mut far_off, mut worst) = (0, 0, 0u8);
    let (mut worst_angle, mut naive_angle) = (0.0f64, 0.0f64);
    for (p, &edge) in checked.reference.pixels.iter().zip(&checked.mask) {
        let Some(hit) = &p.surface else { continue };
        if edge {
            continue;
        }
        surface += 1;
        let exact = (gradient * to_object.transform_point3(hit.position)).normalize();
        worst_angle = worst_angle.max(exact.dot(hit.normal).min(1.0).acos().to_degrees());
        let naive = (mv * mv.transpose() * hit.normal).normalize();
        let c = shade(hit.position, naive, m, &lights, &s.shading);
        let d = q(c)
            .iter()
            .zip(q(p.color))
            .map(|(a, b)| a.abs_diff(b))
            .max()
            .unwrap();
        worst = worst.max(d);
        naive_angle = naive_angle.max(exact.dot(naive).min(1.0).acos().to_degrees());
        if d > 8 {
            far_off += 1;
        }
    }
    println!(
        "{name}: normals within {worst_angle:.3} degrees of the ellipsoid's (naive: up to \
         {naive_angle:.1}); naive normals: {far_off} of {surface} pixels more than 8 LSB off, max \
         {worst} LSB"
    );
    // 64 x 32 segments: an interpolated normal is within about (5.6 degrees)^2 / 8 of the true one
    // on the unit sphere, a few times more after the 4:1 squash; 1 degree is far below the naive
    // normal's error.
    assert!(
        worst_angle < 1.0,
        "normals {worst_angle} degrees off the ellipsoid's"
    );
    assert!(
        naive_angle > 20.0,
        "naive normals only {naive_angle} degrees off"
    );
    assert!(surface > 2000, "{surface} surface pixels compared");
    assert!(
        far_off * 4 > surface && worst > 50,
        "the naive normal would differ: {far_off} of {surface} pixels over 8 LSB, max {worst}"
    );
}

/// Pixels whose 8-bit value (some channel) lies more than `slack` steps outside the range of the
/// reference's values in their 3x3 neighbourhood, masked pixels included: a value that no surface
/// nearby has, i.e. a speckle. At a legitimate edge the neighbourhood holds both sides' values.
fn speckles(image: &RenderedImage, reference: &ReferenceImage, slack: u8) -> Vec<(u32, u32)> {
    let (w, h) = (reference.width, reference.height);
    let q = |c: DVec3| {
        quantize_pixel(
            [c.x as f32, c.y as f32, c.z as f32, 1.0],
            OutputFormat::Rgba8,
        )
    };
    let expected: Vec<[u8; 4]> = reference.pixels.iter().map(|p| q(p.color)).collect();
    let mut found = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let a = quantize_pixel(pixel(image, x, y), OutputFormat::Rgba8);
            let near = |c: usize| {
                let mut range = (u8::MAX, u8::MIN);
                for ny in y.saturating_sub(1)..(y + 2).min(h) {
                    for nx in x.saturating_sub(1)..(x + 2).min(w) {
                        let e = expected[(ny * w + nx) as usize][c];
                        range = (range.0.min(e), range.1.max(e));
                    }
                }
                range
            };
            let outside = (0..3).any(|c| {
                let (lo, hi) = near(c);
                a[c] < lo.saturating_sub(slack) || a[c] > hi.saturating_add(slack)
            });
            if outside {
                found.push((x, y));
            }
        }
    }
    found
}

/// Grazing view angles and shininess 10,000: no NaN, no speckles. A sphere whose silhouette is seen
/// at grazing angles (n.e -> 0) with a needle-sharp highlight, and a floor seen almost edge-on with a
/// highlight streak near the horizon; both with a grazing light too (n.L -> 0 at the terminator).
///
/// Tolerance: with s = 10,000 the specular term's relative error is s times that of n.h
/// (`pow_relative_bound`): about 10 ULP of n.h (see the pow case) and the 2^-21 of log2 give
/// 10,000 x (10 x 2^-23 + 2^-21 ln 2) = 1.5e-2 relative, 3.9 LSB at full intensity, plus the
/// 1 LSB of rounding: 5 LSB. Elsewhere (diffuse, ambient) the 1 LSB bound of the other cases holds.
#[test]
fn grazing_angles_and_shininess_10000_give_no_speckles() {
    let s_max = 10_000.0;
    let specular_lsb = 255.0 * pow_relative_bound(1.0 - 1e-4, s_max, 10.0 * ULP);
    let tolerance = 1 + specular_lsb.ceil() as u8;
    assert_eq!(tolerance, 5, "{specular_lsb} LSB");
    let material = "[materials.m]\nambient = [0.2, 0.2, 0.2]\ndiffuse = [0.5, 0.4, 0.3]\n\
                    specular = [1, 1, 1]\nshininess = 10000\n";
    let scenes = [
        (
            "grazing_sphere",
            "[image]\nwidth = 128\nheight = 128\nformat = \"rgba32f\"\n[camera]\neye = [0, 0, 3]\n"
                .to_string()
                + material
                + "[[objects]]\nmesh = \"sphere\"\nmaterial = \"m\"\n\
                   [[lights]]\ntype = \"directional\"\ndirection = [-0.3, -0.2, -1]\n\
                   [[lights]]\ntype = \"directional\"\ndirection = [1, 0, 0.05]\ncolor = [0.5, 0.5, 0.5]\n",
        ),
        (
            "grazing_floor",
            // Eye 0.05 above the floor, looking along it: 13 units out the view meets the floor at
            // 0.2 degrees. The light comes from far ahead, 0.14 degrees above the floor, so L is
            // nearly -e and h = normalize(L + e) normalises a short vector whose direction the
            // horizontal offset of the pixel dominates: the mirror highlight is a streak along the
            // centre column (odd width: x = 0 exactly there) near the horizon.
            "[image]\nwidth = 127\nheight = 64\nformat = \"rgba32f\"\n\
             [camera]\neye = [0, 0.05, 10]\ntarget = [0, 0, -40]\nfov_y = 20\n"
                .to_string()
                + material
                + "[[objects]]\nmesh = \"plane\"\nmaterial = \"m\"\nscale = 60\n\
                   [[lights]]\ntype = \"directional\"\ndirection = [0, -0.05, 20]\n\
                   [[lights]]\ntype = \"point\"\nposition = [3, 0.01, -5]\ncolor = [0.5, 0.5, 0.5]\n",
        ),
    ];
    for (name, toml) in scenes {
        let (s, image) = render(name, &toml);
        assert_all_finite(name, &image);
        let checked = against_reference(
            name,
            &s,
            &image,
            OutputFormat::Rgba32f,
            tolerance,
            f64::INFINITY,
        );
        // The highlight is really there, and really narrow.
        let lit = checked
            .reference
            .pixels
            .iter()
            .filter(|p| p.color.x > 1.0)
            .count();
        assert!(
            (1..40).contains(&lit),
            "{name}: {lit} pixels in the highlight"
        );
        let found = speckles(&image, &checked.reference, tolerance);
        assert!(found.is_empty(), "{name}: speckles at {found:?}");
        println!("{name}: {lit} highlight pixels, no speckles");
    }
}

// ---------------------------------------------------------------------------------------------
// 17-18: geometry
// ---------------------------------------------------------------------------------------------

/// Degenerate triangles in an OBJ (repeated vertices, all three the same, collinear, a point;
/// some sharing positions with the real faces, some free, some in front of them) cover no pixel and
/// give no NaN: the render equals that of the file without them, bit for bit, per fragment and per
/// vertex. The file has no `vn`, so normals are generated: a vertex of degenerate triangles only
/// gets a zero normal, which the vertex stage shades as emission + ambient.
#[test]
fn degenerate_triangles_give_no_nan() {
    let dir = temp_dir();
    let square = "v -2 -2 0\nv 2 -2 0\nv 2 2 0\nv -2 2 0\n";
    let clean = write_obj(&dir, "clean.obj", &format!("{square}f 1 2 3\nf 1 3 4\n"));
    let degenerate = format!(
        "{square}\
         v -1 -1 0.5\nv 0 0 0.5\nv 1 1 0.5\n\
         v 0.5 -0.5 0.25\n\
         v -2 -2 0\nv 0 0 0\nv 2 2 0\n\
         v 1e-30 0 0\nv 0 1e-30 0\n\
         f 1 2 3\nf 1 3 4\n\
         f 1 1 2\nf 3 3 3\nf 2 4 2\n\
         f 5 6 7\nf 7 6 5\n\
         f 8 8 8\n\
         f 9 10 11\n\
         f 10 12 13\n"
    );
    let broken = write_obj(&dir, "degenerate.obj", &degenerate);
    let lights = "[[lights]]\ntype = \"point\"\nposition = [0.5, 0.5, 1]\n\
                  [[lights]]\ntype = \"directional\"\ndirection = [-1, 0, -1]\ncolor = [0.5, 0.5, 0.5]\n";
    for rate in ["fragment", "vertex"] {
        let shading = format!("rate = \"{rate}\"");
        let render_mesh = |label: &str, mesh: &str| {
            let toml = facing(SIZE, SIZE, &shading) + &material(8.0) + &object(mesh) + lights;
            render(&format!("degenerate_{rate}_{label}"), &toml)
        };
        let (s, reference) = render_mesh("clean", &clean);
        let (_, image) = render_mesh("degenerate", &broken);
        assert_all_finite("degenerate", &image);
        assert!(
            image.rgba == reference.rgba,
            "{rate}: degenerate triangles changed the picture"
        );
        let checked = against_reference(
            &format!("degenerate_{rate}"),
            &s,
            &reference,
            OutputFormat::Rgba32f,
            MAX_LSB,
            f64::INFINITY,
        );
        assert_covers_image("degenerate", &checked.reference);
    }
}

/// A point light inside a closed mesh (the built-in cube, edge 4) lights its inside faces and not
/// its outside ones.
///
/// The contract: `cull = "auto"` culls back faces of closed meshes, so from inside the cube (where
/// every face is a back face) nothing is drawn and the background shows. With `cull = "none"` the
/// inside faces are drawn and lit two-sided, their normals flipped toward the viewer, i.e. inward,
/// toward the light: n.L > 0 everywhere (a light strictly inside a convex box). From outside, the
/// visible faces are front faces with outward normals: n.L < 0, so only emission + k_a c_a, with
/// either cull mode (the lit inside faces are behind them in depth).
#[test]
fn light_inside_a_closed_mesh_lights_the_inside_only() {
    let scene_with = |eye: &str, cull: &str| {
        format!(
            "[image]\nwidth = 64\nheight = 64\nformat = \"rgba32f\"\nbackground = [0.1, 0.2, 0.3]\n\
             [camera]\neye = {eye}\ntarget = [-0.5, -0.4, -2]\n\
             [materials.m]\nambient = [0.3, 0.3, 0.3]\ndiffuse = [0.8, 0.6, 0.4]\n\
             specular = [0.3, 0.3, 0.3]\nshininess = 4\nemission = [0.02, 0.01, 0]\n\
             [[objects]]\nmesh = \"cube\"\nmaterial = \"m\"\nscale = 2\ncull = \"{cull}\"\n\
             [[lights]]\ntype = \"point\"\nposition = [0.5, 0.3, -0.5]\nattenuation = [1, 0.2, 0]\n"
        )
    };
    let inside = "[0.2, 0.1, 1.5]";
    let outside = "[4, 3.5, 5]";
    // As the clear colour holds it (f32).
    let background = DVec3::new(0.1, 0.2, 0.3).as_vec3().as_dvec3();

    // Inside, auto: closed, so back faces are culled and every face is a back face from here.
    let (s, image) = render("inside_auto", &scene_with(inside, "auto"));
    assert!(s.meshes[0].closed);
    assert_pixels("inside_auto", &image, 0.0, |_, _| Some(background));

    // Inside, none: the inside is lit.
    let name = "inside_none";
    let (s, image) = render(name, &scene_with(inside, "none"));
    let checked = against_reference(
        name,
        &s,
        &image,
        OutputFormat::Rgba32f,
        MAX_LSB,
        f64::INFINITY,
    );
    assert_covers_image(name, &checked.reference);
    let m = material_named(&s, "m");
    let unlit = base(&s, m);
    let mut walls = std::collections::BTreeSet::new();
    for (i, p) in checked.reference.pixels.iter().enumerate() {
        let hit = p.surface.as_ref().unwrap();
        assert!(!hit.front, "seen from inside, every face is a back face");
        walls.insert(hit.triangle / 2);
        if !checked.mask[i] {
            let c = &image.rgba[i * 4..i * 4 + 3];
            assert!(
                f64::from(c[0]) > unlit.x + 0.1,
                "{name}: pixel {i} is not lit: {c:?}"
            );
        }
    }
    assert!(walls.len() >= 3, "{name}: {} walls in view", walls.len());

    // Outside, either cull mode: only emission + ambient on the cube.
    for cull in ["auto", "none"] {
        let name = format!("outside_{cull}");
        let (s, image) = render(&name, &scene_with(outside, cull));
        let checked = against_reference(&name, &s, &image, OutputFormat::Rgba32f, MAX_LSB, REL_TOL);
        let w = s.image.width;
        let (_, on_cube) = assert_pixels(&name, &image, REL_TOL, |x, y| {
            let i = (y * w + x) as usize;
            let p = &checked.reference.pixels[i];
            (!checked.mask[i]).then(|| {
                if p.surface.is_some() {
                    unlit
                } else {
                    background
                }
            })
        });
        let cube_pixels = checked
            .reference
            .pixels
            .iter()
            .filter(|p| p.surface.is_some())
            .count();
        assert!(cube_pixels > 500, "{name}: {cube_pixels} cube pixels");
        // Edge pixels included (one sample per pixel, so no mix): every pixel is the background or
        // the unlit cube, never a lit inside face.
        let neither = image
            .rgba
            .chunks_exact(4)
            .filter(|p| {
                let is =
                    |c: DVec3| (0..3).all(|k| relative_error(p[k], c.to_array()[k]) <= REL_TOL);
                !is(unlit) && !is(background)
            })
            .count();
        assert_eq!(
            neither, 0,
            "{name}: {neither} pixels are neither background nor unlit"
        );
        println!("{name}: {on_cube} pixels checked");
    }
}
