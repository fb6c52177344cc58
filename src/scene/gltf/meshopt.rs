//! EXT_meshopt_compression: buffer views whose bytes are meshoptimizer's compressed streams, decoded
//! with the `meshopt` crate's decoders (vertex attributes, triangle indices, index sequences, and
//! the octahedral, quaternion, exponential and colour filters) into the bytes the view stands for.
//! The decoded views then stand in for the view's own bytes, so the accessor reader checks every
//! range as it does for any view. The fallback buffer such a file declares (`"fallback": true`, no
//! URI) holds nothing and is not loaded.
//!
//! The decoders are meshoptimizer's C++, which is "safe to use for untrusted input" (it checks every
//! length and never writes past the destination it is given); illum sizes that destination from
//! the extension's `count` and `byteStride`, after bounding them.

use gltf::json::Root;
use serde::Deserialize;

use super::Fail;

/// Bytes a decoded view may take per byte of its compressed stream, besides a fixed allowance:
/// meshoptimizer's streams rarely compress past 10:1, so a tiny stream cannot claim gigabytes.
const PER_COMPRESSED_BYTE: u64 = 64;
const AT_LEAST: u64 = 1 << 20;

/// The extension object of a buffer view.
#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct Compressed {
    buffer: usize,
    #[serde(default)]
    byte_offset: u64,
    byte_length: u64,
    byte_stride: u64,
    count: u64,
    mode: String,
    #[serde(default = "no_filter")]
    filter: String,
}

fn no_filter() -> String {
    "NONE".to_string()
}

/// Whether buffer `index` is a meshopt fallback buffer (no data to load).
pub(super) fn is_fallback(root: &Root, index: usize) -> bool {
    root.buffers
        .get(index)
        .and_then(|b| b.extensions.as_ref())
        .and_then(|e| e.others.get("EXT_meshopt_compression"))
        .and_then(|v| v.get("fallback"))
        .and_then(serde_json::Value::as_bool)
        .unwrap_or(false)
}

/// Per buffer view, its decoded bytes where it is compressed.
pub(super) fn decode_views(root: &Root, buffers: &[Vec<u8>]) -> Result<Vec<Option<Vec<u8>>>, Fail> {
    root.buffer_views
        .iter()
        .enumerate()
        .map(|(i, view)| {
            let Some(value) = view
                .extensions
                .as_ref()
                .and_then(|e| e.others.get("EXT_meshopt_compression"))
            else {
                return Ok(None);
            };
            let at = format!("bufferViews[{i}].extensions.EXT_meshopt_compression");
            let c: Compressed =
                serde_json::from_value(value.clone()).map_err(|e| Fail::at(&at, e.to_string()))?;
            decode(&at, &c, buffers).map(Some)
        })
        .collect()
}

fn decode(at: &str, c: &Compressed, buffers: &[Vec<u8>]) -> Result<Vec<u8>, Fail> {
    let source = buffers
        .get(c.buffer)
        .ok_or_else(|| Fail::at(format!("{at}.buffer"), "no such buffer"))?;
    let encoded = c
        .byte_offset
        .checked_add(c.byte_length)
        .filter(|&end| end <= source.len() as u64)
        .map(|end| &source[c.byte_offset as usize..end as usize])
        .ok_or_else(|| {
            Fail::at(
                at,
                format!(
                    "bytes {}..+{} lie outside buffer {} ({} bytes)",
                    c.byte_offset,
                    c.byte_length,
                    c.buffer,
                    source.len()
                ),
            )
        })?;
    let size = c
        .count
        .checked_mul(c.byte_stride)
        .ok_or_else(|| Fail::at(at, "count x byteStride overflows"))?;
    let allowed = AT_LEAST.saturating_add(c.byte_length.saturating_mul(PER_COMPRESSED_BYTE));
    if size > allowed {
        return Err(Fail::at(
            at,
            format!(
                "{} elements of {} bytes ({size} bytes) from a {}-byte stream: more than a \
                 stream may decode to ({PER_COMPRESSED_BYTE} bytes per byte, at least {AT_LEAST})",
                c.count, c.byte_stride, c.byte_length
            ),
        ));
    }
    let (count, stride) = (c.count as usize, c.byte_stride as usize);
    let mut out = vec![0u8; size as usize];
    let code = match c.mode.as_str() {
        "ATTRIBUTES" => {
            if stride == 0 || stride % 4 != 0 || stride > 256 {
                return Err(Fail::at(
                    format!("{at}.byteStride"),
                    format!("{stride}: attributes need a multiple of 4 up to 256"),
                ));
            }
            // SAFETY: `out` holds exactly count * stride bytes and the decoder writes no more;
            // `encoded` is a live slice of its stated length.
            unsafe {
                meshopt::ffi::meshopt_decodeVertexBuffer(
                    out.as_mut_ptr().cast(),
                    count,
                    stride,
                    encoded.as_ptr(),
                    encoded.len(),
                )
            }
        }
        "TRIANGLES" | "INDICES" => {
            if !(stride == 2 || stride == 4) || (c.mode == "TRIANGLES" && count % 3 != 0) {
                return Err(Fail::at(
                    at,
                    format!(
                        "{} of {count} indices of {stride} bytes: indices are 2 or 4 bytes, \
                         triangles a multiple of 3",
                        c.mode
                    ),
                ));
            }
            let decoder = if c.mode == "TRIANGLES" {
                meshopt::ffi::meshopt_decodeIndexBuffer
            } else {
                meshopt::ffi::meshopt_decodeIndexSequence
            };
            // SAFETY: as above, with `count` indices of `stride` bytes.
            unsafe {
                decoder(
                    out.as_mut_ptr().cast(),
                    count,
                    stride,
                    encoded.as_ptr(),
                    encoded.len(),
                )
            }
        }
        other => {
            return Err(Fail::at(
                format!("{at}.mode"),
                format!("{other:?} is not ATTRIBUTES, TRIANGLES or INDICES"),
            ))
        }
    };
    if code != 0 {
        return Err(Fail::at(
            at,
            format!("the stream does not decode (meshoptimizer {code})"),
        ));
    }
    let filter_stride_ok = match c.filter.as_str() {
        "NONE" => true,
        "OCTAHEDRAL" | "COLOR" => stride == 4 || stride == 8,
        "QUATERNION" => stride == 8,
        "EXPONENTIAL" => stride % 4 == 0,
        other => {
            return Err(Fail::at(
                format!("{at}.filter"),
                format!("{other:?} is not a filter illum decodes"),
            ))
        }
    };
    if !filter_stride_ok || (c.filter != "NONE" && c.mode != "ATTRIBUTES") {
        return Err(Fail::at(
            format!("{at}.filter"),
            format!(
                "{} does not apply to {} of stride {stride}",
                c.filter, c.mode
            ),
        ));
    }
    let buffer = out.as_mut_ptr().cast();
    // SAFETY: each filter rewrites `count` elements of `stride` bytes in place, a stride it
    // accepts (checked above), inside `out`.
    unsafe {
        match c.filter.as_str() {
            "OCTAHEDRAL" => meshopt::ffi::meshopt_decodeFilterOct(buffer, count, stride),
            "QUATERNION" => meshopt::ffi::meshopt_decodeFilterQuat(buffer, count, stride),
            "EXPONENTIAL" => meshopt::ffi::meshopt_decodeFilterExp(buffer, count, stride),
            "COLOR" => meshopt::ffi::meshopt_decodeFilterColor(buffer, count, stride),
            _ => {}
        }
    }
    Ok(out)
}
