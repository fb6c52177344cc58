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
// No early returns: lavapipe runs every fragment stage as 8-lane SIMD, where a branch costs both of
// its sides plus the mask bookkeeping. Each degenerate case of the contract (a light at the surface
// point, a zero normal, a zero halfway vector, outside a spot cone, 0^0) is one select of the result
// instead, taken after the arithmetic, so a NaN or Inf computed in a lane the contract excludes is
// never kept (docs/performance.md, "The per-pixel cost").
//
// `real`/`real3` are the arithmetic type: f32, or f16 when the including stage defines ILLUM_FP16
// (the bench's fp16 variant; it also enables GL_EXT_shader_explicit_arithmetic_types_float16).
#ifndef ILLUM_LIGHTING_GLSL
#define ILLUM_LIGHTING_GLSL

#include "blocks.glsl"
#include "varyings.glsl"

// A light's fields: from LightBuffer; where the including stage defines ILLUM_LIGHT_TEXELS from
// `light_texels`, an RGBA32F texel-buffer view of the same std140 array (4 texels per Light), which
// a SIMD rasteriser reads with one gather per texel where a storage buffer indexed differently per
// lane costs a load per lane and component; or, in a fragment stage built with ILLUM_FLAT_LIGHTS,
// from the flat copies lit.vert made of them (varyings.glsl), one broadcast per component.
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
#elif (defined(ILLUM_FLAT_LIGHTS) && ILLUM_FLAT_LIGHTS > 0 || defined(ILLUM_BAKED)) && \
    !defined(ILLUM_VERTEX_STAGE)
// The flat slots mirror LightBuffer's std140 Light, texel for texel (LIGHT_TEXEL_*; lit.vert copies
// them), except that a directional light seen by an infinite viewer carries its unit halfway
// vector in the position slot. A baked pipeline holds the same slots as specialisation constants
// (src/render/baked.rs computes them as lit.vert would), which the compiler folds into the code.
#ifdef ILLUM_BAKED
#include "baked.glsl"
#define LIGHT_SLOT(i, k) baked_light_slot((i) * LIGHT_SLOTS + (k))
#else
#define LIGHT_SLOT(i, k) v_lights[(i) * LIGHT_SLOTS + (k)]
#endif
#define LIGHT_POSITION(i) LIGHT_SLOT(i, LIGHT_TEXEL_POSITION).xyz
// A directional light's unit halfway vector for an infinite viewer (lit.vert's flat copy).
#define LIGHT_HALFWAY(i) LIGHT_SLOT(i, LIGHT_TEXEL_POSITION).xyz
#define LIGHT_DIRECTION(i) LIGHT_SLOT(i, LIGHT_TEXEL_DIRECTION).xyz
#define LIGHT_CUTOFF(i) LIGHT_SLOT(i, LIGHT_TEXEL_DIRECTION).w
#define LIGHT_COLOR(i) LIGHT_SLOT(i, LIGHT_TEXEL_COLOR).xyz
#define LIGHT_EXPONENT(i) LIGHT_SLOT(i, LIGHT_TEXEL_COLOR).w
#define LIGHT_ATTENUATION(i) LIGHT_SLOT(i, LIGHT_TEXEL_ATTENUATION).xyz
#define LIGHT_RANGE(i) LIGHT_SLOT(i, LIGHT_TEXEL_POSITION).w
#define LIGHT_COS_INNER(i) LIGHT_SLOT(i, LIGHT_TEXEL_ATTENUATION).w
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

#ifdef ILLUM_BAKED
// x^s by squaring, for a whole s in [0, 255]: at most 7 squarings and 8 products, in f32 even in
// an f16 pipeline (each squaring doubles the relative error), so within about s·2^-24 of x^s;
// 0^0 = 1 is the empty product.
real power_by_squaring(real x, real s) {
    float result = 1.0;
    float square = float(x);
    float rest = float(s);
    for (int bit = 0; bit < 8; ++bit) {
        result = mod(rest, 2.0) != 0.0 ? result * square : result;
        square *= square;
        rest = floor(rest * 0.5);
    }
    return real(result);
}
#endif

// x^s for x >= 0 with OpenGL's 0^0 = 1 (lavapipe's pow(0, 0) returns 0; pow(0, s > 0) = 0 is
// defined). Every caller passes x >= 0 or discards the result (a spot's t outside its cone), and
// only a pipeline with a zero exponent in use (HAS_ZERO_EXPONENT) pays for the rule's select.
real power_gl(real x, real s) {
#ifdef ILLUM_BAKED
    // A baked pipeline's exponents are specialisation constants: this test, the loop and its
    // selects fold away, leaving only the products (gallivm's pow is two polynomials, exp2 and log2).
    if (s == floor(s) && s >= real(0.0) && s <= real(255.0)) {
        return power_by_squaring(x, s);
    }
#endif
    real p = pow(x, s);
    if (HAS_ZERO_EXPONENT) {
        p = s == real(0.0) ? real(1.0) : p;
    }
    return p;
}

// What the equation needs of a material, constant over a draw: the base colour
// emission + k_a * global ambient, k_d, k_s and the shininess. A fragment stage built with
// ILLUM_FLAT_MATERIAL gets it from lit.vert's flat copy (flat_material), others from the blocks.
struct MaterialTerms {
    real3 base;
    real shininess;
    real3 diffuse;
    real3 specular;
};

// The terms of material `m` (read from MaterialBlock by the caller).
MaterialTerms material_terms(Material m) {
    MaterialTerms t;
    t.base = real3(m.ambient) * real3(frame.global_ambient);
    if (HAS_EMISSION) {
        t.base += real3(m.emission);
    }
    t.shininess = real(m.shininess);
    t.diffuse = real3(m.diffuse);
    t.specular = real3(m.specular);
    return t;
}

#if (defined(ILLUM_FLAT_MATERIAL) || defined(ILLUM_BAKED)) && !defined(ILLUM_VERTEX_STAGE)
#ifdef ILLUM_BAKED
#define MATERIAL_SLOT(k) baked_material_slot(k)
#else
#define MATERIAL_SLOT(k) v_material[k]
#endif
// The draw's material terms as lit.vert copied them (varyings.glsl's v_material), or as the
// pipeline holds them baked (the same slots).
MaterialTerms flat_material() {
    MaterialTerms t;
    t.base = real3(MATERIAL_SLOT(0u).xyz);
    t.shininess = real(MATERIAL_SLOT(0u).w);
    t.diffuse = real3(MATERIAL_SLOT(1u).xyz);
    t.specular = real3(MATERIAL_SLOT(2u).xyz);
    return t;
}
#endif

#if defined(ILLUM_TEXTURED) && !defined(ILLUM_VERTEX_STAGE)
// A textured draw's material per fragment (shared/scene-format.md, "Textures" and the glTF
// mapping): its maps sampled at the fragment's UVs, times its factors and the vertex colour. The
// flat slots are lit.vert's v_surface (blocks.glsl's SurfaceMaterial, with Phong's k_a c_a formed).
// Map slot k (binding k + 1) reads UV channel (channels >> k) & 1.
vec2 map_uv(uint slot) {
    uint channels = uint(v_surface[5].x);
    return ((channels >> slot) & 1u) != 0u ? v_uv.zw : v_uv.xy;
}

vec4 vertex_color() {
#ifdef ILLUM_VERTEX_COLOR
    return v_color;
#else
    return vec4(1.0);
#endif
}

// The base (diffuse) map's texel, white without one.
vec4 base_texel() {
    return HAS_DIFFUSE_MAP ? texture(diffuse_map, map_uv(0u)) : vec4(1.0);
}

// alphaMode MASK: a fragment whose alpha (factor, base map, vertex colour) is below the cutoff is
// discarded; an opaque material's cutoff is -1.
void alpha_test(vec4 base) {
    if (HAS_ALPHA_CUTOFF) {
        float alpha = v_surface[4].w * base.a * vertex_color().a;
        if (alpha < v_surface[4].z) {
            discard;
        }
    }
}

// The equation's coefficients at this fragment. Each kind of material the scene has is computed
// and the draw's kind selected (a select per term, no branch: see the top of this file).
MaterialTerms surface_terms(vec4 base) {
    vec3 tint = base.rgb * vertex_color().rgb;
    float kind = v_surface[3].w;
    vec3 emission = v_surface[3].rgb;
    if (HAS_EMISSION_MAP) {
        emission *= texture(emission_map, map_uv(2u)).rgb;
    }
    float ao = 1.0;
    if (HAS_OCCLUSION_MAP) {
        // A material without an occlusion map has strength 0: exactly 1.
        ao = 1.0 + v_surface[4].y * (texture(occlusion_map, map_uv(4u)).r - 1.0);
    }
    MaterialTerms t;
    t.base = real3(0.0);
    t.shininess = real(0.0);
    t.diffuse = real3(0.0);
    t.specular = real3(0.0);
    if (HAS_PHONG_SURFACE) {
        vec3 specular = v_surface[2].rgb;
        if (HAS_SPECULAR_MAP) {
            specular *= texture(specular_map, map_uv(1u)).rgb;
        }
        t.base = real3(emission + v_surface[0].rgb * tint * ao);
        t.shininess = real(v_surface[0].w);
        t.diffuse = real3(v_surface[1].rgb * tint);
        t.specular = real3(specular);
    }
    if (HAS_PBR_SURFACE) {
        vec3 color = v_surface[1].rgb * tint;
        float metallic = v_surface[1].w;
        float roughness = v_surface[2].w;
        if (HAS_METALLIC_ROUGHNESS_MAP) {
            vec4 mr = texture(metallic_roughness_map, map_uv(5u));
            metallic *= mr.b;
            roughness *= mr.g;
        }
        vec3 kd = color * (1.0 - metallic);
        vec3 ks = mix(v_surface[2].rgb, color, metallic);
        float r2 = roughness * roughness;
        // r = 0 gives 2 / 0 = inf, which the clamp takes to 2048.
        float shininess = clamp(2.0 / (r2 * r2) - 2.0, 1.0, 2048.0);
        vec3 ka = min(kd + ks, vec3(1.0));
        bool pbr = kind == SURFACE_PBR;
        t.base = pbr ? real3(emission + ka * v_surface[0].rgb * ao) : t.base;
        t.shininess = pbr ? real(shininess) : t.shininess;
        t.diffuse = pbr ? real3(kd) : t.diffuse;
        t.specular = pbr ? real3(ks) : t.specular;
    }
    if (HAS_UNLIT_SURFACE) {
        // The base colour plus the emission, and no term that a light or the ambient adds.
        bool unlit = kind == SURFACE_UNLIT;
        t.base = unlit ? real3(emission + v_surface[1].rgb * tint) : t.base;
        t.diffuse = unlit ? real3(0.0) : t.diffuse;
        t.specular = unlit ? real3(0.0) : t.specular;
    }
    return t;
}

// The shading normal: the interpolated normal renormalised, perturbed by the normal map as
// normalize(T t.x s + B t.y s + N t.z) with t = 2 texel - 1, s the normal scale (0 for a
// material without a normal map, which leaves N) and B = w (N x T), then flipped with the
// whole frame on a drawn back face.
vec3 surface_normal() {
    vec3 n = normalize(v_normal);
#ifdef ILLUM_TANGENT
    if (HAS_NORMAL_MAP) {
        vec3 t = texture(normal_map, map_uv(3u)).xyz * 2.0 - 1.0;
        t.xy *= v_surface[4].x;
        vec3 tangent = v_tangent.xyz;
        vec3 bitangent = v_tangent.w * cross(n, tangent);
        n = normalize(tangent * t.x + bitangent * t.y + n * t.z);
    }
#endif
    if (TWO_SIDED) {
        n = gl_FrontFacing ? n : -n;
    }
    return n;
}
#endif

// What every light sees of the surface point: eye-space position, unit (or zero) normal, view vector.
struct Surface {
    real3 p;
    real3 n;
    real3 e;
};

// A fault planted on purpose, for the test that `illum check` catches a wrong shader: modules built
// with ILLUM_PLANTED_SPECULAR_EXPONENT (build.rs builds them only under the `testing` feature, as
// lit_*_planted.frag) raise the specular term to the shininess plus one. No other module has it.
#ifdef ILLUM_PLANTED_SPECULAR_EXPONENT
#define SPECULAR_EXPONENT(s) ((s) + real(1.0))
#else
#define SPECULAR_EXPONENT(s) (s)
#endif

// One light's diffuse and specular terms, given its unit direction, the unit halfway vector h
// (Blinn-Phong; unused otherwise) and its factor (attenuation and cone). `ok` is false where the
// contract says the light adds nothing (d = 0, outside the cone, no halfway vector); the [n.L > 0]
// gate joins it. A zero or NaN normal fails the gate (n.L = 0 or NaN), so it needs no test of its own.
real3 light_terms(Surface s, MaterialTerms m, real3 to_light, real3 h, real factor, bool ok, uint i) {
    real n_dot_l = dot(s.n, to_light);
    real3 term = m.diffuse * n_dot_l;
    // Nested rather than `&&`: spirq (the reflection test) cannot evaluate a LogicalAnd of constants.
    if (HAS_SPECULAR) {
        if (SHADING_MODEL == MODEL_BLINN_PHONG) {
            real n_dot_h = max(dot(s.n, h), real(0.0));
            term += m.specular * power_gl(n_dot_h, SPECULAR_EXPONENT(m.shininess));
        } else if (SHADING_MODEL == MODEL_PHONG) {
            real3 r = real(2.0) * n_dot_l * s.n - to_light;
            term += m.specular * power_gl(max(dot(r, s.e), real(0.0)), SPECULAR_EXPONENT(m.shininess));
        }
    }
    return ok && n_dot_l > real(0.0) ? factor * real3(LIGHT_COLOR(i)) * term : real3(0.0);
}

// light_terms with the halfway vector formed here: none (no term) where L = -e.
real3 shade_lit(Surface s, MaterialTerms m, real3 to_light, real factor, bool ok, uint i) {
    real3 halfway = to_light + s.e;
    real h2 = dot(halfway, halfway);
    real3 h = halfway * inversesqrt(h2);
    return light_terms(s, m, to_light, h, factor, ok && h2 != real(0.0), i);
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
    real q = d / real(range);
    real q2 = q * q;
    // A select, not an early return (see the top of this file): R = 0 makes q Inf or NaN here.
    return range == 0.0 ? real(1.0) : clamp(real(1.0) - q2 * q2, real(0.0), real(1.0));
}

// The smooth cone's a^2 with a = clamp((t - cos outer) / max(1e-3, cos inner - cos outer), 0, 1),
// exactly 1 for a hard cone (inner cosine 2). Only called under HAS_SMOOTH_CONE.
real smooth_cone(uint i, real t) {
    float cos_inner = LIGHT_COS_INNER(i);
    real cos_outer = real(LIGHT_CUTOFF(i));
    real a = clamp((t - cos_outer) / max(real(1e-3), real(cos_inner) - cos_outer), real(0.0), real(1.0));
    // A select, not an early return (see the top of this file).
    return cos_inner > 1.0 ? real(1.0) : a * a;
}

// Light `i` of LightBuffer, a directional light.
real3 shade_directional(Surface s, MaterialTerms m, uint i) {
    real3 to_light = -real3(LIGHT_DIRECTION(i));
#ifdef LIGHT_HALFWAY
    // (An empty then branch rather than `!`: spirq cannot evaluate a LogicalNot of a constant.)
    if (LOCAL_VIEWER) {
    } else {
        // H is constant over the draw: lit.vert formed it (and zeroed the colour where L = -e).
        return light_terms(s, m, to_light, real3(LIGHT_HALFWAY(i)), real(1.0), true, i);
    }
#endif
    return shade_lit(s, m, to_light, real(1.0), true, i);
}

// Light `i` of LightBuffer, a point light (or a spot light without a cone).
real3 shade_point(Surface s, MaterialTerms m, uint i) {
    real d;
    real3 to_light = to_positional(s, i, d);
    real factor = attenuation(i, d);
    if (HAS_RANGE) {
        factor *= range_window(i, d);
    }
    // d = 0: the light sits on the surface point and has no direction.
    return shade_lit(s, m, to_light, factor, d != real(0.0), i);
}

// Light `i` of LightBuffer, a spot light with a cone.
real3 shade_spot(Surface s, MaterialTerms m, uint i) {
    real d;
    real3 to_light = to_positional(s, i, d);
    real factor = attenuation(i, d);
    if (HAS_RANGE) {
        factor *= range_window(i, d);
    }
    real t = dot(-to_light, real3(LIGHT_DIRECTION(i)));
    if (HAS_SPOT_EXPONENT) {
        factor *= power_gl(t, real(LIGHT_EXPONENT(i)));
    }
    if (HAS_SMOOTH_CONE) {
        factor *= smooth_cone(i, t);
    }
    // Outside the cone nothing; the boundary is inside.
    bool inside = t >= real(LIGHT_CUTOFF(i));
    return shade_lit(s, m, to_light, factor, d != real(0.0) && inside, i);
}

// Light `i` of LightBuffer, a point light or (is_spot) a spot light with a cone, for loops over
// both types (the culled pass): shade_spot's code, with the cone test and the exponent left out
// for a point light, so each type's value is bit for bit shade_point's or shade_spot's.
real3 shade_positional(Surface s, MaterialTerms m, uint i, bool is_spot) {
    real d;
    real3 to_light = to_positional(s, i, d);
    real factor = attenuation(i, d);
    if (HAS_RANGE) {
        factor *= range_window(i, d);
    }
    bool ok = d != real(0.0);
    if (SPOT_COUNT != 0u) {
        real t = dot(-to_light, real3(LIGHT_DIRECTION(i)));
        // shade_spot's products in shade_spot's order, kept for a spot light only.
        real spotted = factor;
        if (HAS_SPOT_EXPONENT) {
            spotted *= power_gl(t, real(LIGHT_EXPONENT(i)));
        }
        if (HAS_SMOOTH_CONE) {
            spotted *= smooth_cone(i, t);
        }
        factor = is_spot ? spotted : factor;
        ok = ok && (!is_spot || t >= real(LIGHT_CUTOFF(i)));
    }
    return shade_lit(s, m, to_light, factor, ok, i);
}

// The pipeline's count of a light type: the specialised constant, or FrameBlock's for DYNAMIC_COUNT.
uint light_count(uint constant, uint dynamic) {
    return constant == DYNAMIC_COUNT ? dynamic : constant;
}

// The shading normal of a fragment from the interpolated one: renormalised, and flipped on a back
// face where the pipeline draws any (TWO_SIDED). A zero-length normal gives NaN, which fails every
// light's [n.L > 0] gate, so only the base colour remains, as the contract wants; no select needed.
#ifndef ILLUM_VERTEX_STAGE
vec3 fragment_normal(vec3 interpolated) {
    vec3 n = normalize(interpolated);
    if (TWO_SIDED) {
        n = gl_FrontFacing ? n : -n;
    }
    return n;
}
#endif

// n: unit normal, or zero or NaN (then only the base colour remains). p: eye-space point.
vec3 illuminate(vec3 eye_point, vec3 unit_normal, MaterialTerms m) {
    Surface s;
    s.p = real3(eye_point);
    s.n = real3(unit_normal);
    real3 color = m.base;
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
