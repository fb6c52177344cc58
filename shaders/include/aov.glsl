// The lit fragment stage's extra outputs (AOVs), in builds with ILLUM_AOV only: what was shaded at
// the fragment, written beside the colour by the same invocation of the same draw
// (src/render/aov.rs, docs/outputs.md). Every attachment is an integer format holding the values'
// bits, so that under MSAA the render pass's resolve takes one sample's value (sample 0, Vulkan's
// rule for integer formats) and never an average: an ID, a depth and a normal from one surface.
// The values are interpolated at sample 0 (the pixel centre with one sample), so a pixel's
// outputs are those of the surface through its sample 0, where the colour is shaded at the centre.
// interpolateAtSample would need the sampleRateShading feature, which a device lent by an engine
// may lack, so sample 0's point is the eye ray through it met with the fragment's triangle's
// plane (spanned by the point's screen derivatives), and every varying, affine in the eye-space
// point over a triangle, is continued to it along its derivatives. The offset is Vulkan's standard
// sample 0's (AOV_SAMPLE_OFFSET_*, src/render/aov.rs).
//
// Each output has a fixed location; a pipeline writes only those its scene asked for (the AOV_*
// specialisation constants), and its render pass gives the others VK_ATTACHMENT_UNUSED, so one
// build per stage interface serves every choice of outputs.
#ifndef ILLUM_AOV_GLSL
#define ILLUM_AOV_GLSL

// Which outputs are written (constant ids 48 to 52: src/render/aov.rs, AovTargets::constants).
layout(constant_id = 48) const bool AOV_DEPTH = false;
layout(constant_id = 49) const bool AOV_POSITION = false;
layout(constant_id = 50) const bool AOV_NORMAL = false;
layout(constant_id = 51) const bool AOV_UV = false;
layout(constant_id = 52) const bool AOV_IDS = false;
// Sample 0's offset from the pixel centre, in pixels (y down); 0 with one sample.
layout(constant_id = 53) const float AOV_SAMPLE_OFFSET_X = 0.0;
layout(constant_id = 54) const float AOV_SAMPLE_OFFSET_Y = 0.0;
// The framebuffer's size, for sample 0's eye ray (only read under MSAA).
layout(constant_id = 55) const float AOV_WIDTH = 1.0;
layout(constant_id = 56) const float AOV_HEIGHT = 1.0;

// Linear eye-space depth along -Z (R32_UINT).
layout(location = 1) out uint aov_depth;
// The eye-space point (RGBA32_UINT, w unused).
layout(location = 2) out uvec4 aov_position;
// The eye-space shading normal before any normal map, unit or zero, flipped on a back face
// (RGBA32_UINT, w unused).
layout(location = 3) out uvec4 aov_normal;
#ifdef ILLUM_TEXTURED
// The mesh's UV set 0, untransformed (RG32_UINT). Only textured builds have the mesh's UVs; a scene
// that asks for them is drawn textured (src/render/surface.rs).
layout(location = 4) out uvec2 aov_uv;
#endif
// The object's index in the scene plus 1, the material's plus 1 (RG32_UINT; 0 is background).
layout(location = 5) out uvec2 aov_ids;

// The varyings the outputs read, at sample 0.
struct AovInputs {
    vec3 point;
    vec3 normal;
    vec2 uv;
};

// A varying continued by (alpha, beta) pixels of its screen derivatives.
#define CONTINUED(v, ab) (v + dFdx(v) * ab.x + dFdy(v) * ab.y)

// Called first in main, in uniform control flow (before any discard), for the derivatives.
AovInputs aov_inputs() {
    AovInputs a;
    a.point = v_position;
    a.normal = v_normal;
#ifdef ILLUM_TEXTURED
    a.uv = v_aov_uv;
#else
    a.uv = vec2(0.0);
#endif
    // Folded away with one sample (the offsets are constants).
    if (AOV_SAMPLE_OFFSET_X != 0.0 || AOV_SAMPLE_OFFSET_Y != 0.0) {
        vec3 dx = dFdx(a.point);
        vec3 dy = dFdy(a.point);
        vec3 plane = cross(dx, dy);
        // The eye ray through sample 0 (the projection's x and y scales; Vulkan's y is down).
        vec2 at = gl_FragCoord.xy + vec2(AOV_SAMPLE_OFFSET_X, AOV_SAMPLE_OFFSET_Y);
        vec2 ndc = at / vec2(AOV_WIDTH, AOV_HEIGHT) * 2.0 - 1.0;
        vec3 ray = vec3(ndc.x / frame.projection[0][0], ndc.y / frame.projection[1][1], -1.0);
        vec3 point = ray * (dot(a.point, plane) / dot(ray, plane));
        // The step to it in the derivatives' basis: [dx dy] (alpha, beta) = point - centre.
        vec3 step = point - a.point;
        float xx = dot(dx, dx), xy = dot(dx, dy), yy = dot(dy, dy);
        vec2 rhs = vec2(dot(dx, step), dot(dy, step));
        vec2 ab = vec2(yy * rhs.x - xy * rhs.y, xx * rhs.y - xy * rhs.x) / (xx * yy - xy * xy);
        // An edge-on or degenerate quad keeps the centre's values.
        bool usable = !any(isnan(point)) && !any(isinf(point)) && !any(isnan(ab));
        if (usable) {
            a.point = point;
            a.normal = CONTINUED(a.normal, ab);
            a.uv = CONTINUED(a.uv, ab);
        }
    }
    return a;
}

void write_aovs(AovInputs a) {
    vec3 eye_point = a.point;
    if (AOV_DEPTH) {
        aov_depth = floatBitsToUint(-eye_point.z);
    }
    if (AOV_POSITION) {
        aov_position = uvec4(floatBitsToUint(eye_point), 0u);
    }
    if (AOV_NORMAL) {
        vec3 n = safe_normalize(a.normal);
        aov_normal = uvec4(floatBitsToUint(gl_FrontFacing ? n : -n), 0u);
    }
#ifdef ILLUM_TEXTURED
    if (AOV_UV) {
        aov_uv = floatBitsToUint(a.uv);
    }
#endif
    if (AOV_IDS) {
        aov_ids = v_ids;
    }
}

#endif
