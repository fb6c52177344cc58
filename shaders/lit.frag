#version 450
#extension GL_GOOGLE_include_directive : require
#ifdef ILLUM_FP16
#extension GL_EXT_shader_explicit_arithmetic_types_float16 : require
#endif
// Lit pass, fragment stage: the contract's equation per pixel, or the interpolated Gouraud colour.
#include "lighting.glsl"

layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec3 v_front_color;
layout(location = 3) in vec3 v_back_color;

layout(location = 0) out vec4 out_color;

void main() {
    vec3 color;
    if (VERTEX_RATE) {
        color = gl_FrontFacing ? v_front_color : v_back_color;
    } else {
        // Renormalised after interpolation; drawn back faces are lit with the flipped normal.
        vec3 n = safe_normalize(v_normal);
        color = illuminate(v_position, gl_FrontFacing ? n : -n, material_block.materials[draw.material]);
    }
    out_color = vec4(color, 1.0);
}
