//! The PNG and OpenEXR writers (feature `images`): the `image` crate's encoders, writing through
//! the atomic writer (`atomic`).

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use image::{ImageEncoder, ImageError};

use super::atomic::write_atomically_with;
use super::png_rows::{self, RowSource};
use super::{format_for_path, quantize_image};
use crate::scene::OutputFormat;
use crate::{Error, Result};

/// Writes `rgba` (row-major, row 0 at the top, 4 values per pixel) to `path` in `format`,
/// atomically. The format must suit the extension ([`format_for_path`]).
pub fn write_image(
    path: &Path,
    rgba: &[f32],
    width: u32,
    height: u32,
    format: OutputFormat,
) -> Result<()> {
    format_for_path(path, Some(format))?;
    check_len(path, rgba.len(), width, height, "values")?;
    match format {
        OutputFormat::Rgba8 | OutputFormat::Srgb8 => {
            write_rgba8(path, &quantize_image(rgba, format), width, height)
        }
        OutputFormat::Rgba32f => write_atomically(path, |file| {
            let encoder = image::codecs::openexr::OpenExrEncoder::new(file);
            encoder.write_image(
                bytemuck::cast_slice(rgba),
                width,
                height,
                image::ExtendedColorType::Rgba32F,
            )
        }),
    }
}

/// Writes 8-bit RGBA bytes as a PNG, atomically.
pub fn write_rgba8(path: &Path, bytes: &[u8], width: u32, height: u32) -> Result<()> {
    check_len(path, bytes.len(), width, height, "bytes")?;
    write_atomically(path, |file| {
        // Fast deflate: a batch's encoders keep up with the renderer at a modest size cost.
        image::codecs::png::PngEncoder::new_with_quality(
            file,
            image::codecs::png::CompressionType::Fast,
            image::codecs::png::FilterType::Sub,
        )
        .write_image(bytes, width, height, image::ExtendedColorType::Rgba8)
    })
}

/// Writes the `width` x `height` 8-bit RGBA rows of `source` as a PNG, atomically: the same bytes
/// as [`write_rgba8`] of the whole image, with only the compressed stream held in memory. `source`
/// is read once, or twice when the rows compress worse than stored (noise).
pub fn write_rgba8_rows(
    path: &Path,
    width: u32,
    height: u32,
    source: &mut dyn RowSource,
) -> Result<()> {
    check_len(
        path,
        width as usize * height as usize * 4,
        width,
        height,
        "bytes",
    )?;
    write_atomically_with(path, |file| {
        png_rows::encode(path, file, width, height, source)
    })
}

fn check_len(path: &Path, len: usize, width: u32, height: u32, unit: &str) -> Result<()> {
    let message = if width == 0 || height == 0 {
        format!("cannot write a {width}x{height} image")
    } else if len as u64 != u64::from(width) * u64::from(height) * 4 {
        format!("{len} {unit} do not make a {width}x{height} RGBA image")
    } else {
        return Ok(());
    };
    Err(Error::Output {
        path: path.to_path_buf(),
        message,
    })
}

/// [`write_atomically_with`] for an `image` encoder: its I/O errors name the file, anything else
/// is an [`Error::Output`].
fn write_atomically(
    path: &Path,
    encode: impl FnOnce(&mut BufWriter<&mut File>) -> Result<(), ImageError>,
) -> Result<()> {
    write_atomically_with(path, |writer| {
        encode(writer).map_err(|e| match e {
            ImageError::IoError(source) => Error::Io {
                path: path.to_path_buf(),
                source,
            },
            other => Error::Output {
                path: path.to_path_buf(),
                message: format!("cannot encode the image: {other}"),
            },
        })
    })
}
