//! Recording the lit pass into the caller's command buffer: [`Renderer::record`] and the caches
//! behind it.
//!
//! **Frames.** The caller numbers its frames (any increasing `u64`) and promises that when it
//! records frame `F`, the GPU has finished every frame up to `F − N`, `N` being
//! [`Renderer::frames_in_flight`] (the usual "wait for the fence of the frame that last used this
//! slot" of a frame loop). That one rule is what makes every host write and every destruction here
//! safe without a wait: a live scene's uniform slot `F % N` is free, and a cached object last used
//! in frame `L` may be destroyed once `L + N <= F`.
//!
//! **Caches.** Render passes: one per distinct [`TargetDesc`], kept until the renderer is dropped.
//! Pipelines: one per specialisation and render-pass compatibility (formats, samples); past
//! `PIPELINE_LIMIT`, those not used in a frame still in flight are destroyed. Framebuffers: one per
//! render pass and [`TargetViews`]; past `FRAMEBUFFER_LIMIT`, likewise. Culled frames' lit
//! pipelines: one per tiled key and render-pass shape, evicted like the others.
//! [`Renderer::forget_view`] retires the framebuffers of a view the caller is about to destroy (a
//! later view could get the same handle), and [`Renderer::retire`] a live scene; both are
//! destroyed once their last frame is complete. Nothing ever waits on the device or a fence.
//!
//! Files: `cache` (what is kept between frames, and when it is destroyed); the recording is here.

mod cache;
mod warm;

pub use cache::RendererStats;
pub(crate) use cache::{DrawTarget, EmbedState};

use std::sync::Arc;

use ash::vk;

use crate::gpu::device::Device;
use crate::gpu::render_pass::{clear_values, record_in_pass, PassInstance};
use crate::render::draws::{draws, Draw, LitDraws, ViewArea};
use crate::render::gpu_scene::GpuMesh;
use crate::render::lit_pass::{depth_convention, FragmentStage, PipelineKey};
use crate::render::live::{LiveScene, SlotCulling};
use crate::render::target_desc::{clamps, encoding, TargetDesc, TargetViews};
use crate::render::tiled::{self, TiledDepth, TiledKey};
use crate::render::Renderer;
use crate::scene::{OutputFormat, Scene};
use crate::{Error, Result};

/// Frames in flight of [`Renderer::new`].
pub(crate) const DEFAULT_FRAMES_IN_FLIGHT: usize = 2;

/// The lit pipeline's key for `scene` drawn into `target`: clamped as the caller's format (or
/// the scene's output) says, and the colour only, since a caller's target holds no extra outputs
/// (those are the headless frames', `super::aov`).
pub(super) fn embedded_key(scene: &LiveScene, target: &DrawTarget) -> PipelineKey {
    let clamped = scene
        .output
        .map_or_else(|| clamps(target.color_format), OutputFormat::is_8bit);
    let mut key = PipelineKey::for_scene(&scene.scene, FragmentStage::Lit, clamped);
    key.aov = super::aov::AovTargets::NONE;
    key
}

/// Drops the slot's culling objects that its last frame (`frame − N`) did not use: by the frame
/// rule, frames up to `frame − N` are complete, so nothing pending reads them. Objects used by
/// frame `frame − N` stay: the same frame may record the scene into another target (size) too.
fn drop_stale_culling(entries: &mut Vec<SlotCulling>, frame: u64, frames_in_flight: usize) {
    entries.retain(|e| e.last_frame.saturating_add(frames_in_flight as u64) >= frame);
}

/// One recording's draws, once the work before the caller's pass is recorded: every handle they
/// bind, resolved, so that recording them borrows nothing (several can wait for one scope).
pub(crate) struct FrameDraws {
    pipeline: vk::Pipeline,
    pipeline_layout: vk::PipelineLayout,
    set: vk::DescriptorSet,
    tile_set: Option<vk::DescriptorSet>,
    // Held so that a mesh the cache lets go of lives until these draws are recorded; the
    // submission is covered by the frame rule, which keeps the scene's slot alive.
    meshes: Vec<Arc<GpuMesh>>,
    material_sets: Vec<vk::DescriptorSet>,
    instances: Option<vk::Buffer>,
    draw_list: Vec<Draw>,
    pub(crate) area: ViewArea,
}

impl FrameDraws {
    /// Records the draws into `cmd`, inside the caller's render pass instance or rendering scope.
    pub(crate) fn record(&self, device: &Device, cmd: vk::CommandBuffer) {
        LitDraws {
            pipeline: self.pipeline,
            pipeline_layout: self.pipeline_layout,
            set: self.set,
            tile_set: self.tile_set,
            meshes: &self.meshes,
            draws: &self.draw_list,
            area: self.area,
            material_sets: &self.material_sets,
            instances: self.instances,
        }
        .record(device, cmd);
    }
}

impl Renderer {
    /// A renderer whose [`Renderer::record`] lets `frames_in_flight` frames (at least 1) be
    /// pending on the GPU at once. [`Renderer::new`] uses 2.
    pub fn with_frames_in_flight(
        context: &crate::gpu::Context,
        frames_in_flight: usize,
    ) -> Result<Renderer> {
        let mut renderer = Renderer::new(context)?;
        renderer.embedded = EmbedState::new(frames_in_flight.max(1));
        Ok(renderer)
    }

    /// How many frames recorded with [`Renderer::record`] may be pending on the GPU at once.
    pub fn frames_in_flight(&self) -> usize {
        self.embedded.frames_in_flight
    }

    /// What this renderer has built so far.
    pub fn stats(&self) -> RendererStats {
        RendererStats {
            framebuffers_alive: self.embedded.framebuffers_alive(),
            static_bytes_staged: self.meshes.staged_bytes,
            ..self.embedded.stats
        }
    }

    /// Uploads `scene` (its meshes, cached with those of headless scenes; one set of uniform
    /// buffers per frame in flight) for [`Renderer::record`]. The scene's `[image]` size and
    /// samples are ignored there: the target decides them.
    pub fn prepare_live(&mut self, scene: &Scene) -> Result<LiveScene> {
        let textures = super::gpu_scene::GpuScene::textures(
            &self.device,
            &self.layout,
            scene,
            &mut self.textures,
        )?;
        let textured = textures.is_some();
        let meshes = scene
            .meshes
            .iter()
            .map(|m| self.meshes.get(&self.device, m, None, textured))
            .collect::<Result<Vec<_>>>()?;
        LiveScene::new(
            &self.device,
            &self.layout,
            scene,
            meshes,
            textures,
            self.embedded.frames_in_flight,
        )
    }

    /// What [`Renderer::prepare`] refuses of `scene` at its `[image]` size and samples (the
    /// device's limits), for a host that draws a live scene at that size (the viewer, which
    /// checks a reloaded scene before it replaces the one shown).
    #[cfg(feature = "viewer")]
    pub(crate) fn check_limits(&self, scene: &Scene) -> Result<()> {
        crate::render::limits::check_limits(&self.device, scene)
    }

    /// Records the lit pass of `scene`, as it is now, into the caller's `cmd`, rendering to
    /// `views`, described by `target`, as frame `frame`: illum's own render pass instance. (To
    /// draw inside a dynamic-rendering scope the caller has begun instead, see
    /// [`Renderer::prepare_frame`].)
    ///
    /// What is recorded: one render pass instance (built for `target`, with
    /// [`TargetDesc::subpass_dependencies`]; render area, viewport and scissor are the whole
    /// `views.extent`), the pipeline, the descriptor set of the scene's slot for this frame, and
    /// the draws. No query or submission; nothing waits. The attachments arrive in their
    /// `initial_layout`s and are left in their `final_layout`s. The depth test is
    /// `target.depth_test`'s, and the projection follows its convention.
    ///
    /// A scene that the headless renderer would draw culled (`[culling]`, per-fragment shading,
    /// at least `culling.min_lights` point or spot lights) is culled here too when `target` is
    /// single-sampled (`docs/culling.md`): before the render pass, a depth pre-pass into the
    /// slot's own depth image, the culling pass and a compute → fragment barrier over the slot's
    /// own tile lists; the lit pass then tests against the caller's depth attachment as usual and
    /// evaluates each tile's kept lights only. The bound ε defaults to half a step of the colour
    /// attachment's encoding. Those objects are the slot's, so the frame rule covers them.
    ///
    /// **State left bound in `cmd`** (the caller rebinds what it uses next): the graphics
    /// pipeline; descriptor set 0 (and, culled, set 1) of illum's pipeline layout; vertex buffer
    /// binding 0 and the index buffer of the last mesh drawn; the dynamic viewport, scissor, cull
    /// mode and front face; push-constant bytes 0..128 of the vertex and fragment stages.
    /// Culled, also the compute pipeline and its descriptor set. Nothing outside the render pass
    /// instance is left in a render pass.
    ///
    /// An error leaves `cmd` as it was only when it is returned before anything is recorded
    /// (bad use, a failed creation); otherwise nothing fails after recording begins.
    ///
    /// # Safety
    /// - `cmd` is a primary command buffer in the recording state, outside a render pass, from a
    ///   pool of the context's queue family; it is submitted to a queue of that family.
    /// - `frame` never decreases from one call to the next; and when frame `F` is recorded, the
    ///   GPU has finished all work recorded for frames up to `F − N` (N =
    ///   [`Renderer::frames_in_flight`]). A scene may be recorded more than once in one frame
    ///   (several views): each recording gets its own uniforms (made on the first frame that
    ///   needs them, then kept) and shows the scene as it was when recorded.
    /// - The views are live views of images created for `target` (formats, samples, usage as
    ///   attachments) and stay alive until that work completes; call
    ///   [`Renderer::forget_view`] before destroying one.
    /// - The caller synchronises any other use of the images with the pass (see
    ///   [`TargetDesc::subpass_dependencies`]).
    ///
    /// A change of value (light, material, transform, camera position) writes the slot's buffers
    /// and creates nothing; a new specialisation (shading model, rate, viewer, depth convention,
    /// colour clamping) builds one pipeline, once.
    pub unsafe fn record(
        &mut self,
        cmd: vk::CommandBuffer,
        scene: &mut LiveScene,
        target: &TargetDesc,
        views: &TargetViews,
        frame: u64,
    ) -> Result<()> {
        self.check_slots(scene)?;
        self.embedded.begin(frame)?;
        let render_pass = self.embedded.render_pass(&self.device, target)?;
        let framebuffer =
            self.embedded
                .framebuffer(&self.device, render_pass, target, views, frame)?;
        let draw_target = DrawTarget::for_pass(target, render_pass);
        let draws = self.prepare_draws(
            cmd,
            scene,
            &draw_target,
            ViewArea::full(views.extent),
            frame,
        )?;
        let background = scene.scene.image.background.as_vec3();
        let clears = clear_values(
            &[[background.x, background.y, background.z, 1.0]],
            target.depth_test.clear_value,
            usize::from(target.resolve.is_some()),
        );
        let instance = PassInstance {
            render_pass,
            framebuffer,
            extent: views.extent,
            clears: &clears,
        };
        self.embedded.stats.render_passes_recorded += 1;
        // SAFETY: by the caller's contract cmd is recording outside a render pass; the render pass
        // and framebuffer are cached here and outlive the frame by the frame rule.
        unsafe {
            record_in_pass(&self.device, cmd, &instance, || {
                draws.record(&self.device, cmd)
            })
        };
        Ok(())
    }

    /// Refuses a scene prepared for another number of frames in flight.
    pub(crate) fn check_slots(&self, scene: &LiveScene) -> Result<()> {
        let n = self.embedded.frames_in_flight;
        if scene.slots.len() != n {
            return Err(Error::InvalidUse {
                what: "scene".to_string(),
                message: format!(
                    "prepared for {} frames in flight; this renderer has {n}",
                    scene.slots.len()
                ),
            });
        }
        Ok(())
    }

    /// Everything of one recording of `scene` up to its draws: writes the slot's uniforms for
    /// `target`'s size, samples and depth convention, finds (or builds) the pipeline, and for a
    /// culled scene records the depth pre-pass and the culling pass into `cmd`, which must be
    /// outside any render pass or rendering scope.
    pub(crate) fn prepare_draws(
        &mut self,
        cmd: vk::CommandBuffer,
        scene: &mut LiveScene,
        target: &DrawTarget,
        area: ViewArea,
        frame: u64,
    ) -> Result<FrameDraws> {
        let extent = area.viewport.extent;
        let n = self.embedded.frames_in_flight;
        target.depth_test.check(target.field)?;
        let (slot, record) = scene.write_slot(
            &self.device,
            &self.layout,
            frame,
            extent,
            target.shape.samples,
            (&target.depth_test, target.field),
        )?;
        let key = embedded_key(scene, target);
        let draw_list = draws(&scene.scene, key.instanced && !tiled::applies(&scene.scene));
        drop_stale_culling(&mut scene.culling[slot], frame, n);
        let built_before = self.embedded.stats.pipelines_created;
        let chosen = if tiled::applies(&scene.scene) {
            self.record_culling(cmd, scene, (slot, record), &key, target, &draw_list, frame)
                .map(|(pipeline, layout, index)| (pipeline, layout, Some(index)))
        } else {
            self.lit_pipeline(key, target, frame)
                .map(|pipeline| (pipeline, self.layout.for_key(&key), None))
        };
        let built = self.embedded.stats.pipelines_created - built_before;
        self.embedded.stats.frame_pipelines_created += built;
        let (pipeline, pipeline_layout, culling) = chosen?;
        let tile_set = culling.and_then(|index| scene.culling[slot][index].depth.tile_set());
        let gpu_scene = &scene.slots[slot][record];
        Ok(FrameDraws {
            pipeline,
            pipeline_layout,
            set: gpu_scene.set(),
            tile_set,
            meshes: gpu_scene.meshes.clone(),
            material_sets: gpu_scene.material_sets().to_vec(),
            instances: gpu_scene.instance_buffer(),
            draw_list,
            area,
        })
    }

    /// The lit pipeline for `key` in `target`: the one specialised for the scene's lights if it is
    /// built; else a warmed one whose light counts are read at run time (a light came or went
    /// since [`Renderer::warm`]), which draws the same image; else the specialised one, built now.
    fn lit_pipeline(
        &mut self,
        key: PipelineKey,
        target: &DrawTarget,
        frame: u64,
    ) -> Result<vk::Pipeline> {
        if let Some(pipeline) = self.embedded.cached_pipeline(&key, target, frame) {
            return Ok(pipeline);
        }
        if let Some(pipeline) = self.embedded.cached_pipeline(&key.generic(), target, frame) {
            self.embedded.stats.frame_fallback_draws += 1;
            return Ok(pipeline);
        }
        self.embedded
            .pipeline(&self.device, &self.layout, key, target, frame)
    }

    /// A culled frame's work before the caller's pass: the slot's depth pre-pass and culling
    /// objects for this key, made (or rewritten for this frame's camera and lights), recorded
    /// into `cmd`; returns the culled lit pipeline for `target`, its layout and the index of the
    /// objects in the slot's list.
    #[allow(clippy::too_many_arguments)]
    fn record_culling(
        &mut self,
        cmd: vk::CommandBuffer,
        live: &mut LiveScene,
        (slot, record): (usize, usize),
        key: &PipelineKey,
        target: &DrawTarget,
        draw_list: &[Draw],
        frame: u64,
    ) -> Result<(vk::Pipeline, vk::PipelineLayout, usize)> {
        let tiled_key = TiledKey::embedded(&live.scene, key);
        let pipelines = self.tiled_pipelines(&tiled_key)?;
        let output = live.output.unwrap_or_else(|| encoding(target.color_format));
        let epsilon = live.scene.culling.epsilon_for(output);
        let lights = live.slots[slot][record].light_buffer();
        // Objects for this key over this recording's light buffer (a buffer that grew needs new
        // ones) are rewritten: each recording of a frame has its own light buffer, so they were
        // last used by an earlier frame of the slot, which is complete (frame rule).
        let entries = &mut live.culling[slot];
        let found = entries
            .iter()
            .position(|e| e.depth.uses(&pipelines) && e.depth.lights() == lights.id);
        let index = match found {
            Some(index) => {
                entries[index].depth.update(&live.scene, epsilon)?;
                entries[index].last_frame = frame;
                index
            }
            None => {
                let depth = TiledDepth::new(
                    &self.device,
                    Arc::clone(&pipelines),
                    &live.scene,
                    epsilon,
                    lights,
                    false,
                )?;
                entries.push(SlotCulling {
                    depth,
                    last_frame: frame,
                });
                entries.len() - 1
            }
        };
        let pipeline = self.embedded.tiled_lit(
            &self.device,
            &self.layout,
            &pipelines,
            tiled_key,
            key,
            target,
            frame,
        )?;
        let (clear, _) = depth_convention(key.depth);
        self.embedded.stats.render_passes_recorded += 1;
        live.culling[slot][index].depth.record(
            &self.device,
            cmd,
            &live.slots[slot][record],
            draw_list,
            clear,
        );
        Ok((pipeline, pipelines.pipeline_layout(), index))
    }

    /// Retires the framebuffers that use `view`, which the caller is about to destroy (after the
    /// GPU has finished with it, as Vulkan requires). They are destroyed once the frames that used
    /// them are complete; a later view with the same handle gets a new framebuffer.
    pub fn forget_view(&mut self, view: vk::ImageView) {
        self.embedded.forget_view(view);
    }

    /// Takes `scene` and destroys it once the last frame it was recorded in is complete, so the
    /// caller need not wait for that frame before letting go of it.
    pub fn retire(&mut self, scene: LiveScene) {
        self.embedded.retire(scene);
    }
}
