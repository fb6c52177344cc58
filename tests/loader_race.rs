//! The Vulkan loader's device-list race (`src/gpu/loader_lock.rs`, the SIGSEGV of issue 13), made
//! to crash whenever it happens. One thread keeps an older validated context and has illum name
//! objects on it, over and over (every scene it prepares names its buffers and descriptor sets,
//! which makes the loader walk every instance's devices), while two threads create and drop newer
//! contexts (which add and free entries of those lists). glibc's `M_PERTURB` fills freed memory
//! with 0xA5 bytes, so a walk that reads a freed entry gets a wild pointer and faults at once,
//! where it would otherwise usually read stale values that still look valid.
//!
//! Without illum's lock around device creation and destruction (loader 1.3.239), the same workload
//! of raw object names crashed within 1 to 4 s in three runs out of three; with it, this test runs
//! its whole duration. One test function: `M_PERTURB` applies to the whole process.

use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use illum::gpu::{Context, ContextOptions};
use illum::render::Renderer;
use illum::scene::{OutputFormat, Scene};

/// How long the naming thread runs.
const DURATION: Duration = Duration::from_secs(8);
/// Threads creating and dropping contexts meanwhile.
const CHURNERS: usize = 2;

const SCENE: &str = r#"
[image]
width = 16
height = 16
[[objects]]
mesh = "sphere"
[[lights]]
type = "point"
position = [2, 2, 2]
"#;

fn validated() -> Context {
    Context::new(&ContextOptions {
        validation: true,
        device: None,
    })
    .expect("a Vulkan device with the validation layer")
}

#[test]
fn naming_objects_while_other_threads_create_and_destroy_devices_does_not_crash() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: mallopt only changes how glibc's allocator fills freed memory from now on.
        let set = unsafe { libc::mallopt(libc::M_PERTURB, 0xa5) };
        assert_eq!(set, 1, "mallopt(M_PERTURB) failed");
    }
    let scene = Scene::from_str(SCENE, Path::new("race.toml")).expect("valid scene");
    // The older instance: created before every churned one, so the loader's walks for it pass
    // through theirs first.
    let context = validated();
    let messages = context.validation_messages();
    let stop = AtomicBool::new(false);
    let cycles = AtomicU64::new(0);
    let mut prepared = 0u64;
    std::thread::scope(|s| {
        let churners: Vec<_> = (0..CHURNERS)
            .map(|_| {
                s.spawn(|| {
                    while !stop.load(Ordering::Relaxed) {
                        let churned = validated();
                        let churned_messages = churned.validation_messages();
                        drop(churned);
                        assert_eq!(
                            churned_messages.count(),
                            0,
                            "{:#?}",
                            churned_messages.texts()
                        );
                        cycles.fetch_add(1, Ordering::Relaxed);
                    }
                })
            })
            .collect();
        let mut renderer = Renderer::new(&context).expect("renderer");
        let start = Instant::now();
        while start.elapsed() < DURATION {
            drop(
                renderer
                    .prepare(&scene, OutputFormat::Rgba8)
                    .expect("prepare"),
            );
            prepared += 1;
        }
        stop.store(true, Ordering::Relaxed);
        for churner in churners {
            churner.join().expect("a churning thread panicked");
        }
    });
    drop(context);
    let cycles = cycles.load(Ordering::Relaxed);
    println!("{prepared} scenes prepared while {cycles} contexts were made and dropped");
    assert!(messages.instance_destroyed());
    assert_eq!(messages.count(), 0, "{:#?}", messages.texts());
    // The race had its chances: devices came and went while objects were named.
    assert!(
        cycles >= 4 && prepared >= 100,
        "{prepared} scenes, {cycles} contexts"
    );
}
