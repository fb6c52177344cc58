#version 450
#extension GL_GOOGLE_include_directive : require
// Tiled lit pass, fragment stage (docs/culling.md): the contract's equation per pixel over every
// directional light and the point/spot lights the culling pass kept for this pixel's tile. It runs
// after the depth pre-pass with depth compare EQUAL, so only visible fragments shade. The per-type
// functions and their order (directional, point, spot; index order within a type) are
// `illuminate`'s, so a tile that keeps every light shades bit for bit alike.
#include "lighting.glsl"
#include "cull.glsl"

// The tile grid.
layout(constant_id = 20) const uint TILES_X = 1u;
layout(constant_id = 21) const uint MASK_WORDS = 1u;

// Written by cull_lights.comp, per tile: OCCUPANCY words (bit w: mask word w is not zero), then
// MASK_WORDS mask words; bit j of the mask is LightBuffer's light directional_count + j (the point
// lights, then the spot lights).
const uint OCCUPANCY = (MASK_WORDS + 31u) / 32u;
layout(std430, set = 1, binding = 0) readonly buffer TileMaskBlock {
    uint words[];
} tile_masks;

layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec3 v_front_color;
layout(location = 3) in vec3 v_back_color;

layout(location = 0) out vec4 out_color;

void main() {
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
        uint first_spot = directional + light_count(POINT_COUNT, frame.point_count);
        for (uint i = 0u; i < directional; ++i) {
            color += shade_directional(s, m, i);
        }
        uvec2 tile = uvec2(gl_FragCoord.xy) / TILE_SIZE;
        uint base = (tile.y * TILES_X + tile.x) * (OCCUPANCY + MASK_WORDS);
        for (uint o = 0u; o < OCCUPANCY; ++o) {
            uint occupied = tile_masks.words[base + o];
            while (occupied != 0u) {
                uint w = o * 32u + uint(findLSB(occupied));
                occupied &= occupied - 1u;
                uint bits = tile_masks.words[base + OCCUPANCY + w];
                while (bits != 0u) {
                    uint i = directional + w * 32u + uint(findLSB(bits));
                    bits &= bits - 1u;
                    color += i < first_spot ? shade_point(s, m, i) : shade_spot(s, m, i);
                }
            }
        }
    }
    out_color = vec4(color, 1.0);
}
