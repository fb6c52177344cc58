//! Shared harness for GPU image tests: render a scene under the validation layer (with
//! synchronisation validation), compute the f64 ray-cast reference of the same scene, and compare them
//! away from geometric and cone edges. Failing comparisons save actual, expected and diff images under
//! `target/test-artifacts/`.

#![allow(dead_code)] // each test binary uses a different part of the harness

use std::path::{Path, PathBuf};

use illum::gpu::{Context, ContextOptions};
use illum::reference::{
    compare, render_reference_as, save_failure_artifacts, ErrorStats, ReferenceImage,
};
use illum::render::{RenderedImage, Renderer};
use illum::scene::{OutputFormat, Scene};

/// Parses `toml` as if it were the file `tests/<name>.toml` (relative mesh paths resolve from
/// `tests/`; `../examples/meshes/...` reaches the bundled OBJ).
pub fn scene(name: &str, toml: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join(format!("{name}.toml"));
    Scene::from_str(toml, &path).unwrap_or_else(|e| panic!("test scene {name} is invalid: {e}"))
}

/// Runs `f` on a fresh validated context, then destroys the context and asserts that the layer
/// reported nothing, device destruction (leak reports) included. Everything `f` made on the
/// context must be dropped by the time it returns.
pub fn with_validated_context<R>(f: impl FnOnce(&Context) -> R) -> R {
    let context = Context::new(&ContextOptions {
        validation: true,
        device: None,
    })
    .expect("a Vulkan device with the validation layer");
    let messages = context.validation_messages();
    let result = f(&context);
    drop(context);
    assert!(
        messages.instance_destroyed(),
        "a GPU object outlived its context (leaked)"
    );
    assert_eq!(
        messages.count(),
        0,
        "validation messages: {:#?}",
        messages.texts()
    );
    result
}

/// Renders on a fresh validated context and asserts that the layer reported nothing, device
/// destruction (leak reports) included.
pub fn render_validated(scene: &Scene, format: OutputFormat) -> RenderedImage {
    with_validated_context(|context| {
        let mut renderer = Renderer::new(context).expect("renderer");
        renderer.render(scene, format).expect("render")
    })
}

/// The outcome of one comparison.
pub struct Comparison {
    pub stats: ErrorStats,
    /// Compared pixels that show a surface (not background).
    pub surface_pixels: usize,
    pub total_pixels: usize,
    pub image: RenderedImage,
    pub reference: ReferenceImage,
    pub mask: Vec<bool>,
}

/// Renders `scene` on the GPU and in f64, and compares them outside the edge mask.
pub fn compare_with_reference(name: &str, scene: &Scene) -> Comparison {
    let format = scene.image.format.unwrap_or(OutputFormat::Rgba8);
    let image = render_validated(scene, format);
    let reference = render_reference_as(scene, format);
    let mask = reference.edge_mask();
    let stats = compare(&image.rgba, &reference, format, &mask);
    let surface_pixels = reference
        .pixels
        .iter()
        .zip(&mask)
        .filter(|(p, &edge)| !edge && p.surface.is_some())
        .count();
    println!("{name}: {stats}; {surface_pixels} surface pixels compared");
    Comparison {
        stats,
        surface_pixels,
        total_pixels: reference.pixels.len(),
        image,
        reference,
        mask,
    }
}

fn artifact_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target")
        .join("test-artifacts")
}

/// The contract's bar for per-fragment renders: every compared pixel within 1 LSB (8-bit), no
/// non-finite value anywhere, and enough surface compared that the check means something.
pub fn assert_within_1_lsb(name: &str, toml: &str) -> Comparison {
    let scene = scene(name, toml);
    let result = compare_with_reference(name, &scene);
    let format = scene.image.format.unwrap_or(OutputFormat::Rgba8);
    let ok = result.stats.max_lsb <= 1 && result.stats.non_finite == 0;
    if !ok {
        let _ = save_failure_artifacts(
            &artifact_dir(),
            name,
            &result.image.rgba,
            &result.reference,
            &result.mask,
            format,
        );
    }
    assert!(
        ok,
        "{name}: {} (artifacts in {})",
        result.stats,
        artifact_dir().display()
    );
    // At least a quarter of the image is compared surface: the mask cannot hide the test's subject.
    assert!(
        result.surface_pixels * 4 >= result.total_pixels,
        "{name}: only {} of {} pixels are compared surface",
        result.surface_pixels,
        result.total_pixels
    );
    result
}
