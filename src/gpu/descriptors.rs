//! Descriptor set layouts, pipeline layouts and single descriptor sets from a list of binding
//! types: binding `i` of a set is the `i`-th type, one descriptor each, seen by the same stages.
//!
//! A [`DescriptorSet`] owns the pool it came from, sized for exactly that set, so the set lives
//! and dies with its owner (a scene's resources); it is written once, before any command buffer
//! uses it.

use std::sync::Arc;

use ash::vk;

use super::device::Device;
use super::handle::{
    destroy_descriptor_pool, destroy_descriptor_set_layout, destroy_pipeline_layout, Owned,
};
use crate::error::vk_err;
use crate::Result;

/// A set layout whose binding `i` is one descriptor of `types[i]`, seen by `stages`.
pub(crate) fn set_layout(
    device: &Arc<Device>,
    types: &[vk::DescriptorType],
    stages: vk::ShaderStageFlags,
    name: &str,
) -> Result<Owned<vk::DescriptorSetLayout>> {
    let bindings: Vec<_> = (0u32..)
        .zip(types)
        .map(|(binding, &ty)| {
            vk::DescriptorSetLayoutBinding::default()
                .binding(binding)
                .descriptor_type(ty)
                .descriptor_count(1)
                .stage_flags(stages)
        })
        .collect();
    let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
    // SAFETY: the create info points at a local that outlives the call.
    let raw = unsafe { device.raw.create_descriptor_set_layout(&info, None) }
        .map_err(vk_err("vkCreateDescriptorSetLayout"))?;
    Ok(Owned::new(device, raw, name, destroy_descriptor_set_layout))
}

/// A pipeline layout over `set_layouts` with one push-constant range of `push_bytes` bytes from
/// offset 0, seen by `stages`.
pub(crate) fn pipeline_layout(
    device: &Arc<Device>,
    set_layouts: &[vk::DescriptorSetLayout],
    stages: vk::ShaderStageFlags,
    push_bytes: usize,
    name: &str,
) -> Result<Owned<vk::PipelineLayout>> {
    let push = [vk::PushConstantRange {
        stage_flags: stages,
        offset: 0,
        size: push_bytes as u32,
    }];
    let info = vk::PipelineLayoutCreateInfo::default()
        .set_layouts(set_layouts)
        .push_constant_ranges(&push);
    // SAFETY: the set layouts are live; the create info points at locals that outlive the call.
    let raw = unsafe { device.raw.create_pipeline_layout(&info, None) }
        .map_err(vk_err("vkCreatePipelineLayout"))?;
    Ok(Owned::new(device, raw, name, destroy_pipeline_layout))
}

/// What binding `i` of a set is written with (in [`DescriptorSet::write`]).
pub(crate) enum Descriptor {
    /// A whole buffer of the given type (uniform or storage).
    Buffer(vk::DescriptorType, vk::Buffer),
    /// A combined image sampler.
    Image(vk::DescriptorImageInfo),
    /// A uniform texel buffer view.
    TexelBuffer(vk::BufferView),
}

/// One descriptor set, with the pool made for it alone.
pub(crate) struct DescriptorSet {
    _pool: Owned<vk::DescriptorPool>,
    raw: vk::DescriptorSet,
}

impl DescriptorSet {
    /// Allocates a set of `layout`, whose bindings are `types` (as given to [`set_layout`]).
    pub(crate) fn new(
        device: &Arc<Device>,
        layout: vk::DescriptorSetLayout,
        types: &[vk::DescriptorType],
        name: &str,
    ) -> Result<DescriptorSet> {
        let mut sizes: Vec<vk::DescriptorPoolSize> = Vec::new();
        for &ty in types {
            match sizes.iter_mut().find(|size| size.ty == ty) {
                Some(size) => size.descriptor_count += 1,
                None => sizes.push(vk::DescriptorPoolSize {
                    ty,
                    descriptor_count: 1,
                }),
            }
        }
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(1)
            .pool_sizes(&sizes);
        // SAFETY: the create info points at a local that outlives the call.
        let raw = unsafe { device.raw.create_descriptor_pool(&info, None) }
            .map_err(vk_err("vkCreateDescriptorPool"))?;
        let pool = Owned::new(
            device,
            raw,
            &format!("{name} pool"),
            destroy_descriptor_pool,
        );
        let set_layouts = [layout];
        let info = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(pool.raw())
            .set_layouts(&set_layouts);
        // SAFETY: the pool was sized for exactly this one set.
        let raw = unsafe { device.raw.allocate_descriptor_sets(&info) }
            .map_err(vk_err("vkAllocateDescriptorSets"))?[0];
        device.set_name(raw, name);
        Ok(DescriptorSet { _pool: pool, raw })
    }

    pub(crate) fn raw(&self) -> vk::DescriptorSet {
        self.raw
    }

    /// Writes binding `i` with `descriptors[i]`.
    ///
    /// # Safety
    /// No command buffer that uses the set may be recording or pending; every handle in
    /// `descriptors` is live and of the binding's type.
    pub(crate) unsafe fn write(&self, device: &Device, descriptors: &[Descriptor]) {
        let buffers: Vec<[vk::DescriptorBufferInfo; 1]> = descriptors
            .iter()
            .map(|descriptor| match *descriptor {
                Descriptor::Buffer(_, buffer) => [vk::DescriptorBufferInfo {
                    buffer,
                    offset: 0,
                    range: vk::WHOLE_SIZE,
                }],
                _ => [vk::DescriptorBufferInfo::default()],
            })
            .collect();
        let images: Vec<[vk::DescriptorImageInfo; 1]> = descriptors
            .iter()
            .map(|descriptor| match *descriptor {
                Descriptor::Image(info) => [info],
                _ => [vk::DescriptorImageInfo::default()],
            })
            .collect();
        let views: Vec<[vk::BufferView; 1]> = descriptors
            .iter()
            .map(|descriptor| match *descriptor {
                Descriptor::TexelBuffer(view) => [view],
                _ => [vk::BufferView::null()],
            })
            .collect();
        let writes: Vec<_> = descriptors
            .iter()
            .enumerate()
            .map(|(i, descriptor)| {
                let write = vk::WriteDescriptorSet::default()
                    .dst_set(self.raw)
                    .dst_binding(i as u32);
                match *descriptor {
                    Descriptor::Buffer(ty, _) => write.descriptor_type(ty).buffer_info(&buffers[i]),
                    Descriptor::Image(_) => write
                        .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                        .image_info(&images[i]),
                    Descriptor::TexelBuffer(_) => write
                        .descriptor_type(vk::DescriptorType::UNIFORM_TEXEL_BUFFER)
                        .texel_buffer_view(&views[i]),
                }
            })
            .collect();
        // SAFETY: the set is idle (the caller's contract); the infos outlive the call.
        unsafe { device.raw.update_descriptor_sets(&writes, &[]) };
    }
}
