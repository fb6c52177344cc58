//! Reflects `cull_lights.comp` and `lit_tiled.frag` and checks the culling pass's blocks (member
//! names, offsets, array strides, block sizes, descriptor types) against the Rust mirrors in
//! `illum::render::cull_pass`, like `tests/std140_layout.rs` does for the lit pass.

use std::mem::{offset_of, size_of};

use illum::gpu::shader::{CULL_LIGHTS_COMP, LIT_TILED_FRAG};
use illum::render::cull_pass::{CullLightStd430, CullPush, TileGridStd140, TileStats};
use illum::render::uniforms::LightStd140;
use spirq::prelude::*;
use spirq::ty::{AccessType, DescriptorType, StructType, Type};

type Members = &'static [(&'static str, usize)];

/// Where `cull_lights.comp`'s `cull_light` takes each field of its four RGBA32F texels: (texel,
/// component) → byte offset 16 texel + 4 component of the std430 `CullLight`.
const CULL_LIGHT_TEXELS: &[(&str, usize, usize)] = &[
    ("position", offset_of!(CullLightStd430, position), 0),
    ("intensity", offset_of!(CullLightStd430, intensity), 12),
    ("direction", offset_of!(CullLightStd430, direction), 16),
    ("cos_cutoff", offset_of!(CullLightStd430, cos_cutoff), 28),
    ("attenuation", offset_of!(CullLightStd430, attenuation), 32),
    ("exponent", offset_of!(CullLightStd430, exponent), 44),
    ("range", offset_of!(CullLightStd430, range), 48),
];
const TILE_STATS: Members = &[
    ("kept", offset_of!(TileStats, kept)),
    ("zero", offset_of!(TileStats, zero)),
    ("dropped_bound", offset_of!(TileStats, dropped_bound)),
    ("tau", offset_of!(TileStats, tau)),
];
const PUSH: Members = &[
    (
        "inverse_projection",
        offset_of!(CullPush, inverse_projection),
    ),
    ("extent", offset_of!(CullPush, extent)),
    ("tiles_x", offset_of!(CullPush, tiles_x)),
    ("light_count", offset_of!(CullPush, light_count)),
    ("epsilon", offset_of!(CullPush, epsilon)),
    ("clear_depth", offset_of!(CullPush, clear_depth)),
    ("tiles_y", offset_of!(CullPush, tiles_y)),
    ("list_capacity", offset_of!(CullPush, list_capacity)),
];
const TILE_GRID: Members = &[
    ("origin", offset_of!(TileGridStd140, origin)),
    ("tiles_x", offset_of!(TileGridStd140, tiles_x)),
    ("list_capacity", offset_of!(TileGridStd140, list_capacity)),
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
    assert_eq!(entries.len(), 1);
    entries.remove(0)
}

fn as_struct(ty: &Type) -> &StructType {
    match ty {
        Type::Struct(s) => s,
        other => panic!("expected a struct, got {other:?}"),
    }
}

fn check_struct(what: &str, ty: &StructType, expected: Members, size: usize) {
    let actual: Vec<(Option<&str>, Option<usize>)> = ty
        .members
        .iter()
        .map(|m| (m.name.as_deref(), m.offset))
        .collect();
    assert_eq!(actual.len(), expected.len(), "{what}: members {actual:?}");
    for ((name, offset), (want_name, want_offset)) in actual.iter().zip(expected) {
        assert_eq!(*name, Some(*want_name), "{what}: member order/name");
        assert_eq!(*offset, Some(*want_offset), "{what}.{want_name}: offset");
    }
    assert_eq!(Type::Struct(ty.clone()).nbyte(), Some(size), "{what}: size");
}

/// The block at (`set`, `binding`), checked to have descriptor type `want`.
fn descriptor(entry: &EntryPoint, set: u32, binding: u32, want: &DescriptorType) -> Type {
    entry
        .vars
        .iter()
        .find_map(|var| match var {
            Variable::Descriptor {
                desc_bind,
                desc_ty,
                ty,
                ..
            } if desc_bind.set() == set && desc_bind.bind() == binding => {
                assert_eq!(
                    desc_ty, want,
                    "set {set} binding {binding}: descriptor type"
                );
                Some(ty.clone())
            }
            _ => None,
        })
        .unwrap_or_else(|| panic!("no descriptor at set {set} binding {binding}"))
}

/// A block wrapping one runtime-sized array: (element struct or None for a scalar, stride).
fn runtime_array(ty: &Type) -> (Option<StructType>, Option<usize>) {
    let block = as_struct(ty);
    assert_eq!(block.members.len(), 1);
    match &block.members[0].ty {
        Type::Array(a) => {
            assert_eq!(a.nelement, None, "runtime-sized");
            let element = match &*a.element_ty {
                Type::Struct(s) => Some(s.clone()),
                _ => None,
            };
            (element, a.stride)
        }
        other => panic!("expected an array, got {other:?}"),
    }
}

#[test]
fn cull_pass_blocks_match_rust() {
    let entry = reflect(CULL_LIGHTS_COMP);
    // The lights are read as four RGBA32F texels each (a gather per texel on lavapipe).
    descriptor(&entry, 0, 1, &DescriptorType::UniformTexelBuffer());
    assert_eq!(size_of::<CullLightStd430>(), 4 * 16);
    for (field, offset, texel_byte) in CULL_LIGHT_TEXELS {
        assert_eq!(offset, texel_byte, "CullLight.{field}");
    }

    let lists = descriptor(
        &entry,
        0,
        2,
        &DescriptorType::StorageBuffer(AccessType::WriteOnly),
    );
    assert_eq!(runtime_array(&lists).1, Some(4), "list words");

    let stats = descriptor(
        &entry,
        0,
        3,
        &DescriptorType::StorageBuffer(AccessType::WriteOnly),
    );
    let (tile, stride) = runtime_array(&stats);
    assert_eq!(stride, Some(size_of::<TileStats>()));
    check_struct(
        "TileStats",
        &tile.expect("a struct"),
        TILE_STATS,
        size_of::<TileStats>(),
    );

    let push = entry
        .vars
        .iter()
        .find_map(|var| match var {
            Variable::PushConstant { ty, .. } => Some(ty.clone()),
            _ => None,
        })
        .expect("CullPush push constants");
    check_struct("CullPush", as_struct(&push), PUSH, size_of::<CullPush>());
}

/// The tiled lit pass reads the tile lists and the lights through texel buffers (the lists as
/// `R32_UINT` words, the lights as the std140 `Light` array seen as four RGBA32F texels each, whose
/// fields `LIGHT_*` in `shaders/include/lighting.glsl` take from fixed texels and components), and
/// the tile grid from a std140 block that mirrors `TileGridStd140`.
#[test]
fn tiled_fragment_stage_reads_lists_and_light_texels() {
    let entry = reflect(LIT_TILED_FRAG);
    descriptor(&entry, 1, 0, &DescriptorType::UniformTexelBuffer());
    descriptor(&entry, 1, 1, &DescriptorType::UniformTexelBuffer());
    // The tile grid (origin, tiles across, list capacity) is read at run time, so one pipeline
    // serves every image size and viewport offset.
    let grid = descriptor(&entry, 1, 2, &DescriptorType::UniformBuffer());
    check_struct(
        "TileGridBlock",
        as_struct(&grid),
        TILE_GRID,
        size_of::<TileGridStd140>(),
    );
    // texel 0: position, range; 1: direction, cutoff; 2: colour, exponent; 3: attenuation,
    // inner cosine.
    assert_eq!(size_of::<LightStd140>(), 4 * 16);
    for (field, offset, texel_byte) in [
        ("position", offset_of!(LightStd140, position), 0),
        ("range", offset_of!(LightStd140, range), 12),
        ("direction", offset_of!(LightStd140, direction), 16),
        (
            "spot_cos_cutoff",
            offset_of!(LightStd140, spot_cos_cutoff),
            16 + 12,
        ),
        ("color", offset_of!(LightStd140, color), 32),
        (
            "spot_exponent",
            offset_of!(LightStd140, spot_exponent),
            32 + 12,
        ),
        ("attenuation", offset_of!(LightStd140, attenuation), 48),
        (
            "spot_cos_inner",
            offset_of!(LightStd140, spot_cos_inner),
            48 + 12,
        ),
    ] {
        assert_eq!(offset, texel_byte, "Light.{field}");
    }
}

/// The culling pass's workgroup memory as compiled: the host sizes it (`CullShape::new`, within
/// `maxComputeSharedMemorySize`) from `shading::constants`, so the shader must declare exactly
/// `CULL_SHARED_SCALARS` scalar `uint`s, one `uint` array of `CULL_BINS` (the histogram), and the
/// two arrays sized by specialisation constants (the held lights and the survivor mask). Read from
/// the SPIR-V words: OpTypeInt, OpTypeArray, OpConstant, OpSpecConstant, OpTypePointer, OpVariable.
#[test]
fn the_culling_pass_shared_memory_is_what_the_host_sizes() {
    use illum::shading::constants::{CULL_BINS, CULL_SHARED_SCALARS};
    use std::collections::HashMap;

    let words: Vec<u32> = CULL_LIGHTS_COMP
        .chunks_exact(4)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    assert_eq!(words[0], 0x0723_0203, "SPIR-V magic");
    const WORKGROUP: u32 = 4;
    let (mut uints, mut constants, mut spec_constants) = (Vec::new(), HashMap::new(), Vec::new());
    let (mut arrays, mut pointers) = (HashMap::new(), HashMap::new());
    let (mut scalars, mut fixed_arrays, mut spec_arrays) = (0u32, Vec::new(), 0u32);
    let mut at = 5;
    while at < words.len() {
        let (count, opcode) = ((words[at] >> 16) as usize, words[at] & 0xffff);
        let op = &words[at..at + count];
        match opcode {
            // OpTypeInt result width signedness
            21 if op[2] == 32 && op[3] == 0 => uints.push(op[1]),
            // OpConstant type result value
            43 => {
                constants.insert(op[2], op[3]);
            }
            // OpSpecConstant type result default
            50 => spec_constants.push(op[2]),
            // OpTypeArray result element length
            28 => {
                arrays.insert(op[1], (op[2], op[3]));
            }
            // OpTypePointer result storage type
            32 if op[2] == WORKGROUP => {
                pointers.insert(op[1], op[3]);
            }
            // OpVariable type result storage
            59 if op[3] == WORKGROUP => {
                let pointee = pointers[&op[1]];
                if uints.contains(&pointee) {
                    scalars += 1;
                } else if let Some(&(element, length)) = arrays.get(&pointee) {
                    assert!(uints.contains(&element), "a shared array of another type");
                    if spec_constants.contains(&length) {
                        spec_arrays += 1;
                    } else {
                        fixed_arrays.push(constants[&length]);
                    }
                } else {
                    panic!("a shared variable of a type the host does not size: {pointee}");
                }
            }
            _ => {}
        }
        assert!(count > 0, "a zero-length instruction");
        at += count;
    }
    assert_eq!(scalars, CULL_SHARED_SCALARS, "shared uint scalars");
    assert_eq!(fixed_arrays, [CULL_BINS], "fixed-size shared arrays");
    assert_eq!(
        spec_arrays, 2,
        "shared arrays sized by specialisation constants"
    );
}
