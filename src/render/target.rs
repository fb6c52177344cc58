//! Offscreen targets: one or more RGBA32F colour attachments (multisampled or not), a D32_SFLOAT
//! depth attachment, a single-sampled resolve attachment per colour attachment under MSAA, the classic
//! render pass over them and its framebuffer. The lit pass uses one colour attachment; the G-buffer
//! pass uses two (eye-space position, shading normal and material).
//!
//! A classic render pass (not dynamic rendering) because validation layer 1.3.239 applies
//! synchronisation validation only to render-pass attachments. The pass leaves the images to read back
//! in `TRANSFER_SRC_OPTIMAL`; its external dependencies order (a) the previous use's transfer reads and
//! attachment writes before this use's clears, and (b) this pass's colour/resolve writes before the
//! transfer reads that follow.

use std::sync::Arc;

use ash::vk;

use super::attachments::{Attachments, PassShape};
use super::lit_pass::ColorTarget;
use crate::gpu::device::{Device, DEPTH_FORMAT};
use crate::gpu::handle::Owned;
use crate::gpu::image::Image;
use crate::gpu::render_pass::{
    self as gpu_render_pass, attachment, color_to_transfer, create_framebuffer, incoming,
    RenderPassDesc, ATTACHMENT_ACCESS, ATTACHMENT_WRITES, FRAGMENT_TESTS,
};
use crate::Result;

pub(crate) struct RenderTarget {
    pub(crate) extent: vk::Extent2D,
    pub(crate) samples: vk::SampleCountFlags,
    pub(crate) color_count: usize,
    // Field order is drop order: framebuffer and pass before the images they reference.
    pub(crate) framebuffer: Owned<vk::Framebuffer>,
    pub(crate) render_pass: Owned<vk::RenderPass>,
    /// Single-sampled images holding the results (the resolve targets under MSAA).
    resolves: Vec<Image>,
    colors: Vec<Image>,
    _depth: Image,
}

impl RenderTarget {
    /// `names` names the colour attachments (one per attachment, for debug names).
    pub(crate) fn new(
        device: &Arc<Device>,
        extent: vk::Extent2D,
        sample_count: u32,
        color: ColorTarget,
        names: &[&str],
    ) -> Result<RenderTarget> {
        let color_format = color.format();
        let samples = vk::SampleCountFlags::from_raw(sample_count);
        let msaa = sample_count > 1;
        let color_usage = if msaa {
            vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSIENT_ATTACHMENT
        } else {
            vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC
        };
        let image = |name: &str, samples, usage, format, aspect| {
            Image::attachment(device, name, extent, format, samples, (usage, aspect))
        };
        let colors = names
            .iter()
            .map(|name| {
                image(
                    name,
                    samples,
                    color_usage,
                    color_format,
                    vk::ImageAspectFlags::COLOR,
                )
            })
            .collect::<Result<Vec<_>>>()?;
        let depth = image(
            "depth",
            samples,
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
                | vk::ImageUsageFlags::TRANSIENT_ATTACHMENT,
            DEPTH_FORMAT,
            vk::ImageAspectFlags::DEPTH,
        )?;
        let resolves = if msaa {
            let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
            names
                .iter()
                .map(|name| {
                    let name = format!("{name} resolve");
                    image(
                        &name,
                        vk::SampleCountFlags::TYPE_1,
                        usage,
                        color_format,
                        vk::ImageAspectFlags::COLOR,
                    )
                })
                .collect::<Result<Vec<_>>>()?
        } else {
            Vec::new()
        };
        let render_pass = create_render_pass(device, samples, color_format, names.len(), msaa)?;
        // Attachment order: colours, depth, resolves (matching create_render_pass).
        let views: Vec<vk::ImageView> = colors
            .iter()
            .map(Image::view)
            .chain([depth.view()])
            .chain(resolves.iter().map(Image::view))
            .collect();
        let framebuffer =
            create_framebuffer(device, render_pass.raw(), &views, extent, "framebuffer")?;
        Ok(RenderTarget {
            extent,
            samples,
            color_count: names.len(),
            framebuffer,
            render_pass,
            resolves,
            colors,
            _depth: depth,
        })
    }

    /// What the pipelines that draw into this target are built against: its render pass.
    pub(crate) fn pass_shape(&self) -> PassShape {
        PassShape {
            attachments: Attachments::RenderPass(self.render_pass.raw()),
            samples: self.samples,
            color_count: self.color_count,
            first_drawn_stencil: false,
            depth_compare: None,
        }
    }

    /// The single-sampled image holding colour attachment `index`, in `TRANSFER_SRC_OPTIMAL` after
    /// the pass.
    pub(crate) fn output_image(&self, index: usize) -> vk::Image {
        self.resolves
            .get(index)
            .unwrap_or(&self.colors[index])
            .raw()
    }
}

fn create_render_pass(
    device: &Arc<Device>,
    samples: vk::SampleCountFlags,
    color_format: vk::Format,
    color_count: usize,
    msaa: bool,
) -> Result<Owned<vk::RenderPass>> {
    let (color_store, color_final) = if msaa {
        (
            vk::AttachmentStoreOp::DONT_CARE,
            vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        )
    } else {
        (
            vk::AttachmentStoreOp::STORE,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        )
    };
    let clear = vk::AttachmentLoadOp::CLEAR;
    let color = attachment(color_format, samples, clear, color_store, color_final);
    let depth = attachment(
        DEPTH_FORMAT,
        samples,
        clear,
        vk::AttachmentStoreOp::DONT_CARE,
        vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
    );
    let resolve = attachment(
        color_format,
        vk::SampleCountFlags::TYPE_1,
        vk::AttachmentLoadOp::DONT_CARE,
        vk::AttachmentStoreOp::STORE,
        vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
    );
    let mut attachments = vec![color; color_count];
    attachments.push(depth);
    if msaa {
        attachments.extend(std::iter::repeat_n(resolve, color_count));
    }
    let count = color_count as u32;
    let colors: Vec<u32> = (0..count).collect();
    let resolves: Vec<u32> = if msaa {
        (count + 1..=2 * count).collect()
    } else {
        Vec::new()
    };
    let attachment_stages = vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT | FRAGMENT_TESTS;
    let dependencies = [
        // The previous frame's copy and attachment writes come first.
        incoming(
            (
                vk::PipelineStageFlags::TRANSFER | attachment_stages,
                ATTACHMENT_WRITES,
            ),
            (attachment_stages, ATTACHMENT_ACCESS),
        ),
        color_to_transfer(),
    ];
    let desc = RenderPassDesc {
        attachments: &attachments,
        colors: &colors,
        depth: Some((count, vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL)),
        resolves: &resolves,
        dependencies: &dependencies,
    };
    gpu_render_pass::create_render_pass(device, &desc, "render pass")
}
