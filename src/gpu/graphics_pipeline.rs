//! Graphics pipelines from descriptions: `render/` says which shader stages (with their
//! specialisation constants), vertex layout, depth and stencil tests, attachments and dynamic
//! state a pipeline has ([`GraphicsPipelineDesc`]); this module assembles the Vulkan structs,
//! creates the pipeline through the [`PipelineCache`] and owns the result ([`Owned`]).
//!
//! Every graphics pipeline illum makes fills its primitives (polygon mode FILL, line width 1,
//! no depth bias; cull mode and front face, unless dynamic, none and counter-clockwise), has one
//! viewport and one scissor, and writes every channel of each colour attachment, unblended.

use std::sync::Arc;

use ash::vk;

use super::device::Device;
use super::handle::{destroy_pipeline, Owned};
use super::pipeline_cache::PipelineCache;
use crate::Result;

/// One shader stage: its module's `main`, specialised by `constants`.
pub(crate) struct ShaderStage<'a> {
    /// The stage the module is for.
    pub(crate) stage: vk::ShaderStageFlags,
    /// The module, live until the pipeline is created.
    pub(crate) module: vk::ShaderModule,
    /// Specialisation constants as (constant id, value); every constant is 4 bytes (uint, or
    /// bool as VkBool32).
    pub(crate) constants: &'a [(u32, u32)],
}

/// The depth test.
#[derive(Debug, Clone, Copy)]
pub(crate) struct DepthState {
    /// Whether the depth test runs.
    pub(crate) test: bool,
    /// Whether passing fragments write their depth.
    pub(crate) write: bool,
    /// The depth compare op.
    pub(crate) compare: vk::CompareOp,
}

/// The stencil test, the same for front and back faces.
#[derive(Debug, Clone, Copy)]
pub(crate) struct StencilState {
    /// Whether the stencil test runs.
    pub(crate) test: bool,
    /// The ops of both faces (given, and ignored, when the test is off).
    pub(crate) ops: vk::StencilOpState,
}

/// What a pipeline's attachments are given by.
#[derive(Debug, Clone, Copy)]
pub(crate) enum PipelineAttachments<'a> {
    /// A subpass of a render pass (or of one compatible with it).
    RenderPass {
        /// The render pass.
        pass: vk::RenderPass,
        /// The subpass's index.
        subpass: u32,
    },
    /// A dynamic-rendering scope (`VkPipelineRenderingCreateInfo`): its colour attachments'
    /// formats, and the depth and stencil formats (`UNDEFINED` when absent).
    Dynamic {
        /// One format per colour attachment.
        colors: &'a [vk::Format],
        /// The depth attachment's format.
        depth: vk::Format,
        /// The stencil attachment's format.
        stencil: vk::Format,
    },
}

/// A graphics pipeline: everything [`create_graphics_pipeline`] needs besides the fixed state of
/// the module doc.
pub(crate) struct GraphicsPipelineDesc<'a> {
    /// The shader stages, in order.
    pub(crate) stages: &'a [ShaderStage<'a>],
    /// The vertex buffer bindings.
    pub(crate) vertex_bindings: &'a [vk::VertexInputBindingDescription],
    /// The vertex attributes.
    pub(crate) vertex_attributes: &'a [vk::VertexInputAttributeDescription],
    /// The primitive topology (no primitive restart).
    pub(crate) topology: vk::PrimitiveTopology,
    /// Rasterisation samples.
    pub(crate) samples: vk::SampleCountFlags,
    /// The depth test.
    pub(crate) depth: DepthState,
    /// The stencil test.
    pub(crate) stencil: StencilState,
    /// The number of colour attachments.
    pub(crate) color_count: usize,
    /// The one colour attachment the pipeline writes, the others masked off (a caller's scope
    /// with several); `None`: every one.
    pub(crate) written_color: Option<usize>,
    /// The state set by commands instead of by the pipeline.
    pub(crate) dynamic_states: &'a [vk::DynamicState],
    /// The render pass, or the dynamic-rendering formats, the pipeline is for.
    pub(crate) attachments: PipelineAttachments<'a>,
    /// The pipeline layout.
    pub(crate) layout: vk::PipelineLayout,
    /// The debug name of the pipeline.
    pub(crate) name: &'a str,
}

/// The graphics pipeline `desc` describes, created through `cache` (on `device`, the cache's);
/// every handle `desc` names must be live.
pub(crate) fn create_graphics_pipeline(
    device: &Arc<Device>,
    cache: &PipelineCache,
    desc: &GraphicsPipelineDesc,
) -> Result<Owned<vk::Pipeline>> {
    // Each constant's 4 bytes at its index's offset in the stage's data.
    let constants: Vec<(Vec<vk::SpecializationMapEntry>, Vec<u32>)> = desc
        .stages
        .iter()
        .map(|stage| {
            let entries = (0u32..)
                .zip(stage.constants)
                .map(|(slot, &(id, _))| vk::SpecializationMapEntry {
                    constant_id: id,
                    offset: slot * 4,
                    size: 4,
                })
                .collect();
            let data = stage.constants.iter().map(|&(_, value)| value).collect();
            (entries, data)
        })
        .collect();
    let specializations: Vec<_> = constants
        .iter()
        .map(|(entries, data)| {
            vk::SpecializationInfo::default()
                .map_entries(entries)
                .data(bytemuck::cast_slice(data))
        })
        .collect();
    let stages: Vec<_> = desc
        .stages
        .iter()
        .zip(&specializations)
        .map(|(stage, specialization)| {
            vk::PipelineShaderStageCreateInfo::default()
                .stage(stage.stage)
                .module(stage.module)
                .name(c"main")
                .specialization_info(specialization)
        })
        .collect();
    let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
        .vertex_binding_descriptions(desc.vertex_bindings)
        .vertex_attribute_descriptions(desc.vertex_attributes);
    let input_assembly =
        vk::PipelineInputAssemblyStateCreateInfo::default().topology(desc.topology);
    let viewport = vk::PipelineViewportStateCreateInfo::default()
        .viewport_count(1)
        .scissor_count(1);
    let raster = vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .line_width(1.0);
    let multisample =
        vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(desc.samples);
    let depth_stencil = vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(desc.depth.test)
        .depth_write_enable(desc.depth.write)
        .depth_compare_op(desc.depth.compare)
        .stencil_test_enable(desc.stencil.test)
        .front(desc.stencil.ops)
        .back(desc.stencil.ops);
    let blend_attachments: Vec<_> = (0..desc.color_count)
        .map(|index| {
            let written = desc.written_color.is_none_or(|w| w == index);
            vk::PipelineColorBlendAttachmentState::default().color_write_mask(if written {
                vk::ColorComponentFlags::RGBA
            } else {
                vk::ColorComponentFlags::empty()
            })
        })
        .collect();
    let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachments);
    let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(desc.dynamic_states);
    let mut rendering = vk::PipelineRenderingCreateInfo::default();
    let mut info = vk::GraphicsPipelineCreateInfo::default()
        .stages(&stages)
        .vertex_input_state(&vertex_input)
        .input_assembly_state(&input_assembly)
        .viewport_state(&viewport)
        .rasterization_state(&raster)
        .multisample_state(&multisample)
        .depth_stencil_state(&depth_stencil)
        .color_blend_state(&blend)
        .dynamic_state(&dynamic)
        .layout(desc.layout);
    match desc.attachments {
        PipelineAttachments::RenderPass { pass, subpass } => {
            info = info.render_pass(pass).subpass(subpass);
        }
        PipelineAttachments::Dynamic {
            colors,
            depth,
            stencil,
        } => {
            rendering = rendering
                .color_attachment_formats(colors)
                .depth_attachment_format(depth)
                .stencil_attachment_format(stencil);
            info = info
                .render_pass(vk::RenderPass::null())
                .subpass(0)
                .push_next(&mut rendering);
        }
    }
    // SAFETY: the caller gives live handles; the create info points at locals and at `desc`,
    // which outlive the call.
    let pipeline = unsafe { cache.create_graphics(info) }?;
    Ok(Owned::new(device, pipeline, desc.name, destroy_pipeline))
}
