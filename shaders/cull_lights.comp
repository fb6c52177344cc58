#version 450
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
// Error-bounded tiled light culling (docs/culling.md), in two stages. One workgroup per block of
// BLOCK_TILES x BLOCK_TILES tiles of 16x16 pixels, one invocation per tile:
//  1. each tile's depth bounds over its covered pixels (the depth pre-pass's image), and the block's;
//  2. the block stage: the eye-space volume of the block's frustum segment (box and sphere of its 8
//     corners, grown by a relative margin that covers f32 error); per light, a bound on its
//     contribution anywhere in it (0 when the spot cone misses, +inf when it may never be culled),
//     inflated to stay above the f64 bound; a histogram of bound / epsilon (8 bins per octave, each
//     summing ceil(b / epsilon * 2^20) in exact integer arithmetic) drops the longest run of bins
//     from the smallest whose sum is at most the block's share of the budget. The survivors form an
//     ordered list in shared memory;
//  3. the tile stage, per invocation: the same bound over its own tile's volume for each survivor,
//     and the same rule with what the block left of the budget, found in two passes over 17 groups
//     of 16 bins and then the 16 bins of one group (registers, not a per-tile histogram);
//  4. the tile's list of kept lights in index order, and its statistics.
// On a SIMD rasteriser like lavapipe both sides of every branch run and every loop runs at least
// once, so the tile stage loops over a compact list rather than over mask words.
// src/reference/culling.rs is the f64 statement of steps 2-3; src/render/cull_pass.rs the host side.
#include "cull.glsl"

const uint SIDE = BLOCK_TILES;
layout(local_size_x = SIDE, local_size_y = SIDE) in;
const uint THREADS = SIDE * SIDE;

// Lights whose block-stage bins are held, and the most block survivors listed; lights past it are
// never dropped by the block stage, and a block with more survivors keeps every light.
layout(constant_id = 0) const uint CAPACITY = 256;
// Words of the block's survivor mask: ceil(light count / 32).
layout(constant_id = 1) const uint WORDS = 1;

layout(set = 0, binding = 0) uniform sampler2D depth_image;
// The CullLight array (std430, 64 bytes a light) seen as four RGBA32F texels per light: a texel
// fetch gathers the 8 lanes of a SIMD invocation group at once, where a storage-buffer load indexed
// per lane costs a load per lane and component on lavapipe.
layout(set = 0, binding = 1) uniform samplerBuffer cull_light_texels;
layout(std430, set = 0, binding = 2) writeonly buffer TileListBlock {
    uint words[];
} tile_lists;
layout(std430, set = 0, binding = 3) writeonly buffer TileStatsBlock {
    TileStats tiles[];
} tile_stats;

layout(push_constant, std430) uniform CullPush {
    mat4 inverse_projection; // eye space from clip space, composed in f64
    uvec2 extent;            // image size in pixels
    uint tiles_x;
    uint light_count;
    float epsilon;           // the per-pixel budget, linear output units
    float clear_depth;       // background: no surface
    uint tiles_y;
    // Entries of a tile's list after its count word (the list buffer's size over the tile count,
    // so a push constant: the pipeline does not depend on the image size). A tile that keeps more
    // keeps every light: its count word is then EVERY_LIGHT.
    uint list_capacity;
} push;

// Relative margin on geometry (2^-12) and on bounds (2^-10); docs/culling.md says why they suffice.
const float GEOMETRY_MARGIN = 1.0 / 4096.0;
const float BOUND_MARGIN = 1.0 / 1024.0;
// Absolute margin on the range window (2^-16).
const float WINDOW_MARGIN = 1.0 / 65536.0;
// Added to every bound, so results that underflow in f32 still bound the exact value (2^-100).
const float BOUND_FLOOR = 7.888609052210118e-31;
// Depth bounds are widened by this many f32 steps before unprojecting.
const uint DEPTH_STEPS = 16u;
#define INF uintBitsToFloat(0x7f800000u)

// Histogram of b / epsilon: bin 0 below 2^-32, then 8 bins per octave up to 1 (bin 257).
const uint BINS = CULL_BINS; // shared.glsl: the host sizes shared memory with the same number
const uint GROUPS = 17u; // of 16 bins; the last holds bins 256 and 257
// Fixed point: epsilon is 2^20 units; a candidate costs ceil(b / epsilon * 2^20) <= 2^20 units, so
// CAPACITY <= 2048 held candidates sum to at most 2^31 and the uint sums are exact. Tile-stage sums
// saturate at 2^31 (above any budget) instead of wrapping.
const float UNITS = 1048576.0;
const uint BUDGET_UNITS = 1048576u;
const uint BLOCK_BUDGET_UNITS = BUDGET_UNITS >> BLOCK_SHARE_LOG2;
const uint SATURATED = 0x80000000u;

shared uint s_depth_min;
shared uint s_depth_max;
// Per held light its bin (or KEEP / ZERO) during the block stage, then the survivors' indices.
shared uint s_work[CAPACITY];
shared uint s_bins[BINS];
shared uint s_mask[WORDS];
shared uint s_cut;
shared uint s_dropped_units;
shared uint s_zero;
shared uint s_survivors;

const uint KEEP = 0xffffffffu;
const uint EVERY_LIGHT = 0xffffffffu; // a count word above any list capacity
const uint ZERO = 0xfffffffeu;

// The bin of r = b / epsilon in (0, 1]: the float's exponent and top 3 mantissa bits.
uint bin_of(float r) {
    if (r < 2.3283064365386963e-10) { // 2^-32
        return 0u;
    }
    return (floatBitsToUint(r) >> 20u) - (95u << 3u) + 1u; // 95: the biased exponent of 2^-32
}

// The upper edge of bin `cut - 1` as a bound (bin k >= 1 starts at 2^-32 * 2^((k - 1) / 8)), -1
// when cut is 0 (nothing but exact zeros dropped).
float tau_of(uint cut) {
    if (cut == 0u) {
        return -1.0;
    }
    return (cut == 1u ? 2.3283064365386963e-10 : uintBitsToFloat((cut - 1u + (95u << 3u)) << 20u))
        * push.epsilon;
}

struct Volume {
    vec3 lo;
    vec3 hi;
    vec3 centre;
    float radius;
    bool keep_all; // no trustworthy volume: keep every light
};

vec3 unproject(float x, float y, float z, out bool ok) {
    vec4 eye = push.inverse_projection * vec4(x, y, z, 1.0);
    vec3 p = eye.xyz / eye.w;
    ok = eye.w > 0.0 && !any(isinf(p)) && !any(isnan(p));
    return p;
}

// The frustum segment of pixels [p0, p1) between the depths with bit patterns lo_bits..hi_bits.
Volume volume_of(uvec2 p0, uvec2 p1, uint lo_bits, uint hi_bits) {
    Volume v;
    v.keep_all = false;
    v.lo = vec3(INF);
    v.hi = vec3(-INF);
    v.centre = vec3(0.0);
    v.radius = 0.0;
    float z0 = uintBitsToFloat(lo_bits > DEPTH_STEPS ? lo_bits - DEPTH_STEPS : 1u);
    float z1 = uintBitsToFloat(hi_bits + DEPTH_STEPS);
    vec2 ndc0 = 2.0 * vec2(p0) / vec2(push.extent) - 1.0;
    vec2 ndc1 = 2.0 * vec2(min(p1, push.extent)) / vec2(push.extent) - 1.0;
    vec3 corners[8];
    float scale = 0.0;
    [[unroll]] for (uint i = 0u; i < 8u; ++i) {
        bool ok;
        corners[i] = unproject((i & 1u) == 0u ? ndc0.x : ndc1.x,
                               (i & 2u) == 0u ? ndc0.y : ndc1.y,
                               (i & 4u) == 0u ? z0 : z1, ok);
        v.keep_all = v.keep_all || !ok;
        v.lo = min(v.lo, corners[i]);
        v.hi = max(v.hi, corners[i]);
        v.centre += corners[i];
        scale = max(scale, max(abs(corners[i].x), max(abs(corners[i].y), abs(corners[i].z))));
    }
    v.centre *= 0.125;
    [[unroll]] for (uint i = 0u; i < 8u; ++i) {
        v.radius = max(v.radius, distance(corners[i], v.centre));
    }
    float grow = scale * GEOMETRY_MARGIN;
    v.lo -= grow;
    v.hi += grow;
    v.radius += 2.0 * grow;
    v.keep_all = v.keep_all || isinf(v.radius) || isnan(v.radius);
    return v;
}

CullLight cull_light(uint i) {
    int at = int(i) * 4;
    vec4 t0 = texelFetch(cull_light_texels, at);
    vec4 t1 = texelFetch(cull_light_texels, at + 1);
    vec4 t2 = texelFetch(cull_light_texels, at + 2);
    vec4 t3 = texelFetch(cull_light_texels, at + 3);
    return CullLight(t0.xyz, t0.w, t1.xyz, t1.w, t2.xyz, t2.w, t3.x, t3.y, t3.z, t3.w);
}

// Light i's bound over v: INF (never culled), exactly 0 (the cone misses, or v lies beyond the
// light's range), or an inflated bound. Cutoffs of -2 mark point lights (no cone), ranges of 0
// unbounded lights.
float light_bound(uint i, Volume v) {
    CullLight light = cull_light(i);
    bool decays = !(light.attenuation.y == 0.0 && light.attenuation.z == 0.0);
    if (v.keep_all || !(decays || light.range > 0.0)) {
        return INF;
    }
    float spot = 1.0;
    bool miss = false;
    if (light.cos_cutoff > -1.5) {
        vec3 to_centre = v.centre - light.position;
        float l = length(to_centre);
        float t_max = 1.0;
        if (l > v.radius) {
            float cos_theta = dot(to_centre, light.direction) / l;
            float sin_theta = length(cross(to_centre, light.direction)) / l;
            float sin_alpha = v.radius / l;
            float cos_alpha = sqrt(max(1.0 - sin_alpha * sin_alpha, 0.0));
            bool through = sin_theta * cos_alpha <= cos_theta * sin_alpha && cos_theta >= 0.0;
            if (!through) {
                t_max = min(cos_theta * cos_alpha + sin_theta * sin_alpha, 1.0);
            }
        }
        t_max = min(t_max + GEOMETRY_MARGIN, 1.0);
        miss = t_max < light.cos_cutoff;
        // x^0 = 1 (OpenGL), and t_max > 0 here unless the cutoff is 90 degrees.
        spot = light.exponent == 0.0 ? 1.0 : (t_max > 0.0 ? pow(t_max, light.exponent) : 0.0);
    }
    vec3 outside = max(max(v.lo - light.position, light.position - v.hi), vec3(0.0));
    float d = max(length(outside), distance(light.position, v.centre) - v.radius);
    d = max(d, 0.0);
    vec3 k = light.attenuation;
    float att = 1.0 / (k.x + k.y * d + k.z * d * d);
    if (light.range > 0.0) {
        // The window clamp(1 - q^4, 0, 1) at the nearest distance. Only past the range and the
        // geometry margin is the light an exact zero; below it, 2^-16 more than the f32 window
        // covers its rounding where 1 - q^4 cancels (docs/culling.md).
        float q = d / light.range;
        float q2 = q * q;
        miss = miss || q > 1.0 + GEOMETRY_MARGIN;
        att *= min(max(1.0 - q2 * q2, 0.0) + WINDOW_MARGIN, 1.0);
    }
    float b = att * spot * light.intensity * (1.0 + BOUND_MARGIN) + BOUND_FLOOR;
    return miss ? 0.0 : b;
}

// A survivor's class over a tile: ZERO, KEEP (never dropped), or a candidate's bin << UNIT_BITS |
// its units.
const uint UNIT_BITS = 21u; // units <= 2^20
const uint CACHED = 128u;
uint classify(uint j, Volume own, float budget) {
    float b = light_bound(j, own);
    if (b == 0.0) {
        return ZERO;
    }
    if (!(b <= budget)) {
        return KEEP;
    }
    float r = b / push.epsilon;
    return (bin_of(r) << UNIT_BITS) | uint(ceil(r * UNITS));
}

void add_to_groups(inout uint groups[GROUPS], uint c) {
    if (c < ZERO) {
        uint group = c >> (UNIT_BITS + 4u);
        uint units = c & ((1u << UNIT_BITS) - 1u);
        [[unroll]] for (uint g = 0u; g < GROUPS; ++g) {
            groups[g] = min(groups[g] + (group == g ? units : 0u), SATURATED);
        }
    }
}

void add_to_bins(inout uint bins[16], uint whole, uint c) {
    if (c < ZERO) {
        uint bin = c >> UNIT_BITS;
        uint units = c & ((1u << UNIT_BITS) - 1u);
        [[unroll]] for (uint f = 0u; f < 16u; ++f) {
            bins[f] = min(bins[f] + (bin == whole * 16u + f ? units : 0u), SATURATED);
        }
    }
}

// Counts survivor j of class c, and lists it when kept.
void emit(uint c, uint j, uint cut, uint base, inout uint kept, inout uint zero) {
    if (c == ZERO) {
        zero += 1u;
    } else if (c == KEEP || (c >> UNIT_BITS) >= cut) {
        if (kept < push.list_capacity) {
            tile_lists.words[base + 1u + kept] = j;
        }
        kept += 1u;
    }
}

void main() {
    uint tid = gl_LocalInvocationIndex;
    uvec2 tile_xy = gl_WorkGroupID.xy * SIDE + gl_LocalInvocationID.xy;
    bool in_grid = tile_xy.x < push.tiles_x && tile_xy.y < push.tiles_y;
    if (tid == 0u) {
        s_depth_min = 0xffffffffu;
        s_depth_max = 0u;
        s_zero = 0u;
        s_survivors = 0u;
    }
    for (uint w = tid; w < WORDS; w += THREADS) {
        s_mask[w] = 0u;
    }
    for (uint k = tid; k < BINS; k += THREADS) {
        s_bins[k] = 0u;
    }
    barrier();

    // 1. Depth bounds. Depths are non-negative floats, whose bit patterns order like the values.
    uint lo_bits = 0xffffffffu;
    uint hi_bits = 0u;
    uvec2 p0 = tile_xy * TILE_SIZE;
    if (in_grid) {
        // textureGather reads a 2x2 footprint at once: the texels p and p + 1 around the
        // coordinate (p + 1) / extent. Past the image's edge the sampler clamps to the edge texels,
        // which belong to this (edge) tile, so the bounds stay exact.
        vec2 inverse_extent = 1.0 / vec2(push.extent);
        for (uint y = 0u; y < TILE_SIZE; y += 2u) {
            for (uint x = 0u; x < TILE_SIZE; x += 2u) {
                vec4 depths = textureGather(depth_image, vec2(p0 + uvec2(x + 1u, y + 1u)) * inverse_extent);
                [[unroll]] for (uint c = 0u; c < 4u; ++c) {
                    if (depths[c] != push.clear_depth) {
                        lo_bits = min(lo_bits, floatBitsToUint(depths[c]));
                        hi_bits = max(hi_bits, floatBitsToUint(depths[c]));
                    }
                }
            }
        }
    }
    bool tile_empty = hi_bits < lo_bits;
    if (!tile_empty) {
        atomicMin(s_depth_min, lo_bits);
        atomicMax(s_depth_max, hi_bits);
    }
    barrier();
    bool block_empty = s_depth_max < s_depth_min;

    // 2. The block stage. Every invocation computes the same volume, so no broadcast is needed.
    uint held = min(push.light_count, CAPACITY);
    float budget = push.epsilon * (1.0 - BOUND_MARGIN);
    if (!block_empty) {
        uvec2 b0 = gl_WorkGroupID.xy * (SIDE * TILE_SIZE);
        Volume block = volume_of(b0, b0 + SIDE * TILE_SIZE, s_depth_min, s_depth_max);
        for (uint i = tid; i < push.light_count; i += THREADS) {
            float b = light_bound(i, block);
            uint bin;
            if (b == 0.0) {
                atomicAdd(s_zero, 1u);
                bin = ZERO;
            } else if (b > budget || i >= held) {
                bin = KEEP; // can never be dropped, or past the held lights
            } else {
                float r = b / push.epsilon;
                bin = bin_of(r);
                // Rounded up, so the exact sum of the units bounds the sum of the f32 bounds.
                atomicAdd(s_bins[bin], uint(ceil(r * UNITS)));
            }
            if (i < held) {
                s_work[i] = bin;
            } else if (bin != ZERO) {
                atomicOr(s_mask[i / 32u], 1u << (i % 32u));
            }
        }
    }
    barrier();
    if (tid == 0u) {
        uint sum = 0u;
        uint cut = 0u;
        while (cut < BINS && sum + s_bins[cut] <= BLOCK_BUDGET_UNITS) {
            sum += s_bins[cut];
            cut += 1u;
        }
        s_cut = cut;
        s_dropped_units = sum;
    }
    barrier();
    uint block_cut = s_cut;
    if (!block_empty) {
        for (uint i = tid; i < held; i += THREADS) {
            uint bin = s_work[i];
            if (bin != ZERO && (bin == KEEP || bin >= block_cut)) {
                atomicOr(s_mask[i / 32u], 1u << (i % 32u));
            }
        }
    }
    barrier();
    // The survivors in index order (one invocation: a few dozen words). s_work's bins are dead.
    if (tid == 0u) {
        uint n = 0u;
        for (uint w = 0u; w < WORDS; ++w) {
            uint bits = s_mask[w];
            while (bits != 0u) {
                uint j = w * 32u + uint(findLSB(bits));
                bits &= bits - 1u;
                if (n < CAPACITY) {
                    s_work[n] = j;
                }
                n += 1u;
            }
        }
        s_survivors = n;
    }
    barrier();
    if (!in_grid) {
        return;
    }
    uint tile = tile_xy.y * push.tiles_x + tile_xy.x;
    uint base = tile * (1u + push.list_capacity);
    if (tile_empty) {
        tile_lists.words[base] = 0u;
        tile_stats.tiles[tile] = TileStats(0u, 0u, 0.0, -2.0);
        return;
    }
    uint survivors = s_survivors;
    if (survivors > CAPACITY) {
        // More survivors than the block can list: the whole block keeps every light.
        tile_lists.words[base] = EVERY_LIGHT;
        tile_stats.tiles[tile] = TileStats(push.light_count, 0u, 0.0, -1.0);
        return;
    }

    // 3. The tile stage, with what the block left of the budget. Each survivor's class (ZERO, KEEP
    // or bin and units) is computed once for the first CACHED survivors and kept in registers'
    // stead in a private array; past them it is computed again in each pass.
    Volume own = volume_of(p0, p0 + TILE_SIZE, lo_bits, hi_bits);
    uint remaining = BUDGET_UNITS - s_dropped_units;
    uint cache[CACHED];
    uint cached = min(survivors, CACHED);
    // Pass A: the candidates' units per group of 16 bins; the longest run of whole groups.
    uint groups[GROUPS];
    [[unroll]] for (uint g = 0u; g < GROUPS; ++g) {
        groups[g] = 0u;
    }
    for (uint k = 0u; k < cached; ++k) {
        uint c = classify(s_work[k], own, budget);
        cache[k] = c;
        add_to_groups(groups, c);
    }
    for (uint k = cached; k < survivors; ++k) {
        add_to_groups(groups, classify(s_work[k], own, budget));
    }
    uint dropped = 0u;
    uint whole = 0u; // groups below it are dropped whole
    bool open = true;
    [[unroll]] for (uint g = 0u; g < GROUPS; ++g) {
        if (open && dropped + groups[g] <= remaining) {
            dropped += groups[g];
            whole = g + 1u;
        } else {
            open = false;
        }
    }
    // Pass B: the 16 bins of the first group not dropped whole (nothing when every group went).
    uint bins[16];
    [[unroll]] for (uint f = 0u; f < 16u; ++f) {
        bins[f] = 0u;
    }
    for (uint k = 0u; k < cached; ++k) {
        add_to_bins(bins, whole, cache[k]);
    }
    for (uint k = cached; k < survivors; ++k) {
        add_to_bins(bins, whole, classify(s_work[k], own, budget));
    }
    uint cut = whole * 16u;
    open = whole < GROUPS;
    [[unroll]] for (uint f = 0u; f < 16u; ++f) {
        if (open && dropped + bins[f] <= remaining) {
            dropped += bins[f];
            cut = whole * 16u + f + 1u;
        } else {
            open = false;
        }
    }
    // 4. The kept lights in index order (the survivors are), and the statistics.
    uint kept = 0u;
    uint zero = s_zero;
    for (uint k = 0u; k < cached; ++k) {
        emit(cache[k], s_work[k], cut, base, kept, zero);
    }
    for (uint k = cached; k < survivors; ++k) {
        emit(classify(s_work[k], own, budget), s_work[k], cut, base, kept, zero);
    }
    float dropped_bound = float(s_dropped_units + dropped) / UNITS * push.epsilon;
    if (kept > push.list_capacity) {
        tile_lists.words[base] = EVERY_LIGHT;
        tile_stats.tiles[tile] = TileStats(push.light_count, 0u, 0.0, -1.0);
    } else {
        tile_lists.words[base] = kept;
        tile_stats.tiles[tile] = TileStats(kept, zero, dropped_bound, tau_of(min(cut, BINS)));
    }
}
