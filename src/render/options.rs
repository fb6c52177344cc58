//! How a headless frame is drawn: what [`super::Renderer::prepare_as`] is told beyond the scene and
//! its output format. One description instead of a constructor per combination; the combinations
//! the renderer does not draw are refused by name.

use super::lit_pass::{BenchShaders, ColorTarget};
use super::specialization::PipelineChoice;

/// The arithmetic of the lit pass's fragment stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Precision {
    /// f32, the renderer's arithmetic.
    #[default]
    F32,
    /// float16 (the bench's fp16 variant): the equation in half precision. Needs the device's
    /// `shaderFloat16` (see [`crate::gpu::DeviceInfo::shader_float16`]).
    F16,
}

/// The passes of a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FrameShape {
    /// The scene decides: the culled frame (a depth pre-pass, the culling compute pass, then the
    /// lit pass over each tile's kept lights; `docs/culling.md`) where it applies, else the single
    /// lit pass.
    #[default]
    Auto,
    /// A depth pre-pass, then the scene's own fragment stage with depth compare EQUAL, so each
    /// visible fragment is shaded once whatever the overdraw; no light is culled. Per-fragment,
    /// single-sample scenes only (`illum bench`'s `depth pre-pass` variants).
    PrePass,
    /// The single lit pass with the bench's substitute shaders (`illum bench`'s walk,
    /// docs/performance.md); only for the scenes [`super::bench_shaders_apply`] accepts.
    BenchShaders(BenchShaders),
}

/// Where a per-fragment pipeline takes the scene's lights and material from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Constants {
    /// Flat inputs, which the vertex stage reads from the buffers: one pipeline serves every scene
    /// of the same shape (light types and counts, features), so a batch of scenes, a moving camera
    /// or a live scene changes buffers, never pipelines.
    #[default]
    Inputs,
    /// Baked into the pipeline as specialisation constants where the scene allows it (per
    /// fragment, single pass, at most 4 lights, one material for every draw; else as `Inputs`):
    /// nothing per triangle or fragment to read, at the price of a pipeline per scene and camera.
    /// For a scene drawn as it is (`illum render`, `illum bench`).
    Baked,
}

/// How [`super::Renderer::prepare_as`] draws a scene. `FrameOptions::default()` is what
/// [`super::Renderer::prepare`] draws: f32, specialised, on the RGBA32F target, the scene's own
/// frame shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FrameOptions {
    /// The fragment stage's arithmetic. [`Precision::F16`] only with [`FrameShape::Auto`], and
    /// never culled (the fp16 stage has no tiled twin).
    pub precision: Precision,
    /// The pipeline specialised for the scene, or the generic one. [`PipelineChoice::Generic`]
    /// only with [`FrameShape::Auto`].
    pub pipeline: PipelineChoice,
    /// The colour target: [`ColorTarget::Unorm8`] (for `rgba8` output only) has the GPU quantise
    /// into an 8-bit target, which is cheaper to clear, write and read back; the image read back
    /// then holds k / 255.
    pub color: ColorTarget,
    /// The passes of the frame.
    pub shape: FrameShape,
    /// Flat inputs or baked constants (only the single per-fragment pass bakes).
    pub constants: Constants,
}

impl FrameOptions {
    /// The frame `illum render` draws for output in `format`: the cheapest colour target within
    /// the contract ([`ColorTarget::for_output`]) and the scene's constants baked.
    pub fn for_one_scene(format: crate::scene::OutputFormat) -> FrameOptions {
        FrameOptions {
            color: ColorTarget::for_output(format),
            constants: Constants::Baked,
            ..FrameOptions::default()
        }
    }

    /// The default frame on the colour target `color`.
    pub fn on(color: ColorTarget) -> FrameOptions {
        FrameOptions {
            color,
            ..FrameOptions::default()
        }
    }
}
