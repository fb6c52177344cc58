// The lit pass's stage interface: lit.vert's outputs and the fragment stages' inputs, chosen at
// build time (build.rs compiles one vertex and one fragment module per choice) because on lavapipe
// the interface itself costs time whether the specialised code uses it or not:
// - every *declared* fragment input is set up per triangle (its interpolation coefficients), read or
//   not, and every vertex output is computed and stored per vertex;
// - every read of a uniform, push-constant or storage block in a fragment stage is a per-lane
//   gather (gallivm cannot assume lane 0 is active there), while a flat input is one broadcast.
// So a fragment stage declares exactly what it reads, and what is constant over a draw (the
// material's terms, the lights) arrives as flat inputs that the vertex stage reads from the blocks
// (where loads are uniform and cheap) instead of being read per fragment.
//
// Macros (defined by build.rs per module, or by the including file):
//   ILLUM_VERTEX_STAGE   set by lit.vert: declare outputs, else inputs.
//   ILLUM_GOURAUD        per-vertex shading: v_front_color and v_back_color only.
//   ILLUM_POSITION       v_position (eye space): a local viewer or a positional light needs it.
//   ILLUM_FLAT_MATERIAL  v_material: the draw's material terms (see MaterialTerms in lighting.glsl).
//   ILLUM_FLAT_LIGHTS=N  v_lights: the N lights of LightBuffer, 4 slots each (flat_light_slot).
//   ILLUM_EVERY_VARYING  (bench only) position, normal and both colours, as before this interface.
//   ILLUM_BAKED          no flat inputs: the fragment stage's lights and material are the
//                        pipeline's specialisation constants (baked.glsl, src/render/baked.rs).
//   ILLUM_TEXTURED       a scene whose materials vary over the surface: v_surface (the draw's
//                        material, flat) in place of v_material, and v_uv, the two UV channels.
//   ILLUM_VERTEX_COLOR   (textured) v_color, the mesh's vertex colour.
//   ILLUM_TANGENT        (textured) v_tangent, the eye-space tangent and handedness.
//   ILLUM_AOV            the extra outputs (aov.glsl): also the point and the normal (Gouraud
//                        too), v_ids (flat: the object and material, each plus 1) after the
//                        flat lights, and for a textured interface v_aov_uv (UV set 0) after it.
// Locations are fixed per variable, so every variant of a stage matches its partner by location.
#ifndef ILLUM_VARYINGS_GLSL
#define ILLUM_VARYINGS_GLSL

#ifdef ILLUM_VERTEX_STAGE
#define ILLUM_IO out
#else
#define ILLUM_IO in
#endif

// Slots of v_material (MATERIAL_SLOTS vec4s, from shared.glsl): base colour (emission + k_a *
// global ambient) and shininess, k_d, k_s and (w) the material index as a float (for the G-buffer).
// Slots per flat light: LightBuffer's Light as its 4 vec4s (shared.glsl's LIGHT_TEXELS and
// LIGHT_TEXEL_*: position and range, direction and cutoff, colour and exponent, attenuation and
// inner cosine), except that a directional light seen by an infinite viewer carries its unit
// halfway vector H = normalize(L + e) in the position slot (see lit.vert).
#include "shared.glsl"
#define LIGHT_SLOTS LIGHT_TEXELS

#if defined(ILLUM_GOURAUD) || defined(ILLUM_EVERY_VARYING)
layout(location = 2) ILLUM_IO vec3 v_front_color;
layout(location = 3) ILLUM_IO vec3 v_back_color;
#endif
#if !defined(ILLUM_GOURAUD) || defined(ILLUM_EVERY_VARYING) || defined(ILLUM_AOV)
layout(location = 1) ILLUM_IO vec3 v_normal;
#endif
#if defined(ILLUM_POSITION) || defined(ILLUM_EVERY_VARYING) || defined(ILLUM_AOV)
layout(location = 0) ILLUM_IO vec3 v_position;
#endif
#ifdef ILLUM_FLAT_MATERIAL
layout(location = 4) flat ILLUM_IO vec4 v_material[MATERIAL_SLOTS];
#endif
#ifdef ILLUM_TEXTURED
layout(location = 4) flat ILLUM_IO vec4 v_surface[SURFACE_SLOTS];
layout(location = 10) ILLUM_IO vec4 v_uv;
#ifdef ILLUM_VERTEX_COLOR
layout(location = 11) ILLUM_IO vec4 v_color;
#endif
#ifdef ILLUM_TANGENT
layout(location = 12) ILLUM_IO vec4 v_tangent;
#endif
// src/gpu/shader.rs's flat_light_capacity mirrors these first light locations.
#define FIRST_LIGHT_LOCATION 13
#else
#define FIRST_LIGHT_LOCATION 7
#endif
#if defined(ILLUM_FLAT_LIGHTS) && ILLUM_FLAT_LIGHTS > 0
layout(location = FIRST_LIGHT_LOCATION) flat ILLUM_IO vec4 v_lights[ILLUM_FLAT_LIGHTS * LIGHT_SLOTS];
#define AOV_LOCATION (FIRST_LIGHT_LOCATION + ILLUM_FLAT_LIGHTS * LIGHT_SLOTS)
#else
#define AOV_LOCATION FIRST_LIGHT_LOCATION
#endif
#ifdef ILLUM_AOV
// src/gpu/shader.rs's aov_locations mirrors these.
layout(location = AOV_LOCATION) flat ILLUM_IO uvec2 v_ids;
#ifdef ILLUM_TEXTURED
layout(location = AOV_LOCATION + 1) ILLUM_IO vec2 v_aov_uv;
#endif
#endif

#endif
