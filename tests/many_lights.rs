//! Scenes with 1024 and 4096 lights of every type, interleaved in the file (the upload sorts them by
//! type), rendered under validation against the f64 reference: every pixel away from edges within
//! 1 LSB. And the generic pipeline (every path, counts read at run time) renders what the specialised
//! one does.

mod common;

use common::{assert_within_1_lsb, scene};
use illum::gpu::{Context, ContextOptions};
use illum::render::{FrameOptions, PipelineChoice, Renderer};
use illum::scene::OutputFormat;

/// A deterministic sequence in [0, 1) (64-bit LCG, top 53 bits).
struct Sequence(u64);

impl Sequence {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn within(&mut self, low: f64, high: f64) -> f64 {
        low + (high - low) * self.next()
    }
}

/// A plane seen from above, lit by `count` lights cycling through directional, point (with and
/// without attenuation), cone-less spot (a point light to the shader) and spot with a cone. Every
/// light lights the whole visible plane (above it, cones wide enough to contain it), so no light
/// changes state across the image and only the plane's outline is an edge. The colours sum to
/// about 0.6, so nothing clamps and every light's share shows in the 8-bit result.
fn plane_with_lights(count: usize) -> String {
    let mut rng = Sequence(count as u64);
    let share = 0.6 / count as f64;
    let mut toml = String::from(
        "[image]\nwidth = 64\nheight = 64\n\
         [camera]\neye = [0, 2.4, 0.01]\ntarget = [0, 0, 0]\nup = [0, 0, -1]\nfov_y = 50\n\
         [shading]\nambient = [0.05, 0.05, 0.05]\n\
         [materials.m]\ndiffuse = [0.8, 0.7, 0.6]\nspecular = [0.3, 0.3, 0.3]\nshininess = 12\n\
         emission = [0.02, 0.01, 0]\n\
         [[objects]]\nmesh = \"plane\"\nscale = 1.2\nmaterial = \"m\"\n",
    );
    for i in 0..count {
        let color = [
            share * rng.within(0.5, 1.5),
            share * rng.within(0.5, 1.5),
            share * rng.within(0.5, 1.5),
        ];
        let color = format!("color = [{}, {}, {}]\n", color[0], color[1], color[2]);
        let (x, z) = (rng.within(-1.0, 1.0), rng.within(-1.0, 1.0));
        let height = rng.within(3.0, 6.0);
        let light = match i % 5 {
            0 => format!(
                "type = \"directional\"\ndirection = [{}, -1, {}]\n",
                rng.within(-0.5, 0.5),
                rng.within(-0.5, 0.5)
            ),
            1 => format!("type = \"point\"\nposition = [{x}, {height}, {z}]\n"),
            2 => format!(
                "type = \"point\"\nposition = [{x}, {height}, {z}]\nattenuation = [{}, {}, {}]\n",
                rng.within(0.5, 1.0),
                rng.within(0.0, 0.2),
                rng.within(0.0, 0.05)
            ),
            3 => format!(
                "type = \"spot\"\nposition = [{x}, {height}, {z}]\nexponent = {}\n",
                rng.within(0.0, 4.0)
            ),
            // From at least 3 above, every point of the plane is within 48 degrees of straight down.
            _ => format!(
                "type = \"spot\"\nposition = [{x}, {height}, {z}]\ndirection = [0, -1, 0]\n\
                 cutoff = {}\nexponent = {}\nattenuation = [1, {}, 0]\n",
                rng.within(60.0, 90.0),
                rng.within(0.0, 8.0),
                rng.within(0.0, 0.1)
            ),
        };
        toml.push_str("[[lights]]\n");
        toml.push_str(&light);
        toml.push_str(&color);
    }
    toml
}

#[test]
fn a_thousand_and_twenty_four_lights_match_the_reference() {
    let result = assert_within_1_lsb("lights_1024", &plane_with_lights(1024));
    assert!(result.stats.compared > 2000, "{}", result.stats);
}

#[test]
fn four_thousand_and_ninety_six_lights_match_the_reference() {
    let result = assert_within_1_lsb("lights_4096", &plane_with_lights(4096));
    assert!(result.stats.compared > 2000, "{}", result.stats);
}

#[test]
fn generic_and_specialised_pipelines_render_the_same() {
    let scene = scene("lights_generic", &plane_with_lights(100));
    let context = Context::new(&ContextOptions {
        validation: true,
        device: None,
    })
    .expect("a Vulkan device with the validation layer");
    let messages = context.validation_messages();
    let images = {
        let mut renderer = Renderer::new(&context).expect("renderer");
        [PipelineChoice::Specialized, PipelineChoice::Generic].map(|choice| {
            let prepared = renderer
                .prepare_as(
                    &scene,
                    OutputFormat::Rgba32f,
                    &FrameOptions {
                        pipeline: choice,
                        ..FrameOptions::default()
                    },
                )
                .expect("prepare");
            renderer.draw(&prepared, true).expect("draw");
            renderer.read(&prepared).expect("read")
        })
    };
    drop(context);
    assert_eq!(messages.count(), 0, "validation: {:#?}", messages.texts());
    // The flags drop only terms that are exactly 0 or 1 and the sums run in the same order; allow
    // a few f32 ulps for code the compiler arranged differently.
    let worst = images[0]
        .rgba
        .iter()
        .zip(&images[1].rgba)
        .map(|(a, b)| (a - b).abs() / a.abs().max(1e-3))
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-5, "largest relative difference {worst}");
    assert!(images[0].rgba.iter().any(|&v| v > 0.1), "the plane is lit");
}
