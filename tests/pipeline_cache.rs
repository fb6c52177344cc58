//! The persisted pipeline cache, through the renderer as a run uses it: the first run writes the
//! driver's cache data to the file, verbatim; the next loads it (its header checked against the
//! device) and creates the same pipelines through it, every one of them a cache hit in the driver's
//! creation feedback wherever the driver keeps anything in a pipeline cache; a corrupt or foreign file
//! is dropped without failing the render and then replaced, and `off` writes nothing. Everything under
//! validation, in a temporary folder.
//!
//! Mesa 22.3's lavapipe keeps nothing: its `vkGetPipelineCacheData` is the 32-byte header alone, it
//! ignores the initial data, and its creation feedback never reports a hit. There the test checks that
//! the file holds that header and no more, and that no hit is claimed; the hit count is checked on a
//! driver whose cache data holds more than the header.
//!
//! One test function: it sets `ILLUM_PIPELINE_CACHE` for this process, which no other thread reads.

use std::path::Path;

use illum::gpu::pipeline_cache::{CacheHeader, CacheOrigin, CreationStats, HEADER_SIZE};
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

/// Lights enough for the culled frame (its lit pipeline, and the culling pass's compute pipeline).
const CULLED: &str = r#"
[image]
width = 32
height = 32
[culling]
min_lights = 1
[[objects]]
mesh = "sphere"
[[lights]]
type = "point"
position = [2, 2, 2]
[[lights]]
type = "point"
position = [-2, 1, 2]
"#;

/// What one run's renderer did with its cache.
struct Run {
    origin: CacheOrigin,
    stats: CreationStats,
    /// The driver's cache data at the end of the run (what is saved).
    data: Vec<u8>,
}

/// Renders the scene, a variant with another specialisation and a culled scene on a fresh
/// validated context, and returns what the renderer's cache started from and saw.
fn run() -> Run {
    let scene = Scene::from_str(SCENE, Path::new("cache.toml")).expect("valid scene");
    let mut two_lights = scene.clone();
    two_lights.lights.push(scene.lights[0].clone());
    let culled = Scene::from_str(CULLED, Path::new("culled.toml")).expect("valid scene");
    let context = Context::new(&ContextOptions {
        validation: true,
        device: None,
    })
    .expect("a Vulkan device with the validation layer");
    let messages = context.validation_messages();
    let result = {
        let mut renderer = Renderer::new(&context).expect("renderer");
        for s in [&scene, &two_lights, &culled] {
            renderer.render(s, OutputFormat::Rgba8).expect("render");
        }
        let cache = renderer.pipeline_cache();
        Run {
            origin: cache.origin().clone(),
            stats: cache.stats(),
            data: cache.data().expect("vkGetPipelineCacheData"),
        }
        // The renderer, and with it the cache, is dropped (and saved) here.
    };
    drop(context);
    assert!(messages.instance_destroyed());
    assert_eq!(messages.count(), 0, "validation: {:#?}", messages.texts());
    println!(
        "{:?}: {:?}, {} bytes of cache data",
        result.origin,
        result.stats,
        result.data.len()
    );
    result
}

#[test]
fn the_cache_persists_across_runs_and_bad_files_are_replaced() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("nested").join("pipelines.bin");
    std::env::set_var("ILLUM_PIPELINE_CACHE", &path);

    // First run: no file yet. Every pipeline goes through the cache (two lit specialisations, the
    // culled frame's lit pipeline and its compute pass at least), the driver reports on each, and
    // the file written on drop is the driver's data, verbatim.
    let first = run();
    assert_eq!(first.origin, CacheOrigin::Missing { path: path.clone() });
    assert!(first.stats.pipelines >= 4, "{:?}", first.stats);
    assert_eq!(
        first.stats.with_feedback, first.stats.pipelines,
        "creation feedback for every pipeline: {:?}",
        first.stats
    );
    let file = std::fs::read(&path).expect("the first run wrote the cache");
    assert_eq!(file, first.data, "the file is the driver's cache data");
    let header = CacheHeader::parse(&file).expect("a valid header");

    // Second run: loaded, since its header is this device's; the same pipelines are created, and
    // wherever the driver keeps pipelines in the cache every one of them is found there.
    let second = run();
    assert_eq!(
        second.origin,
        CacheOrigin::Loaded {
            path: path.clone(),
            bytes: file.len(),
        }
    );
    assert_eq!(second.stats.pipelines, first.stats.pipelines);
    assert_eq!(second.stats.with_feedback, second.stats.pipelines);
    if file.len() > HEADER_SIZE {
        assert_eq!(
            second.stats.cache_hits,
            second.stats.pipelines,
            "a reloaded cache of {} bytes: every pipeline is a hit",
            file.len()
        );
    } else {
        // The driver kept nothing (lavapipe): nothing can be found, and nothing may be claimed.
        assert_eq!(
            (first.stats.cache_hits, second.stats.cache_hits),
            (0, 0),
            "hits reported from a header-only cache"
        );
        println!(
            "the driver's pipeline cache holds only its {HEADER_SIZE}-byte header: a reloaded file \
             cannot change pipeline creation (creation took {:.1} ms cold, {:.1} ms reloaded)",
            first.stats.feedback_nanos as f64 * 1e-6,
            second.stats.feedback_nanos as f64 * 1e-6
        );
    }

    // A corrupt file is dropped with a note, the render still runs, and the file is replaced.
    std::fs::write(&path, b"not a pipeline cache").expect("write");
    match run().origin {
        CacheOrigin::Rejected { reason, .. } => assert!(reason.contains("header"), "{reason}"),
        other => panic!("expected the corrupt file to be rejected, got {other:?}"),
    }
    let replaced = std::fs::read(&path).expect("cache");
    assert_eq!(CacheHeader::parse(&replaced), Ok(header));

    // So is a file from another driver (same layout, another pipelineCacheUUID).
    let mut foreign = replaced.clone();
    foreign[16] ^= 0xff;
    std::fs::write(&path, &foreign).expect("write");
    match run().origin {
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
    let off = run();
    assert_eq!(off.origin, CacheOrigin::Off);
    assert_eq!(
        off.stats.pipelines, first.stats.pipelines,
        "off still creates through a cache"
    );
    assert!(!path.exists(), "off wrote a cache file");
}
