#version 450
#extension GL_GOOGLE_include_directive : require
// The bench's walk from glmark2's fragment stage to lit.frag (docs/performance.md), built by
// build.rs once per WALK_STEP. Its vertex stage is lit.vert with the flat material and one flat
// light (one directional light, an infinite viewer, Blinn-Phong), so from step 1 on the light and
// the material are illum's data, not constants; each further step adds one guard of the contract:
//   1: glmark2's arithmetic: normalize, two dots, one pow, no guard;
//   2: + the [n.L > 0] gate on both terms (a select);
//   3: + OpenGL's 0^0 = 1 (power_gl's selects);
//   4: + the zero-length normal (safe_normalize's select instead of normalize);
//   5: + the two-sided flip on gl_FrontFacing: lit.frag's own equation, written out.
#define ILLUM_FLAT_MATERIAL
#define ILLUM_FLAT_LIGHTS 1
#include "lighting.glsl"

layout(location = 0) out vec4 out_color;

void main() {
    MaterialTerms m = flat_material();
#if WALK_STEP >= 4
    vec3 n = safe_normalize(v_normal);
#else
    vec3 n = normalize(v_normal);
#endif
#if WALK_STEP >= 5
    n = gl_FrontFacing ? n : -n;
#endif
    vec3 l = -LIGHT_DIRECTION(0u);
    float n_dot_l = dot(n, l);
    float n_dot_h = max(dot(n, LIGHT_HALFWAY(0u)), 0.0);
#if WALK_STEP >= 3
    float specular = power_gl(n_dot_h, m.shininess);
#else
    float specular = pow(n_dot_h, m.shininess);
#endif
#if WALK_STEP >= 2
    vec3 term = m.diffuse * n_dot_l + m.specular * specular;
    vec3 lit = n_dot_l > 0.0 ? LIGHT_COLOR(0u) * term : vec3(0.0);
#else
    vec3 lit = LIGHT_COLOR(0u) * (m.diffuse * max(n_dot_l, 0.0) + m.specular * specular);
#endif
    out_color = vec4(m.base + lit, 1.0);
}
