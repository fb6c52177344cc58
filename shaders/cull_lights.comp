#version 450
#extension GL_GOOGLE_include_directive : require
// Error-bounded tiled light culling (docs/culling.md). One workgroup per 16x16 tile:
//  1. the tile's depth bounds over its covered pixels (the depth pre-pass's image);
//  2. the eye-space volume of the tile's frustum segment between them: box and sphere of its 8
//     corners, grown by a relative margin that covers f32 error;
//  3. per light, a bound on its contribution anywhere in the volume (0 when the spot cone misses,
//     +inf when it may never be culled), inflated to stay above the f64 bound;
//  4. the threshold: candidate bounds (0 < b <= epsilon) go into a histogram of b / epsilon with 8
//     bins per octave, each bin summing ceil(b / epsilon * 2^20) in exact integer arithmetic; the
//     dropped bins are the longest run from the smallest whose sum is at most 2^20 (= epsilon);
//  5. a bit per light kept, and the tile's statistics.
// src/reference/culling.rs is the f64 statement of steps 2-4; src/render/cull_pass.rs the host side.
#include "cull.glsl"

// 8x8 invocations per 16x16 tile, 2x2 pixels each: on lavapipe a barrier's cost grows with the
// invocation count.
const uint SIDE = 8u;
layout(local_size_x = SIDE, local_size_y = SIDE) in;
const uint THREADS = SIDE * SIDE;

// Lights whose histogram bins are held for the final pass; lights past it are kept (never dropped).
layout(constant_id = 0) const uint CAPACITY = 256;
// Mask words per tile: ceil(light count / 32). Each tile's block starts with OCCUPANCY words, bit w
// set when mask word w is not zero, so fragments read only the words that hold kept lights.
layout(constant_id = 1) const uint WORDS = 1;
const uint OCCUPANCY = (WORDS + 31u) / 32u;
const uint BLOCK = OCCUPANCY + WORDS;

layout(set = 0, binding = 0) uniform sampler2D depth_image;
layout(std430, set = 0, binding = 1) readonly buffer CullLightBlock {
    CullLight lights[];
} cull_lights;
layout(std430, set = 0, binding = 2) writeonly buffer TileMaskBlock {
    uint words[];
} tile_masks;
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
    uint _pad0;
    uint _pad1;
} push;

// Relative margin on geometry (2^-12) and on bounds (2^-10); docs/culling.md says why they suffice.
const float GEOMETRY_MARGIN = 1.0 / 4096.0;
const float BOUND_MARGIN = 1.0 / 1024.0;
// Added to every bound, so results that underflow in f32 still bound the exact value (2^-100).
const float BOUND_FLOOR = 7.888609052210118e-31;
// Depth bounds are widened by this many f32 steps before unprojecting.
const uint DEPTH_STEPS = 16u;
#define INF uintBitsToFloat(0x7f800000u)

shared uint s_depth_min;
shared uint s_depth_max;
// Histogram of b / epsilon: bin 0 below 2^-32, then 8 bins per octave up to 1 (bin 257).
const uint BINS = 258u;
// Fixed point: epsilon is 2^20 units; a candidate costs ceil(b / epsilon * 2^20) <= 2^20 units, so
// 2048 held candidates sum to at most 2^31 and the uint sums are exact.
const float UNITS = 1048576.0;
const uint BUDGET_UNITS = 1048576u;

shared uint s_bin_of[CAPACITY]; // per held light: its bin, or KEEP / ZERO
shared uint s_bins[BINS];
shared uint s_cut;               // bins below it are dropped
shared uint s_dropped_units;
shared uint s_mask[WORDS];
shared uint s_occupancy[OCCUPANCY];
shared uint s_kept;
shared uint s_zero;

const uint KEEP = 0xffffffffu;
const uint ZERO = 0xfffffffeu;

// The bin of r = b / epsilon in (0, 1]: the float's exponent and top 3 mantissa bits.
uint bin_of(float r) {
    if (r < 2.3283064365386963e-10) { // 2^-32
        return 0u;
    }
    return (floatBitsToUint(r) >> 20u) - (95u << 3u) + 1u; // 95: the biased exponent of 2^-32
}

vec3 unproject(float x, float y, float z, out bool ok) {
    vec4 eye = push.inverse_projection * vec4(x, y, z, 1.0);
    vec3 p = eye.xyz / eye.w;
    ok = eye.w > 0.0 && !any(isinf(p)) && !any(isnan(p));
    return p;
}

void main() {
    uint tid = gl_LocalInvocationIndex;
    uint tile = gl_WorkGroupID.y * push.tiles_x + gl_WorkGroupID.x;
    if (tid == 0u) {
        s_depth_min = 0xffffffffu;
        s_depth_max = 0u;
        s_kept = 0u;
        s_zero = 0u;
    }
    for (uint w = tid; w < WORDS; w += THREADS) {
        s_mask[w] = 0u;
    }
    for (uint o = tid; o < OCCUPANCY; o += THREADS) {
        s_occupancy[o] = 0u;
    }
    for (uint k = tid; k < BINS; k += THREADS) {
        s_bins[k] = 0u;
    }
    barrier();

    // 1. Depth bounds. Depths are non-negative floats, whose bit patterns order like the values.
    uint lo_bits_px = 0xffffffffu;
    uint hi_bits_px = 0u;
    for (uint q = 0u; q < 4u; ++q) {
        uvec2 pixel = gl_WorkGroupID.xy * TILE_SIZE + gl_LocalInvocationID.xy
                    + SIDE * uvec2(q & 1u, q >> 1u);
        if (all(lessThan(pixel, push.extent))) {
            float depth = texelFetch(depth_image, ivec2(pixel), 0).r;
            if (depth != push.clear_depth) {
                lo_bits_px = min(lo_bits_px, floatBitsToUint(depth));
                hi_bits_px = max(hi_bits_px, floatBitsToUint(depth));
            }
        }
    }
    if (hi_bits_px >= lo_bits_px) {
        atomicMin(s_depth_min, lo_bits_px);
        atomicMax(s_depth_max, hi_bits_px);
    }
    barrier();
    bool empty = s_depth_max < s_depth_min;

    // 2. The volume. Every invocation computes the same values, so no broadcast is needed.
    bool keep_all = false;
    vec3 lo = vec3(INF);
    vec3 hi = vec3(-INF);
    vec3 centre = vec3(0.0);
    float radius = 0.0;
    if (!empty) {
        float z0 = uintBitsToFloat(s_depth_min > DEPTH_STEPS ? s_depth_min - DEPTH_STEPS : 1u);
        float z1 = uintBitsToFloat(s_depth_max + DEPTH_STEPS);
        vec2 t0 = vec2(gl_WorkGroupID.xy * TILE_SIZE);
        vec2 t1 = min(t0 + float(TILE_SIZE), vec2(push.extent));
        vec2 ndc0 = 2.0 * t0 / vec2(push.extent) - 1.0;
        vec2 ndc1 = 2.0 * t1 / vec2(push.extent) - 1.0;
        vec3 corners[8];
        float scale = 0.0;
        for (uint i = 0u; i < 8u; ++i) {
            bool ok;
            corners[i] = unproject((i & 1u) == 0u ? ndc0.x : ndc1.x,
                                   (i & 2u) == 0u ? ndc0.y : ndc1.y,
                                   (i & 4u) == 0u ? z0 : z1, ok);
            keep_all = keep_all || !ok;
            lo = min(lo, corners[i]);
            hi = max(hi, corners[i]);
            centre += corners[i];
            scale = max(scale, max(abs(corners[i].x), max(abs(corners[i].y), abs(corners[i].z))));
        }
        centre *= 0.125;
        for (uint i = 0u; i < 8u; ++i) {
            radius = max(radius, distance(corners[i], centre));
        }
        float grow = scale * GEOMETRY_MARGIN;
        lo -= grow;
        hi += grow;
        radius += 2.0 * grow;
        keep_all = keep_all || isinf(radius) || isnan(radius);
    }

    // 3. Bounds. Cutoffs of -2 mark point lights (no cone).
    uint held = min(push.light_count, CAPACITY);
    float budget = push.epsilon * (1.0 - BOUND_MARGIN);
    if (!empty) {
        for (uint i = tid; i < push.light_count; i += THREADS) {
            CullLight light = cull_lights.lights[i];
            float b;
            if (keep_all || (light.attenuation.y == 0.0 && light.attenuation.z == 0.0)) {
                b = INF; // infinite range, or no trustworthy volume: never culled
            } else {
                float spot = 1.0;
                bool miss = false;
                if (light.cos_cutoff > -1.5) {
                    vec3 v = centre - light.position;
                    float l = length(v);
                    float t_max = 1.0;
                    if (l > radius) {
                        float cos_theta = dot(v, light.direction) / l;
                        float sin_theta = length(cross(v, light.direction)) / l;
                        float sin_alpha = radius / l;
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
                if (miss) {
                    b = 0.0;
                } else {
                    vec3 outside = max(max(lo - light.position, light.position - hi), vec3(0.0));
                    float d = max(length(outside), distance(light.position, centre) - radius);
                    d = max(d, 0.0);
                    vec3 k = light.attenuation;
                    float att = 1.0 / (k.x + k.y * d + k.z * d * d);
                    b = att * spot * light.intensity * (1.0 + BOUND_MARGIN) + BOUND_FLOOR;
                }
            }
            uint bin;
            if (b == 0.0) {
                atomicAdd(s_zero, 1u);
                bin = ZERO;
            } else if (b > budget) {
                bin = KEEP; // can never be dropped
            } else if (i < held) {
                float r = b / push.epsilon;
                bin = bin_of(r);
                // Rounded up, so the exact sum of the units bounds the sum of the f32 bounds.
                atomicAdd(s_bins[bin], uint(ceil(r * UNITS)));
            } else {
                bin = KEEP; // past the held lights: kept
            }
            if (i < held) {
                s_bin_of[i] = bin;
            } else if (bin != ZERO) {
                atomicOr(s_mask[i / 32u], 1u << (i % 32u));
                atomicAdd(s_kept, 1u);
            }
        }
    }
    barrier();

    // 4. The threshold: one invocation scans the bins (a few hundred additions).
    if (tid == 0u) {
        uint sum = 0u;
        uint cut = 0u;
        while (cut < BINS && sum + s_bins[cut] <= BUDGET_UNITS) {
            sum += s_bins[cut];
            cut += 1u;
        }
        s_cut = cut;
        s_dropped_units = sum;
    }
    barrier();

    // 5. The kept lights' bits, and the tile's statistics.
    uint cut = s_cut;
    if (!empty) {
        for (uint i = tid; i < held; i += THREADS) {
            uint bin = s_bin_of[i];
            if (bin != ZERO && (bin == KEEP || bin >= cut)) {
                atomicOr(s_mask[i / 32u], 1u << (i % 32u));
                atomicAdd(s_kept, 1u);
            }
        }
    }
    barrier();
    for (uint w = tid; w < WORDS; w += THREADS) {
        uint bits = s_mask[w];
        tile_masks.words[tile * BLOCK + OCCUPANCY + w] = bits;
        if (bits != 0u) {
            atomicOr(s_occupancy[w / 32u], 1u << (w % 32u));
        }
    }
    barrier();
    for (uint o = tid; o < OCCUPANCY; o += THREADS) {
        tile_masks.words[tile * BLOCK + o] = s_occupancy[o];
    }
    if (tid == 0u) {
        // tau: the upper edge of the last dropped bin, as a bound (bin k >= 1 starts at
        // 2^-32 * 2^((k - 1) / 8)); -1 when nothing but exact zeros went.
        float dropped = float(s_dropped_units) / UNITS * push.epsilon;
        float tau = cut == 0u ? -1.0
            : (cut == 1u ? 2.3283064365386963e-10 : uintBitsToFloat((cut - 1u + (95u << 3u)) << 20u))
                * push.epsilon;
        tile_stats.tiles[tile] = TileStats(s_kept, s_zero, dropped, empty ? -2.0 : tau);
    }
}
