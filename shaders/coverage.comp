#version 450
// The `coverage` output under MSAA (src/render/coverage.rs, docs/outputs.md): per pixel, the
// fraction of its samples whose object is the pixel's, the object of its sample 0 (the one every
// other output reports). It reads the lit pass's multisampled IDs attachment, stored for this pass
// alone (location 5 of shaders/include/aov.glsl: the drawn object's index in the scene plus 1, 0
// for background), and maps each sample's index to the scene's object ID (`object_id`), so that
// two placements of one object count as one object. Background pixels have coverage 0.
layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 0, binding = 0) uniform usampler2DMS ids;
// Per drawn object (index in the scene), its object ID (1 + its index in the scene file, ...).
layout(std430, set = 0, binding = 1) readonly buffer ObjectIdBlock {
    uint object_ids[];
} objects;
// Per pixel, row-major: the fraction, k / samples for an integer k.
layout(std430, set = 0, binding = 2) writeonly buffer CoverageBlock {
    float coverage[];
} result;

layout(push_constant) uniform CoveragePush {
    uvec2 extent;
    uint samples;
    uint object_count;
} push;

// The object ID of a drawn index (0: background, or an index past the scene's objects).
uint object_of(uint drawn) {
    return drawn == 0u || drawn > push.object_count ? 0u : objects.object_ids[drawn - 1u];
}

void main() {
    uvec2 p = gl_GlobalInvocationID.xy;
    if (p.x >= push.extent.x || p.y >= push.extent.y) {
        return;
    }
    ivec2 at = ivec2(p);
    uint own = object_of(texelFetch(ids, at, 0).x);
    // Sample 0 counts on a surface; each other sample is fetched once.
    uint count = own != 0u ? 1u : 0u;
    if (own != 0u) {
        for (uint s = 1u; s < push.samples; ++s) {
            count += object_of(texelFetch(ids, at, int(s)).x) == own ? 1u : 0u;
        }
    }
    result.coverage[p.y * push.extent.x + p.x] = float(count) / float(push.samples);
}
