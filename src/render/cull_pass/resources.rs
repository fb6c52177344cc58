//! One scene's culling resources: the light buffer, the device-local tile lists and statistics,
//! the depth sampler and the descriptor set, plus the host-readable copies where asked; and what the
//! host reads back (`TileBins`). Kept until the fence of the last submission that used them.

use std::mem::size_of;
use std::sync::Arc;

use crate::gpu::memory::MemoryUse;
use ash::vk;

use crate::error::vk_err;
use crate::gpu::buffer::{Buffer, BufferDesc};
use crate::gpu::command;
use crate::gpu::descriptors::{Descriptor, DescriptorSet};
use crate::gpu::device::Device;
use crate::gpu::handle::{destroy_buffer_view, destroy_sampler, Owned};
use crate::gpu::properties::physical_properties;
use crate::scene::Scene;
use crate::shading::culling::{tile_counts, CullLights, BLOCK_TILES};
use crate::Result;

use super::layout::{
    list_capacity, pack_cull_lights, pack_cull_push, CullPush, TileGridStd140, TileStats,
    EMPTY_TILE,
};
use super::pipeline::{CullPipeline, CULL_BINDINGS};

/// One scene's culling data: the light buffer, the tile lists and statistics, the depth sampler and
/// the descriptor set. The lists and statistics are device-local, since every fragment reads them
/// (host-visible memory is system memory on a discrete GPU); where asked, host-readable copies
/// (`record_readback`) let tests and the bench look at them.
pub(crate) struct CullResources {
    // The set (with its pool) goes before what it points at.
    set: DescriptorSet,
    _sampler: Owned<vk::Sampler>,
    _light_texels: Owned<vk::BufferView>,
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
                size_of_val(data.as_slice()).max(64) as u64,
                vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER,
            ),
        )?;
        light_buffer.write(&data)?;
        // The pass reads the lights as RGBA32F texels, four per light (cull_lights.comp says why);
        // the caller has checked the count against maxTexelBufferElements.
        let view_info = vk::BufferViewCreateInfo::default()
            .buffer(light_buffer.raw())
            .format(vk::Format::R32G32B32A32_SFLOAT)
            .offset(0)
            .range(vk::WHOLE_SIZE);
        // SAFETY: the buffer is live, has UNIFORM_TEXEL_BUFFER usage and a whole number of texels.
        let raw = unsafe { device.raw.create_buffer_view(&view_info, None) }
            .map_err(vk_err("vkCreateBufferView"))?;
        let light_texels = Owned::new(device, raw, "cull light texels", destroy_buffer_view);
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
                    location: MemoryUse::DeviceLocal,
                },
            )
        };
        // The fragment stage reads the lists through a texel buffer, the pass writes them as a
        // storage buffer: both limits apply.
        let limits = physical_properties(device).limits;
        let max_list_words = u64::from(limits.max_texel_buffer_elements)
            .min(u64::from(limits.max_storage_buffer_range) / 4);
        let list_capacity = list_capacity(lights.lights.len(), tile_count, max_list_words);
        let list_bytes = tile_count * (1 + u64::from(list_capacity)) * 4;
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
                    Descriptor::TexelBuffer(light_texels.raw()),
                    Descriptor::Buffer(storage, lists.raw()),
                    Descriptor::Buffer(storage, stats.raw()),
                ],
            );
        }

        Ok(CullResources {
            set,
            _sampler: sampler,
            _light_texels: light_texels,
            lights: light_buffer,
            lists,
            stats,
            readback,
            push: pack_cull_push(scene, lights.lights.len(), epsilon, list_capacity),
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
        self.push = pack_cull_push(scene, self.light_count, epsilon, self.push.list_capacity);
        Ok(())
    }

    /// The lit pass's `TileGridBlock` for these lists, drawn into a viewport at `origin`.
    pub(crate) fn tile_grid(&self, origin: vk::Offset2D) -> TileGridStd140 {
        TileGridStd140 {
            origin: [origin.x, origin.y],
            tiles_x: self.tiles.0,
            list_capacity: self.push.list_capacity,
        }
    }

    /// Records the dispatch. The depth image must be in `DEPTH_STENCIL_READ_ONLY_OPTIMAL` with its
    /// writes made visible to the compute stage; the caller orders the buffer writes before their
    /// readers.
    pub(crate) fn record(&self, device: &Device, pipeline: &CullPipeline, cmd: vk::CommandBuffer) {
        let bindings = command::ComputeBindings {
            pipeline: pipeline.pipeline.raw(),
            layout: pipeline.pipeline_layout.raw(),
            set: self.set.raw(),
            push: bytemuck::bytes_of(&self.push),
        };
        let groups = [
            self.tiles.0.div_ceil(BLOCK_TILES),
            self.tiles.1.div_ceil(BLOCK_TILES),
            1,
        ];
        // SAFETY: cmd is recording outside a render pass; every handle outlives the submission.
        unsafe { command::dispatch(device, cmd, &bindings, groups) };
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

    /// Bytes of the host-readable copies (0 without them).
    pub(crate) fn readback_bytes(&self) -> u64 {
        self.readback
            .as_ref()
            .map_or(0, |copies| copies.iter().map(Buffer::size).sum())
    }

    /// The tile lists and statistics of the last completed dispatch (after its fence, recorded
    /// with [`CullResources::record_readback`] and a transfer → host barrier).
    pub(crate) fn read(&self) -> Result<TileBins> {
        let [lists, stats] = self
            .readback
            .as_ref()
            .ok_or_else(|| crate::Error::InvalidUse {
                what: "PreparedScene::tile_bins".to_string(),
                message: "the tile lists are not read back unless asked for: call \
                      Renderer::set_tile_readback(true) before preparing the scene"
                    .to_string(),
            })?;
        let lists: Vec<u32> = bytemuck::pod_collect_to_vec(lists.mapped()?);
        let stats: Vec<TileStats> = bytemuck::pod_collect_to_vec(stats.mapped()?);
        Ok(TileBins {
            tiles_x: self.tiles.0,
            tiles_y: self.tiles.1,
            list_capacity: self.push.list_capacity as usize,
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
