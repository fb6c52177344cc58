// The lit fragment stage's extra outputs (AOVs), in builds with ILLUM_AOV only: what was shaded at
// the fragment, written beside the colour by the same invocation of the same draw
// (src/render/aov.rs, docs/outputs.md). Every attachment is an integer format holding the values'
// bits, so that under MSAA the render pass's resolve takes one sample's value (sample 0, Vulkan's
// rule for integer formats) and never an average: an ID, a depth and a normal from one surface.
//
// Each output has a fixed location; a pipeline writes only those its scene asked for (the AOV_*
// specialisation constants), and its render pass gives the others VK_ATTACHMENT_UNUSED, so one
// build per stage interface serves every choice of outputs.
#ifndef ILLUM_AOV_GLSL
#define ILLUM_AOV_GLSL

// Which outputs are written (constant ids 48 to 52: src/render/aov.rs, AovTargets::constants).
layout(constant_id = 48) const bool AOV_DEPTH = false;
layout(constant_id = 49) const bool AOV_POSITION = false;
layout(constant_id = 50) const bool AOV_NORMAL = false;
layout(constant_id = 51) const bool AOV_UV = false;
layout(constant_id = 52) const bool AOV_IDS = false;

// Linear eye-space depth along -Z (R32_UINT).
layout(location = 1) out uint aov_depth;
// The eye-space point (RGBA32_UINT, w unused).
layout(location = 2) out uvec4 aov_position;
// The eye-space shading normal before any normal map, unit or zero, flipped on a back face
// (RGBA32_UINT, w unused).
layout(location = 3) out uvec4 aov_normal;
#ifdef ILLUM_TEXTURED
// The mesh's UV set 0, untransformed (RG32_UINT). Only textured builds have the mesh's UVs; a scene
// that asks for them is drawn textured (src/render/surface.rs).
layout(location = 4) out uvec2 aov_uv;
#endif
// The object's index in the scene plus 1, the material's plus 1 (RG32_UINT; 0 is background).
layout(location = 5) out uvec2 aov_ids;

void write_aovs(vec3 eye_point) {
    if (AOV_DEPTH) {
        aov_depth = floatBitsToUint(-eye_point.z);
    }
    if (AOV_POSITION) {
        aov_position = uvec4(floatBitsToUint(eye_point), 0u);
    }
    if (AOV_NORMAL) {
        vec3 n = safe_normalize(v_normal);
        aov_normal = uvec4(floatBitsToUint(gl_FrontFacing ? n : -n), 0u);
    }
#ifdef ILLUM_TEXTURED
    if (AOV_UV) {
        aov_uv = floatBitsToUint(v_aov_uv);
    }
#endif
    if (AOV_IDS) {
        aov_ids = v_ids;
    }
}

#endif
