//! Error-bounded light culling in f64: the bounds that `docs/culling.md` proves, and the per-tile
//! selection rule that `shaders/cull_lights.comp` implements in f32 with safety margins. Tests and
//! measurements use these functions as the truth the GPU binning is checked against.
//!
//! A point or spot light's contribution to one colour channel at a surface point is
//! `att(d) * spot * c_ch * (k_d,ch * max(n.L, 0) + k_s,ch * [n.L > 0] * spec)` with `spec <= 1`, so it
//! is at most `att(d) * spot * c_ch * K_ch` with `K_ch = max over materials of (k_d,ch + k_s,ch)`
//! ([`material_bound`]). Over a tile's eye-space volume, `att` is largest at the volume's smallest
//! distance to the light and `spot` at its smallest angle to the cone's axis ([`TileVolume`]). A tile
//! drops its weakest lights while the sum of their bounds stays within epsilon ([`select`]). The
//! GPU does it in two stages ([`select_two_level`]): a block of tiles first drops lights within a
//! share of epsilon by their bounds over the whole block, then each tile spends what is left on the
//! block's survivors.

use glam::{DMat4, DVec3, DVec4};

use super::EyeLight;
use crate::scene::{LightKind, Scene};
pub use crate::shading::culling::{
    block_counts, cullable, default_epsilon, light_intensity, material_bound, tile_counts,
    CullLights, BLOCK_SHARE, BLOCK_TILES, TILE_SIZE,
};

/// OpenGL's attenuation 1 / (k_c + k_l d + k_q d^2); decreasing in d for non-negative k.
pub fn attenuation(k: DVec3, d: f64) -> f64 {
    1.0 / (k.x + k.y * d + k.z * d * d)
}

/// The distance beyond which `att(d) * intensity <= bound`, the light's range at `bound`
/// (infinite for a light that is not [`cullable`]), and at most its `range`, where it is cut off.
/// Solves k_q d^2 + k_l d + k_c = intensity / bound.
pub fn range(light: &EyeLight, intensity: f64, bound: f64) -> f64 {
    let cut_off = light.range.unwrap_or(f64::INFINITY);
    attenuation_range(light, intensity, bound).min(cut_off)
}

/// [`range`] from the attenuation alone.
fn attenuation_range(light: &EyeLight, intensity: f64, bound: f64) -> f64 {
    if light.kind == LightKind::Directional
        || (light.attenuation.y == 0.0 && light.attenuation.z == 0.0)
    {
        return f64::INFINITY;
    }
    if bound <= 0.0 {
        return f64::INFINITY;
    }
    let k = light.attenuation;
    let c = k.x - intensity / bound;
    if c >= 0.0 {
        return 0.0;
    }
    if k.z == 0.0 {
        return -c / k.y;
    }
    // The positive root, in the form that does not cancel.
    2.0 * -c / (k.y + (k.y * k.y - 4.0 * k.z * c).sqrt())
}

/// A conservative eye-space volume of a tile: the axis-aligned box and a bounding sphere of the 8
/// corners of its frustum segment between two depths. Every point of the segment lies in both.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TileVolume {
    /// Box corner with the smallest coordinates.
    pub lo: DVec3,
    /// Box corner with the largest coordinates.
    pub hi: DVec3,
    /// Sphere centre (the corners' centroid).
    pub centre: DVec3,
    /// Sphere radius (the farthest corner).
    pub radius: f64,
}

impl TileVolume {
    /// The volume around `corners` (the frustum segment is their convex hull).
    pub fn from_corners(corners: &[DVec3; 8]) -> TileVolume {
        let lo = corners.iter().copied().fold(DVec3::INFINITY, DVec3::min);
        let hi = corners
            .iter()
            .copied()
            .fold(DVec3::NEG_INFINITY, DVec3::max);
        let centre = corners.iter().copied().sum::<DVec3>() / 8.0;
        let radius = corners
            .iter()
            .map(|c| c.distance(centre))
            .fold(0.0, f64::max);
        TileVolume {
            lo,
            hi,
            centre,
            radius,
        }
    }

    /// The frustum segment of the screen rectangle `[x0, x1] x [y0, y1]` (NDC) between depths `z0`
    /// and `z1` (framebuffer depth), unprojected with `inverse_projection`; `None` where a corner
    /// does not unproject to a finite point in front of the camera.
    pub fn from_depths(
        inverse_projection: &DMat4,
        ndc: [f64; 4],
        z0: f64,
        z1: f64,
    ) -> Option<TileVolume> {
        let [x0, x1, y0, y1] = ndc;
        let mut corners = [DVec3::ZERO; 8];
        for (i, corner) in corners.iter_mut().enumerate() {
            let x = if i & 1 == 0 { x0 } else { x1 };
            let y = if i & 2 == 0 { y0 } else { y1 };
            let z = if i & 4 == 0 { z0 } else { z1 };
            let eye = *inverse_projection * DVec4::new(x, y, z, 1.0);
            if eye.w.is_nan() || eye.w <= 0.0 {
                return None;
            }
            *corner = eye.truncate() / eye.w;
            if !corner.is_finite() {
                return None;
            }
        }
        Some(TileVolume::from_corners(&corners))
    }

    /// A lower bound on the distance from `p` to any point of the volume: the larger of the
    /// distances to the box and to the sphere.
    pub fn distance(&self, p: DVec3) -> f64 {
        let outside = (self.lo - p).max(p - self.hi).max(DVec3::ZERO);
        let to_sphere = (p.distance(self.centre) - self.radius).max(0.0);
        outside.length().max(to_sphere)
    }

    /// An upper bound on `t = dot(unit(q - apex), axis)` over the points q of the sphere: the
    /// cosine of the smallest angle between the axis and a ray from the apex into the sphere.
    pub fn max_cos_to_axis(&self, apex: DVec3, axis: DVec3) -> f64 {
        let v = self.centre - apex;
        let l = v.length();
        if l <= self.radius {
            return 1.0;
        }
        let cos_theta = v.dot(axis) / l;
        // The sine from the cross product keeps its accuracy near the axis.
        let sin_theta = v.cross(axis).length() / l;
        let sin_alpha = self.radius / l;
        let cos_alpha = (1.0 - sin_alpha * sin_alpha).max(0.0).sqrt();
        // theta <= alpha: the axis passes through the sphere.
        if sin_theta * cos_alpha <= cos_theta * sin_alpha && cos_theta >= 0.0 {
            return 1.0;
        }
        // cos(theta - alpha), with theta - alpha in (0, pi].
        (cos_theta * cos_alpha + sin_theta * sin_alpha).min(1.0)
    }
}

/// One light's bound over one tile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LightBound {
    /// The light cannot reach the tile (outside the spot cone everywhere): it adds exactly 0.
    Zero,
    /// Never culled: infinite range (or a directional light).
    Always,
    /// At most this much in any channel at any point of the tile.
    At(f64),
}

/// The bound of `light` (with [`light_intensity`] `intensity`) over `volume`:
/// `att(d_min) * window(d_min) * max(t)^exponent * intensity`, or [`LightBound::Zero`] when the
/// cone misses or the volume lies at or beyond the light's `range` (where the window is exactly 0).
/// The smooth cone's factor is at most 1 and is left out of the bound.
pub fn light_bound(light: &EyeLight, intensity: f64, volume: &TileVolume) -> LightBound {
    if !cullable(light) {
        return LightBound::Always;
    }
    let d = volume.distance(light.position);
    let mut window = 1.0;
    if let Some(range) = light.range {
        if d >= range {
            return LightBound::Zero;
        }
        window = super::shading::range_window(d, range);
    }
    let mut spot = 1.0;
    if let (LightKind::Spot, Some(cos_cutoff)) = (light.kind, light.cos_cutoff) {
        let t_max = volume.max_cos_to_axis(light.position, light.direction);
        if t_max < cos_cutoff {
            return LightBound::Zero;
        }
        spot = super::shading::power_gl(t_max.max(0.0), light.exponent);
    }
    LightBound::At(attenuation(light.attenuation, d) * window * spot * intensity)
}

/// What one tile keeps.
#[derive(Debug, Clone, PartialEq)]
pub struct Selection {
    /// Indices (into the bounds given to [`select`]) of the lights the tile's fragments evaluate.
    pub kept: Vec<usize>,
    /// Lights that add exactly 0 ([`LightBound::Zero`]).
    pub zero: usize,
    /// The sum of the dropped lights' bounds: at most epsilon.
    pub dropped_bound: f64,
}

/// The per-tile rule: drop every light whose bound is at most `tau`, for the largest `tau` at which
/// the dropped bounds sum to at most `epsilon`. Dropping the smallest bounds first drops the most
/// lights any subset within the budget can (exchange argument, `docs/culling.md`); lights with equal
/// bounds go together. Exact zeros are always dropped and cost nothing.
pub fn select(bounds: &[LightBound], epsilon: f64) -> Selection {
    let mut candidates: Vec<(f64, usize)> = bounds
        .iter()
        .enumerate()
        .filter_map(|(i, b)| match b {
            LightBound::At(b) if *b <= epsilon => Some((*b, i)),
            _ => None,
        })
        .collect();
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut dropped = vec![false; bounds.len()];
    let mut sum = 0.0;
    let mut i = 0;
    while i < candidates.len() {
        // The group of equal bounds starting at i.
        let mut j = i;
        let mut group = 0.0;
        while j < candidates.len() && candidates[j].0 == candidates[i].0 {
            group += candidates[j].0;
            j += 1;
        }
        if sum + group > epsilon {
            break;
        }
        sum += group;
        for c in &candidates[i..j] {
            dropped[c.1] = true;
        }
        i = j;
    }
    finish(bounds, &dropped, sum)
}

/// The crude split for comparison: every light gets the range at `epsilon / n` (`n` cullable
/// lights), so a tile keeps each light whose bound exceeds `epsilon / n`.
pub fn select_crude(bounds: &[LightBound], epsilon: f64, n: usize) -> Selection {
    let share = epsilon / n.max(1) as f64;
    let dropped: Vec<bool> = bounds
        .iter()
        .map(|b| matches!(b, LightBound::At(b) if *b <= share))
        .collect();
    let sum = bounds
        .iter()
        .zip(&dropped)
        .filter_map(|(b, &d)| match b {
            LightBound::At(b) if d => Some(*b),
            _ => None,
        })
        .sum();
    finish(bounds, &dropped, sum)
}

/// The two-stage rule of the GPU pass, in f64: the block drops by [`select`] over its bounds
/// `block` within `epsilon * BLOCK_SHARE`; the tile then applies [`select`] to the survivors'
/// bounds over the tile (`tile`, same indices) within what the block left. Every dropped light's
/// contribution at any pixel of the tile is at most its block bound (block stage) or its tile bound
/// (tile stage), so the dropped sum is at most epsilon; `dropped_bound` is that sum.
pub fn select_two_level(block: &[LightBound], tile: &[LightBound], epsilon: f64) -> Selection {
    let first = select(block, epsilon * BLOCK_SHARE);
    let survivors: Vec<LightBound> = first.kept.iter().map(|&j| tile[j]).collect();
    let second = select(&survivors, epsilon - first.dropped_bound);
    let kept: Vec<usize> = second.kept.iter().map(|&k| first.kept[k]).collect();
    let zero = tile.iter().filter(|b| **b == LightBound::Zero).count();
    Selection {
        kept,
        zero,
        dropped_bound: first.dropped_bound + second.dropped_bound,
    }
}

fn finish(bounds: &[LightBound], dropped: &[bool], dropped_bound: f64) -> Selection {
    let kept = bounds
        .iter()
        .enumerate()
        .filter(|(i, b)| **b != LightBound::Zero && !dropped[*i])
        .map(|(i, _)| i)
        .collect();
    let zero = bounds.iter().filter(|b| **b == LightBound::Zero).count();
    Selection {
        kept,
        zero,
        dropped_bound,
    }
}

/// Tile `(tx, ty)`'s rectangle in NDC, `[x0, x1, y0, y1]`, for an image of `width` x `height`.
pub fn tile_ndc(tx: u32, ty: u32, width: u32, height: u32) -> [f64; 4] {
    let edge = |p: u32, size: u32| 2.0 * f64::from(p.min(size)) / f64::from(size) - 1.0;
    [
        edge(tx * TILE_SIZE, width),
        edge((tx + 1) * TILE_SIZE, width),
        edge(ty * TILE_SIZE, height),
        edge((ty + 1) * TILE_SIZE, height),
    ]
}

/// A tile's depth bounds over the covered pixels of `depth` (row-major, `width` wide): pixels equal
/// to `clear` are background. `None` for a tile with no surface.
pub fn tile_depth_bounds(
    depth: &[f32],
    width: u32,
    height: u32,
    tx: u32,
    ty: u32,
    clear: f32,
) -> Option<(f32, f32)> {
    let mut bounds: Option<(f32, f32)> = None;
    for y in ty * TILE_SIZE..((ty + 1) * TILE_SIZE).min(height) {
        for x in tx * TILE_SIZE..((tx + 1) * TILE_SIZE).min(width) {
            let d = depth[(y * width + x) as usize];
            if d == clear {
                continue;
            }
            bounds = Some(match bounds {
                None => (d, d),
                Some((lo, hi)) => (lo.min(d), hi.max(d)),
            });
        }
    }
    bounds
}

/// The block of tile `(tx, ty)`, row-major.
pub fn block_of(tx: u32, ty: u32, width: u32, height: u32) -> usize {
    let blocks_x = block_counts(width, height).0;
    ((ty / BLOCK_TILES) * blocks_x + tx / BLOCK_TILES) as usize
}

/// Every block's light bounds for `scene` over `depth` (as [`tile_bounds`], over the frustum
/// segment of the block's pixels between the depth bounds of all its tiles), row-major by block.
pub fn block_bounds(
    scene: &Scene,
    lights: &CullLights,
    depth: &[f32],
    clear: f32,
) -> Vec<Option<Vec<LightBound>>> {
    let (width, height) = (scene.image.width, scene.image.height);
    let (blocks_x, blocks_y) = block_counts(width, height);
    let (tiles_x, tiles_y) = tile_counts(width, height);
    let inverse = scene.camera.projection(scene.aspect()).inverse();
    let mut out = Vec::with_capacity((blocks_x * blocks_y) as usize);
    for by in 0..blocks_y {
        for bx in 0..blocks_x {
            let mut bounds: Option<(f32, f32)> = None;
            for ty in by * BLOCK_TILES..((by + 1) * BLOCK_TILES).min(tiles_y) {
                for tx in bx * BLOCK_TILES..((bx + 1) * BLOCK_TILES).min(tiles_x) {
                    if let Some((lo, hi)) = tile_depth_bounds(depth, width, height, tx, ty, clear) {
                        bounds = Some(match bounds {
                            None => (lo, hi),
                            Some((a, b)) => (a.min(lo), b.max(hi)),
                        });
                    }
                }
            }
            let Some((z0, z1)) = bounds else {
                out.push(None);
                continue;
            };
            let t0 = tile_ndc(bx * BLOCK_TILES, by * BLOCK_TILES, width, height);
            let t1 = tile_ndc(
                (bx + 1) * BLOCK_TILES - 1,
                (by + 1) * BLOCK_TILES - 1,
                width,
                height,
            );
            let ndc = [t0[0], t1[1], t0[2], t1[3]];
            let volume = TileVolume::from_depths(&inverse, ndc, f64::from(z0), f64::from(z1));
            out.push(Some(bounds_over(lights, volume)));
        }
    }
    out
}

/// Each light's bound over `volume`, or [`LightBound::Always`] for all without a volume.
fn bounds_over(lights: &CullLights, volume: Option<TileVolume>) -> Vec<LightBound> {
    match volume {
        Some(volume) => lights
            .lights
            .iter()
            .zip(&lights.intensity)
            .map(|(l, &i)| light_bound(l, i, &volume))
            .collect(),
        None => vec![LightBound::Always; lights.lights.len()],
    }
}

/// Every tile's light bounds for `scene` over the depth image `depth` (what the depth pre-pass
/// leaves; `clear` marks background), row-major by tile. A tile without surface gets no bounds
/// (`None`): it shades nothing.
pub fn tile_bounds(
    scene: &Scene,
    lights: &CullLights,
    depth: &[f32],
    clear: f32,
) -> Vec<Option<Vec<LightBound>>> {
    let (width, height) = (scene.image.width, scene.image.height);
    let (tiles_x, tiles_y) = tile_counts(width, height);
    let inverse = scene.camera.projection(scene.aspect()).inverse();
    let mut out = Vec::with_capacity((tiles_x * tiles_y) as usize);
    for ty in 0..tiles_y {
        for tx in 0..tiles_x {
            let Some((z0, z1)) = tile_depth_bounds(depth, width, height, tx, ty, clear) else {
                out.push(None);
                continue;
            };
            let ndc = tile_ndc(tx, ty, width, height);
            let volume = TileVolume::from_depths(&inverse, ndc, f64::from(z0), f64::from(z1));
            out.push(Some(bounds_over(lights, volume)));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(position: DVec3, attenuation: DVec3) -> EyeLight {
        EyeLight {
            kind: LightKind::Point,
            color: DVec3::ONE,
            position,
            direction: DVec3::NEG_Z,
            attenuation,
            cos_cutoff: None,
            exponent: 0.0,
            range: None,
            cos_inner: None,
        }
    }

    #[test]
    fn range_is_where_the_bound_is_reached() {
        for k in [
            DVec3::new(1.0, 0.5, 0.25),
            DVec3::new(1.0, 0.0, 2.0),
            DVec3::new(0.5, 3.0, 0.0),
        ] {
            let light = point(DVec3::ZERO, k);
            let r = range(&light, 2.0, 1e-3);
            assert!(
                (attenuation(k, r) * 2.0 - 1e-3).abs() < 1e-15,
                "{k}: r = {r}"
            );
        }
        assert_eq!(
            range(&point(DVec3::ZERO, DVec3::X), 1.0, 1e-3),
            f64::INFINITY
        );
    }

    /// The box [lo, hi] as a tile volume.
    fn cube_volume(lo: DVec3, hi: DVec3) -> TileVolume {
        let corners: [DVec3; 8] = std::array::from_fn(|i| {
            DVec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            )
        });
        TileVolume::from_corners(&corners)
    }

    #[test]
    fn a_range_makes_a_constant_light_cullable_and_cuts_its_bound_off() {
        let mut light = point(DVec3::ZERO, DVec3::X);
        assert!(!cullable(&light));
        assert_eq!(range(&light, 1.0, 1e-3), f64::INFINITY);
        light.range = Some(5.0);
        assert!(cullable(&light));
        assert_eq!(range(&light, 1.0, 1e-3), 5.0);
        // Beyond the range the light adds exactly 0; within it, the window at the nearest point.
        let far = cube_volume(DVec3::new(5.0, -1.0, -1.0), DVec3::new(7.0, 1.0, 1.0));
        assert_eq!(light_bound(&light, 2.0, &far), LightBound::Zero);
        let near = cube_volume(DVec3::new(2.5, -1.0, -1.0), DVec3::new(4.0, 1.0, 1.0));
        assert_eq!(
            light_bound(&light, 2.0, &near),
            LightBound::At(2.0 * (1.0 - 0.5f64.powi(4)))
        );
        // A decaying light keeps the shorter of its two ranges.
        let mut decaying = point(DVec3::ZERO, DVec3::new(1.0, 0.0, 1.0));
        let unbounded = range(&decaying, 2.0, 1e-3);
        decaying.range = Some(1e6);
        assert_eq!(range(&decaying, 2.0, 1e-3), unbounded);
        decaying.range = Some(3.0);
        assert_eq!(range(&decaying, 2.0, 1e-3), 3.0);
    }

    #[test]
    fn volume_distance_and_cone_are_lower_and_upper_bounds() {
        let corners = [
            DVec3::new(-1.0, -1.0, -5.0),
            DVec3::new(1.0, -1.0, -5.0),
            DVec3::new(-1.0, 1.0, -5.0),
            DVec3::new(1.0, 1.0, -5.0),
            DVec3::new(-2.0, -2.0, -10.0),
            DVec3::new(2.0, -2.0, -10.0),
            DVec3::new(-2.0, 2.0, -10.0),
            DVec3::new(2.0, 2.0, -10.0),
        ];
        let volume = TileVolume::from_corners(&corners);
        let apex = DVec3::new(20.0, 3.0, -1.0);
        let axis = (DVec3::new(0.0, 9.0, -7.5) - apex).normalize();
        let d = volume.distance(apex);
        let t = volume.max_cos_to_axis(apex, axis);
        // Sample the hull: every convex combination of two corners and their midpoints.
        for a in &corners {
            for b in &corners {
                for s in 0..=10 {
                    let q = a.lerp(*b, f64::from(s) / 10.0);
                    assert!(q.distance(apex) >= d - 1e-12);
                    assert!((q - apex).normalize().dot(axis) <= t + 1e-12);
                }
            }
        }
        assert!(d > 0.0 && t < 1.0);
    }

    #[test]
    fn select_drops_the_smallest_within_the_budget() {
        let b = |x| LightBound::At(x);
        let bounds = [
            b(0.3),
            LightBound::Zero,
            b(0.1),
            b(0.2),
            LightBound::Always,
            b(5.0),
            b(0.1),
        ];
        let s = select(&bounds, 0.45);
        // 0.1 + 0.1 + 0.2 = 0.4 <= 0.45; adding 0.3 would exceed.
        assert_eq!(s.kept, vec![0, 4, 5]);
        assert_eq!(s.zero, 1);
        assert!((s.dropped_bound - 0.4).abs() < 1e-15);
        // Equal bounds go together: 0.1 + 0.1 > 0.15, so neither.
        assert_eq!(select(&bounds, 0.15).kept, vec![0, 2, 3, 4, 5, 6]);
        // epsilon = 0: only exact zeros go.
        assert_eq!(select(&bounds, 0.0).kept, vec![0, 2, 3, 4, 5, 6]);
        // The crude split with n = 5: share 0.09, nothing below it.
        assert_eq!(select_crude(&bounds, 0.45, 5).kept, vec![0, 2, 3, 4, 5, 6]);
    }

    #[test]
    fn two_level_spends_what_the_block_leaves() {
        let b = |x| LightBound::At(x);
        // Over the block: lights 0 and 1 are weak, 2 strong, 3 misses the block.
        let block = [b(0.1), b(0.2), b(5.0), LightBound::Zero];
        // Over one tile of it: the strong light is weak here, and light 1 misses the tile.
        let tile = [b(0.05), LightBound::Zero, b(0.3), LightBound::Zero];
        // epsilon 0.5: the block may drop 0.25, so light 0 (0.1) goes and light 1 (0.2) would
        // exceed; the tile has 0.4 left and drops light 2 (0.3); light 1 is an exact zero there.
        let s = select_two_level(&block, &tile, 0.5);
        assert_eq!(s.kept, Vec::<usize>::new());
        assert!((s.dropped_bound - 0.4).abs() < 1e-15);
        assert_eq!(s.zero, 2);
        // With epsilon 0.35 the tile has 0.25 left: light 2 stays.
        assert_eq!(select_two_level(&block, &tile, 0.35).kept, vec![2]);
        // epsilon 0: only exact zeros go, at either stage.
        assert_eq!(select_two_level(&block, &tile, 0.0).kept, vec![0, 2]);
    }
}
