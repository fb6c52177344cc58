//! [`LiveScene`]: a scene an engine changes from frame to frame and records with
//! [`Renderer::record`](super::Renderer::record).
//!
//! **Per-frame data.** The scene keeps one set of uniform buffers (frame, light and material blocks
//! and their descriptor set) per frame in flight. Setters change only the host-side scene; `record`
//! for frame `F` writes slot `F % N` from it and binds that slot. The caller's contract (see
//! `Renderer::record`) is that frame `F − N` has completed when frame `F` is recorded, so the slot
//! being written is not read by any pending work, while frames `F − N + 1 ..= F − 1` keep reading
//! their own slots. A frame that records the scene more than once (several views, each with its
//! own size or camera) takes one more set per extra recording, made on first use and kept, so each
//! recording keeps the state it was recorded with. Object transforms and material choices are push
//! constants recorded into the command buffer, so they need no buffer at all. A culled frame's
//! depth image, tile lists and culling lights (`tiled::TiledDepth`) are per slot too, under the
//! same rule.
//!
//! **Specialisation.** Values (positions, colours, transforms, materials) never touch a pipeline.
//! What the pipeline is specialised on (the shading model, viewer, rate, depth convention, and what
//! else `PipelineKey::for_scene` takes from the scene) is looked up in the renderer's pipeline cache
//! at every `record`; a new combination builds one pipeline, a seen one reuses it.

use std::sync::Arc;

use glam::DMat4;

use super::gpu_scene::{GpuMesh, GpuScene};
use super::lit_pass::LitLayout;
use super::target_desc::DepthTest;
use super::textures::SceneTextures;
use super::tiled::TiledDepth;
use crate::gpu::device::Device;
use crate::scene::{edit, Camera, Light, Material, OutputFormat, Scene, Shading, MAX_LIGHTS};
use crate::{Error, Result};

/// A live scene slot's culling objects for one tiled key, and the last frame recorded with them
/// (the caller's frames drop them by the frame rule, `super::embed`).
pub(crate) struct SlotCulling {
    pub(crate) depth: TiledDepth,
    pub(crate) last_frame: u64,
}

/// A scene prepared for [`Renderer::record`](super::Renderer::record), with per-frame-in-flight
/// uniform buffers and setters for what changes per frame. Made by
/// [`Renderer::prepare_live`](super::Renderer::prepare_live).
///
/// Drop it only once the GPU has finished the last frame it was recorded in, or hand it to
/// [`Renderer::retire`](super::Renderer::retire), which keeps it until that frame is known to be
/// complete.
pub struct LiveScene {
    pub(crate) scene: Scene,
    // Per slot, the depth pre-pass and culling objects of its culled frames, one per size and
    // light count in use; they view the slot's light buffer (so they go first).
    pub(crate) culling: Vec<Vec<SlotCulling>>,
    // Per frame in flight, one set per recording of that frame (the first always there); each
    // holds its meshes.
    pub(crate) slots: Vec<Vec<GpuScene>>,
    pub(crate) last_frame: Option<u64>,
    // Recordings of `last_frame` so far.
    records: usize,
    // For the sets a second recording in one frame makes.
    meshes: Vec<Arc<GpuMesh>>,
    /// A textured scene's material sets, shared by every slot.
    textures: Option<Arc<SceneTextures>>,
    /// The encoding the host turns the colour attachment into, where that is not the attachment's
    /// own (the viewer blits an RGBA32F target into an 8-bit swapchain image): it, not the colour
    /// format, decides the clamping of per-vertex colours and the default culling bound, as the
    /// output format does for a headless render. `None`: the colour format's.
    pub(crate) output: Option<OutputFormat>,
}

impl std::fmt::Debug for LiveScene {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveScene")
            .field("source", &self.scene.source)
            .field("objects", &self.scene.objects.len())
            .field("lights", &self.scene.lights.len())
            .field("frames_in_flight", &self.slots.len())
            .field("last_frame", &self.last_frame)
            .finish_non_exhaustive()
    }
}

fn invalid(what: String, message: String) -> Error {
    Error::InvalidUse { what, message }
}

fn index_in(what: &str, index: usize, len: usize) -> Result<()> {
    if index < len {
        Ok(())
    } else {
        Err(invalid(
            format!("{what}[{index}]"),
            format!("out of range: the scene has {len}"),
        ))
    }
}

impl LiveScene {
    pub(crate) fn new(
        device: &Arc<Device>,
        layout: &LitLayout,
        scene: &Scene,
        meshes: Vec<Arc<GpuMesh>>,
        textures: Option<Arc<SceneTextures>>,
        frames_in_flight: usize,
    ) -> Result<LiveScene> {
        let slots = (0..frames_in_flight)
            .map(|_| {
                let slot = GpuScene::new(device, layout, scene, meshes.clone(), textures.clone());
                Ok(vec![slot?])
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(LiveScene {
            scene: scene.clone(),
            culling: slots.iter().map(|_| Vec::new()).collect(),
            slots,
            last_frame: None,
            records: 0,
            meshes,
            textures,
            output: None,
        })
    }

    /// The scene as it will be recorded next (lights, materials, transforms as last set).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The colour `illum render` clears to: the scene's `[image] background`, linear, alpha 1.
    /// Clear the scope's colour attachment (or the view's rectangle of it) to this for an image
    /// that matches the headless render; for an `_SRGB` attachment the device encodes it, as for
    /// every colour illum writes.
    pub fn clear_color(&self) -> [f32; 4] {
        let b = self.scene.image.background;
        [b.x as f32, b.y as f32, b.z as f32, 1.0]
    }

    /// Replaces light `index` (a move, a new colour, even a new type). Checked as the scene file
    /// would be (finite, in range); the direction is normalised.
    pub fn set_light(&mut self, index: usize, light: Light) -> Result<()> {
        index_in("lights", index, self.scene.lights.len())?;
        self.scene.lights[index] = edit::light(&self.scene.source, index, &light)?;
        Ok(())
    }

    /// Replaces every light (lights appear and go; at most
    /// [`MAX_LIGHTS`](crate::scene::MAX_LIGHTS)).
    pub fn set_lights(&mut self, lights: &[Light]) -> Result<()> {
        if lights.len() > MAX_LIGHTS {
            return Err(invalid(
                "lights".to_string(),
                format!("{} lights exceed the limit of {MAX_LIGHTS}", lights.len()),
            ));
        }
        let checked = lights
            .iter()
            .enumerate()
            .map(|(i, light)| edit::light(&self.scene.source, i, light))
            .collect::<Result<Vec<_>>>()?;
        self.scene.lights = checked;
        Ok(())
    }

    /// Replaces material `index` of [`Scene::materials`] (its colours, shininess, emission).
    pub fn set_material(&mut self, index: usize, material: Material) -> Result<()> {
        index_in("materials", index, self.scene.materials.len())?;
        edit::material(&self.scene.source, index, &material)?;
        self.scene.materials[index] = material;
        Ok(())
    }

    /// Gives object `index` a new model matrix (object to world space, finite and invertible).
    pub fn set_transform(&mut self, index: usize, transform: DMat4) -> Result<()> {
        index_in("objects", index, self.scene.objects.len())?;
        edit::transform(&self.scene.source, index, &transform)?;
        self.scene.objects[index].transform = transform;
        Ok(())
    }

    /// Draws every part of object `index` with material `material` (an index into
    /// [`Scene::materials`]).
    pub fn set_object_material(&mut self, index: usize, material: usize) -> Result<()> {
        index_in("objects", index, self.scene.objects.len())?;
        index_in("materials", material, self.scene.materials.len())?;
        for part in &mut self.scene.objects[index].part_materials {
            *part = material;
        }
        Ok(())
    }

    /// Moves the camera (checked as `[camera]` would be). A changed depth convention selects
    /// another pipeline.
    pub fn set_camera(&mut self, camera: Camera) -> Result<()> {
        self.scene.camera = edit::camera(&self.scene.source, &camera)?;
        Ok(())
    }

    /// Changes the `[shading]` settings. The global ambient light is a value; the model, rate and
    /// viewer are specialisations and select another pipeline.
    pub fn set_shading(&mut self, shading: Shading) -> Result<()> {
        edit::shading(&self.scene.source, &shading)?;
        self.scene.shading = shading;
        Ok(())
    }

    /// Takes the target's sample count and depth convention (what the pipeline is specialised
    /// on); a scene file that set `camera.depth` to the other convention than the target's (named
    /// `field`) is refused.
    pub(crate) fn adopt_target(
        &mut self,
        samples: u32,
        (depth_test, field): (&DepthTest, &str),
    ) -> Result<()> {
        let camera = &mut self.scene.camera;
        if camera.depth_explicit && camera.depth != depth_test.mode {
            return Err(invalid(
                format!("{field}.mode"),
                format!(
                    "{:?} contradicts camera.depth = {:?} of {}: the target's depth buffer and \
                     the scene must agree (leave camera.depth out of the scene to follow the \
                     target)",
                    depth_test.mode,
                    camera.depth,
                    self.scene.source.display()
                ),
            ));
        }
        camera.depth = depth_test.mode;
        self.scene.image.samples = samples;
        Ok(())
    }

    /// Writes the uniform set of this recording of `frame` from the current scene, for the
    /// target (the target, not the file, decides the size, and with it the projection's aspect,
    /// the sample count and the depth convention), and returns the slot's index and the set's
    /// index in it. A scene file that set `camera.depth` to the other convention than the target's
    /// (named `field`) is refused.
    pub(crate) fn write_slot(
        &mut self,
        device: &Arc<Device>,
        layout: &LitLayout,
        frame: u64,
        extent: ash::vk::Extent2D,
        samples: u32,
        (depth_test, field): (&DepthTest, &str),
    ) -> Result<(usize, usize)> {
        self.adopt_target(samples, (depth_test, field))?;
        self.scene.image.width = extent.width;
        self.scene.image.height = extent.height;
        let slot = (frame % self.slots.len() as u64) as usize;
        let record = if self.last_frame == Some(frame) {
            self.records
        } else {
            0
        };
        if record == self.slots[slot].len() {
            let set = GpuScene::new(
                device,
                layout,
                &self.scene,
                self.meshes.clone(),
                self.textures.clone(),
            )?;
            self.slots[slot].push(set);
        }
        self.slots[slot][record].update(&self.scene)?;
        self.last_frame = Some(frame);
        self.records = record + 1;
        Ok((slot, record))
    }
}
