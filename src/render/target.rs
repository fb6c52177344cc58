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
//!
//! For `coverage` under MSAA (`super::coverage`) the multisampled IDs attachment is sampled, stored
//! and left in `SHADER_READ_ONLY_OPTIMAL`, with (c) a dependency of the compute pass that reads it
//! on its writes, and the previous use's compute reads in (a). Without coverage under MSAA the
//! pass is exactly as it was.

use std::sync::Arc;

use ash::vk;

use super::aov::{AovSlot, AovTargets};
use super::attachments::{Attachments, PassShape};
use super::lit_pass::ColorTarget;
use crate::gpu::device::{Device, DEPTH_FORMAT};
use crate::gpu::handle::Owned;
use crate::gpu::image::Image;
use crate::gpu::render_pass::{
    self as gpu_render_pass, attachment, color_to_transfer, create_framebuffer, incoming, outgoing,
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
    /// The colour attachment whose samples the coverage pass reads (the IDs), if any.
    kept_samples: Option<usize>,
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
        // Coverage under MSAA reads the IDs' samples after the pass (a sampled image, stored).
        let kept_samples = aov
            .coverage_samples()
            .then(|| aov_slots.iter().position(|&s| s == AovSlot::Ids))
            .flatten()
            .map(|k| names.len() + k);
        if aov.coverage_samples() && (kept_samples.is_none() || !msaa) {
            return Err(crate::Error::Internal(
                "coverage samples are kept from a multisampled IDs attachment",
            ));
        }
        let kept_usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::SAMPLED;
        let colors = drawn
            .iter()
            .enumerate()
            .map(|(k, &(name, format))| {
                let usage = if kept_samples == Some(k) {
                    kept_usage
                } else {
                    color_usage
                };
                image(name, samples, usage, format, vk::ImageAspectFlags::COLOR)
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
        let render_pass =
            create_render_pass(device, samples, &formats, &locations, (msaa, kept_samples))?;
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
            kept_samples,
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

    /// The multisampled IDs attachment's view, in `SHADER_READ_ONLY_OPTIMAL` after the pass with
    /// its writes visible to compute shaders: only for coverage under MSAA.
    pub(crate) fn coverage_samples_view(&self) -> Option<vk::ImageView> {
        self.kept_samples.map(|k| self.colors[k].view())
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
/// attachment there, or `None` (unused); `kept`: the multisampled colour attachment stored for the
/// coverage pass's reads, if any.
fn create_render_pass(
    device: &Arc<Device>,
    samples: vk::SampleCountFlags,
    formats: &[vk::Format],
    locations: &[Option<u32>],
    shape: (bool, Option<usize>),
) -> Result<Owned<vk::RenderPass>> {
    let parts = pass_parts(samples, formats, locations, shape);
    let desc = RenderPassDesc {
        attachments: &parts.attachments,
        colors: &parts.colors,
        depth: Some((
            formats.len() as u32,
            vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
        )),
        resolves: &parts.resolves,
        dependencies: &parts.dependencies,
    };
    gpu_render_pass::create_render_pass(device, &desc, "render pass")
}

/// What [`create_render_pass`] assembles: the attachments (colours, depth, resolves), the colour
/// and resolve references per location, the dependencies.
struct PassParts {
    attachments: Vec<vk::AttachmentDescription>,
    colors: Vec<u32>,
    resolves: Vec<u32>,
    dependencies: Vec<vk::SubpassDependency>,
}

fn pass_parts(
    samples: vk::SampleCountFlags,
    formats: &[vk::Format],
    locations: &[Option<u32>],
    (msaa, kept): (bool, Option<usize>),
) -> PassParts {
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
    if let Some(k) = kept {
        attachments[k] = attachment(
            formats[k],
            samples,
            clear,
            vk::AttachmentStoreOp::STORE,
            vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        );
    }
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
    // The coverage pass's reads of the kept samples follow this pass, and precede the next use's.
    let coverage_reads = if kept.is_some() {
        vk::PipelineStageFlags::COMPUTE_SHADER
    } else {
        vk::PipelineStageFlags::empty()
    };
    let mut dependencies = vec![
        // The previous frame's copy and attachment writes come first.
        incoming(
            (
                vk::PipelineStageFlags::TRANSFER | attachment_stages | coverage_reads,
                ATTACHMENT_WRITES,
            ),
            (attachment_stages, ATTACHMENT_ACCESS),
        ),
        color_to_transfer(),
    ];
    if kept.is_some() {
        dependencies.push(outgoing(
            (
                vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
                vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
            ),
            (
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::AccessFlags::SHADER_READ,
            ),
        ));
    }
    PassParts {
        attachments,
        colors,
        resolves,
        dependencies,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FORMATS: [vk::Format; 3] = [
        vk::Format::R32G32B32A32_SFLOAT,
        vk::Format::R32_UINT,
        vk::Format::R32G32_UINT,
    ];
    const LOCATIONS: [Option<u32>; 6] = [Some(0), Some(1), None, None, None, Some(2)];

    /// Without coverage under MSAA the pass is the one it was before coverage was drawn: every
    /// multisampled colour left unstored in COLOR_ATTACHMENT_OPTIMAL, the incoming dependency on
    /// transfers and attachment stages only, and no dependency of a compute stage.
    #[test]
    fn without_coverage_the_pass_is_unchanged() {
        let samples = vk::SampleCountFlags::TYPE_4;
        let parts = pass_parts(samples, &FORMATS, &LOCATIONS, (true, None));
        for color in &parts.attachments[..3] {
            assert_eq!(color.store_op, vk::AttachmentStoreOp::DONT_CARE);
            assert_eq!(
                color.final_layout,
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL
            );
        }
        assert_eq!(parts.attachments.len(), 3 + 1 + 3);
        assert_eq!(parts.dependencies.len(), 2);
        let attachment_stages = vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT | FRAGMENT_TESTS;
        assert_eq!(
            parts.dependencies[0].src_stage_mask,
            vk::PipelineStageFlags::TRANSFER | attachment_stages
        );
        assert_eq!(
            parts.dependencies[1].dst_stage_mask,
            vk::PipelineStageFlags::TRANSFER
        );
        assert_eq!(parts.colors, [0, 1, u32::MAX, u32::MAX, u32::MAX, 2]);
        assert_eq!(parts.resolves, [4, 5, u32::MAX, u32::MAX, u32::MAX, 6]);
        // One sample: every colour stored for the copy, no resolve.
        let single = pass_parts(
            vk::SampleCountFlags::TYPE_1,
            &FORMATS,
            &LOCATIONS,
            (false, None),
        );
        for color in &single.attachments[..3] {
            assert_eq!(color.store_op, vk::AttachmentStoreOp::STORE);
            assert_eq!(color.final_layout, vk::ImageLayout::TRANSFER_SRC_OPTIMAL);
        }
        assert!(single.resolves.is_empty());
        assert_eq!(single.dependencies.len(), 2);
    }

    /// With coverage under MSAA only the IDs attachment differs (stored, left for the compute
    /// pass's reads), and the compute reads are ordered after its writes and before the next use.
    #[test]
    fn with_coverage_the_ids_samples_are_kept_for_the_compute_pass() {
        let samples = vk::SampleCountFlags::TYPE_4;
        let plain = pass_parts(samples, &FORMATS, &LOCATIONS, (true, None));
        let kept = pass_parts(samples, &FORMATS, &LOCATIONS, (true, Some(2)));
        assert_eq!(kept.attachments[2].store_op, vk::AttachmentStoreOp::STORE);
        assert_eq!(
            kept.attachments[2].final_layout,
            vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL
        );
        for k in [0, 1, 3, 4, 5, 6] {
            let (a, b) = (&plain.attachments[k], &kept.attachments[k]);
            assert_eq!(
                (a.format, a.store_op, a.final_layout),
                (b.format, b.store_op, b.final_layout)
            );
        }
        assert!(kept.dependencies[0]
            .src_stage_mask
            .contains(vk::PipelineStageFlags::COMPUTE_SHADER));
        let out = &kept.dependencies[2];
        assert_eq!(out.dst_subpass, vk::SUBPASS_EXTERNAL);
        assert_eq!(out.dst_stage_mask, vk::PipelineStageFlags::COMPUTE_SHADER);
        assert_eq!(out.dst_access_mask, vk::AccessFlags::SHADER_READ);
    }
}
