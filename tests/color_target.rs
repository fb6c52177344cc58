//! The 8-bit colour target (`ColorTarget::Unorm8`, where the GPU quantises `rgba8` output, as
//! `illum render` and `illum batch` draw PNGs): every bundled 8-bit linear example within 1 LSB of
//! the f64 reference away from edges, and equal to the f32 target quantised on the host except at
//! rounding ties; other output formats are refused. Under the validation layer.

mod common;

use std::path::Path;

use illum::gpu::{Context, ContextOptions};
use illum::output::quantize_image;
use illum::reference::{compare, render_reference_as};
use illum::render::{ColorTarget, FrameOptions, Renderer};
use illum::scene::{OutputFormat, Scene};

fn example(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name);
    Scene::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn the_gpu_quantised_target_matches_the_reference_and_the_host_quantiser() {
    let context = Context::new(&ContextOptions {
        validation: true,
        device: None,
    })
    .expect("a Vulkan device with the validation layer");
    let messages = context.validation_messages();
    let mut checked = 0;
    {
        let mut renderer = Renderer::new(&context).expect("renderer");
        for name in [
            "directional.toml",
            "phong.toml",
            "gouraud.toml",
            "lambert.toml",
            "point.toml",
            "spot.toml",
            "showcase.toml",
            "obj-mtl.toml",
        ] {
            let scene = example(name);
            if scene.image.format.unwrap_or(OutputFormat::Rgba8) != OutputFormat::Rgba8 {
                continue;
            }
            let gpu = renderer
                .render_as(
                    &scene,
                    OutputFormat::Rgba8,
                    &FrameOptions::on(ColorTarget::Unorm8),
                )
                .expect("render on the 8-bit target");
            let host = renderer
                .render(&scene, OutputFormat::Rgba8)
                .expect("render on the f32 target");
            let reference = render_reference_as(&scene, OutputFormat::Rgba8);
            let mask = reference.edge_mask();
            let stats = compare(&gpu.rgba, &reference, OutputFormat::Rgba8, &mask);
            println!("{name}: {stats}");
            assert!(stats.max_lsb <= 1, "{name}: {stats}");
            assert!(stats.compared * 4 >= mask.len(), "{name}: {stats}");
            // Against the same f32 frame quantised on the host (in f64, round half up): equal, but
            // where the value sits within a hair of a rounding boundary, which lavapipe's f32
            // conversion (x * 255 rounded in f32) may put on the other side. Away from edges, and
            // single-sampled only: under MSAA the target resolves quantised samples, the f32 path
            // quantises the resolved value, which differs in partly covered pixels.
            if scene.image.samples > 1 {
                checked += 1;
                continue;
            }
            let a = quantize_image(&gpu.rgba, OutputFormat::Rgba8);
            let b = quantize_image(&host.rgba, OutputFormat::Rgba8);
            let (mut differing, mut worst, mut farthest) = (0usize, 0u8, 0f64);
            for (i, &edge) in mask.iter().enumerate() {
                for c in 0..4 {
                    let d = a[4 * i + c].abs_diff(b[4 * i + c]);
                    if edge || d == 0 {
                        continue;
                    }
                    differing += 1;
                    worst = worst.max(d);
                    // How far x * 255 is from the half step between the two results.
                    let x = f64::from(host.rgba[4 * i + c].clamp(0.0, 1.0)) * 255.0;
                    farthest = farthest.max((x - x.floor() - 0.5).abs());
                }
            }
            println!(
                "{name}: {differing} channels differ from the host-quantised f32 frame, \
                 all within {farthest:.2e} of a half step"
            );
            assert!(worst <= 1, "{name}: {worst} LSB from the host quantiser");
            assert!(
                farthest <= 1e-3,
                "{name}: a channel {farthest} from a half step differs"
            );
            checked += 1;
        }
        let srgb = example("infinite-viewer.json");
        let refused = renderer
            .prepare_as(
                &srgb,
                OutputFormat::Srgb8,
                &FrameOptions::on(ColorTarget::Unorm8),
            )
            .expect_err("sRGB output on a UNORM target");
        assert!(refused.to_string().contains("Unorm8"), "{refused}");
    }
    assert!(checked >= 6, "only {checked} examples are rgba8");
    drop(context);
    assert!(messages.instance_destroyed());
    assert_eq!(messages.count(), 0, "{:#?}", messages.texts());
}
