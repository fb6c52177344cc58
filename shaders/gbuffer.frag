#version 450
#extension GL_GOOGLE_include_directive : require
// G-buffer pass: what the lit pass shades at each pixel, written out in f32 so the host can evaluate
// the equation in f64 at exactly the same point: the eye-space position (w = 1 marks coverage) and the
// shading normal (renormalised, flipped on back faces, as lit.frag does) with the material index.
// Built with ILLUM_TEXTURED (gbuffer_textured.frag.spv) it also writes what a textured material
// reads: the two UV channels, the vertex colour and the eye-space tangent, and the normal before
// the normal map (the reference maps it itself); it discards where the lit pass's alpha test does.
// Its vertex stage is lit.vert built with the same macros.
#ifndef ILLUM_TEXTURED
#define ILLUM_FLAT_MATERIAL
#endif
#define ILLUM_POSITION
#include "lighting.glsl"

layout(location = 0) out vec4 out_position;
layout(location = 1) out vec4 out_normal_material;
#ifdef ILLUM_TEXTURED
layout(location = 2) out vec4 out_uv;
layout(location = 3) out vec4 out_color;
layout(location = 4) out vec4 out_tangent;
#endif

void main() {
    vec3 n = safe_normalize(v_normal);
    out_position = vec4(v_position, 1.0);
#ifdef ILLUM_TEXTURED
    // w = 2 marks a back face: the reference flips the whole tangent frame there, as lit.frag does.
    out_position.w = gl_FrontFacing ? 1.0 : 2.0;
    alpha_test(base_texel());
    out_normal_material = vec4(gl_FrontFacing ? n : -n, v_surface[5].y);
    out_uv = v_uv;
    out_color = vertex_color();
    out_tangent = v_tangent;
#else
    out_normal_material = vec4(gl_FrontFacing ? n : -n, v_material[1].w);
#endif
}
