//! Reflects the compiled SPIR-V of every lit-pass stage and checks each interface block (member
//! names, offsets, array strides and lengths, matrix strides, block sizes) against the Rust mirrors in
//! `illum::render::uniforms`, and the descriptor type of each binding (uniform blocks, the read-only
//! light storage buffer, which keeps std140 rules). A GLSL edit that is not mirrored in Rust (or the
//! reverse) fails here.

use std::mem::{offset_of, size_of};

use illum::gpu::shader::LitInterface;
use illum::render::uniforms::{
    DrawPush, FrameStd140, LightStd140, MaterialStd140, SurfaceStd140, MAX_MATERIALS,
};
use spirq::prelude::*;
use spirq::ty::{AccessType, DescriptorType};
use spirq::ty::{StructType, Type};

/// Expected members of a Rust mirror: (GLSL name, offset).
type Members = &'static [(&'static str, usize)];

const FRAME: Members = &[
    ("projection", offset_of!(FrameStd140, projection)),
    ("global_ambient", offset_of!(FrameStd140, global_ambient)),
    (
        "directional_count",
        offset_of!(FrameStd140, directional_count),
    ),
    ("point_count", offset_of!(FrameStd140, point_count)),
    ("spot_count", offset_of!(FrameStd140, spot_count)),
];
const LIGHT: Members = &[
    ("position", offset_of!(LightStd140, position)),
    ("range", offset_of!(LightStd140, range)),
    ("direction", offset_of!(LightStd140, direction)),
    ("spot_cos_cutoff", offset_of!(LightStd140, spot_cos_cutoff)),
    ("color", offset_of!(LightStd140, color)),
    ("spot_exponent", offset_of!(LightStd140, spot_exponent)),
    ("attenuation", offset_of!(LightStd140, attenuation)),
    ("spot_cos_inner", offset_of!(LightStd140, spot_cos_inner)),
];
const MATERIAL: Members = &[
    ("ambient", offset_of!(MaterialStd140, ambient)),
    ("shininess", offset_of!(MaterialStd140, shininess)),
    ("diffuse", offset_of!(MaterialStd140, diffuse)),
    ("_pad0", offset_of!(MaterialStd140, _pad0)),
    ("specular", offset_of!(MaterialStd140, specular)),
    ("_pad1", offset_of!(MaterialStd140, _pad1)),
    ("emission", offset_of!(MaterialStd140, emission)),
    ("_pad2", offset_of!(MaterialStd140, _pad2)),
];
const SURFACE: Members = &[
    (
        "ambient_shininess",
        offset_of!(SurfaceStd140, ambient_shininess),
    ),
    (
        "diffuse_metallic",
        offset_of!(SurfaceStd140, diffuse_metallic),
    ),
    (
        "specular_roughness",
        offset_of!(SurfaceStd140, specular_roughness),
    ),
    ("emission_kind", offset_of!(SurfaceStd140, emission_kind)),
    ("params", offset_of!(SurfaceStd140, params)),
    ("channel0_u", offset_of!(SurfaceStd140, channel0_u)),
    ("channel0_v", offset_of!(SurfaceStd140, channel0_v)),
    ("channel1_u", offset_of!(SurfaceStd140, channel1_u)),
    ("channel1_v", offset_of!(SurfaceStd140, channel1_v)),
    ("channels", offset_of!(SurfaceStd140, channels)),
];
const DRAW: Members = &[
    ("model_view", offset_of!(DrawPush, model_view)),
    ("normal_matrix", offset_of!(DrawPush, normal_matrix)),
    ("material", offset_of!(DrawPush, material)),
    ("two_sided", offset_of!(DrawPush, two_sided)),
];

fn reflect(spirv: &[u8]) -> EntryPoint {
    let words: Vec<u32> = spirv
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    let mut entries = ReflectConfig::new()
        .spv(words)
        .ref_all_rscs(true)
        .reflect()
        .expect("the build's SPIR-V reflects");
    assert_eq!(entries.len(), 1, "one entry point per stage");
    entries.remove(0)
}

fn as_struct(ty: &Type) -> &StructType {
    match ty {
        Type::Struct(s) => s,
        other => panic!("expected a struct, got {other:?}"),
    }
}

/// Checks a struct's members against `expected` and its size against `size`.
fn check_struct(what: &str, ty: &StructType, expected: Members, size: usize) {
    let actual: Vec<(Option<&str>, Option<usize>)> = ty
        .members
        .iter()
        .map(|m| (m.name.as_deref(), m.offset))
        .collect();
    assert_eq!(
        actual.len(),
        expected.len(),
        "{what}: member count (SPIR-V {actual:?})"
    );
    for ((name, offset), (want_name, want_offset)) in actual.iter().zip(expected) {
        // Names survive because build.rs does not strip debug info; order and names must match.
        assert_eq!(*name, Some(*want_name), "{what}: member order/name");
        assert_eq!(*offset, Some(*want_offset), "{what}.{want_name}: offset");
    }
    assert_eq!(
        Type::Struct(ty.clone()).nbyte(),
        Some(size),
        "{what}: block size"
    );
}

fn check_matrices(what: &str, ty: &StructType) {
    for member in &ty.members {
        if let Type::Matrix(m) = &member.ty {
            assert_eq!(
                m.stride,
                Some(16),
                "{what}.{:?}: matrix column stride",
                member.name
            );
        }
    }
}

/// The block type at set 0, `binding`, checked to have descriptor type `want`.
fn descriptor(entry: &EntryPoint, binding: u32, want: &DescriptorType) -> Option<Type> {
    descriptor_in(entry, 0, binding, want)
}

fn descriptor_in(
    entry: &EntryPoint,
    set: u32,
    binding: u32,
    want: &DescriptorType,
) -> Option<Type> {
    entry.vars.iter().find_map(|var| match var {
        Variable::Descriptor {
            desc_bind,
            desc_ty,
            ty,
            ..
        } if desc_bind.set() == set && desc_bind.bind() == binding => {
            assert_eq!(desc_ty, want, "binding {binding}: descriptor type");
            Some(ty.clone())
        }
        _ => None,
    })
}

/// The single array member of a block wrapping `T name[N]`: (element struct, length, stride).
fn array_member(ty: &StructType) -> (StructType, Option<u32>, Option<usize>) {
    assert_eq!(ty.members.len(), 1);
    match &ty.members[0].ty {
        Type::Array(a) => (as_struct(&a.element_ty).clone(), a.nelement, a.stride),
        other => panic!("expected an array, got {other:?}"),
    }
}

/// Checks every block `spirv` declares against its Rust mirror; with `all`, each of them must be
/// there. Returns how many blocks it checked.
fn check_stage_blocks(stage: &str, spirv: &[u8], all: bool) -> usize {
    let entry = reflect(spirv);
    let mut checked = 0;
    let mut present = |what: &str, found: bool| {
        assert!(found || !all, "{stage}: {what}");
        checked += usize::from(found);
        found
    };

    let uniform = DescriptorType::UniformBuffer();
    let frame = descriptor(&entry, 0, &uniform);
    if present("FrameBlock at binding 0", frame.is_some()) {
        let frame = frame.expect("present");
        let frame = as_struct(&frame);
        check_struct(
            &format!("{stage} FrameBlock"),
            frame,
            FRAME,
            size_of::<FrameStd140>(),
        );
        check_matrices(&format!("{stage} FrameBlock"), frame);
    }

    // Read-only, so the vertex stage may bind it without vertexPipelineStoresAndAtomics.
    let storage = DescriptorType::StorageBuffer(AccessType::ReadOnly);
    let lights = descriptor(&entry, 1, &storage);
    if present("LightBuffer at binding 1", lights.is_some()) {
        let lights = lights.expect("present");
        let (light, count, stride) = array_member(as_struct(&lights));
        assert_eq!(count, None, "{stage}: LightBuffer.lights is runtime-sized");
        assert_eq!(
            stride,
            Some(size_of::<LightStd140>()),
            "{stage}: Light array stride"
        );
        check_struct(
            &format!("{stage} Light"),
            &light,
            LIGHT,
            size_of::<LightStd140>(),
        );
    }

    let materials = descriptor(&entry, 2, &uniform);
    if present("MaterialBlock at binding 2", materials.is_some()) {
        let materials = materials.expect("present");
        let (material, count, stride) = array_member(as_struct(&materials));
        assert_eq!(count, Some(MAX_MATERIALS as u32), "{stage}: MAX_MATERIALS");
        assert_eq!(
            stride,
            Some(size_of::<MaterialStd140>()),
            "{stage}: Material array stride"
        );
        check_struct(
            &format!("{stage} Material"),
            &material,
            MATERIAL,
            size_of::<MaterialStd140>(),
        );
    }

    // A textured build's SurfaceBlock, at the material set (MATERIAL_SET = 2) binding 0.
    if let Some(surfaces) = descriptor_in(&entry, 2, 0, &uniform) {
        let (surface, count, stride) = array_member(as_struct(&surfaces));
        assert_eq!(count, Some(MAX_MATERIALS as u32), "{stage}: MAX_MATERIALS");
        assert_eq!(
            stride,
            Some(size_of::<SurfaceStd140>()),
            "{stage}: SurfaceMaterial array stride"
        );
        check_struct(
            &format!("{stage} SurfaceMaterial"),
            &surface,
            SURFACE,
            size_of::<SurfaceStd140>(),
        );
    }

    let push = entry
        .vars
        .iter()
        .any(|v| matches!(v, Variable::PushConstant { .. }));
    if present("DrawBlock push constants", push) {
        check_push_block(stage, &entry);
    }
    checked
}

fn check_stage(stage: &str, spirv: &[u8]) {
    assert_eq!(check_stage_blocks(stage, spirv, true), 4, "{stage}");
}

fn check_push_block(stage: &str, entry: &EntryPoint) {
    let push = entry
        .vars
        .iter()
        .find_map(|var| match var {
            Variable::PushConstant { ty, .. } => Some(ty.clone()),
            _ => None,
        })
        .unwrap_or_else(|| panic!("{stage}: DrawBlock push constants"));
    let push = as_struct(&push);
    check_struct(
        &format!("{stage} DrawBlock"),
        push,
        DRAW,
        size_of::<DrawPush>(),
    );
    check_matrices(&format!("{stage} DrawBlock"), push);
}

/// A vertex stage that reads every block: Gouraud's, and the one that copies the material and
/// four lights into flat outputs.
#[test]
fn vertex_stage_blocks_match_rust() {
    let flat = LitInterface::Fragment {
        position: true,
        flat_lights: 4,
    };
    for (stage, interface) in [
        ("lit.vert (Gouraud)", LitInterface::Gouraud),
        ("lit.vert (flat)", flat),
    ] {
        check_stage(stage, interface.vertex().expect("built"));
    }
}

/// The fragment stages that read every block (the material and the lights per fragment: the
/// generic pipeline's lights, the bench's material).
#[test]
fn fragment_stage_blocks_match_rust() {
    let every = LitInterface::MaterialPerFragment { position: true };
    check_stage("lit.frag", every.fragment().expect("built"));
}

#[test]
fn gbuffer_stage_blocks_match_rust() {
    // The G-buffer stage reads no block (the material index comes flat); the optimiser drops
    // the unused ones.
    let entry = reflect(illum::gpu::shader::GBUFFER_FRAG);
    assert!(
        !entry.vars.iter().any(|v| matches!(
            v,
            Variable::Descriptor { .. } | Variable::PushConstant { .. }
        )),
        "{:?}",
        entry.vars
    );
}

#[test]
fn fp16_fragment_stage_blocks_match_rust() {
    let every = LitInterface::MaterialPerFragment { position: true };
    check_stage("lit_fp16.frag", every.fragment_fp16().expect("built"));
}

/// Every build of lit.vert and lit.frag reflects, and whatever blocks it declares match Rust.
#[test]
fn every_lit_build_reflects_and_its_blocks_match_rust() {
    for interface in LitInterface::all() {
        let stage = format!("{interface:?}");
        let mut builds = vec![("vert", interface.vertex()), ("frag", interface.fragment())];
        // The fp16 variant is the bench's, for untextured scenes: textured builds have none.
        if !interface.is_textured() {
            builds.push(("fp16 frag", interface.fragment_fp16()));
        }
        for (kind, spirv) in builds {
            check_stage_blocks(&format!("{stage} {kind}"), spirv.expect("built"), false);
        }
    }
}

/// Samplers, and the interface locations of the surface varyings (vertex inputs 2 to 5, fragment
/// inputs 10 to 12), that a build declares.
fn surface_interface(
    spirv: &[u8],
    input_locations: std::ops::RangeInclusive<u32>,
) -> (usize, usize) {
    let entry = reflect(spirv);
    let samplers = entry
        .vars
        .iter()
        .filter(|v| {
            matches!(v, Variable::Descriptor { desc_ty, .. }
                if *desc_ty == DescriptorType::CombinedImageSampler())
        })
        .count();
    let inputs = entry
        .vars
        .iter()
        .filter(|v| {
            matches!(v, Variable::Input { location, .. }
                if input_locations.contains(&location.loc()))
        })
        .count();
    (samplers, inputs)
}

/// A scene pays only for what it uses: no untextured build declares a sampler, a UV vertex
/// input or a surface varying, and every textured build declares its maps and UVs.
#[test]
fn untextured_builds_declare_no_sampler_and_no_surface_varying() {
    for interface in LitInterface::all() {
        let vertex = interface.vertex().expect("built");
        let fragment = interface.fragment().expect("built");
        let (_, uv_inputs) = surface_interface(vertex, 2..=5);
        let (samplers, surface_inputs) = surface_interface(fragment, 10..=12);
        if let LitInterface::Textured { tangent, .. } = interface {
            // The normal map is read only where the interface carries the tangent.
            let maps = if tangent { 6 } else { 5 };
            assert_eq!(samplers, maps, "{interface:?}: the maps");
            assert!(uv_inputs >= 2 && surface_inputs >= 1, "{interface:?}");
        } else {
            assert_eq!(
                (samplers, uv_inputs, surface_inputs),
                (0, 0, 0),
                "{interface:?} declares texture state"
            );
        }
    }
}

/// The interfaces with AOV builds (`ILLUM_AOV`): those a scene with extra outputs is drawn with.
fn aov_interfaces() -> Vec<LitInterface> {
    LitInterface::all()
        .into_iter()
        .filter(|i| {
            matches!(
                i,
                LitInterface::Gouraud
                    | LitInterface::Fragment { position: true, .. }
                    | LitInterface::Textured { .. }
            )
        })
        .collect()
}

/// The output locations a build declares, sorted.
fn output_locations(spirv: &[u8]) -> Vec<u32> {
    let mut locations: Vec<u32> = reflect(spirv)
        .vars
        .iter()
        .filter_map(|v| match v {
            Variable::Output { location, .. } => Some(location.loc()),
            _ => None,
        })
        .collect();
    locations.sort();
    locations
}

/// A scene without extra outputs pays nothing for them: no build it runs declares a fragment
/// output beside the colour; every AOV build reflects, its blocks match Rust, and its fragment
/// stage declares the outputs at their fixed locations (aov.glsl: 1 to 5, UV's 4 only textured).
#[test]
fn only_aov_builds_declare_extra_outputs() {
    for interface in LitInterface::all() {
        let fragment = interface.fragment().expect("built");
        assert_eq!(output_locations(fragment), [0], "{interface:?}");
    }
    let interfaces = aov_interfaces();
    assert_eq!(interfaces.len(), 1 + 5 + 20);
    for interface in interfaces {
        let stage = format!("{interface:?} (AOV)");
        for instanced in [false, true] {
            let vertex = interface.aov_vertex(instanced).expect("built");
            check_stage_blocks(&format!("{stage} vert"), vertex, false);
        }
        let fragment = interface.aov_fragment().expect("built");
        check_stage_blocks(&format!("{stage} frag"), fragment, false);
        let expected: &[u32] = if interface.is_textured() {
            &[0, 1, 2, 3, 4, 5]
        } else {
            &[0, 1, 2, 3, 5]
        };
        assert_eq!(output_locations(fragment), expected, "{stage}");
    }
}

/// `shaders/coverage.comp` (coverage under MSAA): its push block matches `CoveragePush`, its set
/// binds the multisampled IDs as a combined image sampler, the object map read-only and the
/// fractions write-only, each a runtime array of 4-byte words.
#[test]
fn coverage_pass_blocks_match_rust() {
    use illum::gpu::shader::COVERAGE_COMP;
    use illum::render::coverage::CoveragePush;
    const PUSH: Members = &[
        ("extent", offset_of!(CoveragePush, extent)),
        ("samples", offset_of!(CoveragePush, samples)),
        ("object_count", offset_of!(CoveragePush, object_count)),
    ];
    let entry = reflect(COVERAGE_COMP);
    descriptor_in(&entry, 0, 0, &DescriptorType::CombinedImageSampler())
        .expect("the IDs' samples at binding 0");
    for (binding, access) in [(1, AccessType::ReadOnly), (2, AccessType::WriteOnly)] {
        let block = descriptor_in(&entry, 0, binding, &DescriptorType::StorageBuffer(access))
            .unwrap_or_else(|| panic!("a storage buffer at binding {binding}"));
        let block = as_struct(&block);
        assert_eq!(block.members.len(), 1, "binding {binding}");
        match &block.members[0].ty {
            Type::Array(a) => {
                assert_eq!(a.nelement, None, "binding {binding}: runtime-sized");
                assert_eq!(a.stride, Some(4), "binding {binding}: 4-byte words");
            }
            other => panic!("binding {binding}: expected an array, got {other:?}"),
        }
    }
    let push = entry
        .vars
        .iter()
        .find_map(|var| match var {
            Variable::PushConstant { ty, .. } => Some(ty.clone()),
            _ => None,
        })
        .expect("CoveragePush push constants");
    check_struct(
        "CoveragePush",
        as_struct(&push),
        PUSH,
        size_of::<CoveragePush>(),
    );
}
