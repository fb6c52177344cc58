//! Views: any number of (scene, view) pairs prepared before the caller's rendering scope and drawn
//! inside it, each in its own viewport with its own camera ([`View`], [`PreparedView`]).
//!
//! **Why owned.** A prepared view holds every handle its draws bind (pipeline, descriptor sets,
//! buffers), resolved when it was prepared, and no borrow of the renderer or the scene: several
//! views of several scenes can be prepared one after another (each may record a culled scene's
//! depth pre-pass and culling pass, which must come before the scope), then all drawn inside one
//! scope. What keeps those handles alive is the frame rule of [`Renderer::record`]: a pipeline or
//! a uniform set used by frame `F` is kept until frame `F + N`.
//!
//! **One upload per scene.** Two views of one [`LiveScene`] share its meshes and textures; each
//! recording of a frame gets its own small uniform set (camera, lights in that view's eye space),
//! made on first use and kept.

use std::sync::Arc;

use ash::vk;

use super::draws::ViewArea;
use super::embed::FrameDraws;
use super::live::LiveScene;
use super::rendering::RenderingDesc;
use super::target_desc::invalid;
use super::Renderer;
use crate::gpu::device::Device;
use crate::scene::{edit, Camera, CameraMatrices};
use crate::Result;

/// Whose camera a [`View`] draws with.
#[derive(Debug, Clone, PartialEq)]
pub enum ViewCamera {
    /// The live scene's own camera ([`LiveScene::set_camera`]).
    Scene,
    /// A look-at camera for this view only (checked as `[camera]` is).
    LookAt(Camera),
    /// The host's own view and projection matrices for this view only: a rigid view, and a
    /// perspective projection into Vulkan clip space that follows the [`RenderingDesc`]'s depth
    /// convention (see [`CameraMatrices`]).
    Matrices(CameraMatrices),
}

/// Where and from where a scene is drawn inside the caller's rendering scope.
#[derive(Debug, Clone, PartialEq)]
pub struct View {
    /// The camera.
    pub camera: ViewCamera,
    /// The viewport, in pixels of the scope's attachments (depth range 0..=1). Its size is the
    /// view's image size: a look-at camera's aspect, and a culled scene's tile grid.
    pub viewport: vk::Rect2D,
    /// The scissor rectangle; `None`: the viewport.
    pub scissor: Option<vk::Rect2D>,
}

impl View {
    /// The whole of an `extent`-sized scope, with the scene's camera.
    pub fn full(extent: vk::Extent2D) -> View {
        View::at(vk::Rect2D {
            offset: vk::Offset2D::default(),
            extent,
        })
    }

    /// The `viewport` rectangle, with the scene's camera.
    pub fn at(viewport: vk::Rect2D) -> View {
        View {
            camera: ViewCamera::Scene,
            viewport,
            scissor: None,
        }
    }

    /// This view with the host's own matrices.
    pub fn with_matrices(self, view: glam::DMat4, projection: glam::DMat4) -> View {
        View {
            camera: ViewCamera::Matrices(CameraMatrices { view, projection }),
            ..self
        }
    }

    /// This view with its own look-at camera.
    pub fn with_camera(self, camera: Camera) -> View {
        View {
            camera: ViewCamera::LookAt(camera),
            ..self
        }
    }

    fn area(&self) -> ViewArea {
        ViewArea {
            viewport: self.viewport,
            scissor: self.scissor.unwrap_or(self.viewport),
        }
    }
}

/// A view of a scene prepared by [`Renderer::prepare_view`] for one frame, to be drawn inside
/// the caller's rendering scope by [`PreparedView::draw`]. It owns what it binds (see the module
/// notes), so any number can be prepared before the scope.
#[must_use = "a prepared view draws nothing until PreparedView::draw is recorded"]
pub struct PreparedView {
    device: Arc<Device>,
    draws: FrameDraws,
    frame: u64,
}

impl std::fmt::Debug for PreparedView {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PreparedView")
            .field("frame", &self.frame)
            .field("viewport", &self.draws.area.viewport)
            .finish_non_exhaustive()
    }
}

impl PreparedView {
    /// The frame it was prepared for.
    pub fn frame(&self) -> u64 {
        self.frame
    }

    /// Records the view's draws into `cmd`, inside the caller's rendering scope.
    ///
    /// **State left bound in `cmd`**: as [`Renderer::record`] lists (graphics pipeline,
    /// descriptor sets, vertex and index buffers, viewport, scissor, cull mode, front face, push
    /// constants): the caller rebinds what it draws next.
    ///
    /// # Safety
    /// - `cmd` is inside a rendering scope begun with `vkCmdBeginRendering` whose attachments are
    ///   exactly the [`RenderingDesc`]'s given to `prepare_view` (formats, sample count), whose
    ///   render area covers the view's scissor; or `cmd` is a secondary command buffer begun with
    ///   [`RenderingDesc::inheritance`] for such a scope, executed inside it.
    /// - It is recorded for the frame it was prepared for, after everything `prepare_view`
    ///   recorded for it (in the same primary command buffer, or one submitted before), and the
    ///   frame rule of [`Renderer::record`] holds.
    pub unsafe fn draw(&self, cmd: vk::CommandBuffer) {
        self.draws.record(&self.device, cmd);
    }
}

impl Renderer {
    /// Prepares `view` of `scene` for frame `frame`, to be drawn inside the caller's
    /// dynamic-rendering scope described by `target`: writes this recording's uniforms (the
    /// view's camera, its aspect), finds the pipeline for the scope's formats (built on first use;
    /// [`Renderer::warm`] builds them beforehand), and, for a scene drawn culled (see
    /// [`Renderer::record`]), records into `cmd` the depth pre-pass, the culling pass and the
    /// barrier that makes the tile lists visible to the fragment stage. Prepare every view first,
    /// then begin the scope and draw them:
    ///
    /// ```text
    /// let a = unsafe { renderer.prepare_view(cmd, &mut city, &desc, &left, frame) }?;
    /// let b = unsafe { renderer.prepare_view(cmd, &mut city, &desc, &right, frame) }?;
    /// let c = unsafe { renderer.prepare_view(cmd, &mut map, &desc, &inset, frame) }?;
    /// device.cmd_begin_rendering(cmd, &rendering_info);   // the caller's scope
    /// unsafe { a.draw(cmd); b.draw(cmd); c.draw(cmd) };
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
    pub unsafe fn prepare_view(
        &mut self,
        cmd: vk::CommandBuffer,
        scene: &mut LiveScene,
        target: &RenderingDesc,
        view: &View,
        frame: u64,
    ) -> Result<PreparedView> {
        target.check(self)?;
        self.check_view(view)?;
        self.check_slots(scene)?;
        let camera = match &view.camera {
            ViewCamera::Scene => None,
            ViewCamera::LookAt(camera) => Some(camera.clone()),
            ViewCamera::Matrices(m) => Some(Camera::from_matrices(
                m.view,
                m.projection,
                target.depth_test.mode,
            )),
        };
        let camera = camera
            .map(|c| edit::camera(&scene.scene.source, &c))
            .transpose()?;
        if super::tiled::applies(&scene.scene) && view.viewport.offset != vk::Offset2D::default() {
            return Err(invalid(
                "View.viewport",
                format!(
                    "{:?}: a culled scene (its tile lists are indexed by the fragment's position \
                     in the attachment) is drawn at offset (0, 0) only",
                    view.viewport.offset
                ),
            ));
        }
        self.embedded.begin(frame)?;
        let draw_target = target.draw_target();
        // The view's camera is the scene's for this recording only: everything drawn is resolved
        // by `prepare_draws`, so the scene's own camera is back before this returns.
        let own = camera.map(|camera| std::mem::replace(&mut scene.scene.camera, camera));
        let draws = self.prepare_draws(cmd, scene, &draw_target, view.area(), frame);
        if let Some(own) = own {
            scene.scene.camera = own;
        }
        Ok(PreparedView {
            device: Arc::clone(&self.device),
            draws: draws?,
            frame,
        })
    }

    /// [`Renderer::prepare_view`] of the whole `extent` with the scene's camera.
    ///
    /// # Safety
    /// As [`Renderer::prepare_view`]'s.
    pub unsafe fn prepare_frame(
        &mut self,
        cmd: vk::CommandBuffer,
        scene: &mut LiveScene,
        target: &RenderingDesc,
        extent: vk::Extent2D,
        frame: u64,
    ) -> Result<PreparedView> {
        // SAFETY: the caller's contract is prepare_view's.
        unsafe { self.prepare_view(cmd, scene, target, &View::full(extent), frame) }
    }

    /// A viewport of at least a pixel within the device's framebuffer size, and a scissor with a
    /// non-negative offset (as Vulkan requires).
    fn check_view(&self, view: &View) -> Result<()> {
        let info = &self.device.info;
        let (max_w, max_h) = (info.max_framebuffer_width, info.max_framebuffer_height);
        let fits = |rect: &vk::Rect2D| {
            let (x, y) = (rect.offset.x, rect.offset.y);
            let vk::Extent2D { width, height } = rect.extent;
            x >= 0
                && y >= 0
                && width > 0
                && height > 0
                && u64::from(x as u32) + u64::from(width) <= u64::from(max_w)
                && u64::from(y as u32) + u64::from(height) <= u64::from(max_h)
        };
        for (field, rect) in [
            ("View.viewport", Some(view.viewport)),
            ("View.scissor", view.scissor),
        ] {
            if let Some(rect) = rect {
                if !fits(&rect) {
                    return Err(invalid(
                        field,
                        format!(
                            "{rect:?} is out of range: a non-negative offset and a size of at least \
                             1x1 within {max_w}x{max_h} (maxFramebufferWidth, \
                             maxFramebufferHeight of {})",
                            info.name
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}
