//! The `coverage` output under MSAA (docs/outputs.md): per pixel, the fraction of its samples whose
//! object is the pixel's object (its sample 0's, which every other output reports; 0 on
//! background). A resolve cannot give it, so a scene that asks for it under MSAA keeps its
//! multisampled IDs attachment (`super::target` stores it and leaves it sampled), and after the lit
//! render pass a compute pass (`shaders/coverage.comp`) fetches each pixel's samples, maps each
//! sample's drawn object to its object ID (two placements of one object are one object), counts
//! those equal to sample 0's and writes count / samples, an exact f32 for 2, 4 and 8 samples,
//! into a host-visible buffer.
//!
//! Only such a scene has any of this: `CoveragePipeline` belongs to its pass (one per pipeline
//! key and size), `CoverageFrame` (the object map, the fractions' buffer and the descriptor set)
//! to its prepared scene. Every other scene's pass, pipelines and commands are those it had
//! before.

use std::mem::size_of;
use std::sync::Arc;

use ash::vk;
use bytemuck::{Pod, Zeroable};

use crate::error::vk_err;
use crate::gpu::buffer::{Buffer, BufferDesc};
use crate::gpu::command;
use crate::gpu::descriptors::{self, Descriptor, DescriptorSet};
use crate::gpu::device::Device;
use crate::gpu::handle::{destroy_pipeline, destroy_sampler, Owned};
use crate::gpu::memory::MemoryUse;
use crate::gpu::pipeline_cache::PipelineCache;
use crate::gpu::properties::physical_properties;
use crate::gpu::shader;
use crate::scene::{Aov, Scene};
use crate::Result;

/// `CoveragePush` (the push-constant block of `shaders/coverage.comp`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct CoveragePush {
    /// The image's width and height.
    pub extent: [u32; 2],
    /// Samples per pixel.
    pub samples: u32,
    /// Entries of the object map (the scene's drawn objects).
    pub object_count: u32,
}

/// The pass's set: the multisampled IDs, the object map, the fractions.
pub(crate) const COVERAGE_BINDINGS: [vk::DescriptorType; 3] = [
    vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
    vk::DescriptorType::STORAGE_BUFFER,
    vk::DescriptorType::STORAGE_BUFFER,
];

/// The workgroup's side (`local_size_x`, `local_size_y` of coverage.comp).
const GROUP: u32 = 8;

/// Whether `scene` needs the coverage pass: `coverage` asked for under MSAA.
pub(crate) fn applies(scene: &Scene) -> bool {
    scene.image.outputs.aovs.contains(Aov::Coverage) && scene.image.samples > 1
}

/// Refuses coverage under MSAA on a device that cannot sample a multisampled integer image at the
/// scene's sample count (`sampledImageIntegerSampleCounts`).
pub(crate) fn check_device(device: &Device, scene: &Scene) -> Result<()> {
    let counts = physical_properties(device)
        .limits
        .sampled_image_integer_sample_counts;
    check_counts(scene, counts, &device.info.name)
}

fn check_counts(scene: &Scene, counts: vk::SampleCountFlags, device: &str) -> Result<()> {
    let samples = vk::SampleCountFlags::from_raw(scene.image.samples);
    if !applies(scene) || counts.contains(samples) {
        return Ok(());
    }
    Err(crate::Error::DeviceLimit {
        path: scene.source.clone(),
        key: "image.outputs".to_string(),
        message: format!(
            "\"coverage\" with image.samples = {} reads the object IDs of every sample, which {} \
             cannot sample at that count (sampledImageIntegerSampleCounts {:?}): use fewer \
             samples, or leave coverage out",
            scene.image.samples, device, counts
        ),
    })
}

/// The coverage pass's set layout, pipeline layout, pipeline and the sampler its set uses
/// (nearest: `texelFetch` ignores it, but a combined image sampler needs one).
pub(crate) struct CoveragePipeline {
    pipeline: Owned<vk::Pipeline>,
    pipeline_layout: Owned<vk::PipelineLayout>,
    set_layout: Owned<vk::DescriptorSetLayout>,
    sampler: Owned<vk::Sampler>,
}

impl CoveragePipeline {
    /// The pass, created through `cache`.
    pub(crate) fn new(device: &Arc<Device>, cache: &PipelineCache) -> Result<CoveragePipeline> {
        let stage = vk::ShaderStageFlags::COMPUTE;
        let set_layout =
            descriptors::set_layout(device, &COVERAGE_BINDINGS, stage, "coverage set layout")?;
        let pipeline_layout = descriptors::pipeline_layout(
            device,
            &[set_layout.raw()],
            stage,
            size_of::<CoveragePush>(),
            "coverage pipeline layout",
        )?;
        let module = shader::module(device, shader::COVERAGE_COMP, "coverage.comp")?;
        let stage_info = vk::PipelineShaderStageCreateInfo::default()
            .stage(stage)
            .module(module.raw())
            .name(c"main");
        let info = vk::ComputePipelineCreateInfo::default()
            .stage(stage_info)
            .layout(pipeline_layout.raw());
        // SAFETY: the module and layout are live; the create info points at locals.
        let raw = unsafe { cache.create_compute(info) }?;
        let pipeline = Owned::new(device, raw, "coverage pipeline", destroy_pipeline);
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::NEAREST)
            .min_filter(vk::Filter::NEAREST)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE);
        // SAFETY: valid create info.
        let raw =
            unsafe { device.raw.create_sampler(&info, None) }.map_err(vk_err("vkCreateSampler"))?;
        let sampler = Owned::new(device, raw, "coverage sampler", destroy_sampler);
        Ok(CoveragePipeline {
            pipeline,
            pipeline_layout,
            set_layout,
            sampler,
        })
    }
}

/// One prepared scene's coverage pass: the object map, the fractions' host-visible buffer and the
/// set that binds them with the pass's multisampled IDs.
pub(crate) struct CoverageFrame {
    // The set (with its pool) goes before what it points at.
    set: DescriptorSet,
    _objects: Buffer,
    fractions: Buffer,
    push: CoveragePush,
}

impl CoverageFrame {
    /// `samples`: the view of the pass's multisampled IDs (`RenderTarget::coverage_samples_view`).
    pub(crate) fn new(
        device: &Arc<Device>,
        pipeline: &CoveragePipeline,
        samples: vk::ImageView,
        scene: &Scene,
    ) -> Result<CoverageFrame> {
        let ids: Vec<u32> = scene.objects.iter().map(|o| o.ids.object).collect();
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let map_bytes = (size_of::<u32>() * ids.len().max(1)) as u64;
        let mut objects = Buffer::new(
            device,
            &BufferDesc::upload("coverage object map", map_bytes, storage),
        )?;
        objects.write(&ids)?;
        let (width, height) = (scene.image.width, scene.image.height);
        let pixels = u64::from(width) * u64::from(height);
        let fractions = Buffer::new(
            device,
            &BufferDesc {
                name: "coverage readback",
                size: pixels * size_of::<f32>() as u64,
                usage: storage,
                location: MemoryUse::Readback,
            },
        )?;
        let set = DescriptorSet::new(
            device,
            pipeline.set_layout.raw(),
            &COVERAGE_BINDINGS,
            "coverage descriptor set",
        )?;
        let image = vk::DescriptorImageInfo {
            sampler: pipeline.sampler.raw(),
            image_view: samples,
            image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        };
        let storage = vk::DescriptorType::STORAGE_BUFFER;
        // SAFETY: the set is new, so no command buffer uses it; the view, sampler and buffers are
        // live (the view is the pass's, which the prepared scene holds).
        unsafe {
            set.write(
                device,
                &[
                    Descriptor::Image(image),
                    Descriptor::Buffer(storage, objects.raw()),
                    Descriptor::Buffer(storage, fractions.raw()),
                ],
            );
        }
        Ok(CoverageFrame {
            set,
            _objects: objects,
            fractions,
            push: CoveragePush {
                extent: [width, height],
                samples: scene.image.samples,
                object_count: ids.len() as u32,
            },
        })
    }

    /// Records the dispatch and a compute → host barrier, after the lit render pass (whose
    /// outgoing dependency makes the IDs' samples visible to it); the next frame's render pass
    /// waits for its reads.
    pub(crate) fn record(
        &self,
        device: &Device,
        pipeline: &CoveragePipeline,
        cmd: vk::CommandBuffer,
    ) {
        let [width, height] = self.push.extent;
        let bindings = command::ComputeBindings {
            pipeline: pipeline.pipeline.raw(),
            layout: pipeline.pipeline_layout.raw(),
            set: self.set.raw(),
            push: bytemuck::bytes_of(&self.push),
        };
        let groups = [width.div_ceil(GROUP), height.div_ceil(GROUP), 1];
        // SAFETY: cmd is recording outside a render pass; every handle outlives the submission
        // (the prepared scene holds its pass and itself until the fence).
        unsafe {
            command::dispatch(device, cmd, &bindings, groups);
            let host = (vk::PipelineStageFlags::HOST, vk::AccessFlags::HOST_READ);
            command::memory_barrier(device, cmd, command::COMPUTE_WRITES, host);
        }
    }

    /// The fractions of the last frame drawn with readback, row-major.
    pub(crate) fn fractions(&self) -> Result<Vec<f32>> {
        Ok(bytemuck::pod_collect_to_vec(self.fractions.mapped()?))
    }

    /// Bytes of host-visible memory it holds for readback.
    pub(crate) fn readback_bytes(&self) -> u64 {
        self.fractions.size()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn scene(image: &str) -> Scene {
        let toml = format!("[image]\n{image}\n[[objects]]\nmesh = \"sphere\"\n");
        Scene::from_str(&toml, Path::new("cov.toml")).expect("valid scene")
    }

    /// A device that cannot sample multisampled integer images at the scene's count refuses
    /// coverage under MSAA, naming the scene, the key and the limit; one sample never needs it.
    #[test]
    fn coverage_needs_the_sample_count_sampled() {
        let four = vk::SampleCountFlags::TYPE_1 | vk::SampleCountFlags::TYPE_4;
        let msaa = scene("samples = 4\noutputs = [\"color\", \"coverage\"]");
        assert!(check_counts(&msaa, four, "gpu").is_ok());
        let error = check_counts(&msaa, vk::SampleCountFlags::TYPE_1, "gpu")
            .expect_err("refused")
            .to_string();
        for part in [
            "cov.toml",
            "image.outputs",
            "sampledImageIntegerSampleCounts",
            "gpu",
        ] {
            assert!(error.contains(part), "{error}");
        }
        let single = scene("outputs = [\"color\", \"coverage\"]");
        assert!(check_counts(&single, vk::SampleCountFlags::empty(), "gpu").is_ok());
        let without = scene("samples = 4\noutputs = [\"color\", \"object_id\"]");
        assert!(check_counts(&without, vk::SampleCountFlags::TYPE_1, "gpu").is_ok());
    }
}
