// Interface blocks shared by every stage of the lit pass. The Rust mirror is src/render/uniforms.rs;
// tests/std140_layout.rs reflects the compiled SPIR-V and checks both agree member by member.
#ifndef ILLUM_BLOCKS_GLSL
#define ILLUM_BLOCKS_GLSL

#define MAX_LIGHTS 256
#define MAX_MATERIALS 256

#define LIGHT_DIRECTIONAL 0u
#define LIGHT_POINT 1u
#define LIGHT_SPOT 2u

#define MODEL_BLINN_PHONG 0u
#define MODEL_PHONG 1u
#define MODEL_LAMBERT 2u

// Fixed per pipeline: the scene's shading model, viewer and rate.
layout(constant_id = 0) const uint SHADING_MODEL = MODEL_BLINN_PHONG;
layout(constant_id = 1) const bool LOCAL_VIEWER = true;
layout(constant_id = 2) const bool VERTEX_RATE = false;
// Gouraud colours are clamped at the vertices for 8-bit targets, as OpenGL does.
layout(constant_id = 3) const bool CLAMP_VERTEX_COLOR = false;

// Eye-space light. A spot light whose cutoff is 180 is uploaded as a point light.
struct Light {
    vec3 position;
    uint kind;
    vec3 direction; // unit, the way the light travels
    float spot_cos_cutoff;
    vec3 color;
    float spot_exponent;
    vec3 attenuation; // k_c, k_l, k_q
    float _pad0;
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
    uint light_count;
} frame;

layout(std140, set = 0, binding = 1) uniform LightBlock {
    Light lights[MAX_LIGHTS];
} light_block;

layout(std140, set = 0, binding = 2) uniform MaterialBlock {
    Material materials[MAX_MATERIALS];
} material_block;

layout(push_constant, std430) uniform DrawBlock {
    mat4 model_view;    // camera-relative, composed in f64 on the CPU
    mat3 normal_matrix; // inverse transpose of model_view's upper 3x3
    uint material;
    uint two_sided;     // back faces are drawn, so Gouraud computes a back colour too
} draw;

#endif
