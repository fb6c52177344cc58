//! Drawing inside the caller's dynamic-rendering scope (`vkCmdBeginRendering`, Vulkan 1.3):
//! [`RenderingDesc`] says what the scope's attachments are, [`Renderer::prepare_view`] records
//! what must come before the scope and returns a [`PreparedView`](super::PreparedView), and
//! [`PreparedView::draw`](super::PreparedView::draw) records the draws inside it (`views`).
//!
//! **Two steps, because of culling.** A culled scene's depth pre-pass and culling compute pass
//! cannot run inside a rendering scope (a compute dispatch and another rendering instance are not
//! allowed there), so they are recorded by `prepare_view`, outside it. The prepared view holds
//! what it binds, so the scene may change after it is prepared without changing what it draws.
//!
//! **Synchronisation.** illum records no barrier on the caller's attachments: the caller begins
//! and ends the scope and orders every other use of its images with it (layout transitions
//! included). The only barrier recorded is on illum's own objects: for a culled scene, the tile
//! lists written by the compute pass are made visible to the fragment stage before the scope.
//! The frame rule of [`Renderer::record`] covers every per-frame object. Validation layer
//! 1.3.239 does not apply synchronisation validation to dynamic-rendering attachments, so the
//! tests check the same scenes' hazards through [`Renderer::record`]'s render pass as well.

use ash::vk;

use super::attachments::{Attachments, ColorAttachments};
use super::embed::DrawTarget;
use super::target_desc::{check_format, check_samples, has_stencil, invalid, DepthTest, ShapeKey};
use super::Renderer;
use crate::Result;

/// The attachments of the caller's rendering scope, as [`vkCmdBeginRendering`] will bind them:
/// pipelines are built for these formats and this sample count
/// (`VkPipelineRenderingCreateInfo`), so they must be exactly the scope's.
///
/// [`vkCmdBeginRendering`]: https://registry.khronos.org/vulkan/specs/1.3-extensions/man/html/vkCmdBeginRendering.html
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct RenderingDesc {
    /// Samples of the colour and depth attachments (1, 2, 4 or 8, offered by the device for both).
    /// A resolve is the scope's own business.
    pub samples: u32,
    /// The scope's colour attachments and the one illum writes ([`ColorAttachments::single`] for
    /// a scope with one).
    pub colors: ColorAttachments,
    /// The format of the scope's depth attachment.
    pub depth_format: vk::Format,
    /// The format of the scope's stencil attachment: `UNDEFINED` (the default) when the scope
    /// binds none, else the same format as `depth_format`.
    pub stencil_format: vk::Format,
    /// The depth attachment's convention.
    pub depth_test: DepthTest,
}

impl RenderingDesc {
    /// Single-sampled, no stencil attachment.
    pub fn new(
        color_format: vk::Format,
        depth_format: vk::Format,
        depth_test: DepthTest,
    ) -> RenderingDesc {
        RenderingDesc {
            samples: 1,
            colors: ColorAttachments::single(color_format),
            depth_format,
            stencil_format: vk::Format::UNDEFINED,
            depth_test,
        }
    }

    pub(crate) fn check(&self, renderer: &Renderer) -> Result<()> {
        let device = &renderer.device;
        if !device.features.dynamic_rendering {
            return Err(invalid(
                "ExternalContext.features.dynamic_rendering",
                "is false: drawing inside a vkCmdBeginRendering scope needs the device created \
                 with dynamicRendering (VkPhysicalDeviceVulkan13Features)"
                    .to_string(),
            ));
        }
        check_samples(device, "RenderingDesc.samples", self.samples)?;
        if self.colors.formats().len() > 1 && !device.features.independent_blend {
            return Err(invalid(
                "RenderingDesc.colors",
                format!(
                    "has {} colour attachments: illum writes one and masks the others off, which \
                     needs the device created with independentBlend \
                     (ExternalContext.features.independent_blend)",
                    self.colors.formats().len()
                ),
            ));
        }
        let max = device.info.max_color_attachments as usize;
        if self.colors.formats().len() > max {
            return Err(invalid(
                "RenderingDesc.colors",
                format!(
                    "{} colour attachments exceed maxColorAttachments ({max}) of {}",
                    self.colors.formats().len(),
                    device.info.name
                ),
            ));
        }
        for (index, &format) in self.colors.formats().iter().enumerate() {
            if format == vk::Format::UNDEFINED && index != self.colors.illum() {
                continue;
            }
            check_format(
                device,
                &format!("RenderingDesc.colors[{index}]"),
                format,
                vk::FormatFeatureFlags::COLOR_ATTACHMENT,
            )?;
        }
        check_format(
            device,
            "RenderingDesc.depth_format",
            self.depth_format,
            vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT,
        )?;
        if self.stencil_format != vk::Format::UNDEFINED
            && (self.stencil_format != self.depth_format || !has_stencil(self.depth_format))
        {
            return Err(invalid(
                "RenderingDesc.stencil_format",
                format!(
                    "{:?} must be UNDEFINED or the depth format {:?} with a stencil aspect",
                    self.stencil_format, self.depth_format
                ),
            ));
        }
        self.depth_test.check("RenderingDesc.depth_test")
    }

    pub(crate) fn draw_target(&self) -> DrawTarget {
        let color = self.colors.illum_format();
        DrawTarget {
            shape: ShapeKey {
                color,
                depth: self.depth_format,
                resolve: None,
                samples: self.samples,
                compare: self.depth_test.compare_op,
                dynamic_stencil: Some(self.stencil_format),
                colors: self.colors,
            },
            attachments: Attachments::Dynamic {
                colors: self.colors,
                depth: self.depth_format,
                stencil: self.stencil_format,
            },
            color_format: color,
            depth_test: self.depth_test,
            field: "RenderingDesc.depth_test",
        }
    }

    /// What a secondary command buffer that records illum's draws inside this scope inherits
    /// (`VkCommandBufferInheritanceRenderingInfo`): chain [`SecondaryInheritance::info`] into its
    /// `VkCommandBufferInheritanceInfo`, begin it with `RENDER_PASS_CONTINUE`, and begin the
    /// scope with `CONTENTS_SECONDARY_COMMAND_BUFFERS`.
    pub fn inheritance(&self) -> SecondaryInheritance {
        SecondaryInheritance { desc: *self }
    }
}

/// The inheritance of a secondary command buffer drawn inside a [`RenderingDesc`]'s scope; it
/// owns the formats the Vulkan structure points at.
#[derive(Debug, Clone, Copy)]
pub struct SecondaryInheritance {
    desc: RenderingDesc,
}

impl SecondaryInheritance {
    /// The structure to chain into `VkCommandBufferInheritanceInfo` (it borrows `self`).
    pub fn info(&self) -> vk::CommandBufferInheritanceRenderingInfo<'_> {
        let desc = &self.desc;
        vk::CommandBufferInheritanceRenderingInfo::default()
            .color_attachment_formats(desc.colors.formats())
            .depth_attachment_format(desc.depth_format)
            .stencil_attachment_format(desc.stencil_format)
            .rasterization_samples(vk::SampleCountFlags::from_raw(desc.samples))
    }
}
