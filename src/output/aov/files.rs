//! The OpenEXR and 16-bit PNG writers of a frame's extra outputs (feature `images`).

use std::path::{Path, PathBuf};

use exr::prelude::{
    AnyChannel, AnyChannels, Blocks, Compression, Encoding, FlatSamples, Image, Layer,
    LayerAttributes, LineOrder, SmallVec, WritableImage,
};
use image::ImageEncoder;

use super::{AovChannel, AovImage, AovImages};
use crate::output::atomic::write_atomically_with;
use crate::scene::Aov;
use crate::{Error, Result};

/// Writes `images` to `files` (as [`crate::scene::Outputs::files`] names them: one file holding
/// every output, or one per output), each atomically. `color` is the frame's colour image, which
/// no output may overwrite.
pub fn write_aovs(
    images: &AovImages,
    files: &[(Option<Aov>, PathBuf)],
    color: &Path,
) -> Result<()> {
    for (aov, path) in files {
        if path == color {
            return Err(Error::Output {
                path: path.clone(),
                message: "image.aov_name names the colour image itself: give the outputs' file \
                          a name of its own"
                    .to_string(),
            });
        }
        match aov {
            None => write_layers(path, images, images.images.iter())?,
            Some(aov) => {
                let Some(image) = images.get(*aov) else {
                    return Err(Error::Internal("an output file for an output not drawn"));
                };
                match &image.channels[..] {
                    [(_, AovChannel::U32(ids))] => write_png16(path, ids, images)?,
                    _ => write_layers(path, images, std::iter::once(image))?,
                }
            }
        }
    }
    Ok(())
}

/// True when `path` holds a complete output file: a readable OpenEXR or PNG header (writes are
/// atomic, so an existing file is never partial).
pub fn is_complete(path: &Path) -> bool {
    let exr = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    if exr {
        exr::meta::MetaData::read_from_file(path, false).is_ok()
    } else {
        image::image_dimensions(path).is_ok()
    }
}

/// One OpenEXR file, one scan-line part (the most widely read kind), a channel per value: RLE,
/// lossless and fast.
fn write_layers<'a>(
    path: &Path,
    images: &AovImages,
    which: impl Iterator<Item = &'a AovImage>,
) -> Result<()> {
    let mut channels = SmallVec::new();
    for image in which {
        for (name, values) in &image.channels {
            let samples = match values {
                AovChannel::F32(v) => FlatSamples::F32(v.clone()),
                AovChannel::U32(v) => FlatSamples::U32(v.clone()),
            };
            channels.push(AnyChannel::new(*name, samples));
        }
    }
    let encoding = Encoding {
        compression: Compression::RLE,
        blocks: Blocks::ScanLines,
        line_order: LineOrder::Increasing,
    };
    let size = (images.width as usize, images.height as usize);
    let layer = Layer::new(
        size,
        LayerAttributes::default(),
        encoding,
        AnyChannels::sort(channels),
    );
    let image = Image::from_layer(layer);
    write_atomically_with(path, |file| {
        image.write().to_buffered(file).map_err(|e| Error::Output {
            path: path.to_path_buf(),
            message: format!("cannot write OpenEXR: {e}"),
        })
    })
}

/// IDs as a 16-bit grey PNG; an ID above 65535 does not fit and is an error naming the limit.
fn write_png16(path: &Path, ids: &[u32], images: &AovImages) -> Result<()> {
    let largest = ids.iter().copied().max().unwrap_or(0);
    if largest > u32::from(u16::MAX) {
        return Err(Error::Output {
            path: path.to_path_buf(),
            message: format!(
                "ID {largest} does not fit a 16-bit PNG (at most 65535): use image.aov_files = \
                 \"layers\", whose OpenEXR file holds u32 IDs"
            ),
        });
    }
    let values: Vec<u16> = ids.iter().map(|&id| id as u16).collect();
    write_atomically_with(path, |file| {
        image::codecs::png::PngEncoder::new(file)
            .write_image(
                bytemuck::cast_slice(&values),
                images.width,
                images.height,
                image::ExtendedColorType::L16,
            )
            .map_err(|e| Error::Output {
                path: path.to_path_buf(),
                message: format!("cannot write PNG: {e}"),
            })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame() -> AovImages {
        AovImages {
            width: 3,
            height: 2,
            images: vec![
                AovImage {
                    aov: Aov::Depth,
                    channels: vec![(
                        "depth",
                        AovChannel::F32(vec![1.0, 2.5, f32::INFINITY, 4.0, 5.0, 6.0]),
                    )],
                },
                AovImage {
                    aov: Aov::ObjectId,
                    channels: vec![("object_id", AovChannel::U32(vec![0, 1, 2, 3, 65535, 7]))],
                },
            ],
        }
    }

    #[test]
    fn layers_hold_every_channel_exactly() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f_aovs.exr");
        let images = frame();
        write_aovs(&images, &[(None, path.clone())], &dir.path().join("f.png")).unwrap();
        let read = exr::prelude::read_all_flat_layers_from_file(&path).unwrap();
        let layer = &read.layer_data[0];
        let channel = |name: &str| {
            layer
                .channel_data
                .list
                .iter()
                .find(|c| c.name.to_string() == name)
                .map(|c| c.sample_data.clone())
                .unwrap()
        };
        assert_eq!(
            channel("depth"),
            FlatSamples::F32(vec![1.0, 2.5, f32::INFINITY, 4.0, 5.0, 6.0])
        );
        assert_eq!(
            channel("object_id"),
            FlatSamples::U32(vec![0, 1, 2, 3, 65535, 7])
        );
    }

    #[test]
    fn ids_go_to_png16_and_large_ones_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f_object_id.png");
        let mut images = frame();
        let files = [(Some(Aov::ObjectId), path.clone())];
        write_aovs(&images, &files, &dir.path().join("f.png")).unwrap();
        let read = image::open(&path).unwrap().into_luma16();
        assert_eq!(read.as_raw(), &[0, 1, 2, 3, 65535, 7]);
        images.images[1].channels[0].1 = AovChannel::U32(vec![0, 1, 2, 3, 65536, 7]);
        std::fs::remove_file(&path).unwrap();
        let error = write_aovs(&images, &files, &dir.path().join("f.png")).unwrap_err();
        assert!(error.to_string().contains("65535"), "{error}");
        assert!(!path.exists(), "no partial file");
        // A template naming the colour image is refused.
        let color = dir.path().join("f.exr");
        let error = write_aovs(&frame(), &[(None, color.clone())], &color).unwrap_err();
        assert!(error.to_string().contains("colour image"), "{error}");
    }
}
