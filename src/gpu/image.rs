//! 2D images with their memory and one view, for render targets.

use std::sync::Arc;

use super::memory::{BoundMemory, MemoryUse};
use ash::vk;

use super::device::Device;
use crate::error::vk_err;
use crate::Result;

/// A GPU-only 2D render-target image.
#[derive(Debug, Clone)]
pub(crate) struct ImageDesc<'a> {
    pub(crate) name: &'a str,
    pub(crate) extent: vk::Extent2D,
    pub(crate) format: vk::Format,
    pub(crate) samples: vk::SampleCountFlags,
    pub(crate) usage: vk::ImageUsageFlags,
    pub(crate) aspect: vk::ImageAspectFlags,
}

pub(crate) struct Image {
    device: Arc<Device>,
    raw: vk::Image,
    view: vk::ImageView,
    allocation: Option<BoundMemory>,
}

impl Image {
    /// An attachment of `extent` and `format` at `samples`, used as `usage`, with a view of
    /// `aspect`.
    pub(crate) fn attachment(
        device: &Arc<Device>,
        name: &str,
        extent: vk::Extent2D,
        format: vk::Format,
        samples: vk::SampleCountFlags,
        (usage, aspect): (vk::ImageUsageFlags, vk::ImageAspectFlags),
    ) -> Result<Image> {
        let desc = ImageDesc {
            name,
            extent,
            format,
            samples,
            usage,
            aspect,
        };
        Image::new(device, &desc)
    }

    pub(crate) fn new(device: &Arc<Device>, desc: &ImageDesc<'_>) -> Result<Image> {
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(desc.format)
            .extent(vk::Extent3D {
                width: desc.extent.width,
                height: desc.extent.height,
                depth: 1,
            })
            .mip_levels(1)
            .array_layers(1)
            .samples(desc.samples)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid create info; destroyed in Drop.
        let raw =
            unsafe { device.raw.create_image(&info, None) }.map_err(vk_err("vkCreateImage"))?;
        let mut image = Image {
            device: Arc::clone(device),
            raw,
            view: vk::ImageView::null(),
            allocation: None,
        };
        // SAFETY: `raw` is a live image of this device.
        let requirements = unsafe { device.raw.get_image_memory_requirements(raw) };
        let allocation = device.allocate(desc.name, requirements, MemoryUse::DeviceLocal, false)?;
        // SAFETY: the allocation satisfies the image's requirements and is bound once.
        unsafe {
            device
                .raw
                .bind_image_memory(raw, allocation.block.memory, allocation.block.offset)
        }
        .map_err(vk_err("vkBindImageMemory"))?;
        image.allocation = Some(allocation);
        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(desc.format)
            .subresource_range(subresource_range(desc.aspect));
        // SAFETY: the image is live and bound to memory.
        image.view = unsafe { device.raw.create_image_view(&view_info, None) }
            .map_err(vk_err("vkCreateImageView"))?;
        device.set_name(raw, desc.name);
        device.set_name(image.view, &format!("{} view", desc.name));
        Ok(image)
    }

    pub(crate) fn raw(&self) -> vk::Image {
        self.raw
    }

    pub(crate) fn view(&self) -> vk::ImageView {
        self.view
    }
}

/// The whole of a single-mip, single-layer image.
pub(crate) fn subresource_range(aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: aspect,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    }
}

impl Drop for Image {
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
