//! The files of a frame's extra outputs (AOVs, `docs/outputs.md`): one OpenEXR file with a named
//! channel per value (`depth`, `position.X`, `normal.Y`, `uv.U`, `object_id`, `coverage`; floats
//! as f32, IDs as u32), or one file per output (OpenEXR for floats, 16-bit grey PNG for IDs). Every
//! file is written atomically, like the colour image. The images are in the lean core; writing
//! them needs the `images` cargo feature.

use std::path::PathBuf;

use crate::scene::Aov;

// The OpenEXR and PNG16 writers: codecs, so feature `images`.
#[cfg(feature = "images")]
mod files;
#[cfg(feature = "images")]
pub use files::{is_complete, write_aovs};

/// One channel's values, row-major, row 0 at the top.
#[derive(Debug, Clone, PartialEq)]
pub enum AovChannel {
    /// Floats: depth, position, normal, UV, coverage.
    F32(Vec<f32>),
    /// IDs.
    U32(Vec<u32>),
}

/// One output's channels, each named as its file holds it.
#[derive(Debug, Clone, PartialEq)]
pub struct AovImage {
    /// Which output.
    pub aov: Aov,
    /// Its channels: one for depth, the IDs and coverage, two for UV, three for position and
    /// normal.
    pub channels: Vec<(&'static str, AovChannel)>,
}

impl AovImage {
    /// The values of channel `name`.
    pub fn channel(&self, name: &str) -> Option<&AovChannel> {
        self.channels
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, c)| c)
    }
}

/// A frame's extra outputs, in the order the scene lists them.
#[derive(Debug, Clone, PartialEq)]
pub struct AovImages {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// One per output asked for.
    pub images: Vec<AovImage>,
}

impl AovImages {
    /// The image of `aov`, if it was asked for.
    pub fn get(&self, aov: Aov) -> Option<&AovImage> {
        self.images.iter().find(|i| i.aov == aov)
    }
}

/// A frame's extra outputs and the files they go to, as a batch's encoders take them.
#[derive(Debug)]
pub struct AovWrite {
    /// The images.
    pub images: AovImages,
    /// The files ([`crate::scene::Outputs::files`]).
    pub files: Vec<(Option<Aov>, PathBuf)>,
}
