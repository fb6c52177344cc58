//! Vulkan's texture sampling in f64, the mirror the textured pass is held to: the same texels
//! (decoded and mip-chained by `scene::texture`, as the upload does), sRGB decoded per texel before
//! filtering (as `VK_FORMAT_*_SRGB` reads), and the specification's rules for the level of detail,
//! magnification and minification, NEAREST and LINEAR filters, level selection and the three
//! address modes (Vulkan 1.3, "Texel Filtering" and "Wrapping Operation").
//!
//! The level of detail is computed from UV derivatives the caller supplies (the reference takes
//! them from neighbouring G-buffer pixels, as the rasteriser takes them from a 2x2 quad), with
//! the isotropic `rho = max(|dUV/dx|, |dUV/dy|)` in texels; Vulkan leaves the exact formula to the
//! implementation, so minified sampling is held to a measured bound, magnified and NEAREST
//! sampling to 1 LSB.

use glam::{DVec2, DVec4};

use crate::scene::texture::{
    decode, mip_chain, srgb_to_linear, Filter, Sampler, TextureImage, Wrap,
};

/// A texture's levels as linear f64 RGBA, base first.
#[derive(Debug, Clone)]
pub struct SampledTexture {
    levels: Vec<LinearLevel>,
}

#[derive(Debug, Clone)]
struct LinearLevel {
    width: u32,
    height: u32,
    texels: Vec<DVec4>,
}

impl SampledTexture {
    /// `image` decoded and mip-chained as the upload does, each texel in linear light (`srgb`:
    /// the colour channels are sRGB-decoded).
    pub fn new(image: &TextureImage, srgb: bool) -> Result<SampledTexture, String> {
        let base = decode(image, u32::MAX)?;
        let levels = mip_chain(base, srgb)
            .into_iter()
            .map(|level| LinearLevel {
                width: level.width,
                height: level.height,
                texels: level
                    .rgba
                    .chunks_exact(4)
                    .map(|t| {
                        let c = |k: usize| {
                            if srgb && k < 3 {
                                srgb_to_linear(t[k])
                            } else {
                                f64::from(t[k]) / 255.0
                            }
                        };
                        DVec4::new(c(0), c(1), c(2), c(3))
                    })
                    .collect(),
            })
            .collect();
        Ok(SampledTexture { levels })
    }

    /// The base level's size.
    pub fn size(&self) -> (u32, u32) {
        (self.levels[0].width, self.levels[0].height)
    }

    /// The filtered value at `uv` for a footprint of `rho` base texels per pixel (the level of
    /// detail is `log2(rho)`; 0 or less is magnified).
    pub fn sample(&self, sampler: &Sampler, uv: DVec2, rho: f64) -> DVec4 {
        let lambda = if rho > 0.0 {
            rho.log2()
        } else {
            f64::NEG_INFINITY
        };
        if lambda <= 0.0 {
            return self.filter(0, sampler.mag, sampler, uv);
        }
        let q = (self.levels.len() - 1) as f64;
        match sampler.mipmap {
            None => self.filter(0, sampler.min, sampler, uv),
            Some(Filter::Nearest) => {
                // Vulkan: d' = lambda clamped to [0, q]; level ceil(d' + 0.5) - 1.
                let d = lambda.min(q);
                let level = ((d + 0.5).ceil() - 1.0).max(0.0) as usize;
                self.filter(level, sampler.min, sampler, uv)
            }
            Some(Filter::Linear) => {
                let d = lambda.min(q);
                let lo = d.floor();
                let delta = d - lo;
                let lo = lo as usize;
                let hi = (lo + 1).min(self.levels.len() - 1);
                let a = self.filter(lo, sampler.min, sampler, uv);
                let b = self.filter(hi, sampler.min, sampler, uv);
                a * (1.0 - delta) + b * delta
            }
        }
    }

    /// Level `level` filtered at `uv` with `filter`.
    fn filter(&self, level: usize, filter: Filter, sampler: &Sampler, uv: DVec2) -> DVec4 {
        let l = &self.levels[level];
        let (w, h) = (f64::from(l.width), f64::from(l.height));
        let (u, v) = (uv.x * w, uv.y * h);
        let texel = |i: i64, j: i64| {
            let x = wrap(i, l.width, sampler.wrap_s);
            let y = wrap(j, l.height, sampler.wrap_t);
            l.texels[y * l.width as usize + x]
        };
        match filter {
            Filter::Nearest => texel(u.floor() as i64, v.floor() as i64),
            Filter::Linear => {
                let (u0, v0) = (u - 0.5, v - 0.5);
                let (i0, j0) = (u0.floor(), v0.floor());
                let (alpha, beta) = (u0 - i0, v0 - j0);
                let (i0, j0) = (i0 as i64, j0 as i64);
                texel(i0, j0) * ((1.0 - alpha) * (1.0 - beta))
                    + texel(i0 + 1, j0) * (alpha * (1.0 - beta))
                    + texel(i0, j0 + 1) * ((1.0 - alpha) * beta)
                    + texel(i0 + 1, j0 + 1) * (alpha * beta)
            }
        }
    }
}

/// Vulkan's wrapping of an integer texel coordinate `i` into `0..size`.
fn wrap(i: i64, size: u32, mode: Wrap) -> usize {
    let size = i64::from(size);
    let wrapped = match mode {
        Wrap::Repeat => i.rem_euclid(size),
        Wrap::MirroredRepeat => {
            let mirror = |a: i64| if a >= 0 { a } else { -(1 + a) };
            (size - 1) - mirror(i.rem_euclid(2 * size) - size)
        }
        Wrap::ClampToEdge => i.clamp(0, size - 1),
    };
    wrapped as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_modes_follow_the_specification() {
        let all = |mode| (-5..9).map(|i| wrap(i, 4, mode)).collect::<Vec<_>>();
        assert_eq!(
            all(Wrap::Repeat),
            [3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0]
        );
        assert_eq!(
            all(Wrap::MirroredRepeat),
            [3, 3, 2, 1, 0, 0, 1, 2, 3, 3, 2, 1, 0, 0]
        );
        assert_eq!(
            all(Wrap::ClampToEdge),
            [0, 0, 0, 0, 0, 0, 1, 2, 3, 3, 3, 3, 3, 3]
        );
    }
}
