//! `illum check` (feature `compare`): does a Vulkan device render the lighting model right? Each
//! case (the bundled hard cases, [`cases::bundled`], or the user's scenes) is drawn the way
//! `illum render` draws it, on a device with the validation layer and synchronisation validation
//! on, and held to the f64 ray-cast reference at the contract's tolerance
//! ([`Tolerance::contract`]: every channel within 1 LSB of the scene's format, away from the
//! reference's geometric edge mask, no NaN or infinity anywhere), with at least a quarter of the
//! image compared so the mask cannot hide a case. Any validation message while a case renders
//! fails that case.
//!
//! The reference is the ray cast ([`render_reference_as`]), not the G-buffer reference: it needs
//! nothing from the device under test, so a device that rasterises or interpolates wrongly (a
//! wrong normal, a wrong point) is caught too, where the G-buffer reference would shade the
//! device's own points.

pub mod cases;

use std::fmt::Write as _;
use std::time::Instant;

use crate::compare::{against_reference, Report, Tolerance};
use crate::gpu::ValidationMessages;
use crate::reference::render_reference_as;
use crate::render::{FrameOptions, Renderer};
use crate::scene::OutputFormat;
use crate::Result;

pub use cases::{bundled, bundled_names, Case};

/// A case must compare at least this share of its pixels (the rest is the edge mask).
pub const MIN_COMPARED_SHARE: f64 = 0.25;

/// One case's outcome: a row of the table.
#[derive(Debug, Clone)]
pub struct CheckRow {
    /// The case's name.
    pub name: String,
    /// The format it was rendered and compared in.
    pub format: OutputFormat,
    /// The comparison with the f64 reference.
    pub report: Report,
    /// Validation messages (errors and warnings) while it was prepared, drawn and read back.
    pub validation_messages: usize,
    /// The first of them.
    pub first_message: Option<String>,
    /// Prepare (upload, pipeline), draw and read back, in ms.
    pub render_ms: f64,
    /// The f64 reference, in ms.
    pub reference_ms: f64,
    /// Each reason the case failed; empty when it passed.
    pub failures: Vec<String>,
}

impl CheckRow {
    /// Whether the case passed.
    pub fn passed(&self) -> bool {
        self.failures.is_empty()
    }
}

/// Renders `case` on `renderer` as `illum render` would (baked constants, the format's colour
/// target) and holds it to the f64 reference. `messages` is the context's validation counter:
/// what it gains meanwhile is the case's.
pub fn check_case(
    renderer: &mut Renderer,
    messages: &ValidationMessages,
    case: &Case,
) -> Result<CheckRow> {
    let scene = &case.scene;
    let format = scene.image.format.unwrap_or(OutputFormat::Rgba8);
    let before = messages.count();
    let start = Instant::now();
    let prepared = renderer.prepare_as(scene, format, &FrameOptions::for_one_scene(format))?;
    renderer.draw(&prepared, true)?;
    let image = renderer.read(&prepared)?;
    drop(prepared);
    let render_ms = start.elapsed().as_secs_f64() * 1e3;
    let validation_messages = messages.count() - before;
    let first_message = (validation_messages > 0)
        .then(|| messages.texts().into_iter().nth(before))
        .flatten();
    let start = Instant::now();
    let reference = render_reference_as(scene, format);
    let reference_ms = start.elapsed().as_secs_f64() * 1e3;
    let mut report = against_reference(&image.rgba, &reference, format, &Tolerance::contract())?;
    report.actual = format!("{} (render)", case.name);
    let mut failures = report.failures.clone();
    let pixels = u64::from(image.width) * u64::from(image.height);
    if (report.compared_pixels as f64) < MIN_COMPARED_SHARE * pixels as f64 {
        failures.push(format!(
            "only {} of {pixels} pixels compared: the edge mask covers more than {}% of the image",
            report.compared_pixels,
            100.0 * (1.0 - MIN_COMPARED_SHARE)
        ));
    }
    if validation_messages > 0 {
        failures.push(format!(
            "{validation_messages} validation message(s); first: {}",
            first_message.as_deref().unwrap_or("")
        ));
    }
    Ok(CheckRow {
        name: case.name.clone(),
        format,
        report,
        validation_messages,
        first_message,
        render_ms,
        reference_ms,
        failures,
    })
}

/// The rows as a markdown table: scene, format, size, compared pixels, max LSB, pixels over
/// 1 LSB, non-finite values, validation messages, render and reference time, result.
pub fn table(rows: &[CheckRow]) -> String {
    let mut out = String::from(
        "| scene | format | size | compared | max LSB | over 1 LSB | NaN/Inf | validation | render ms | reference ms | result |\n\
         |---|---|---|---:|---:|---:|---:|---:|---:|---:|---|\n",
    );
    for row in rows {
        let r = &row.report;
        let _ = writeln!(
            out,
            "| {} | {} | {}x{} | {} | {:.3} | {} | {} | {} | {:.1} | {:.1} | {} |",
            row.name,
            format_name(row.format),
            r.width,
            r.height,
            r.compared_pixels,
            r.max.lsb,
            r.over_tolerance,
            r.non_finite,
            row.validation_messages,
            row.render_ms,
            row.reference_ms,
            if row.passed() { "pass" } else { "FAIL" }
        );
    }
    out
}

fn format_name(format: OutputFormat) -> &'static str {
    match format {
        OutputFormat::Rgba8 => "rgba8",
        OutputFormat::Srgb8 => "srgb8",
        OutputFormat::Rgba32f => "rgba32f",
    }
}
