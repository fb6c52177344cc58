//! A textured scene's GPU side: its images as mipmapped textures (decoded, their mip chains built
//! on the host by `scene::texture`, uploaded through `gpu::texture::Uploader`), cached across
//! scenes by content and colour space ([`TextureCache`]); and per scene ([`SceneTextures`]) the
//! surface block (every material as `SurfaceStd140`) and a material descriptor set per material:
//! the block and the material's six maps, the 1x1 white texture in the place of each map it
//! lacks.
//!
//! **Lifetime.** Textures and samplers are shared (`Arc`) by the cache and every scene that uses
//! them; a scene keeps its own until it is dropped, which its owner does only after the last
//! submission that drew it. Uploads complete (the uploader waits) before the scene is returned,
//! so no frame can sample a texture being written.

use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::sync::Arc;

use ash::vk;

use super::uniforms::{pack_surface, SurfaceStd140, MAX_MATERIALS};
use crate::gpu::buffer::{Buffer, BufferDesc};
use crate::gpu::descriptors::{Descriptor, DescriptorSet};
use crate::gpu::device::Device;
use crate::gpu::handle::Owned;
use crate::gpu::texture::{sampler, Texture, Uploader};
use crate::scene::texture::{decode, mip_chain, Level, MapSlot, Sampler, TextureImage};
use crate::scene::Scene;
use crate::{Error, Result};

/// Descriptor types of a material set's bindings: the surface block, then one combined image
/// sampler per [`MapSlot`].
pub(crate) const MATERIAL_BINDINGS: [vk::DescriptorType; 7] = [
    vk::DescriptorType::UNIFORM_BUFFER,
    vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
    vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
    vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
    vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
    vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
    vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
];

/// A texture's identity: the image's name, its length and a hash of its bytes and size, and
/// whether it is sampled as sRGB.
type TextureKey = (String, usize, u64, bool);

/// Past this many cached textures, those no scene holds are dropped.
const TEXTURE_CACHE_LIMIT: usize = 64;

/// Textures and samplers by content, shared by the scenes of one renderer.
#[derive(Default)]
pub(crate) struct TextureCache {
    textures: HashMap<TextureKey, Arc<Texture>>,
    samplers: HashMap<(Sampler, u32), Arc<Owned<vk::Sampler>>>,
    white: Option<Arc<Texture>>,
}

fn key(image: &TextureImage, srgb: bool) -> TextureKey {
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    image.pixels.hash(&mut hasher);
    // RGBA8 texels are sized by the image, not by a header in the bytes.
    (image.width, image.height).hash(&mut hasher);
    (
        image.name.clone(),
        image.pixels.bytes().len(),
        hasher.finish(),
        srgb,
    )
}

/// The format a map's texels are sampled through: sRGB-decoded for the colour maps.
fn format(srgb: bool) -> vk::Format {
    if srgb {
        vk::Format::R8G8B8A8_SRGB
    } else {
        vk::Format::R8G8B8A8_UNORM
    }
}

impl TextureCache {
    /// The texture of `image` in the colour space `srgb`, uploaded on first use through
    /// `uploader` (made on first need). `path` names the scene in errors.
    fn texture(
        &mut self,
        device: &Arc<Device>,
        uploader: &mut Option<Uploader>,
        image: &TextureImage,
        srgb: bool,
        path: &std::path::Path,
    ) -> Result<Arc<Texture>> {
        let key = key(image, srgb);
        if let Some(texture) = self.textures.get(&key) {
            return Ok(Arc::clone(texture));
        }
        if self.textures.len() >= TEXTURE_CACHE_LIMIT {
            self.textures.retain(|_, t| Arc::strong_count(t) > 1);
        }
        let max = device.info.max_image_dimension_2d;
        let base = decode(image, max).map_err(|message| Error::SceneValue {
            path: path.to_path_buf(),
            key: format!("image {}", image.name),
            message,
        })?;
        let levels = mip_chain(base, srgb);
        let texture = Arc::new(self.upload(device, uploader, &image.name, srgb, &levels)?);
        self.textures.insert(key, Arc::clone(&texture));
        Ok(texture)
    }

    fn upload(
        &mut self,
        device: &Arc<Device>,
        uploader: &mut Option<Uploader>,
        name: &str,
        srgb: bool,
        levels: &[Level],
    ) -> Result<Texture> {
        let base = levels
            .first()
            .ok_or(Error::Internal("a mip chain has a level"))?;
        let texture = Texture::new(
            device,
            name,
            format(srgb),
            (base.width, base.height),
            levels.len() as u32,
        )?;
        let uploader = match uploader {
            Some(uploader) => uploader,
            None => uploader.insert(Uploader::new(device)?),
        };
        uploader.upload(&texture, levels)?;
        Ok(texture)
    }

    /// The 1x1 white texture bound where a material lacks a map.
    fn white(
        &mut self,
        device: &Arc<Device>,
        uploader: &mut Option<Uploader>,
    ) -> Result<Arc<Texture>> {
        if let Some(white) = &self.white {
            return Ok(Arc::clone(white));
        }
        let level = Level {
            width: 1,
            height: 1,
            rgba: vec![255; 4],
        };
        let white = Arc::new(self.upload(device, uploader, "white texture", false, &[level])?);
        self.white = Some(Arc::clone(&white));
        Ok(white)
    }

    fn sampler(
        &mut self,
        device: &Arc<Device>,
        desc: &Sampler,
        levels: u32,
    ) -> Result<Arc<Owned<vk::Sampler>>> {
        if let Some(s) = self.samplers.get(&(*desc, levels)) {
            return Ok(Arc::clone(s));
        }
        let made = Arc::new(sampler(device, desc, levels, "map sampler")?);
        self.samplers.insert((*desc, levels), Arc::clone(&made));
        Ok(made)
    }
}

/// A textured scene's surface block and material sets (module doc).
pub(crate) struct SceneTextures {
    // Drop order: the sets (with their pools) before what they point at.
    sets: Vec<DescriptorSet>,
    _surfaces: Buffer,
    _textures: Vec<Arc<Texture>>,
    _samplers: Vec<Arc<Owned<vk::Sampler>>>,
}

impl SceneTextures {
    /// Uploads what `scene`'s maps read (through `cache`) and writes a material set of
    /// `set_layout` per material.
    pub(crate) fn new(
        device: &Arc<Device>,
        set_layout: vk::DescriptorSetLayout,
        scene: &Scene,
        cache: &mut TextureCache,
    ) -> Result<SceneTextures> {
        let mut data = vec![SurfaceStd140::default(); MAX_MATERIALS];
        for (slot, material) in data.iter_mut().zip(&scene.materials) {
            *slot = pack_surface(material);
        }
        let mut surfaces = Buffer::new(
            device,
            &BufferDesc::upload(
                "surface block",
                size_of_val(data.as_slice()) as u64,
                vk::BufferUsageFlags::UNIFORM_BUFFER,
            ),
        )?;
        surfaces.write(&data)?;

        let mut uploader = None;
        let white = cache.white(device, &mut uploader)?;
        let mut textures = vec![Arc::clone(&white)];
        let mut samplers = Vec::new();
        let mut sets = Vec::with_capacity(scene.materials.len());
        for material in &scene.materials {
            let mut descriptors = vec![Descriptor::Buffer(
                vk::DescriptorType::UNIFORM_BUFFER,
                surfaces.raw(),
            )];
            for slot in MapSlot::ALL {
                let (texture, desc) = match material.surface.maps.get(slot) {
                    Some(map) => {
                        let image = scene
                            .images
                            .get(map.image)
                            .ok_or(Error::Internal("a map's image is the scene's"))?;
                        let texture = cache.texture(
                            device,
                            &mut uploader,
                            image,
                            slot.is_srgb(),
                            &scene.source,
                        )?;
                        (texture, map.sampler)
                    }
                    None => (Arc::clone(&white), Sampler::default()),
                };
                let levels = texture.levels();
                let sampler = cache.sampler(device, &desc, levels)?;
                descriptors.push(Descriptor::Image(vk::DescriptorImageInfo {
                    sampler: sampler.raw(),
                    image_view: texture.view(),
                    image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                }));
                textures.push(texture);
                samplers.push(sampler);
            }
            let set = DescriptorSet::new(
                device,
                set_layout,
                &MATERIAL_BINDINGS,
                &format!("material set {}", material.name),
            )?;
            // SAFETY: the set is new; the buffer, views and samplers are live and kept with it.
            unsafe { set.write(device, &descriptors) };
            sets.push(set);
        }
        if let Some(mut uploader) = uploader {
            uploader.flush()?;
        }
        Ok(SceneTextures {
            sets,
            _surfaces: surfaces,
            _textures: textures,
            _samplers: samplers,
        })
    }

    /// Every material's set, by material index.
    pub(crate) fn sets(&self) -> Vec<vk::DescriptorSet> {
        self.sets.iter().map(DescriptorSet::raw).collect()
    }
}
