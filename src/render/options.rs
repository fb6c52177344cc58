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
}

impl FrameOptions {
    /// The default frame on the colour target `color`.
    pub fn on(color: ColorTarget) -> FrameOptions {
        FrameOptions {
            color,
            ..FrameOptions::default()
        }
    }
}
