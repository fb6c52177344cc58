//! Reflects the compiled SPIR-V of every lit-pass stage and checks each interface block (member
//! names, offsets, array strides and lengths, matrix strides, block sizes) against the Rust mirrors in
//! `illum::render::uniforms`, and the descriptor type of each binding (uniform blocks, the read-only
//! light storage buffer, which keeps std140 rules). A GLSL edit that is not mirrored in Rust (or the
//! reverse) fails here.

use std::mem::{offset_of, size_of};

use illum::gpu::shader::{LIT_FRAG, LIT_VERT};
use illum::render::uniforms::{DrawPush, FrameStd140, LightStd140, MaterialStd140, MAX_MATERIALS};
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
    entry.vars.iter().find_map(|var| match var {
        Variable::Descriptor {
            desc_bind,
            desc_ty,
            ty,
            ..
        } if desc_bind.set() == 0 && desc_bind.bind() == binding => {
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

fn check_stage(stage: &str, spirv: &[u8]) {
    let entry = reflect(spirv);

    let uniform = DescriptorType::UniformBuffer();
    let frame = descriptor(&entry, 0, &uniform)
        .unwrap_or_else(|| panic!("{stage}: FrameBlock at binding 0"));
    let frame = as_struct(&frame);
    check_struct(
        &format!("{stage} FrameBlock"),
        frame,
        FRAME,
        size_of::<FrameStd140>(),
    );
    check_matrices(&format!("{stage} FrameBlock"), frame);

    // Read-only, so the vertex stage may bind it without vertexPipelineStoresAndAtomics.
    let storage = DescriptorType::StorageBuffer(AccessType::ReadOnly);
    let lights = descriptor(&entry, 1, &storage)
        .unwrap_or_else(|| panic!("{stage}: LightBuffer at binding 1"));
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

    let materials = descriptor(&entry, 2, &uniform)
        .unwrap_or_else(|| panic!("{stage}: MaterialBlock at binding 2"));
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

    check_push_block(stage, &entry);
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

#[test]
fn vertex_stage_blocks_match_rust() {
    check_stage("lit.vert", LIT_VERT);
}

#[test]
fn fragment_stage_blocks_match_rust() {
    check_stage("lit.frag", LIT_FRAG);
}

#[test]
fn gbuffer_stage_blocks_match_rust() {
    // The G-buffer stage reads only the draw block; the optimiser drops the unused uniform blocks.
    let entry = reflect(illum::gpu::shader::GBUFFER_FRAG);
    check_push_block("gbuffer.frag", &entry);
}

#[test]
fn fp16_fragment_stage_blocks_match_rust() {
    check_stage("lit_fp16.frag", illum::gpu::shader::LIT_FP16_FRAG);
}
