//! The images [`compare`](super::compare()) takes: RGBA values as f32 with the depth they came in,
//! read from PNG (8 or 16 bits per channel) or OpenEXR, or made from a render or the f64 reference.

use std::path::Path;

use crate::output::{quantize_image, quantize_pixel};
use crate::reference::ReferenceImage;
use crate::scene::{OutputFormat, MAX_IMAGE_SIZE};
use crate::{Error, Result};

/// How an image's values were stored, which decides how differences are counted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Depth {
    /// 8 bits per channel: every value is k / 255, so differences are whole LSB.
    Eight,
    /// Float (EXR), or 16 bits per channel: differences are measured as they are.
    Float,
}

/// An RGBA image, row 0 at the top, 4 values per pixel: 8-bit values as k / 255, float values as
/// stored (unclamped; a NaN stays a NaN).
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// What the image is called in reports and messages: its file, or "render", "f64 reference".
    pub name: String,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 4` values.
    pub rgba: Vec<f32>,
    /// How the values were stored.
    pub depth: Depth,
}

impl Image {
    /// Reads a PNG or OpenEXR file (by its content, not its extension). Grey and RGB images get
    /// alpha 1; 8-bit images keep their bytes exactly (as k / 255). An unreadable file, one that
    /// is neither format, or one over 16384 pixels a side is an [`Error::Compare`] naming it.
    pub fn load(path: &Path) -> Result<Image> {
        let name = path.display().to_string();
        let fail = |message: String| Error::Compare {
            what: name.clone(),
            message,
        };
        let mut reader = image::ImageReader::open(path)
            .map_err(|e| fail(format!("cannot open: {e}")))?
            .with_guessed_format()
            .map_err(|e| fail(format!("cannot read: {e}")))?;
        match reader.format() {
            Some(image::ImageFormat::Png | image::ImageFormat::OpenExr) => {}
            _ => return Err(fail("neither a PNG nor an OpenEXR file".to_string())),
        }
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(MAX_IMAGE_SIZE);
        limits.max_image_height = Some(MAX_IMAGE_SIZE);
        reader.limits(limits);
        let decoded = reader
            .decode()
            .map_err(|e| fail(format!("cannot decode: {e}")))?;
        let depth = match decoded {
            image::DynamicImage::ImageLuma8(_)
            | image::DynamicImage::ImageLumaA8(_)
            | image::DynamicImage::ImageRgb8(_)
            | image::DynamicImage::ImageRgba8(_) => Depth::Eight,
            _ => Depth::Float,
        };
        let rgba = decoded.to_rgba32f();
        Ok(Image {
            name,
            width: rgba.width(),
            height: rgba.height(),
            rgba: rgba.into_raw(),
            depth,
        })
    }

    /// A render's linear RGBA f32 values as `format` stores them: quantised to 8 bits for rgba8
    /// and srgb8 (clamped, rounded, and for srgb8 encoded, as `illum render` writes them), as
    /// they are for rgba32f.
    pub fn from_render(
        name: &str,
        width: u32,
        height: u32,
        rgba: &[f32],
        format: OutputFormat,
    ) -> Image {
        let (rgba, depth) = if format.is_8bit() {
            let bytes = quantize_image(rgba, format);
            (
                bytes.iter().map(|&b| f32::from(b) / 255.0).collect(),
                Depth::Eight,
            )
        } else {
            (rgba.to_vec(), Depth::Float)
        };
        Image {
            name: name.to_string(),
            width,
            height,
            rgba,
            depth,
        }
    }

    /// The f64 reference as `format` stores it: quantised from f64 for the 8-bit formats; rounded
    /// to f32 for rgba32f (2^-24 relative, far below any tolerance worth stating).
    pub fn from_reference(reference: &ReferenceImage, format: OutputFormat) -> Image {
        let rgba: Vec<f32> = if format.is_8bit() {
            reference
                .pixels
                .iter()
                .flat_map(|p| {
                    let c = [p.color.x, p.color.y, p.color.z, 1.0].map(|v| v as f32);
                    quantize_pixel(c, format).map(|b| f32::from(b) / 255.0)
                })
                .collect()
        } else {
            reference.to_rgba32f()
        };
        Image {
            name: "f64 reference".to_string(),
            width: reference.width,
            height: reference.height,
            rgba,
            depth: if format.is_8bit() {
                Depth::Eight
            } else {
                Depth::Float
            },
        }
    }

    /// The pixel at (x, y).
    pub fn pixel(&self, x: u32, y: u32) -> [f32; 4] {
        let i = (y as usize * self.width as usize + x as usize) * 4;
        [
            self.rgba[i],
            self.rgba[i + 1],
            self.rgba[i + 2],
            self.rgba[i + 3],
        ]
    }

    /// RGB bytes as a display shows the image, what FLIP compares and the artifacts show: an 8-bit
    /// image's own bytes; a float image clamped and rounded, and sRGB-encoded first when `encode`
    /// (linear values, as an EXR holds them). Alpha is left out. NaN shows as 0.
    pub(crate) fn display_rgb8(&self, encode: bool) -> Vec<u8> {
        let format = match self.depth {
            Depth::Float if encode => OutputFormat::Srgb8,
            _ => OutputFormat::Rgba8,
        };
        self.rgba
            .chunks_exact(4)
            .flat_map(|p| {
                let [r, g, b, _] = quantize_pixel([p[0], p[1], p[2], p[3]], format);
                [r, g, b]
            })
            .collect()
    }

    /// Errors unless the image holds `width * height * 4` values (a hand-made image).
    pub(crate) fn check_len(&self) -> Result<()> {
        let expected = self.width as usize * self.height as usize * 4;
        if self.rgba.len() == expected {
            Ok(())
        } else {
            Err(Error::Compare {
                what: self.name.clone(),
                message: format!(
                    "{} values for {}x{} pixels; expected {expected}",
                    self.rgba.len(),
                    self.width,
                    self.height
                ),
            })
        }
    }
}
