// Tiled light culling: what cull_lights.comp and the lit pass share. The Rust mirror is
// src/render/cull_pass.rs (CullLightStd430, TileStats, CullPush), checked by reflection in
// tests/cull_layout.rs.
#ifndef ILLUM_CULL_GLSL
#define ILLUM_CULL_GLSL

// TILE_SIZE (pixels), BLOCK_TILES (the culling pass bounds every light over a block of
// BLOCK_TILES x BLOCK_TILES tiles first, and only the block's survivors over each tile) and
// BLOCK_SHARE_LOG2 (the block stage may drop lights worth up to 2^-BLOCK_SHARE_LOG2 of epsilon, a
// power of two, so the block budget of 2^20 >> BLOCK_SHARE_LOG2 fixed-point units is exact) come
// from src/shading/constants.rs through the generated shared.glsl.
#include "shared.glsl"

// A point or spot light as the culling pass reads it (eye space). Light j of a tile's list is the
// j-th non-directional light of the scene.
struct CullLight {
    vec3 position;
    float intensity;   // max over channels of c_ch * max over materials (k_d,ch + k_s,ch), rounded up
    vec3 direction;    // unit, the way the light travels
    float cos_cutoff;  // spot cone cosine; -2 for no cone
    vec3 attenuation;  // k_c, k_l, k_q
    float exponent;    // spot cosine exponent
    float range;       // the light's range, rounded up (it adds exactly 0 beyond); 0: unbounded
    float _pad0;
    float _pad1;
    float _pad2;
};

struct TileStats {
    uint kept;           // lights in the tile's list (every cullable light when it overflowed)
    uint zero;           // lights that cannot reach the tile (spot cone misses it)
    float dropped_bound; // f32 sum of the dropped lights' (inflated) bounds
    float tau;           // the tile stage's threshold: bounds at most tau were dropped (-1: none, -2: empty tile)
};

#endif
