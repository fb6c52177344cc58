// Tiled light culling: what cull_lights.comp and the lit pass share. The Rust mirror is
// src/render/cull_pass.rs (CullLightStd430, TileStats, CullPush), checked by reflection in
// tests/cull_layout.rs.
#ifndef ILLUM_CULL_GLSL
#define ILLUM_CULL_GLSL

// Tile edge in pixels (reference::culling::TILE_SIZE).
#define TILE_SIZE 16u

// A point or spot light as the culling pass reads it (eye space). Bit j of a tile's mask is the
// j-th non-directional light of the scene.
struct CullLight {
    vec3 position;
    float intensity;   // max over channels of c_ch * max over materials (k_d,ch + k_s,ch), rounded up
    vec3 direction;    // unit, the way the light travels
    float cos_cutoff;  // spot cone cosine; -2 for no cone
    vec3 attenuation;  // k_c, k_l, k_q
    float exponent;    // spot cosine exponent
};

struct TileStats {
    uint kept;           // lights whose bit is set
    uint zero;           // lights that cannot reach the tile (spot cone misses it)
    float dropped_bound; // f32 sum of the dropped lights' (inflated) bounds
    float tau;           // the threshold: bounds at most tau were dropped (-1: none, -2: empty tile)
};

#endif
