// The contract's lighting equation (shared/scene-format.md), evaluated in eye space. Every stage that
// shades includes this file; src/reference/shading.rs is the f64 mirror that tests hold it to.
//
// The light loop is split by type, one function per type (`shade_directional`, `shade_point`,
// `shade_spot`), each taking the light's index in LightBuffer. `illuminate` loops each type's range
// of the sorted buffer with the pipeline's counts; a culled loop (a per-tile index list of point and
// spot lights) calls the same functions with the indices it holds. What a scene does not use is
// removed by the specialisation constants of blocks.glsl: a zero count drops its loop, and a false
// HAS_* flag drops its term (each flag is false only where dropping the term changes no value):
// HAS_RANGE the range window, HAS_SMOOTH_CONE the smooth cone's a^2.
//
// `real`/`real3` are the arithmetic type: f32, or f16 when the including stage defines ILLUM_FP16
// (the bench's fp16 variant; it also enables GL_EXT_shader_explicit_arithmetic_types_float16).
#ifndef ILLUM_LIGHTING_GLSL
#define ILLUM_LIGHTING_GLSL

#include "blocks.glsl"

// A light's fields: from LightBuffer, or where the including stage defines ILLUM_LIGHT_TEXELS from
// `light_texels`, an RGBA32F texel-buffer view of the same std140 array (4 texels per Light), which
// a SIMD rasteriser reads with one gather per texel where a storage buffer indexed differently per
// lane costs a load per lane and component.
#ifdef ILLUM_LIGHT_TEXELS
// The texel layout (LIGHT_TEXELS per light, LIGHT_TEXEL_* for each field's vec4) comes from
// src/shading/constants.rs through shared.glsl; src/render/uniforms.rs asserts it against the
// std140 mirror, which tests/std140_layout.rs reflects against this Light.
#include "shared.glsl"
#define LIGHT_TEXEL(i, k) texelFetch(light_texels, int((i) * LIGHT_TEXELS + (k)))
#define LIGHT_POSITION(i) LIGHT_TEXEL(i, LIGHT_TEXEL_POSITION).xyz
#define LIGHT_DIRECTION(i) LIGHT_TEXEL(i, LIGHT_TEXEL_DIRECTION).xyz
#define LIGHT_CUTOFF(i) LIGHT_TEXEL(i, LIGHT_TEXEL_DIRECTION).w
#define LIGHT_COLOR(i) LIGHT_TEXEL(i, LIGHT_TEXEL_COLOR).xyz
#define LIGHT_EXPONENT(i) LIGHT_TEXEL(i, LIGHT_TEXEL_COLOR).w
#define LIGHT_ATTENUATION(i) LIGHT_TEXEL(i, LIGHT_TEXEL_ATTENUATION).xyz
#define LIGHT_RANGE(i) LIGHT_TEXEL(i, LIGHT_TEXEL_POSITION).w
#define LIGHT_COS_INNER(i) LIGHT_TEXEL(i, LIGHT_TEXEL_ATTENUATION).w
#else
#define LIGHT_POSITION(i) light_buffer.lights[i].position
#define LIGHT_DIRECTION(i) light_buffer.lights[i].direction
#define LIGHT_CUTOFF(i) light_buffer.lights[i].spot_cos_cutoff
#define LIGHT_COLOR(i) light_buffer.lights[i].color
#define LIGHT_EXPONENT(i) light_buffer.lights[i].spot_exponent
#define LIGHT_ATTENUATION(i) light_buffer.lights[i].attenuation
#define LIGHT_RANGE(i) light_buffer.lights[i].range
#define LIGHT_COS_INNER(i) light_buffer.lights[i].spot_cos_inner
#endif

#ifdef ILLUM_FP16
#define real float16_t
#define real3 f16vec3
#else
#define real float
#define real3 vec3
#endif

// Unit vector, or zero for a zero-length input (instead of NaN).
vec3 safe_normalize(vec3 v) {
    float len2 = dot(v, v);
    return len2 > 0.0 ? v * inversesqrt(len2) : vec3(0.0);
}

#ifdef ILLUM_FP16
f16vec3 safe_normalize(f16vec3 v) {
    float16_t len2 = dot(v, v);
    return len2 > real(0.0) ? v * inversesqrt(len2) : f16vec3(0.0);
}
#endif

// x^s with OpenGL's 0^0 = 1 (lavapipe's pow(0, 0) returns 0) and x^s = 0 for x <= 0 < s.
real power_gl(real x, real s) {
    if (s == real(0.0)) {
        return real(1.0);
    }
    return x > real(0.0) ? pow(x, s) : real(0.0);
}

// What every light sees of the surface point: eye-space position, unit (or zero) normal, view vector.
struct Surface {
    real3 p;
    real3 n;
    real3 e;
};

// The per-light terms once the light's direction and factor are known: diffuse and specular.
real3 shade_lit(Surface s, Material m, real3 to_light, real factor, uint i) {
    real3 halfway = to_light + s.e;
    if (dot(halfway, halfway) == real(0.0)) {
        return real3(0.0); // L = -e: no halfway vector
    }
    real n_dot_l = dot(s.n, to_light);
    if (n_dot_l <= real(0.0)) {
        return real3(0.0); // no diffuse, and [n.L > 0] removes the specular term
    }
    real3 term = real3(m.diffuse) * n_dot_l;
    // Nested rather than `&&`: spirq (the reflection test) cannot evaluate a LogicalAnd of constants.
    if (HAS_SPECULAR) {
        if (SHADING_MODEL == MODEL_BLINN_PHONG) {
            real n_dot_h = max(dot(s.n, normalize(halfway)), real(0.0));
            term += real3(m.specular) * power_gl(n_dot_h, real(m.shininess));
        } else if (SHADING_MODEL == MODEL_PHONG) {
            real3 r = real(2.0) * n_dot_l * s.n - to_light;
            term += real3(m.specular) * power_gl(max(dot(r, s.e), real(0.0)), real(m.shininess));
        }
    }
    return factor * real3(LIGHT_COLOR(i)) * term;
}

// Direction to a positional light and its distance, or d = 0 when it sits on the surface point.
real3 to_positional(Surface s, uint i, out real d) {
    real3 v = real3(LIGHT_POSITION(i)) - s.p;
    d = length(v);
    return d == real(0.0) ? real3(0.0) : v / d;
}

// 1 / (k_c + k_l d + k_q d^2); exactly 1 for the default (1, 0, 0), which HAS_ATTENUATION compiles out.
real attenuation(uint i, real d) {
    if (HAS_ATTENUATION) {
        real3 k = real3(LIGHT_ATTENUATION(i));
        return real(1.0) / (k.x + k.y * d + k.z * d * d);
    }
    return real(1.0);
}

// KHR_lights_punctual's range window clamp(1 - (d/R)^4, 0, 1), exactly 1 for an unbounded light
// (R = 0). Only called under HAS_RANGE.
real range_window(uint i, real d) {
    float range = LIGHT_RANGE(i);
    if (range == 0.0) {
        return real(1.0);
    }
    real q = d / real(range);
    real q2 = q * q;
    return clamp(real(1.0) - q2 * q2, real(0.0), real(1.0));
}

// The smooth cone's a^2 with a = clamp((t - cos outer) / max(1e-3, cos inner - cos outer), 0, 1),
// exactly 1 for a hard cone (inner cosine 2). Only called under HAS_SMOOTH_CONE.
real smooth_cone(uint i, real t) {
    float cos_inner = LIGHT_COS_INNER(i);
    if (cos_inner > 1.0) {
        return real(1.0);
    }
    real cos_outer = real(LIGHT_CUTOFF(i));
    real a = clamp((t - cos_outer) / max(real(1e-3), real(cos_inner) - cos_outer), real(0.0), real(1.0));
    return a * a;
}

// Light `i` of LightBuffer, a directional light.
real3 shade_directional(Surface s, Material m, uint i) {
    return shade_lit(s, m, -real3(LIGHT_DIRECTION(i)), real(1.0), i);
}

// Light `i` of LightBuffer, a point light (or a spot light without a cone).
real3 shade_point(Surface s, Material m, uint i) {
    real d;
    real3 to_light = to_positional(s, i, d);
    if (d == real(0.0)) {
        return real3(0.0); // light at the surface point: no direction
    }
    real factor = attenuation(i, d);
    if (HAS_RANGE) {
        factor *= range_window(i, d);
    }
    return shade_lit(s, m, to_light, factor, i);
}

// Light `i` of LightBuffer, a spot light with a cone.
real3 shade_spot(Surface s, Material m, uint i) {
    real d;
    real3 to_light = to_positional(s, i, d);
    if (d == real(0.0)) {
        return real3(0.0); // light at the surface point: no direction
    }
    real factor = attenuation(i, d);
    if (HAS_RANGE) {
        factor *= range_window(i, d);
    }
    real t = dot(-to_light, real3(LIGHT_DIRECTION(i)));
    if (t < real(LIGHT_CUTOFF(i))) {
        return real3(0.0); // outside the cone; the boundary is inside
    }
    if (HAS_SPOT_EXPONENT) {
        factor *= power_gl(t, real(LIGHT_EXPONENT(i)));
    }
    if (HAS_SMOOTH_CONE) {
        factor *= smooth_cone(i, t);
    }
    return shade_lit(s, m, to_light, factor, i);
}

// Light `i` of LightBuffer, a point light or (is_spot) a spot light with a cone, for loops over
// both types (the culled pass): shade_spot's code, with the cone test and the exponent left out
// for a point light, so each type's value is bit for bit shade_point's or shade_spot's.
real3 shade_positional(Surface s, Material m, uint i, bool is_spot) {
    real d;
    real3 to_light = to_positional(s, i, d);
    if (d == real(0.0)) {
        return real3(0.0); // light at the surface point: no direction
    }
    real factor = attenuation(i, d);
    if (HAS_RANGE) {
        factor *= range_window(i, d);
    }
    if (SPOT_COUNT != 0u) {
        if (is_spot) {
            real t = dot(-to_light, real3(LIGHT_DIRECTION(i)));
            if (t < real(LIGHT_CUTOFF(i))) {
                return real3(0.0); // outside the cone; the boundary is inside
            }
            if (HAS_SPOT_EXPONENT) {
                factor *= power_gl(t, real(LIGHT_EXPONENT(i)));
            }
            if (HAS_SMOOTH_CONE) {
                factor *= smooth_cone(i, t);
            }
        }
    }
    return shade_lit(s, m, to_light, factor, i);
}

// The pipeline's count of a light type: the specialised constant, or FrameBlock's for DYNAMIC_COUNT.
uint light_count(uint constant, uint dynamic) {
    return constant == DYNAMIC_COUNT ? dynamic : constant;
}

// n: unit normal, or zero (then only emission and ambient remain). p: eye-space point.
vec3 illuminate(vec3 eye_point, vec3 unit_normal, Material m) {
    Surface s;
    s.p = real3(eye_point);
    s.n = real3(unit_normal);
    real3 color = real3(m.ambient) * real3(frame.global_ambient);
    if (HAS_EMISSION) {
        color += real3(m.emission);
    }
    if (dot(s.n, s.n) == real(0.0)) {
        return vec3(color);
    }
    s.e = LOCAL_VIEWER ? safe_normalize(-s.p) : real3(0.0, 0.0, 1.0);
    uint directional = light_count(DIRECTIONAL_COUNT, frame.directional_count);
    uint point = light_count(POINT_COUNT, frame.point_count);
    uint spot = light_count(SPOT_COUNT, frame.spot_count);
    // Per type: a count of one is straight-line code and a count of zero is nothing, so neither
    // leaves a loop behind (a constant trip count alone does not remove the loop from the SPIR-V).
    if (DIRECTIONAL_COUNT == 1u) {
        color += shade_directional(s, m, 0u);
    } else if (DIRECTIONAL_COUNT != 0u) {
        for (uint i = 0u; i < directional; ++i) {
            color += shade_directional(s, m, i);
        }
    }
    uint first_point = directional;
    if (POINT_COUNT == 1u) {
        color += shade_point(s, m, first_point);
    } else if (POINT_COUNT != 0u) {
        for (uint i = first_point; i < first_point + point; ++i) {
            color += shade_point(s, m, i);
        }
    }
    uint first_spot = directional + point;
    if (SPOT_COUNT == 1u) {
        color += shade_spot(s, m, first_spot);
    } else if (SPOT_COUNT != 0u) {
        for (uint i = first_spot; i < first_spot + spot; ++i) {
            color += shade_spot(s, m, i);
        }
    }
    return vec3(color);
}

#endif
