// Interface blocks and specialisation constants shared by every stage of the lit pass. The Rust
// mirrors are src/render/uniforms.rs (blocks) and src/render/specialization.rs (constants);
// tests/std140_layout.rs reflects the compiled SPIR-V and checks the blocks member by member.
#ifndef ILLUM_BLOCKS_GLSL
#define ILLUM_BLOCKS_GLSL

#define MAX_MATERIALS 256

#define MODEL_BLINN_PHONG 0u
#define MODEL_PHONG 1u
#define MODEL_LAMBERT 2u

// A light count of DYNAMIC_COUNT reads the count from FrameBlock at run time (the generic pipeline);
// any other value is the exact count, so loops have a constant trip count and an absent type vanishes.
#define DYNAMIC_COUNT 0xFFFFFFFFu

// Fixed per pipeline. The defaults are the generic pipeline: every path present, counts dynamic.
layout(constant_id = 0) const uint SHADING_MODEL = MODEL_BLINN_PHONG;
layout(constant_id = 1) const bool LOCAL_VIEWER = true;
layout(constant_id = 2) const bool VERTEX_RATE = false;
// Gouraud colours are clamped at the vertices for 8-bit targets, as OpenGL does.
layout(constant_id = 3) const bool CLAMP_VERTEX_COLOR = false;
layout(constant_id = 4) const uint DIRECTIONAL_COUNT = DYNAMIC_COUNT;
layout(constant_id = 5) const uint POINT_COUNT = DYNAMIC_COUNT;
layout(constant_id = 6) const uint SPOT_COUNT = DYNAMIC_COUNT;
// Some point or spot light has attenuation other than (1, 0, 0); without, the factor is exactly 1.
layout(constant_id = 7) const bool HAS_ATTENUATION = true;
// Some spot light has a non-zero exponent; without, t^0 = 1 for every t in the cone.
layout(constant_id = 8) const bool HAS_SPOT_EXPONENT = true;
// Some material has non-zero emission.
layout(constant_id = 9) const bool HAS_EMISSION = true;
// Some material has non-zero k_s (Lambert has no specular term whatever this says).
layout(constant_id = 10) const bool HAS_SPECULAR = true;
// Some point or spot light has a range; without, its window clamp(1 - (d/R)^4, 0, 1) is exactly 1.
layout(constant_id = 11) const bool HAS_RANGE = true;
// Some spot light has an inner cutoff (the smooth cone); without, its factor a^2 is exactly 1.
layout(constant_id = 12) const bool HAS_SMOOTH_CONE = true;
// Some exponent in use is 0: a specular material's shininess, or a spot exponent where
// HAS_SPOT_EXPONENT. Without, no power needs OpenGL's 0^0 = 1 rule (power_gl).
layout(constant_id = 13) const bool HAS_ZERO_EXPONENT = true;
// Some object is drawn two-sided (cull = "none"), so back faces reach the fragment stage and are lit
// with the flipped normal; without, every drawn face is a front face.
layout(constant_id = 14) const bool TWO_SIDED = true;

// Eye-space light. A spot light whose cutoff is 180 is uploaded as a point light. The buffer's order
// gives each light's type (src/render/uniforms.rs, pack_lights).
struct Light {
    vec3 position;
    float range; // point and spot: the window's R; 0 for an unbounded light
    vec3 direction; // unit, the way the light travels
    float spot_cos_cutoff;
    vec3 color;
    float spot_exponent;
    vec3 attenuation; // k_c, k_l, k_q
    float spot_cos_inner; // the smooth cone's inner cosine; 2 (above any cosine) for a hard cone
};

struct Material {
    vec3 ambient;
    float shininess;
    vec3 diffuse;
    float _pad0;
    vec3 specular;
    float _pad1;
    vec3 emission;
    float _pad2;
};

layout(std140, set = 0, binding = 0) uniform FrameBlock {
    mat4 projection;
    vec3 global_ambient;
    // Lights of each type in LightBuffer; read only where the pipeline's count is DYNAMIC_COUNT.
    uint directional_count;
    uint point_count;
    uint spot_count;
} frame;

// The scene's lights sorted by type: directional, then point, then spot. A storage buffer rather than
// uniform blocks: maxUniformBufferRange is 64 KiB on lavapipe and many GPUs (1024 lights at 64 bytes
// each), while maxStorageBufferRange is at least 128 MiB everywhere, so one runtime-sized array sized
// to the scene holds any light count without splitting it across bindings. std140 keeps the 64-byte
// stride of the Rust mirror, which the reflection test checks like the uniform blocks.
layout(std140, set = 0, binding = 1) readonly buffer LightBuffer {
    Light lights[];
} light_buffer;

layout(std140, set = 0, binding = 2) uniform MaterialBlock {
    Material materials[MAX_MATERIALS];
} material_block;

#ifdef ILLUM_TEXTURED
// A textured pipeline (varyings.glsl's ILLUM_TEXTURED): which maps some material of the scene has
// (a draw whose material lacks one samples the 1x1 white texture bound in its place, which
// multiplies by exactly 1) and which kinds of material occur (src/render/specialization.rs,
// SurfaceFeatures). Their ids start at SURFACE_FIRST_ID (shared.glsl).
#include "shared.glsl"
layout(constant_id = 32) const bool HAS_DIFFUSE_MAP = true;
layout(constant_id = 33) const bool HAS_SPECULAR_MAP = true;
layout(constant_id = 34) const bool HAS_EMISSION_MAP = true;
layout(constant_id = 35) const bool HAS_NORMAL_MAP = true;
layout(constant_id = 36) const bool HAS_OCCLUSION_MAP = true;
layout(constant_id = 37) const bool HAS_METALLIC_ROUGHNESS_MAP = true;
layout(constant_id = 38) const bool HAS_ALPHA_CUTOFF = true;
layout(constant_id = 39) const bool HAS_PHONG_SURFACE = true;
layout(constant_id = 40) const bool HAS_PBR_SURFACE = true;
layout(constant_id = 41) const bool HAS_UNLIT_SURFACE = true;

// SurfaceMaterial.emission_kind.w: how the maps become the equation's coefficients.
#define SURFACE_PHONG 0.0
#define SURFACE_PBR 1.0
#define SURFACE_UNLIT 2.0

// A material as a textured pipeline reads it (src/render/uniforms.rs, SurfaceStd140).
struct SurfaceMaterial {
    vec4 ambient_shininess;  // Phong: k_a and s
    vec4 diffuse_metallic;   // Phong: k_d; glTF: the base colour factor; w: metallic
    vec4 specular_roughness; // Phong: k_s; glTF: F0; w: roughness
    vec4 emission_kind;      // the emission (strength included); w: SURFACE_*
    vec4 params;             // normal scale (0 without a normal map), occlusion strength (0
                             // without an occlusion map), alpha cutoff (-1: opaque), alpha factor
    vec4 channel0_u;         // UV channel 0: u' = dot(xy, uv) + z, of UV set w
    vec4 channel0_v;         //   v' = dot(xy, uv) + z
    vec4 channel1_u;         // UV channel 1, likewise
    vec4 channel1_v;
    uvec4 channels;          // x: bit k set where map binding k + 1 reads channel 1
};

layout(std140, set = MATERIAL_SET, binding = 0) uniform SurfaceBlock {
    SurfaceMaterial surfaces[MAX_MATERIALS];
} surface_block;

// The draw's maps, in MapSlot order (src/scene/texture): sRGB views for the colour maps.
layout(set = MATERIAL_SET, binding = 1) uniform sampler2D diffuse_map;
layout(set = MATERIAL_SET, binding = 2) uniform sampler2D specular_map;
layout(set = MATERIAL_SET, binding = 3) uniform sampler2D emission_map;
layout(set = MATERIAL_SET, binding = 4) uniform sampler2D normal_map;
layout(set = MATERIAL_SET, binding = 5) uniform sampler2D occlusion_map;
layout(set = MATERIAL_SET, binding = 6) uniform sampler2D metallic_roughness_map;
#endif

layout(push_constant, std430) uniform DrawBlock {
    mat4 model_view;    // camera-relative, composed in f64 on the CPU
    mat3 normal_matrix; // inverse transpose of model_view's upper 3x3
    uint material;
    uint two_sided;     // back faces are drawn, so Gouraud computes a back colour too
} draw;

#endif
