//! A failing comparison's artifacts as PNG files (feature `images`): the two images and a heat
//! map of their difference.

use std::path::Path;

use super::compare::{check_sizes, lsb_difference, rgba_at};
use super::ReferenceImage;
use crate::output::{quantize_pixel, write_rgba8};
use crate::scene::OutputFormat;
use crate::{Error, Result};

/// Writes a heat map of the per-pixel error (largest channel difference in 8-bit LSB after `format`'s
/// quantisation) as a PNG: black 0, green 1, red turning yellow from 2 up; masked (edge) pixels blue.
pub fn write_error_heatmap(
    path: &Path,
    actual: &[f32],
    reference: &ReferenceImage,
    mask: &[bool],
    format: OutputFormat,
) -> Result<()> {
    check_sizes(actual, reference, mask);
    let bytes: Vec<u8> = reference
        .pixels
        .iter()
        .enumerate()
        .flat_map(|(i, pixel)| {
            let e = [pixel.color.x, pixel.color.y, pixel.color.z, 1.0];
            heat(lsb_difference(rgba_at(actual, i), e, format), mask[i])
        })
        .collect();
    write_rgba8(path, &bytes, reference.width, reference.height)
}

/// Writes `NAME-actual.png`, `NAME-expected.png` and `NAME-diff.png` into `dir` (created if
/// needed), the first two in `format`'s 8-bit encoding (rgba32f: clamped). The heat map shows, per
/// pixel, the largest channel difference d in LSB: black for 0, green for 1, red turning yellow
/// from 2 up (yellow at 34 and beyond); masked pixels are blue, brighter as d grows.
pub fn save_failure_artifacts(
    dir: &Path,
    name: &str,
    actual: &[f32],
    reference: &ReferenceImage,
    mask: &[bool],
    format: OutputFormat,
) -> Result<()> {
    check_sizes(actual, reference, mask);
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let (width, height) = (reference.width, reference.height);
    let mut actual_bytes = Vec::with_capacity(actual.len());
    let mut expected_bytes = Vec::with_capacity(actual.len());
    let mut diff_bytes = Vec::with_capacity(actual.len());
    for (i, pixel) in reference.pixels.iter().enumerate() {
        let a = rgba_at(actual, i);
        let e = [pixel.color.x, pixel.color.y, pixel.color.z, 1.0];
        actual_bytes.extend(quantize_pixel(a, format));
        expected_bytes.extend(quantize_pixel(e.map(|v| v as f32), format));
        diff_bytes.extend(heat(lsb_difference(a, e, format), mask[i]));
    }
    write_rgba8(
        &dir.join(format!("{name}-actual.png")),
        &actual_bytes,
        width,
        height,
    )?;
    write_rgba8(
        &dir.join(format!("{name}-expected.png")),
        &expected_bytes,
        width,
        height,
    )?;
    write_rgba8(
        &dir.join(format!("{name}-diff.png")),
        &diff_bytes,
        width,
        height,
    )
}

fn heat(lsb: u8, masked: bool) -> [u8; 4] {
    if masked {
        return [0, 0, 48u8.saturating_add(lsb.saturating_mul(8)), 255];
    }
    match lsb {
        0 => [0, 0, 0, 255],
        1 => [0, 128, 0, 255],
        d => [255, (d - 2).saturating_mul(8), 0, 255],
    }
}
