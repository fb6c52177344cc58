//! The culling pass's std430 mirrors (`CullLightStd430`, `TileStats`, `CullPush`), their packing
//! from the scene, and the sizes a pass is specialised for (`CullShape`).

use std::mem::{offset_of, size_of};

use bytemuck::{Pod, Zeroable};
use glam::DMat4;

use crate::scene::{DepthMode, LightKind, Scene};
use crate::shading::constants::{CULL_BINS, CULL_SHARED_SCALARS};
use crate::shading::culling::{tile_counts, CullLights};

/// Most light bounds a block holds for its threshold search, and most survivors it lists (8 KiB
/// of shared memory; less where the device's `maxComputeSharedMemorySize` needs it). Lights past
/// it are never dropped by the block stage; a block with more survivors keeps every light.
pub const MAX_HELD_LIGHTS: u32 = 2048;

/// Most words of all tile lists together (64 MiB; less where `maxTexelBufferElements` or
/// `maxStorageBufferRange` needs it). It sets each tile's list capacity; a tile that keeps more
/// keeps every light.
pub(super) const MAX_LIST_WORDS: u64 = 16 << 20;

/// `CullLight` (std430 element of `CullLightBlock`, `shaders/include/cull.glsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct CullLightStd430 {
    /// Eye-space position.
    pub position: [f32; 3],
    /// `max_ch c_ch K_ch`, rounded up to f32.
    pub intensity: f32,
    /// Eye-space unit vector, the way the light travels.
    pub direction: [f32; 3],
    /// Cone cosine, or -2 for a point light.
    pub cos_cutoff: f32,
    /// k_c, k_l, k_q.
    pub attenuation: [f32; 3],
    /// Spot cosine exponent.
    pub exponent: f32,
    /// The light's `range`, rounded up to f32 (beyond it the light adds exactly 0); 0: unbounded.
    pub range: f32,
    /// std430 padding.
    pub _pad0: [f32; 3],
}

/// `TileStats` (std430 element of `TileStatsBlock`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct TileStats {
    /// Lights in the tile's list (every cullable light when the list overflowed).
    pub kept: u32,
    /// Lights that cannot reach the tile (cone misses): exactly 0 there.
    pub zero: u32,
    /// f32 sum of the dropped lights' inflated bounds (at most epsilon).
    pub dropped_bound: f32,
    /// The tile stage's threshold: bounds at most this were dropped; -1 when none was,
    /// [`EMPTY_TILE`] for a tile without surface.
    pub tau: f32,
}

/// `TileStats::tau` of a tile that has no surface (and keeps nothing).
pub const EMPTY_TILE: f32 = -2.0;

/// `CullPush` push constants (std430).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct CullPush {
    /// Inverse projection, column-major, composed in f64.
    pub inverse_projection: [[f32; 4]; 4],
    /// Image width and height.
    pub extent: [u32; 2],
    /// Tiles across.
    pub tiles_x: u32,
    /// Entries of `CullLightBlock`.
    pub light_count: u32,
    /// The per-pixel budget.
    pub epsilon: f32,
    /// The depth clear value: background.
    pub clear_depth: f32,
    /// Tiles down.
    pub tiles_y: u32,
    /// Entries of a tile's list after its count word (the list buffer's size over the tiles).
    pub list_capacity: u32,
}

const _: () = {
    assert!(size_of::<CullLightStd430>() == 64);
    assert!(offset_of!(CullLightStd430, range) == 48);
    assert!(offset_of!(CullLightStd430, intensity) == 12);
    assert!(offset_of!(CullLightStd430, direction) == 16);
    assert!(offset_of!(CullLightStd430, cos_cutoff) == 28);
    assert!(offset_of!(CullLightStd430, attenuation) == 32);
    assert!(offset_of!(CullLightStd430, exponent) == 44);
    assert!(size_of::<TileStats>() == 16);
    assert!(size_of::<CullPush>() == 96);
    assert!(offset_of!(CullPush, extent) == 64);
    assert!(offset_of!(CullPush, epsilon) == 80);
    assert!(offset_of!(CullPush, clear_depth) == 84);
    assert!(offset_of!(CullPush, tiles_y) == 88);
    assert!(offset_of!(CullPush, list_capacity) == 92);
    assert!(size_of::<TileGridStd140>() == 16);
};

/// `TileGridBlock` (std140, set 1 binding 2 of `lit_tiled.frag`): where a view's tile grid lies in
/// the attachment and how its lists are laid out. Read at run time, so that one tiled lit pipeline
/// draws every image size and viewport offset.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct TileGridStd140 {
    /// The view's viewport offset in the attachment: its tile (0, 0) starts there.
    pub origin: [i32; 2],
    /// Tiles across.
    pub tiles_x: u32,
    /// Entries of a tile's list after its count word.
    pub list_capacity: u32,
}

/// The smallest f32 at least `x` (x >= 0 finite), so an f32 bound never falls below the f64 one.
pub(super) fn f32_up(x: f64) -> f32 {
    let r = x as f32;
    if f64::from(r) < x {
        f32::from_bits(r.to_bits() + 1)
    } else {
        r
    }
}

/// The culling pass's light buffer: the scene's point and spot lights in eye space, in order.
pub fn pack_cull_lights(lights: &CullLights) -> Vec<CullLightStd430> {
    lights
        .lights
        .iter()
        .zip(&lights.intensity)
        .map(|(light, &intensity)| CullLightStd430 {
            position: light.position.as_vec3().to_array(),
            intensity: f32_up(intensity),
            direction: light.direction.as_vec3().to_array(),
            cos_cutoff: match (light.kind, light.cos_cutoff) {
                (LightKind::Spot, Some(cos)) => cos as f32,
                _ => -2.0,
            },
            attenuation: light.attenuation.as_vec3().to_array(),
            exponent: light.exponent as f32,
            range: light.range.map_or(0.0, f32_up),
            _pad0: [0.0; 3],
        })
        .collect()
}

/// The depth value that means "no surface": the depth attachment's clear value.
pub fn clear_depth(depth: DepthMode) -> f32 {
    crate::render::lit_pass::depth_convention(depth).0
}

/// The push constants for `scene` with budget `epsilon` and lists of `list_capacity` entries.
pub fn pack_cull_push(
    scene: &Scene,
    light_count: usize,
    epsilon: f64,
    list_capacity: u32,
) -> CullPush {
    let (width, height) = (scene.image.width, scene.image.height);
    let inverse: DMat4 = scene.camera.projection(scene.aspect()).inverse();
    let (tiles_x, tiles_y) = tile_counts(width, height);
    CullPush {
        inverse_projection: inverse.as_mat4().to_cols_array_2d(),
        extent: [width, height],
        tiles_x,
        light_count: light_count as u32,
        epsilon: epsilon as f32,
        clear_depth: clear_depth(scene.camera.depth),
        tiles_y,
        list_capacity,
    }
}

/// The pass's specialisation constants (ids 0 and 1 of `cull_lights.comp`): they depend on the
/// light count only, never on the image size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct CullShape {
    /// Lights a block holds bins for, and most survivors it lists.
    pub(crate) held: u32,
    /// Words of a block's survivor mask: one bit per light.
    pub(crate) words: u32,
}

impl CullShape {
    /// The shape for `light_count` lights within the device's shared-memory limit.
    pub(crate) fn new(light_count: usize, max_shared_bytes: u32) -> CullShape {
        let count = light_count.max(1) as u32;
        let words = count.div_ceil(32);
        // s_work, s_mask, the bins and the scalars of cull_lights.comp, 4 bytes each (the counts
        // are shared.glsl's, from shading::constants).
        let room = (max_shared_bytes / 4).saturating_sub(words + CULL_BINS + CULL_SHARED_SCALARS);
        let held = count
            .div_ceil(256)
            .saturating_mul(256)
            .min(MAX_HELD_LIGHTS)
            .min(room / 256 * 256)
            .max(1);
        CullShape { held, words }
    }
}

/// Entries of each tile's list after its count word, for `light_count` lights over `tiles` tiles
/// within `max_list_words` words of lists (the device's buffer limits): a push constant of the
/// culling pass and a field of [`TileGridStd140`], since it depends on the image size.
pub(crate) fn list_capacity(light_count: usize, tiles: u64, max_list_words: u64) -> u32 {
    let count = light_count.max(1) as u32;
    let per_tile = (max_list_words.min(MAX_LIST_WORDS) / tiles.max(1)).max(2) - 1;
    u64::from(count).min(per_tile) as u32
}
