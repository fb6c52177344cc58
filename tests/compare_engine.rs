//! `illum::compare::record_against_reference`: a scene drawn through the engine path
//! (`Renderer::record` into a target illum did not make for itself) on a validated context, held
//! to the f64 reference, and failing with the specular exponent planted off by one (feature
//! `testing`); the code of docs/ci.md's "In an engine's Rust tests" runs here verbatim.

mod common;

use std::path::Path;

use illum::compare::{record_against_reference, Tolerance};
use illum::scene::Scene;

fn example(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name);
    Scene::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"))
}

// <docs/ci.md>
fn check_scene(context: &illum::gpu::Context, scene: &Scene, name: &str) {
    let report = record_against_reference(context, scene, &Tolerance::contract())
        .expect("rendered and compared");
    if !report.passed {
        let dir = Path::new("target/image-diffs").join(name);
        report.write_artifacts(&dir).expect("artifacts written");
    }
    assert!(report.passed, "{report}");
}
// </docs/ci.md>

/// One test, so that the planted fault (a process-wide switch) reaches no other test.
#[test]
fn engine_path_renders_match_the_f64_reference_and_a_planted_fault_does_not() {
    common::with_validated_context(|context| {
        for name in ["spot.toml", "phong.toml", "showcase.toml", "hdr.toml"] {
            let scene = example(name);
            check_scene(context, &scene, name);
            let report = record_against_reference(context, &scene, &Tolerance::contract())
                .expect("rendered and compared");
            println!("{name}: {report}");
            let pixels = u64::from(scene.image.width) * u64::from(scene.image.height);
            assert!(report.compared_pixels * 2 > pixels, "{report}");
            assert!(report.max.lsb < 1.001 && report.non_finite == 0, "{report}");
            assert!(
                report.actual.ends_with("(Renderer::record)"),
                "{}",
                report.actual
            );
        }
        // The specular exponent off by one in the engine path's own fragment stages.
        illum::gpu::shader::plant_specular_exponent_error(true);
        let planted =
            record_against_reference(context, &example("phong.toml"), &Tolerance::contract());
        illum::gpu::shader::plant_specular_exponent_error(false);
        let planted = planted.expect("rendered and compared");
        println!("planted: {planted}");
        assert!(!planted.passed && planted.over_tolerance > 100, "{planted}");
        assert!(planted.max.lsb > 4.0, "{planted}");
    });
}
