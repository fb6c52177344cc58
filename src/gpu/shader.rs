//! The SPIR-V that build.rs compiled from `shaders/`, and shader modules made from it.

use std::sync::Arc;

use ash::vk;

use super::device::Device;
use super::handle::{destroy_shader_module, Owned};
use crate::error::vk_err;
use crate::Result;

/// SPIR-V of the lit pass's vertex stage (`shaders/lit.vert`).
pub const LIT_VERT: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/lit.vert.spv"));
/// SPIR-V of the lit pass's fragment stage (`shaders/lit.frag`).
pub const LIT_FRAG: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/lit.frag.spv"));

/// SPIR-V of the lit pass's fragment stage with the equation in float16 arithmetic (`lit.frag`
/// built with `ILLUM_FP16`), for devices with `shaderFloat16`.
pub const LIT_FP16_FRAG: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/lit_fp16.frag.spv"));
/// SPIR-V of the G-buffer pass's fragment stage (`shaders/gbuffer.frag`).
pub const GBUFFER_FRAG: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/gbuffer.frag.spv"));

/// SPIR-V of the tiled lit pass's fragment stage (`shaders/lit_tiled.frag`).
pub const LIT_TILED_FRAG: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/lit_tiled.frag.spv"));
/// SPIR-V of the light-culling compute pass (`shaders/cull_lights.comp`).
pub const CULL_LIGHTS_COMP: &[u8] =
    include_bytes!(concat!(env!("OUT_DIR"), "/cull_lights.comp.spv"));

/// A shader module from SPIR-V bytes. Only needed until the pipelines using it are created.
pub(crate) fn module(
    device: &Arc<Device>,
    spirv: &[u8],
    name: &str,
) -> Result<Owned<vk::ShaderModule>> {
    // read_spv copies into u32 words, so the byte slice's alignment does not matter.
    let words = ash::util::read_spv(&mut std::io::Cursor::new(spirv))
        .map_err(|_| crate::Error::Internal("embedded SPIR-V is not a whole number of words"))?;
    let info = vk::ShaderModuleCreateInfo::default().code(&words);
    // SAFETY: `words` is SPIR-V produced by glslang at build time.
    let raw = unsafe { device.raw.create_shader_module(&info, None) }
        .map_err(vk_err("vkCreateShaderModule"))?;
    Ok(Owned::new(device, raw, name, destroy_shader_module))
}
