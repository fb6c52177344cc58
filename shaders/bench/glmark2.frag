#version 450
// The bench's "walk 0: glmark2's shaders" (docs/performance.md): the work of the fragment stage of
// glmark2's `shading:shading=blinn-phong-inf` scene (glmark2 2023.01, light-advanced.frag with the
// constants src/scene-shading.cpp adds), written for Vulkan: one varying, the light and the
// material as compile-time constants, one normalize, two dots and one pow per fragment, no guard.
// Right only for that scene (scripts/glmark2-compare.sh's cat.toml): the bench's error columns
// show what leaving the contract's guards out changes there.
layout(location = 1) in vec3 v_normal;

layout(location = 0) out vec4 out_color;

// glmark2's light position (20, 20, 10), used as the direction to the light, and its halfway
// vector with the viewer at +Z, to the digits glmark2 writes into the shader.
const vec3 LIGHT = vec3(20.0, 20.0, 10.0);
const vec3 HALFWAY = vec3(0.408248, 0.408248, 0.816497);
const vec3 LIGHT_AMBIENT = vec3(0.1);
const vec3 LIGHT_DIFFUSE = vec3(0.8);
const vec3 LIGHT_SPECULAR = vec3(0.8);
const vec3 MATERIAL_AMBIENT = vec3(1.0);
const vec3 MATERIAL_DIFFUSE = vec3(0.0, 0.0, 1.0);
const vec3 MATERIAL_SPECULAR = vec3(1.0);
const float SHININESS = 100.0;

void main() {
    vec3 n = normalize(v_normal);
    vec3 l = normalize(LIGHT);
    vec3 h = normalize(HALFWAY);
    vec3 diffuse = MATERIAL_DIFFUSE * LIGHT_DIFFUSE * max(dot(n, l), 0.0);
    vec3 ambient = MATERIAL_AMBIENT * LIGHT_AMBIENT;
    vec3 specular = MATERIAL_SPECULAR * LIGHT_SPECULAR * pow(max(dot(n, h), 0.0), SHININESS);
    out_color = vec4(ambient + specular + diffuse, 1.0);
}
