//! The viewer's own target for [`Renderer::record`]: an RGBA32F colour image (multisampled, with a
//! single-sampled resolve image, for a multisampled scene) and a depth image at the window's size,
//! and the [`TargetDesc`] that describes them. The pass clears both and leaves the single-sampled
//! colour in `TRANSFER_SRC_OPTIMAL`, its writes made available to transfer reads by the render
//! pass's outgoing dependency ([`TargetDesc::subpass_dependencies`]), for the blit to the
//! swapchain image; its incoming dependency orders the next frame's clears after this frame's
//! blit, so both frames in flight share one target.
//!
//! **Lifetime.** A target is made for one size, sample count and depth convention and replaced
//! when one of them changes (a resize, a reload); the frames in flight retain it (an `Arc`) until
//! their fences, and [`ViewTarget::forget`] retires the renderer's framebuffers over its views
//! before it is let go (a later view could get the same handle).

use std::sync::Arc;

use ash::vk;

use crate::gpu::device::{Device, DEPTH_FORMAT};
use crate::gpu::image::Image;
use crate::render::{AttachmentDesc, DepthTest, Renderer, TargetDesc, TargetViews};
use crate::Result;

/// The lit pass's colour format: RGBA32F, as the headless target, so the blit's conversion to the
/// swapchain's 8-bit encoding is the same as before.
const COLOR_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// What a target is made for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct TargetShape {
    pub(crate) extent: vk::Extent2D,
    /// The scene's `image.samples`.
    pub(crate) samples: u32,
    /// The scene's depth convention.
    pub(crate) depth_test: DepthTest,
}

pub(crate) struct ViewTarget {
    shape: TargetShape,
    desc: TargetDesc,
    /// The single-sampled colour under MSAA (the colour attachment is resolved into it).
    resolve: Option<Image>,
    color: Image,
    depth: Image,
}

impl ViewTarget {
    pub(crate) fn new(device: &Arc<Device>, shape: TargetShape) -> Result<ViewTarget> {
        let msaa = shape.samples > 1;
        let transfer_src = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
        let mut desc = TargetDesc::new(COLOR_FORMAT, DEPTH_FORMAT, shape.depth_test);
        desc.samples = shape.samples;
        if msaa {
            // The multisampled colour is resolved, not kept.
            desc.color.store_op = vk::AttachmentStoreOp::DONT_CARE;
            desc.resolve = Some(AttachmentDesc {
                load_op: vk::AttachmentLoadOp::DONT_CARE,
                ..AttachmentDesc::cleared(COLOR_FORMAT, transfer_src)
            });
        } else {
            desc.color.final_layout = transfer_src;
        }
        let samples = vk::SampleCountFlags::from_raw(shape.samples);
        let attachment = |name: &str, samples, usage, format, aspect| {
            Image::attachment(device, name, shape.extent, format, samples, (usage, aspect))
        };
        let color_aspect = vk::ImageAspectFlags::COLOR;
        let kept = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
        let transient = vk::ImageUsageFlags::TRANSIENT_ATTACHMENT;
        let color_usage = if msaa {
            vk::ImageUsageFlags::COLOR_ATTACHMENT | transient
        } else {
            kept
        };
        let color = attachment(
            "viewer colour",
            samples,
            color_usage,
            COLOR_FORMAT,
            color_aspect,
        )?;
        let resolve = if msaa {
            let single = vk::SampleCountFlags::TYPE_1;
            let name = "viewer colour resolve";
            Some(attachment(name, single, kept, COLOR_FORMAT, color_aspect)?)
        } else {
            None
        };
        let depth = attachment(
            "viewer depth",
            samples,
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | transient,
            DEPTH_FORMAT,
            vk::ImageAspectFlags::DEPTH,
        )?;
        Ok(ViewTarget {
            shape,
            desc,
            resolve,
            color,
            depth,
        })
    }

    pub(crate) fn shape(&self) -> TargetShape {
        self.shape
    }

    pub(crate) fn desc(&self) -> &TargetDesc {
        &self.desc
    }

    pub(crate) fn views(&self) -> TargetViews {
        TargetViews {
            extent: self.shape.extent,
            color: self.color.view(),
            depth: self.depth.view(),
            resolve: self.resolve.as_ref().map(Image::view),
        }
    }

    /// The single-sampled image the pass leaves its colour in, in `TRANSFER_SRC_OPTIMAL`.
    pub(crate) fn output_image(&self) -> vk::Image {
        self.resolve.as_ref().unwrap_or(&self.color).raw()
    }

    /// Retires the renderer's framebuffers over this target's views; call before letting it go.
    pub(crate) fn forget(&self, renderer: &mut Renderer) {
        let views = self.views();
        for view in [views.color, views.depth].into_iter().chain(views.resolve) {
            renderer.forget_view(view);
        }
    }
}
