//! PNG and JPEG, the formats maps are read in: the header (the size, checked) and the texels, with
//! the `image` crate (feature `images`). Without the feature both refuse, saying which feature the
//! build lacks; decoded RGBA8 texels ([`super::TexturePixels::Rgba8`]) need neither.

use super::Level;

/// Why an encoded image cannot be used in a build without the `images` feature.
#[cfg(not(feature = "images"))]
pub(crate) const UNAVAILABLE: &str =
    "PNG and JPEG maps need illum's `images` cargo feature (on by default, with `cli`), which this \
     build was made without";

/// An image of encoded bytes: the header must be a PNG or JPEG within `MAX_IMAGE_SIZE`.
#[cfg(feature = "images")]
pub(crate) fn image(
    name: String,
    encoded: std::sync::Arc<[u8]>,
) -> Result<super::TextureImage, String> {
    use crate::scene::MAX_IMAGE_SIZE;
    let (width, height) = png_or_jpeg(&encoded)?
        .into_dimensions()
        .map_err(|e| format!("cannot read the image header: {e}"))?;
    if width == 0 || height == 0 || width > MAX_IMAGE_SIZE || height > MAX_IMAGE_SIZE {
        return Err(format!(
            "the image is {width} x {height} texels: each side must be in 1..={MAX_IMAGE_SIZE}"
        ));
    }
    Ok(super::TextureImage {
        name,
        pixels: super::TexturePixels::Encoded(encoded),
        width,
        height,
    })
}

/// Without the `images` feature an encoded image is refused (the loaders' maps).
#[cfg(all(not(feature = "images"), feature = "scene-files"))]
pub(crate) fn image(
    _name: String,
    _encoded: std::sync::Arc<[u8]>,
) -> Result<super::TextureImage, String> {
    Err(UNAVAILABLE.to_string())
}

/// Decoded bytes a single image may take: its texels as RGBA8 and the decoder's own buffers.
#[cfg(feature = "images")]
const MAX_DECODE_BYTES: u64 = 1 << 30;

/// A reader of `encoded` that has checked it is a PNG or JPEG.
#[cfg(feature = "images")]
fn png_or_jpeg(encoded: &[u8]) -> Result<image::ImageReader<std::io::Cursor<&[u8]>>, String> {
    let reader = image::ImageReader::new(std::io::Cursor::new(encoded))
        .with_guessed_format()
        .map_err(|e| format!("cannot read the image: {e}"))?;
    match reader.format() {
        Some(image::ImageFormat::Png | image::ImageFormat::Jpeg) => Ok(reader),
        Some(other) => Err(format!(
            "{other:?} images are not supported: maps are PNG or JPEG"
        )),
        None => Err("not a PNG or JPEG image".to_string()),
    }
}

/// Decodes a PNG or JPEG to RGBA8, each channel as stored (8-bit and 16-bit channels rounded to 8
/// bits). Fails with a message that says why (not PNG or JPEG, damaged, larger than `max_size` in
/// either dimension).
#[cfg(feature = "images")]
pub(crate) fn decode(encoded: &[u8], max_size: u32) -> Result<Level, String> {
    let mut reader = png_or_jpeg(encoded)?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(max_size);
    limits.max_image_height = Some(max_size);
    limits.max_alloc = Some(MAX_DECODE_BYTES);
    reader.limits(limits);
    let decoded = reader.decode().map_err(|e| match e {
        image::ImageError::Limits(_) => format!(
            "the image is larger than {max_size} x {max_size} texels or than {} MiB decoded",
            MAX_DECODE_BYTES >> 20
        ),
        e => format!("cannot decode the image: {e}"),
    })?;
    let rgba = decoded.to_rgba8();
    Ok(Level {
        width: rgba.width(),
        height: rgba.height(),
        rgba: rgba.into_raw(),
    })
}

/// Without the `images` feature an encoded image is refused.
#[cfg(not(feature = "images"))]
pub(crate) fn decode(_encoded: &[u8], _max_size: u32) -> Result<Level, String> {
    Err(UNAVAILABLE.to_string())
}
