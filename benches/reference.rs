//! How fast the f64 reference is: `shade_gbuffer` over a 1024x1024 G-buffer with 1024 point and
//! spot lights (about 10^9 light evaluations), threaded over the machine's cores.
//! Run with `cargo bench --bench reference`; prints the median of 3 runs.

use std::time::Instant;

use glam::DVec3;
use illum::reference::shade_gbuffer;
use illum::scene::{
    Camera, Culling, DepthMode, ImageSettings, Light, LightKind, Material, Scene, Shading,
    ShadingModel, ShadingRate,
};

fn scene_with_lights(count: usize) -> Scene {
    let lights = (0..count)
        .map(|i| {
            let a = i as f64 * 0.618_033_988_7 * std::f64::consts::TAU;
            Light {
                kind: if i % 2 == 0 {
                    LightKind::Point
                } else {
                    LightKind::Spot
                },
                color: DVec3::splat(0.002),
                direction: DVec3::new(0.1, 0.0, -1.0).normalize(),
                position: DVec3::new(3.0 * a.cos(), 3.0 * a.sin(), 1.0 + (i % 7) as f64 * 0.1),
                attenuation: DVec3::new(1.0, 0.1, 0.05),
                cutoff_deg: 60.0,
                exponent: 4.0,
                range: None,
                inner_cutoff_deg: None,
            }
        })
        .collect();
    let mut material = Material::opengl_default("m");
    material.specular = DVec3::splat(0.5);
    material.shininess = 32.0;
    Scene {
        source: "bench.toml".into(),
        image: ImageSettings {
            width: 1024,
            height: 1024,
            format: None,
            samples: 1,
            background: DVec3::ZERO,
            outputs: illum::scene::Outputs::default(),
        },
        camera: Camera {
            eye: DVec3::new(0.0, 0.0, 5.0),
            target: DVec3::ZERO,
            up: DVec3::Y,
            fov_y_deg: 45.0,
            near: 0.1,
            far: None,
            depth: DepthMode::Reversed,
            depth_explicit: false,
            matrices: None,
        },
        shading: Shading {
            model: ShadingModel::BlinnPhong,
            rate: ShadingRate::Fragment,
            ambient: DVec3::splat(0.2),
            local_viewer: true,
        },
        culling: Culling::default(),
        materials: vec![material],
        meshes: Vec::new(),
        images: Vec::new(),
        objects: Vec::new(),
        lights,
        warnings: Vec::new(),
    }
}

fn main() {
    // `cargo bench` passes --bench; `cargo test --all-targets` runs this too, as a quick smoke run.
    let full = std::env::args().any(|a| a == "--bench");
    let (width, height, lights) = if full {
        (1024usize, 1024usize, 1024usize)
    } else {
        (64, 64, 16)
    };
    let scene = scene_with_lights(lights);
    // A camera-facing plane at eye z = -5 filling the image.
    let mut position = Vec::with_capacity(width * height * 4);
    let mut normal = Vec::with_capacity(width * height * 4);
    for y in 0..height {
        for x in 0..width {
            let (u, v) = (
                x as f32 / width as f32 * 4.0 - 2.0,
                2.0 - y as f32 / height as f32 * 4.0,
            );
            position.extend([u, v, -5.0, 1.0]);
            normal.extend([0.0, 0.0, 1.0, 0.0]);
        }
    }
    let mut times = Vec::new();
    let mut checksum = 0.0;
    for _ in 0..3 {
        let start = Instant::now();
        let colors = shade_gbuffer(&scene, &position, &normal);
        times.push(start.elapsed().as_secs_f64());
        checksum = colors.iter().flatten().map(|c| c.x).sum::<f64>();
    }
    times.sort_by(f64::total_cmp);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "shade_gbuffer {width}x{height}, {lights} lights, {cores} threads: median {:.2} s over 3 runs \
         ({:.1} ns per pixel-light; checksum {checksum:.3})",
        times[1],
        times[1] * 1e9 / (width * height * lights) as f64
    );
}
