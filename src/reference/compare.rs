//! Holding an f32 image (what the GPU rendered, linear RGBA) to a [`ReferenceImage`]: both go
//! through the output quantisation of the format being tested, and the differences are reported in
//! 8-bit LSB and, for the raw values, as absolute and relative errors. Failing tests save the two
//! images and a heat map of their difference (`artifacts`, feature `images`).

use std::fmt;

use super::ReferenceImage;
use crate::output::quantize_pixel;
use crate::scene::OutputFormat;

/// Relative errors are taken against max(|expected|, this), so that values near zero are judged by
/// their absolute error.
const RELATIVE_FLOOR: f64 = 1e-3;

/// The differences between an image and its reference over the pixels outside the edge mask.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorStats {
    /// The format whose quantisation the LSB figures use (rgba32f: clamped, rounded to 8 bits).
    pub format: OutputFormat,
    /// Pixels compared (outside the mask).
    pub compared: usize,
    /// The largest difference of any channel (RGBA; the reference's alpha is 1), in 8-bit LSB.
    pub max_lsb: u8,
    /// Compared pixels with a channel more than 1 LSB off.
    pub over_1_lsb: usize,
    /// Mean over compared pixels of their largest channel difference, in LSB.
    pub mean_lsb: f64,
    /// The 99th percentile over compared pixels of their largest channel difference, in LSB.
    pub p99_lsb: u8,
    /// Peak signal-to-noise ratio of the 8-bit RGB values over compared pixels, in dB
    /// (`f64::INFINITY` when identical).
    pub psnr_db: f64,
    /// The largest |actual - expected| of the raw (unclamped, unquantised) values. For the 8-bit
    /// formats this includes values out of [0, 1] that the file clamps away, so judge those by LSB.
    pub max_abs: f64,
    /// The largest |actual - expected| / max(|expected|, 1e-3) of the raw values.
    pub max_relative: f64,
    /// Non-finite values in the actual image, counted over every pixel, masked ones included (a NaN
    /// is never legitimate). They are left out of `max_abs` and `max_relative`, and quantise to 0.
    pub non_finite: usize,
    /// The compared pixel with the largest LSB difference (ties: the largest raw difference).
    pub worst: Option<WorstPixel>,
}

/// Where the largest difference is.
#[derive(Debug, Clone, PartialEq)]
pub struct WorstPixel {
    /// Column, 0-based from the left.
    pub x: u32,
    /// Row, 0-based from the top.
    pub y: u32,
    /// Its largest channel difference, in LSB.
    pub lsb: u8,
    /// Raw RGBA values.
    pub actual: [f32; 4],
    /// Reference RGBA values.
    pub expected: [f64; 4],
}

impl fmt::Display for ErrorStats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{:?}: {} pixels compared: max {} LSB, {} pixels over 1 LSB, mean {:.4} LSB, \
             max abs {:.3e}, max relative {:.3e}, {} non-finite values",
            self.format,
            self.compared,
            self.max_lsb,
            self.over_1_lsb,
            self.mean_lsb,
            self.max_abs,
            self.max_relative,
            self.non_finite
        )?;
        if let Some(w) = &self.worst {
            write!(
                f,
                "; worst at ({}, {}): {} LSB, actual {:?}, expected {:?}",
                w.x, w.y, w.lsb, w.actual, w.expected
            )?;
        }
        Ok(())
    }
}

/// Compares `actual` (linear RGBA f32, row-major, as read back before output conversion) with
/// `reference` in `format`, skipping pixels where `mask` is true (usually
/// [`ReferenceImage::edge_mask`]).
///
/// # Panics
/// If `actual` or `mask` does not match the reference's size (a bug in the test, not bad input).
pub fn compare(
    actual_rgba32f: &[f32],
    reference: &ReferenceImage,
    format: OutputFormat,
    mask: &[bool],
) -> ErrorStats {
    check_sizes(actual_rgba32f, reference, mask);
    let width = reference.width as usize;
    let mut stats = ErrorStats {
        format,
        compared: 0,
        max_lsb: 0,
        over_1_lsb: 0,
        mean_lsb: 0.0,
        p99_lsb: 0,
        psnr_db: f64::INFINITY,
        max_abs: 0.0,
        max_relative: 0.0,
        non_finite: 0,
        worst: None,
    };
    let mut lsb_sum = 0u64;
    let mut histogram = [0usize; 256];
    let mut squared_sum = 0u64;
    let mut worst_abs = -1.0;
    for (i, pixel) in reference.pixels.iter().enumerate() {
        let a = rgba_at(actual_rgba32f, i);
        stats.non_finite += a.iter().filter(|v| !v.is_finite()).count();
        if mask[i] {
            continue;
        }
        let e = [pixel.color.x, pixel.color.y, pixel.color.z, 1.0];
        let lsb = lsb_difference(a, e, format);
        histogram[usize::from(lsb)] += 1;
        let (qa, qe) = (
            quantize_pixel(a, format),
            quantize_pixel(e.map(|v| v as f32), format),
        );
        squared_sum += (0..3)
            .map(|c| u64::from(qa[c].abs_diff(qe[c])).pow(2))
            .sum::<u64>();
        let mut pixel_abs = 0.0f64;
        for (&a, &e) in a.iter().zip(&e) {
            if a.is_finite() {
                let abs = (f64::from(a) - e).abs();
                pixel_abs = pixel_abs.max(abs);
                stats.max_relative = stats.max_relative.max(abs / e.abs().max(RELATIVE_FLOOR));
            }
        }
        stats.max_abs = stats.max_abs.max(pixel_abs);
        stats.compared += 1;
        lsb_sum += u64::from(lsb);
        if lsb > 1 {
            stats.over_1_lsb += 1;
        }
        if lsb > stats.max_lsb || (lsb == stats.max_lsb && pixel_abs > worst_abs) {
            stats.max_lsb = lsb;
            worst_abs = pixel_abs;
            stats.worst = Some(WorstPixel {
                x: (i % width) as u32,
                y: (i / width) as u32,
                lsb,
                actual: a,
                expected: e,
            });
        }
    }
    if stats.compared > 0 {
        stats.mean_lsb = lsb_sum as f64 / stats.compared as f64;
        let rank = (stats.compared * 99).div_ceil(100);
        let mut seen = 0;
        for (lsb, &count) in histogram.iter().enumerate() {
            seen += count;
            if seen >= rank {
                stats.p99_lsb = lsb as u8;
                break;
            }
        }
        let mse = squared_sum as f64 / (3 * stats.compared) as f64;
        if mse > 0.0 {
            stats.psnr_db = 10.0 * (255.0f64 * 255.0 / mse).log10();
        }
    }
    stats
}

pub(super) fn check_sizes(actual: &[f32], reference: &ReferenceImage, mask: &[bool]) {
    let pixels = reference.pixels.len();
    assert_eq!(
        actual.len(),
        pixels * 4,
        "actual image is not the reference's size"
    );
    assert_eq!(mask.len(), pixels, "mask is not the reference's size");
}

pub(super) fn rgba_at(rgba: &[f32], pixel: usize) -> [f32; 4] {
    let p = &rgba[pixel * 4..pixel * 4 + 4];
    [p[0], p[1], p[2], p[3]]
}

/// The largest channel difference after quantising both pixels for `format`.
pub(super) fn lsb_difference(actual: [f32; 4], expected: [f64; 4], format: OutputFormat) -> u8 {
    let a = quantize_pixel(actual, format);
    let e = quantize_pixel(expected.map(|v| v as f32), format);
    a.iter()
        .zip(&e)
        .map(|(a, e)| a.abs_diff(*e))
        .max()
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;
    #[cfg(feature = "images")]
    use crate::reference::save_failure_artifacts;
    use crate::reference::{ReferencePixel, Surface};
    #[cfg(feature = "images")]
    use crate::{Error, Result};

    fn image(colors: &[DVec3]) -> ReferenceImage {
        ReferenceImage {
            width: colors.len() as u32,
            height: 1,
            pixels: colors
                .iter()
                .map(|&color| ReferencePixel {
                    color,
                    surface: Some(Surface {
                        object: 0,
                        material: 0,
                        triangle: 0,
                        front: true,
                        normal: DVec3::Z,
                        position: DVec3::NEG_Z,
                        uv: glam::DVec2::ZERO,
                        lights: Vec::new(),
                        crease: false,
                    }),
                })
                .collect(),
        }
    }

    #[test]
    fn identical_images_have_no_error() {
        let reference = image(&[DVec3::splat(0.25), DVec3::new(0.5, 2.0, -1.0)]);
        let actual = reference.to_rgba32f();
        let stats = compare(&actual, &reference, OutputFormat::Rgba32f, &[false, false]);
        assert_eq!(stats.compared, 2);
        assert_eq!(
            (stats.max_lsb, stats.over_1_lsb, stats.non_finite),
            (0, 0, 0)
        );
        assert!(stats.max_abs < 1e-7 && stats.max_relative < 1e-7, "{stats}");
    }

    #[test]
    fn differences_are_counted_in_lsb_and_relative_error() {
        // 0.25 is 63.75 LSB: rounding is far from a tie for every value below.
        let reference = image(&[DVec3::splat(0.25), DVec3::splat(0.25), DVec3::splat(0.25)]);
        let mut actual = reference.to_rgba32f();
        actual[0] += 1.0 / 255.0; // pixel 0: 1 LSB
        actual[5] += 3.0 / 255.0; // pixel 1: 3 LSB
        actual[8] = 0.0; // pixel 2: masked out, 64 LSB
        let stats = compare(
            &actual,
            &reference,
            OutputFormat::Rgba8,
            &[false, false, true],
        );
        assert_eq!(stats.compared, 2);
        assert_eq!((stats.max_lsb, stats.over_1_lsb), (3, 1));
        assert!((stats.mean_lsb - 2.0).abs() < 1e-12);
        assert!((stats.max_relative - 12.0 / 255.0).abs() < 1e-6, "{stats}");
        let worst = stats.worst.expect("a worst pixel");
        assert_eq!((worst.x, worst.y, worst.lsb), (1, 0, 3));
    }

    #[test]
    fn srgb_differences_are_measured_after_encoding() {
        // Dark values: 1/255 in linear is ~13 LSB after sRGB encoding.
        let reference = image(&[DVec3::ZERO]);
        let mut actual = reference.to_rgba32f();
        actual[0] = 1.0 / 255.0;
        let linear = compare(&actual, &reference, OutputFormat::Rgba8, &[false]);
        let srgb = compare(&actual, &reference, OutputFormat::Srgb8, &[false]);
        assert_eq!(linear.max_lsb, 1);
        assert_eq!(srgb.max_lsb, 13);
    }

    #[test]
    fn non_finite_values_are_counted_everywhere() {
        let reference = image(&[DVec3::splat(0.5), DVec3::splat(0.5)]);
        let mut actual = reference.to_rgba32f();
        actual[1] = f32::NAN;
        actual[4] = f32::INFINITY;
        let stats = compare(&actual, &reference, OutputFormat::Rgba32f, &[false, true]);
        assert_eq!(stats.non_finite, 2);
        assert_eq!(stats.max_lsb, 128, "NaN quantises to 0: {stats}");
        assert!(stats.max_abs.is_finite());
    }

    #[cfg(feature = "images")]
    #[test]
    fn failure_artifacts_are_written() -> Result<()> {
        let dir = tempfile::tempdir().map_err(|source| Error::Io {
            path: "tempdir".into(),
            source,
        })?;
        let reference = image(&[DVec3::splat(0.5), DVec3::ONE]);
        let mut actual = reference.to_rgba32f();
        actual[0] = 0.0;
        save_failure_artifacts(
            dir.path(),
            "case",
            &actual,
            &reference,
            &[false, true],
            OutputFormat::Rgba8,
        )?;
        let diff = image::open(dir.path().join("case-diff.png"))
            .map_err(|e| Error::Output {
                path: "case-diff.png".into(),
                message: e.to_string(),
            })?
            .into_rgba8();
        assert_eq!(diff.get_pixel(0, 0).0, [255, 255, 0, 255]);
        assert_eq!(diff.get_pixel(1, 0).0, [0, 0, 48, 255]);
        assert!(dir.path().join("case-actual.png").is_file());
        assert!(dir.path().join("case-expected.png").is_file());
        Ok(())
    }
}
