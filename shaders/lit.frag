#version 450
#extension GL_GOOGLE_include_directive : require
#ifdef ILLUM_FP16
#extension GL_EXT_shader_explicit_arithmetic_types_float16 : require
#endif
// Lit pass, fragment stage: the contract's equation per pixel, or the interpolated Gouraud colour.
// build.rs builds it once per stage interface (varyings.glsl): ILLUM_GOURAUD; or per fragment with
// ILLUM_FLAT_MATERIAL, ILLUM_POSITION where the scene needs the eye-space point, and the lights as
// flat inputs (ILLUM_FLAT_LIGHTS=N) or, without, read from LightBuffer; or with ILLUM_BAKED, the
// lights and material as the pipeline's specialisation constants. The bench builds it without
// ILLUM_FLAT_MATERIAL too (the material read per fragment) and with ILLUM_EVERY_VARYING.
// With ILLUM_AOV it also writes the extra outputs the pipeline asks for (aov.glsl).
#include "lighting.glsl"
#ifdef ILLUM_AOV
#include "aov.glsl"
#endif

layout(location = 0) out vec4 out_color;

void main() {
#ifdef ILLUM_AOV
    AovInputs aov = aov_inputs();
#endif
#ifdef ILLUM_GOURAUD
    vec3 color = v_front_color;
    if (TWO_SIDED) {
        color = gl_FrontFacing ? v_front_color : v_back_color;
    }
#else
#if defined(ILLUM_POSITION) || defined(ILLUM_EVERY_VARYING)
    vec3 p = v_position;
#else
    vec3 p = vec3(0.0); // unused: an infinite viewer and only directional lights
#endif
#if defined(ILLUM_TEXTURED)
    vec4 base = base_texel();
    alpha_test(base);
    MaterialTerms m = surface_terms(base);
    vec3 color = illuminate(p, surface_normal(), m);
#else
#if defined(ILLUM_FLAT_MATERIAL) || defined(ILLUM_BAKED)
    MaterialTerms m = flat_material();
#else
    MaterialTerms m = material_terms(material_block.materials[draw.material]);
#endif
    // Renormalised after interpolation; drawn back faces are lit with the flipped normal.
    vec3 color = illuminate(p, fragment_normal(v_normal), m);
#endif
#ifdef ILLUM_EVERY_VARYING
    // Read (at no cost to the result) so that the colours stay in this stage's interface.
    if (VERTEX_RATE) {
        color = gl_FrontFacing ? v_front_color : v_back_color;
    }
#endif
#endif
    out_color = vec4(color, 1.0);
#ifdef ILLUM_AOV
    write_aovs(aov);
#endif
}
