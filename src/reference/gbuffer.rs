//! The exact reference at the points the GPU rasterised: the contract's equation in f64 at each
//! G-buffer pixel's f32 eye-space position and shading normal. Against it, a per-fragment render
//! shows pure arithmetic error (f32 against f64 at the same point), and a cheaper variant (per-vertex
//! shading, fp16) shows its model error against per-fragment truth. Threaded over rows: a
//! 1024x1024 G-buffer with 1024 lights is about 10^9 light evaluations.

use glam::DVec3;

use super::{eye_lights, shade, EyeLight, ReferenceImage};
use crate::scene::{Material, Scene, Shading};

/// Per pixel, the f64 per-fragment colour at the G-buffer's point, or `None` where no surface
/// covers the pixel centre. `position` and `normal_material` are RGBA f32 per pixel as
/// [`crate::render::GBuffer`] holds them; `scene` gives the lights, materials and shading model.
pub fn shade_gbuffer(
    scene: &Scene,
    position: &[f32],
    normal_material: &[f32],
) -> Vec<Option<DVec3>> {
    let lights = eye_lights(scene);
    let pixels = position.len() / 4;
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(pixels.max(1));
    let chunk = pixels.div_ceil(threads.max(1)).max(1);
    let mut out = vec![None; pixels];
    std::thread::scope(|s| {
        for (index, slot) in out.chunks_mut(chunk).enumerate() {
            let (lights, materials, shading) = (&lights, &scene.materials, &scene.shading);
            s.spawn(move || {
                let first = index * chunk;
                for (offset, value) in slot.iter_mut().enumerate() {
                    let i = first + offset;
                    *value = shade_pixel(
                        &position[i * 4..i * 4 + 4],
                        &normal_material[i * 4..i * 4 + 4],
                        materials,
                        lights,
                        shading,
                    );
                }
            });
        }
    });
    out
}

fn shade_pixel(
    position: &[f32],
    normal_material: &[f32],
    materials: &[Material],
    lights: &[EyeLight],
    shading: &Shading,
) -> Option<DVec3> {
    if position[3] == 0.0 {
        return None;
    }
    let p = DVec3::new(position[0].into(), position[1].into(), position[2].into());
    let n = DVec3::new(
        normal_material[0].into(),
        normal_material[1].into(),
        normal_material[2].into(),
    );
    // The f32 normal is unit to f32 rounding; the equation wants it unit (or zero) exactly.
    let n = if n == DVec3::ZERO { n } else { n.normalize() };
    let material = materials.get(normal_material[3].round() as usize)?;
    Some(shade(p, n, material, lights, shading))
}

impl ReferenceImage {
    /// This image with its colours replaced by `truth` where `truth` has one (G-buffer pixels);
    /// the surfaces, and so the edge mask, stay those of the ray cast.
    pub fn with_colors(&self, truth: &[Option<DVec3>]) -> ReferenceImage {
        let mut image = self.clone();
        for (pixel, color) in image.pixels.iter_mut().zip(truth) {
            if let Some(color) = color {
                pixel.color = *color;
            }
        }
        image
    }
}
