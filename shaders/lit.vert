#version 450
#extension GL_GOOGLE_include_directive : require
// Lit pass, vertex stage: what the fragment stage built with the same macros reads (varyings.glsl):
// the whole equation per vertex (ILLUM_GOURAUD), or the eye-space normal and point for shading per
// fragment, and the draw's constants as flat outputs: the material's terms (ILLUM_FLAT_MATERIAL)
// and the lights (ILLUM_FLAT_LIGHTS=N), read here from the blocks, where a load is one scalar for
// every lane, instead of per fragment.
#define ILLUM_VERTEX_STAGE
#include "lighting.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
#ifdef ILLUM_INSTANCED
// Instanced draws (src/render/instances.rs): each instance's camera-relative model-view and normal
// matrix from binding 2, in place of the push constants' (which still give the material).
layout(location = 6) in mat4 in_model_view;
layout(location = 10) in mat3 in_normal_matrix;
#define MODEL_VIEW in_model_view
#define NORMAL_MATRIX in_normal_matrix
#else
#define MODEL_VIEW draw.model_view
#define NORMAL_MATRIX draw.normal_matrix
#endif
#ifdef ILLUM_TEXTURED
// The mesh's surface attributes (binding 1, src/render/gpu_scene.rs's SurfaceVertex).
layout(location = 2) in vec2 in_uv0;
layout(location = 3) in vec2 in_uv1;
#ifdef ILLUM_VERTEX_COLOR
layout(location = 4) in vec4 in_color;
#endif
#ifdef ILLUM_TANGENT
layout(location = 5) in vec4 in_tangent;
#endif

// UV channel `k` of material `s`: its set, transformed (KHR_texture_transform's affine map, which
// commutes with interpolation, so it is applied here once per vertex).
vec2 channel(SurfaceMaterial s, uint k) {
    vec4 u = k == 0u ? s.channel0_u : s.channel1_u;
    vec4 v = k == 0u ? s.channel0_v : s.channel1_v;
    vec2 uv = u.w == 0.0 ? in_uv0 : in_uv1;
    return vec2(dot(u.xy, uv) + u.z, dot(v.xy, uv) + v.z);
}
#endif

void main() {
    // The tiled frame draws the geometry twice (depth pre-pass, then the lit pass with depth compare
    // EQUAL), so both pipelines must compute bit-identical positions: `precise` forbids contracting
    // these products into FMAs differently per pipeline. (`invariant gl_Position` would say the same,
    // but validation layer 1.3.239's SPIR-V validator warns about Invariant on gl_PerVertex's member.)
    precise vec4 eye = MODEL_VIEW * vec4(in_position, 1.0);
    vec3 n = safe_normalize(NORMAL_MATRIX * in_normal);
#ifdef ILLUM_GOURAUD
    MaterialTerms m = material_terms(material_block.materials[draw.material]);
    vec3 front = illuminate(eye.xyz, n, m);
    vec3 back = front;
    if (TWO_SIDED) {
        back = draw.two_sided != 0u ? illuminate(eye.xyz, -n, m) : front;
    }
    if (CLAMP_VERTEX_COLOR) {
        front = clamp(front, 0.0, 1.0);
        back = clamp(back, 0.0, 1.0);
    }
    v_front_color = front;
    v_back_color = back;
#else
    v_normal = n;
#if defined(ILLUM_POSITION) || defined(ILLUM_EVERY_VARYING)
    v_position = eye.xyz;
#endif
#ifdef ILLUM_EVERY_VARYING
    v_front_color = vec3(0.0);
    v_back_color = vec3(0.0);
#endif
#ifdef ILLUM_TEXTURED
    SurfaceMaterial sm = surface_block.surfaces[draw.material];
    // Phong's ambient term k_a c_a is formed here; the glTF mapping forms k_a per fragment, so it
    // gets c_a alone.
    bool phong = sm.emission_kind.w == SURFACE_PHONG;
    vec3 ambient = phong ? sm.ambient_shininess.rgb * frame.global_ambient : frame.global_ambient;
    v_surface[0] = vec4(ambient, sm.ambient_shininess.w);
    v_surface[1] = sm.diffuse_metallic;
    v_surface[2] = sm.specular_roughness;
    v_surface[3] = sm.emission_kind;
    v_surface[4] = sm.params;
    v_surface[5] = vec4(float(sm.channels.x), float(draw.material), 0.0, 0.0);
    v_uv = vec4(channel(sm, 0u), channel(sm, 1u));
#ifdef ILLUM_VERTEX_COLOR
    v_color = in_color;
#endif
#ifdef ILLUM_TANGENT
    // A tangent moves with the surface (the model-view itself, not the normal matrix); a mirroring
    // transform reverses the frame's handedness, so its sign goes into w.
    mat3 linear = mat3(MODEL_VIEW);
    float mirrored = determinant(linear) < 0.0 ? -1.0 : 1.0;
    v_tangent = vec4(linear * in_tangent.xyz, in_tangent.w * mirrored);
#endif
#endif
#ifdef ILLUM_FLAT_MATERIAL
    MaterialTerms m = material_terms(material_block.materials[draw.material]);
    v_material[0] = vec4(m.base, m.shininess);
    v_material[1] = vec4(m.diffuse, float(draw.material));
    v_material[2] = vec4(m.specular, 0.0);
#endif
#if defined(ILLUM_FLAT_LIGHTS) && ILLUM_FLAT_LIGHTS > 0
    // LightBuffer's first N lights, which are all the scene's (the counts are specialised).
    for (uint i = 0u; i < uint(ILLUM_FLAT_LIGHTS); ++i) {
        Light l = light_buffer.lights[i];
        vec3 first = l.position;
        vec3 color = l.color;
        // Nested rather than `&&`, and an empty then branch rather than `!`: spirq (the
        // reflection test) cannot evaluate a LogicalAnd or LogicalNot of constants.
        if (LOCAL_VIEWER) {
        } else {
            if (SHADING_MODEL == MODEL_BLINN_PHONG && i < DIRECTIONAL_COUNT) {
                // shade_lit's halfway vector, formed once; where L = -e there is none and the
                // light adds nothing (its colour is zeroed: every term an exact 0, never NaN).
                vec3 halfway = -l.direction + vec3(0.0, 0.0, 1.0);
                float h2 = dot(halfway, halfway);
                first = h2 != 0.0 ? halfway * inversesqrt(h2) : vec3(0.0);
                color = h2 != 0.0 ? color : vec3(0.0);
            }
        }
        // The slots mirror the std140 Light (lighting.glsl's LIGHT_* macros): the range in slot 0's
        // w and the inner cosine in slot 3's, so ranged lights and smooth cones stay flat too.
        v_lights[i * LIGHT_SLOTS + LIGHT_TEXEL_POSITION] = vec4(first, l.range);
        v_lights[i * LIGHT_SLOTS + LIGHT_TEXEL_DIRECTION] = vec4(l.direction, l.spot_cos_cutoff);
        v_lights[i * LIGHT_SLOTS + LIGHT_TEXEL_COLOR] = vec4(color, l.spot_exponent);
        if (i >= DIRECTIONAL_COUNT) {
            v_lights[i * LIGHT_SLOTS + LIGHT_TEXEL_ATTENUATION] =
                vec4(l.attenuation, l.spot_cos_inner);
        }
    }
#endif
#endif
#ifdef ILLUM_AOV
    // The extra outputs' inputs (aov.glsl): gl_InstanceIndex is the object's index in the scene,
    // as the draws of a scene with AOVs number their instances (src/render/draws.rs).
#if defined(ILLUM_GOURAUD) || !defined(ILLUM_POSITION)
    v_position = eye.xyz;
#endif
#ifdef ILLUM_GOURAUD
    v_normal = n;
#endif
    v_ids = uvec2(uint(gl_InstanceIndex) + 1u, draw.material + 1u);
#ifdef ILLUM_TEXTURED
    v_aov_uv = in_uv0;
#endif
#endif
    precise vec4 clip = frame.projection * eye;
    gl_Position = clip;
}
