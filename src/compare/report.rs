//! What a comparison found: every figure (serialised as `report.json`), the verdict with its
//! reasons, and the per-pixel maps [`Report::write_artifacts`] draws.

use std::fmt;
use std::path::Path;

use serde::Serialize;

use super::flip::magma;
use super::Tolerance;
use crate::output::{write_bytes_atomically, write_rgba8};
use crate::{Error, Result};

/// A difference on the [0, 1] scale and in 8-bit steps (the same number times 255).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Figure {
    /// On the stored scale.
    pub value: f64,
    /// `value * 255`.
    pub lsb: f64,
}

impl Figure {
    pub(crate) fn of(value: f64) -> Figure {
        Figure {
            value,
            lsb: value * 255.0,
        }
    }
}

/// Pixels left out of the comparison, by reason (a pixel counts once, for the first that applies).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Ignored {
    /// Within [`Tolerance::border`] of a side.
    pub border: u64,
    /// In the caller's mask (for a render against the f64 reference: its geometric edge mask).
    pub mask: u64,
    /// At a step of the expected image ([`Tolerance::edge_step`]).
    pub edges: u64,
}

/// A pixel's place and one channel, for messages.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct At {
    /// Column, from the left.
    pub x: u32,
    /// Row, from the top.
    pub y: u32,
    /// "R", "G", "B" or "A".
    pub channel: &'static str,
}

/// The compared pixel with the largest channel difference.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Worst {
    /// Column, from the left.
    pub x: u32,
    /// Row, from the top.
    pub y: u32,
    /// Its largest channel difference.
    pub difference: Figure,
    /// The actual RGBA values.
    pub actual: [f32; 4],
    /// The expected RGBA values.
    pub expected: [f32; 4],
}

/// FLIP's figures (`nv-flip`, pooled over the whole image).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FlipFigures {
    /// The mean error, in [0, 1].
    pub mean: f64,
    /// The 99th (weighted) percentile.
    pub p99: f64,
    /// The tolerance's percentile, when it names one: (percentile, value).
    pub percentile: Option<(f64, f64)>,
}

/// What one pixel of the comparison was, for the error mask.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum PixelState {
    Within,
    Over,
    Ignored,
    NonFinite,
}

/// The outcome of [`compare`](super::compare()).
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The actual image's name (its file).
    pub actual: String,
    /// The expected image's name.
    pub expected: String,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// What was allowed.
    pub tolerance: Tolerance,
    /// Pixels compared.
    pub compared_pixels: u64,
    /// Pixels left out, by reason.
    pub ignored_pixels: Ignored,
    /// The largest channel difference of any compared pixel.
    pub max: Figure,
    /// The mean over compared pixels of their largest channel difference.
    pub mean: Figure,
    /// The 99th percentile over compared pixels of their largest channel difference.
    pub p99: Figure,
    /// Compared pixels with a channel over the tolerance.
    pub over_tolerance: u64,
    /// `over_tolerance / compared_pixels` (0 when nothing was compared).
    pub over_tolerance_fraction: f64,
    /// FLIP.
    pub flip: FlipFigures,
    /// The compared pixel with the largest difference, if any pixel was compared.
    pub worst: Option<Worst>,
    /// Non-finite values (NaN, infinity) in the actual image, counted over every pixel: no mask
    /// excuses one.
    pub non_finite: u64,
    /// The first of them, row by row.
    pub first_non_finite: Option<At>,
    /// Whether every limit held.
    pub passed: bool,
    /// Each limit that did not hold, in words.
    pub failures: Vec<String>,
    #[serde(skip)]
    pub(crate) maps: Maps,
}

/// Per-pixel data for the artifacts.
#[derive(Debug, Clone)]
pub(crate) struct Maps {
    pub(crate) states: Vec<PixelState>,
    pub(crate) flip: Vec<f32>,
    pub(crate) actual_rgb8: Vec<u8>,
    pub(crate) expected_rgb8: Vec<u8>,
}

/// The error mask's colours (VK-GL-CTS's ErrorMask: green passes, red fails): ignored pixels
/// blue, non-finite ones magenta.
pub const MASK_WITHIN: [u8; 4] = [0, 255, 0, 255];
/// A compared pixel over the tolerance.
pub const MASK_OVER: [u8; 4] = [255, 0, 0, 255];
/// A pixel left out (border, mask, edge).
pub const MASK_IGNORED: [u8; 4] = [0, 0, 255, 255];
/// A pixel with a NaN or infinity in the actual image.
pub const MASK_NON_FINITE: [u8; 4] = [255, 0, 255, 255];

impl Report {
    /// Writes into `dir` (created if needed), each file atomically: `actual.png` and
    /// `expected.png` (as FLIP saw them: 8-bit images as stored; float images clamped and
    /// rounded, and sRGB-encoded when both are float), `difference.png` (FLIP's error map in the magma colour map, as wgpu writes
    /// it), `mask.png` (green within tolerance, red over it, blue ignored, magenta non-finite) and
    /// `report.json` (every figure of this report).
    pub fn write_artifacts(&self, dir: &Path) -> Result<()> {
        std::fs::create_dir_all(dir).map_err(|source| Error::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        let (w, h) = (self.width, self.height);
        let rgba = |rgb: &[u8]| -> Vec<u8> {
            rgb.chunks_exact(3)
                .flat_map(|p| [p[0], p[1], p[2], 255])
                .collect()
        };
        write_rgba8(&dir.join("actual.png"), &rgba(&self.maps.actual_rgb8), w, h)?;
        write_rgba8(
            &dir.join("expected.png"),
            &rgba(&self.maps.expected_rgb8),
            w,
            h,
        )?;
        let difference = magma(&self.maps.flip, w, h);
        write_rgba8(&dir.join("difference.png"), &rgba(&difference), w, h)?;
        let mask: Vec<u8> = self
            .maps
            .states
            .iter()
            .flat_map(|state| match state {
                PixelState::Within => MASK_WITHIN,
                PixelState::Over => MASK_OVER,
                PixelState::Ignored => MASK_IGNORED,
                PixelState::NonFinite => MASK_NON_FINITE,
            })
            .collect();
        write_rgba8(&dir.join("mask.png"), &mask, w, h)?;
        write_bytes_atomically(&dir.join("report.json"), self.to_json().as_bytes())
    }

    /// Every figure as pretty-printed JSON (`report.json`).
    pub fn to_json(&self) -> String {
        // Every field is a plain value (non-finite floats become null), so this cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let verdict = if self.passed { "PASS" } else { "FAIL" };
        writeln!(
            f,
            "{verdict}: {} against {} ({}x{})",
            self.actual, self.expected, self.width, self.height
        )?;
        let i = &self.ignored_pixels;
        writeln!(
            f,
            "  compared {} pixels; ignored: border {}, mask {}, edges {}",
            self.compared_pixels, i.border, i.mask, i.edges
        )?;
        let figure = |x: Figure| format!("{:.6} ({:.2} LSB)", x.value, x.lsb);
        writeln!(
            f,
            "  per pixel, largest channel difference: max {}, mean {}, p99 {}",
            figure(self.max),
            figure(self.mean),
            figure(self.p99)
        )?;
        writeln!(
            f,
            "  over {} per channel: {} pixels ({:.4}%); allowed: {}",
            self.tolerance.channel,
            self.over_tolerance,
            self.over_tolerance_fraction * 100.0,
            self.tolerance.max_failing
        )?;
        write!(
            f,
            "  FLIP: mean {:.6}, p99 {:.6}",
            self.flip.mean, self.flip.p99
        )?;
        if let Some((p, value)) = self.flip.percentile {
            write!(f, ", p{p} {value:.6}")?;
        }
        writeln!(f)?;
        if let Some(w) = &self.worst {
            writeln!(
                f,
                "  worst pixel ({}, {}): actual {:?}, expected {:?}",
                w.x, w.y, w.actual, w.expected
            )?;
        }
        writeln!(
            f,
            "  non-finite values in {}: {}",
            self.actual, self.non_finite
        )?;
        for failure in &self.failures {
            writeln!(f, "  failed: {failure}")?;
        }
        Ok(())
    }
}
