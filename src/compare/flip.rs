//! NVIDIA FLIP (LDR) through the `nv-flip` crate, the C++ reference implementation that wgpu's
//! image tests use: both images as a display shows them ([`display_encoding`]), at nv-flip's default 67 pixels per degree (a 0.7 m view of a 4K
//! 32" monitor). The error map is pooled over the whole image, as wgpu and the FLIP tool do: its
//! filters see every pixel's neighbourhood, so the border and edge masks do not apply to it.

use super::{Depth, Image};

/// The FLIP figures of one comparison, and the per-pixel error map (in [0, 1]).
pub(crate) struct Flip {
    pub(crate) mean: f64,
    pub(crate) p99: f64,
    /// The tolerance's percentile (0-100) and its value, when one was asked for.
    pub(crate) percentile: Option<(f64, f64)>,
    pub(crate) map: Vec<f32>,
}

/// FLIP of `actual` against `expected` (same size, checked by the caller). `percentile` is in
/// (0, 100].
pub(crate) fn flip(actual: &Image, expected: &Image, percentile: Option<f64>) -> Flip {
    let (w, h) = (expected.width, expected.height);
    let encode = display_encoding(actual, expected);
    let reference = nv_flip::FlipImageRgb8::with_data(w, h, &expected.display_rgb8(encode));
    let test = nv_flip::FlipImageRgb8::with_data(w, h, &actual.display_rgb8(encode));
    let map = nv_flip::flip(reference, test, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let mut pool = nv_flip::FlipPool::from_image(&map);
    // Weighted percentiles, as wgpu's `ComparisonType::Percentile` takes them.
    let mut at = |p: f64| f64::from(pool.get_percentile((p / 100.0) as f32, true));
    let p99 = at(99.0);
    let percentile = percentile.map(|p| (p, at(p)));
    Flip {
        mean: f64::from(pool.mean()),
        p99,
        percentile,
        map: map.to_vec(),
    }
}

/// Whether float images are sRGB-encoded for display: when both images are float (linear, as
/// EXRs hold them). With an 8-bit image in the pair both are taken as the values they hold, as
/// illum's rgba8 PNGs store linear values with no gamma: one encoding for both, or FLIP would
/// measure the encoding.
pub(crate) fn display_encoding(actual: &Image, expected: &Image) -> bool {
    actual.depth == Depth::Float && expected.depth == Depth::Float
}

/// The magma colour map of FLIP's own tool (nv-flip's LUT, what wgpu's `-difference.png` shows)
/// applied to `values` in [0, 1]: RGB bytes.
pub(crate) fn magma(values: &[f32], width: u32, height: u32) -> Vec<u8> {
    let image = nv_flip::FlipImageFloat::with_data(width, height, values);
    image.apply_color_lut(&nv_flip::magma_lut()).to_vec()
}
