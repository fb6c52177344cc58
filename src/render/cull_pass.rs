//! The light-culling compute pass (`shaders/cull_lights.comp`, proof in `docs/culling.md`): from the
//! depth pre-pass's image, one workgroup per block of 8x8 tiles (16x16 pixels each) bounds every
//! point/spot light over the block, then each invocation bounds the block's survivors over its own
//! tile and writes the list of lights the tile's fragments must evaluate, and the tile's statistics.
//!
//! **Synchronisation.** The pass reads the depth image in `DEPTH_STENCIL_READ_ONLY_OPTIMAL` through a
//! combined image sampler (the recorder puts a depth-write → compute-read barrier before it) and
//! writes two device-local storage buffers that the lit pass's fragment stage reads (and, for the
//! host, copies after a compute → transfer barrier, then a transfer → host barrier and the fence).
//! The light buffer is written by the host before the
//! submission. **Lifetime.** `CullResources` owns its buffers, sampler and descriptor pool and is
//! kept, like every per-scene resource, until the fence of the last submission that used it.

use std::mem::{offset_of, size_of};
use std::sync::Arc;

use ash::vk;
use bytemuck::{Pod, Zeroable};
use glam::DMat4;
use gpu_allocator::MemoryLocation;

use crate::error::vk_err;
use crate::gpu::buffer::{Buffer, BufferDesc};
use crate::gpu::command::{self, CommandPool, Fence};
use crate::gpu::descriptors::{self, Descriptor, DescriptorSet};
use crate::gpu::device::{Device, DEPTH_FORMAT};
use crate::gpu::handle::{destroy_pipeline, destroy_sampler, Owned};
use crate::gpu::image::{subresource_range, Image, ImageDesc};
use crate::gpu::pipeline_cache::PipelineCache;
use crate::gpu::properties::physical_properties;
use crate::gpu::{shader, Context};
use crate::scene::{DepthMode, LightKind, Scene};
use crate::shading::constants::{CULL_BINS, CULL_SHARED_SCALARS};
use crate::shading::culling::{tile_counts, CullLights, BLOCK_TILES};
use crate::Result;

/// Most light bounds a block holds for its threshold search, and most survivors it lists (8 KiB
/// of shared memory; less where the device's `maxComputeSharedMemorySize` needs it). Lights past
/// it are never dropped by the block stage; a block with more survivors keeps every light.
pub const MAX_HELD_LIGHTS: u32 = 2048;

/// Most words of all tile lists together (64 MiB; less where `maxTexelBufferElements` or
/// `maxStorageBufferRange` needs it). It sets each tile's list capacity; a tile that keeps more
/// keeps every light.
const MAX_LIST_WORDS: u64 = 16 << 20;

/// `CullLight` (std430 element of `CullLightBlock`, `shaders/include/cull.glsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct CullLightStd430 {
    /// Eye-space position.
    pub position: [f32; 3],
    /// `max_ch c_ch K_ch`, rounded up to f32.
    pub intensity: f32,
    /// Eye-space unit vector, the way the light travels.
    pub direction: [f32; 3],
    /// Cone cosine, or -2 for a point light.
    pub cos_cutoff: f32,
    /// k_c, k_l, k_q.
    pub attenuation: [f32; 3],
    /// Spot cosine exponent.
    pub exponent: f32,
    /// The light's `range`, rounded up to f32 (beyond it the light adds exactly 0); 0: unbounded.
    pub range: f32,
    /// std430 padding.
    pub _pad0: [f32; 3],
}

/// `TileStats` (std430 element of `TileStatsBlock`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct TileStats {
    /// Lights in the tile's list (every cullable light when the list overflowed).
    pub kept: u32,
    /// Lights that cannot reach the tile (cone misses): exactly 0 there.
    pub zero: u32,
    /// f32 sum of the dropped lights' inflated bounds (at most epsilon).
    pub dropped_bound: f32,
    /// The tile stage's threshold: bounds at most this were dropped; -1 when none was,
    /// [`EMPTY_TILE`] for a tile without surface.
    pub tau: f32,
}

/// `TileStats::tau` of a tile that has no surface (and keeps nothing).
pub const EMPTY_TILE: f32 = -2.0;

/// `CullPush` push constants (std430).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct CullPush {
    /// Inverse projection, column-major, composed in f64.
    pub inverse_projection: [[f32; 4]; 4],
    /// Image width and height.
    pub extent: [u32; 2],
    /// Tiles across.
    pub tiles_x: u32,
    /// Entries of `CullLightBlock`.
    pub light_count: u32,
    /// The per-pixel budget.
    pub epsilon: f32,
    /// The depth clear value: background.
    pub clear_depth: f32,
    /// Tiles down.
    pub tiles_y: u32,
    /// std430 padding.
    pub _pad: u32,
}

const _: () = {
    assert!(size_of::<CullLightStd430>() == 64);
    assert!(offset_of!(CullLightStd430, range) == 48);
    assert!(offset_of!(CullLightStd430, intensity) == 12);
    assert!(offset_of!(CullLightStd430, direction) == 16);
    assert!(offset_of!(CullLightStd430, cos_cutoff) == 28);
    assert!(offset_of!(CullLightStd430, attenuation) == 32);
    assert!(offset_of!(CullLightStd430, exponent) == 44);
    assert!(size_of::<TileStats>() == 16);
    assert!(size_of::<CullPush>() == 96);
    assert!(offset_of!(CullPush, extent) == 64);
    assert!(offset_of!(CullPush, epsilon) == 80);
    assert!(offset_of!(CullPush, clear_depth) == 84);
    assert!(offset_of!(CullPush, tiles_y) == 88);
};

/// The smallest f32 at least `x` (x >= 0 finite), so an f32 bound never falls below the f64 one.
fn f32_up(x: f64) -> f32 {
    let r = x as f32;
    if f64::from(r) < x {
        f32::from_bits(r.to_bits() + 1)
    } else {
        r
    }
}

/// The culling pass's light buffer: the scene's point and spot lights in eye space, in order.
pub fn pack_cull_lights(lights: &CullLights) -> Vec<CullLightStd430> {
    lights
        .lights
        .iter()
        .zip(&lights.intensity)
        .map(|(light, &intensity)| CullLightStd430 {
            position: light.position.as_vec3().to_array(),
            intensity: f32_up(intensity),
            direction: light.direction.as_vec3().to_array(),
            cos_cutoff: match (light.kind, light.cos_cutoff) {
                (LightKind::Spot, Some(cos)) => cos as f32,
                _ => -2.0,
            },
            attenuation: light.attenuation.as_vec3().to_array(),
            exponent: light.exponent as f32,
            range: light.range.map_or(0.0, f32_up),
            _pad0: [0.0; 3],
        })
        .collect()
}

/// The depth value that means "no surface": the depth attachment's clear value.
pub fn clear_depth(depth: DepthMode) -> f32 {
    super::lit_pass::depth_convention(depth).0
}

/// The push constants for `scene` with budget `epsilon`.
pub fn pack_cull_push(scene: &Scene, light_count: usize, epsilon: f64) -> CullPush {
    let (width, height) = (scene.image.width, scene.image.height);
    let inverse: DMat4 = scene.camera.projection(scene.aspect()).inverse();
    let (tiles_x, tiles_y) = tile_counts(width, height);
    CullPush {
        inverse_projection: inverse.as_mat4().to_cols_array_2d(),
        extent: [width, height],
        tiles_x,
        light_count: light_count as u32,
        epsilon: epsilon as f32,
        clear_depth: clear_depth(scene.camera.depth),
        tiles_y,
        _pad: 0,
    }
}

/// The pass's specialisation constants (ids 0, 1, 2 of `cull_lights.comp`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct CullShape {
    /// Lights a block holds bins for, and most survivors it lists.
    pub(crate) held: u32,
    /// Words of a block's survivor mask: one bit per light.
    pub(crate) words: u32,
    /// Entries of each tile's list after its count word.
    pub(crate) list_capacity: u32,
}

impl CullShape {
    /// The shape for `light_count` lights over `tiles` tiles within the device's shared-memory and
    /// buffer limits.
    pub(crate) fn new(
        light_count: usize,
        tiles: u64,
        max_shared_bytes: u32,
        max_list_words: u64,
    ) -> CullShape {
        let count = light_count.max(1) as u32;
        let words = count.div_ceil(32);
        // s_work, s_mask, the bins and the scalars of cull_lights.comp, 4 bytes each (the counts
        // are shared.glsl's, from shading::constants).
        let room = (max_shared_bytes / 4).saturating_sub(words + CULL_BINS + CULL_SHARED_SCALARS);
        let held = count
            .div_ceil(256)
            .saturating_mul(256)
            .min(MAX_HELD_LIGHTS)
            .min(room / 256 * 256)
            .max(1);
        let per_tile = (max_list_words.min(MAX_LIST_WORDS) / tiles.max(1)).max(2) - 1;
        let list_capacity = u64::from(count).min(per_tile) as u32;
        CullShape {
            held,
            words,
            list_capacity,
        }
    }

    /// Words of one tile's entry in the list buffer: the count, then the list.
    pub(crate) fn tile_words(&self) -> u32 {
        1 + self.list_capacity
    }
}

/// Descriptor-set layout (depth sampler, lights, lists, stats), pipeline layout and the pipeline for
/// one specialisation.
pub(crate) struct CullPipeline {
    pub(crate) pipeline: Owned<vk::Pipeline>,
    pub(crate) pipeline_layout: Owned<vk::PipelineLayout>,
    pub(crate) set_layout: Owned<vk::DescriptorSetLayout>,
    pub(crate) shape: CullShape,
}

/// The culling pass's set: the depth image, then the lights, tile lists and statistics.
const CULL_BINDINGS: [vk::DescriptorType; 4] = [
    vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
    vk::DescriptorType::STORAGE_BUFFER,
    vk::DescriptorType::STORAGE_BUFFER,
    vk::DescriptorType::STORAGE_BUFFER,
];

impl CullPipeline {
    /// The pass for `light_count` lights over an image of `extent`, created through `cache` (none:
    /// a one-off pipeline).
    pub(crate) fn new(
        device: &Arc<Device>,
        cache: Option<&PipelineCache>,
        light_count: usize,
        extent: vk::Extent2D,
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
        let (tiles_x, tiles_y) = tile_counts(extent.width, extent.height);
        // The fragment stage reads the lists through a texel buffer, the pass writes them as a
        // storage buffer: both limits apply.
        let max_list_words = u64::from(limits.max_texel_buffer_elements)
            .min(u64::from(limits.max_storage_buffer_range) / 4);
        let shape = CullShape::new(
            light_count,
            u64::from(tiles_x) * u64::from(tiles_y),
            limits.max_compute_shared_memory_size,
            max_list_words,
        );
        let (held, words) = (shape.held, shape.words);
        let constants = [held, words, shape.list_capacity];
        let entries = [0u32, 1, 2].map(|id| vk::SpecializationMapEntry {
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
            &format!(
                "cull pipeline ({held} held, {words} words, lists of {})",
                shape.list_capacity
            ),
            destroy_pipeline,
        );
        Ok(CullPipeline {
            pipeline,
            pipeline_layout,
            set_layout,
            shape,
        })
    }
}

/// One scene's culling data: the light buffer, the tile lists and statistics, the depth sampler and
/// the descriptor set. The lists and statistics are device-local, since every fragment reads them
/// (host-visible memory is system memory on a discrete GPU); where asked, host-readable copies
/// (`record_readback`) let tests and the bench look at them.
pub(crate) struct CullResources {
    // The set (with its pool) goes before what it points at.
    set: DescriptorSet,
    _sampler: Owned<vk::Sampler>,
    lights: Buffer,
    pub(crate) lists: Buffer,
    pub(crate) stats: Buffer,
    /// Host-readable copies of `lists` and `stats`.
    readback: Option<[Buffer; 2]>,
    pub(crate) push: CullPush,
    pub(crate) tiles: (u32, u32),
    light_count: usize,
}

impl CullResources {
    pub(crate) fn new(
        device: &Arc<Device>,
        pipeline: &CullPipeline,
        scene: &Scene,
        depth_view: vk::ImageView,
        epsilon: f64,
        host_readable: bool,
    ) -> Result<CullResources> {
        let lights = CullLights::new(scene);
        let data = pack_cull_lights(&lights);
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let mut light_buffer = Buffer::new(
            device,
            &BufferDesc::upload(
                "cull lights",
                size_of_val(data.as_slice()).max(16) as u64,
                storage,
            ),
        )?;
        light_buffer.write(&data)?;
        let tiles = tile_counts(scene.image.width, scene.image.height);
        let tile_count = u64::from(tiles.0) * u64::from(tiles.1);
        let device_local = |name, size| {
            Buffer::new(
                device,
                &BufferDesc {
                    name,
                    size,
                    usage: storage
                        | vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER
                        | vk::BufferUsageFlags::TRANSFER_SRC,
                    location: MemoryLocation::GpuOnly,
                },
            )
        };
        let list_bytes = tile_count * u64::from(pipeline.shape.tile_words()) * 4;
        let stats_bytes = tile_count * size_of::<TileStats>() as u64;
        let lists = device_local("tile light lists", list_bytes)?;
        let stats = device_local("tile stats", stats_bytes)?;
        let readback = if host_readable {
            Some([
                Buffer::new(
                    device,
                    &BufferDesc::readback("tile light lists readback", list_bytes),
                )?,
                Buffer::new(
                    device,
                    &BufferDesc::readback("tile stats readback", stats_bytes),
                )?,
            ])
        } else {
            None
        };

        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::NEAREST)
            .min_filter(vk::Filter::NEAREST)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .unnormalized_coordinates(false);
        // SAFETY: valid create info.
        let raw =
            unsafe { device.raw.create_sampler(&info, None) }.map_err(vk_err("vkCreateSampler"))?;
        let sampler = Owned::new(device, raw, "depth sampler", destroy_sampler);

        let set = DescriptorSet::new(
            device,
            pipeline.set_layout.raw(),
            &CULL_BINDINGS,
            "cull descriptor set",
        )?;
        let depth_image = vk::DescriptorImageInfo {
            sampler: sampler.raw(),
            image_view: depth_view,
            image_layout: vk::ImageLayout::DEPTH_STENCIL_READ_ONLY_OPTIMAL,
        };
        let storage = vk::DescriptorType::STORAGE_BUFFER;
        // SAFETY: the set is new, so no command buffer uses it; the view, sampler and buffers
        // are live.
        unsafe {
            set.write(
                device,
                &[
                    Descriptor::Image(depth_image),
                    Descriptor::Buffer(storage, light_buffer.raw()),
                    Descriptor::Buffer(storage, lists.raw()),
                    Descriptor::Buffer(storage, stats.raw()),
                ],
            );
        }

        Ok(CullResources {
            set,
            _sampler: sampler,
            lights: light_buffer,
            lists,
            stats,
            readback,
            push: pack_cull_push(scene, lights.lights.len(), epsilon),
            tiles,
            light_count: lights.lights.len(),
        })
    }

    /// Rewrites the lights and constants from `scene`, whose extent and point/spot light count
    /// are those it was made for (its camera, lights and materials may differ). Only while no
    /// pending submission reads them.
    pub(crate) fn update(&mut self, scene: &Scene, epsilon: f64) -> Result<()> {
        let lights = CullLights::new(scene);
        if lights.lights.len() != self.light_count
            || tile_counts(scene.image.width, scene.image.height) != self.tiles
        {
            return Err(crate::Error::Internal(
                "culling resources updated for another light count or size",
            ));
        }
        self.lights.write(&pack_cull_lights(&lights))?;
        self.push = pack_cull_push(scene, self.light_count, epsilon);
        Ok(())
    }

    /// Records the dispatch. The depth image must be in `DEPTH_STENCIL_READ_ONLY_OPTIMAL` with its
    /// writes made visible to the compute stage; the caller orders the buffer writes before their
    /// readers.
    pub(crate) fn record(&self, device: &Device, pipeline: &CullPipeline, cmd: vk::CommandBuffer) {
        let raw = &device.raw;
        // SAFETY: cmd is recording outside a render pass; every handle outlives the submission.
        unsafe {
            raw.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pipeline.pipeline.raw());
            raw.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::COMPUTE,
                pipeline.pipeline_layout.raw(),
                0,
                &[self.set.raw()],
                &[],
            );
            raw.cmd_push_constants(
                cmd,
                pipeline.pipeline_layout.raw(),
                vk::ShaderStageFlags::COMPUTE,
                0,
                bytemuck::bytes_of(&self.push),
            );
            raw.cmd_dispatch(
                cmd,
                self.tiles.0.div_ceil(BLOCK_TILES),
                self.tiles.1.div_ceil(BLOCK_TILES),
                1,
            );
        }
    }

    /// Records, where there are host-readable copies, a compute → transfer barrier and the copies
    /// of the lists and statistics; the caller then records a transfer → host barrier. The next
    /// frame's dispatch must wait for these reads (the depth pre-pass's incoming dependency waits
    /// for transfers, and the dispatch follows the pre-pass).
    pub(crate) fn record_readback(&self, device: &Device, cmd: vk::CommandBuffer) {
        let Some([lists, stats]) = &self.readback else {
            return;
        };
        let raw = &device.raw;
        // SAFETY: cmd is recording outside a render pass; the copies fit (same sizes); every
        // buffer outlives the submission.
        unsafe {
            let transfer = (
                vk::PipelineStageFlags::TRANSFER,
                vk::AccessFlags::TRANSFER_READ,
            );
            command::memory_barrier(device, cmd, command::COMPUTE_WRITES, transfer);
            for (from, to) in [(&self.lists, lists), (&self.stats, stats)] {
                let region = vk::BufferCopy {
                    src_offset: 0,
                    dst_offset: 0,
                    size: from.size(),
                };
                raw.cmd_copy_buffer(cmd, from.raw(), to.raw(), &[region]);
            }
        }
    }

    /// The tile lists and statistics of the last completed dispatch (after its fence, recorded
    /// with [`CullResources::record_readback`] and a transfer → host barrier).
    pub(crate) fn read(&self, shape: CullShape) -> Result<TileBins> {
        let [lists, stats] = self.readback.as_ref().ok_or(crate::Error::Internal(
            "tile lists read back without host-readable copies",
        ))?;
        let lists: Vec<u32> = bytemuck::pod_collect_to_vec(lists.mapped()?);
        let stats: Vec<TileStats> = bytemuck::pod_collect_to_vec(stats.mapped()?);
        Ok(TileBins {
            tiles_x: self.tiles.0,
            tiles_y: self.tiles.1,
            list_capacity: shape.list_capacity as usize,
            light_count: self.light_count,
            lists,
            stats,
        })
    }
}

/// What the culling pass decided, per tile (row-major).
#[derive(Debug, Clone, PartialEq)]
pub struct TileBins {
    /// Tiles across.
    pub tiles_x: u32,
    /// Tiles down.
    pub tiles_y: u32,
    /// Entries of each tile's list.
    pub list_capacity: usize,
    /// The scene's point and spot lights.
    pub light_count: usize,
    /// Per tile, `1 + list_capacity` words: the count n, then the kept lights in increasing order
    /// (j: the j-th point/spot light). A count above `list_capacity` (`u32::MAX`) means every
    /// light is kept.
    pub lists: Vec<u32>,
    /// Per tile.
    pub stats: Vec<TileStats>,
}

impl TileBins {
    /// The point/spot lights (indices among the scene's non-directional lights) tile `tile` keeps.
    pub fn kept(&self, tile: usize) -> Vec<usize> {
        let start = tile * (1 + self.list_capacity);
        let n = self.lists[start] as usize;
        if n > self.list_capacity {
            return (0..self.light_count).collect();
        }
        self.lists[start + 1..start + 1 + n]
            .iter()
            .map(|&j| j as usize)
            .collect()
    }

    /// Mean kept lights over the tiles that have a surface.
    pub fn mean_kept(&self) -> f64 {
        let lit: Vec<f64> = self
            .stats
            .iter()
            .filter(|s| s.tau != EMPTY_TILE)
            .map(|s| f64::from(s.kept))
            .collect();
        lit.iter().sum::<f64>() / lit.len().max(1) as f64
    }
}

/// Bins `scene`'s point and spot lights over a given depth image (`depth`: row-major, one f32 per
/// pixel, the clear value where there is no surface), as the depth pre-pass would leave it, with
/// budget `epsilon`. Runs the compute pass alone: upload, one dispatch, readback.
pub fn bin_depth_image(
    context: &Context,
    scene: &Scene,
    depth: &[f32],
    epsilon: f64,
) -> Result<TileBins> {
    let device = &context.device;
    let (width, height) = (scene.image.width, scene.image.height);
    if depth.len() != (width * height) as usize {
        return Err(crate::Error::Internal(
            "depth image size does not match the scene",
        ));
    }
    let light_count = CullLights::new(scene).lights.len();
    let extent = vk::Extent2D { width, height };
    // A one-off pipeline for a test: no cache.
    let pipeline = CullPipeline::new(device, None, light_count, extent)?;
    let image = Image::new(
        device,
        &ImageDesc {
            name: "given depth",
            extent,
            format: DEPTH_FORMAT,
            samples: vk::SampleCountFlags::TYPE_1,
            // A depth attachment like the pre-pass's, so DEPTH_STENCIL_READ_ONLY_OPTIMAL applies.
            usage: vk::ImageUsageFlags::SAMPLED
                | vk::ImageUsageFlags::TRANSFER_DST
                | vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
            aspect: vk::ImageAspectFlags::DEPTH,
        },
    )?;
    let mut staging = Buffer::new(
        device,
        &BufferDesc::upload(
            "depth staging",
            size_of_val(depth) as u64,
            vk::BufferUsageFlags::TRANSFER_SRC,
        ),
    )?;
    staging.write(depth)?;
    let resources = CullResources::new(device, &pipeline, scene, image.view(), epsilon, true)?;

    let pool = CommandPool::new(device, "cull command pool")?;
    let cmd = pool.allocate("cull commands")?;
    let fence = Fence::new(device, "cull fence")?;
    command::begin(device, cmd)?;
    let range = subresource_range(vk::ImageAspectFlags::DEPTH);
    let to_transfer = vk::ImageMemoryBarrier::default()
        .src_access_mask(vk::AccessFlags::empty())
        .dst_access_mask(vk::AccessFlags::TRANSFER_WRITE)
        .old_layout(vk::ImageLayout::UNDEFINED)
        .new_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image.raw())
        .subresource_range(range);
    let to_compute = vk::ImageMemoryBarrier::default()
        .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
        .dst_access_mask(vk::AccessFlags::SHADER_READ)
        .old_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
        .new_layout(vk::ImageLayout::DEPTH_STENCIL_READ_ONLY_OPTIMAL)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image.raw())
        .subresource_range(range);
    let region = vk::BufferImageCopy {
        buffer_offset: 0,
        buffer_row_length: 0,
        buffer_image_height: 0,
        image_subresource: vk::ImageSubresourceLayers {
            aspect_mask: vk::ImageAspectFlags::DEPTH,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        },
        image_offset: vk::Offset3D::default(),
        image_extent: vk::Extent3D {
            width,
            height,
            depth: 1,
        },
    };
    let raw = &device.raw;
    // SAFETY: cmd is recording; every object lives until after the fence wait below.
    unsafe {
        raw.cmd_pipeline_barrier(
            cmd,
            vk::PipelineStageFlags::TOP_OF_PIPE,
            vk::PipelineStageFlags::TRANSFER,
            vk::DependencyFlags::empty(),
            &[],
            &[],
            &[to_transfer],
        );
        raw.cmd_copy_buffer_to_image(
            cmd,
            staging.raw(),
            image.raw(),
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            &[region],
        );
        raw.cmd_pipeline_barrier(
            cmd,
            vk::PipelineStageFlags::TRANSFER,
            vk::PipelineStageFlags::COMPUTE_SHADER,
            vk::DependencyFlags::empty(),
            &[],
            &[],
            &[to_compute],
        );
    }
    resources.record(device, &pipeline, cmd);
    resources.record_readback(device, cmd);
    // SAFETY: as above.
    unsafe {
        command::memory_barrier(
            device,
            cmd,
            (
                vk::PipelineStageFlags::TRANSFER,
                vk::AccessFlags::TRANSFER_WRITE,
            ),
            (vk::PipelineStageFlags::HOST, vk::AccessFlags::HOST_READ),
        );
    }
    command::end(device, cmd)?;
    fence.submit(cmd)?;
    fence.wait_and_reset()?;
    resources.read(pipeline.shape)
}
