#version 450
#extension GL_GOOGLE_include_directive : require
// Tiled lit pass, fragment stage (docs/culling.md): the contract's equation per pixel over every
// directional light and the point/spot lights the culling pass kept for this pixel's tile. It runs
// after the depth pre-pass with depth compare EQUAL, so only visible fragments shade. The per-type
// functions and their order (directional, point, spot; index order within a type) are
// `illuminate`'s, so a tile that keeps every light shades bit for bit alike.
// The lights come from a texel-buffer view of the light buffer (lighting.glsl says why).
#define ILLUM_LIGHT_TEXELS
layout(set = 1, binding = 1) uniform samplerBuffer light_texels;
#include "lighting.glsl"
#include "cull.glsl"

// The tile grid, and the entries of each tile's list.
layout(constant_id = 20) const uint TILES_X = 1u;
layout(constant_id = 21) const uint LIST_CAPACITY = 1u;

// Written by cull_lights.comp, per tile: the count n, then LIST_CAPACITY entries, the first n of
// them the kept lights in increasing order; entry j is LightBuffer's light directional_count + j
// (the point lights, then the spot lights). n > LIST_CAPACITY (0xffffffff): every point and spot light.
layout(set = 1, binding = 0) uniform usamplerBuffer tile_lists;

layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec3 v_front_color;
layout(location = 3) in vec3 v_back_color;

layout(location = 0) out vec4 out_color;

void main() {
    // Never taken (a culled frame is per-fragment: `tiled::applies`); the spec constant folds it
    // away. It keeps lit.vert's Gouraud outputs in this stage's interface, which a device without
    // maintenance4 (an engine's) requires of every output the vertex stage writes.
    if (VERTEX_RATE) {
        out_color = vec4(gl_FrontFacing ? v_front_color : v_back_color, 1.0);
        return;
    }
    vec3 unit_normal = safe_normalize(v_normal);
    Material m = material_block.materials[draw.material];
    Surface s;
    s.p = real3(v_position);
    s.n = real3(gl_FrontFacing ? unit_normal : -unit_normal);
    real3 color = real3(m.ambient) * real3(frame.global_ambient);
    if (HAS_EMISSION) {
        color += real3(m.emission);
    }
    if (dot(s.n, s.n) != real(0.0)) {
        s.e = LOCAL_VIEWER ? safe_normalize(-s.p) : real3(0.0, 0.0, 1.0);
        uint directional = light_count(DIRECTIONAL_COUNT, frame.directional_count);
        // List entries [0, points) are point lights, [points, points + spots) spot lights.
        uint points = light_count(POINT_COUNT, frame.point_count);
        // As in `illuminate`: one light is straight-line code (a constant buffer offset).
        if (DIRECTIONAL_COUNT == 1u) {
            color += shade_directional(s, m, 0u);
        } else {
            for (uint i = 0u; i < directional; ++i) {
                color += shade_directional(s, m, i);
            }
        }
        uvec2 tile = uvec2(gl_FragCoord.xy) / TILE_SIZE;
        int base = int((tile.y * TILES_X + tile.x) * (1u + LIST_CAPACITY));
        uint n = texelFetch(tile_lists, base).r;
        uint positional = points + light_count(SPOT_COUNT, frame.spot_count);
        bool every = n > LIST_CAPACITY;
        n = every ? positional : n;
        // One loop over both types, each light through shade_spot's code with a point light's
        // cone removed (which computes shade_point's value bit for bit), written do-while: a SIMD
        // rasteriser runs every loop body at least once and evaluates both sides of a branch, so
        // this costs max(n, 1) light evaluations where split loops cost several more.
        if (n > 0u) {
            uint k = 0u;
            do {
                uint j = every ? k : texelFetch(tile_lists, base + 1 + int(k)).r;
                color += shade_positional(s, m, directional + j, j >= points);
                k += 1u;
            } while (k < n);
        }
    }
    out_color = vec4(color, 1.0);
}
