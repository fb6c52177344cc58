//! Reading the images that maps name: image files (scene files, MTL), each read once per
//! [`crate::scene::SceneLoader`], and the per-scene list the maps index ([`SceneImages`]).
//! A file that is not there is not an error: the caller warns and leaves the map out, as for a
//! missing MTL file. One that cannot be read or is not a PNG or JPEG is an error naming it.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::TextureImage;
use crate::input::{read_referenced, ReadError, ReadPolicy};

/// Most bytes one image file may hold; larger ones are refused before they are read.
pub(crate) const MAX_IMAGE_FILE_BYTES: u64 = 256 << 20;

/// Why an image could not be had.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum ImageFail {
    /// The file does not exist: warn, and leave the map out.
    Missing(String),
    /// The file exists but is not a usable image: an error.
    Bad(String),
}

/// An image from its encoded bytes: the header must be a PNG or JPEG within `MAX_IMAGE_SIZE`
/// (without the `images` feature, every one is refused, saying so).
pub(crate) fn from_encoded(name: String, encoded: Arc<[u8]>) -> Result<TextureImage, String> {
    super::codec::image(name, encoded)
}

/// Reads the image file at `path` under `policy` ([`crate::input`]: a regular file, inside
/// `--confine`, of at most [`MAX_IMAGE_FILE_BYTES`] or the policy's budget if smaller).
pub(crate) fn read_file(path: &Path, policy: &ReadPolicy) -> Result<TextureImage, ImageFail> {
    let shown = path.display().to_string();
    let budget = policy.max_file_bytes().min(MAX_IMAGE_FILE_BYTES);
    let capped = policy.clone().with_max_file_bytes(budget);
    let bytes = match read_referenced(path, &capped, None) {
        Ok(bytes) => bytes,
        Err(ReadError::Io { source, .. }) if source.kind() == std::io::ErrorKind::NotFound => {
            return Err(ImageFail::Missing(format!("{shown}: no such file")))
        }
        Err(e) => return Err(ImageFail::Bad(e.to_string())),
    };
    from_encoded(shown.clone(), bytes.into()).map_err(|e| ImageFail::Bad(format!("{shown}: {e}")))
}

/// Image files read by canonical path, kept across scenes by a [`crate::scene::SceneLoader`].
#[derive(Debug, Default)]
pub(crate) struct ImageFiles {
    /// How the files are read (the loader's policy).
    pub(crate) policy: ReadPolicy,
    files: HashMap<PathBuf, Result<TextureImage, ImageFail>>,
}

impl ImageFiles {
    /// The image file at `path` (made canonical when it exists), read once.
    pub(crate) fn get(&mut self, path: &Path) -> Result<TextureImage, ImageFail> {
        let key = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        let policy = &self.policy;
        self.files
            .entry(key)
            .or_insert_with(|| read_file(path, policy))
            .clone()
    }
}

/// The images of one scene, in the order the maps index them, each file once.
#[derive(Debug, Default)]
pub(crate) struct SceneImages {
    pub(crate) images: Vec<TextureImage>,
    by_name: HashMap<String, usize>,
}

impl SceneImages {
    /// The index of `image` in this scene, added on first use (by name: the file's path, or the
    /// model file and image index).
    pub(crate) fn add(&mut self, image: TextureImage) -> usize {
        if let Some(&index) = self.by_name.get(&image.name) {
            return index;
        }
        self.images.push(image);
        let index = self.images.len() - 1;
        self.by_name.insert(self.images[index].name.clone(), index);
        index
    }
}
