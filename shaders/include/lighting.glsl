// The contract's lighting equation (shared/scene-format.md), evaluated in eye space. Every stage that
// shades includes this file; src/reference/shading.rs is the f64 mirror that tests hold it to.
#ifndef ILLUM_LIGHTING_GLSL
#define ILLUM_LIGHTING_GLSL

#include "blocks.glsl"

// Unit vector, or zero for a zero-length input (instead of NaN).
vec3 safe_normalize(vec3 v) {
    float len2 = dot(v, v);
    return len2 > 0.0 ? v * inversesqrt(len2) : vec3(0.0);
}

// x^s with OpenGL's 0^0 = 1 (lavapipe's pow(0, 0) returns 0) and x^s = 0 for x <= 0 < s.
float power_gl(float x, float s) {
    if (s == 0.0) {
        return 1.0;
    }
    return x > 0.0 ? pow(x, s) : 0.0;
}

// n: unit normal, or zero (then only emission and ambient remain). p: eye-space point.
vec3 illuminate(vec3 p, vec3 n, Material m) {
    vec3 color = m.emission + m.ambient * frame.global_ambient;
    if (dot(n, n) == 0.0) {
        return color;
    }
    vec3 e = LOCAL_VIEWER ? safe_normalize(-p) : vec3(0.0, 0.0, 1.0);
    for (uint i = 0u; i < frame.light_count; ++i) {
        Light light = light_block.lights[i];
        vec3 to_light;
        float factor = 1.0;
        if (light.kind == LIGHT_DIRECTIONAL) {
            to_light = -light.direction;
        } else {
            vec3 v = light.position - p;
            float d = length(v);
            if (d == 0.0) {
                continue; // light at the surface point: no direction
            }
            to_light = v / d;
            vec3 k = light.attenuation;
            factor = 1.0 / (k.x + k.y * d + k.z * d * d);
            if (light.kind == LIGHT_SPOT) {
                float t = dot(-to_light, light.direction);
                if (t < light.spot_cos_cutoff) {
                    continue; // outside the cone; the boundary is inside
                }
                factor *= power_gl(t, light.spot_exponent);
            }
        }
        vec3 halfway = to_light + e;
        if (dot(halfway, halfway) == 0.0) {
            continue; // L = -e: no halfway vector
        }
        float n_dot_l = dot(n, to_light);
        if (n_dot_l <= 0.0) {
            continue; // no diffuse, and [n.L > 0] removes the specular term
        }
        vec3 term = m.diffuse * n_dot_l;
        if (SHADING_MODEL == MODEL_BLINN_PHONG) {
            float n_dot_h = max(dot(n, normalize(halfway)), 0.0);
            term += m.specular * power_gl(n_dot_h, m.shininess);
        } else if (SHADING_MODEL == MODEL_PHONG) {
            vec3 r = 2.0 * n_dot_l * n - to_light;
            term += m.specular * power_gl(max(dot(r, e), 0.0), m.shininess);
        }
        color += factor * light.color * term;
    }
    return color;
}

#endif
