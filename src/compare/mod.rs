//! Image comparison for CI suites and engines' tests (feature `compare`): an image against a
//! golden image ([`compare()`]), or a render against the f64 reference, which needs no golden
//! ([`against_reference`], and [`record_against_reference`] for a scene drawn through the engine
//! path, `Renderer::record`).
//!
//! Differences are per channel (RGBA), on the stored scale: two 8-bit images differ by whole LSB;
//! a float image (EXR, 16-bit PNG) by what it holds. Each pixel's difference is its largest
//! channel's. A [`Tolerance`] bounds that difference, the number of pixels over it, and FLIP's mean
//! or a percentile; it may leave out a border, the pixels at steps of the expected image, or any
//! mask the caller gives (the reference's geometric edge mask). A NaN or infinity in the actual
//! image always fails, by name; one in the expected image is bad input.
//!
//! Files: `image` (reading PNG and EXR), `tolerance`, `flip` (nv-flip), `report` (figures,
//! `report.json` and the artifacts), `engine` (a scene drawn through `Renderer::record`).

mod engine;
mod flip;
mod image;
mod report;
mod tolerance;

pub use engine::record_against_reference;
pub use image::{Depth, Image};
pub use report::{
    At, Figure, FlipFigures, Ignored, Report, Worst, MASK_IGNORED, MASK_NON_FINITE, MASK_OVER,
    MASK_WITHIN,
};
pub use tolerance::{Channel, FlipPercentile, MaxFailing, Tolerance};

use crate::reference::ReferenceImage;
use crate::scene::OutputFormat;
use crate::{Error, Result};
use report::{Maps, PixelState};

const CHANNELS: [&str; 4] = ["R", "G", "B", "A"];

/// Compares `actual` with `expected` within `tolerance`. A size mismatch (naming both sizes), an
/// image whose values do not match its size, or a non-finite value in `expected` is an
/// [`Error::Compare`]; everything else is a [`Report`], passed or not.
pub fn compare(actual: &Image, expected: &Image, tolerance: &Tolerance) -> Result<Report> {
    compare_ignoring(actual, expected, tolerance, None)
}

/// [`compare()`], leaving out the pixels where `ignore` (row-major, one per pixel) is true.
pub fn compare_ignoring(
    actual: &Image,
    expected: &Image,
    tolerance: &Tolerance,
    ignore: Option<&[bool]>,
) -> Result<Report> {
    check_inputs(actual, expected, ignore)?;
    let (w, h) = (expected.width, expected.height);
    let pixels = w as usize * h as usize;
    let edges = tolerance.edge_step.map(|step| step_mask(expected, step));
    // Two 8-bit images differ by multiples of 1/255: half a step absorbs the f32 rounding of k/255.
    let slack = if actual.depth == Depth::Eight && expected.depth == Depth::Eight {
        0.5 / 255.0
    } else {
        0.0
    };
    let limit = tolerance.channel.limit() + slack;
    let border = tolerance.border;
    let mut states = vec![PixelState::Ignored; pixels];
    let mut ignored = Ignored::default();
    let mut differences = Vec::with_capacity(pixels);
    let (mut over, mut non_finite, mut first_non_finite) = (0u64, 0u64, None);
    let mut worst: Option<Worst> = None;
    for (i, state) in states.iter_mut().enumerate() {
        let (x, y) = ((i % w as usize) as u32, (i / w as usize) as u32);
        let a = actual.pixel(x, y);
        if let Some(c) = a.iter().position(|v| !v.is_finite()) {
            non_finite += a.iter().filter(|v| !v.is_finite()).count() as u64;
            first_non_finite.get_or_insert(At {
                x,
                y,
                channel: CHANNELS[c],
            });
            *state = PixelState::NonFinite;
            continue;
        }
        if x < border || y < border || x + border >= w || y + border >= h {
            ignored.border += 1;
            continue;
        }
        if ignore.is_some_and(|m| m[i]) {
            ignored.mask += 1;
            continue;
        }
        if edges.as_ref().is_some_and(|m| m[i]) {
            ignored.edges += 1;
            continue;
        }
        let e = expected.pixel(x, y);
        let d = (0..4)
            .map(|c| (f64::from(a[c]) - f64::from(e[c])).abs())
            .fold(0.0, f64::max);
        differences.push(d);
        *state = if d > limit {
            over += 1;
            PixelState::Over
        } else {
            PixelState::Within
        };
        if worst.as_ref().is_none_or(|w| d > w.difference.value) {
            worst = Some(Worst {
                x,
                y,
                difference: Figure::of(d),
                actual: a,
                expected: e,
            });
        }
    }
    let compared = differences.len() as u64;
    let mean = differences.iter().sum::<f64>() / (compared.max(1) as f64);
    let max = worst.as_ref().map_or(0.0, |w| w.difference.value);
    let p99 = percentile(&mut differences, 0.99);
    let flip = flip::flip(
        actual,
        expected,
        tolerance.flip_percentile.map(|p| p.percentile),
    );
    let over_fraction = over as f64 / (compared.max(1) as f64);
    let mut failures = Vec::new();
    if let Some(at) = first_non_finite {
        failures.push(format!(
            "{}: {non_finite} non-finite value(s) (NaN or infinity), the first at ({}, {}) in channel {}",
            actual.name, at.x, at.y, at.channel
        ));
    }
    if compared == 0 && pixels > 0 {
        failures.push("no pixel was compared: the border and the masks cover the image".into());
    }
    if !tolerance.max_failing.allows(over, compared) {
        failures.push(format!(
            "{over} of {compared} compared pixels ({:.4}%) are over {} per channel; allowed: {}",
            over_fraction * 100.0,
            tolerance.channel,
            tolerance.max_failing
        ));
    }
    if let Some(limit) = tolerance.flip_mean.filter(|&l| flip.mean > l) {
        failures.push(format!("FLIP mean {:.6} is over {limit}", flip.mean));
    }
    if let (Some(p), Some((_, value))) = (tolerance.flip_percentile, flip.percentile) {
        if value > p.max {
            failures.push(format!(
                "FLIP p{} {value:.6} is over {}",
                p.percentile, p.max
            ));
        }
    }
    Ok(Report {
        actual: actual.name.clone(),
        expected: expected.name.clone(),
        width: w,
        height: h,
        tolerance: tolerance.clone(),
        compared_pixels: compared,
        ignored_pixels: ignored,
        max: Figure::of(max),
        mean: Figure::of(mean),
        p99: Figure::of(p99),
        over_tolerance: over,
        over_tolerance_fraction: over_fraction,
        flip: FlipFigures {
            mean: flip.mean,
            p99: flip.p99,
            percentile: flip.percentile,
        },
        worst,
        non_finite,
        first_non_finite,
        passed: failures.is_empty(),
        failures,
        maps: Maps {
            states,
            flip: flip.map,
            actual_rgb8: actual.display_rgb8(flip::display_encoding(actual, expected)),
            expected_rgb8: expected.display_rgb8(flip::display_encoding(actual, expected)),
        },
    })
}

/// Compares a render (linear RGBA f32, as read back, for output in `format`) with the f64
/// reference, as `format` stores both (8-bit: quantised; rgba32f: as they are), leaving out the
/// reference's geometric edge mask ([`ReferenceImage::edge_mask`]).
pub fn against_reference(
    actual_rgba32f: &[f32],
    reference: &ReferenceImage,
    format: OutputFormat,
    tolerance: &Tolerance,
) -> Result<Report> {
    let (w, h) = (reference.width, reference.height);
    let actual = Image::from_render("render", w, h, actual_rgba32f, format);
    let expected = Image::from_reference(reference, format);
    compare_ignoring(&actual, &expected, tolerance, Some(&reference.edge_mask()))
}

fn check_inputs(actual: &Image, expected: &Image, ignore: Option<&[bool]>) -> Result<()> {
    actual.check_len()?;
    expected.check_len()?;
    if (actual.width, actual.height) != (expected.width, expected.height) {
        return Err(Error::Compare {
            what: format!("{} and {}", actual.name, expected.name),
            message: format!(
                "the sizes differ: {}x{} against {}x{}",
                actual.width, actual.height, expected.width, expected.height
            ),
        });
    }
    if let Some(i) = expected.rgba.iter().position(|v| !v.is_finite()) {
        let pixel = i / 4;
        return Err(Error::Compare {
            what: expected.name.clone(),
            message: format!(
                "a non-finite value at ({}, {}) in channel {}: an expected image must be finite",
                pixel % expected.width as usize,
                pixel / expected.width as usize,
                CHANNELS[i % 4]
            ),
        });
    }
    if let Some(mask) = ignore.filter(|m| m.len() != expected.rgba.len() / 4) {
        return Err(Error::InvalidUse {
            what: "ignore".to_string(),
            message: format!(
                "{} entries for {} pixels",
                mask.len(),
                expected.rgba.len() / 4
            ),
        });
    }
    Ok(())
}

/// The pixels whose 3x3 neighbourhood in `image` (clipped at the border) has a channel more than
/// `step` away from their own.
fn step_mask(image: &Image, step: f64) -> Vec<bool> {
    let (w, h) = (image.width as usize, image.height as usize);
    let mut mask = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            let here = image.pixel(x as u32, y as u32);
            mask[y * w + x] = (y.saturating_sub(1)..(y + 2).min(h)).any(|ny| {
                (x.saturating_sub(1)..(x + 2).min(w)).any(|nx| {
                    let there = image.pixel(nx as u32, ny as u32);
                    (0..4).any(|c| (f64::from(there[c]) - f64::from(here[c])).abs() > step)
                })
            });
        }
    }
    mask
}

/// The `q` quantile (nearest rank) of `values`, 0 for none. Reorders `values`.
fn percentile(values: &mut [f64], q: f64) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let rank = ((values.len() as f64 * q).ceil() as usize).clamp(1, values.len()) - 1;
    *values.select_nth_unstable_by(rank, f64::total_cmp).1
}

#[cfg(test)]
mod tests;
