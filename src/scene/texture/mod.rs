//! Texture maps as a scene describes them: the images (kept encoded, PNG or JPEG, until a device
//! uploads them or the f64 reference samples them, or given already decoded as RGBA8 texels), and
//! per material which image each map reads, with which sampler, UV set and UV transform
//! (`docs/scene-format.md`, "Textures").
//!
//! Everything here is plain data and pure functions: decoding and the mip chain (`levels`) are
//! the same for the GPU upload and the reference, so both sample the same texels. What the
//! shaders compute from the texels (the per-fragment material) is in the contract; the f64 mirror
//! of the sampling is `reference::texture`.
//!
//! Decoding PNG and JPEG (`codec`) needs the `images` cargo feature; RGBA8 texels
//! ([`TexturePixels::Rgba8`], [`TextureImage::from_rgba8`]) need nothing, so a programmatic scene
//! is textured in the lean core too.
//!
//! **Lifetime.** An image's bytes are shared (`Arc`) by every scene that loaded the same file
//! through one `SceneLoader`; decoded texels live only while a device uploads them.

pub(crate) mod codec;
mod levels;
#[cfg(feature = "scene-files")]
pub(crate) mod load;

use std::sync::Arc;

use glam::DVec2;

pub use levels::{decode, mip_chain, srgb_to_linear, Level};

use super::MAX_IMAGE_SIZE;
use crate::{Error, Result};

/// An image that maps read: its texels, encoded or not, and its size.
#[derive(Debug, Clone, PartialEq)]
pub struct TextureImage {
    /// Names it in messages: the file, or `model.glb: images[3]`.
    pub name: String,
    /// The texels.
    pub pixels: TexturePixels,
    /// Width in texels, in `1..=MAX_IMAGE_SIZE`.
    pub width: u32,
    /// Height in texels, in `1..=MAX_IMAGE_SIZE`.
    pub height: u32,
}

/// The texels of a [`TextureImage`].
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum TexturePixels {
    /// A PNG or JPEG file's bytes (what scene files, MTL and glTF name), decoded when a device
    /// uploads them or the reference samples them; decoding needs the `images` cargo feature.
    Encoded(Arc<[u8]>),
    /// Decoded texels: 8-bit RGBA, row 0 at the top (UV (0, 0) is the top-left texel),
    /// `width * height * 4` bytes, each channel as stored (the map's slot decides whether its
    /// colour is sRGB). What an engine hands over, with or without the `images` feature.
    Rgba8(Arc<[u8]>),
}

impl TexturePixels {
    /// The bytes, encoded or not.
    pub fn bytes(&self) -> &[u8] {
        match self {
            TexturePixels::Encoded(bytes) | TexturePixels::Rgba8(bytes) => bytes,
        }
    }
}

impl TextureImage {
    /// An image of decoded RGBA8 texels ([`TexturePixels::Rgba8`]), named `name` in messages.
    /// Fails with [`Error::InvalidUse`] when a side is outside `1..=MAX_IMAGE_SIZE` or `rgba` is
    /// not `width * height * 4` bytes.
    pub fn from_rgba8(
        name: impl Into<String>,
        width: u32,
        height: u32,
        rgba: impl Into<Arc<[u8]>>,
    ) -> Result<TextureImage> {
        let name = name.into();
        let rgba = rgba.into();
        let fail = |message: String| Error::InvalidUse {
            what: format!("texture image {name:?}"),
            message,
        };
        if width == 0 || height == 0 || width > MAX_IMAGE_SIZE || height > MAX_IMAGE_SIZE {
            return Err(fail(format!(
                "{width} x {height} texels: each side must be in 1..={MAX_IMAGE_SIZE}"
            )));
        }
        let expected = u64::from(width) * u64::from(height) * 4;
        if rgba.len() as u64 != expected {
            return Err(fail(format!(
                "{} bytes of RGBA8 texels, where {width} x {height} texels take {expected}",
                rgba.len()
            )));
        }
        Ok(TextureImage {
            name,
            pixels: TexturePixels::Rgba8(rgba),
            width,
            height,
        })
    }

    /// An image of a PNG or JPEG file's bytes ([`TexturePixels::Encoded`]), its size read from
    /// the header, named `name` in messages. Fails with [`Error::InvalidUse`] when the bytes are
    /// not a PNG or JPEG, or a side is outside `1..=MAX_IMAGE_SIZE`.
    #[cfg(feature = "images")]
    pub fn from_encoded(
        name: impl Into<String>,
        encoded: impl Into<Arc<[u8]>>,
    ) -> Result<TextureImage> {
        let name = name.into();
        codec::image(name.clone(), encoded.into()).map_err(|message| Error::InvalidUse {
            what: format!("texture image {name:?}"),
            message,
        })
    }
}

/// How a coordinate outside [0, 1) wraps (glTF's and Vulkan's address modes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Wrap {
    /// The fractional part: the image tiles.
    #[default]
    Repeat,
    /// Tiles, every other copy mirrored.
    MirroredRepeat,
    /// The edge texel continues.
    ClampToEdge,
}

/// A texel filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Filter {
    /// The texel the coordinate falls in.
    Nearest,
    /// The four texels around it, weighted (bilinear).
    #[default]
    Linear,
}

/// How a map is sampled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Sampler {
    /// Wrap of u.
    pub wrap_s: Wrap,
    /// Wrap of v.
    pub wrap_t: Wrap,
    /// Filter when magnified.
    pub mag: Filter,
    /// Filter within a mip level when minified.
    pub min: Filter,
    /// Filter between mip levels; `None`: the base level only.
    pub mipmap: Option<Filter>,
}

impl Default for Sampler {
    /// Repeat, linear, trilinear mipmaps: the contract's and glTF's usual choice.
    fn default() -> Self {
        Sampler {
            wrap_s: Wrap::Repeat,
            wrap_t: Wrap::Repeat,
            mag: Filter::Linear,
            min: Filter::Linear,
            mipmap: Some(Filter::Linear),
        }
    }
}

/// KHR_texture_transform's transform of a map's UVs: `uv' = offset + R(rotation) (scale * uv)`,
/// with `u' = cos r u + sin r v`, `v' = -sin r u + cos r v` for the rotation part.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UvTransform {
    /// Added last.
    pub offset: DVec2,
    /// Radians.
    pub rotation: f64,
    /// Applied first, per component.
    pub scale: DVec2,
}

impl Default for UvTransform {
    fn default() -> Self {
        UvTransform {
            offset: DVec2::ZERO,
            rotation: 0.0,
            scale: DVec2::ONE,
        }
    }
}

impl UvTransform {
    /// The transform as the rows of a 2x3 affine matrix: `u' = m[0] . (u, v, 1)`,
    /// `v' = m[1] . (u, v, 1)`.
    pub fn rows(&self) -> [[f64; 3]; 2] {
        let (s, c) = self.rotation.sin_cos();
        let (sx, sy) = (self.scale.x, self.scale.y);
        [
            [c * sx, s * sy, self.offset.x],
            [-s * sx, c * sy, self.offset.y],
        ]
    }

    /// `uv` transformed, in f64.
    pub fn apply(&self, uv: DVec2) -> DVec2 {
        let [r0, r1] = self.rows();
        DVec2::new(
            r0[0] * uv.x + r0[1] * uv.y + r0[2],
            r1[0] * uv.x + r1[1] * uv.y + r1[2],
        )
    }
}

/// One map of a material: the image it reads and how.
#[derive(Debug, Clone, PartialEq)]
pub struct TextureMap {
    /// Index into [`super::Scene::images`].
    pub image: usize,
    /// The sampler.
    pub sampler: Sampler,
    /// The mesh's UV set it reads: 0 or 1.
    pub uv_set: u32,
    /// Its UV transform.
    pub transform: UvTransform,
}

/// Which maps a material has (`docs/scene-format.md`, "Textures"; the glTF mapping).
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialMaps {
    /// sRGB; multiplies k_d and k_a (glTF: the base colour); its alpha is the coverage.
    pub diffuse: Option<TextureMap>,
    /// sRGB; multiplies k_s (scene files and MTL).
    pub specular: Option<TextureMap>,
    /// sRGB; multiplies the emission.
    pub emission: Option<TextureMap>,
    /// Linear, tangent space, +Y up; its x and y scaled by `normal_scale`.
    pub normal: Option<TextureMap>,
    /// Scales the normal map's x and y.
    pub normal_scale: f64,
    /// Linear, red channel; scales the ambient term by `1 + occlusion_strength (ao - 1)`.
    pub occlusion: Option<TextureMap>,
    /// How much the occlusion map applies, 0..=1.
    pub occlusion_strength: f64,
    /// glTF: linear, blue is metallic and green roughness.
    pub metallic_roughness: Option<TextureMap>,
}

impl Default for MaterialMaps {
    fn default() -> Self {
        MaterialMaps {
            diffuse: None,
            specular: None,
            emission: None,
            normal: None,
            normal_scale: 1.0,
            occlusion: None,
            occlusion_strength: 1.0,
            metallic_roughness: None,
        }
    }
}

/// The map slots, in the order of the material descriptor set's image bindings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MapSlot {
    /// [`MaterialMaps::diffuse`].
    Diffuse,
    /// [`MaterialMaps::specular`].
    Specular,
    /// [`MaterialMaps::emission`].
    Emission,
    /// [`MaterialMaps::normal`].
    Normal,
    /// [`MaterialMaps::occlusion`].
    Occlusion,
    /// [`MaterialMaps::metallic_roughness`].
    MetallicRoughness,
}

impl MapSlot {
    /// Every slot, in binding order.
    pub const ALL: [MapSlot; 6] = [
        MapSlot::Diffuse,
        MapSlot::Specular,
        MapSlot::Emission,
        MapSlot::Normal,
        MapSlot::Occlusion,
        MapSlot::MetallicRoughness,
    ];

    /// Whether the map's texels are sRGB-encoded colours (decoded per texel before filtering).
    pub fn is_srgb(self) -> bool {
        matches!(
            self,
            MapSlot::Diffuse | MapSlot::Specular | MapSlot::Emission
        )
    }

    /// The key that names it in scene files.
    pub fn key(self) -> &'static str {
        match self {
            MapSlot::Diffuse => "diffuse_map",
            MapSlot::Specular => "specular_map",
            MapSlot::Emission => "emission_map",
            MapSlot::Normal => "normal_map",
            MapSlot::Occlusion => "occlusion_map",
            MapSlot::MetallicRoughness => "metallic_roughness_map",
        }
    }
}

/// A UV channel: a UV set and the transform applied to it.
pub type UvChannel = (u32, UvTransform);

/// How a material's maps share the two UV channels a textured pass interpolates: channel 0 is the
/// first map's (set, transform) in [`MapSlot`] order, channel 1 the first that differs; each map
/// reads the channel equal to its own. A map that matches neither (a third combination) reads
/// channel 0, and `uv_channels` says so by returning it in the third place.
#[derive(Debug, Clone, PartialEq)]
pub struct UvChannels {
    /// The two channels (the second repeats the first when one suffices).
    pub channels: [UvChannel; 2],
    /// Per [`MapSlot`] (binding order), whether that map reads channel 1.
    pub reads_second: [bool; 6],
    /// The first map that could not be given its own channel, if any.
    pub unmatched: Option<MapSlot>,
}

impl MaterialMaps {
    /// The material's UV channels (see [`UvChannels`]).
    pub fn uv_channels(&self) -> UvChannels {
        let mut channels: Vec<UvChannel> = Vec::new();
        let mut reads_second = [false; 6];
        let mut unmatched = None;
        for (k, slot) in MapSlot::ALL.into_iter().enumerate() {
            let Some(map) = self.get(slot) else { continue };
            let own = (map.uv_set, map.transform);
            match channels.iter().position(|c| *c == own) {
                Some(i) => reads_second[k] = i == 1,
                None if channels.len() < 2 => {
                    channels.push(own);
                    reads_second[k] = channels.len() == 2;
                }
                None => {
                    unmatched.get_or_insert(slot);
                }
            }
        }
        let first = channels
            .first()
            .copied()
            .unwrap_or((0, UvTransform::default()));
        let second = channels.get(1).copied().unwrap_or(first);
        UvChannels {
            channels: [first, second],
            reads_second,
            unmatched,
        }
    }

    /// The map in `slot`.
    pub fn get(&self, slot: MapSlot) -> Option<&TextureMap> {
        match slot {
            MapSlot::Diffuse => self.diffuse.as_ref(),
            MapSlot::Specular => self.specular.as_ref(),
            MapSlot::Emission => self.emission.as_ref(),
            MapSlot::Normal => self.normal.as_ref(),
            MapSlot::Occlusion => self.occlusion.as_ref(),
            MapSlot::MetallicRoughness => self.metallic_roughness.as_ref(),
        }
    }

    /// The map in `slot`, to set or clear.
    pub fn get_mut(&mut self, slot: MapSlot) -> &mut Option<TextureMap> {
        match slot {
            MapSlot::Diffuse => &mut self.diffuse,
            MapSlot::Specular => &mut self.specular,
            MapSlot::Emission => &mut self.emission,
            MapSlot::Normal => &mut self.normal,
            MapSlot::Occlusion => &mut self.occlusion,
            MapSlot::MetallicRoughness => &mut self.metallic_roughness,
        }
    }

    /// The maps present, with their slots.
    pub fn iter(&self) -> impl Iterator<Item = (MapSlot, &TextureMap)> {
        MapSlot::ALL
            .into_iter()
            .filter_map(|slot| self.get(slot).map(|m| (slot, m)))
    }

    /// True when the material samples nothing.
    pub fn is_empty(&self) -> bool {
        self.iter().next().is_none()
    }
}
