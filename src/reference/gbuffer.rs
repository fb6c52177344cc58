//! The exact reference at the points the GPU rasterised: the contract's equation in f64 at each
//! G-buffer pixel's f32 eye-space position and shading normal. Against it, a per-fragment render
//! shows pure arithmetic error (f32 against f64 at the same point), and a cheaper variant (per-vertex
//! shading, fp16) shows its model error against per-fragment truth. Threaded over rows: a
//! 1024x1024 G-buffer with 1024 lights is about 10^9 light evaluations.

use glam::{DVec2, DVec3, DVec4};

use super::surface::{at_pixel, SceneSamples, SurfacePixel};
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

/// The textured G-buffer's surface attachments (RGBA f32 per pixel, as
/// `crate::render::GBufferSurface` holds them) and the image width.
#[derive(Clone, Copy)]
pub struct SurfaceBuffers<'a> {
    /// Pixels per row.
    pub width: usize,
    /// UV channels 0 (xy) and 1 (zw).
    pub uv: &'a [f32],
    /// The vertex colour.
    pub color: &'a [f32],
    /// The eye-space tangent and the bitangent's sign.
    pub tangent: &'a [f32],
}

/// [`shade_gbuffer`] for a textured scene: each pixel's material sampled in f64 at its UVs
/// (`surface`), with the level of detail from the UV differences to the pixel's 2x2-quad
/// neighbours (the rasteriser's derivatives), and its normal perturbed by the normal map. An image
/// that cannot be decoded is an error naming it.
pub fn shade_textured_gbuffer(
    scene: &Scene,
    position: &[f32],
    normal_material: &[f32],
    buffers: &SurfaceBuffers,
) -> Result<Vec<Option<DVec3>>, String> {
    let samples = SceneSamples::new(scene)?;
    let lights = eye_lights(scene);
    let pixels = position.len() / 4;
    let width = buffers.width.max(1);
    let covered = |i: usize| position.get(i * 4 + 3).is_some_and(|w| *w != 0.0);
    let uv = |i: usize| {
        let u = &buffers.uv[i * 4..i * 4 + 4];
        [
            DVec2::new(u[0].into(), u[1].into()),
            DVec2::new(u[2].into(), u[3].into()),
        ]
    };
    // The quad partner along x (x ^ 1) or y (y ^ 1), else the other neighbour, else none.
    let derivative = |i: usize, along_x: bool| -> [DVec2; 2] {
        let (x, y) = (i % width, i / width);
        let height = pixels / width;
        let (quad, other) = if along_x {
            (
                (x ^ 1, y),
                (if x % 2 == 0 { x.wrapping_sub(1) } else { x + 1 }, y),
            )
        } else {
            (
                (x, y ^ 1),
                (x, if y % 2 == 0 { y.wrapping_sub(1) } else { y + 1 }),
            )
        };
        for (px, py) in [quad, other] {
            if px < width && py < height && covered(py * width + px) {
                let j = py * width + px;
                let (a, b) = if (along_x && px > x) || (!along_x && py > y) {
                    (uv(j), uv(i))
                } else {
                    (uv(i), uv(j))
                };
                return [a[0] - b[0], a[1] - b[1]];
            }
        }
        [DVec2::ZERO; 2]
    };
    let mut out = vec![None; pixels];
    for (i, value) in out.iter_mut().enumerate() {
        if !covered(i) {
            continue;
        }
        let p = DVec3::new(
            position[i * 4].into(),
            position[i * 4 + 1].into(),
            position[i * 4 + 2].into(),
        );
        let nm = &normal_material[i * 4..i * 4 + 4];
        let n = DVec3::new(nm[0].into(), nm[1].into(), nm[2].into());
        let n = if n == DVec3::ZERO { n } else { n.normalize() };
        let Some(material) = scene.materials.get(nm[3].round() as usize) else {
            continue;
        };
        let (dx, dy) = (derivative(i, true), derivative(i, false));
        let c = &buffers.color[i * 4..i * 4 + 4];
        let t = &buffers.tangent[i * 4..i * 4 + 4];
        let pixel = SurfacePixel {
            normal: n,
            back: position[i * 4 + 3] == 2.0,
            uv: uv(i),
            derivatives: [[dx[0], dy[0]], [dx[1], dy[1]]],
            color: DVec4::new(c[0].into(), c[1].into(), c[2].into(), c[3].into()),
            tangent: DVec4::new(t[0].into(), t[1].into(), t[2].into(), t[3].into()),
        };
        let (plain, normal) = at_pixel(material, &samples, &pixel);
        *value = Some(shade(p, normal, &plain, &lights, &scene.shading));
    }
    Ok(out)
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
