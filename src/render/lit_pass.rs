//! The lit pass's pipeline: descriptor layout (frame and material uniform blocks, the light storage
//! buffer), push constants for per-draw transforms, specialisation constants for what is fixed per
//! scene (see [`super::specialization`]), depth compare for the depth mode, and dynamic viewport,
//! scissor, cull mode and front face (mirrored objects flip the front face; culling is per object).
//! This file says what each pipeline is; `gpu::graphics_pipeline` assembles it and creates it
//! through the persisted [`PipelineCache`] that [`LitLayout`] owns.

use std::sync::Arc;

use ash::vk;

use super::aov::AovTargets;
use super::attachments::{Attachments, PassShape};
use super::baked::BakedConstants;
pub use super::color_target::ColorTarget;
use super::specialization::{LightFeatures, Specialization};
use super::uniforms::DrawPush;
use crate::gpu::descriptors;
use crate::gpu::device::Device;
use crate::gpu::graphics_pipeline::{
    create_graphics_pipeline, DepthState, GraphicsPipelineDesc, PipelineAttachments, ShaderStage,
    StencilState,
};
use crate::gpu::handle::Owned;
use crate::gpu::pipeline_cache::PipelineCache;
use crate::gpu::shader::{self, LitInterface};
use crate::scene::{DepthMode, Scene, ShadingRate};
use crate::Result;

/// Interleaved vertex: object-space position and normal.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct Vertex {
    pub(crate) position: [f32; 3],
    pub(crate) normal: [f32; 3],
}

/// A textured scene's second vertex stream (binding 1): the UV sets, the vertex colour and the
/// tangent, each its neutral value (0, white, 0) where the mesh has none.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct SurfaceVertex {
    pub(crate) uv0: [f32; 2],
    pub(crate) uv1: [f32; 2],
    pub(crate) color: [f32; 4],
    pub(crate) tangent: [f32; 4],
}

/// Which fragment stage a pipeline runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum FragmentStage {
    /// The lit pass (`lit.frag`, built for the scene's stage interface:
    /// [`Specialization::interface`]).
    Lit,
    /// The lit pass with the equation in float16 arithmetic (`lit.frag` built with `ILLUM_FP16`).
    LitFp16,
    /// The G-buffer pass (`gbuffer.frag`), two colour attachments.
    GBuffer,
    /// Shaders the bench substitutes for the lit pass's own ([`BenchShaders`]).
    Bench(BenchShaders),
}

/// Shaders `illum bench` substitutes for the lit pass's own, for the walk from glmark2's shaders
/// to the lit pass's, one difference at a time (docs/performance.md, "The per-pixel cost").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BenchShaders {
    /// glmark2's `light-advanced.{vert,frag}` transliterated (`shaders/bench/glmark2.*`): one
    /// varying, the light and material of glmark2's cat scene as constants.
    Glmark2,
    /// `shaders/bench/walk.frag` at this step (1 to [`shader::WALK_STEPS`]) after lit.vert's flat data
    /// for one directional light: glmark2's arithmetic on illum's data, then one guard of the
    /// contract more per step.
    Walk(u32),
    /// The scene's own lit.frag, its lights read per fragment from LightBuffer.
    BufferLights,
    /// As `BufferLights`, and the material read per fragment from MaterialBlock.
    MaterialPerFragment,
    /// As `MaterialPerFragment`, with every varying of the interface before flat inputs (point,
    /// normal and both colours) written and declared.
    EveryVarying,
}

/// What the pipeline is specialised on; equal keys can share a pipeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) struct PipelineKey {
    pub(crate) fragment: FragmentStage,
    pub(crate) color: ColorTarget,
    pub(crate) specialization: Specialization,
    pub(crate) depth: DepthMode,
    pub(crate) samples: u32,
    /// The scene's lights and material baked into the pipeline (`super::baked`), or `None`: flat
    /// inputs from the buffers.
    pub(crate) baked: Option<BakedConstants>,
    /// The vertex stage reads each instance's transforms from binding 2 (`super::instances`).
    pub(crate) instanced: bool,
    /// The extra outputs the fragment stage writes (`super::aov`); none for most scenes.
    pub(crate) aov: AovTargets,
}

impl PipelineKey {
    /// The pipeline that runs exactly what `scene` uses (see [`LightFeatures::of_scene`]).
    pub(crate) fn for_scene(
        scene: &Scene,
        fragment: FragmentStage,
        eight_bit: bool,
    ) -> PipelineKey {
        let vertex_rate =
            fragment != FragmentStage::GBuffer && scene.shading.rate == ShadingRate::Vertex;
        let mut specialization =
            Specialization::for_scene(scene, vertex_rate, vertex_rate && eight_bit);
        if fragment == FragmentStage::GBuffer {
            // Its vertex stage runs per fragment and its fragment stage lights nothing.
            specialization.lights = LightFeatures::NONE;
        }
        PipelineKey {
            fragment,
            color: ColorTarget::Float32,
            specialization,
            depth: scene.camera.depth,
            samples: scene.image.samples,
            baked: None,
            instanced: super::plan::instanced(scene),
            aov: match fragment {
                FragmentStage::Lit => AovTargets::for_scene(scene),
                _ => AovTargets::NONE,
            },
        }
    }

    /// The same key with every light path present and the counts read at run time.
    pub(crate) fn generic(mut self) -> PipelineKey {
        if self.fragment != FragmentStage::GBuffer {
            self.specialization.lights = LightFeatures::GENERIC;
        }
        self
    }
}

/// Depth clear value and compare op: reversed-Z clears to 0 and keeps the greater depth.
pub(crate) fn depth_convention(depth: DepthMode) -> (f32, vk::CompareOp) {
    match depth {
        DepthMode::Reversed => (0.0, vk::CompareOp::GREATER),
        DepthMode::Standard => (1.0, vk::CompareOp::LESS),
    }
}

/// Descriptor types of set 0's bindings, by binding: `FrameBlock`, `LightBuffer`, `MaterialBlock`.
pub(crate) const BINDINGS: [vk::DescriptorType; 3] = [
    vk::DescriptorType::UNIFORM_BUFFER,
    vk::DescriptorType::STORAGE_BUFFER,
    vk::DescriptorType::UNIFORM_BUFFER,
];

/// Descriptor-set and pipeline layouts and the pipeline cache, shared by every specialisation.
pub(crate) struct LitLayout {
    pub(crate) pipeline_layout: Owned<vk::PipelineLayout>,
    /// A textured pipeline's: set 0, an empty set 1 (the culled frame's tile set elsewhere), and
    /// the material set at `MATERIAL_SET`.
    pub(crate) textured_layout: Owned<vk::PipelineLayout>,
    pub(crate) set_layout: Owned<vk::DescriptorSetLayout>,
    /// A material's surface block and maps (`super::textures::MATERIAL_BINDINGS`).
    pub(crate) material_set_layout: Owned<vk::DescriptorSetLayout>,
    _empty_set_layout: Owned<vk::DescriptorSetLayout>,
    pub(crate) cache: PipelineCache,
}

impl LitLayout {
    /// Layouts, and the pipeline cache where the device says (`ILLUM_PIPELINE_CACHE`'s location for
    /// illum's own device, see [`CacheLocation::from_env`](crate::gpu::pipeline_cache::CacheLocation::from_env); the engine's choice for a lent one).
    pub(crate) fn new(device: &Arc<Device>) -> Result<LitLayout> {
        let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        let set_layout = descriptors::set_layout(device, &BINDINGS, stages, "lit set layout")?;
        let pipeline_layout = descriptors::pipeline_layout(
            device,
            &[set_layout.raw()],
            stages,
            size_of::<DrawPush>(),
            "lit pipeline layout",
        )?;
        let material_set_layout = descriptors::set_layout(
            device,
            &super::textures::MATERIAL_BINDINGS,
            stages,
            "material set layout",
        )?;
        let empty_set_layout = descriptors::set_layout(device, &[], stages, "empty set layout")?;
        let textured_layout = descriptors::pipeline_layout(
            device,
            &[
                set_layout.raw(),
                empty_set_layout.raw(),
                material_set_layout.raw(),
            ],
            stages,
            size_of::<DrawPush>(),
            "textured pipeline layout",
        )?;
        let cache = PipelineCache::new(device, &device.pipeline_cache)?;
        Ok(LitLayout {
            pipeline_layout,
            textured_layout,
            set_layout,
            material_set_layout,
            _empty_set_layout: empty_set_layout,
            cache,
        })
    }

    /// The pipeline layout of a plain pass drawn with `key`: the textured one for a textured key.
    pub(crate) fn for_key(&self, key: &PipelineKey) -> vk::PipelineLayout {
        if key.specialization.surface.textured {
            self.textured_layout.raw()
        } else {
            self.pipeline_layout.raw()
        }
    }
}

/// Builds the lit pipeline for `key` against the render pass `pass` describes.
pub(crate) fn create_pipeline_for(
    device: &Arc<Device>,
    layout: &LitLayout,
    target: &PassShape,
    key: &PipelineKey,
) -> Result<Owned<vk::Pipeline>> {
    create_pipeline_with(device, layout, layout.for_key(key), target, key, None)
}

/// The two pipelines of a tiled (culled) frame (`super::tiled`), besides the usual ones.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum TiledStage {
    /// No fragment stage, depth writes on: the depth pre-pass, before `Lit` (culled) or
    /// `EqualLit`, whose vertex stage it shares so that both compute the same positions.
    DepthPrePass { culled: bool },
    /// `lit_tiled.frag`, depth compare EQUAL and writes off, specialised on the tile grid and the
    /// tile lists' capacity (constants 20 and 21 of `lit_tiled.frag`).
    Lit { tiles_x: u32, list_capacity: u32 },
    /// `lit_tiled.frag` as in `Lit`, with the key's own depth test and writes: the lit pass of a
    /// caller's render pass (`Renderer::record`), whose depth attachment the pre-pass never saw.
    /// Its visible fragments are the pre-pass's (the nearest surface, at the same depth), so
    /// their tiles' lists hold; hidden ones may use another depth's list and are overwritten.
    LitTested { tiles_x: u32, list_capacity: u32 },
    /// The scene's own fragment stage with depth compare EQUAL and writes off: after a depth
    /// pre-pass, every visible fragment shades once and every light is evaluated.
    EqualLit,
}

/// Builds a pipeline for `key` with `pipeline_layout` (the lit layout's, or one whose set 0 and push
/// range are the same) through the lit layout's pipeline cache: the lit pipeline, or with `tiled`
/// one of the tiled frame's.
pub(crate) fn create_pipeline_with(
    device: &Arc<Device>,
    layout: &LitLayout,
    pipeline_layout: vk::PipelineLayout,
    target: &PassShape,
    key: &PipelineKey,
    tiled: Option<TiledStage>,
) -> Result<Owned<vk::Pipeline>> {
    let (vert, frag, vertex_interface) = stage_modules(device, key, tiled)?;
    let vert = match (key.instanced, vertex_interface) {
        // An AOV build's vertex module is already the one for its draws (`stage_modules`).
        _ if key.aov.any() => vert,
        (true, Some(interface)) if tiled.is_none() => interface.vertex_instanced()?,
        (true, _) => {
            return Err(crate::Error::Internal(
                "instanced draws are the single lit pass's, with a lit.vert build",
            ))
        }
        (false, _) => vert,
    };
    let vert = shader::module(device, vert, "lit.vert")?;
    // In a scope with several colour attachments the fragment output moves to illum's.
    let (color_count, written_color) = match target.attachments {
        Attachments::Dynamic { colors, .. } => (colors.formats().len(), Some(colors.illum())),
        Attachments::RenderPass(_) => (target.color_count, None),
    };
    let location = written_color.unwrap_or(0) as u32;
    let frag = frag
        .map(|(spirv, name)| {
            if key.aov.any() {
                // Only the outputs drawn stay in the interface (the others have no attachment).
                let drawn =
                    |at: u32| at == 0 || key.aov.slots().any(|s| s.location() == at as usize);
                shader::module_drawing(device, spirv, name, drawn)
            } else {
                shader::module_writing(device, spirv, name, location)
            }
        })
        .transpose()?;
    let mut constants = key.specialization.constants().to_vec();
    if key.specialization.surface.textured {
        constants.extend(key.specialization.surface.constants());
    }
    if let Some(baked) = &key.baked {
        constants.extend(baked.constants());
    }
    if key.aov.any() {
        constants.extend(key.aov.constants(key.samples));
    }
    if let Some(
        TiledStage::Lit {
            tiles_x,
            list_capacity,
        }
        | TiledStage::LitTested {
            tiles_x,
            list_capacity,
        },
    ) = tiled
    {
        constants.extend([(20, tiles_x), (21, list_capacity)]);
    }
    let mut stages = vec![ShaderStage {
        stage: vk::ShaderStageFlags::VERTEX,
        module: vert.raw(),
        constants: &constants,
    }];
    if let Some(frag) = &frag {
        stages.push(ShaderStage {
            stage: vk::ShaderStageFlags::FRAGMENT,
            module: frag.raw(),
            constants: &constants,
        });
    }
    let (mut bindings, mut attributes) = vertex_input(vertex_interface);
    if key.instanced {
        instance_input(&mut bindings, &mut attributes);
    }
    // The tiled lit pass shades exactly the fragments the pre-pass kept (lit.vert's gl_Position
    // products are `precise`, so both passes compute the same depth).
    let (compare, write) = match tiled {
        Some(TiledStage::Lit { .. } | TiledStage::EqualLit) => (vk::CompareOp::EQUAL, false),
        _ => (
            target
                .depth_compare
                .unwrap_or(depth_convention(key.depth).1),
            true,
        ),
    };
    // With EQUAL every fragment at the pre-pass's depth passes, where the single pass keeps the
    // first one drawn at equal depth: the stencil, cleared to 0, lets a fragment through only while
    // it is 0 and then increments it, so the first fragment per pixel wins again.
    let first_only = vk::StencilOpState::default()
        .fail_op(vk::StencilOp::KEEP)
        .pass_op(vk::StencilOp::INCREMENT_AND_CLAMP)
        .depth_fail_op(vk::StencilOp::KEEP)
        .compare_op(vk::CompareOp::EQUAL)
        .compare_mask(0xff)
        .write_mask(0xff)
        .reference(0);
    let dynamic_colors;
    let attachments = match target.attachments {
        Attachments::RenderPass(pass) => PipelineAttachments::RenderPass { pass, subpass: 0 },
        Attachments::Dynamic {
            colors,
            depth,
            stencil,
        } => {
            dynamic_colors = colors;
            PipelineAttachments::Dynamic {
                colors: dynamic_colors.formats(),
                depth,
                stencil,
            }
        }
    };
    let name = format!("lit pipeline {key:?} {tiled:?}");
    let desc = GraphicsPipelineDesc {
        stages: &stages,
        vertex_bindings: &bindings,
        vertex_attributes: &attributes,
        topology: vk::PrimitiveTopology::TRIANGLE_LIST,
        samples: target.samples,
        depth: DepthState {
            test: true,
            write,
            compare,
        },
        stencil: StencilState {
            test: target.first_drawn_stencil,
            ops: first_only,
        },
        color_count: if frag.is_some() { color_count } else { 0 },
        written_color,
        dynamic_states: &[
            vk::DynamicState::VIEWPORT,
            vk::DynamicState::SCISSOR,
            vk::DynamicState::CULL_MODE,
            vk::DynamicState::FRONT_FACE,
        ],
        attachments,
        layout: pipeline_layout,
        name: &name,
    };
    create_graphics_pipeline(device, &layout.cache, &desc)
}

/// The vertex module and (none for a depth pre-pass) the fragment module of a pipeline, and the
/// interface the vertex module was built for (which decides its vertex inputs).
type StageModules = (
    &'static [u8],
    Option<(&'static [u8], &'static str)>,
    Option<LitInterface>,
);

/// Binding 2 of an instanced pipeline: per instance its model-view (locations 6 to 9) and normal
/// matrix (10 to 12), as `super::instances::InstanceData` lays them out.
fn instance_input(
    bindings: &mut Vec<vk::VertexInputBindingDescription>,
    attributes: &mut Vec<vk::VertexInputAttributeDescription>,
) {
    bindings.push(vk::VertexInputBindingDescription {
        binding: 2,
        stride: size_of::<super::instances::InstanceData>() as u32,
        input_rate: vk::VertexInputRate::INSTANCE,
    });
    for column in 0..4u32 {
        attributes.push(vk::VertexInputAttributeDescription {
            location: 6 + column,
            binding: 2,
            format: vk::Format::R32G32B32A32_SFLOAT,
            offset: 16 * column,
        });
    }
    for column in 0..3u32 {
        attributes.push(vk::VertexInputAttributeDescription {
            location: 10 + column,
            binding: 2,
            format: vk::Format::R32G32B32_SFLOAT,
            offset: 64 + 12 * column,
        });
    }
}

/// The vertex streams a vertex stage of `interface` reads: binding 0's position and normal, and
/// for a textured interface binding 1's UV sets, and the colour and tangent where it carries them.
fn vertex_input(
    interface: Option<LitInterface>,
) -> (
    Vec<vk::VertexInputBindingDescription>,
    Vec<vk::VertexInputAttributeDescription>,
) {
    let attribute = |location, binding, format, offset| vk::VertexInputAttributeDescription {
        location,
        binding,
        format,
        offset,
    };
    let mut bindings = vec![vk::VertexInputBindingDescription {
        binding: 0,
        stride: size_of::<Vertex>() as u32,
        input_rate: vk::VertexInputRate::VERTEX,
    }];
    let rgb = vk::Format::R32G32B32_SFLOAT;
    let mut attributes = vec![attribute(0, 0, rgb, 0), attribute(1, 0, rgb, 12)];
    if let Some(LitInterface::Textured { color, tangent, .. }) = interface {
        bindings.push(vk::VertexInputBindingDescription {
            binding: 1,
            stride: size_of::<SurfaceVertex>() as u32,
            input_rate: vk::VertexInputRate::VERTEX,
        });
        let rg = vk::Format::R32G32_SFLOAT;
        let rgba = vk::Format::R32G32B32A32_SFLOAT;
        attributes.push(attribute(2, 1, rg, 0));
        attributes.push(attribute(3, 1, rg, 8));
        if color {
            attributes.push(attribute(4, 1, rgba, 16));
        }
        if tangent {
            attributes.push(attribute(5, 1, rgba, 32));
        }
    }
    (bindings, attributes)
}

/// Which builds of the shaders a pipeline for `key` (and `tiled`) runs.
fn stage_modules(
    device: &Device,
    key: &PipelineKey,
    tiled: Option<TiledStage>,
) -> Result<StageModules> {
    let scene_interface = key
        .specialization
        .interface(device.info.max_stage_io_components);
    let position_and_material = Some(shader::POSITION_AND_MATERIAL);
    let tiled_vertex = shader::POSITION_AND_MATERIAL.vertex()?;
    if tiled.is_some() && key.specialization.surface.textured {
        return Err(crate::Error::Internal(
            "textured scenes are drawn by the single lit pass",
        ));
    }
    match tiled {
        Some(TiledStage::Lit { .. } | TiledStage::LitTested { .. }) => {
            return Ok((
                tiled_vertex,
                Some((shader::LIT_TILED_FRAG, "lit_tiled.frag")),
                position_and_material,
            ))
        }
        Some(TiledStage::DepthPrePass { culled: true }) => {
            return Ok((tiled_vertex, None, position_and_material))
        }
        Some(TiledStage::DepthPrePass { culled: false }) => {
            return Ok((scene_interface.vertex()?, None, Some(scene_interface)))
        }
        Some(TiledStage::EqualLit) | None => {}
    }
    let position = matches!(
        scene_interface,
        LitInterface::Fragment { position: true, .. }
    );
    let interface = |interface: LitInterface| -> Result<StageModules> {
        Ok((
            interface.vertex()?,
            Some((interface.fragment()?, "lit.frag")),
            Some(interface),
        ))
    };
    match key.fragment {
        FragmentStage::Lit if key.aov.any() => {
            if tiled.is_some() || key.baked.is_some() {
                return Err(crate::Error::Internal(
                    "extra outputs are drawn by the single lit pass, unbaked",
                ));
            }
            let aov = key
                .specialization
                .interface_for(device.info.max_stage_io_components, true);
            Ok((
                aov.aov_vertex(key.instanced)?,
                Some((aov.aov_fragment()?, "lit.frag (AOV)")),
                Some(aov),
            ))
        }
        FragmentStage::Lit if key.baked.is_some() => interface(LitInterface::Baked { position }),
        FragmentStage::Lit => interface(scene_interface),
        FragmentStage::LitFp16 => Ok((
            scene_interface.vertex()?,
            Some((scene_interface.fragment_fp16()?, "lit_fp16.frag")),
            Some(scene_interface),
        )),
        FragmentStage::GBuffer if key.specialization.surface.textured => Ok((
            shader::TEXTURED_GBUFFER.vertex()?,
            Some((shader::GBUFFER_TEXTURED_FRAG, "gbuffer_textured.frag")),
            Some(shader::TEXTURED_GBUFFER),
        )),
        FragmentStage::GBuffer => Ok((
            tiled_vertex,
            Some((shader::GBUFFER_FRAG, "gbuffer.frag")),
            position_and_material,
        )),
        FragmentStage::Bench(BenchShaders::Glmark2) => Ok((
            shader::GLMARK2_VERT,
            Some((shader::GLMARK2_FRAG, "glmark2.frag")),
            None,
        )),
        FragmentStage::Bench(BenchShaders::Walk(step)) => {
            let vertex = LitInterface::Fragment {
                position: false,
                flat_lights: 1,
            };
            let frag = shader::walk_frag(step).ok_or(crate::Error::Internal(
                "a walk step between 1 and WALK_STEPS",
            ))?;
            Ok((vertex.vertex()?, Some((frag, "walk.frag")), Some(vertex)))
        }
        FragmentStage::Bench(BenchShaders::BufferLights) => interface(LitInterface::Fragment {
            position,
            flat_lights: 0,
        }),
        FragmentStage::Bench(BenchShaders::MaterialPerFragment) => {
            interface(LitInterface::MaterialPerFragment { position })
        }
        FragmentStage::Bench(BenchShaders::EveryVarying) => interface(LitInterface::EveryVarying),
    }
}
