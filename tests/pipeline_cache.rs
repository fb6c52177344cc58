//! The persisted pipeline cache, through the renderer as a run uses it: the first run writes the
//! file, the next loads it (its header checked against the device), a corrupt or foreign file is
//! dropped without failing the render and then replaced, and `off` writes nothing. Everything under
//! validation, in a temporary folder.
//!
//! One test function: it sets `ILLUM_PIPELINE_CACHE` for this process, which no other thread reads.

use std::path::Path;

use illum::gpu::pipeline_cache::{CacheHeader, CacheOrigin};
use illum::gpu::{Context, ContextOptions};
use illum::render::Renderer;
use illum::scene::{OutputFormat, Scene};

const SCENE: &str = r#"
[image]
width = 32
height = 32
[[objects]]
mesh = "sphere"
[[lights]]
type = "directional"
"#;

/// Renders the scene and a variant with another specialisation on a fresh validated context, and
/// returns what the renderer's cache started from.
fn run() -> CacheOrigin {
    let scene = Scene::from_str(SCENE, Path::new("cache.toml")).expect("valid scene");
    let mut two_lights = scene.clone();
    two_lights.lights.push(scene.lights[0].clone());
    let context = Context::new(&ContextOptions {
        validation: true,
        device: None,
    })
    .expect("a Vulkan device with the validation layer");
    let messages = context.validation_messages();
    let origin = {
        let mut renderer = Renderer::new(&context).expect("renderer");
        for s in [&scene, &two_lights] {
            let image = renderer.render(s, OutputFormat::Rgba8).expect("render");
            assert!(image.rgba.iter().any(|&v| v > 0.1), "the sphere is lit");
        }
        renderer.pipeline_cache().origin().clone()
        // The renderer, and with it the cache, is dropped (and saved) here.
    };
    drop(context);
    assert!(messages.instance_destroyed());
    assert_eq!(messages.count(), 0, "validation: {:#?}", messages.texts());
    origin
}

#[test]
fn the_cache_persists_across_runs_and_bad_files_are_replaced() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("nested").join("pipelines.bin");
    std::env::set_var("ILLUM_PIPELINE_CACHE", &path);

    // First run: no file yet; it is written on drop, with a valid header.
    assert_eq!(run(), CacheOrigin::Missing { path: path.clone() });
    let first = std::fs::read(&path).expect("the first run wrote the cache");
    let header = CacheHeader::parse(&first).expect("a valid header");

    // Second run: loaded, since its header is this device's.
    assert_eq!(
        run(),
        CacheOrigin::Loaded {
            path: path.clone(),
            bytes: first.len(),
        }
    );

    // A corrupt file is dropped with a note, the render still runs, and the file is replaced.
    std::fs::write(&path, b"not a pipeline cache").expect("write");
    match run() {
        CacheOrigin::Rejected { reason, .. } => assert!(reason.contains("header"), "{reason}"),
        other => panic!("expected the corrupt file to be rejected, got {other:?}"),
    }
    let replaced = std::fs::read(&path).expect("cache");
    assert_eq!(CacheHeader::parse(&replaced), Ok(header));

    // So is a file from another driver (same layout, another pipelineCacheUUID).
    let mut foreign = replaced.clone();
    foreign[16] ^= 0xff;
    std::fs::write(&path, &foreign).expect("write");
    match run() {
        CacheOrigin::Rejected { reason, .. } => {
            assert!(reason.contains("another device or driver"), "{reason}")
        }
        other => panic!("expected the foreign file to be rejected, got {other:?}"),
    }
    assert_eq!(
        CacheHeader::parse(&std::fs::read(&path).expect("cache")),
        Ok(header)
    );

    // `off`: nothing is read or written.
    std::fs::remove_file(&path).expect("remove");
    std::env::set_var("ILLUM_PIPELINE_CACHE", "off");
    assert_eq!(run(), CacheOrigin::Off);
    assert!(!path.exists(), "off wrote a cache file");
}
