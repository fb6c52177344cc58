#version 450
#extension GL_GOOGLE_include_directive : require
// The bench's "walk 0: glmark2's shaders" (docs/performance.md): the work of the vertex stage of
// glmark2's `shading:shading=blinn-phong-inf` scene (glmark2 2023.01, light-advanced.vert), written
// for Vulkan against illum's vertex format and blocks: the eye-space normal, normalised per vertex,
// is its single output, and the position goes straight to clip space. glmark2 uploads the product
// of projection and model view as one matrix; illum keeps them apart (FrameBlock, DrawBlock), so
// this stage applies both.
#include "blocks.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;

layout(location = 1) out vec3 v_normal;

void main() {
    v_normal = normalize(draw.normal_matrix * in_normal);
    gl_Position = frame.projection * (draw.model_view * vec4(in_position, 1.0));
}
