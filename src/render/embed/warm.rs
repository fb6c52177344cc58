//! Building a live scene's pipelines off the frame ([`Renderer::warm`]), so that no frame of an
//! engine's loop stops to compile one.
//!
//! **What is built.** For the target's formats, samples and depth convention: the pipeline
//! specialised for the scene as it is now, and beside it the same specialisation with the light
//! counts read at run time and every light path present (`PipelineKey::generic`). A frame whose
//! lights no longer match the specialised pipeline (a light added or removed, a type changed)
//! draws with that second pipeline instead of building one: the same equation, with the loops
//! bounded by the counts in the frame block, so the image is the same (the generic pipeline is
//! held to the reference like every other). Warming again after such a change builds the new
//! specialised pipeline, off the frame. A culled scene's depth pre-pass, culling and culled lit
//! pipelines are built for the scene's present light count.
//!
//! What no warm-up can cover, and builds one pipeline in the frame where it first appears: a new
//! shading model, rate or viewer, textures appearing, a two-sided object in a one-sided scene, a
//! scene that becomes culled (it gains enough point or spot lights) or stops being culled.

use super::DrawTarget;
use crate::render::live::LiveScene;
use crate::render::target_desc::TargetDesc;
use crate::render::tiled::{self, TiledKey};
use crate::render::{Renderer, RenderingDesc};
use crate::Result;

impl Renderer {
    /// Builds every pipeline `scene` needs to be drawn into a rendering scope described by
    /// `target` ([`Renderer::prepare_view`]), outside any frame: see the module notes for what a
    /// warmed scene may then change without building one. Returns how many pipelines it built
    /// (0 when all were built already). It records nothing and may be called at any time, from
    /// the thread that owns the renderer.
    pub fn warm(&mut self, scene: &mut LiveScene, target: &RenderingDesc) -> Result<u64> {
        target.check(self)?;
        self.check_slots(scene)?;
        self.warm_for(scene, &target.draw_target())
    }

    /// [`Renderer::warm`] for illum's own render pass ([`Renderer::record`]) into targets
    /// described by `target`.
    pub fn warm_pass(&mut self, scene: &mut LiveScene, target: &TargetDesc) -> Result<u64> {
        self.check_slots(scene)?;
        let render_pass = self.embedded.render_pass(&self.device, target)?;
        self.warm_for(scene, &DrawTarget::for_pass(target, render_pass))
    }

    fn warm_for(&mut self, scene: &mut LiveScene, target: &DrawTarget) -> Result<u64> {
        target.depth_test.check(target.field)?;
        scene.adopt_target(target.shape.samples, (&target.depth_test, target.field))?;
        let before = self.embedded.stats.pipelines_created;
        let frame = self.embedded.current_frame();
        let key = super::embedded_key(scene, target);
        let (device, layout) = (std::sync::Arc::clone(&self.device), &self.layout);
        if tiled::applies(&scene.scene) {
            let tiled_key = TiledKey::embedded(&scene.scene, &key);
            let pipelines = self.tiled_pipelines(&tiled_key)?;
            let layout = &self.layout;
            self.embedded
                .tiled_lit(&device, layout, &pipelines, tiled_key, &key, target, frame)?;
        } else {
            for key in [key, key.generic()] {
                self.embedded
                    .pipeline(&device, layout, key, target, frame)?;
            }
        }
        let built = self.embedded.stats.pipelines_created - before;
        self.embedded.stats.pipelines_warmed += built;
        Ok(built)
    }
}
