//! Frames in flight: several frames submitted before any is waited, sharing one pipeline and target,
//! come back in order and bit-identical to one-at-a-time renders, with zero validation messages
//! (synchronisation validation checks the reuse of the shared attachments across submissions).

mod common;

use common::scene;
use illum::gpu::{Context, ContextOptions};
use illum::render::{FrameQueue, Renderer};
use illum::scene::{OutputFormat, Scene};

fn orbit_scene(step: usize) -> String {
    let angle = step as f64 * 0.4;
    format!(
        "[image]\nwidth = 64\nheight = 48\n[camera]\neye = [{x}, 1, {z}]\n\
         [[objects]]\nmesh = \"sphere\"\n[[objects]]\nmesh = \"cube\"\ntranslate = [1.5, 0, 0]\nscale = 0.5\n\
         [[lights]]\ntype = \"point\"\nposition = [2, 2, 2]\n",
        x = 4.0 * angle.sin(),
        z = 4.0 * angle.cos()
    )
}

/// `count` steps of the orbit, named `{name}_{step}`.
fn orbit_scenes(name: &str, count: usize) -> Vec<Scene> {
    (0..count)
        .map(|i| scene(&format!("{name}_{i}"), &orbit_scene(i)))
        .collect()
}

/// A context under the validation layer with synchronisation validation.
fn validating_context() -> Context {
    Context::new(&ContextOptions {
        validation: true,
        device: None,
    })
    .expect("context")
}

#[test]
fn frames_in_flight_match_one_at_a_time_renders() {
    let scenes = orbit_scenes("queue", 7);
    let context = validating_context();
    let messages = context.validation_messages();
    let expected: Vec<_> = {
        let mut renderer = Renderer::new(&context).expect("renderer");
        scenes
            .iter()
            .map(|s| renderer.render(s, OutputFormat::Rgba8).expect("render"))
            .collect()
    };
    let mut finished = Vec::new();
    {
        let mut queue = FrameQueue::new(&context, 3).expect("queue");
        for (index, scene) in scenes.iter().enumerate() {
            if let Some(done) = queue.reclaim().expect("reclaim") {
                finished.push(done);
            }
            let prepared = queue
                .renderer()
                .prepare(scene, OutputFormat::Rgba8)
                .expect("prepare");
            queue.submit(prepared, index).expect("submit");
            assert!(queue.in_flight() <= 3);
        }
        finished.extend(queue.drain().expect("drain"));
    }
    drop(context);
    assert!(messages.instance_destroyed());
    assert_eq!(messages.count(), 0, "{:#?}", messages.texts());
    let order: Vec<usize> = finished.iter().map(|(i, _)| *i).collect();
    assert_eq!(order, (0..7).collect::<Vec<_>>());
    for (index, image) in finished {
        assert!(
            image == expected[index],
            "frame {index} differs from its one-at-a-time render"
        );
    }
}

/// A busy slot refuses a submission (and keeps its frame), and a queue dropped with frames still in
/// flight waits for them before their scenes and command buffers go: no validation message.
#[test]
fn a_queue_dropped_with_frames_in_flight_waits_for_them() {
    let scenes = orbit_scenes("queue_drop", 3);
    let context = validating_context();
    let messages = context.validation_messages();
    {
        let mut queue = FrameQueue::new(&context, 2).expect("queue");
        for (index, scene) in scenes.iter().take(2).enumerate() {
            let prepared = queue
                .renderer()
                .prepare(scene, OutputFormat::Rgba8)
                .expect("prepare");
            queue.submit(prepared, index).expect("submit");
        }
        assert_eq!(queue.in_flight(), 2);
        let prepared = queue
            .renderer()
            .prepare(&scenes[2], OutputFormat::Rgba8)
            .expect("prepare");
        assert!(queue.submit(prepared, 2).is_err(), "every slot is busy");
        assert_eq!(queue.in_flight(), 2);
        let (tag, size) = queue
            .reclaim_with(|_, width, height, _| (width, height))
            .expect("reclaim")
            .expect("the oldest frame");
        assert_eq!((tag, size), (0, (64, 48)));
        assert_eq!(queue.in_flight(), 1);
        // Dropped here with frame 1 still in flight.
    }
    drop(context);
    assert!(messages.instance_destroyed());
    assert_eq!(messages.count(), 0, "{:#?}", messages.texts());
}
