// The contract's lighting equation (shared/scene-format.md), evaluated in eye space. Every stage that
// shades includes this file; src/reference/shading.rs is the f64 mirror that tests hold it to.
//
// `real`/`real3` are the arithmetic type: f32, or f16 when the including stage defines ILLUM_FP16
// (the bench's fp16 variant; it also enables GL_EXT_shader_explicit_arithmetic_types_float16).
#ifndef ILLUM_LIGHTING_GLSL
#define ILLUM_LIGHTING_GLSL

#include "blocks.glsl"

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

// n: unit normal, or zero (then only emission and ambient remain). p: eye-space point.
vec3 illuminate(vec3 eye_point, vec3 unit_normal, Material m) {
    real3 p = real3(eye_point);
    real3 n = real3(unit_normal);
    real3 color = real3(m.emission) + real3(m.ambient) * real3(frame.global_ambient);
    if (dot(n, n) == real(0.0)) {
        return vec3(color);
    }
    real3 e = LOCAL_VIEWER ? safe_normalize(-p) : real3(0.0, 0.0, 1.0);
    for (uint i = 0u; i < frame.light_count; ++i) {
        Light light = light_block.lights[i];
        real3 to_light;
        real factor = real(1.0);
        if (light.kind == LIGHT_DIRECTIONAL) {
            to_light = -real3(light.direction);
        } else {
            real3 v = real3(light.position) - p;
            real d = length(v);
            if (d == real(0.0)) {
                continue; // light at the surface point: no direction
            }
            to_light = v / d;
            real3 k = real3(light.attenuation);
            factor = real(1.0) / (k.x + k.y * d + k.z * d * d);
            if (light.kind == LIGHT_SPOT) {
                real t = dot(-to_light, real3(light.direction));
                if (t < real(light.spot_cos_cutoff)) {
                    continue; // outside the cone; the boundary is inside
                }
                factor *= power_gl(t, real(light.spot_exponent));
            }
        }
        real3 halfway = to_light + e;
        if (dot(halfway, halfway) == real(0.0)) {
            continue; // L = -e: no halfway vector
        }
        real n_dot_l = dot(n, to_light);
        if (n_dot_l <= real(0.0)) {
            continue; // no diffuse, and [n.L > 0] removes the specular term
        }
        real3 term = real3(m.diffuse) * n_dot_l;
        if (SHADING_MODEL == MODEL_BLINN_PHONG) {
            real n_dot_h = max(dot(n, normalize(halfway)), real(0.0));
            term += real3(m.specular) * power_gl(n_dot_h, real(m.shininess));
        } else if (SHADING_MODEL == MODEL_PHONG) {
            real3 r = real(2.0) * n_dot_l * n - to_light;
            term += real3(m.specular) * power_gl(max(dot(r, e), real(0.0)), real(m.shininess));
        }
        color += factor * real3(light.color) * term;
    }
    return vec3(color);
}

#endif
