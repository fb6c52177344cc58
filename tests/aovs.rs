//! The extra outputs (AOVs, `docs/outputs.md`) against the f64 ray cast (`reference::raycast`) at
//! pixel centres, under the validation layer:
//! - depth and position within a relative bound, normals within an angle, UV within a bound;
//! - object, material and instance IDs exactly the reference's away from edges, and at edges one
//!   of the objects that meet there (the reference's 3x3 neighbourhood), never a third value;
//! - with MSAA 4x too, where every output of a pixel is the surface's through its sample 0 (the
//!   ray cast there): a depth is the depth of the surface whose ID the pixel has, never an
//!   average of two;
//! - `coverage` under MSAA against the ray cast through every sample: k / N, 1 where every
//!   sample meets the pixel's object, 0 on background, and at edges the reference's count, a
//!   sample allowed to differ only within [`EDGE_DISTANCE`] of where the reference's object
//!   changes;
//! - the colour of a frame with AOVs is the colour of the same frame without them, bit for bit.

mod common;

use common::{scene, with_validated_context};
use glam::{DMat3, DVec3};
use illum::output::aov::{AovChannel, AovImages};
use illum::reference::{render_reference, render_reference_at, ReferenceImage};
use illum::render::Renderer;
use illum::scene::{Aov, OutputFormat, Scene};

/// The bounds against the ray cast: depth and position relative to the distance from the camera,
/// normals as an angle in radians, UV absolute. Measured: with one sample per pixel (every output
/// the fragment's at the pixel centre, f32 interpolation) 2.8e-7, 5.2e-7, 7.8e-7 rad and 1.1e-6;
/// under MSAA 4x against the ray cast through sample 0 (the fragment's values continued from the
/// centre to sample 0's eye ray, aov.glsl) 2.0e-6, 2.0e-6, 7.8e-6 rad and 2.0e-6.
const BOUNDS: Bounds = Bounds {
    relative: 1e-5,
    angle: 5e-5,
    uv: 1e-5,
};

/// Error bounds against the reference.
struct Bounds {
    relative: f64,
    angle: f64,
    uv: f64,
}

const OUTPUTS: &str = r#"outputs = ["color", "depth", "position", "normal", "uv", "object_id",
    "material_id", "instance_id", "coverage"]"#;

/// A sphere, a rotated cube and a plane placed twice (instances), off-axis so that world space
/// differs from eye space.
fn objects(samples: u32) -> String {
    let outputs = OUTPUTS;
    format!(
        r#"
[image]
width = 160
height = 120
samples = {samples}
format = "rgba32f"
{outputs}

[camera]
eye = [1.0, 1.4, 4.2]
target = [0, 0, 0]

[materials.red]
diffuse = [0.8, 0.2, 0.2]
[materials.blue]
diffuse = [0.2, 0.3, 0.8]
specular = [0.5, 0.5, 0.5]
shininess = 20

[[objects]]
mesh = "sphere"
material = "red"
translate = [-1.1, 0.2, 0]

[[objects]]
mesh = "cube"
material = "blue"
translate = [1.1, 0, 0.3]
rotate = [20, 35, 0]
scale = 0.7

[[objects]]
mesh = "plane"
rotate = [-90, 0, 0]
scale = 0.8
translate = [0, -1.2, 0]
instances = [{{ translate = [-1, 0, 0] }}, {{ translate = [1, 0, 0.5] }}]

[[lights]]
type = "directional"
direction = [-0.3, -0.5, -1]
"#
    )
}

fn render_aovs(scene: &Scene) -> (Vec<f32>, AovImages) {
    with_validated_context(|context| render_aovs_on(context, scene))
}

fn render_aovs_on(context: &illum::gpu::Context, scene: &Scene) -> (Vec<f32>, AovImages) {
    {
        let mut renderer = Renderer::new(context).expect("renderer");
        let prepared = renderer
            .prepare(scene, OutputFormat::Rgba32f)
            .expect("prepare");
        renderer.draw(&prepared, true).expect("draw");
        let color = renderer.read(&prepared).expect("read").rgba;
        let aovs = prepared
            .aovs()
            .expect("aovs")
            .expect("the scene asks for AOVs");
        (color, aovs)
    }
}

fn floats<'a>(aovs: &'a AovImages, aov: Aov, channel: &str) -> &'a [f32] {
    match aovs.get(aov).and_then(|i| i.channel(channel)) {
        Some(AovChannel::F32(v)) => v,
        other => panic!("{aov:?} {channel}: {other:?}"),
    }
}

fn ids(aovs: &AovImages, aov: Aov) -> &[u32] {
    match aovs.get(aov).and_then(|i| i.channel(aov.name())) {
        Some(AovChannel::U32(v)) => v,
        other => panic!("{aov:?}: {other:?}"),
    }
}

fn vec3(aovs: &AovImages, aov: Aov, p: usize) -> DVec3 {
    let name = aov.name();
    let c = |axis: &str| f64::from(floats(aovs, aov, &format!("{name}.{axis}"))[p]);
    DVec3::new(c("X"), c("Y"), c("Z"))
}

/// The reference's ID of `aov` at pixel `p` (0 for background).
fn reference_id(scene: &Scene, reference: &ReferenceImage, aov: Aov, p: usize) -> u32 {
    reference.pixels[p]
        .surface
        .as_ref()
        .map_or(0, |s| match aov {
            Aov::ObjectId => scene.objects[s.object].ids.object,
            Aov::InstanceId => scene.objects[s.object].ids.instance,
            Aov::MaterialId => s.material as u32 + 1,
            _ => unreachable!(),
        })
}

/// The reference's IDs of `aov` in the 3x3 neighbourhood of pixel `p`.
fn neighbour_ids(scene: &Scene, reference: &ReferenceImage, aov: Aov, p: usize) -> Vec<u32> {
    let (w, h) = (reference.width as usize, reference.height as usize);
    let (x, y) = (p % w, p / w);
    let mut out = Vec::new();
    for ny in y.saturating_sub(1)..(y + 2).min(h) {
        for nx in x.saturating_sub(1)..(x + 2).min(w) {
            out.push(reference_id(scene, reference, aov, ny * w + nx));
        }
    }
    out
}

/// Checks the IDs against `reference`: exactly its IDs away from its edges, one of its IDs in the
/// 3x3 neighbourhood at them.
fn check_ids(name: &str, scene: &Scene, aovs: &AovImages, reference: &ReferenceImage) {
    let mask = reference.edge_mask();
    for (p, &edge) in mask.iter().enumerate() {
        for aov in [Aov::ObjectId, Aov::MaterialId, Aov::InstanceId] {
            let got = ids(aovs, aov)[p];
            if edge {
                let allowed = neighbour_ids(scene, reference, aov, p);
                assert!(
                    allowed.contains(&got),
                    "{name}: pixel {p} (edge): {aov:?} {got} is none of {allowed:?}"
                );
            } else {
                let expected = reference_id(scene, reference, aov, p);
                assert_eq!(got, expected, "{name}: pixel {p}: {aov:?}");
            }
        }
    }
}

/// Checks the floats against the reference at pixel centres where the pixel shows the
/// reference's object, away from its edges, and background's values where it shows background;
/// returns the worst errors (depth, position, normal angle, UV) and the pixels compared.
fn check_against_reference(
    name: &str,
    scene: &Scene,
    aovs: &AovImages,
    reference: &ReferenceImage,
) -> ([f64; 4], usize) {
    let mask = reference.edge_mask();
    let view = scene.camera.view();
    let to_world = view.inverse();
    let rotation = DMat3::from_mat4(to_world);
    let depth = floats(aovs, Aov::Depth, "depth");
    let mut worst = [0.0f64; 4];
    let mut compared = 0;
    for (p, pixel) in reference.pixels.iter().enumerate() {
        let id = ids(aovs, Aov::ObjectId)[p];
        let Some(surface) = &pixel.surface else {
            if !mask[p] && id == 0 {
                assert_eq!(depth[p], f32::INFINITY, "{name}: background depth at {p}");
                assert_eq!(vec3(aovs, Aov::Position, p), DVec3::ZERO);
                assert_eq!(vec3(aovs, Aov::Normal, p), DVec3::ZERO);
            }
            continue;
        };
        // Compared where the pixel shows the reference's object: everywhere off the edges.
        if id != scene.objects[surface.object].ids.object || mask[p] {
            continue;
        }
        compared += 1;
        let distance = surface.position.length();
        let d = (f64::from(depth[p]) + surface.position.z).abs() / distance;
        let world = to_world.transform_point3(surface.position);
        let position = (vec3(aovs, Aov::Position, p) - world).length() / distance;
        let normal = vec3(aovs, Aov::Normal, p);
        let expected = rotation * surface.normal;
        let angle = normal.normalize().dot(expected).clamp(-1.0, 1.0).acos();
        let [u, v] = [
            floats(aovs, Aov::Uv, "uv.U")[p],
            floats(aovs, Aov::Uv, "uv.V")[p],
        ];
        let uv = (f64::from(u) - surface.uv.x)
            .abs()
            .max((f64::from(v) - surface.uv.y).abs());
        assert!(
            (normal.length() - 1.0).abs() < 1e-5,
            "{name}: normal at {p} is not unit: {normal}"
        );
        for (k, error) in [d, position, angle, uv].into_iter().enumerate() {
            worst[k] = worst[k].max(error);
        }
    }
    println!(
        "{name}: {compared} pixels: depth {:.2e}, position {:.2e} (relative), normal {:.2e} rad, \
         uv {:.2e}",
        worst[0], worst[1], worst[2], worst[3]
    );
    (worst, compared)
}

fn assert_within(name: &str, bounds: &Bounds, (worst, compared): ([f64; 4], usize), pixels: usize) {
    assert!(
        compared * 4 >= pixels,
        "{name}: only {compared} of {pixels} pixels compared"
    );
    let [depth, position, angle, uv] = worst;
    assert!(depth <= bounds.relative, "{name}: depth {depth:e}");
    assert!(position <= bounds.relative, "{name}: position {position:e}");
    assert!(angle <= bounds.angle, "{name}: normal {angle:e} rad");
    assert!(uv <= bounds.uv, "{name}: uv {uv:e}");
}

#[test]
fn every_output_matches_the_ray_cast_at_pixel_centres() {
    let scene = scene("aovs", &objects(1));
    let (_, aovs) = render_aovs(&scene);
    let pixels = (scene.image.width * scene.image.height) as usize;
    check_ids("one sample", &scene, &aovs, &render_reference(&scene));
    let result = check_against_reference("one sample", &scene, &aovs, &render_reference(&scene));
    assert_within("one sample", &BOUNDS, result, pixels);
    // Both instances of the plane are seen, with their own instance IDs.
    let instances = ids(&aovs, Aov::InstanceId);
    let object = ids(&aovs, Aov::ObjectId);
    for instance in [1, 2] {
        assert!(
            (0..pixels).any(|p| object[p] == 3 && instances[p] == instance),
            "instance {instance} of objects[2] is seen"
        );
    }
    // One sample: coverage is 1 on a surface and 0 on background.
    let coverage = floats(&aovs, Aov::Coverage, "coverage");
    for p in 0..pixels {
        assert_eq!(coverage[p], if object[p] != 0 { 1.0 } else { 0.0 });
    }
}

#[test]
fn with_msaa_every_output_of_a_pixel_comes_from_one_sample() {
    let scene = scene("aovs_msaa", &objects(4));
    let (_, aovs) = render_aovs(&scene);
    let pixels = (scene.image.width * scene.image.height) as usize;
    // The IDs are sample 0's: the reference cast through Vulkan's standard 4x sample 0, at
    // (0.375, 0.125) in the pixel.
    let sample_0 = render_reference_at(&scene, OutputFormat::Rgba32f, (-0.125, -0.375));
    check_ids("MSAA 4x, sample 0", &scene, &aovs, &sample_0);
    // So are the floats, interpolated there, within the bounds of one sample.
    let result = check_against_reference("MSAA 4x, sample 0", &scene, &aovs, &sample_0);
    assert_within("MSAA 4x", &BOUNDS, result, pixels);
}

/// Two camera-facing squares at depths 5 and 7 overlapping, under MSAA: each pixel's depth is
/// exactly one of the two (or background's inf) and goes with its object ID, even on the edges,
/// where an averaging resolve would give a value in between.
#[test]
fn with_msaa_edges_take_one_surface_never_a_blend() {
    let toml = r#"
[image]
width = 96
height = 64
samples = 4
outputs = ["color", "depth", "object_id"]
[camera]
eye = [0, 0, 0]
target = [0, 0, -1]
[[objects]]
mesh = "plane"
rotate = [90, 0, 17]
translate = [-0.4, 0.1, -5]
[[objects]]
mesh = "plane"
rotate = [90, 0, -31]
scale = 1.5
translate = [0.6, -0.2, -7]
[[lights]]
type = "directional"
"#;
    let scene = scene("aovs_two_planes", toml);
    let (_, aovs) = render_aovs(&scene);
    let depth = floats(&aovs, Aov::Depth, "depth");
    let object = ids(&aovs, Aov::ObjectId);
    let mut seen = [0usize; 3];
    for (p, (&d, &id)) in depth.iter().zip(object).enumerate() {
        let expected = match id {
            0 => f32::INFINITY,
            1 => 5.0,
            2 => 7.0,
            other => panic!("pixel {p}: object {other}"),
        };
        seen[id as usize] += 1;
        let ok = if id == 0 {
            d == expected
        } else {
            ((d - expected) / expected).abs() <= BOUNDS.relative as f32
        };
        assert!(ok, "pixel {p}: object {id} at depth {d}");
    }
    assert!(
        seen.iter().all(|&n| n > 200),
        "each surface is seen: {seen:?}"
    );
}

#[test]
fn the_colour_is_the_colour_without_aovs_bit_for_bit() {
    // Without uv, which draws an untextured scene textured (the UVs are the textured pass's).
    let with = scene("aovs_colour", &objects(1).replace("\"uv\", ", ""));
    let mut without = with.clone();
    without.image.outputs = Default::default();
    let (color, _) = render_aovs(&with);
    let plain = common::render_validated(&without, OutputFormat::Rgba32f).rgba;
    assert!(color == plain, "the colour changed with AOVs");
}

/// Vulkan's standard sample locations (`standardSampleLocations`), from the pixel's top-left
/// corner, for 2, 4 and 8 samples per pixel.
fn standard_samples(samples: u32) -> &'static [(f64, f64)] {
    match samples {
        2 => &[(0.75, 0.75), (0.25, 0.25)],
        4 => &[
            (0.375, 0.125),
            (0.875, 0.375),
            (0.125, 0.625),
            (0.625, 0.875),
        ],
        8 => &[
            (0.5625, 0.3125),
            (0.4375, 0.6875),
            (0.8125, 0.5625),
            (0.3125, 0.1875),
            (0.1875, 0.8125),
            (0.0625, 0.4375),
            (0.6875, 0.9375),
            (0.9375, 0.0625),
        ],
        other => panic!("no standard locations for {other} samples"),
    }
}

/// A sample's object may differ from the f64 ray cast's only where the ray cast's object changes
/// within this many pixels of it: where the four corners of the square of half-side
/// `EDGE_DISTANCE` around the sample and the sample itself do not all see one object (any edge
/// or visibility boundary passing closer than this crosses the square). 1/128 pixel: twice the
/// 1/256-pixel grid lavapipe's rasteriser snaps vertices to (8 sub-pixel bits).
const EDGE_DISTANCE: f64 = 1.0 / 128.0;

/// Per pixel, per sample, the object IDs the reference sees at the sample and at the corners of
/// its square (the first entry is the sample's own).
fn reference_samples(scene: &Scene, samples: u32) -> Vec<Vec<Vec<u32>>> {
    let pixels = (scene.image.width * scene.image.height) as usize;
    let mut out = vec![Vec::new(); pixels];
    let d = EDGE_DISTANCE;
    for &(x, y) in standard_samples(samples) {
        let probes = [(0.0, 0.0), (-d, -d), (d, -d), (-d, d), (d, d)];
        let casts: Vec<ReferenceImage> = probes
            .iter()
            .map(|&(px, py)| {
                let offset = (x - 0.5 + px, y - 0.5 + py);
                render_reference_at(scene, OutputFormat::Rgba32f, offset)
            })
            .collect();
        for (p, seen) in out.iter_mut().enumerate() {
            let ids = casts
                .iter()
                .map(|c| reference_id(scene, c, Aov::ObjectId, p))
                .collect();
            seen.push(ids);
        }
    }
    out
}

/// What a coverage image held to the reference showed.
#[derive(Debug, Default)]
struct CoverageCounts {
    /// Pixels with 0 < coverage < 1.
    fractional: usize,
    /// Pixels with coverage 1.
    full: usize,
    /// Samples whose square the reference does not see as one object.
    ambiguous: usize,
    /// Pixels whose count differs from the reference's count at the sample positions.
    differ: usize,
}

/// Checks `scene`'s coverage (drawn at `scene.image.samples`) against the ray cast through every
/// sample.
fn check_coverage(name: &str, scene: &Scene, aovs: &AovImages) -> CoverageCounts {
    let samples = scene.image.samples;
    let n = samples as f32;
    let reference = reference_samples(scene, samples);
    let coverage = floats(aovs, Aov::Coverage, "coverage");
    let object = ids(aovs, Aov::ObjectId);
    let mut counts = CoverageCounts::default();
    for (p, seen) in reference.iter().enumerate() {
        let (c, g) = (coverage[p], object[p]);
        let k = c * n;
        assert!(
            k == k.round() && (0.0..=n).contains(&k),
            "{name}: pixel {p}: coverage {c} is not k / {samples}"
        );
        let k = k as usize;
        let unambiguous = |s: &Vec<u32>| s.iter().all(|&id| id == s[0]);
        counts.ambiguous += seen.iter().filter(|s| !unambiguous(s)).count();
        if unambiguous(&seen[0]) {
            assert_eq!(g, seen[0][0], "{name}: pixel {p}: object of sample 0");
        }
        if g == 0 {
            assert_eq!(c, 0.0, "{name}: pixel {p}: coverage on background");
            continue;
        }
        // The samples that must count, and those that may.
        let must = seen.iter().filter(|s| unambiguous(s) && s[0] == g).count();
        let may = seen
            .iter()
            .filter(|s| !unambiguous(s) && s.contains(&g))
            .count();
        assert!(
            (must..=must + may).contains(&k),
            "{name}: pixel {p} (object {g}): {k} of {samples} samples, the reference's \
             unambiguous samples give {must} and {may} more may count: {seen:?}"
        );
        if must == samples as usize {
            assert_eq!(c, 1.0, "{name}: pixel {p}: every sample is the object's");
        }
        let exact = seen.iter().filter(|s| s[0] == g).count();
        counts.differ += usize::from(k != exact);
        counts.fractional += usize::from(k > 0 && k < samples as usize);
        counts.full += usize::from(k == samples as usize);
    }
    println!("{name}: {counts:?}");
    counts
}

#[test]
fn with_msaa_coverage_matches_the_ray_cast_through_every_sample() {
    with_validated_context(|context| {
        let offered = &context.device_info().sample_counts;
        assert!(offered.contains(&4), "every Vulkan device offers 4x");
        // 2x and 8x where the device offers them (lavapipe offers 4x only).
        for samples in [2, 4, 8].into_iter().filter(|s| offered.contains(s)) {
            let name = format!("coverage, MSAA {samples}x");
            let scene = scene("aovs_coverage", &objects(samples));
            let (_, aovs) = render_aovs_on(context, &scene);
            let counts = check_coverage(&name, &scene, &aovs);
            // Not vacuous: the silhouettes give fractions, the interiors full coverage.
            assert!(counts.fractional > 200, "{name}: {counts:?}");
            assert!(counts.full > 2000, "{name}: {counts:?}");
        }
    });
}

/// Coverage without object_id asked for draws the IDs internally, writes no object_id output,
/// and gives the same coverage as with it.
#[test]
fn with_msaa_coverage_alone_needs_no_object_id_output() {
    let toml = objects(4).replace(OUTPUTS, r#"outputs = ["color", "coverage"]"#);
    let alone = scene("aovs_coverage_alone", &toml);
    let with_ids = scene("aovs_coverage_ids", &objects(4));
    let ((_, alone), (_, with_ids)) = with_validated_context(|context| {
        (
            render_aovs_on(context, &alone),
            render_aovs_on(context, &with_ids),
        )
    });
    assert!(alone.get(Aov::ObjectId).is_none(), "no object_id output");
    assert_eq!(alone.images.len(), 1, "coverage alone");
    let coverage = floats(&alone, Aov::Coverage, "coverage");
    assert_eq!(coverage, floats(&with_ids, Aov::Coverage, "coverage"));
    assert!(coverage.iter().any(|&c| c > 0.0 && c < 1.0));
}

/// Coverage counts objects, not placements: two instances of one plane overlapping (and a sphere
/// in front of both), under MSAA 4x. Where the ray cast through a pixel's samples meets both
/// instances and nothing else, the pixel's coverage is 1; everywhere it is the ray cast's count.
#[test]
fn with_msaa_coverage_counts_placements_of_one_object_as_one() {
    let toml = r#"
[image]
width = 96
height = 64
samples = 4
outputs = ["color", "object_id", "instance_id", "coverage"]
[camera]
eye = [0, 0, 0]
target = [0, 0, -1]
[[objects]]
mesh = "plane"
instances = [
    { rotate = [90, 0, 17], translate = [-0.4, 0.1, -5] },
    { rotate = [90, 0, -31], scale = 1.5, translate = [0.6, -0.2, -7] },
]
[[objects]]
mesh = "sphere"
scale = 0.5
translate = [0.2, 0.6, -4]
[[lights]]
type = "directional"
"#;
    let scene = scene("aovs_coverage_instances", toml);
    let (_, aovs) = render_aovs(&scene);
    check_coverage("coverage, two placements", &scene, &aovs);
    // Pixels whose samples the ray cast sees on both placements of the plane and nowhere else.
    let coverage = floats(&aovs, Aov::Coverage, "coverage");
    let mut placements = Vec::new();
    for &(x, y) in standard_samples(4) {
        let cast = render_reference_at(&scene, OutputFormat::Rgba32f, (x - 0.5, y - 0.5));
        placements.push(
            (0..coverage.len())
                .map(|p| {
                    let object = reference_id(&scene, &cast, Aov::ObjectId, p);
                    (object, reference_id(&scene, &cast, Aov::InstanceId, p))
                })
                .collect::<Vec<_>>(),
        );
    }
    let mut both = 0;
    for (p, &c) in coverage.iter().enumerate() {
        let seen: Vec<(u32, u32)> = placements.iter().map(|s| s[p]).collect();
        if seen.iter().all(|&(o, _)| o == 1) && seen.iter().any(|&(_, i)| i != seen[0].1) {
            both += 1;
            assert_eq!(c, 1.0, "pixel {p}: both placements of objects[0]: {seen:?}");
        }
    }
    println!("{both} pixels see both placements");
    assert!(both > 15, "only {both} pixels see both placements");
}

/// A pipeline drawn with some of the outputs has only those in its fragment interface (the
/// others are taken out of the SPIR-V, so the validation layer, which fails this test on any
/// message, finds no output without an attachment), and each output asked for alone is the same
/// image as among all of them, bit for bit.
#[test]
fn outputs_asked_for_alone_or_in_pairs_are_those_of_all_of_them() {
    for samples in [1, 4] {
        outputs_alone_with(samples);
    }
}

fn outputs_alone_with(samples: u32) {
    let all_outputs = objects(samples);
    let (_, every) = render_aovs(&scene("aovs_all", &all_outputs));
    let asked = all_outputs
        .lines()
        .position(|line| line.starts_with("outputs = "))
        .expect("an outputs line");
    for outputs in [
        &["depth"][..],
        &["normal"],
        &["object_id"],
        &["position", "instance_id"],
        &["uv", "material_id"],
    ] {
        let list: Vec<String> = outputs.iter().map(|o| format!("\"{o}\"")).collect();
        // The outputs key spans two lines from `asked`.
        let mut lines: Vec<String> = all_outputs.lines().map(str::to_string).collect();
        lines[asked] = format!("outputs = [\"color\", {}]", list.join(", "));
        lines.remove(asked + 1);
        let toml = lines.join("\n");
        let (_, some) = render_aovs(&scene("aovs_some", &toml));
        for &name in outputs {
            let aov = Aov::ALL
                .into_iter()
                .find(|a| a.name() == name)
                .expect("an output name");
            assert!(
                some.get(aov) == every.get(aov),
                "{samples} samples: {name} drawn with {outputs:?} differs from {name} drawn with all"
            );
        }
        for aov in Aov::ALL
            .into_iter()
            .filter(|a| !outputs.contains(&a.name()))
        {
            assert!(
                some.get(aov).is_none(),
                "{aov:?} not asked for, yet written"
            );
        }
    }
}
