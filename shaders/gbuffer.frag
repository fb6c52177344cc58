#version 450
#extension GL_GOOGLE_include_directive : require
// G-buffer pass: what the lit pass shades at each pixel, written out in f32 so the host can evaluate
// the equation in f64 at exactly the same point: the eye-space position (w = 1 marks coverage) and the
// shading normal (renormalised, flipped on back faces, as lit.frag does) with the material index.
// Its vertex stage is lit.vert built with the same macros.
#define ILLUM_POSITION
#define ILLUM_FLAT_MATERIAL
#include "lighting.glsl"

layout(location = 0) out vec4 out_position;
layout(location = 1) out vec4 out_normal_material;

void main() {
    vec3 n = safe_normalize(v_normal);
    out_position = vec4(v_position, 1.0);
    out_normal_material = vec4(gl_FrontFacing ? n : -n, v_material[1].w);
}
