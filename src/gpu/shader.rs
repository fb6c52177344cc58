//! The SPIR-V that build.rs compiled from `shaders/`, and shader modules made from it.

use std::sync::Arc;

use ash::vk;

use super::device::Device;
use super::handle::{destroy_shader_module, Owned};
use crate::error::vk_err;
use crate::Result;

include!(concat!(env!("OUT_DIR"), "/lit_modules.rs"));

/// Which build of lit.vert and lit.frag a pipeline runs: the stage interface of
/// `shaders/include/varyings.glsl`. On lavapipe every declared fragment input is set up per triangle
/// and every block read in a fragment stage is a per-lane gather, so each scene gets the interface
/// that carries exactly what its specialised code reads, with the draw's constants flat.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LitInterface {
    /// Gouraud: the vertex stage shades, the fragment stage reads the two colours.
    Gouraud,
    /// Per fragment: the normal, the material's terms as flat inputs, the eye-space point where
    /// `position`, and the first `flat_lights` lights of LightBuffer as flat inputs (at most
    /// [`MAX_FLAT_LIGHTS`]; 0 reads every light from LightBuffer per fragment).
    Fragment {
        /// The eye-space point is interpolated (a local viewer or a positional light).
        position: bool,
        /// Lights passed as flat inputs: all the scene's, or 0.
        flat_lights: u32,
    },
    /// Per fragment with no flat inputs: the normal, the eye-space point where `position`, and the
    /// scene's lights and material as the pipeline's specialisation constants
    /// (`src/render/baked.rs`; at most `BAKED_LIGHTS` lights).
    Baked {
        /// The eye-space point is interpolated.
        position: bool,
    },
    /// The bench's walk back: as `Fragment` with no flat lights, but the material read per
    /// fragment from MaterialBlock.
    MaterialPerFragment {
        /// The eye-space point is interpolated.
        position: bool,
    },
    /// The bench's walk back: the interface before flat inputs, every varying (point, normal and
    /// both colours) written and declared, material and lights read per fragment.
    EveryVarying,
    /// Per fragment, for a scene whose materials vary over the surface (maps, vertex colours):
    /// the point, the normal, the draw's material as flat inputs (`v_surface`), the two UV
    /// channels, the vertex colour where `color`, the tangent where `tangent` (a normal map), and
    /// the first `flat_lights` lights as flat inputs.
    Textured {
        /// The vertex colour is interpolated.
        color: bool,
        /// The tangent is interpolated.
        tangent: bool,
        /// Lights passed as flat inputs: all the scene's, or 0.
        flat_lights: u32,
    },
}

impl LitInterface {
    fn name(self) -> String {
        match self {
            LitInterface::Gouraud => "gouraud".to_string(),
            LitInterface::Fragment {
                position,
                flat_lights,
            } => format!("p{}_l{flat_lights}", u32::from(position)),
            LitInterface::MaterialPerFragment { position } => {
                format!("p{}_l0_ubo", u32::from(position))
            }
            LitInterface::Baked { position } => format!("p{}_baked", u32::from(position)),
            LitInterface::EveryVarying => "every".to_string(),
            LitInterface::Textured {
                color,
                tangent,
                flat_lights,
            } => format!("t{}{}_l{flat_lights}", u32::from(color), u32::from(tangent)),
        }
    }

    /// Whether this is a textured interface.
    pub fn is_textured(self) -> bool {
        matches!(self, LitInterface::Textured { .. })
    }

    fn module(self, suffix: &str) -> Result<&'static [u8]> {
        let name = format!("lit_{}{suffix}", self.name());
        LIT_MODULES
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, spirv)| *spirv)
            .ok_or(crate::Error::Internal(
                "build.rs builds lit.vert and lit.frag for every LitInterface",
            ))
    }

    /// SPIR-V of lit.vert for this interface.
    pub fn vertex(self) -> Result<&'static [u8]> {
        self.module(".vert")
    }

    /// SPIR-V of lit.vert for this interface, reading each instance's transforms from binding 2
    /// (`ILLUM_INSTANCED`).
    pub fn vertex_instanced(self) -> Result<&'static [u8]> {
        self.module("_inst.vert")
    }

    /// SPIR-V of lit.frag for this interface.
    pub fn fragment(self) -> Result<&'static [u8]> {
        #[cfg(feature = "testing")]
        if PLANTED_SPECULAR_EXPONENT.load(std::sync::atomic::Ordering::Relaxed) {
            if let Ok(planted) = self.module("_planted.frag") {
                return Ok(planted);
            }
        }
        self.module(".frag")
    }

    /// SPIR-V of lit.frag for this interface with the equation in float16 arithmetic, for devices
    /// with `shaderFloat16`; Gouraud's fragment stage does no arithmetic, so it is its f32 module.
    /// Textured interfaces have none (the fp16 variant is the bench's, for untextured scenes).
    pub fn fragment_fp16(self) -> Result<&'static [u8]> {
        match self {
            LitInterface::Gouraud => self.fragment(),
            LitInterface::Textured { .. } => Err(crate::Error::Internal(
                "no fp16 build of a textured interface",
            )),
            _ => self.module("_fp16.frag"),
        }
    }

    /// SPIR-V of lit.vert for this interface with the extra outputs' varyings (`ILLUM_AOV`,
    /// `shaders/include/aov.glsl`), read per vertex or, `instanced`, per instance. Built for
    /// Gouraud's, the per-fragment interfaces with the point and the textured ones: those the lit
    /// pass's specialisation picks for a scene with AOVs.
    pub fn aov_vertex(self, instanced: bool) -> Result<&'static [u8]> {
        self.module(if instanced {
            "_aov_inst.vert"
        } else {
            "_aov.vert"
        })
    }

    /// SPIR-V of lit.frag for this interface that also writes the extra outputs (`ILLUM_AOV`).
    pub fn aov_fragment(self) -> Result<&'static [u8]> {
        self.module("_aov.frag")
    }

    /// Every interface build.rs builds.
    pub fn all() -> Vec<LitInterface> {
        let mut all = vec![LitInterface::Gouraud, LitInterface::EveryVarying];
        for position in [false, true] {
            all.push(LitInterface::MaterialPerFragment { position });
            all.push(LitInterface::Baked { position });
            all.extend(
                (0..=MAX_FLAT_LIGHTS).map(|flat_lights| LitInterface::Fragment {
                    position,
                    flat_lights,
                }),
            );
        }
        for color in [false, true] {
            for tangent in [false, true] {
                all.extend(
                    (0..=MAX_FLAT_LIGHTS).map(|flat_lights| LitInterface::Textured {
                        color,
                        tangent,
                        flat_lights,
                    }),
                );
            }
        }
        all
    }
}

#[cfg(feature = "testing")]
static PLANTED_SPECULAR_EXPONENT: std::sync::atomic::AtomicBool =
    std::sync::atomic::AtomicBool::new(false);

/// Test-only (feature `testing`): pipelines created from now on in this process run per-fragment
/// lit.frag modules with a planted fault, the specular exponent off by one (shininess + 1), built
/// by build.rs only under this feature; `false` goes back to the real modules. Renderers cache
/// pipelines, so switch before making one. The Gouraud (per-vertex), fp16 and culled stages keep
/// their real code. For the test that `illum check` catches a wrong shader.
#[cfg(feature = "testing")]
pub fn plant_specular_exponent_error(on: bool) {
    PLANTED_SPECULAR_EXPONENT.store(on, std::sync::atomic::Ordering::Relaxed);
}

/// Lights a device can take as flat inputs, at most [`MAX_FLAT_LIGHTS`]: the per-fragment
/// interface's last location is `FIRST_LIGHT_LOCATION + 4 N - 1`, and a stage has
/// `max_components / 4` locations (the smaller of `maxVertexOutputComponents` and
/// `maxFragmentInputComponents`; at least 64, so at least 2 lights).
pub fn flat_light_capacity(max_components: u32) -> u32 {
    flat_lights_from(max_components, FIRST_LIGHT_LOCATION)
}

/// [`flat_light_capacity`] for a textured interface, whose lights start after its surface
/// varyings.
pub fn textured_flat_light_capacity(max_components: u32) -> u32 {
    flat_lights_from(max_components, FIRST_TEXTURED_LIGHT_LOCATION)
}

/// [`flat_light_capacity`] for an interface with the extra outputs' varyings (`ILLUM_AOV`): one
/// location more after the lights (`v_ids`), two for a textured one (and `v_aov_uv`).
pub fn aov_flat_light_capacity(max_components: u32, textured: bool) -> u32 {
    if textured {
        flat_lights_from(max_components, FIRST_TEXTURED_LIGHT_LOCATION + 2)
    } else {
        flat_lights_from(max_components, FIRST_LIGHT_LOCATION + 1)
    }
}

/// varyings.glsl's first flat light location (`FIRST_LIGHT_LOCATION`), untextured and textured.
const FIRST_LIGHT_LOCATION: u32 = 7;
const FIRST_TEXTURED_LIGHT_LOCATION: u32 = 13;

fn flat_lights_from(max_components: u32, first: u32) -> u32 {
    // One slot per texel of the std140 Light.
    const LIGHT_SLOTS: u32 = crate::shading::constants::LIGHT_TEXELS;
    ((max_components / 4).saturating_sub(first) / LIGHT_SLOTS).min(MAX_FLAT_LIGHTS)
}

/// The vertex stage of the G-buffer and tiled passes (gbuffer.frag and lit_tiled.frag declare
/// this interface themselves): the point, the normal and the flat material, no flat lights.
pub const POSITION_AND_MATERIAL: LitInterface = LitInterface::Fragment {
    position: true,
    flat_lights: 0,
};

/// SPIR-V of glmark2's `light-advanced.vert` for Vulkan (`shaders/bench/glmark2.vert`; the bench).
pub const GLMARK2_VERT: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/glmark2.vert.spv"));
/// SPIR-V of glmark2's `light-advanced.frag` with its cat scene's constants
/// (`shaders/bench/glmark2.frag`; the bench).
pub const GLMARK2_FRAG: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/glmark2.frag.spv"));

/// SPIR-V of `shaders/bench/walk.frag` at `step` (1 to [`WALK_STEPS`]; the bench).
pub fn walk_frag(step: u32) -> Option<&'static [u8]> {
    let name = format!("walk_{step}.frag");
    LIT_MODULES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, spirv)| *spirv)
}

/// SPIR-V of the G-buffer pass's fragment stage (`shaders/gbuffer.frag`).
pub const GBUFFER_FRAG: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/gbuffer.frag.spv"));
/// SPIR-V of the G-buffer pass of a textured scene (`shaders/gbuffer.frag` with ILLUM_TEXTURED).
pub const GBUFFER_TEXTURED_FRAG: &[u8] =
    include_bytes!(concat!(env!("OUT_DIR"), "/gbuffer_textured.frag.spv"));

/// The vertex stage of a textured scene's G-buffer pass: every surface varying, no flat lights.
pub const TEXTURED_GBUFFER: LitInterface = LitInterface::Textured {
    color: true,
    tangent: true,
    flat_lights: 0,
};

/// SPIR-V of the tiled lit pass's fragment stage (`shaders/lit_tiled.frag`).
pub const LIT_TILED_FRAG: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/lit_tiled.frag.spv"));
/// SPIR-V of the light-culling compute pass (`shaders/cull_lights.comp`).
pub const CULL_LIGHTS_COMP: &[u8] =
    include_bytes!(concat!(env!("OUT_DIR"), "/cull_lights.comp.spv"));
/// SPIR-V of the `coverage` output's pass under MSAA (`shaders/coverage.comp`).
pub const COVERAGE_COMP: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/coverage.comp.spv"));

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

/// [`module`] with the fragment shader's one colour output moved to `location` (the attachment
/// illum writes in a scope with several; see [`super::output_location`]). Location 0 is the
/// SPIR-V as built.
pub(crate) fn module_writing(
    device: &Arc<Device>,
    spirv: &[u8],
    name: &str,
    location: u32,
) -> Result<Owned<vk::ShaderModule>> {
    if location == 0 {
        return module(device, spirv, name);
    }
    let words = ash::util::read_spv(&mut std::io::Cursor::new(spirv))
        .map_err(|_| crate::Error::Internal("embedded SPIR-V is not a whole number of words"))?;
    let words = super::output_location::with_output_location(&words, location)?;
    module(device, bytemuck::cast_slice(&words), name)
}

/// [`module`] with the outputs whose location fails `drawn` taken out of the fragment shader's
/// interface (an AOV build drawn with some of its outputs; see [`super::output_location`]).
pub(crate) fn module_drawing(
    device: &Arc<Device>,
    spirv: &[u8],
    name: &str,
    drawn: impl Fn(u32) -> bool,
) -> Result<Owned<vk::ShaderModule>> {
    let words = ash::util::read_spv(&mut std::io::Cursor::new(spirv))
        .map_err(|_| crate::Error::Internal("embedded SPIR-V is not a whole number of words"))?;
    let words = super::output_location::without_outputs(&words, drawn)?;
    module(device, bytemuck::cast_slice(&words), name)
}

/// Every lit fragment build a caller's target can draw with (the lit pass's, the tiled pass's),
/// for tests of what is done to them. The AOV builds are left out: they write several outputs and
/// draw only into illum's own targets.
#[cfg(test)]
pub(crate) fn lit_fragment_modules() -> Vec<(&'static [u8], &'static str)> {
    LIT_MODULES
        .iter()
        .filter(|(name, _)| {
            name.starts_with("lit_") && name.ends_with(".frag") && !name.contains("_aov")
        })
        .map(|&(name, spirv)| (spirv, name))
        .chain([(LIT_TILED_FRAG, "lit_tiled.frag")])
        .collect()
}
