//! `illum render --reference REF` and `--error-map ERR.png`: the f64 oracle for a user's own scene
//! (the ray cast of `illum::reference`, the contract's equation in f64 at each pixel centre), and
//! the render's error against it.

use std::path::Path;

use anyhow::{bail, Result};
use illum::reference::{compare, render_reference_as, write_error_heatmap, ReferenceImage};
use illum::scene::{OutputFormat, Scene};

/// The format the scene is rendered in when `output` is, else the scene's own (rgba8 when it names
/// none): what decides per-vertex clamping in the reference.
pub(super) fn render_format(scene: &Scene, output: Option<&Path>) -> Result<OutputFormat> {
    Ok(match output {
        Some(path) => illum::output::format_for_path(path, scene.image.format)?,
        None => scene.image.format.unwrap_or(OutputFormat::Rgba8),
    })
}

/// Writes the f64 reference of `scene` for output in `format` to `path`, atomically: `.exr` holds
/// its values rounded to f32 (unclamped), `.png` the 8-bit encoding of `format` (rgba8 for an
/// rgba32f scene).
pub(super) fn write_reference(scene: &Scene, format: OutputFormat, path: &Path) -> Result<()> {
    let reference = render_reference_as(scene, format);
    let file_format = match illum::output::format_for_path(path, None)? {
        OutputFormat::Rgba32f => OutputFormat::Rgba32f,
        _ if format.is_8bit() => format,
        _ => OutputFormat::Rgba8,
    };
    illum::output::write_image(
        path,
        &reference.to_rgba32f(),
        reference.width,
        reference.height,
        file_format,
    )?;
    Ok(())
}

/// Fails unless `path` is a PNG: checked before anything is rendered.
pub(super) fn check_error_map_path(path: &Path) -> Result<()> {
    if !path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        bail!("{}: the error map is a PNG: name it .png", path.display());
    }
    Ok(())
}

/// Writes the heat map of `rgba` (the render, linear f32) against the f64 reference, in 8-bit LSB
/// of `format` (black 0, green 1, red to yellow from 2; blue where the edge mask leaves a pixel
/// out), and prints the error figures.
pub(super) fn write_error_map(
    scene: &Scene,
    format: OutputFormat,
    rgba: &[f32],
    path: &Path,
) -> Result<()> {
    check_error_map_path(path)?;
    let reference: ReferenceImage = render_reference_as(scene, format);
    let mask = reference.edge_mask();
    let stats = compare(rgba, &reference, format, &mask);
    println!("against the f64 reference: {stats}");
    write_error_heatmap(path, rgba, &reference, &mask, format)?;
    Ok(())
}
