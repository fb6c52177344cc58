#version 450
#extension GL_GOOGLE_include_directive : require
// Tiled lit pass, fragment stage (docs/culling.md): the contract's equation per pixel over every
// directional light and the point/spot lights the culling pass kept for this pixel's tile. It runs
// after the depth pre-pass with depth compare EQUAL, so only visible fragments shade. The per-type
// functions and their order (directional, point, spot; index order within a type) are
// `illuminate`'s, so a tile that keeps every light shades bit for bit alike.
// The lights come from a texel-buffer view of the light buffer (lighting.glsl says why), the
// material's terms from lit.vert's flat copy; its vertex stage is lit.vert built with the same
// macros.
#define ILLUM_LIGHT_TEXELS
#define ILLUM_POSITION
#define ILLUM_FLAT_MATERIAL
layout(set = 1, binding = 1) uniform samplerBuffer light_texels;
#include "lighting.glsl"
#include "cull.glsl"

// The tile grid of this view: its viewport's offset in the attachment, its tiles across, and the
// entries of each tile's list. A uniform block rather than specialisation constants, so that one
// pipeline draws every image size and viewport (src/render/tiled/depth.rs writes it per frame).
layout(std140, set = 1, binding = 2) uniform TileGridBlock {
    ivec2 origin;
    uint tiles_x;
    uint list_capacity;
} tile_grid;

// Written by cull_lights.comp, per tile: the count n, then list_capacity entries, the first n of
// them the kept lights in increasing order; entry j is LightBuffer's light directional_count + j
// (the point lights, then the spot lights). n > list_capacity (0xffffffff): every point and
// spot light.
layout(set = 1, binding = 0) uniform usamplerBuffer tile_lists;

layout(location = 0) out vec4 out_color;

void main() {
    MaterialTerms m = flat_material();
    Surface s;
    s.p = real3(v_position);
    s.n = real3(fragment_normal(v_normal));
    real3 color = m.base;
    // As in `illuminate`, a zero normal needs no test (fragment_normal).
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
    // gl_FragCoord is in the attachment; the tiles are the view's (its pixel (0, 0) at origin).
    uvec2 tile = uvec2(gl_FragCoord.xy - vec2(tile_grid.origin)) / TILE_SIZE;
    int base = int((tile.y * tile_grid.tiles_x + tile.x) * (1u + tile_grid.list_capacity));
    uint n = texelFetch(tile_lists, base).r;
    uint positional = points + light_count(SPOT_COUNT, frame.spot_count);
    bool every = n > tile_grid.list_capacity;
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
    out_color = vec4(color, 1.0);
}
