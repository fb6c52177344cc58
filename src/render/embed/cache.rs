//! What [`super::Renderer::record`] keeps between frames ([`EmbedState`]): render passes,
//! framebuffers and pipelines for the caller's targets, culled lit pipelines, and the objects the
//! caller let go of. Everything cached is destroyed only once the last frame that used it is
//! complete by the frame rule (`super`'s module doc); nothing here waits on the device.

use std::collections::HashMap;
use std::sync::Arc;

use ash::vk;

use crate::gpu::device::Device;
use crate::gpu::handle::Owned;
use crate::render::attachments::{Attachments, PassShape};
use crate::render::lit_pass::{create_pipeline_for, PipelineKey};
use crate::render::live::LiveScene;
use crate::render::target_desc::{
    create_framebuffer, create_render_pass, DepthTest, ShapeKey, TargetDesc, TargetViews,
};
use crate::render::tiled::{TiledKey, TiledPipelines};
use crate::{Error, Result};

/// Past this many cached pipelines, those no frame in flight uses are destroyed.
const PIPELINE_LIMIT: usize = 32;
/// Past this many cached framebuffers, those no frame in flight uses are destroyed.
const FRAMEBUFFER_LIMIT: usize = 16;
/// What a renderer has built so far, for an engine's debug overlay or a test that a per-frame
/// update rebuilt nothing.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RendererStats {
    /// Graphics pipelines created (headless passes, culled and pre-pass frames, and
    /// [`Renderer::record`](crate::render::Renderer::record) together).
    pub pipelines_created: u64,
    /// Render passes created for [`TargetDesc`]s.
    pub render_passes_created: u64,
    /// Framebuffers created for [`TargetViews`].
    pub framebuffers_created: u64,
    /// Framebuffers alive now (cached or waiting for their last frame to complete).
    pub framebuffers_alive: usize,
    /// Graphics pipelines created while preparing or recording the current frame (the last frame
    /// number given to [`Renderer::record`](crate::render::Renderer::record) or
    /// [`Renderer::prepare_view`](crate::render::Renderer::prepare_view)): the hitches. Not
    /// counted: those [`Renderer::warm`](crate::render::Renderer::warm) builds.
    pub frame_pipelines_created: u64,
    /// Graphics pipelines [`Renderer::warm`](crate::render::Renderer::warm) created.
    pub pipelines_warmed: u64,
    /// Recordings of the current frame drawn with a warmed pipeline whose light counts are read
    /// at run time, because the pipeline specialised for the scene's present lights was not
    /// built (a light came or went since the last warm-up).
    pub frame_fallback_draws: u64,
    /// Render pass instances illum recorded into callers' command buffers, over all frames: its
    /// own ([`Renderer::record`](crate::render::Renderer::record)) and a culled scene's depth
    /// pre-pass.
    pub render_passes_recorded: u64,
    /// Bytes of mesh data uploaded to device-local memory through a staging copy
    /// ([`StaticMemory`](crate::render::StaticMemory)), over the renderer's life.
    pub static_bytes_staged: u64,
}

/// A culled lit pipeline for a caller's render pass, and the tiled pipelines whose layout (set 1:
/// tile lists and lights) it was built with.
struct TiledLit {
    // Field order is drop order.
    pipeline: Owned<vk::Pipeline>,
    _tiled: Arc<TiledPipelines>,
}

/// An object kept until the frame that last used it is complete.
struct Used<T> {
    value: T,
    last_frame: u64,
}

/// Whether work recorded in `last_frame` may still be pending while `frame` is recorded: by the
/// frame rule, frames up to `frame - frames_in_flight` are complete.
fn pending(last_frame: u64, frame: u64, frames_in_flight: usize) -> bool {
    last_frame.saturating_add(frames_in_flight as u64) > frame
}

/// Objects the caller let go of, destroyed once their last frame is complete.
// The values are held only to be dropped.
#[allow(dead_code)]
enum Retired {
    Framebuffer(Owned<vk::Framebuffer>),
    Scene(Box<LiveScene>),
}

/// A caller's target as pipelines and the scene's uniforms need it, from a [`TargetDesc`] (render
/// pass) or a [`super::RenderingDesc`] (dynamic rendering).
pub(crate) struct DrawTarget {
    pub(crate) shape: ShapeKey,
    pub(crate) attachments: Attachments,
    pub(crate) color_format: vk::Format,
    pub(crate) depth_test: DepthTest,
    /// Where the depth test came from, for errors: `TargetDesc.depth_test` or
    /// `RenderingDesc.depth_test`.
    pub(crate) field: &'static str,
}

impl DrawTarget {
    /// A [`TargetDesc`]'s, drawn in `render_pass` (made for it).
    pub(crate) fn for_pass(target: &TargetDesc, render_pass: vk::RenderPass) -> DrawTarget {
        DrawTarget {
            shape: target.shape(),
            attachments: Attachments::RenderPass(render_pass),
            color_format: target.color.format,
            depth_test: target.depth_test,
            field: "TargetDesc.depth_test",
        }
    }
}

/// The renderer's state for [`Renderer::record`].
pub(crate) struct EmbedState {
    pub(super) frames_in_flight: usize,
    frame: Option<u64>,
    // Drop order: retired objects and framebuffers, pipelines, then the render passes.
    retired: Vec<Used<Retired>>,
    framebuffers: HashMap<(vk::RenderPass, TargetViews), Used<Owned<vk::Framebuffer>>>,
    pipelines: HashMap<(PipelineKey, ShapeKey), Used<Owned<vk::Pipeline>>>,
    // The culled lit pipelines, each with the tiled pipelines whose layout it was built with.
    tiled_lit: HashMap<(TiledKey, ShapeKey), Used<TiledLit>>,
    render_passes: HashMap<TargetDesc, Owned<vk::RenderPass>>,
    pub(crate) stats: RendererStats,
}

impl EmbedState {
    pub(crate) fn new(frames_in_flight: usize) -> EmbedState {
        EmbedState {
            frames_in_flight,
            frame: None,
            retired: Vec::new(),
            framebuffers: HashMap::new(),
            pipelines: HashMap::new(),
            tiled_lit: HashMap::new(),
            render_passes: HashMap::new(),
            stats: RendererStats::default(),
        }
    }

    /// The last frame begun (0 before the first).
    pub(crate) fn current_frame(&self) -> u64 {
        self.frame.unwrap_or(0)
    }

    /// Starts recording `frame`: checks the numbering and destroys what is now known complete.
    pub(crate) fn begin(&mut self, frame: u64) -> Result<()> {
        if let Some(last) = self.frame {
            if frame < last {
                return Err(Error::InvalidUse {
                    what: "frame".to_string(),
                    message: format!("{frame} is before the last recorded frame {last}: frame numbers must not decrease"),
                });
            }
        }
        if self.frame != Some(frame) {
            self.stats.frame_pipelines_created = 0;
            self.stats.frame_fallback_draws = 0;
        }
        self.frame = Some(frame);
        let n = self.frames_in_flight;
        self.retired.retain(|r| pending(r.last_frame, frame, n));
        Ok(())
    }

    pub(super) fn render_pass(
        &mut self,
        device: &Arc<Device>,
        desc: &TargetDesc,
    ) -> Result<vk::RenderPass> {
        if let Some(pass) = self.render_passes.get(desc) {
            return Ok(pass.raw());
        }
        let pass = create_render_pass(device, desc)?;
        self.stats.render_passes_created += 1;
        let raw = pass.raw();
        self.render_passes.insert(*desc, pass);
        Ok(raw)
    }

    pub(super) fn framebuffer(
        &mut self,
        device: &Arc<Device>,
        render_pass: vk::RenderPass,
        desc: &TargetDesc,
        views: &TargetViews,
        frame: u64,
    ) -> Result<vk::Framebuffer> {
        let key = (render_pass, *views);
        if !self.framebuffers.contains_key(&key) {
            if self.framebuffers.len() >= FRAMEBUFFER_LIMIT {
                let n = self.frames_in_flight;
                self.framebuffers
                    .retain(|_, f| pending(f.last_frame, frame, n));
            }
            let value = create_framebuffer(device, render_pass, desc, views)?;
            self.stats.framebuffers_created += 1;
            self.framebuffers.insert(
                key,
                Used {
                    value,
                    last_frame: frame,
                },
            );
        }
        let entry = self
            .framebuffers
            .get_mut(&key)
            .ok_or(Error::Internal("framebuffer missing from its cache"))?;
        entry.last_frame = entry.last_frame.max(frame);
        Ok(entry.value.raw())
    }

    /// The pipeline cached for `key` in `target`, marked used by `frame`; `None` if none is built.
    pub(super) fn cached_pipeline(
        &mut self,
        key: &PipelineKey,
        target: &DrawTarget,
        frame: u64,
    ) -> Option<vk::Pipeline> {
        let entry = self.pipelines.get_mut(&(*key, target.shape))?;
        entry.last_frame = entry.last_frame.max(frame);
        Some(entry.value.raw())
    }

    pub(super) fn pipeline(
        &mut self,
        device: &Arc<Device>,
        layout: &crate::render::lit_pass::LitLayout,
        key: PipelineKey,
        target: &DrawTarget,
        frame: u64,
    ) -> Result<vk::Pipeline> {
        let cache_key = (key, target.shape);
        if !self.pipelines.contains_key(&cache_key) {
            if self.pipelines.len() >= PIPELINE_LIMIT {
                let n = self.frames_in_flight;
                self.pipelines
                    .retain(|_, p| pending(p.last_frame, frame, n));
            }
            let shape = PassShape {
                attachments: target.attachments,
                samples: vk::SampleCountFlags::from_raw(target.shape.samples),
                color_count: 1,
                first_drawn_stencil: false,
                depth_compare: Some(target.shape.compare),
            };
            let value = create_pipeline_for(device, layout, &shape, &key)?;
            self.stats.pipelines_created += 1;
            self.pipelines.insert(
                cache_key,
                Used {
                    value,
                    last_frame: frame,
                },
            );
        }
        let entry = self
            .pipelines
            .get_mut(&cache_key)
            .ok_or(Error::Internal("pipeline missing from its cache"))?;
        entry.last_frame = entry.last_frame.max(frame);
        Ok(entry.value.raw())
    }

    /// The culled lit pipeline for `tiled` (built for `tiled_key`) in the caller's `target`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn tiled_lit(
        &mut self,
        device: &Arc<Device>,
        layout: &crate::render::lit_pass::LitLayout,
        tiled: &Arc<TiledPipelines>,
        tiled_key: TiledKey,
        key: &PipelineKey,
        target: &DrawTarget,
        frame: u64,
    ) -> Result<vk::Pipeline> {
        let cache_key = (tiled_key, target.shape);
        if !self.tiled_lit.contains_key(&cache_key) {
            if self.tiled_lit.len() >= PIPELINE_LIMIT {
                let n = self.frames_in_flight;
                self.tiled_lit
                    .retain(|_, p| pending(p.last_frame, frame, n));
            }
            let pipeline = tiled.lit_pipeline_for(
                device,
                layout,
                key,
                target.attachments,
                target.shape.compare,
            )?;
            self.stats.pipelines_created += 1;
            let value = TiledLit {
                pipeline,
                _tiled: Arc::clone(tiled),
            };
            self.tiled_lit.insert(
                cache_key,
                Used {
                    value,
                    last_frame: frame,
                },
            );
        }
        let entry = self
            .tiled_lit
            .get_mut(&cache_key)
            .ok_or(Error::Internal("culled pipeline missing from its cache"))?;
        entry.last_frame = entry.last_frame.max(frame);
        Ok(entry.value.pipeline.raw())
    }

    pub(super) fn framebuffers_alive(&self) -> usize {
        self.framebuffers.len()
            + self
                .retired
                .iter()
                .filter(|r| matches!(r.value, Retired::Framebuffer(_)))
                .count()
    }

    /// Retires the framebuffers that use `view` (see `Renderer::forget_view`).
    pub(crate) fn forget_view(&mut self, view: vk::ImageView) {
        let forgotten: Vec<_> = self
            .framebuffers
            .keys()
            .filter(|(_, views)| views.uses(view))
            .copied()
            .collect();
        for key in forgotten {
            if let Some(used) = self.framebuffers.remove(&key) {
                self.retired.push(Used {
                    value: Retired::Framebuffer(used.value),
                    last_frame: used.last_frame,
                });
            }
        }
    }

    /// Keeps `scene` until its last frame is complete (see `Renderer::retire`).
    pub(crate) fn retire(&mut self, scene: LiveScene) {
        if let Some(last_frame) = scene.last_frame {
            self.retired.push(Used {
                value: Retired::Scene(Box::new(scene)),
                last_frame,
            });
        }
    }
}
