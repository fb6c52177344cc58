#version 450
#extension GL_GOOGLE_include_directive : require
// Error-bounded tiled light culling (docs/culling.md). One workgroup per 16x16 tile:
//  1. the tile's depth bounds over its covered pixels (the depth pre-pass's image);
//  2. the eye-space volume of the tile's frustum segment between them: box and sphere of its 8
//     corners, grown by a relative margin that covers f32 error;
//  3. per light, a bound on its contribution anywhere in the volume (0 when the spot cone misses,
//     +inf when it may never be culled), inflated to stay above the f64 bound;
//  4. the largest threshold tau with sum(bound <= tau) <= epsilon, by bisection on the float's bits;
//  5. a bit per light kept (bound > tau), and the tile's statistics.
// src/reference/culling.rs is the f64 statement of steps 2-4; src/render/cull_pass.rs the host side.
#include "cull.glsl"

// 8x8 invocations per 16x16 tile, 2x2 pixels each: on lavapipe a barrier's cost grows with the
// invocation count, and the threshold search has a few dozen barriers.
const uint SIDE = 8u;
layout(local_size_x = SIDE, local_size_y = SIDE) in;
const uint THREADS = SIDE * SIDE;

// Lights whose bounds are held for the threshold search; lights past it are kept (never dropped).
layout(constant_id = 0) const uint CAPACITY = 256;
// Mask words per tile: ceil(light count / 32).
layout(constant_id = 1) const uint WORDS = 1;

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
shared float s_bounds[CAPACITY];
shared float s_partial[THREADS];
shared uint s_mask[WORDS];
shared uint s_kept;
shared uint s_zero;

// Sum of the held bounds that are <= tau (in any order: docs/culling.md bounds the rounding).
float sum_at_most(float tau, uint tid, uint held) {
    float s = 0.0;
    for (uint i = tid; i < held; i += THREADS) {
        float b = s_bounds[i];
        if (b <= tau) {
            s += b;
        }
    }
    s_partial[tid] = s;
    barrier();
    for (uint stride = THREADS / 2u; stride > 0u; stride >>= 1u) {
        if (tid < stride) {
            s_partial[tid] += s_partial[tid + stride];
        }
        barrier();
    }
    float total = s_partial[0];
    barrier(); // s_partial is rewritten by the next call
    return total;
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
            if (b == 0.0) {
                atomicAdd(s_zero, 1u);
            }
            if (i < held) {
                // Bounds above the budget can never be dropped: held as +inf, out of every sum.
                s_bounds[i] = b > budget ? INF : b;
            } else if (b > 0.0) {
                atomicOr(s_mask[i / 32u], 1u << (i % 32u));
                atomicAdd(s_kept, 1u);
            }
        }
    }
    barrier();

    // 4. The threshold: the largest tau (as float bits) whose bounds at most tau fit the budget.
    float tau = -1.0; // epsilon = 0: only exact zeros go
    float dropped = 0.0;
    if (!empty && budget > 0.0) {
        float all_in = sum_at_most(budget, tid, held);
        if (all_in <= budget) {
            tau = budget;
            dropped = all_in;
        } else {
            uint lo_bits = 0u;
            uint hi_bits = floatBitsToUint(budget);
            while (lo_bits < hi_bits) {
                uint mid = lo_bits + (hi_bits - lo_bits + 1u) / 2u;
                float s = sum_at_most(uintBitsToFloat(mid), tid, held);
                if (s <= budget) {
                    lo_bits = mid;
                    dropped = s;
                } else {
                    hi_bits = mid - 1u;
                }
            }
            tau = uintBitsToFloat(lo_bits);
        }
    }

    // 5. The kept lights' bits, and the tile's statistics.
    if (!empty) {
        for (uint i = tid; i < held; i += THREADS) {
            float b = s_bounds[i];
            if (b > 0.0 && b > tau) {
                atomicOr(s_mask[i / 32u], 1u << (i % 32u));
                atomicAdd(s_kept, 1u);
            }
        }
    }
    barrier();
    for (uint w = tid; w < WORDS; w += THREADS) {
        tile_masks.words[tile * WORDS + w] = s_mask[w];
    }
    if (tid == 0u) {
        tile_stats.tiles[tile] = TileStats(s_kept, s_zero, dropped, empty ? -2.0 : tau);
    }
}
