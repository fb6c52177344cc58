//! Bounds-checked accessor reading: positions and normals as `[f32; 3]`, indices as `u32`, from
//! any component type (normalised integers by the glTF rules), with byte strides and sparse
//! substitution. Every range is checked in 64-bit arithmetic against the bytes of its buffer view
//! and buffer before anything is read, so a bad offset, stride or count is an error naming the
//! accessor, never a panic; and memory is allocated only for elements whose bytes are present,
//! except for accessors without a buffer view (zeros, then sparse values), which draw on a budget
//! proportional to the bytes of the file ([`Budget`]).
//!
//! [`Reader`] decodes each accessor once per import and shares it (primitives often share their
//! POSITION or indices), and counts every decoded byte, the accessors' and the meshes' built from
//! them, against the per-file decoded-bytes budget (`--max-decoded-bytes`).

use std::collections::HashMap;
use std::sync::Arc;

use gltf::json::accessor::{ComponentType, Type};
use gltf::json::validation::Checked;
use gltf::json::Root;

use super::Fail;

/// Elements that accessors without a buffer view may allocate in one import: a fixed allowance
/// plus a multiple of the bytes read, so a tiny file cannot claim a billion zeros.
pub(super) struct Budget {
    left: u64,
}

impl Budget {
    /// Zero-filled elements allowed per byte of input, and at least.
    const PER_BYTE: u64 = 16;
    const AT_LEAST: u64 = 1 << 16;

    pub fn for_bytes(bytes: u64) -> Budget {
        Budget {
            left: Self::AT_LEAST.saturating_add(bytes.saturating_mul(Self::PER_BYTE)),
        }
    }

    fn take(&mut self, at: &str, count: u64) -> Result<(), Fail> {
        if count > self.left {
            return Err(Fail::at(
                at,
                format!(
                    "{count} elements without a bufferView would exceed what this file's size \
                     allows ({} more; {} per byte read, at least {})",
                    self.left,
                    Self::PER_BYTE,
                    Self::AT_LEAST
                ),
            ));
        }
        self.left -= count;
        Ok(())
    }
}

/// The document and its loaded buffers.
pub(super) struct Data<'a> {
    pub root: &'a Root,
    pub buffers: &'a [Vec<u8>],
    /// Per buffer view, its decoded bytes where it is compressed (EXT_meshopt_compression), which
    /// stand in for the view's range of its buffer.
    pub decoded: &'a [Option<Vec<u8>>],
}

fn component_size(c: ComponentType) -> u64 {
    match c {
        ComponentType::I8 | ComponentType::U8 => 1,
        ComponentType::I16 | ComponentType::U16 => 2,
        ComponentType::U32 | ComponentType::F32 => 4,
    }
}

/// Component `k` of the element at `bytes` as f64, normalised when `normalized` (glTF 2.0 §3.11).
fn component(bytes: &[u8], c: ComponentType, k: usize, normalized: bool) -> f64 {
    let size = component_size(c) as usize;
    let b = &bytes[k * size..(k + 1) * size];
    match c {
        ComponentType::I8 => {
            let v = f64::from(b[0] as i8);
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
        ComponentType::U8 => {
            let v = f64::from(b[0]);
            if normalized {
                v / 255.0
            } else {
                v
            }
        }
        ComponentType::I16 => {
            let v = f64::from(i16::from_le_bytes([b[0], b[1]]));
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        ComponentType::U16 => {
            let v = f64::from(u16::from_le_bytes([b[0], b[1]]));
            if normalized {
                v / 65535.0
            } else {
                v
            }
        }
        ComponentType::U32 => {
            let v = f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
            if normalized {
                v / 4294967295.0
            } else {
                v
            }
        }
        ComponentType::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
    }
}

/// The bytes of `count` elements of `size` bytes, `stride` apart, starting `offset` bytes into
/// buffer view `view`, after checking that they lie inside the view and the view inside its buffer.
fn view_range<'a>(
    data: &Data<'a>,
    at: &str,
    view: usize,
    offset: u64,
    count: u64,
    size: u64,
    stride: Option<u64>,
) -> Result<(&'a [u8], u64), Fail> {
    let v = data
        .root
        .buffer_views
        .get(view)
        .ok_or_else(|| Fail::at(at, format!("bufferView {view} does not exist")))?;
    let stride = stride.or(v.byte_stride.map(|s| s.0 as u64)).unwrap_or(size);
    if stride < size {
        return Err(Fail::at(
            format!("bufferViews[{view}].byteStride"),
            format!("{stride} is smaller than the {size}-byte elements read through it"),
        ));
    }
    let (buffer, view_start, view_length) = match data.decoded.get(view) {
        Some(Some(decoded)) => (decoded, 0, decoded.len() as u64),
        _ => (
            data.buffers
                .get(v.buffer.value())
                .ok_or_else(|| Fail::at(format!("bufferViews[{view}].buffer"), "no such buffer"))?,
            v.byte_offset.map_or(0, |o| o.0),
            v.byte_length.0,
        ),
    };
    let view_end = view_start
        .checked_add(view_length)
        .filter(|&end| end <= buffer.len() as u64)
        .ok_or_else(|| {
            Fail::at(
                format!("bufferViews[{view}]"),
                format!(
                    "bytes {view_start}..+{view_length} lie outside buffer {} ({} bytes)",
                    v.buffer.value(),
                    buffer.len()
                ),
            )
        })?;
    // The last element ends at offset + stride * (count - 1) + size.
    if count == 0 {
        return Ok((&[], stride));
    }
    let needed = stride
        .checked_mul(count - 1)
        .and_then(|s| s.checked_add(size))
        .and_then(|s| s.checked_add(offset));
    match needed {
        Some(needed) if needed <= view_length => {
            let start = (view_start + offset) as usize;
            let end = view_end.min(view_start + needed) as usize;
            Ok((&buffer[start..end], stride))
        }
        _ => Err(Fail::at(
            at,
            format!(
                "{count} elements of {size} bytes, {stride} apart, from byte {offset} lie outside \
                 bufferViews[{view}] ({view_length} bytes)"
            ),
        )),
    }
}

/// Reads accessor `index` as `N`-component elements of f64 (any component type; integer types as
/// their values, or normalised). `types` lists the accessor types accepted.
fn read<const N: usize>(
    data: &Data,
    budget: &mut Budget,
    index: usize,
    types: &[Type],
) -> Result<Vec<[f64; N]>, Fail> {
    let (at, a) = accessor(data, index)?;
    let (Checked::Valid(ty), Checked::Valid(c)) = (a.type_, a.component_type) else {
        return Err(Fail::at(&at, "invalid type or componentType"));
    };
    if !types.contains(&ty) {
        return Err(Fail::at(
            format!("{at}.type"),
            format!("{ty:?} is not what this attribute needs ({types:?})"),
        ));
    }
    let c = c.0;
    let components = ty.multiplicity();
    let size = component_size(c) * components as u64;
    let count = a.count.0;
    let take = components.min(N);
    let decode = |bytes: &[u8]| -> [f64; N] {
        let mut out = [0.0; N];
        for (k, slot) in out.iter_mut().enumerate().take(take) {
            *slot = component(bytes, c, k, a.normalized);
        }
        out
    };
    let mut values: Vec<[f64; N]> = match a.buffer_view {
        Some(view) => {
            let offset = a.byte_offset.map_or(0, |o| o.0);
            let (bytes, stride) = view_range(data, &at, view.value(), offset, count, size, None)?;
            (0..count as usize)
                .map(|i| decode(&bytes[i * stride as usize..]))
                .collect()
        }
        None => {
            budget.take(&at, count)?;
            vec![[0.0; N]; count as usize]
        }
    };
    if let Some(sparse) = &a.sparse {
        let at = format!("{at}.sparse");
        let n = sparse.count.0;
        let Checked::Valid(index_type) = sparse.indices.component_type else {
            return Err(Fail::at(format!("{at}.indices"), "invalid componentType"));
        };
        let index_type = index_type.0;
        let index_size = component_size(index_type);
        // Both arrays are tightly packed, `n` elements each.
        let packed = |what: &str, view, offset, element| {
            view_range(
                data,
                &format!("{at}.{what}"),
                view,
                offset,
                n,
                element,
                Some(element),
            )
        };
        let (indices, _) = packed(
            "indices",
            sparse.indices.buffer_view.value(),
            sparse.indices.byte_offset.0,
            index_size,
        )?;
        let (substitutes, _) = packed(
            "values",
            sparse.values.buffer_view.value(),
            sparse.values.byte_offset.0,
            size,
        )?;
        for k in 0..n as usize {
            let target = component(&indices[k * index_size as usize..], index_type, 0, false);
            let slot = values
                .get_mut(target as usize)
                .filter(|_| target < count as f64);
            let Some(slot) = slot else {
                return Err(Fail::at(
                    format!("{at}.indices"),
                    format!("index {target} (entry {k}) is out of range: the accessor has {count} elements"),
                ));
            };
            *slot = decode(&substitutes[k * size as usize..]);
        }
    }
    Ok(values)
}

/// A `VEC3` accessor (positions, normals) as f32, every component finite.
fn read_vec3(data: &Data, budget: &mut Budget, index: usize) -> Result<Vec<[f32; 3]>, Fail> {
    let values = read::<3>(data, budget, index, &[Type::Vec3])?;
    values
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let f = v.map(|c| c as f32);
            if f.iter().all(|c| c.is_finite()) {
                Ok(f)
            } else {
                Err(Fail::at(
                    format!("accessors[{index}]"),
                    format!("element {i} [{}, {}, {}] is not finite", v[0], v[1], v[2]),
                ))
            }
        })
        .collect()
}

/// A vertex attribute of one of `types` as `N` f32 components, every one finite; components the
/// accessor's type lacks take `fill`'s (a VEC3 colour gets alpha 1).
pub(super) fn read_floats<const N: usize>(
    data: &Data,
    budget: &mut Budget,
    index: usize,
    types: &[Type],
    fill: [f32; N],
) -> Result<Vec<[f32; N]>, Fail> {
    let values = read::<N>(data, budget, index, types)?;
    let (_, a) = accessor(data, index)?;
    let present = match a.type_ {
        Checked::Valid(ty) => ty.multiplicity().min(N),
        Checked::Invalid => 0,
    };
    values
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let mut f = fill;
            for (slot, c) in f.iter_mut().zip(v).take(present) {
                *slot = *c as f32;
            }
            if f.iter().all(|c| c.is_finite()) {
                Ok(f)
            } else {
                Err(Fail::at(
                    format!("accessors[{index}]"),
                    format!("element {i} {v:?} is not finite"),
                ))
            }
        })
        .collect()
}

/// A `SCALAR` index accessor of unsigned bytes, shorts or ints (glTF allows no other).
fn read_indices(data: &Data, budget: &mut Budget, index: usize) -> Result<Vec<u32>, Fail> {
    let (at, a) = accessor(data, index)?;
    match a.component_type {
        Checked::Valid(c)
            if matches!(
                c.0,
                ComponentType::U8 | ComponentType::U16 | ComponentType::U32
            ) && !a.normalized => {}
        _ => {
            return Err(Fail::at(
                format!("{at}.componentType"),
                "indices must be unsigned bytes, shorts or ints, not normalized",
            ))
        }
    }
    let values = read::<1>(data, budget, index, &[Type::Scalar])?;
    // Unsigned integers up to 2^32 - 1 are exact in f64.
    Ok(values.iter().map(|v| v[0] as u32).collect())
}

/// Accessor `index` and where it is (`accessors[i]`), or a refusal that says it does not exist.
fn accessor<'a>(data: &Data<'a>, index: usize) -> Result<(String, &'a gltf::json::Accessor), Fail> {
    let at = format!("accessors[{index}]");
    match data.root.accessors.get(index) {
        Some(a) => Ok((at, a)),
        None => Err(Fail::at(&at, "no such accessor")),
    }
}

/// The accessors of one import, each decoded at most once and shared, with the budgets of the
/// import: zero-filled elements ([`Budget`]) and decoded bytes.
pub(super) struct Reader<'a> {
    pub data: Data<'a>,
    /// Zero-filled elements (for the readers outside this cache: instancing).
    pub budget: Budget,
    decoded_left: u64,
    decoded_limit: u64,
    vec3: HashMap<usize, Arc<[[f32; 3]]>>,
    indices: HashMap<usize, Arc<[u32]>>,
}

impl<'a> Reader<'a> {
    /// A reader of `data`, whose file's bytes are `bytes_read`, allowed `max_decoded_bytes`.
    pub fn new(data: Data<'a>, bytes_read: u64, max_decoded_bytes: u64) -> Reader<'a> {
        Reader {
            data,
            budget: Budget::for_bytes(bytes_read),
            decoded_left: max_decoded_bytes,
            decoded_limit: max_decoded_bytes,
            vec3: HashMap::new(),
            indices: HashMap::new(),
        }
    }

    /// Counts `bytes` more decoded for `at` (an accessor, or a mesh being built) against the
    /// budget.
    pub fn decoded(&mut self, at: &str, bytes: u64) -> Result<(), Fail> {
        if bytes > self.decoded_left {
            return Err(Fail::at(
                at,
                format!(
                    "decoding would take more than the budget of {} bytes of mesh data per file \
                     ({} decoded so far; --max-decoded-bytes raises it)",
                    self.decoded_limit,
                    self.decoded_limit - self.decoded_left
                ),
            ));
        }
        self.decoded_left -= bytes;
        Ok(())
    }

    /// [`read_vec3`], decoded once.
    pub fn vec3(&mut self, index: usize) -> Result<Arc<[[f32; 3]]>, Fail> {
        if let Some(values) = self.vec3.get(&index) {
            return Ok(Arc::clone(values));
        }
        let values: Arc<[[f32; 3]]> = read_vec3(&self.data, &mut self.budget, index)?.into();
        self.decoded(&format!("accessors[{index}]"), size_of_val(&*values) as u64)?;
        self.vec3.insert(index, Arc::clone(&values));
        Ok(values)
    }

    /// [`read_indices`], decoded once.
    pub fn indices(&mut self, index: usize) -> Result<Arc<[u32]>, Fail> {
        if let Some(values) = self.indices.get(&index) {
            return Ok(Arc::clone(values));
        }
        let values: Arc<[u32]> = read_indices(&self.data, &mut self.budget, index)?.into();
        self.decoded(&format!("accessors[{index}]"), size_of_val(&*values) as u64)?;
        self.indices.insert(index, Arc::clone(&values));
        Ok(values)
    }
}
