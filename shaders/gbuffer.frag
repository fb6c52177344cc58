#version 450
#extension GL_GOOGLE_include_directive : require
// G-buffer pass: what the lit pass shades at each pixel, written out in f32 so the host can evaluate
// the equation in f64 at exactly the same point: the eye-space position (w = 1 marks coverage) and the
// shading normal (renormalised, flipped on back faces, as lit.frag does) with the material index.
#include "lighting.glsl"

layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec3 v_front_color;
layout(location = 3) in vec3 v_back_color;

layout(location = 0) out vec4 out_position;
layout(location = 1) out vec4 out_normal_material;

void main() {
    vec3 n = safe_normalize(v_normal);
    out_position = vec4(v_position, 1.0);
    out_normal_material = vec4(gl_FrontFacing ? n : -n, float(draw.material));
}
