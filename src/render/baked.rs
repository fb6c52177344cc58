//! Scene constants baked into a pipeline: the lights and the material of a scene drawn many times
//! as it is (`illum render`, `illum bench`), held as specialisation constants of its lit pipeline
//! instead of flat vertex outputs.
//!
//! On lavapipe every flat input costs per triangle: the rasteriser stores a plane equation (a0,
//! dadx, dady) for every fragment input of every triangle it bins, flat or not, and the vertex stage
//! writes each one per vertex. The cat of glmark2's scene carries seven flat `vec4`s (one light and
//! the material); as specialisation constants they cost nothing per triangle, and the compiler folds
//! them into the fragment code (docs/performance.md, "Baked scene constants"). The price is a
//! pipeline per scene *value* (and camera: the lights are in eye space), which is why it is a
//! choice ([`super::Constants::Baked`]) and not the default: a batch of many scenes or a live scene
//! whose lights move keeps one pipeline per scene shape, with flat inputs.
//!
//! The slots are exactly what lit.vert writes as flat outputs (`shaders/include/varyings.glsl`):
//! a light's four std140 texels, the position slot holding the unit halfway vector of a directional
//! light seen by an infinite viewer with Blinn-Phong; the material's base colour, k_d and k_s.

use super::specialization::{Specialization, DYNAMIC_COUNT};
use super::uniforms::{pack_lights, pack_material, LightStd140};
use crate::scene::{Scene, ShadingModel};
use crate::shading::constants::{
    BAKED_FIRST_ID, BAKED_LIGHTS, LIGHT_TEXELS, LIGHT_TEXEL_ATTENUATION, LIGHT_TEXEL_COLOR,
    LIGHT_TEXEL_DIRECTION, LIGHT_TEXEL_POSITION, MATERIAL_SLOTS,
};
use crate::shading::eye_lights;

const LIGHT_SLOTS: usize = (BAKED_LIGHTS * LIGHT_TEXELS) as usize;
const SLOTS: usize = LIGHT_SLOTS + MATERIAL_SLOTS as usize;

/// The baked constants of one scene as seen from its camera: `vec4` slots, kept as f32 bits so the
/// pipeline key compares and hashes them exactly.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) struct BakedConstants {
    bits: [[u32; 4]; SLOTS],
}

impl BakedConstants {
    /// `scene`'s constants for a per-fragment pipeline specialised as `specialization`, or `None`
    /// where they cannot be baked: shading per vertex, counts read at run time, more than
    /// `BAKED_LIGHTS` lights, or draws with different materials (one pipeline serves every draw).
    pub(crate) fn for_scene(
        scene: &Scene,
        specialization: &Specialization,
    ) -> Option<BakedConstants> {
        let l = &specialization.lights;
        let counts = [l.directional, l.point, l.spot];
        // A textured material's terms are per fragment: there is nothing to bake.
        if specialization.vertex_rate
            || counts.contains(&DYNAMIC_COUNT)
            || specialization.surface.textured
        {
            return None;
        }
        let total: u32 = counts.iter().sum();
        if total > BAKED_LIGHTS {
            return None;
        }
        // The materials the draws use: every object's part materials (render::draws makes a draw
        // per part).
        let mut used = scene
            .objects
            .iter()
            .flat_map(|o| o.part_materials.iter().copied());
        let material = used.next().unwrap_or(0);
        if used.any(|m| m != material) {
            return None;
        }
        let mut slots = [[0f32; 4]; SLOTS];
        let lights = eye_lights(scene);
        let packed = pack_lights(&lights);
        for (i, light) in packed.iter().enumerate().take(total as usize) {
            let base = i * LIGHT_TEXELS as usize;
            let halfway = !scene.shading.local_viewer
                && scene.shading.model == ShadingModel::BlinnPhong
                && (i as u32) < l.directional;
            let (first, color) = if halfway {
                halfway_slot(light)
            } else {
                (light.position, light.color)
            };
            slots[base + LIGHT_TEXEL_POSITION as usize] = with_w(first, light.range);
            slots[base + LIGHT_TEXEL_DIRECTION as usize] =
                with_w(light.direction, light.spot_cos_cutoff);
            slots[base + LIGHT_TEXEL_COLOR as usize] = with_w(color, light.spot_exponent);
            if (i as u32) >= l.directional {
                slots[base + LIGHT_TEXEL_ATTENUATION as usize] =
                    with_w(light.attenuation, light.spot_cos_inner);
            }
        }
        // lit.vert's material_terms: base = k_a * global ambient (+ emission where a material has
        // it), in f32 as the vertex stage computes it.
        if let Some(m) = scene.materials.get(material) {
            let m = pack_material(m);
            let global = scene.shading.ambient.as_vec3().to_array();
            let base: [f32; 3] = std::array::from_fn(|c| {
                let ambient = m.ambient[c] * global[c];
                if l.emission {
                    ambient + m.emission[c]
                } else {
                    ambient
                }
            });
            slots[LIGHT_SLOTS] = with_w(base, m.shininess);
            slots[LIGHT_SLOTS + 1] = with_w(m.diffuse, material as f32);
            slots[LIGHT_SLOTS + 2] = with_w(m.specular, 0.0);
        }
        Some(BakedConstants {
            bits: slots.map(|slot| slot.map(f32::to_bits)),
        })
    }

    /// `(constant_id, f32 bits)` of every baked constant (`baked.glsl`'s `BAKED_k`).
    pub(crate) fn constants(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        (BAKED_FIRST_ID..).zip(self.bits.iter().flatten().copied())
    }
}

fn with_w(xyz: [f32; 3], w: f32) -> [f32; 4] {
    [xyz[0], xyz[1], xyz[2], w]
}

/// lit.vert's halfway slot of a directional light for an infinite viewer: H = normalize(-d + e)
/// with e = +Z, and the colour zeroed where there is none (L = -e), in f32.
fn halfway_slot(light: &LightStd140) -> ([f32; 3], [f32; 3]) {
    let d = light.direction;
    let halfway = [-d[0], -d[1], -d[2] + 1.0];
    let h2 = halfway[0] * halfway[0] + halfway[1] * halfway[1] + halfway[2] * halfway[2];
    if h2 != 0.0 {
        let inv = 1.0 / h2.sqrt();
        (halfway.map(|h| h * inv), light.color)
    } else {
        ([0.0; 3], [0.0; 3])
    }
}
