//! Drawing inside the caller's dynamic-rendering scope (`vkCmdBeginRendering`, Vulkan 1.3):
//! [`RenderingDesc`] says what the scope's attachments are, [`Renderer::prepare_frame`] records
//! what must come before the scope and returns a [`PendingDraw`], and [`PendingDraw::draw`]
//! records the draws inside it.
//!
//! **Two steps, because of culling.** A culled scene's depth pre-pass and culling compute pass
//! cannot run inside a rendering scope (a compute dispatch and another rendering instance are not
//! allowed there), so they are recorded by `prepare_frame`, outside it. The `PendingDraw` borrows
//! the scene until it is drawn, so nothing can change between the two.
//!
//! **Synchronisation.** illum records no barrier on the caller's attachments: the caller begins
//! and ends the scope and orders every other use of its images with it (layout transitions
//! included). The only barrier recorded is on illum's own objects: for a culled scene, the tile
//! lists written by the compute pass are made visible to the fragment stage before the scope.
//! The frame rule of [`Renderer::record`] covers every per-frame object. Validation layer
//! 1.3.239 does not apply synchronisation validation to dynamic-rendering attachments, so the
//! tests check the same scenes' hazards through [`Renderer::record`]'s render pass as well.

use ash::vk;

use super::embed::{DrawTarget, FrameDraws};
use super::lit_pass::Attachments;
use super::live::LiveScene;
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
    /// The format of the scope's one colour attachment.
    pub color_format: vk::Format,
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
            color_format,
            depth_format,
            stencil_format: vk::Format::UNDEFINED,
            depth_test,
        }
    }

    fn check(&self, renderer: &Renderer) -> Result<()> {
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
        check_format(
            device,
            "RenderingDesc.color_format",
            self.color_format,
            vk::FormatFeatureFlags::COLOR_ATTACHMENT,
        )?;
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

    fn draw_target(&self) -> DrawTarget {
        DrawTarget {
            shape: ShapeKey {
                color: self.color_format,
                depth: self.depth_format,
                resolve: None,
                samples: self.samples,
                compare: self.depth_test.compare_op,
                dynamic_stencil: Some(self.stencil_format),
            },
            attachments: Attachments::Dynamic {
                color: self.color_format,
                depth: self.depth_format,
                stencil: self.stencil_format,
            },
            color_format: self.color_format,
            depth_test: self.depth_test,
            field: "RenderingDesc.depth_test",
        }
    }
}

/// A frame of a scene prepared by [`Renderer::prepare_frame`], to be drawn inside the caller's
/// rendering scope by [`PendingDraw::draw`]. It borrows the renderer and the scene, so neither
/// changes in between.
#[must_use = "a prepared frame draws nothing until PendingDraw::draw is recorded"]
pub struct PendingDraw<'a> {
    renderer: &'a Renderer,
    scene: &'a LiveScene,
    draws: FrameDraws,
}

impl std::fmt::Debug for PendingDraw<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PendingDraw")
            .field("scene", &self.scene)
            .finish_non_exhaustive()
    }
}

impl PendingDraw<'_> {
    /// Records the scene's draws into `cmd`, inside the caller's rendering scope. Viewport and
    /// scissor are the whole extent given to `prepare_frame`.
    ///
    /// **State left bound in `cmd`**: as [`Renderer::record`] lists (graphics pipeline,
    /// descriptor sets, vertex and index buffers, viewport, scissor, cull mode, front face, push
    /// constants).
    ///
    /// # Safety
    /// `cmd` is the command buffer given to `prepare_frame`, now inside a rendering scope begun
    /// with `vkCmdBeginRendering` whose attachments are exactly the [`RenderingDesc`]'s (one
    /// colour attachment, the depth attachment, the stencil attachment where its format says so,
    /// that sample count), with a render area covering the extent, and no secondary command
    /// buffers (`VK_RENDERING_CONTENTS_SECONDARY_COMMAND_BUFFERS_BIT` not set).
    pub unsafe fn draw(self, cmd: vk::CommandBuffer) {
        self.draws.record(&self.renderer.device, cmd, self.scene);
    }
}

impl Renderer {
    /// Prepares frame `frame` of `scene` for drawing inside the caller's dynamic-rendering scope
    /// (described by `target`, of size `extent`): writes the scene's uniforms for this frame,
    /// finds or builds the pipeline for the scope's formats, and, for a scene drawn culled (see
    /// [`Renderer::record`]), records the depth pre-pass, the culling pass and the barrier that
    /// makes the tile lists visible to the fragment stage. Then begin the scope and call
    /// [`PendingDraw::draw`].
    ///
    /// ```text
    /// let pending = unsafe { renderer.prepare_frame(cmd, &mut scene, &desc, extent, frame) }?;
    /// device.cmd_begin_rendering(cmd, &rendering_info);   // the caller's scope
    /// unsafe { pending.draw(cmd) };
    /// device.cmd_end_rendering(cmd);
    /// ```
    ///
    /// Needs [`EnabledFeatures::dynamic_rendering`](crate::gpu::EnabledFeatures) (an error naming
    /// it otherwise).
    ///
    /// # Safety
    /// As [`Renderer::record`]'s, except for the render pass: `cmd` is recording outside any
    /// render pass instance or rendering scope; the frame rule holds; the caller synchronises every
    /// use of its own attachments with the scope it begins.
    pub unsafe fn prepare_frame<'a>(
        &'a mut self,
        cmd: vk::CommandBuffer,
        scene: &'a mut LiveScene,
        target: &RenderingDesc,
        extent: vk::Extent2D,
        frame: u64,
    ) -> Result<PendingDraw<'a>> {
        target.check(self)?;
        let vk::Extent2D { width, height } = extent;
        let info = &self.device.info;
        if width == 0
            || height == 0
            || width > info.max_framebuffer_width
            || height > info.max_framebuffer_height
        {
            return Err(invalid(
                "extent",
                format!(
                    "{width}x{height} is out of range: must be 1..={} x 1..={} \
                     (maxFramebufferWidth, maxFramebufferHeight of {})",
                    info.max_framebuffer_width, info.max_framebuffer_height, info.name
                ),
            ));
        }
        self.check_slots(scene)?;
        self.embedded.begin(frame)?;
        let draws = self.prepare_draws(cmd, scene, &target.draw_target(), extent, frame)?;
        Ok(PendingDraw {
            renderer: self,
            scene,
            draws,
        })
    }
}
