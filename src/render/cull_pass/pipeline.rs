//! One specialisation of the culling pass: its set layout, pipeline layout and compute pipeline,
//! created through the pipeline cache. Shared by every frame whose scene has the same light count,
//! whatever its image size (the tile grid and list capacity are push constants); dropped after
//! them.

use std::mem::size_of;
use std::sync::Arc;

use ash::vk;

use crate::gpu::descriptors::{self};
use crate::gpu::device::Device;
use crate::gpu::handle::{destroy_pipeline, Owned};
use crate::gpu::pipeline_cache::PipelineCache;
use crate::gpu::properties::physical_properties;
use crate::gpu::shader;
use crate::Result;

use super::layout::{CullPush, CullShape};

/// Descriptor-set layout (depth sampler, lights, lists, stats), pipeline layout and the pipeline for
/// one specialisation.
pub(crate) struct CullPipeline {
    pub(crate) pipeline: Owned<vk::Pipeline>,
    pub(crate) pipeline_layout: Owned<vk::PipelineLayout>,
    pub(crate) set_layout: Owned<vk::DescriptorSetLayout>,
}

/// The culling pass's set: the depth image, then the lights, tile lists and statistics.
pub(super) const CULL_BINDINGS: [vk::DescriptorType; 4] = [
    vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
    vk::DescriptorType::UNIFORM_TEXEL_BUFFER,
    vk::DescriptorType::STORAGE_BUFFER,
    vk::DescriptorType::STORAGE_BUFFER,
];

impl CullPipeline {
    /// The pass for `light_count` lights over an image of any size, created through `cache`
    /// (none: a one-off pipeline).
    pub(crate) fn new(
        device: &Arc<Device>,
        cache: Option<&PipelineCache>,
        light_count: usize,
    ) -> Result<CullPipeline> {
        let stage = vk::ShaderStageFlags::COMPUTE;
        let set_layout = descriptors::set_layout(device, &CULL_BINDINGS, stage, "cull set layout")?;
        let pipeline_layout = descriptors::pipeline_layout(
            device,
            &[set_layout.raw()],
            stage,
            size_of::<CullPush>(),
            "cull pipeline layout",
        )?;

        let module = shader::module(device, shader::CULL_LIGHTS_COMP, "cull_lights.comp")?;
        let limits = physical_properties(device).limits;
        let shape = CullShape::new(light_count, limits.max_compute_shared_memory_size);
        let (held, words) = (shape.held, shape.words);
        let constants = [held, words];
        let entries = [0u32, 1].map(|id| vk::SpecializationMapEntry {
            constant_id: id,
            offset: id * 4,
            size: 4,
        });
        let specialization = vk::SpecializationInfo::default()
            .map_entries(&entries)
            .data(bytemuck::cast_slice(&constants));
        let stage_info = vk::PipelineShaderStageCreateInfo::default()
            .stage(stage)
            .module(module.raw())
            .name(c"main")
            .specialization_info(&specialization);
        let info = vk::ComputePipelineCreateInfo::default()
            .stage(stage_info)
            .layout(pipeline_layout.raw());
        let pipeline = match cache {
            // SAFETY: every referenced object is live and the create info points at locals.
            Some(cache) => unsafe { cache.create_compute(info) }?,
            None => {
                // SAFETY: as above.
                let pipelines = unsafe {
                    device
                        .raw
                        .create_compute_pipelines(vk::PipelineCache::null(), &[info], None)
                }
                .map_err(|(_, result)| crate::Error::Vulkan {
                    call: "vkCreateComputePipelines",
                    result,
                })?;
                pipelines[0]
            }
        };
        let pipeline = Owned::new(
            device,
            pipeline,
            &format!("cull pipeline ({held} held, {words} words)"),
            destroy_pipeline,
        );
        Ok(CullPipeline {
            pipeline,
            pipeline_layout,
            set_layout,
        })
    }
}
