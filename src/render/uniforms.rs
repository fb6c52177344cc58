//! std140/std430 mirrors of the interface blocks in `shaders/include/blocks.glsl`, and their packing
//! from a scene (pure functions). Layouts are pinned by `const` asserts here and checked against the
//! compiled SPIR-V by `tests/std140_layout.rs`.

use std::mem::{offset_of, size_of};

use bytemuck::{Pod, Zeroable};
use glam::{DMat3, DMat4, DVec3};

use crate::scene::{LightKind, Material, Scene};
use crate::shading::constants::{
    LIGHT_TEXELS, LIGHT_TEXEL_ATTENUATION, LIGHT_TEXEL_COLOR, LIGHT_TEXEL_DIRECTION,
    LIGHT_TEXEL_POSITION,
};
use crate::shading::{eye_lights, EyeLight};

/// `MaterialBlock.materials`' array size (`MAX_MATERIALS` in blocks.glsl), and the most lights a scene
/// may have (`LightBuffer` is sized to the scene); scene validation enforces both, the reflection test
/// pins the first to the shader.
pub use crate::scene::MAX_MATERIALS;

/// A light's type as the buffer orders them ([`light_kind`]): the lit shaders take each light's type
/// from its place in the buffer, given the counts of [`FrameStd140`].
pub const LIGHT_DIRECTIONAL: u32 = 0;
/// A point light, or a spot light without a cone.
pub const LIGHT_POINT: u32 = 1;
/// A spot light with a cone.
pub const LIGHT_SPOT: u32 = 2;

/// `FrameBlock` (std140, set 0 binding 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct FrameStd140 {
    /// Projection matrix, column-major (eye space to clip space).
    pub projection: [[f32; 4]; 4],
    /// Global ambient light c_a, linear RGB.
    pub global_ambient: [f32; 3],
    /// Directional lights at the start of `LightBuffer.lights`.
    pub directional_count: u32,
    /// Point lights after them.
    pub point_count: u32,
    /// Spot lights after those.
    pub spot_count: u32,
}

/// `Light` (std140 element of the runtime-sized array in `LightBuffer`, set 0 binding 1).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct LightStd140 {
    /// Eye-space position (point and spot).
    pub position: [f32; 3],
    /// Point and spot: the range window's R, at least the smallest normal f32; 0 for an unbounded
    /// light.
    pub range: f32,
    /// Eye-space unit vector, the way the light travels.
    pub direction: [f32; 3],
    /// Cosine of the cone half-angle (spot only, else 0).
    pub spot_cos_cutoff: f32,
    /// c_l, linear RGB.
    pub color: [f32; 3],
    /// Spot cosine exponent.
    pub spot_exponent: f32,
    /// k_c, k_l, k_q.
    pub attenuation: [f32; 3],
    /// Spot: the smooth cone's inner cosine; [`HARD_CONE`] without one.
    pub spot_cos_inner: f32,
}

/// `Light.spot_cos_inner` of a light without a smooth cone: above every cosine, so the shader's
/// `smooth_cone` returns exactly 1.
pub const HARD_CONE: f32 = 2.0;

/// `Material` (std140 array element of `MaterialBlock`, set 0 binding 2).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct MaterialStd140 {
    /// k_a, linear RGB.
    pub ambient: [f32; 3],
    /// Specular exponent s.
    pub shininess: f32,
    /// k_d, linear RGB.
    pub diffuse: [f32; 3],
    /// std140 padding.
    pub _pad0: f32,
    /// k_s, linear RGB.
    pub specular: [f32; 3],
    /// std140 padding.
    pub _pad1: f32,
    /// Emission, linear RGB.
    pub emission: [f32; 3],
    /// std140 padding.
    pub _pad2: f32,
}

/// `SurfaceMaterial` (std140 array element of a textured pipeline's `SurfaceBlock`, set
/// `MATERIAL_SET` binding 0): a material as the textured pass reads it (blocks.glsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct SurfaceStd140 {
    /// Phong: k_a and s.
    pub ambient_shininess: [f32; 4],
    /// Phong: k_d; glTF: the base colour factor; w: metallic.
    pub diffuse_metallic: [f32; 4],
    /// Phong: k_s; glTF: F0; w: roughness.
    pub specular_roughness: [f32; 4],
    /// The emission; w: the kind ([`SURFACE_PHONG`], [`SURFACE_PBR`], [`SURFACE_UNLIT`]).
    pub emission_kind: [f32; 4],
    /// Normal scale (0 without a normal map), occlusion strength (0 without an occlusion map),
    /// alpha cutoff (-1: opaque), alpha factor.
    pub params: [f32; 4],
    /// UV channel 0: `u' = dot(xy, uv) + z`, of UV set `w`.
    pub channel0_u: [f32; 4],
    /// UV channel 0: `v' = dot(xy, uv) + z`.
    pub channel0_v: [f32; 4],
    /// UV channel 1's `u'`.
    pub channel1_u: [f32; 4],
    /// UV channel 1's `v'`.
    pub channel1_v: [f32; 4],
    /// x: bit k set where map binding k + 1 reads channel 1.
    pub channels: [u32; 4],
}

/// `SurfaceStd140::emission_kind[3]` of an OpenGL material.
pub const SURFACE_PHONG: f32 = 0.0;
/// Of a glTF metallic-roughness material.
pub const SURFACE_PBR: f32 = 1.0;
/// Of a KHR_materials_unlit material.
pub const SURFACE_UNLIT: f32 = 2.0;

/// `DrawBlock` push constants (std430).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct DrawPush {
    /// Camera-relative model-view matrix, column-major (object space to eye space).
    pub model_view: [[f32; 4]; 4],
    /// mat3: three columns, each padded to 16 bytes.
    pub normal_matrix: [[f32; 4]; 3],
    /// Index into `MaterialBlock.materials`.
    pub material: u32,
    /// 1 when back faces are drawn and lit two-sided, else 0.
    pub two_sided: u32,
}

const _: () = {
    assert!(size_of::<FrameStd140>() == 88);
    assert!(offset_of!(FrameStd140, global_ambient) == 64);
    assert!(offset_of!(FrameStd140, directional_count) == 76);
    assert!(offset_of!(FrameStd140, point_count) == 80);
    assert!(offset_of!(FrameStd140, spot_count) == 84);
    assert!(size_of::<LightStd140>() == 64);
    // The culled pass reads lights as texels (shared.glsl's layout, from shading::constants).
    assert!(size_of::<LightStd140>() == LIGHT_TEXELS as usize * 16);
    assert!(offset_of!(LightStd140, position) == LIGHT_TEXEL_POSITION as usize * 16);
    assert!(offset_of!(LightStd140, range) == LIGHT_TEXEL_POSITION as usize * 16 + 12);
    assert!(offset_of!(LightStd140, direction) == LIGHT_TEXEL_DIRECTION as usize * 16);
    assert!(offset_of!(LightStd140, spot_cos_cutoff) == LIGHT_TEXEL_DIRECTION as usize * 16 + 12);
    assert!(offset_of!(LightStd140, color) == LIGHT_TEXEL_COLOR as usize * 16);
    assert!(offset_of!(LightStd140, spot_exponent) == LIGHT_TEXEL_COLOR as usize * 16 + 12);
    assert!(offset_of!(LightStd140, attenuation) == LIGHT_TEXEL_ATTENUATION as usize * 16);
    assert!(offset_of!(LightStd140, spot_cos_inner) == LIGHT_TEXEL_ATTENUATION as usize * 16 + 12);
    assert!(offset_of!(LightStd140, range) == 12);
    assert!(offset_of!(LightStd140, direction) == 16);
    assert!(offset_of!(LightStd140, spot_cos_cutoff) == 28);
    assert!(offset_of!(LightStd140, color) == 32);
    assert!(offset_of!(LightStd140, spot_exponent) == 44);
    assert!(offset_of!(LightStd140, attenuation) == 48);
    assert!(offset_of!(LightStd140, spot_cos_inner) == 60);
    assert!(size_of::<MaterialStd140>() == 64);
    assert!(offset_of!(MaterialStd140, shininess) == 12);
    assert!(offset_of!(MaterialStd140, diffuse) == 16);
    assert!(offset_of!(MaterialStd140, specular) == 32);
    assert!(offset_of!(MaterialStd140, emission) == 48);
    assert!(size_of::<DrawPush>() == 120);
    assert!(offset_of!(DrawPush, normal_matrix) == 64);
    assert!(offset_of!(DrawPush, material) == 112);
    assert!(offset_of!(DrawPush, two_sided) == 116);
    // The minimum maxPushConstantsSize every Vulkan device offers.
    assert!(size_of::<DrawPush>() <= 128);
    assert!(size_of::<SurfaceStd140>() == 160);
    assert!(offset_of!(SurfaceStd140, params) == 64);
    assert!(offset_of!(SurfaceStd140, channel0_u) == 80);
    assert!(offset_of!(SurfaceStd140, channels) == 144);
    // The surface block of MAX_MATERIALS fits the 64 KiB maxUniformBufferRange of lavapipe.
    assert!(size_of::<SurfaceStd140>() * MAX_MATERIALS <= 65536);
};

fn vec3(v: DVec3) -> [f32; 3] {
    v.as_vec3().to_array()
}

fn mat4(m: &DMat4) -> [[f32; 4]; 4] {
    m.as_mat4().to_cols_array_2d()
}

fn mat3_padded(m: &DMat3) -> [[f32; 4]; 3] {
    let c = m.as_mat3().to_cols_array_2d();
    [
        [c[0][0], c[0][1], c[0][2], 0.0],
        [c[1][0], c[1][1], c[1][2], 0.0],
        [c[2][0], c[2][1], c[2][2], 0.0],
    ]
}

/// The frame block: projection, global ambient, and the light counts of [`pack_lights`]'s order.
pub fn pack_frame(scene: &Scene) -> FrameStd140 {
    let [directional_count, point_count, spot_count] = light_counts(&eye_lights(scene));
    FrameStd140 {
        projection: mat4(&scene.camera.projection(scene.aspect())),
        global_ambient: vec3(scene.shading.ambient),
        directional_count,
        point_count,
        spot_count,
    }
}

/// `Light.kind` of an eye-space light: a spot without a cone is a point light to the shader.
pub fn light_kind(light: &EyeLight) -> u32 {
    match (light.kind, light.cos_cutoff) {
        (LightKind::Directional, _) => LIGHT_DIRECTIONAL,
        (LightKind::Spot, Some(_)) => LIGHT_SPOT,
        _ => LIGHT_POINT,
    }
}

/// How many of `lights` are directional, point and spot lights (by [`light_kind`]).
pub fn light_counts(lights: &[EyeLight]) -> [u32; 3] {
    let mut counts = [0u32; 3];
    for light in lights {
        counts[light_kind(light) as usize] += 1;
    }
    counts
}

/// `LightBuffer`'s contents: `lights` packed and sorted by type (directional, then point, then
/// spot; scene order within a type), so the shader loops each type's range without branching on
/// the type. Never empty: a scene without lights gets one unused zero entry, since a descriptor
/// cannot point at an empty buffer.
pub fn pack_lights(lights: &[EyeLight]) -> Vec<LightStd140> {
    let mut sorted: Vec<&EyeLight> = lights.iter().collect();
    // A stable sort keeps scene order within each type.
    sorted.sort_by_key(|l| light_kind(l));
    let mut packed: Vec<LightStd140> = sorted.into_iter().map(pack_light).collect();
    if packed.is_empty() {
        packed.push(LightStd140::default());
    }
    packed
}

/// One light, already in eye space (see [`crate::shading::eye_lights`], the single source of the
/// world-to-eye transform for lights).
pub fn pack_light(light: &EyeLight) -> LightStd140 {
    let kind = light_kind(light);
    // Only a spot with a cone has a cutoff (else 0, as documented on the field).
    let cos_cutoff = light
        .cos_cutoff
        .filter(|_| kind == LIGHT_SPOT)
        .unwrap_or(0.0) as f32;
    // A range too small for f32 stays a (tiny) range rather than turning into 0, "unbounded".
    let range = light
        .range
        .filter(|_| kind != LIGHT_DIRECTIONAL)
        .map_or(0.0, |r| (r as f32).max(f32::MIN_POSITIVE));
    let cos_inner = light
        .cos_inner
        .filter(|_| kind == LIGHT_SPOT)
        .map_or(HARD_CONE, |c| c as f32);
    LightStd140 {
        position: vec3(light.position),
        range,
        direction: vec3(light.direction),
        spot_cos_cutoff: cos_cutoff,
        color: vec3(light.color),
        spot_exponent: light.exponent as f32,
        attenuation: vec3(light.attenuation),
        spot_cos_inner: cos_inner,
    }
}

/// One material, as a `MaterialBlock` element.
pub fn pack_material(material: &Material) -> MaterialStd140 {
    MaterialStd140 {
        ambient: vec3(material.ambient),
        shininess: material.shininess as f32,
        diffuse: vec3(material.diffuse),
        specular: vec3(material.specular),
        emission: vec3(material.emission),
        ..Default::default()
    }
}

/// One material as a textured pipeline reads it (blocks.glsl's `SurfaceMaterial`): its factors
/// by kind, its map parameters (zero where it has no such map, which leaves the term exact), and
/// its two UV channels ([`crate::scene::texture::MaterialMaps::uv_channels`]).
pub fn pack_surface(material: &Material) -> SurfaceStd140 {
    use crate::scene::MaterialKind;
    let with = |v: DVec3, w: f64| {
        let [x, y, z] = vec3(v);
        [x, y, z, w as f32]
    };
    let s = &material.surface;
    let (ambient_shininess, diffuse_metallic, specular_roughness, emission_kind) = match s.kind {
        MaterialKind::Phong => (
            with(material.ambient, material.shininess),
            with(material.diffuse, 0.0),
            with(material.specular, 0.0),
            with(material.emission, f64::from(SURFACE_PHONG)),
        ),
        MaterialKind::MetallicRoughness(f) => (
            [0.0; 4],
            with(f.base_color, f.metallic),
            with(f.f0(), f.roughness),
            with(f.emissive * f.emissive_strength, f64::from(SURFACE_PBR)),
        ),
        MaterialKind::Unlit {
            base_color,
            emission,
        } => (
            [0.0; 4],
            with(base_color, 0.0),
            [0.0; 4],
            with(emission, f64::from(SURFACE_UNLIT)),
        ),
    };
    let maps = &s.maps;
    let params = [
        if maps.normal.is_some() {
            maps.normal_scale as f32
        } else {
            0.0
        },
        if maps.occlusion.is_some() {
            maps.occlusion_strength as f32
        } else {
            0.0
        },
        s.alpha_cutoff.map_or(-1.0, |c| c as f32),
        s.alpha as f32,
    ];
    let uv = maps.uv_channels();
    let rows = |k: usize| {
        let (set, transform) = uv.channels[k];
        let [u, v] = transform.rows();
        (
            [u[0] as f32, u[1] as f32, u[2] as f32, set as f32],
            [v[0] as f32, v[1] as f32, v[2] as f32, 0.0],
        )
    };
    let (channel0_u, channel0_v) = rows(0);
    let (channel1_u, channel1_v) = rows(1);
    let bits = uv
        .reads_second
        .iter()
        .enumerate()
        .fold(0u32, |acc, (k, &second)| acc | (u32::from(second) << k));
    SurfaceStd140 {
        ambient_shininess,
        diffuse_metallic,
        specular_roughness,
        emission_kind,
        params,
        channel0_u,
        channel0_v,
        channel1_u,
        channel1_v,
        channels: [bits, 0, 0, 0],
    }
}

/// Push constants for one part of object `index`: the camera-relative model-view composed in f64,
/// then rounded to f32, so a scene far from the origin loses no precision.
pub fn pack_draw(scene: &Scene, index: usize, material: usize, two_sided: bool) -> DrawPush {
    let model_view = scene.model_view(index);
    DrawPush {
        model_view: mat4(&model_view),
        normal_matrix: mat3_padded(&crate::scene::camera::normal_matrix(&model_view)),
        material: material as u32,
        two_sided: u32::from(two_sided),
    }
}
