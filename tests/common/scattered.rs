//! The scene of the culling tests and bench (`tests/culling.rs`, `benches/culling.rs`, the culled
//! frames of `tests/embed.rs`): a ground plane and a sphere, and point and spot lights from one
//! generator, so all of them run the same scene. Included with `#[path]` by each (a bench cannot
//! use the test harness's `common` module).

use glam::DVec3;
use illum::scene::{Light, LightKind};

/// The ground scene at `width` x `height`, without lights: a 80 x 80 plane (material `matte`) and a
/// unit sphere on it (`shiny`), seen from above and in front.
pub fn ground_toml(width: u32, height: u32) -> String {
    format!("[image]\nwidth = {width}\nheight = {height}\n{GROUND}")
}

const GROUND: &str = r#"
[camera]
eye = [0, 14, 16]
target = [0, 0, -8]
near = 0.1
[materials.matte]
diffuse = [0.6, 0.5, 0.4]
specular = [0.2, 0.2, 0.2]
shininess = 16
[materials.shiny]
diffuse = [0.3, 0.4, 0.8]
specular = [0.8, 0.8, 0.8]
shininess = 64
[[objects]]
mesh = "plane"
material = "matte"
scale = [40, 1, 40]
[[objects]]
mesh = "sphere"
material = "shiny"
translate = [0, 1, 0]
"#;

/// Deterministic pseudo-random numbers in [0, 1) (a 64-bit LCG's high bits).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// `count` point and spot lights (alternating) scattered over the ground, 0.1 to 0.6 above it
/// (small, dim lights: their far fields sum to less than epsilon, which is what lets a tile drop
/// most of them), with range-limited attenuation (ranges of a few units at the default epsilon).
/// With `with_infinite`, one in 64 has infinite range instead (k_l = k_q = 0), which must never
/// be culled.
pub fn scattered_lights(count: usize, seed: u64, with_infinite: bool) -> Vec<Light> {
    let mut rng = Lcg(seed);
    (0..count)
        .map(|i| {
            let spot = i % 2 == 1;
            let infinite = with_infinite && i % 64 == 17;
            Light {
                kind: if spot {
                    LightKind::Spot
                } else {
                    LightKind::Point
                },
                color: DVec3::new(
                    rng.range(0.02, 0.12),
                    rng.range(0.02, 0.12),
                    rng.range(0.02, 0.12),
                ),
                direction: DVec3::new(rng.range(-0.5, 0.5), -1.0, rng.range(-0.5, 0.5)).normalize(),
                position: DVec3::new(
                    rng.range(-30.0, 30.0),
                    rng.range(0.1, 0.6),
                    rng.range(-30.0, 14.0),
                ),
                attenuation: if infinite {
                    DVec3::new(400.0, 0.0, 0.0)
                } else {
                    DVec3::new(1.0, rng.range(0.0, 4.0), rng.range(300.0, 1000.0))
                },
                cutoff_deg: if spot { rng.range(15.0, 70.0) } else { 180.0 },
                exponent: if spot {
                    rng.range(0.0, 16.0).floor()
                } else {
                    0.0
                },
                range: None,
                inner_cutoff_deg: None,
            }
        })
        .collect()
}
