//! Sampled 2D images with a full mip chain ([`Texture`]), their upload through a bounded staging
//! buffer ([`Uploader`]), and samplers ([`sampler`]).
//!
//! **Upload.** Texels reach a texture only through the uploader's one host-visible staging buffer
//! of [`STAGING_BYTES`]: each level (or band of rows of a level too big for it) is copied into
//! it and recorded as a buffer-to-image copy; when the buffer is full the recorded copies are
//! submitted and waited for (a one-slot [`FrameRing`]), and the buffer is reused. The host thus
//! holds at most the staging buffer and the one image the caller is decoding. Each texture goes
//! UNDEFINED -> TRANSFER_DST_OPTIMAL before its first copy and -> SHADER_READ_ONLY_OPTIMAL after
//! its last, with the barrier making the copies visible to fragment-shader reads; the draws that
//! sample it are submitted after the upload's fence, so nothing else orders them.
//!
//! **Lifetime.** A texture is owned by whoever shares it (`Arc`); it outlives every submission
//! that samples it (the render-side caches keep it while a scene holds it).

use std::sync::Arc;

use ash::vk;

use super::buffer::{Buffer, BufferDesc};
use super::device::Device;
use super::frame_ring::FrameRing;
use super::handle::{destroy_sampler, Owned};
use super::memory::{BoundMemory, MemoryUse};
use crate::error::vk_err;
use crate::scene::texture::{Filter, Level, Sampler, Wrap};
use crate::{Error, Result};

/// Bytes of the staging buffer every upload goes through.
pub(crate) const STAGING_BYTES: u64 = 16 << 20;

/// A sampled, mipmapped 2D image with one view of every level.
pub(crate) struct Texture {
    device: Arc<Device>,
    raw: vk::Image,
    view: vk::ImageView,
    allocation: Option<BoundMemory>,
    levels: u32,
    /// Bytes of device memory it takes.
    pub(crate) bytes: u64,
}

impl Texture {
    /// A texture of `format` whose levels have the sizes of `levels` (the first is the base).
    pub(crate) fn new(
        device: &Arc<Device>,
        name: &str,
        format: vk::Format,
        (width, height): (u32, u32),
        levels: u32,
    ) -> Result<Texture> {
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D {
                width,
                height,
                depth: 1,
            })
            .mip_levels(levels)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid create info; destroyed in Drop.
        let raw =
            unsafe { device.raw.create_image(&info, None) }.map_err(vk_err("vkCreateImage"))?;
        let mut texture = Texture {
            device: Arc::clone(device),
            raw,
            view: vk::ImageView::null(),
            allocation: None,
            levels,
            bytes: 0,
        };
        // SAFETY: `raw` is a live image of this device.
        let requirements = unsafe { device.raw.get_image_memory_requirements(raw) };
        let allocation = device.allocate(name, requirements, MemoryUse::DeviceLocal, false)?;
        // SAFETY: the allocation satisfies the image's requirements and is bound once.
        unsafe {
            device
                .raw
                .bind_image_memory(raw, allocation.block.memory, allocation.block.offset)
        }
        .map_err(vk_err("vkBindImageMemory"))?;
        texture.bytes = requirements.size;
        texture.allocation = Some(allocation);
        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(format)
            .subresource_range(texture.range());
        // SAFETY: the image is live and bound to memory.
        texture.view = unsafe { device.raw.create_image_view(&view_info, None) }
            .map_err(vk_err("vkCreateImageView"))?;
        device.set_name(raw, name);
        device.set_name(texture.view, &format!("{name} view"));
        Ok(texture)
    }

    pub(crate) fn view(&self) -> vk::ImageView {
        self.view
    }

    /// Its mip levels.
    pub(crate) fn levels(&self) -> u32 {
        self.levels
    }

    fn range(&self) -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            base_mip_level: 0,
            level_count: self.levels,
            base_array_layer: 0,
            layer_count: 1,
        }
    }
}

impl Drop for Texture {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees the GPU is done with the image; the view goes first.
        unsafe {
            if self.view != vk::ImageView::null() {
                self.device.raw.destroy_image_view(self.view, None);
            }
            self.device.raw.destroy_image(self.raw, None);
        }
        if let Some(allocation) = self.allocation.take() {
            self.device.free(allocation);
        }
    }
}

/// Uploads levels into textures through one staging buffer (module doc).
pub(crate) struct Uploader {
    // Drop order: the ring (waiting for a pending upload) before the staging buffer it reads.
    ring: FrameRing<()>,
    staging: Buffer,
    /// Bytes of `staging` the recorded copies use.
    used: u64,
    /// Copies recorded since the last submission.
    copies: Vec<Copy>,
    /// Images an earlier submission already wrote (and left in SHADER_READ_ONLY_OPTIMAL).
    started: Vec<vk::Image>,
    device: Arc<Device>,
}

/// One buffer-to-image copy: `rows` rows of level `level` from row `first_row`.
struct Copy {
    image: vk::Image,
    /// The image's level count (its whole range, for the layout transitions).
    levels: u32,
    level: u32,
    offset: u64,
    width: u32,
    first_row: u32,
    rows: u32,
}

impl Uploader {
    /// An uploader on `device`'s queue; fails with a clear error where illum was lent no queue.
    pub(crate) fn new(device: &Arc<Device>) -> Result<Uploader> {
        // Only asked whether there is one; the guard is dropped at once.
        drop(device.queue().map_err(|_| {
            Error::InvalidUse {
                what: "a textured scene".to_string(),
                message: "uploading its textures needs a queue: lend illum one \
                      (ExternalContext::queue)"
                    .to_string(),
            }
        })?);
        Ok(Uploader {
            ring: FrameRing::new(device, 1, "texture upload")?,
            staging: Buffer::new(
                device,
                &BufferDesc {
                    name: "texture staging",
                    size: STAGING_BYTES,
                    usage: vk::BufferUsageFlags::TRANSFER_SRC,
                    location: MemoryUse::Upload,
                },
            )?,
            used: 0,
            copies: Vec::new(),
            started: Vec::new(),
            device: Arc::clone(device),
        })
    }

    /// Copies every level of `levels` (RGBA8, base first) into `texture`, submitting whenever the
    /// staging buffer fills.
    pub(crate) fn upload(&mut self, texture: &Texture, levels: &[Level]) -> Result<()> {
        for (level, texels) in (0u32..).zip(levels) {
            let row_bytes = u64::from(texels.width) * 4;
            let mut row = 0u32;
            while row < texels.height {
                if STAGING_BYTES - self.used < row_bytes {
                    self.flush()?;
                }
                let fit = (STAGING_BYTES - self.used) / row_bytes;
                let rows = u64::from(texels.height - row).min(fit) as u32;
                let start = (u64::from(row) * row_bytes) as usize;
                let end = start + (u64::from(rows) * row_bytes) as usize;
                let texel_bytes = texels
                    .rgba
                    .get(start..end)
                    .ok_or(Error::Internal("a level holds width x height texels"))?;
                self.staging.write_at(self.used, texel_bytes)?;
                self.copies.push(Copy {
                    image: texture.raw,
                    levels: texture.levels,
                    level,
                    offset: self.used,
                    width: texels.width,
                    first_row: row,
                    rows,
                });
                // Copies start at a multiple of 4 bytes (the texel size), as Vulkan requires.
                self.used += u64::from(rows) * row_bytes;
                row += rows;
            }
        }
        Ok(())
    }

    /// Records, submits and waits for every copy recorded so far.
    pub(crate) fn flush(&mut self) -> Result<()> {
        if self.copies.is_empty() {
            return Ok(());
        }
        let copies = std::mem::take(&mut self.copies);
        let (device, staging, started) = (&self.device, self.staging.raw(), &self.started);
        self.ring
            .run(|cmd| record_copies(device, cmd, staging, &copies, started))?;
        for c in &copies {
            if !self.started.contains(&c.image) {
                self.started.push(c.image);
            }
        }
        self.used = 0;
        Ok(())
    }
}

/// Every image the copies write to TRANSFER_DST_OPTIMAL (from UNDEFINED on its first submission,
/// discarding nothing that was written; from SHADER_READ_ONLY_OPTIMAL when an earlier submission
/// wrote its first levels), the copies, then every image to SHADER_READ_ONLY_OPTIMAL, visible to
/// fragment-shader reads.
fn record_copies(
    device: &Device,
    cmd: vk::CommandBuffer,
    staging: vk::Buffer,
    copies: &[Copy],
    started: &[vk::Image],
) {
    let mut images: Vec<(vk::Image, u32)> = Vec::new();
    for c in copies {
        if !images.iter().any(|(i, _)| *i == c.image) {
            images.push((c.image, c.levels));
        }
    }
    let range = |levels: u32| vk::ImageSubresourceRange {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        base_mip_level: 0,
        level_count: levels,
        base_array_layer: 0,
        layer_count: 1,
    };
    let to_transfer: Vec<vk::ImageMemoryBarrier> = images
        .iter()
        .map(|&(image, levels)| {
            let old = if started.contains(&image) {
                vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL
            } else {
                vk::ImageLayout::UNDEFINED
            };
            vk::ImageMemoryBarrier::default()
                .dst_access_mask(vk::AccessFlags::TRANSFER_WRITE)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .old_layout(old)
                .new_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
                .image(image)
                .subresource_range(range(levels))
        })
        .collect();
    // SAFETY: cmd is recording outside a render pass; the images and the staging buffer are live
    // until the submission's fence has been waited (the uploader's flush waits).
    unsafe {
        device.raw.cmd_pipeline_barrier(
            cmd,
            vk::PipelineStageFlags::TOP_OF_PIPE,
            vk::PipelineStageFlags::TRANSFER,
            vk::DependencyFlags::empty(),
            &[],
            &[],
            &to_transfer,
        );
        for c in copies {
            let region = vk::BufferImageCopy {
                buffer_offset: c.offset,
                buffer_row_length: 0,
                buffer_image_height: 0,
                image_subresource: vk::ImageSubresourceLayers {
                    aspect_mask: vk::ImageAspectFlags::COLOR,
                    mip_level: c.level,
                    base_array_layer: 0,
                    layer_count: 1,
                },
                image_offset: vk::Offset3D {
                    x: 0,
                    y: c.first_row as i32,
                    z: 0,
                },
                image_extent: vk::Extent3D {
                    width: c.width,
                    height: c.rows,
                    depth: 1,
                },
            };
            device.raw.cmd_copy_buffer_to_image(
                cmd,
                staging,
                c.image,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[region],
            );
        }
    }
    let to_read: Vec<vk::ImageMemoryBarrier> = images
        .iter()
        .map(|&(image, levels)| {
            vk::ImageMemoryBarrier::default()
                .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
                .dst_access_mask(vk::AccessFlags::SHADER_READ)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .old_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
                .new_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)
                .image(image)
                .subresource_range(range(levels))
        })
        .collect();
    // SAFETY: as above.
    unsafe {
        device.raw.cmd_pipeline_barrier(
            cmd,
            vk::PipelineStageFlags::TRANSFER,
            vk::PipelineStageFlags::FRAGMENT_SHADER,
            vk::DependencyFlags::empty(),
            &[],
            &[],
            &to_read,
        );
    }
}

/// A sampler for `desc` over a texture of `levels` mip levels.
pub(crate) fn sampler(
    device: &Arc<Device>,
    desc: &Sampler,
    levels: u32,
    name: &str,
) -> Result<Owned<vk::Sampler>> {
    let filter = |f: Filter| match f {
        Filter::Nearest => vk::Filter::NEAREST,
        Filter::Linear => vk::Filter::LINEAR,
    };
    let wrap = |w: Wrap| match w {
        Wrap::Repeat => vk::SamplerAddressMode::REPEAT,
        Wrap::MirroredRepeat => vk::SamplerAddressMode::MIRRORED_REPEAT,
        Wrap::ClampToEdge => vk::SamplerAddressMode::CLAMP_TO_EDGE,
    };
    // Without mipmaps only the base level is sampled: maxLod 0 (Vulkan's way of saying so).
    let (mipmap_mode, max_lod) = match desc.mipmap {
        Some(Filter::Nearest) => (vk::SamplerMipmapMode::NEAREST, levels as f32),
        Some(Filter::Linear) => (vk::SamplerMipmapMode::LINEAR, levels as f32),
        None => (vk::SamplerMipmapMode::NEAREST, 0.0),
    };
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(filter(desc.mag))
        .min_filter(filter(desc.min))
        .mipmap_mode(mipmap_mode)
        .address_mode_u(wrap(desc.wrap_s))
        .address_mode_v(wrap(desc.wrap_t))
        .address_mode_w(vk::SamplerAddressMode::REPEAT)
        .min_lod(0.0)
        .max_lod(max_lod);
    // SAFETY: valid create info; the sampler is destroyed by its owner.
    let raw =
        unsafe { device.raw.create_sampler(&info, None) }.map_err(vk_err("vkCreateSampler"))?;
    Ok(Owned::new(device, raw, name, destroy_sampler))
}
