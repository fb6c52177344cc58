//! The culling model the GPU path and the f64 oracle share: the tile and block sizes, the default
//! bound, the scene's lights as the culling pass sees them ([`CullLights`], with each light's
//! intensity bound) and which of them can be culled at all. The bounds over a tile's volume and
//! the selection rule the GPU implements are the oracle's (`reference::culling`).

use glam::DVec3;

use super::constants::BLOCK_SHARE_LOG2;
use super::lights::{eye_lights, EyeLight};
use crate::scene::{LightKind, OutputFormat, Scene, ShadingModel};

pub use super::constants::{BLOCK_TILES, TILE_SIZE};

/// The share of epsilon the block stage may drop, `2^-BLOCK_SHARE_LOG2`; the tile stage gets what it
/// leaves.
pub const BLOCK_SHARE: f64 = 1.0 / (1u32 << BLOCK_SHARE_LOG2) as f64;

/// The default culling bound: half an 8-bit step of `format`, in linear output units
/// ([`OutputFormat::half_step`]).
pub fn default_epsilon(format: OutputFormat) -> f64 {
    format.half_step()
}

/// Per channel, the largest `k_d + k_s` over the materials the scene's objects use (`k_d` alone for
/// Lambert, which has no specular term): the most a light of unit colour and unit attenuation can
/// add to a channel, since `max(n.L, 0) <= 1` and the specular power is at most 1.
pub fn material_bound(scene: &Scene) -> DVec3 {
    let specular = scene.shading.model != ShadingModel::Lambert;
    scene
        .objects
        .iter()
        .flat_map(|o| o.part_materials.iter())
        .map(|&m| {
            let m = &scene.materials[m];
            m.diffuse + if specular { m.specular } else { DVec3::ZERO }
        })
        .fold(DVec3::ZERO, DVec3::max)
}

/// The light's largest channel weight `max_ch c_ch K_ch`: its contribution at most, before
/// attenuation and spot factor.
pub fn light_intensity(light: &EyeLight, material_bound: DVec3) -> f64 {
    (light.color * material_bound).max_element()
}

/// A point or spot light whose attenuation never decays (k_l = k_q = 0) and that has no `range` has
/// no range at any bound: it is never culled, like directional lights. A light with a `range` is
/// cut off exactly there, whatever its attenuation.
pub fn cullable(light: &EyeLight) -> bool {
    light.kind != LightKind::Directional
        && (light.range.is_some() || !(light.attenuation.y == 0.0 && light.attenuation.z == 0.0))
}

/// A scene's lights as the culling pass sees them: the non-directional lights in the light
/// buffer's order (`render::uniforms::pack_lights`: point lights, then spot lights, scene order
/// within each), so bit `j` of a tile's mask is the light buffer's entry `directional + j`.
#[derive(Debug, Clone)]
pub struct CullLights {
    /// Eye-space lights, directional ones left out.
    pub lights: Vec<EyeLight>,
    /// Index of each into `Scene::lights`.
    pub scene_index: Vec<usize>,
    /// [`light_intensity`] of each.
    pub intensity: Vec<f64>,
}

impl CullLights {
    /// The point and spot lights of `scene`.
    pub fn new(scene: &Scene) -> CullLights {
        let k = material_bound(scene);
        let mut out = CullLights {
            lights: Vec::new(),
            scene_index: Vec::new(),
            intensity: Vec::new(),
        };
        for (i, light) in eye_lights(scene).into_iter().enumerate() {
            if light.kind == LightKind::Directional {
                continue;
            }
            out.intensity.push(light_intensity(&light, k));
            out.lights.push(light);
            out.scene_index.push(i);
        }
        // pack_lights' stable sort by kind: a spot without a cone is a point light here too.
        let mut order: Vec<usize> = (0..out.lights.len()).collect();
        order.sort_by_key(|&i| out.lights[i].kind != LightKind::Point);
        CullLights {
            lights: order.iter().map(|&i| out.lights[i].clone()).collect(),
            scene_index: order.iter().map(|&i| out.scene_index[i]).collect(),
            intensity: order.iter().map(|&i| out.intensity[i]).collect(),
        }
    }

    /// How many can be culled at all (finite range).
    pub fn cullable_count(&self) -> usize {
        self.lights.iter().filter(|l| cullable(l)).count()
    }
}

/// Tiles across and down.
pub fn tile_counts(width: u32, height: u32) -> (u32, u32) {
    (width.div_ceil(TILE_SIZE), height.div_ceil(TILE_SIZE))
}

/// Blocks across and down ([`BLOCK_TILES`] x [`BLOCK_TILES`] tiles each).
pub fn block_counts(width: u32, height: u32) -> (u32, u32) {
    let (tiles_x, tiles_y) = tile_counts(width, height);
    (tiles_x.div_ceil(BLOCK_TILES), tiles_y.div_ceil(BLOCK_TILES))
}
