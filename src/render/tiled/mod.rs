//! The culled frame (`docs/culling.md`), for per-fragment, single-sample scenes with point or spot
//! lights: a depth pre-pass, the culling compute pass over its depth image ([`super::cull_pass`]),
//! then the lit pass with depth compare EQUAL over each tile's kept lights (`lit_tiled.frag`).
//! Without the compute pass ([`TiledMode::PrePass`]) it is the plain depth pre-pass frame: the
//! scene's own fragment stage with EQUAL, every light, each visible fragment shaded once.
//!
//! **Synchronisation**, in recording order:
//! 1. Pre-pass render pass. Its incoming dependency waits for the previous frame's depth tests,
//!    compute reads of the depth image and tile-list reads by the fragment stage (the compute pass
//!    below rewrites the lists). Its outgoing dependency makes the depth writes visible to the
//!    compute stage and the next pass's depth tests, and moves the image to
//!    `DEPTH_STENCIL_READ_ONLY_OPTIMAL`.
//! 2. Compute dispatch, then a barrier: compute shader writes → fragment shader reads (tile lists).
//! 3. Lit render pass. It loads the depth read-only (store op NONE: no write access), clears the
//!    stencil and writes it (the first fragment per pixel wins, as in the single pass; its
//!    incoming dependency also waits for the compute pass's sampling, since the stencil's layout
//!    transition writes), clears and stores the colour, and leaves it in `TRANSFER_SRC_OPTIMAL`
//!    for the copy to the host.
//!
//! Steps 1 and 2 are [`TiledDepth`]. In an engine's frame (`Renderer::record`, `super::embed`)
//! they precede the engine's own render pass, which replaces step 3: there `lit_tiled.frag` tests
//! against the engine's depth attachment as usual ([`TiledStage::LitTested`]), and no stencil is
//! needed.
//!
//! **Lifetime.** [`TiledFrame`] owns the scene's objects (images, framebuffers, the culling pass's
//! buffers and descriptor sets) and holds its [`HeadlessLit`] (the lit render pass and pipeline,
//! over the [`TiledPipelines`]: the pre-pass render pass, layouts, pipelines), which the renderer
//! caches and shares between frames of one [`TiledKey`]; the frame drops its framebuffers before
//! its images and its pipelines last. It lives in a `PreparedScene`, kept until the fence of the
//! last submission that used it. An engine's [`TiledDepth`] lives in its `LiveScene`'s frame
//! slot, kept by the frame rule, over [`TiledPipelines`] of their own (no headless lit pass, and
//! a depth format without stencil).
//!
//! Whether a frame culls is in its types: [`pipelines::CullStage`] in the pipelines, and the
//! matching `depth::DepthStage` (the culling pass's objects and the depth view it samples) in
//! its [`TiledDepth`].
//!
//! Files: `key` (which scenes are tiled, and the key of what frames share), `pipelines` (what
//! frames of one key share), `depth` (the pre-pass and culling objects a frame records before its
//! lit pass); the headless frame itself is here.

mod depth;
mod key;
mod pipelines;

pub(crate) use depth::TiledDepth;
pub(crate) use key::{applies, TiledKey, TiledMode};
pub(crate) use pipelines::{HeadlessLit, TiledPipelines};

use std::sync::Arc;

use ash::vk;

use super::cull_pass::TileBins;
use super::draws::{Draw, LitDraws, ViewArea};
use super::gpu_scene::{GpuScene, LightBuffer};
use super::lit_pass::PipelineKey;
use crate::gpu::device::Device;
use crate::gpu::handle::Owned;
use crate::gpu::image::Image;
use crate::gpu::render_pass::{clear_values, create_framebuffer, PassInstance};
use crate::scene::Scene;
use crate::Result;

/// One headless tiled frame's GPU objects, over a shared [`HeadlessLit`].
pub(crate) struct TiledFrame {
    // Field order is drop order: the framebuffer before the images it views and the render pass
    // (in `lit`) it was made for.
    lit_framebuffer: Owned<vk::Framebuffer>,
    color: Image,
    depth: TiledDepth,
    lit: Arc<HeadlessLit>,
}

impl TiledFrame {
    /// `scene`'s frame over `lit` (built for `TiledKey::new(scene, key, mode)`); `lights` is the
    /// prepared scene's light buffer, which outlives the frame. `tile_readback`: see
    /// [`TiledDepth::new`].
    pub(crate) fn new(
        device: &Arc<Device>,
        lit: Arc<HeadlessLit>,
        scene: &Scene,
        key: &PipelineKey,
        mode: TiledMode,
        lights: LightBuffer,
        tile_readback: bool,
    ) -> Result<TiledFrame> {
        let extent = lit.tiled.extent;
        let pipelines = Arc::clone(&lit.tiled);
        let epsilon = mode.epsilon();
        let depth = TiledDepth::new(device, pipelines, scene, epsilon, lights, tile_readback)?;
        let color = Image::attachment(
            device,
            "tiled lit colour",
            extent,
            key.color.format(),
            vk::SampleCountFlags::TYPE_1,
            (
                vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
                vk::ImageAspectFlags::COLOR,
            ),
        )?;
        let lit_framebuffer = create_framebuffer(
            device,
            lit.pass.raw(),
            &[color.view(), depth.depth.view()],
            extent,
            "tiled lit pass",
        )?;
        Ok(TiledFrame {
            lit_framebuffer,
            color,
            depth,
            lit,
        })
    }

    /// The single-sampled colour image, in `TRANSFER_SRC_OPTIMAL` after [`TiledFrame::record`].
    pub(crate) fn output_image(&self) -> vk::Image {
        self.color.raw()
    }

    /// Records pre-pass, culling and lit pass (see the module doc for the barriers).
    pub(crate) fn record(
        &self,
        device: &Device,
        cmd: vk::CommandBuffer,
        gpu_scene: &GpuScene,
        draws: &[Draw],
        clear_color: [f32; 4],
        clear_depth: f32,
    ) {
        self.depth
            .record(device, cmd, gpu_scene, draws, clear_depth);
        let lit = &self.lit;
        let extent = self.depth.extent;
        // The stencil aspect, if any, starts at 0 (the depth aspect is loaded).
        let clears = clear_values(&[clear_color], clear_depth, 0);
        let instance = PassInstance {
            render_pass: lit.pass.raw(),
            framebuffer: self.lit_framebuffer.raw(),
            extent,
            clears: &clears,
        };
        let draws = LitDraws {
            pipeline: lit.pipeline.raw(),
            pipeline_layout: lit.tiled.pipeline_layout.raw(),
            set: gpu_scene.set(),
            tile_set: self.depth.tile_set(),
            meshes: &gpu_scene.meshes,
            draws,
            area: ViewArea::full(extent),
            // Culled and pre-pass frames draw untextured scenes only.
            material_sets: &[],
            instances: None,
        };
        // SAFETY: cmd is recording outside a render pass; every handle is owned by `self` or the
        // prepared scene, which outlives the submission.
        unsafe { draws.record_in(device, cmd, &instance) };
    }

    /// See [`TiledDepth::bins`].
    pub(crate) fn bins(&self) -> Option<Result<TileBins>> {
        self.depth.bins()
    }

    /// See [`TiledDepth::record_bins_readback`].
    pub(crate) fn record_bins_readback(&self, device: &Device, cmd: vk::CommandBuffer) {
        self.depth.record_bins_readback(device, cmd);
    }

    /// See [`TiledDepth::bins_readback_bytes`].
    pub(crate) fn bins_readback_bytes(&self) -> u64 {
        self.depth.bins_readback_bytes()
    }
}
