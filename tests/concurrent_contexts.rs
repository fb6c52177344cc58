//! Contexts made and dropped on several threads at once, as the test harness runs GPU tests: each
//! thread creates its own validated instance and device, renders, and tears everything down, again
//! and again, overlapping the other threads' instance and device creation and destruction (the
//! loader, the validation layer and lavapipe are process-wide). Every cycle must report no
//! validation message and leave every object destroyed, and every render must be the same image,
//! byte for byte.
//!
//! `ILLUM_CONCURRENT_CYCLES` sets the cycles per thread (default 6), for soaking
//! (`scripts/soak.sh concurrent_contexts`).

use std::path::Path;

use illum::gpu::{Context, ContextOptions};
use illum::render::Renderer;
use illum::scene::{OutputFormat, Scene};

const THREADS: usize = 4;

const SCENE: &str = r#"
[image]
width = 32
height = 32
[[objects]]
mesh = "sphere"
[[lights]]
type = "point"
position = [2, 2, 2]
"#;

/// One whole context life: instance, device, renderer, one frame, teardown.
fn cycle(scene: &Scene) -> Vec<f32> {
    let context = Context::new(&ContextOptions {
        validation: true,
        device: None,
    })
    .expect("a Vulkan device with the validation layer");
    let messages = context.validation_messages();
    let image = Renderer::new(&context)
        .expect("renderer")
        .render(scene, OutputFormat::Rgba8)
        .expect("render");
    drop(context);
    assert!(
        messages.instance_destroyed(),
        "a GPU object outlived its context"
    );
    assert_eq!(messages.count(), 0, "validation: {:#?}", messages.texts());
    image.rgba
}

#[test]
fn contexts_made_and_dropped_on_several_threads_at_once_render_the_same_image() {
    let cycles: usize = match std::env::var("ILLUM_CONCURRENT_CYCLES") {
        Ok(v) => v
            .parse()
            .unwrap_or_else(|_| panic!("ILLUM_CONCURRENT_CYCLES={v:?} is not a number")),
        Err(_) => 6,
    };
    let scene = Scene::from_str(SCENE, Path::new("concurrent.toml")).expect("valid scene");
    let expected = cycle(&scene);
    assert!(expected.iter().any(|&v| v > 0.1), "the sphere is lit");
    std::thread::scope(|s| {
        let threads: Vec<_> = (0..THREADS)
            .map(|_| {
                s.spawn(|| {
                    for i in 0..cycles {
                        assert!(
                            cycle(&scene) == expected,
                            "cycle {i} rendered another image"
                        );
                    }
                })
            })
            .collect();
        for thread in threads {
            thread.join().expect("a rendering thread panicked");
        }
    });
}
