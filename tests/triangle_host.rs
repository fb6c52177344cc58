//! illum in a host it did not shape: `examples/triangle_host.rs`, written the way ash's own
//! examples are (window, swapchain, D16 standard-Z depth, memory found by hand, a coloured
//! triangle), on its own Xvfb server, with the validation layer and synchronisation validation in
//! the host's instance. The host draws its triangle and illum's scene in one dynamic-rendering
//! scope and presents; the screenshot (copied from the swapchain image before its present)
//! shows the triangle, and away from the triangle and from the scene's edges it is within 1 LSB
//! of illum's headless render. The host's illum lines, between its `// <illum>` markers, are
//! counted: at most 50, and the number the README states.

#![cfg(feature = "viewer")]

mod common;

#[path = "common/xvfb.rs"]
mod xvfb;

#[path = "../examples/triangle_host.rs"]
#[allow(dead_code)] // the example's `main` is not called here
mod triangle_host;

use std::path::Path;

use illum::output::quantize_image;
use illum::reference::render_reference_as;
use illum::scene::{OutputFormat, Scene};

/// Signed distances (pixels) of pixel `(x, y)`'s centre from the triangle's three edges, positive
/// inside.
fn edge_distances(x: u32, y: u32, width: u32, height: u32) -> [f64; 3] {
    let to_pixels = |[u, v]: [f32; 2]| {
        (
            (f64::from(u) + 1.0) * 0.5 * f64::from(width),
            (f64::from(v) + 1.0) * 0.5 * f64::from(height),
        )
    };
    let corners = triangle_host::TRIANGLE.map(to_pixels);
    let (px, py) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
    // The winding's sign, so that inside is positive whichever way the corners turn.
    let (a, b, c) = (corners[0], corners[1], corners[2]);
    let area = (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0);
    let sign = area.signum();
    let mut distances = [0.0; 3];
    for (k, distance) in distances.iter_mut().enumerate() {
        let (p, q) = (corners[k], corners[(k + 1) % 3]);
        let (ex, ey) = (q.0 - p.0, q.1 - p.1);
        *distance = sign * (ex * (py - p.1) - ey * (px - p.0)) / ex.hypot(ey);
    }
    distances
}

#[test]
fn a_third_party_host_draws_its_triangle_and_illums_scene_in_one_frame() {
    let server = xvfb::Xvfb::start();
    // The only test here that reads the environment; winit connects to $DISPLAY.
    std::env::set_var("DISPLAY", &server.display);
    std::env::set_var("WINIT_X11_SCALE_FACTOR", "1");
    std::env::remove_var("WAYLAND_DISPLAY");
    let mut scene =
        Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/showcase.toml"))
            .expect("examples/showcase.toml");
    scene.image.width = 320;
    scene.image.height = 240;
    scene.image.samples = 1;
    let run = triangle_host::run(&scene, 3).expect("the host runs");
    assert!(
        run.validation_messages.is_empty(),
        "validation messages: {:#?}",
        run.validation_messages
    );
    let (width, height) = (run.extent.width, run.extent.height);
    assert_eq!(
        (width, height),
        (320, 240),
        "the swapchain has the window's size"
    );

    let headless = common::render_validated(&scene, OutputFormat::Rgba8);
    let expected = quantize_image(&headless.rgba, OutputFormat::Rgba8);
    let edges = render_reference_as(&scene, OutputFormat::Rgba8).edge_mask();
    let triangle: Vec<u8> = triangle_host::TRIANGLE_COLOR
        .iter()
        .map(|&c| (c * 255.0).round() as u8)
        .collect();
    let (mut compared, mut worst, mut inside) = (0usize, 0u8, 0usize);
    for y in 0..height {
        for x in 0..width {
            let i = (y * width + x) as usize;
            let pixel = &run.screenshot[i * 4..i * 4 + 4];
            let distances = edge_distances(x, y, width, height);
            let nearest = distances.iter().copied().fold(f64::INFINITY, f64::min);
            if nearest >= 1.5 {
                // Well inside the triangle, drawn in front of everything.
                let off = (0..3)
                    .map(|c| pixel[c].abs_diff(triangle[c]))
                    .max()
                    .unwrap_or(0);
                assert!(off <= 1, "({x}, {y}) inside the triangle is {pixel:?}");
                inside += 1;
            } else if nearest < -1.5 && !edges[i] {
                let off = (0..4)
                    .map(|c| pixel[c].abs_diff(expected[i * 4 + c]))
                    .max()
                    .unwrap_or(0);
                worst = worst.max(off);
                compared += 1;
            }
        }
    }
    println!("{inside} triangle pixels, {compared} scene pixels compared, max {worst} LSB");
    assert!(inside > 1000, "only {inside} pixels of the triangle");
    assert!(
        compared * 2 > (width * height) as usize,
        "only {compared} pixels compared"
    );
    assert!(worst <= 1, "{worst} LSB from the headless render");
}

/// The lines a host adds for illum: those between `// <illum>` and `// </illum>` in the example,
/// blank lines and comments left out.
#[test]
fn the_host_integrates_illum_in_at_most_50_lines() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let source = std::fs::read_to_string(root.join("examples/triangle_host.rs")).expect("read");
    let mut inside = false;
    let mut lines = 0;
    let mut blocks = 0;
    for line in source.lines().map(str::trim) {
        match line {
            "// <illum>" => {
                assert!(!inside, "nested marker");
                inside = true;
                blocks += 1;
            }
            "// </illum>" => inside = false,
            _ if inside && !line.is_empty() && !line.starts_with("//") => lines += 1,
            _ => {}
        }
    }
    assert!(!inside, "an unclosed marker");
    assert!(blocks >= 3, "only {blocks} marked blocks");
    println!("{lines} lines in {blocks} blocks");
    assert!(lines <= 50, "{lines} integration lines");
    let readme = std::fs::read_to_string(root.join("README.md")).expect("README.md");
    let claim = format!("{lines} added lines");
    assert!(
        readme.contains(&claim),
        "the README does not say \"{claim}\" for examples/triangle_host.rs"
    );
}
