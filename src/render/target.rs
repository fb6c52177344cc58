//! Offscreen targets: one or more RGBA32F colour attachments (multisampled or not), a D32_SFLOAT
//! depth attachment, a single-sampled resolve attachment per colour attachment under MSAA, the classic
//! render pass over them and its framebuffer. The lit pass uses one colour attachment, and with
//! extra outputs (`super::aov`) an integer attachment per output at its location, the locations
//! of outputs not drawn `VK_ATTACHMENT_UNUSED`; the G-buffer pass uses two or five (eye-space
//! position, shading normal and material, and a textured scene's surface varyings).
//!
//! A classic render pass (not dynamic rendering) because validation layer 1.3.239 applies
//! synchronisation validation only to render-pass attachments. The pass leaves the images to read back
//! in `TRANSFER_SRC_OPTIMAL`; its external dependencies order (a) the previous use's transfer reads and
//! attachment writes before this use's clears, and (b) this pass's colour/resolve writes before the
//! transfer reads that follow.

use std::sync::Arc;

use ash::vk;

use super::aov::{AovSlot, AovTargets};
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
    /// Colour locations of the subpass, unused ones included.
    pub(crate) color_count: usize,
    /// The extra outputs' slots, in attachment order after the named colour attachments.
    aov_slots: Vec<AovSlot>,
    // Field order is drop order: framebuffer and pass before the images they reference.
    pub(crate) framebuffer: Owned<vk::Framebuffer>,
    pub(crate) render_pass: Owned<vk::RenderPass>,
    /// Single-sampled images holding the results (the resolve targets under MSAA).
    resolves: Vec<Image>,
    colors: Vec<Image>,
    _depth: Image,
}

impl RenderTarget {
    /// `names` names the colour attachments (one per attachment, for debug names), at locations
    /// 0 on; `aov`'s outputs follow at their own locations (one named attachment only).
    pub(crate) fn new(
        device: &Arc<Device>,
        extent: vk::Extent2D,
        sample_count: u32,
        color: ColorTarget,
        (names, aov): (&[&str], AovTargets),
    ) -> Result<RenderTarget> {
        if aov.any() && names.len() != 1 {
            return Err(crate::Error::Internal(
                "extra outputs follow one colour attachment",
            ));
        }
        let color_format = color.format();
        // Every attachment drawn, with its name and format, in attachment order.
        let aov_slots: Vec<AovSlot> = aov.slots().collect();
        let drawn: Vec<(&str, vk::Format)> = names
            .iter()
            .map(|&name| (name, color_format))
            .chain(aov_slots.iter().map(|s| (s.name(), s.format())))
            .collect();
        // Per location, the attachment drawn there.
        let mut locations: Vec<Option<u32>> = (0..names.len() as u32).map(Some).collect();
        if aov.any() {
            locations.resize(aov.locations(), None);
            for (k, slot) in aov_slots.iter().enumerate() {
                locations[slot.location()] = Some(1 + k as u32);
            }
        }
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
        let colors = drawn
            .iter()
            .map(|&(name, format)| {
                image(
                    name,
                    samples,
                    color_usage,
                    format,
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
            drawn
                .iter()
                .map(|&(name, format)| {
                    let name = format!("{name} resolve");
                    image(
                        &name,
                        vk::SampleCountFlags::TYPE_1,
                        usage,
                        format,
                        vk::ImageAspectFlags::COLOR,
                    )
                })
                .collect::<Result<Vec<_>>>()?
        } else {
            Vec::new()
        };
        let formats: Vec<vk::Format> = drawn.iter().map(|&(_, format)| format).collect();
        let render_pass = create_render_pass(device, samples, &formats, &locations, msaa)?;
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
            color_count: locations.len(),
            aov_slots,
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

    /// The single-sampled image holding colour attachment `index` (named attachments first, then
    /// the extra outputs in location order), in `TRANSFER_SRC_OPTIMAL` after the pass.
    pub(crate) fn output_image(&self, index: usize) -> vk::Image {
        self.resolves
            .get(index)
            .unwrap_or(&self.colors[index])
            .raw()
    }

    /// The extra outputs drawn, each with its attachment's index for [`Self::output_image`].
    pub(crate) fn aov_attachments(&self) -> impl Iterator<Item = (usize, AovSlot)> + '_ {
        let named = self.colors.len() - self.aov_slots.len();
        self.aov_slots
            .iter()
            .enumerate()
            .map(move |(k, &slot)| (named + k, slot))
    }
}

/// `formats`: the colour attachments'; `locations`: per fragment output location, the colour
/// attachment there, or `None` (unused).
fn create_render_pass(
    device: &Arc<Device>,
    samples: vk::SampleCountFlags,
    formats: &[vk::Format],
    locations: &[Option<u32>],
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
    let color = |format| attachment(format, samples, clear, color_store, color_final);
    let depth = attachment(
        DEPTH_FORMAT,
        samples,
        clear,
        vk::AttachmentStoreOp::DONT_CARE,
        vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
    );
    let resolve = |format| {
        attachment(
            format,
            vk::SampleCountFlags::TYPE_1,
            vk::AttachmentLoadOp::DONT_CARE,
            vk::AttachmentStoreOp::STORE,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        )
    };
    let mut attachments: Vec<_> = formats.iter().map(|&f| color(f)).collect();
    attachments.push(depth);
    if msaa {
        attachments.extend(formats.iter().map(|&f| resolve(f)));
    }
    let count = formats.len() as u32;
    let unused = vk::ATTACHMENT_UNUSED;
    let colors: Vec<u32> = locations.iter().map(|l| l.unwrap_or(unused)).collect();
    // Attachment k's resolve is attachment count + 1 + k (after the depth attachment).
    let resolves: Vec<u32> = if msaa {
        locations
            .iter()
            .map(|l| l.map_or(unused, |k| count + 1 + k))
            .collect()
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
