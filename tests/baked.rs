//! Baked scene constants (src/render/baked.rs): a scene whose lights and material are compiled into
//! its pipeline renders what the flat-input pipeline renders, within the contract: against the f64
//! reference within 1 LSB (8-bit) away from edges, and against the flat-input frame within 1e-5
//! relative in f32 (the same equation; the constants' source and a whole exponent's power differ),
//! no further from the f64 reference than the flat-input frame. Scenes that
//! cannot be baked (per vertex, culled, several materials) fall back to flat inputs, and a baked
//! pipeline is made per scene value, which is why flat inputs stay the default.

mod common;

use std::path::Path;

use common::{scene, with_validated_context};
use illum::reference::{compare, render_reference_as};
use illum::render::{ColorTarget, Constants, FrameOptions, Renderer};
use illum::scene::{OutputFormat, Scene};

fn example(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name);
    Scene::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Scenes over every light type and term a baked pipeline holds, and the degenerate halfway vector.
fn scenes() -> Vec<(String, Scene)> {
    let mut scenes: Vec<(String, Scene)> = [
        "directional.toml",
        "phong.toml",
        "lambert.toml",
        "infinite-viewer.json",
    ]
    .into_iter()
    .map(|name| (name.to_string(), example(name)))
    .collect();
    let sphere = "[image]\nwidth = 64\nheight = 48\n[camera]\neye = [0.3, 0.4, 3]\n\
                  [[objects]]\nmesh = \"sphere\"\nmaterial = \"m\"\n";
    let synthetic = [
        (
            "every positional term",
            "[materials.m]\ndiffuse = [0.7, 0.5, 0.3]\nspecular = [0.4, 0.4, 0.4]\nshininess = 12\n\
             emission = [0.02, 0.0, 0.05]\n\
             [[lights]]\ntype = \"point\"\nposition = [2, 1, 2]\nattenuation = [1, 0.2, 0.05]\nrange = 6\n\
             [[lights]]\ntype = \"spot\"\nposition = [-1, 2, 2]\ndirection = [0.4, -0.7, -0.8]\n\
             cutoff = 40\ninner_cutoff = 25\nexponent = 3\n\
             [[lights]]\ntype = \"directional\"\ndirection = [-0.3, -0.2, -1]\ncolor = [0.3, 0.3, 0.3]\n",
        ),
        (
            "local viewer, zero shininess",
            "[shading]\nlocal_viewer = true\n\
             [materials.m]\nspecular = [0.5, 0.5, 0.5]\nshininess = 0\n\
             [[lights]]\ntype = \"point\"\nposition = [1, 2, 3]\n",
        ),
        (
            "the largest whole exponent a power by squaring takes, and a spot's",
            "[materials.m]\nspecular = [1, 1, 1]\nshininess = 255\n\
             [[lights]]\ntype = \"spot\"\nposition = [0, 0, 3]\ndirection = [0, 0, -1]\n\
             cutoff = 30\nexponent = 64\n",
        ),
        (
            "a fractional and a too large exponent (gallivm's pow)",
            "[materials.m]\nspecular = [1, 1, 1]\nshininess = 40.5\n\
             [[lights]]\ntype = \"spot\"\nposition = [0, 0, 3]\ndirection = [0, 0, -1]\n\
             cutoff = 30\nexponent = 300\n",
        ),
        (
            "light along the view direction (no halfway vector)",
            "[materials.m]\nspecular = [1, 1, 1]\nshininess = 30\n\
             [[lights]]\ntype = \"directional\"\ndirection = [0, 0, 1]\n\
             [[lights]]\ntype = \"directional\"\ndirection = [0.2, -0.1, -1]\n",
        ),
    ];
    for (name, lights) in synthetic {
        let text = format!("{sphere}{lights}");
        scenes.push((
            name.to_string(),
            scene(&format!("baked_{}", scenes.len()), &text),
        ));
    }
    scenes
}

/// The default frame, with the scene's constants baked into its pipeline.
fn baked() -> FrameOptions {
    FrameOptions {
        constants: Constants::Baked,
        ..FrameOptions::default()
    }
}

#[test]
fn baked_constants_render_what_flat_inputs_render() {
    with_validated_context(|context| {
        let mut renderer = Renderer::new(context).expect("renderer");
        let baked = baked();
        for (name, scene) in scenes() {
            let prepared = renderer
                .prepare_as(&scene, OutputFormat::Rgba32f, &baked)
                .expect("prepare baked");
            assert_eq!(prepared.constants(), Constants::Baked, "{name} is baked");
            renderer.draw(&prepared, true).expect("draw baked");
            let baked_frame = renderer.read(&prepared).expect("read baked");
            let flat = renderer
                .render(&scene, OutputFormat::Rgba32f)
                .expect("render with flat inputs");
            let mut worst = 0f64;
            for (b, f) in baked_frame.rgba.iter().zip(&flat.rgba) {
                let relative = f64::from((b - f).abs()) / f64::from(f.abs()).max(1e-3);
                worst = worst.max(relative);
            }
            // A baked pipeline's whole exponents are powers by squaring (lighting.glsl's
            // power_by_squaring, within s·2^-24), flat inputs' gallivm's exp2/log2 pow (a few
            // 1e-6 at these exponents): the same equation, 1e-5 apart at most (1 LSB is 3.9e-3)...
            assert!(
                worst <= 1e-5,
                "{name}: baked against flat inputs {worst:e} relative"
            );
            // ...and the baked frame no further from the f64 reference than the flat one.
            let reference = render_reference_as(&scene, OutputFormat::Rgba32f);
            let mask = reference.edge_mask();
            let baked_error = compare(&baked_frame.rgba, &reference, OutputFormat::Rgba32f, &mask);
            let flat_error = compare(&flat.rgba, &reference, OutputFormat::Rgba32f, &mask);
            assert!(
                baked_error.max_relative <= flat_error.max_relative + 1e-6,
                "{name}: against f64, baked {baked_error}; flat inputs {flat_error}"
            );

            let eight_bit = renderer
                .render_as(
                    &scene,
                    OutputFormat::Rgba8,
                    &FrameOptions {
                        color: ColorTarget::Unorm8,
                        ..baked
                    },
                )
                .expect("render baked, 8-bit");
            let reference = render_reference_as(&scene, OutputFormat::Rgba8);
            let mask = reference.edge_mask();
            let stats = compare(&eight_bit.rgba, &reference, OutputFormat::Rgba8, &mask);
            println!("{name}: baked against f64 {stats}; against flat inputs {worst:e}");
            assert!(stats.max_lsb <= 1, "{name}: {stats}");
            assert!(stats.compared * 4 >= mask.len(), "{name}: {stats}");
        }
    });
}

#[test]
fn scenes_that_cannot_be_baked_keep_flat_inputs() {
    with_validated_context(|context| {
        let mut renderer = Renderer::new(context).expect("renderer");
        let baked = baked();
        let two_materials = scene(
            "baked_two_materials",
            "[materials.a]\ndiffuse = [1, 0, 0]\n[materials.b]\ndiffuse = [0, 0, 1]\n\
         [[objects]]\nmesh = \"sphere\"\nmaterial = \"a\"\ntranslate = [-1, 0, 0]\nscale = 0.5\n\
         [[objects]]\nmesh = \"sphere\"\nmaterial = \"b\"\ntranslate = [1, 0, 0]\nscale = 0.5\n\
         [[lights]]\ntype = \"directional\"\n",
        );
        let five_lights = scene(
            "baked_five_lights",
            &format!(
                "[[objects]]\nmesh = \"sphere\"\n{}",
                "[[lights]]\ntype = \"point\"\nposition = [1, 2, 3]\ncolor = [0.2, 0.2, 0.2]\n"
                    .repeat(5)
            ),
        );
        for (name, scene) in [
            ("gouraud", example("gouraud.toml")),
            ("a floor and a cube of two materials", example("spot.toml")),
            ("two materials", two_materials),
            ("five lights", five_lights),
        ] {
            let prepared = renderer
                .prepare_as(&scene, OutputFormat::Rgba32f, &baked)
                .expect("prepare");
            assert_eq!(
                prepared.constants(),
                Constants::Inputs,
                "{name} keeps flat inputs"
            );
            renderer.draw(&prepared, true).expect("draw");
            let image = renderer.read(&prepared).expect("read");
            assert_eq!(
                image,
                renderer
                    .render(&scene, OutputFormat::Rgba32f)
                    .expect("render"),
                "{name}: the fallback is the flat-input frame"
            );
        }

        // A baked pipeline per value: moving the light makes a new pipeline, with flat inputs not.
        let lit = |x: f64| {
            scene(
                "baked_moving_light",
                &format!(
                    "[[objects]]\nmesh = \"sphere\"\n\
                 [[lights]]\ntype = \"point\"\nposition = [{x}, 2, 3]\n"
                ),
            )
        };
        let created = |renderer: &Renderer| renderer.stats().pipelines_created;
        for (constants, new_pipelines) in [(Constants::Inputs, 0), (Constants::Baked, 2)] {
            let options = FrameOptions {
                constants,
                ..FrameOptions::default()
            };
            renderer
                .prepare_as(&lit(0.0), OutputFormat::Rgba32f, &options)
                .expect("prepare");
            let before = created(&renderer);
            for x in [1.0, 2.0] {
                renderer
                    .prepare_as(&lit(x), OutputFormat::Rgba32f, &options)
                    .expect("prepare");
            }
            assert_eq!(
                created(&renderer) - before,
                new_pipelines,
                "{constants:?}: pipelines made for two moves of the light"
            );
        }
    });
}
