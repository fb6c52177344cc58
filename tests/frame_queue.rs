//! Frames in flight: several frames submitted before any is waited, sharing one pipeline and target,
//! come back in order and bit-identical to one-at-a-time renders, with zero validation messages
//! (synchronisation validation checks the reuse of the shared attachments across submissions).

mod common;

use common::scene;
use illum::gpu::{Context, ContextOptions};
use illum::render::{FrameQueue, Renderer};
use illum::scene::OutputFormat;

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

#[test]
fn frames_in_flight_match_one_at_a_time_renders() {
    let scenes: Vec<_> = (0..7)
        .map(|i| scene(&format!("queue_{i}"), &orbit_scene(i)))
        .collect();
    let context = Context::new(&ContextOptions {
        validation: true,
        device: None,
    })
    .expect("context");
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
