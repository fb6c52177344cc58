//! A tiled frame's shared objects, built once per [`super::TiledKey`]: the depth pre-pass render
//! pass, the depth format, the pipeline layout with set 1, and the pipelines, the culling pass's
//! included where the frame culls ([`CullStage`]) — [`TiledPipelines`]; and, for a headless frame,
//! its lit render pass and pipeline over them ([`HeadlessLit`]). They outlive every frame that
//! holds them (`Arc`).

use std::sync::Arc;

use ash::vk;

use crate::error::vk_err;
use crate::gpu::descriptors::{self};
use crate::gpu::device::{Device, DEPTH_FORMAT};
use crate::gpu::handle::{destroy_image_view, Owned};
use crate::gpu::image::{subresource_range, Image};
use crate::gpu::properties::optimal_tiling_supports;
use crate::gpu::render_pass::{
    attachment, color_to_transfer, create_render_pass, incoming, outgoing, RenderPassDesc,
    ATTACHMENT_ACCESS, ATTACHMENT_WRITES, FRAGMENT_TESTS,
};
use crate::render::attachments::{Attachments, PassShape};
use crate::render::cull_pass::CullPipeline;
use crate::render::lit_pass::{create_pipeline_with, LitLayout, PipelineKey, TiledStage};
use crate::shading::constants::TILE_SIZE;
use crate::Result;

use super::key::TiledKey;

/// What a tiled frame runs between its depth pre-pass and its lit pass.
pub(crate) enum CullStage {
    /// Nothing: the plain depth pre-pass frame ([`super::TiledMode::PrePass`]), whose pipeline
    /// layout has set 0 alone.
    PrePassOnly,
    /// The culling pass, and the layout of the lit pass's set 1 (tile lists and lights).
    Culled {
        // Field order is drop order.
        pipeline: CullPipeline,
        tile_set_layout: Owned<vk::DescriptorSetLayout>,
    },
}

/// The render pass, layouts and pipelines of a tiled frame before its lit pass, built once per
/// [`TiledKey`] and shared by every frame with that key (the renderer caches them, as it caches
/// `Pass`): an engine's frames ([`TiledPipelines::embedded`]) use them as they are, a headless
/// frame through its [`HeadlessLit`].
pub(crate) struct TiledPipelines {
    // Field order is drop order: pipelines before their layouts.
    pub(super) depth_pipeline: Owned<vk::Pipeline>,
    pub(super) pipeline_layout: Owned<vk::PipelineLayout>,
    pub(super) cull: CullStage,
    pub(super) depth_pass: Owned<vk::RenderPass>,
    pub(super) depth_format: DepthFormat,
    pub(super) extent: vk::Extent2D,
}

/// A headless tiled frame's lit pass: its render pass and pipeline, over the [`TiledPipelines`]
/// whose layout the pipeline uses and whose pre-pass depth the render pass loads.
pub(crate) struct HeadlessLit {
    // Field order is drop order: the pipeline before its render pass and its layout (in `tiled`).
    pub(super) pipeline: Owned<vk::Pipeline>,
    pub(super) pass: Owned<vk::RenderPass>,
    pub(super) tiled: Arc<TiledPipelines>,
}

impl HeadlessLit {
    /// The headless frame's pipelines for `tiled`: the depth format has a stencil where the device
    /// offers one (for the first-drawn rule under EQUAL).
    pub(crate) fn new(
        device: &Arc<Device>,
        layout: &LitLayout,
        tiled: &TiledKey,
    ) -> Result<HeadlessLit> {
        let depth_format = DepthFormat::for_device(device)?;
        let shared = TiledPipelines::new(device, layout, tiled, depth_format)?;
        let pass = lit_render_pass(device, tiled.key.color.format(), depth_format)?;
        let stage = match &shared.cull {
            CullStage::Culled { pipeline, .. } => TiledStage::Lit {
                tiles_x: shared.extent.width.div_ceil(TILE_SIZE),
                list_capacity: pipeline.shape.list_capacity,
            },
            CullStage::PrePassOnly => TiledStage::EqualLit,
        };
        let shape = PassShape {
            attachments: Attachments::RenderPass(pass.raw()),
            samples: vk::SampleCountFlags::TYPE_1,
            color_count: 1,
            // The lit pass keeps the first fragment per pixel.
            first_drawn_stencil: depth_format.stencil,
            depth_compare: None,
        };
        let pipeline = create_pipeline_with(
            device,
            layout,
            shared.pipeline_layout.raw(),
            &shape,
            &tiled.key,
            Some(stage),
        )?;
        Ok(HeadlessLit {
            pipeline,
            pass,
            tiled: Arc::new(shared),
        })
    }

    /// Graphics pipelines [`HeadlessLit::new`] creates (for the renderer's statistics): the lit
    /// pass's and the depth pre-pass's.
    pub(crate) fn graphics_pipelines(&self) -> u64 {
        1 + self.tiled.graphics_pipelines()
    }
}

impl TiledPipelines {
    /// Graphics pipelines [`TiledPipelines::embedded`] creates (for the renderer's statistics):
    /// the depth pre-pass's; the culling pass's is a compute pipeline.
    pub(crate) fn graphics_pipelines(&self) -> u64 {
        1
    }

    /// The pipelines of an engine's frame for `tiled`, whose lit pass is the engine's (its
    /// pipeline from [`TiledPipelines::lit_pipeline_for`]) and tests against the engine's own
    /// depth: no stencil rule to keep, so the depth format is D32_SFLOAT alone.
    pub(crate) fn embedded(
        device: &Arc<Device>,
        layout: &LitLayout,
        tiled: &TiledKey,
    ) -> Result<TiledPipelines> {
        TiledPipelines::new(device, layout, tiled, DepthFormat::DEPTH_ONLY)
    }

    fn new(
        device: &Arc<Device>,
        layout: &LitLayout,
        tiled: &TiledKey,
        depth_format: DepthFormat,
    ) -> Result<TiledPipelines> {
        let extent = vk::Extent2D {
            width: tiled.width,
            height: tiled.height,
        };
        let depth_pass = depth_render_pass(device, depth_format)?;
        let cull = if tiled.culled {
            CullStage::Culled {
                pipeline: CullPipeline::new(device, Some(&layout.cache), tiled.cullable, extent)?,
                tile_set_layout: tile_set_layout(device)?,
            }
        } else {
            CullStage::PrePassOnly
        };
        let mut set_layouts = vec![layout.set_layout.raw()];
        if let CullStage::Culled {
            tile_set_layout, ..
        } = &cull
        {
            set_layouts.push(tile_set_layout.raw());
        }
        let pipeline_layout = descriptors::pipeline_layout(
            device,
            &set_layouts,
            vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
            size_of::<crate::render::uniforms::DrawPush>(),
            "tiled pipeline layout",
        )?;
        let shape = PassShape {
            attachments: Attachments::RenderPass(depth_pass.raw()),
            samples: vk::SampleCountFlags::TYPE_1,
            color_count: 0,
            first_drawn_stencil: false,
            depth_compare: None,
        };
        let depth_pipeline = create_pipeline_with(
            device,
            layout,
            pipeline_layout.raw(),
            &shape,
            &tiled.key,
            Some(TiledStage::DepthPrePass {
                culled: tiled.culled,
            }),
        )?;
        Ok(TiledPipelines {
            depth_pipeline,
            pipeline_layout,
            cull,
            depth_pass,
            depth_format,
            extent,
        })
    }

    /// The culled lit pipeline (`lit_tiled.frag` with the caller's depth test and writes) for the
    /// caller's single-sample attachments, whose depth attachment the pre-pass never sees (for a
    /// pre-pass-only key, the scene's own lit pipeline with the caller's depth test).
    pub(crate) fn lit_pipeline_for(
        &self,
        device: &Arc<Device>,
        layout: &LitLayout,
        key: &PipelineKey,
        attachments: Attachments,
        depth_compare: vk::CompareOp,
    ) -> Result<Owned<vk::Pipeline>> {
        let stage = match &self.cull {
            CullStage::Culled { pipeline: cull, .. } => Some(TiledStage::LitTested {
                tiles_x: self.extent.width.div_ceil(TILE_SIZE),
                list_capacity: cull.shape.list_capacity,
            }),
            // An engine's tiled keys are culled; a pre-pass-only one would draw the plain frame:
            // the scene's own fragment stage against the caller's depth, which the pre-pass never
            // wrote.
            CullStage::PrePassOnly => None,
        };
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
            stage,
        )
    }

    /// The layout of the depth pre-pass and lit pipelines: set 0 the lit layout's, set 1 the
    /// tile lists and lights.
    pub(crate) fn pipeline_layout(&self) -> vk::PipelineLayout {
        self.pipeline_layout.raw()
    }
}

/// The tiled frame's depth attachment: D32_SFLOAT with an 8-bit stencil where the device offers
/// it (for the first-drawn rule under EQUAL), else D32_SFLOAT alone (then, of exactly coincident
/// surfaces, the last drawn shows).
#[derive(Debug, Clone, Copy)]
pub(super) struct DepthFormat {
    pub(super) format: vk::Format,
    pub(super) stencil: bool,
}

impl DepthFormat {
    /// Depth alone: D32_SFLOAT, which every device offers for depth attachments and sampling.
    pub(super) const DEPTH_ONLY: DepthFormat = DepthFormat {
        format: DEPTH_FORMAT,
        stencil: false,
    };

    pub(super) fn for_device(device: &Device) -> Result<DepthFormat> {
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

    pub(super) fn aspect(self) -> vk::ImageAspectFlags {
        if self.stencil {
            vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL
        } else {
            vk::ImageAspectFlags::DEPTH
        }
    }

    /// A view of the depth aspect alone for sampling, where the image's own view has both.
    pub(super) fn depth_view(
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
pub(super) fn depth_render_pass(
    device: &Arc<Device>,
    depth: DepthFormat,
) -> Result<Owned<vk::RenderPass>> {
    let attachments = [attachment(
        depth.format,
        vk::SampleCountFlags::TYPE_1,
        vk::AttachmentLoadOp::CLEAR,
        vk::AttachmentStoreOp::STORE,
        vk::ImageLayout::DEPTH_STENCIL_READ_ONLY_OPTIMAL,
    )];
    let depth_access = vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ
        | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE;
    let depth_writes = (
        FRAGMENT_TESTS,
        vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
    );
    let dependencies = [
        // The previous frame's depth tests, depth sampling and tile-list reads (by the lit pass,
        // and by the copies to the host) come first.
        incoming(
            (
                FRAGMENT_TESTS
                    | vk::PipelineStageFlags::COMPUTE_SHADER
                    | vk::PipelineStageFlags::FRAGMENT_SHADER
                    | vk::PipelineStageFlags::TRANSFER,
                vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
            ),
            (FRAGMENT_TESTS, depth_access),
        ),
        // Depth writes → the culling pass's sampling and the lit pass's depth tests.
        outgoing(
            depth_writes,
            (
                vk::PipelineStageFlags::COMPUTE_SHADER | FRAGMENT_TESTS,
                vk::AccessFlags::SHADER_READ | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ,
            ),
        ),
    ];
    let desc = RenderPassDesc {
        attachments: &attachments,
        colors: &[],
        depth: Some((0, vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL)),
        resolves: &[],
        dependencies: &dependencies,
    };
    create_render_pass(device, &desc, "depth pre-pass")
}

/// Colour (clear, store, to `TRANSFER_SRC_OPTIMAL`) and the pre-pass's depth, read-only.
pub(super) fn lit_render_pass(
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
        attachment(
            color_format,
            vk::SampleCountFlags::TYPE_1,
            vk::AttachmentLoadOp::CLEAR,
            vk::AttachmentStoreOp::STORE,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        ),
        attachment(
            depth.format,
            vk::SampleCountFlags::TYPE_1,
            vk::AttachmentLoadOp::LOAD,
            // NONE (Vulkan 1.3): the pass reads depth only, so its store is no write access.
            vk::AttachmentStoreOp::NONE,
            // Left as in the pass: no transition after the stencil's store (the next frame's
            // pre-pass starts from UNDEFINED).
            in_pass,
        )
        .stencil_load_op(stencil_load)
        .initial_layout(read_only),
    ];
    let attachment_stages = vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT | FRAGMENT_TESTS;
    let dependencies = [
        // The previous frame's copy and colour writes, and this frame's depth writes (also made
        // visible by the pre-pass's outgoing dependency), come first; the culling pass's depth
        // sampling, too: the stencil layout transition writes.
        incoming(
            (
                vk::PipelineStageFlags::TRANSFER
                    | vk::PipelineStageFlags::COMPUTE_SHADER
                    | attachment_stages,
                ATTACHMENT_WRITES,
            ),
            (attachment_stages, ATTACHMENT_ACCESS),
        ),
        color_to_transfer(),
    ];
    let desc = RenderPassDesc {
        attachments: &attachments,
        colors: &[0],
        depth: Some((1, in_pass)),
        resolves: &[],
        dependencies: &dependencies,
    };
    create_render_pass(device, &desc, "tiled lit pass")
}

/// Set 1's layout: two texel buffers for the fragment stage.
pub(super) fn tile_set_layout(device: &Arc<Device>) -> Result<Owned<vk::DescriptorSetLayout>> {
    descriptors::set_layout(
        device,
        &TILE_SET_BINDINGS,
        vk::ShaderStageFlags::FRAGMENT,
        "tile set layout",
    )
}

/// Set 1's bindings: the tile lists and the light texels.
pub(super) const TILE_SET_BINDINGS: [vk::DescriptorType; 2] =
    [vk::DescriptorType::UNIFORM_TEXEL_BUFFER; 2];
