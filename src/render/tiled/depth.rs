//! What a tiled frame records before its lit pass ([`TiledDepth`]): the depth pre-pass's image
//! and framebuffer and, culled ([`DepthStage::Culled`]), the culling pass's resources, the view of
//! the depth aspect it samples, and the lit pass's set 1 over its tile lists and the light buffer.
//! Dropped once the last frame that used them is complete.

use std::sync::Arc;

use ash::vk;

use crate::error::vk_err;
use crate::gpu::command;
use crate::gpu::descriptors::{Descriptor, DescriptorSet};
use crate::gpu::device::Device;
use crate::gpu::handle::{destroy_buffer_view, Owned};
use crate::gpu::image::Image;
use crate::gpu::properties::physical_properties;
use crate::gpu::render_pass::{clear_values, create_framebuffer, PassInstance};
use crate::render::cull_pass::{CullPipeline, CullResources, TileBins};
use crate::render::draws::{Draw, LitDraws, ViewArea};
use crate::render::gpu_scene::{GpuScene, LightBuffer, LightBufferId};
use crate::scene::Scene;
use crate::shading::constants::LIGHT_TEXELS;
use crate::Result;

use super::pipelines::{CullStage, TiledPipelines, TILE_SET_BINDINGS};

/// One frame's culling data and the lit pass's set 1 over its output.
pub(super) struct Culling {
    // Field order is drop order.
    pub(super) tiles: TileSet,
    pub(super) cull: CullResources,
}

/// What a frame runs between its pre-pass and its lit pass: its pipelines' [`CullStage`].
pub(super) enum DepthStage {
    /// Nothing (the pipelines are [`CullStage::PrePassOnly`]).
    PrePassOnly,
    /// The culling pass (the pipelines are [`CullStage::Culled`]).
    Culled {
        // Field order is drop order: the culling pass's set before the view it samples. Boxed:
        // the frame's stage is one of two sizes far apart.
        culling: Box<Culling>,
        /// The depth aspect alone, which the culling pass samples, where the depth image has a
        /// stencil aspect too (`None`: it samples the image's own view).
        _depth_sampled: Option<Owned<vk::ImageView>>,
    },
}

/// What a tiled frame records before its lit pass: the depth pre-pass into its own depth image
/// and, culled, the culling pass and the lit pass's set 1 over its lists. Headless frames
/// ([`super::TiledFrame`]) and the caller's frames (`Renderer::record`) share it.
pub(crate) struct TiledDepth {
    // Field order is drop order; the shared pipelines (and render passes) go last.
    stage: DepthStage,
    depth_framebuffer: Owned<vk::Framebuffer>,
    pub(super) depth: Image,
    pub(super) extent: vk::Extent2D,
    /// The light buffer the tile set views.
    lights: LightBufferId,
    pub(super) pipelines: Arc<TiledPipelines>,
}

impl TiledDepth {
    /// `scene`'s depth and culling objects over `pipelines` (built for `scene`'s
    /// [`super::TiledKey`]), culled where the pipelines are, with the culling budget `epsilon`
    /// ([`super::TiledMode::epsilon`]); `lights` is the scene's light buffer
    /// (`GpuScene::light_buffer`), which outlives them. With `tile_readback`, a culled frame also
    /// gets host-readable copies of its tile lists ([`TiledDepth::bins`]); without, it has none
    /// and copies nothing to the host.
    pub(crate) fn new(
        device: &Arc<Device>,
        pipelines: Arc<TiledPipelines>,
        scene: &Scene,
        epsilon: f64,
        lights: LightBuffer,
        tile_readback: bool,
    ) -> Result<TiledDepth> {
        let extent = pipelines.extent;
        let depth_format = pipelines.depth_format;
        let depth = Image::attachment(
            device,
            "tiled depth",
            extent,
            depth_format.format,
            vk::SampleCountFlags::TYPE_1,
            (
                vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
                depth_format.aspect(),
            ),
        )?;
        let stage = match &pipelines.cull {
            CullStage::Culled {
                pipeline,
                tile_set_layout,
            } => {
                // The culling pass samples the depth aspect alone.
                let depth_sampled = depth_format.depth_view(device, &depth)?;
                let sampled_view = depth_sampled.as_ref().map_or(depth.view(), Owned::raw);
                let culling = Culling::new(
                    device,
                    (pipeline, tile_set_layout.raw()),
                    scene,
                    epsilon,
                    sampled_view,
                    lights.raw,
                    tile_readback,
                )?;
                DepthStage::Culled {
                    culling: Box::new(culling),
                    _depth_sampled: depth_sampled,
                }
            }
            CullStage::PrePassOnly => DepthStage::PrePassOnly,
        };
        let depth_framebuffer = create_framebuffer(
            device,
            pipelines.depth_pass.raw(),
            &[depth.view()],
            extent,
            "depth pre-pass",
        )?;
        Ok(TiledDepth {
            stage,
            depth_framebuffer,
            depth,
            extent,
            lights: lights.id,
            pipelines,
        })
    }

    /// The light buffer the lit pass's set 1 views.
    pub(crate) fn lights(&self) -> LightBufferId {
        self.lights
    }

    /// Whether these objects were made over `pipelines`.
    pub(crate) fn uses(&self, pipelines: &Arc<TiledPipelines>) -> bool {
        Arc::ptr_eq(&self.pipelines, pipelines)
    }

    /// Rewrites the culling pass's lights and constants from `scene` (same extent and light
    /// count), for a frame whose camera or lights moved. Only while no pending submission reads
    /// them.
    pub(crate) fn update(&mut self, scene: &Scene, epsilon: f64) -> Result<()> {
        match &mut self.stage {
            DepthStage::Culled { culling, .. } => culling.cull.update(scene, epsilon),
            DepthStage::PrePassOnly => Ok(()),
        }
    }

    /// Records the depth pre-pass and, culled, the culling pass and the barrier that makes its
    /// lists visible to the fragment stage (module doc, steps 1 and 2).
    pub(crate) fn record(
        &self,
        device: &Device,
        cmd: vk::CommandBuffer,
        gpu_scene: &GpuScene,
        draws: &[Draw],
        clear_depth: f32,
    ) {
        let clears = clear_values(&[], clear_depth, 0);
        let instance = PassInstance {
            render_pass: self.pipelines.depth_pass.raw(),
            framebuffer: self.depth_framebuffer.raw(),
            extent: self.extent,
            clears: &clears,
        };
        let depth_draws = LitDraws {
            pipeline: self.pipelines.depth_pipeline.raw(),
            pipeline_layout: self.pipelines.pipeline_layout.raw(),
            set: gpu_scene.set(),
            tile_set: None,
            meshes: &gpu_scene.meshes,
            draws,
            area: ViewArea::full(self.extent),
            // Culled and pre-pass frames draw untextured scenes only.
            material_sets: &[],
            instances: None,
        };
        // SAFETY: cmd is recording outside a render pass; every handle is owned by `self` or the
        // scene, which outlive the submission.
        unsafe { depth_draws.record_in(device, cmd, &instance) };

        if let Some((culling, cull)) = self.culled() {
            culling.cull.record(device, cull, cmd);
            // SAFETY: as above; cmd is outside a render pass for the barrier.
            unsafe {
                // The tile lists: compute writes → fragment reads.
                let fragment = (
                    vk::PipelineStageFlags::FRAGMENT_SHADER,
                    vk::AccessFlags::SHADER_READ,
                );
                command::memory_barrier(device, cmd, command::COMPUTE_WRITES, fragment);
            }
        }
    }

    /// Records the copies of the tile lists and statistics for [`TiledDepth::bins`] (headless
    /// frames; the caller records a transfer → host barrier after them).
    pub(crate) fn record_bins_readback(&self, device: &Device, cmd: vk::CommandBuffer) {
        if let Some((culling, _)) = self.culled() {
            culling.cull.record_readback(device, cmd);
        }
    }

    /// The lit pass's set 1 (tile lists and lights) where culled, for [`LitDraws::tile_set`]
    /// with this frame's pipeline layout (whose set 1 is the tile set's layout).
    pub(crate) fn tile_set(&self) -> Option<vk::DescriptorSet> {
        self.culled().map(|(culling, _)| culling.tiles.set.raw())
    }

    /// The tile lists and statistics of the last completed frame (its fence waited, and a
    /// host-read barrier recorded after it, as the readback path does); `None` without culling.
    pub(crate) fn bins(&self) -> Option<Result<TileBins>> {
        self.culled()
            .map(|(culling, cull)| culling.cull.read(cull.shape))
    }

    /// Bytes of host-readable tile-list and statistics copies (0 unless asked for at creation).
    pub(crate) fn bins_readback_bytes(&self) -> u64 {
        self.culled()
            .map_or(0, |(culling, _)| culling.cull.readback_bytes())
    }

    /// The frame's culling objects and the culling pass they were made for, if culled.
    /// [`TiledDepth::new`] makes the frame's stage from its pipelines' ([`DepthStage::Culled`]
    /// from [`CullStage::Culled`]), so the two always agree.
    fn culled(&self) -> Option<(&Culling, &CullPipeline)> {
        match (&self.stage, &self.pipelines.cull) {
            (DepthStage::Culled { culling, .. }, CullStage::Culled { pipeline, .. }) => {
                Some((culling, pipeline))
            }
            _ => None,
        }
    }
}

impl Culling {
    /// The objects for `scene` over a culled frame's pipeline and set 1 layout.
    pub(super) fn new(
        device: &Arc<Device>,
        (cull_pipeline, set_layout): (&CullPipeline, vk::DescriptorSetLayout),
        scene: &Scene,
        epsilon: f64,
        depth: vk::ImageView,
        lights: vk::Buffer,
        host_readable: bool,
    ) -> Result<Culling> {
        let cull = CullResources::new(device, cull_pipeline, scene, depth, epsilon, host_readable)?;
        // The lit pass reads the scene's light buffer through a texel-buffer view
        // (lit_tiled.frag): four texels per light, and one unused light when there is none.
        let texels = u64::from(LIGHT_TEXELS) * scene.lights.len().max(1) as u64;
        let max_texels = physical_properties(device).limits.max_texel_buffer_elements;
        if texels > u64::from(max_texels) {
            return Err(crate::Error::DeviceLimit {
                path: scene.source.clone(),
                key: "lights".to_string(),
                message: format!(
                    "{} lights need {texels} texels for the culled pass, past the device limit \
                     {max_texels} (maxTexelBufferElements) on {}; set culling.enabled = false",
                    scene.lights.len(),
                    device.info.name
                ),
            });
        }
        let tiles = tile_set(device, set_layout, cull.lists.raw(), lights)?;
        Ok(Culling { tiles, cull })
    }
}

/// Set 1 of the tiled lit pass and what it owns; field order is drop order (the pool and its set
/// before the views they point at).
pub(super) struct TileSet {
    pub(super) set: DescriptorSet,
    pub(super) _views: [Owned<vk::BufferView>; 2],
}

/// Set 1 of the tiled lit pass: the tile lists (`R32_UINT`) and the lights (`R32G32B32A32_SFLOAT`,
/// four texels per std140 `Light`), through texel buffer views: on lavapipe a texel fetch gathers
/// the 8 lanes at once, a storage-buffer load indexed per lane loads one lane at a time.
pub(super) fn tile_set(
    device: &Arc<Device>,
    set_layout: vk::DescriptorSetLayout,
    lists: vk::Buffer,
    lights: vk::Buffer,
) -> Result<TileSet> {
    let set = DescriptorSet::new(
        device,
        set_layout,
        &TILE_SET_BINDINGS,
        "tile descriptor set",
    )?;
    let view = |buffer, format, name| {
        let info = vk::BufferViewCreateInfo::default()
            .buffer(buffer)
            .format(format)
            .offset(0)
            .range(vk::WHOLE_SIZE);
        // SAFETY: both buffers have UNIFORM_TEXEL_BUFFER usage and at most
        // maxTexelBufferElements texels (`CullShape::new`, `TiledFrame::new`).
        let raw = unsafe { device.raw.create_buffer_view(&info, None) }
            .map_err(vk_err("vkCreateBufferView"))?;
        Ok::<_, crate::Error>(Owned::new(device, raw, name, destroy_buffer_view))
    };
    let views = [
        view(lists, vk::Format::R32_UINT, "tile list view")?,
        view(lights, vk::Format::R32G32B32A32_SFLOAT, "light texel view")?,
    ];
    // SAFETY: the set is new, so no command buffer uses it; both views are live texel views.
    unsafe {
        set.write(
            device,
            &views.each_ref().map(|v| Descriptor::TexelBuffer(v.raw())),
        );
    }
    Ok(TileSet { set, _views: views })
}
