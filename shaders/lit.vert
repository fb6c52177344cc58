#version 450
#extension GL_GOOGLE_include_directive : require
// Lit pass, vertex stage: eye-space position and normal for per-fragment shading, or the whole
// equation per vertex for rate = "vertex" (Gouraud).
#include "lighting.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;

layout(location = 0) out vec3 v_position;
layout(location = 1) out vec3 v_normal;
layout(location = 2) out vec3 v_front_color;
layout(location = 3) out vec3 v_back_color;

void main() {
    // The tiled frame draws the geometry twice (depth pre-pass, then the lit pass with depth compare
    // EQUAL), so both pipelines must compute bit-identical positions: `precise` forbids contracting
    // these products into FMAs differently per pipeline. (`invariant gl_Position` would say the same,
    // but validation layer 1.3.239's SPIR-V validator warns about Invariant on gl_PerVertex's member.)
    precise vec4 eye = draw.model_view * vec4(in_position, 1.0);
    vec3 n = safe_normalize(draw.normal_matrix * in_normal);
    v_position = eye.xyz;
    v_normal = n;
    v_front_color = vec3(0.0);
    v_back_color = vec3(0.0);
    if (VERTEX_RATE) {
        Material m = material_block.materials[draw.material];
        vec3 front = illuminate(eye.xyz, n, m);
        vec3 back = draw.two_sided != 0u ? illuminate(eye.xyz, -n, m) : front;
        if (CLAMP_VERTEX_COLOR) {
            front = clamp(front, 0.0, 1.0);
            back = clamp(back, 0.0, 1.0);
        }
        v_front_color = front;
        v_back_color = back;
    }
    precise vec4 clip = frame.projection * eye;
    gl_Position = clip;
}
