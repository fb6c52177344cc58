//! The offscreen target of the lit pass: a multisampled (or single-sampled) RGBA32F colour
//! attachment, a D32_SFLOAT depth attachment, a single-sampled resolve attachment when MSAA is on, the
//! classic render pass over them and its framebuffer.
//!
//! A classic render pass (not dynamic rendering) because validation layer 1.3.239 applies
//! synchronisation validation only to render-pass attachments. The pass leaves the image to read back
//! in `TRANSFER_SRC_OPTIMAL`; its external dependencies order (a) the previous use's transfer read and
//! attachment writes before this use's clears, and (b) this pass's colour/resolve writes before the
//! transfer read that follows.

use std::sync::Arc;

use ash::vk;

use crate::error::vk_err;
use crate::gpu::device::{Device, COLOR_FORMAT, DEPTH_FORMAT};
use crate::gpu::handle::{destroy_framebuffer, destroy_render_pass, Owned};
use crate::gpu::image::{Image, ImageDesc};
use crate::Result;

pub(crate) struct RenderTarget {
    pub(crate) extent: vk::Extent2D,
    pub(crate) samples: vk::SampleCountFlags,
    // Field order is drop order: framebuffer and pass before the images they reference.
    pub(crate) framebuffer: Owned<vk::Framebuffer>,
    pub(crate) render_pass: Owned<vk::RenderPass>,
    /// The image that holds the final single-sampled colour (the resolve target under MSAA).
    resolve: Option<Image>,
    color: Image,
    _depth: Image,
}

impl RenderTarget {
    pub(crate) fn new(
        device: &Arc<Device>,
        extent: vk::Extent2D,
        sample_count: u32,
    ) -> Result<RenderTarget> {
        let samples = vk::SampleCountFlags::from_raw(sample_count);
        let msaa = sample_count > 1;
        let color = Image::new(
            device,
            &ImageDesc {
                name: "lit pass colour",
                extent,
                format: COLOR_FORMAT,
                samples,
                usage: if msaa {
                    vk::ImageUsageFlags::COLOR_ATTACHMENT
                        | vk::ImageUsageFlags::TRANSIENT_ATTACHMENT
                } else {
                    vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC
                },
                aspect: vk::ImageAspectFlags::COLOR,
            },
        )?;
        let depth = Image::new(
            device,
            &ImageDesc {
                name: "lit pass depth",
                extent,
                format: DEPTH_FORMAT,
                samples,
                usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
                    | vk::ImageUsageFlags::TRANSIENT_ATTACHMENT,
                aspect: vk::ImageAspectFlags::DEPTH,
            },
        )?;
        let resolve = if msaa {
            Some(Image::new(
                device,
                &ImageDesc {
                    name: "lit pass resolve",
                    extent,
                    format: COLOR_FORMAT,
                    samples: vk::SampleCountFlags::TYPE_1,
                    usage: vk::ImageUsageFlags::COLOR_ATTACHMENT
                        | vk::ImageUsageFlags::TRANSFER_SRC,
                    aspect: vk::ImageAspectFlags::COLOR,
                },
            )?)
        } else {
            None
        };
        let render_pass = create_render_pass(device, samples, msaa)?;
        let mut views = vec![color.view(), depth.view()];
        if let Some(resolve) = &resolve {
            views.push(resolve.view());
        }
        let info = vk::FramebufferCreateInfo::default()
            .render_pass(render_pass.raw())
            .attachments(&views)
            .width(extent.width)
            .height(extent.height)
            .layers(1);
        // SAFETY: the views match the render pass's attachments in format and sample count.
        let raw = unsafe { device.raw.create_framebuffer(&info, None) }
            .map_err(vk_err("vkCreateFramebuffer"))?;
        let framebuffer = Owned::new(device, raw, "lit pass framebuffer", destroy_framebuffer);
        Ok(RenderTarget {
            extent,
            samples,
            framebuffer,
            render_pass,
            resolve,
            color,
            _depth: depth,
        })
    }

    /// The single-sampled image holding the result, in `TRANSFER_SRC_OPTIMAL` after the pass.
    pub(crate) fn output_image(&self) -> vk::Image {
        self.resolve.as_ref().unwrap_or(&self.color).raw()
    }
}

fn create_render_pass(
    device: &Arc<Device>,
    samples: vk::SampleCountFlags,
    msaa: bool,
) -> Result<Owned<vk::RenderPass>> {
    let color = vk::AttachmentDescription::default()
        .format(COLOR_FORMAT)
        .samples(samples)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(if msaa {
            vk::AttachmentStoreOp::DONT_CARE
        } else {
            vk::AttachmentStoreOp::STORE
        })
        .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
        .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
        .initial_layout(vk::ImageLayout::UNDEFINED)
        .final_layout(if msaa {
            vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL
        } else {
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL
        });
    let depth = vk::AttachmentDescription::default()
        .format(DEPTH_FORMAT)
        .samples(samples)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::DONT_CARE)
        .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
        .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
        .initial_layout(vk::ImageLayout::UNDEFINED)
        .final_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL);
    let resolve = vk::AttachmentDescription::default()
        .format(COLOR_FORMAT)
        .samples(vk::SampleCountFlags::TYPE_1)
        .load_op(vk::AttachmentLoadOp::DONT_CARE)
        .store_op(vk::AttachmentStoreOp::STORE)
        .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
        .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
        .initial_layout(vk::ImageLayout::UNDEFINED)
        .final_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL);
    let mut attachments = vec![color, depth];
    if msaa {
        attachments.push(resolve);
    }
    let color_refs = [vk::AttachmentReference {
        attachment: 0,
        layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
    }];
    let depth_ref = vk::AttachmentReference {
        attachment: 1,
        layout: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
    };
    let resolve_refs = [vk::AttachmentReference {
        attachment: 2,
        layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
    }];
    let mut subpass = vk::SubpassDescription::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .color_attachments(&color_refs)
        .depth_stencil_attachment(&depth_ref);
    if msaa {
        subpass = subpass.resolve_attachments(&resolve_refs);
    }
    let attachment_stages = vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT
        | vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS
        | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS;
    let dependencies = [
        vk::SubpassDependency::default()
            .src_subpass(vk::SUBPASS_EXTERNAL)
            .dst_subpass(0)
            .src_stage_mask(vk::PipelineStageFlags::TRANSFER | attachment_stages)
            .src_access_mask(
                vk::AccessFlags::COLOR_ATTACHMENT_WRITE
                    | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
            )
            .dst_stage_mask(attachment_stages)
            .dst_access_mask(
                vk::AccessFlags::COLOR_ATTACHMENT_WRITE
                    | vk::AccessFlags::COLOR_ATTACHMENT_READ
                    | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ
                    | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
            ),
        vk::SubpassDependency::default()
            .src_subpass(0)
            .dst_subpass(vk::SUBPASS_EXTERNAL)
            .src_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
            .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags::TRANSFER)
            .dst_access_mask(vk::AccessFlags::TRANSFER_READ),
    ];
    let subpasses = [subpass];
    let info = vk::RenderPassCreateInfo::default()
        .attachments(&attachments)
        .subpasses(&subpasses)
        .dependencies(&dependencies);
    // SAFETY: the create info points at locals that outlive the call.
    let raw = unsafe { device.raw.create_render_pass(&info, None) }
        .map_err(vk_err("vkCreateRenderPass"))?;
    Ok(Owned::new(
        device,
        raw,
        "lit render pass",
        destroy_render_pass,
    ))
}
