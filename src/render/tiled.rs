//! The culled frame (`docs/culling.md`), for per-fragment, single-sample scenes with point or spot
//! lights: a depth pre-pass, the culling compute pass over its depth image ([`super::cull_pass`]),
//! then the lit pass with depth compare EQUAL over each tile's kept lights (`lit_tiled.frag`).
//! Without the compute pass ([`TiledMode::PrePass`]) it is the plain depth pre-pass frame: the
//! scene's own fragment stage with EQUAL, every light, each visible fragment shaded once.
//!
//! **Synchronisation**, in recording order:
//! 1. Pre-pass render pass. Its incoming dependency waits for the previous frame's depth tests,
//!    compute reads of the depth image and tile-list reads by the fragment stage (the compute pass
//!    below rewrites the lists). Its outgoing dependency makes the depth writes visible to the
//!    compute stage and the next pass's depth tests, and moves the image to
//!    `DEPTH_STENCIL_READ_ONLY_OPTIMAL`.
//! 2. Compute dispatch, then a barrier: compute shader writes → fragment shader reads (tile lists).
//! 3. Lit render pass. It loads the depth read-only (store op NONE: no write access), clears the
//!    stencil and writes it (the first fragment per pixel wins, as in the single pass; its
//!    incoming dependency also waits for the compute pass's sampling, since the stencil's layout
//!    transition writes), clears and stores the colour, and leaves it in `TRANSFER_SRC_OPTIMAL`
//!    for the copy to the host.
//!
//! Steps 1 and 2 are [`TiledDepth`]. In an engine's frame (`Renderer::record`, `super::embed`)
//! they precede the engine's own render pass, which replaces step 3: there `lit_tiled.frag` tests
//! against the engine's depth attachment as usual ([`TiledStage::LitTested`]), and no stencil is
//! needed.
//!
//! **Lifetime.** [`TiledFrame`] owns the scene's objects (images, framebuffers, the culling pass's
//! buffers and descriptor sets) and holds its [`TiledPipelines`] (render passes, layouts,
//! pipelines), which the renderer caches and shares between frames of one [`TiledKey`]; the frame
//! drops its framebuffers before its images and its pipelines last. It lives in a
//! `PreparedScene`, kept until the fence of the last submission that used it. An engine's
//! [`TiledDepth`] lives in its `LiveScene`'s frame slot, kept by the frame rule.

use std::sync::Arc;

use ash::vk;

use super::cull_pass::{CullPipeline, CullResources, TileBins};
use super::frame::{Draw, LitDraws};
use super::gpu_scene::GpuScene;
use super::lit_pass::{
    create_pipeline_with, Attachments, LitLayout, PassShape, PipelineKey, TiledStage,
};
use crate::error::vk_err;
use crate::gpu::device::{Device, DEPTH_FORMAT};
use crate::gpu::handle::{
    destroy_buffer_view, destroy_descriptor_pool, destroy_descriptor_set_layout,
    destroy_framebuffer, destroy_image_view, destroy_pipeline_layout, destroy_render_pass, Owned,
};
use crate::gpu::image::{subresource_range, Image, ImageDesc};
use crate::gpu::properties::{optimal_tiling_supports, physical_properties};
use crate::scene::{LightKind, Scene, ShadingRate};
use crate::shading::constants::{LIGHT_TEXELS, TILE_SIZE};
use crate::Result;

/// Whether `scene` is drawn culled: culling enabled, per-fragment shading, one sample, and at least
/// `culling.min_lights` point or spot lights (and at least one; lights of infinite range count,
/// they are bound like the others but never dropped).
pub(crate) fn applies(scene: &Scene) -> bool {
    scene.culling.enabled
        && scene.shading.rate == ShadingRate::Fragment
        && scene.image.samples == 1
        && positional_lights(scene) >= scene.culling.min_lights.max(1)
}

/// The scene's point and spot lights: the culling pass's lights (`shading::culling::CullLights`).
fn positional_lights(scene: &Scene) -> usize {
    scene
        .lights
        .iter()
        .filter(|l| l.kind != LightKind::Directional)
        .count()
}

/// What a tiled frame does between its depth pre-pass and its lit pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum TiledMode {
    /// Error-bounded culling with this budget, then `lit_tiled.frag` over each tile's list.
    Culled { epsilon: f64 },
    /// Nothing: the scene's own lit pipeline with depth compare EQUAL.
    PrePass,
}

/// What identifies a [`TiledPipelines`]: frames that agree on it share render passes, layouts
/// and pipelines.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) struct TiledKey {
    key: PipelineKey,
    width: u32,
    height: u32,
    culled: bool,
    /// Point and spot lights: the culling pass's specialisation depends on their number.
    cullable: usize,
    /// Whether the frame has its own lit pass (headless), or the lit pass is the caller's render
    /// pass (`Renderer::record`), whose pipeline [`TiledPipelines::lit_pipeline_for`] builds.
    headless: bool,
}

impl TiledKey {
    pub(crate) fn new(scene: &Scene, key: &PipelineKey, mode: TiledMode) -> TiledKey {
        TiledKey {
            key: *key,
            width: scene.image.width,
            height: scene.image.height,
            culled: matches!(mode, TiledMode::Culled { .. }),
            cullable: positional_lights(scene),
            headless: true,
        }
    }

    /// The key of a culled frame whose lit pass is the caller's (`Renderer::record`).
    pub(crate) fn embedded(scene: &Scene, key: &PipelineKey) -> TiledKey {
        TiledKey {
            headless: false,
            ..TiledKey::new(scene, key, TiledMode::Culled { epsilon: 0.0 })
        }
    }
}

/// The headless lit pass: its render pass and pipeline.
struct HeadlessLit {
    // Field order is drop order: the pipeline before its render pass.
    pipeline: Owned<vk::Pipeline>,
    pass: Owned<vk::RenderPass>,
}

/// The render passes, layouts and pipelines of a tiled frame, built once per [`TiledKey`] and
/// shared by every frame with that key (the renderer caches them, as it caches `Pass`).
pub(crate) struct TiledPipelines {
    // Field order is drop order: pipelines before their layouts. No headless lit pass for an
    // embedded frame.
    lit: Option<HeadlessLit>,
    depth_pipeline: Owned<vk::Pipeline>,
    pipeline_layout: Owned<vk::PipelineLayout>,
    cull_pipeline: Option<CullPipeline>,
    tile_set_layout: Option<Owned<vk::DescriptorSetLayout>>,
    depth_pass: Owned<vk::RenderPass>,
    depth_format: DepthFormat,
    extent: vk::Extent2D,
}

impl TiledPipelines {
    /// Graphics pipelines [`TiledPipelines::new`] creates (for the renderer's statistics): the
    /// depth pre-pass's and, headless, the lit pass's; the culling pass's is a compute pipeline.
    pub(crate) fn graphics_pipelines(&self) -> u64 {
        1 + u64::from(self.lit.is_some())
    }

    pub(crate) fn new(
        device: &Arc<Device>,
        layout: &LitLayout,
        tiled: &TiledKey,
    ) -> Result<TiledPipelines> {
        let extent = vk::Extent2D {
            width: tiled.width,
            height: tiled.height,
        };
        let key = &tiled.key;
        // The caller's lit pass tests against its own depth: no stencil rule to keep.
        let depth_format = if tiled.headless {
            DepthFormat::for_device(device)?
        } else {
            DepthFormat::DEPTH_ONLY
        };
        let depth_pass = depth_render_pass(device, depth_format)?;
        let (cull_pipeline, tile_set_layout) = if tiled.culled {
            (
                Some(CullPipeline::new(
                    device,
                    Some(&layout.cache),
                    tiled.cullable,
                    extent,
                )?),
                Some(tile_set_layout(device)?),
            )
        } else {
            (None, None)
        };
        let mut set_layouts = vec![layout.set_layout.raw()];
        set_layouts.extend(tile_set_layout.as_ref().map(Owned::raw));
        let push = [vk::PushConstantRange {
            stage_flags: vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
            offset: 0,
            size: size_of::<super::uniforms::DrawPush>() as u32,
        }];
        let info = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(&set_layouts)
            .push_constant_ranges(&push);
        // SAFETY: valid create info referencing live set layouts.
        let raw = unsafe { device.raw.create_pipeline_layout(&info, None) }
            .map_err(vk_err("vkCreatePipelineLayout"))?;
        let pipeline_layout = Owned::new(
            device,
            raw,
            "tiled pipeline layout",
            destroy_pipeline_layout,
        );
        let shape = |render_pass: &Owned<vk::RenderPass>, color_count| PassShape {
            attachments: Attachments::RenderPass(render_pass.raw()),
            samples: vk::SampleCountFlags::TYPE_1,
            color_count,
            // The lit pass (one colour attachment) keeps the first fragment per pixel.
            first_drawn_stencil: color_count == 1 && depth_format.stencil,
            depth_compare: None,
        };
        let depth_pipeline = create_pipeline_with(
            device,
            layout,
            pipeline_layout.raw(),
            &shape(&depth_pass, 0),
            key,
            Some(TiledStage::DepthPrePass {
                culled: tiled.culled,
            }),
        )?;
        let lit = if tiled.headless {
            let pass = lit_render_pass(device, key.color.format(), depth_format)?;
            let pipeline = create_pipeline_with(
                device,
                layout,
                pipeline_layout.raw(),
                &shape(&pass, 1),
                key,
                Some(match &cull_pipeline {
                    Some(cull) => TiledStage::Lit {
                        tiles_x: extent.width.div_ceil(TILE_SIZE),
                        list_capacity: cull.shape.list_capacity,
                    },
                    None => TiledStage::EqualLit,
                }),
            )?;
            Some(HeadlessLit { pipeline, pass })
        } else {
            None
        };
        Ok(TiledPipelines {
            lit,
            depth_pipeline,
            pipeline_layout,
            cull_pipeline,
            tile_set_layout,
            depth_pass,
            depth_format,
            extent,
        })
    }

    /// The culled lit pipeline (`lit_tiled.frag` with the caller's depth test and writes) for the
    /// caller's single-sample attachments, whose depth attachment the pre-pass never sees.
    pub(crate) fn lit_pipeline_for(
        &self,
        device: &Arc<Device>,
        layout: &LitLayout,
        key: &PipelineKey,
        attachments: Attachments,
        depth_compare: vk::CompareOp,
    ) -> Result<Owned<vk::Pipeline>> {
        let cull = self.cull_pipeline.as_ref().ok_or(crate::Error::Internal(
            "an embedded tiled frame is always culled",
        ))?;
        let shape = PassShape {
            attachments,
            samples: vk::SampleCountFlags::TYPE_1,
            color_count: 1,
            first_drawn_stencil: false,
            depth_compare: Some(depth_compare),
        };
        create_pipeline_with(
            device,
            layout,
            self.pipeline_layout.raw(),
            &shape,
            key,
            Some(TiledStage::LitTested {
                tiles_x: self.extent.width.div_ceil(TILE_SIZE),
                list_capacity: cull.shape.list_capacity,
            }),
        )
    }

    /// The layout of the depth pre-pass and lit pipelines: set 0 the lit layout's, set 1 the
    /// tile lists and lights.
    pub(crate) fn pipeline_layout(&self) -> vk::PipelineLayout {
        self.pipeline_layout.raw()
    }
}

/// One frame's culling data and the lit pass's set 1 over its output.
struct Culling {
    // Field order is drop order.
    tiles: TileSet,
    cull: CullResources,
}

fn tiled_image(
    device: &Arc<Device>,
    extent: vk::Extent2D,
    name: &str,
    format: vk::Format,
    usage: vk::ImageUsageFlags,
    aspect: vk::ImageAspectFlags,
) -> Result<Image> {
    Image::new(
        device,
        &ImageDesc {
            name,
            extent,
            format,
            samples: vk::SampleCountFlags::TYPE_1,
            usage,
            aspect,
        },
    )
}

fn tiled_framebuffer(
    device: &Arc<Device>,
    extent: vk::Extent2D,
    pass: vk::RenderPass,
    views: &[vk::ImageView],
    name: &str,
) -> Result<Owned<vk::Framebuffer>> {
    let info = vk::FramebufferCreateInfo::default()
        .render_pass(pass)
        .attachments(views)
        .width(extent.width)
        .height(extent.height)
        .layers(1);
    // SAFETY: the views match the render pass's attachments in format and sample count.
    let raw = unsafe { device.raw.create_framebuffer(&info, None) }
        .map_err(vk_err("vkCreateFramebuffer"))?;
    Ok(Owned::new(device, raw, name, destroy_framebuffer))
}

/// What a tiled frame records before its lit pass: the depth pre-pass into its own depth image
/// and, culled, the culling pass and the lit pass's set 1 over its lists. Headless frames
/// ([`TiledFrame`]) and the caller's frames (`Renderer::record`) share it.
pub(crate) struct TiledDepth {
    // Field order is drop order; the shared pipelines (and render passes) go last.
    culling: Option<Culling>,
    depth_framebuffer: Owned<vk::Framebuffer>,
    _depth_sampled: Option<Owned<vk::ImageView>>,
    depth: Image,
    extent: vk::Extent2D,
    /// The light buffer the tile set views.
    lights: vk::Buffer,
    pipelines: Arc<TiledPipelines>,
}

impl TiledDepth {
    /// `scene`'s depth and culling objects over `pipelines` (built for `scene`'s [`TiledKey`]);
    /// `lights` is the scene's light buffer (`GpuScene::light_buffer`), which outlives them.
    pub(crate) fn new(
        device: &Arc<Device>,
        pipelines: Arc<TiledPipelines>,
        scene: &Scene,
        mode: TiledMode,
        lights: vk::Buffer,
    ) -> Result<TiledDepth> {
        let extent = pipelines.extent;
        let depth_format = pipelines.depth_format;
        let depth = tiled_image(
            device,
            extent,
            "tiled depth",
            depth_format.format,
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
            depth_format.aspect(),
        )?;
        // The culling pass samples the depth aspect alone.
        let depth_sampled = depth_format.depth_view(device, &depth)?;
        let sampled_view = depth_sampled.as_ref().map_or(depth.view(), Owned::raw);
        let depth_framebuffer = tiled_framebuffer(
            device,
            extent,
            pipelines.depth_pass.raw(),
            &[depth.view()],
            "depth pre-pass",
        )?;
        let culling = match (mode, &pipelines.cull_pipeline) {
            (TiledMode::Culled { epsilon }, Some(_)) => Some(Culling::new(
                device,
                &pipelines,
                scene,
                epsilon,
                sampled_view,
                lights,
            )?),
            (TiledMode::PrePass, None) => None,
            _ => {
                return Err(crate::Error::Internal(
                    "tiled pipelines built for another mode",
                ))
            }
        };
        Ok(TiledDepth {
            culling,
            depth_framebuffer,
            _depth_sampled: depth_sampled,
            depth,
            extent,
            lights,
            pipelines,
        })
    }

    /// The light buffer the lit pass's set 1 views.
    pub(crate) fn lights(&self) -> vk::Buffer {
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
        match &mut self.culling {
            Some(culling) => culling.cull.update(scene, epsilon),
            None => Ok(()),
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
        let raw = &device.raw;
        let area = vk::Rect2D {
            offset: vk::Offset2D::default(),
            extent: self.extent,
        };
        let depth_clear = [vk::ClearValue {
            depth_stencil: vk::ClearDepthStencilValue {
                depth: clear_depth,
                stencil: 0,
            },
        }];
        let begin = vk::RenderPassBeginInfo::default()
            .render_pass(self.pipelines.depth_pass.raw())
            .framebuffer(self.depth_framebuffer.raw())
            .render_area(area)
            .clear_values(&depth_clear);
        let layout = self.pipelines.pipeline_layout.raw();
        let depth_draws = LitDraws {
            pipeline: self.pipelines.depth_pipeline.raw(),
            set: gpu_scene.set,
            meshes: &gpu_scene.meshes,
            draws,
        };
        // SAFETY: cmd is recording; every handle is owned by `self` or the scene, which outlive
        // the submission.
        unsafe { raw.cmd_begin_render_pass(cmd, &begin, vk::SubpassContents::INLINE) };
        depth_draws.record_with(device, layout, cmd, self.extent);
        // SAFETY: as above.
        unsafe { raw.cmd_end_render_pass(cmd) };

        let lists_to_fragment = vk::MemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::SHADER_WRITE)
            .dst_access_mask(vk::AccessFlags::SHADER_READ);
        if let (Some(culling), Some(cull)) = (&self.culling, &self.pipelines.cull_pipeline) {
            culling.cull.record(device, cull, cmd);
            // SAFETY: as above; cmd is outside a render pass for the barrier.
            unsafe {
                raw.cmd_pipeline_barrier(
                    cmd,
                    vk::PipelineStageFlags::COMPUTE_SHADER,
                    vk::PipelineStageFlags::FRAGMENT_SHADER,
                    vk::DependencyFlags::empty(),
                    &[lists_to_fragment],
                    &[],
                    &[],
                );
            }
        }
    }

    /// Records the copies of the tile lists and statistics for [`TiledDepth::bins`] (headless
    /// frames; the caller records a transfer → host barrier after them).
    pub(crate) fn record_bins_readback(&self, device: &Device, cmd: vk::CommandBuffer) {
        if let Some(culling) = &self.culling {
            culling.cull.record_readback(device, cmd);
        }
    }

    /// Binds the lit pass's set 1 (tile lists and lights), if culled, inside the lit pass.
    pub(crate) fn bind_tiles(&self, device: &Device, cmd: vk::CommandBuffer) {
        if let Some(culling) = &self.culling {
            // SAFETY: cmd is recording; the tiled pipeline layout's set 1 is the tile set's
            // layout; the set outlives the submission.
            unsafe {
                device.raw.cmd_bind_descriptor_sets(
                    cmd,
                    vk::PipelineBindPoint::GRAPHICS,
                    self.pipelines.pipeline_layout.raw(),
                    1,
                    &[culling.tiles.set],
                    &[],
                );
            }
        }
    }

    /// The tile lists and statistics of the last completed frame (its fence waited, and a
    /// host-read barrier recorded after it, as the readback path does); `None` without culling.
    pub(crate) fn bins(&self) -> Option<Result<TileBins>> {
        let shape = self.pipelines.cull_pipeline.as_ref()?.shape;
        self.culling.as_ref().map(|c| c.cull.read(shape))
    }
}

/// One headless tiled frame's GPU objects, over shared [`TiledPipelines`].
pub(crate) struct TiledFrame {
    // Field order is drop order: the framebuffer before the images it views and the render pass
    // (in `depth`'s pipelines) it was made for.
    lit_framebuffer: Owned<vk::Framebuffer>,
    color: Image,
    depth: TiledDepth,
}

impl TiledFrame {
    /// `scene`'s frame over `pipelines` (built for `TiledKey::new(scene, key, mode)`); `lights` is
    /// the prepared scene's light buffer, which outlives the frame.
    pub(crate) fn new(
        device: &Arc<Device>,
        pipelines: Arc<TiledPipelines>,
        scene: &Scene,
        key: &PipelineKey,
        mode: TiledMode,
        lights: vk::Buffer,
    ) -> Result<TiledFrame> {
        let extent = pipelines.extent;
        let lit_pass = pipelines
            .lit
            .as_ref()
            .ok_or(crate::Error::Internal(
                "tiled pipelines built without their lit pass",
            ))?
            .pass
            .raw();
        let depth = TiledDepth::new(device, pipelines, scene, mode, lights)?;
        let color = tiled_image(
            device,
            extent,
            "tiled lit colour",
            key.color.format(),
            vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
            vk::ImageAspectFlags::COLOR,
        )?;
        let lit_framebuffer = tiled_framebuffer(
            device,
            extent,
            lit_pass,
            &[color.view(), depth.depth.view()],
            "tiled lit pass",
        )?;
        Ok(TiledFrame {
            lit_framebuffer,
            color,
            depth,
        })
    }

    /// The single-sampled colour image, in `TRANSFER_SRC_OPTIMAL` after [`TiledFrame::record`].
    pub(crate) fn output_image(&self) -> vk::Image {
        self.color.raw()
    }

    /// Records pre-pass, culling and lit pass (see the module doc for the barriers).
    pub(crate) fn record(
        &self,
        device: &Device,
        cmd: vk::CommandBuffer,
        gpu_scene: &GpuScene,
        draws: &[Draw],
        clear_color: [f32; 4],
        clear_depth: f32,
    ) {
        let raw = &device.raw;
        self.depth
            .record(device, cmd, gpu_scene, draws, clear_depth);
        let pipelines = &self.depth.pipelines;
        let Some(lit) = &pipelines.lit else {
            // `TiledFrame::new` checked it is there.
            return;
        };
        let area = vk::Rect2D {
            offset: vk::Offset2D::default(),
            extent: self.depth.extent,
        };
        let lit_clear = [
            vk::ClearValue {
                color: vk::ClearColorValue {
                    float32: clear_color,
                },
            },
            // The stencil aspect, if any, starts at 0 (the depth aspect is loaded).
            vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue {
                    depth: clear_depth,
                    stencil: 0,
                },
            },
        ];
        let begin = vk::RenderPassBeginInfo::default()
            .render_pass(lit.pass.raw())
            .framebuffer(self.lit_framebuffer.raw())
            .render_area(area)
            .clear_values(&lit_clear);
        // SAFETY: cmd is recording outside a render pass; every handle is owned by `self` or the
        // prepared scene, which outlives the submission.
        unsafe { raw.cmd_begin_render_pass(cmd, &begin, vk::SubpassContents::INLINE) };
        self.depth.bind_tiles(device, cmd);
        LitDraws {
            pipeline: lit.pipeline.raw(),
            set: gpu_scene.set,
            meshes: &gpu_scene.meshes,
            draws,
        }
        .record_with(device, pipelines.pipeline_layout.raw(), cmd, area.extent);
        // SAFETY: as above.
        unsafe { raw.cmd_end_render_pass(cmd) };
    }

    /// See [`TiledDepth::bins`].
    pub(crate) fn bins(&self) -> Option<Result<TileBins>> {
        self.depth.bins()
    }

    /// See [`TiledDepth::record_bins_readback`].
    pub(crate) fn record_bins_readback(&self, device: &Device, cmd: vk::CommandBuffer) {
        self.depth.record_bins_readback(device, cmd);
    }
}

impl Culling {
    /// `pipelines` are culled ones.
    fn new(
        device: &Arc<Device>,
        pipelines: &TiledPipelines,
        scene: &Scene,
        epsilon: f64,
        depth: vk::ImageView,
        lights: vk::Buffer,
    ) -> Result<Culling> {
        let (Some(cull_pipeline), Some(set_layout)) =
            (&pipelines.cull_pipeline, &pipelines.tile_set_layout)
        else {
            return Err(crate::Error::Internal("culling without culled pipelines"));
        };
        // Headless frames' lists are inspected (`PreparedScene::tile_bins`); the caller's are not.
        let host_readable = pipelines.lit.is_some();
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
        let tiles = tile_set(device, set_layout.raw(), cull.lists.raw(), lights)?;
        Ok(Culling { tiles, cull })
    }
}

/// Set 1 of the tiled lit pass and what it owns; field order is drop order (the pool and its set
/// before the views they point at).
struct TileSet {
    _pool: Owned<vk::DescriptorPool>,
    set: vk::DescriptorSet,
    _views: [Owned<vk::BufferView>; 2],
}

/// Set 1's layout: two texel buffers for the fragment stage.
fn tile_set_layout(device: &Arc<Device>) -> Result<Owned<vk::DescriptorSetLayout>> {
    let bindings = [0, 1].map(|binding| {
        vk::DescriptorSetLayoutBinding::default()
            .binding(binding)
            .descriptor_type(vk::DescriptorType::UNIFORM_TEXEL_BUFFER)
            .descriptor_count(1)
            .stage_flags(vk::ShaderStageFlags::FRAGMENT)
    });
    let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
    // SAFETY: valid create info.
    let raw = unsafe { device.raw.create_descriptor_set_layout(&info, None) }
        .map_err(vk_err("vkCreateDescriptorSetLayout"))?;
    Ok(Owned::new(
        device,
        raw,
        "tile set layout",
        destroy_descriptor_set_layout,
    ))
}

/// Set 1 of the tiled lit pass: the tile lists (`R32_UINT`) and the lights (`R32G32B32A32_SFLOAT`,
/// four texels per std140 `Light`), through texel buffer views: on lavapipe a texel fetch gathers
/// the 8 lanes at once, a storage-buffer load indexed per lane loads one lane at a time.
fn tile_set(
    device: &Arc<Device>,
    set_layout: vk::DescriptorSetLayout,
    lists: vk::Buffer,
    lights: vk::Buffer,
) -> Result<TileSet> {
    let sizes = [vk::DescriptorPoolSize {
        ty: vk::DescriptorType::UNIFORM_TEXEL_BUFFER,
        descriptor_count: 2,
    }];
    let info = vk::DescriptorPoolCreateInfo::default()
        .max_sets(1)
        .pool_sizes(&sizes);
    // SAFETY: valid create info.
    let raw = unsafe { device.raw.create_descriptor_pool(&info, None) }
        .map_err(vk_err("vkCreateDescriptorPool"))?;
    let pool = Owned::new(device, raw, "tile descriptor pool", destroy_descriptor_pool);
    let set_layouts = [set_layout];
    let info = vk::DescriptorSetAllocateInfo::default()
        .descriptor_pool(pool.raw())
        .set_layouts(&set_layouts);
    // SAFETY: the pool has room for exactly this set.
    let set = unsafe { device.raw.allocate_descriptor_sets(&info) }
        .map_err(vk_err("vkAllocateDescriptorSets"))?[0];
    device.set_name(set, "tile descriptor set");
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
    let raw_views = views.each_ref().map(|v| [v.raw()]);
    let writes: Vec<_> = (0u32..)
        .zip(&raw_views)
        .map(|(binding, view)| {
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(binding)
                .descriptor_type(vk::DescriptorType::UNIFORM_TEXEL_BUFFER)
                .texel_buffer_view(view)
        })
        .collect();
    // SAFETY: the set is not in use yet.
    unsafe { device.raw.update_descriptor_sets(&writes, &[]) };
    Ok(TileSet {
        _views: views,
        _pool: pool,
        set,
    })
}

/// The tiled frame's depth attachment: D32_SFLOAT with an 8-bit stencil where the device offers
/// it (for the first-drawn rule under EQUAL), else D32_SFLOAT alone (then, of exactly coincident
/// surfaces, the last drawn shows).
#[derive(Debug, Clone, Copy)]
struct DepthFormat {
    format: vk::Format,
    stencil: bool,
}

impl DepthFormat {
    /// Depth alone: D32_SFLOAT, which every device offers for depth attachments and sampling.
    const DEPTH_ONLY: DepthFormat = DepthFormat {
        format: DEPTH_FORMAT,
        stencil: false,
    };

    fn for_device(device: &Device) -> Result<DepthFormat> {
        let features = vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT
            | vk::FormatFeatureFlags::SAMPLED_IMAGE;
        let with_stencil = vk::Format::D32_SFLOAT_S8_UINT;
        Ok(if optimal_tiling_supports(device, with_stencil, features) {
            DepthFormat {
                format: with_stencil,
                stencil: true,
            }
        } else {
            DepthFormat {
                format: DEPTH_FORMAT,
                stencil: false,
            }
        })
    }

    fn aspect(self) -> vk::ImageAspectFlags {
        if self.stencil {
            vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL
        } else {
            vk::ImageAspectFlags::DEPTH
        }
    }

    /// A view of the depth aspect alone for sampling, where the image's own view has both.
    fn depth_view(
        self,
        device: &Arc<Device>,
        image: &Image,
    ) -> Result<Option<Owned<vk::ImageView>>> {
        if !self.stencil {
            return Ok(None);
        }
        let info = vk::ImageViewCreateInfo::default()
            .image(image.raw())
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(self.format)
            .subresource_range(subresource_range(vk::ImageAspectFlags::DEPTH));
        // SAFETY: the image is live and bound to memory; the view goes first (TiledFrame's order).
        let raw = unsafe { device.raw.create_image_view(&info, None) }
            .map_err(vk_err("vkCreateImageView"))?;
        Ok(Some(Owned::new(
            device,
            raw,
            "tiled depth (depth aspect)",
            destroy_image_view,
        )))
    }
}

/// Depth only: clear, store, leave it `DEPTH_STENCIL_READ_ONLY_OPTIMAL` for the compute pass and
/// the lit pass.
fn depth_render_pass(device: &Arc<Device>, depth: DepthFormat) -> Result<Owned<vk::RenderPass>> {
    let attachments = [vk::AttachmentDescription::default()
        .format(depth.format)
        .samples(vk::SampleCountFlags::TYPE_1)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::STORE)
        .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
        .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
        .initial_layout(vk::ImageLayout::UNDEFINED)
        .final_layout(vk::ImageLayout::DEPTH_STENCIL_READ_ONLY_OPTIMAL)];
    let depth_ref = vk::AttachmentReference {
        attachment: 0,
        layout: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
    };
    let subpasses = [vk::SubpassDescription::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .depth_stencil_attachment(&depth_ref)];
    let tests =
        vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS;
    let dependencies = [
        // The previous frame's depth tests, depth sampling and tile-list reads (by the lit pass,
        // and by the copies to the host) come first.
        vk::SubpassDependency::default()
            .src_subpass(vk::SUBPASS_EXTERNAL)
            .dst_subpass(0)
            .src_stage_mask(
                tests
                    | vk::PipelineStageFlags::COMPUTE_SHADER
                    | vk::PipelineStageFlags::FRAGMENT_SHADER
                    | vk::PipelineStageFlags::TRANSFER,
            )
            .src_access_mask(vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE)
            .dst_stage_mask(tests)
            .dst_access_mask(
                vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ
                    | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
            ),
        // Depth writes → the culling pass's sampling and the lit pass's depth tests.
        vk::SubpassDependency::default()
            .src_subpass(0)
            .dst_subpass(vk::SUBPASS_EXTERNAL)
            .src_stage_mask(tests)
            .src_access_mask(vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags::COMPUTE_SHADER | tests)
            .dst_access_mask(
                vk::AccessFlags::SHADER_READ | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ,
            ),
    ];
    let info = vk::RenderPassCreateInfo::default()
        .attachments(&attachments)
        .subpasses(&subpasses)
        .dependencies(&dependencies);
    // SAFETY: the create info points at locals that outlive the call.
    let raw = unsafe { device.raw.create_render_pass(&info, None) }
        .map_err(vk_err("vkCreateRenderPass"))?;
    Ok(Owned::new(
        device,
        raw,
        "depth pre-pass",
        destroy_render_pass,
    ))
}

/// Colour (clear, store, to `TRANSFER_SRC_OPTIMAL`) and the pre-pass's depth, read-only.
fn lit_render_pass(
    device: &Arc<Device>,
    color_format: vk::Format,
    depth: DepthFormat,
) -> Result<Owned<vk::RenderPass>> {
    let read_only = vk::ImageLayout::DEPTH_STENCIL_READ_ONLY_OPTIMAL;
    // Depth read-only; the stencil, where there is one, written (first fragment per pixel).
    let in_pass = if depth.stencil {
        vk::ImageLayout::DEPTH_READ_ONLY_STENCIL_ATTACHMENT_OPTIMAL
    } else {
        read_only
    };
    let stencil_load = if depth.stencil {
        vk::AttachmentLoadOp::CLEAR
    } else {
        vk::AttachmentLoadOp::DONT_CARE
    };
    let attachments = [
        vk::AttachmentDescription::default()
            .format(color_format)
            .samples(vk::SampleCountFlags::TYPE_1)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
            .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
            .initial_layout(vk::ImageLayout::UNDEFINED)
            .final_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL),
        vk::AttachmentDescription::default()
            .format(depth.format)
            .samples(vk::SampleCountFlags::TYPE_1)
            .load_op(vk::AttachmentLoadOp::LOAD)
            // NONE (Vulkan 1.3): the pass reads depth only, so its store is no write access.
            .store_op(vk::AttachmentStoreOp::NONE)
            .stencil_load_op(stencil_load)
            .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
            .initial_layout(read_only)
            // Left as in the pass: no transition after the stencil's store (the next frame's
            // pre-pass starts from UNDEFINED).
            .final_layout(in_pass),
    ];
    let color_ref = [vk::AttachmentReference {
        attachment: 0,
        layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
    }];
    let depth_ref = vk::AttachmentReference {
        attachment: 1,
        layout: in_pass,
    };
    let subpasses = [vk::SubpassDescription::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .color_attachments(&color_ref)
        .depth_stencil_attachment(&depth_ref)];
    let tests =
        vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS;
    let dependencies = [
        // The previous frame's copy and colour writes, and this frame's depth writes (also made
        // visible by the pre-pass's outgoing dependency), come first.
        vk::SubpassDependency::default()
            .src_subpass(vk::SUBPASS_EXTERNAL)
            .dst_subpass(0)
            // The culling pass's depth sampling, too: the stencil layout transition writes.
            .src_stage_mask(
                vk::PipelineStageFlags::TRANSFER
                    | vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT
                    | vk::PipelineStageFlags::COMPUTE_SHADER
                    | tests,
            )
            .src_access_mask(
                vk::AccessFlags::COLOR_ATTACHMENT_WRITE
                    | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
            )
            .dst_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT | tests)
            .dst_access_mask(
                vk::AccessFlags::COLOR_ATTACHMENT_WRITE
                    | vk::AccessFlags::COLOR_ATTACHMENT_READ
                    | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ
                    | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
            ),
        vk::SubpassDependency::default()
            .src_subpass(0)
            .dst_subpass(vk::SUBPASS_EXTERNAL)
            .src_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
            .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags::TRANSFER)
            .dst_access_mask(vk::AccessFlags::TRANSFER_READ),
    ];
    let info = vk::RenderPassCreateInfo::default()
        .attachments(&attachments)
        .subpasses(&subpasses)
        .dependencies(&dependencies);
    // SAFETY: the create info points at locals that outlive the call.
    let raw = unsafe { device.raw.create_render_pass(&info, None) }
        .map_err(vk_err("vkCreateRenderPass"))?;
    Ok(Owned::new(
        device,
        raw,
        "tiled lit pass",
        destroy_render_pass,
    ))
}
