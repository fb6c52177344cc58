//! The draw list of a scene ([`draws`]: per object part, its mesh, cull mode, front face and
//! push constants) and its recording inside a begun pass ([`LitDraws`]). Every frame path
//! records its lit draws through here: the headless, tiled and embedded frames alike. Nothing is
//! owned: the meshes and sets belong to the scene, which outlives the submission.

use std::sync::Arc;

use ash::vk;

use super::gpu_scene::GpuMesh;
use super::uniforms::{pack_draw, DrawPush};
use crate::gpu::device::Device;
use crate::gpu::render_pass::{record_in_pass, PassInstance};
use crate::scene::{camera::mirrors, Cull, Scene};
use crate::shading::constants::MATERIAL_SET;

/// Where a recording draws: its viewport (depth range 0..=1) and scissor, in pixels of the
/// attachments.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct ViewArea {
    pub(crate) viewport: vk::Rect2D,
    pub(crate) scissor: vk::Rect2D,
}

impl ViewArea {
    /// The whole of an `extent`-sized target.
    pub(crate) fn full(extent: vk::Extent2D) -> ViewArea {
        let rect = vk::Rect2D {
            offset: vk::Offset2D::default(),
            extent,
        };
        ViewArea {
            viewport: rect,
            scissor: rect,
        }
    }
}

/// One indexed draw: a mesh part of an object, or of a run of objects drawn as its instances.
pub(crate) struct Draw {
    mesh: usize,
    cull: vk::CullModeFlags,
    front: vk::FrontFace,
    push: DrawPush,
    first_index: u32,
    index_count: u32,
    /// The run's first object (its entry in the instance stream) and its length; (0, 1) for a
    /// draw that reads its transforms from the push constants.
    first_instance: u32,
    instance_count: u32,
}

/// The one recorder of a lit pass's draws, for every frame illum records: the headless plain
/// frame, the tiled pre-pass and lit pass, and an engine's or the viewer's frame into the caller's
/// target (its own render pass instance, or the caller's dynamic-rendering scope). Inside a begun
/// pass it binds the pipeline, sets the viewport and scissor, binds set 0 and, for a
/// culled frame, set 1 (the tile lists), then per draw its mesh, cull mode, front face and push
/// constants.
pub(crate) struct LitDraws<'a> {
    pub(crate) pipeline: vk::Pipeline,
    /// A layout whose set 0 and push range are the lit pass's (and set 1 the tile set's, culled).
    pub(crate) pipeline_layout: vk::PipelineLayout,
    pub(crate) set: vk::DescriptorSet,
    /// The culled frame's tile lists and lights, bound at set 1.
    pub(crate) tile_set: Option<vk::DescriptorSet>,
    pub(crate) meshes: &'a [Arc<GpuMesh>],
    pub(crate) draws: &'a [Draw],
    pub(crate) area: ViewArea,
    /// A textured scene's material sets by material index, bound at `MATERIAL_SET` per draw (its
    /// pipeline layout is the textured one); empty for an untextured scene.
    pub(crate) material_sets: &'a [vk::DescriptorSet],
    /// An instanced scene's per-instance transforms, bound at binding 2 (`super::instances`).
    pub(crate) instances: Option<vk::Buffer>,
}

impl LitDraws<'_> {
    /// Records the draws in their own instance of `instance`'s render pass.
    ///
    /// # Safety
    /// As [`record_in_pass`]: `cmd` is recording outside a render pass, and every handle here and
    /// in `instance` outlives the submission.
    pub(crate) unsafe fn record_in(
        &self,
        device: &Device,
        cmd: vk::CommandBuffer,
        instance: &PassInstance<'_>,
    ) {
        // SAFETY: the caller's contract above; `record` records only commands valid in a pass.
        unsafe { record_in_pass(device, cmd, instance, || self.record(device, cmd)) };
    }

    /// Records the draws inside a begun render pass or rendering scope compatible with the
    /// pipeline.
    pub(crate) fn record(&self, device: &Device, cmd: vk::CommandBuffer) {
        let pipeline_layout = self.pipeline_layout;
        let raw = &device.raw;
        let rect = self.area.viewport;
        let viewport = vk::Viewport {
            x: rect.offset.x as f32,
            y: rect.offset.y as f32,
            width: rect.extent.width as f32,
            height: rect.extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        // SAFETY: cmd is recording inside a render pass compatible with the pipeline; the caller
        // keeps every handle alive until the submission has completed.
        unsafe {
            raw.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipeline);
            raw.cmd_set_viewport(cmd, 0, &[viewport]);
            raw.cmd_set_scissor(cmd, 0, &[self.area.scissor]);
            raw.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                pipeline_layout,
                0,
                &[self.set],
                &[],
            );
            if let Some(tiles) = self.tile_set {
                raw.cmd_bind_descriptor_sets(
                    cmd,
                    vk::PipelineBindPoint::GRAPHICS,
                    pipeline_layout,
                    1,
                    &[tiles],
                    &[],
                );
            }
        }
        if let Some(instances) = self.instances {
            // SAFETY: as above; the pipeline reads binding 2 per instance.
            unsafe { raw.cmd_bind_vertex_buffers(cmd, 2, &[instances], &[0]) };
        }
        let mut bound_mesh = None;
        let mut bound_material = None;
        for draw in self.draws {
            let buffers = &self.meshes[draw.mesh];
            // SAFETY: as above; the push range matches the pipeline layout.
            unsafe {
                if bound_mesh != Some(draw.mesh) {
                    raw.cmd_bind_vertex_buffers(cmd, 0, &[buffers.vertices.raw()], &[0]);
                    if let Some(surface) = &buffers.surface {
                        raw.cmd_bind_vertex_buffers(cmd, 1, &[surface.raw()], &[0]);
                    }
                    raw.cmd_bind_index_buffer(cmd, buffers.indices.raw(), 0, vk::IndexType::UINT32);
                    bound_mesh = Some(draw.mesh);
                }
                let material = draw.push.material as usize;
                if let Some(&set) = self.material_sets.get(material) {
                    if bound_material != Some(material) {
                        raw.cmd_bind_descriptor_sets(
                            cmd,
                            vk::PipelineBindPoint::GRAPHICS,
                            pipeline_layout,
                            MATERIAL_SET,
                            &[set],
                            &[],
                        );
                        bound_material = Some(material);
                    }
                }
                raw.cmd_set_cull_mode(cmd, draw.cull);
                raw.cmd_set_front_face(cmd, draw.front);
                raw.cmd_push_constants(
                    cmd,
                    pipeline_layout,
                    vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
                    0,
                    bytemuck::bytes_of(&draw.push),
                );
                raw.cmd_draw_indexed(
                    cmd,
                    draw.index_count,
                    draw.instance_count,
                    draw.first_index,
                    0,
                    draw.first_instance,
                );
            }
        }
    }
}

/// The draw list: per object, its cull mode and front face, and one push-constant block per part;
/// with `instanced`, per run of objects that repeat one draw (`super::instances::runs`), one draw
/// per part with the run's objects as its instances.
pub(crate) fn draws(scene: &Scene, instanced: bool) -> Vec<Draw> {
    draws_numbered(scene, instanced, false)
}

/// [`draws`], and with `by_object` every draw's first instance the object's index in the scene
/// (an instanced run's already is), so that `gl_InstanceIndex` names the object: the draws of a
/// scene with extra outputs (`super::aov`), whose pipelines read no per-instance binding unless
/// `instanced`.
pub(crate) fn draws_numbered(scene: &Scene, instanced: bool, by_object: bool) -> Vec<Draw> {
    let runs = if instanced {
        super::instances::runs(scene)
    } else {
        (0..scene.objects.len()).map(|i| (i, 1)).collect()
    };
    let mut draws = Vec::new();
    for (index, count) in runs {
        let object = &scene.objects[index];
        let (cull, two_sided) = match object.cull {
            Cull::Back => (vk::CullModeFlags::BACK, false),
            Cull::None => (vk::CullModeFlags::NONE, true),
        };
        // The projection flips Y, which keeps counter-clockwise front faces counter-clockwise in
        // framebuffer space; a mirroring transform reverses them, and so does a host's projection
        // that does not flip Y.
        let front = if mirrors(&scene.model_view(index)) != scene.camera.projection_mirrors() {
            vk::FrontFace::CLOCKWISE
        } else {
            vk::FrontFace::COUNTER_CLOCKWISE
        };
        let mesh = &scene.meshes[object.mesh];
        for (part, &material) in mesh.parts.iter().zip(&object.part_materials) {
            // A material whose constant alpha is below its cutoff draws nothing.
            if scene
                .materials
                .get(material)
                .is_some_and(|m| super::surface::masked_out(m, mesh))
            {
                continue;
            }
            draws.push(Draw {
                mesh: object.mesh,
                cull,
                front,
                push: pack_draw(scene, index, material, two_sided),
                first_index: part.first_index,
                index_count: part.index_count,
                first_instance: if instanced || by_object {
                    index as u32
                } else {
                    0
                },
                instance_count: count as u32,
            });
        }
    }
    draws
}
