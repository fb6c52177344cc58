//! Reading a glTF file into a validated document and its buffers, refusing what illum cannot load
//! before the `gltf` crate sees it: a GLB container is split here (the crate's own GLB reader
//! computes with the header's length unchecked), required extensions are checked against what
//! illum supports, and every buffer URI is checked (percent-encoding, scheme, absolute paths)
//! because the crate panics on a percent-encoding that does not decode to UTF-8. The file and its
//! external buffers are read by [`crate::input::read_referenced`] (regular files only, confinement,
//! at most `byteLength` bytes of a buffer and the per-file budget); `data:` URIs and the GLB binary
//! chunk are decoded by the crate. Images are never read.

use std::path::Path;

use gltf::json;

use super::Fail;
use crate::input::{read_referenced, ReadPolicy};

/// Extensions a file may require: KHR_lights_punctual (lights), KHR_materials_specular and
/// KHR_materials_emissive_strength (material factors), KHR_texture_transform (map UVs),
/// KHR_materials_unlit, KHR_mesh_quantization (integer attributes, which the accessor reader takes
/// in every component type), EXT_mesh_gpu_instancing, EXT_meshopt_compression (decoded with
/// `meshopt`), and KHR_materials_ior, which only changes what illum does not model. Anything else required (Draco, meshopt, mesh quantization, texture
/// transforms...) changes the geometry or appearance in ways illum cannot draw.
pub(super) const SUPPORTED_REQUIRED: [&str; 9] = [
    "KHR_lights_punctual",
    "KHR_materials_specular",
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_texture_transform",
    "KHR_materials_unlit",
    "KHR_mesh_quantization",
    "EXT_mesh_gpu_instancing",
    "EXT_meshopt_compression",
];

/// The GLB magic and the chunk types of the glTF 2.0 binary container.
const GLB_MAGIC: &[u8; 4] = b"glTF";
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

/// A document and its loaded buffers.
pub(super) struct Loaded {
    pub document: gltf::Document,
    /// One per `buffers[]` entry, each at least `byteLength` long.
    pub buffers: Vec<Vec<u8>>,
    /// Bytes read: the file and every external buffer (bounds what may be allocated without
    /// bytes to back it).
    pub bytes_read: u64,
}

/// Reads and validates `path` (.gltf or .glb; the content decides, not the extension), reading
/// it and its buffers under `policy`.
pub(super) fn load(path: &Path, policy: &ReadPolicy) -> Result<Loaded, Fail> {
    let bytes = read_referenced(path, policy, None)
        .map_err(|e| Fail::file(format!("cannot read glTF file: {}", e.reason())))?;
    let (json_bytes, blob) = if bytes.starts_with(GLB_MAGIC) {
        split_glb(&bytes)?
    } else {
        (&bytes[..], None)
    };
    let mut root: json::Root = json::deserialize::from_slice(json_bytes)
        .map_err(|e| Fail::file(format!("not a glTF 2.0 document: {e}")))?;
    check_version(&root)?;
    for (i, name) in root.extensions_required.iter().enumerate() {
        if !SUPPORTED_REQUIRED.contains(&name.as_str()) {
            return Err(Fail::at(
                format!("extensionsRequired[{i}]"),
                format!(
                    "the file requires {name}, which illum does not support (supported: {})",
                    SUPPORTED_REQUIRED.join(", ")
                ),
            ));
        }
    }
    // Checked above; the crate's own list lacks KHR_materials_specular even with its feature on.
    root.extensions_required.clear();
    for (i, buffer) in root.buffers.iter().enumerate() {
        if let Some(uri) = &buffer.uri {
            check_uri(uri).map_err(|message| Fail::at(format!("buffers[{i}].uri"), message))?;
        }
    }
    check_positions(&root)?;
    let document = gltf::Document::from_json(root).map_err(validation_failure)?;

    let base = path.parent().unwrap_or(Path::new(""));
    let mut blob = blob.map(<[u8]>::to_vec);
    let mut bytes_read = bytes.len() as u64;
    let mut buffers = Vec::with_capacity(document.buffers().len());
    for buffer in document.buffers() {
        let at = format!("buffers[{}]", buffer.index());
        if super::meshopt::is_fallback(document.as_json(), buffer.index()) {
            // EXT_meshopt_compression's fallback: its views are decoded from another buffer.
            buffers.push(Vec::new());
            continue;
        }
        let data = match buffer.source() {
            gltf::buffer::Source::Uri(uri) if !uri.starts_with("data:") => {
                // Checked above: a relative path whose percent-encoding decodes.
                let relative = percent_decode(uri).map_err(|m| Fail::at(format!("{at}.uri"), m))?;
                let file = base.join(relative);
                let data =
                    read_referenced(&file, policy, Some(buffer.length() as u64)).map_err(|e| {
                        Fail::at(format!("{at}.uri"), format!("cannot load the buffer: {e}"))
                    })?;
                bytes_read += data.len() as u64;
                data
            }
            source => {
                gltf::buffer::Data::from_source_and_blob(source, Some(base), &mut blob)
                    .map_err(|e| Fail::at(at.clone(), format!("cannot load the buffer: {e}")))?
                    .0
            }
        };
        if data.len() < buffer.length() {
            return Err(Fail::at(
                format!("{at}.byteLength"),
                format!(
                    "{} bytes claimed, but the buffer holds only {}",
                    buffer.length(),
                    data.len()
                ),
            ));
        }
        buffers.push(data);
    }
    Ok(Loaded {
        document,
        buffers,
        bytes_read,
    })
}

/// Every primitive's POSITION names an accessor that exists: the crate's validation indexes the
/// accessors with it unchecked (gltf-json 1.4.1, `primitive_validate_hook`), and panics otherwise
/// (found by `fuzz/`'s glTF target).
fn check_positions(root: &json::Root) -> Result<(), Fail> {
    use json::validation::Checked;
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (k, primitive) in mesh.primitives.iter().enumerate() {
            let position = primitive
                .attributes
                .get(&Checked::Valid(json::mesh::Semantic::Positions));
            if let Some(index) = position.filter(|a| a.value() >= root.accessors.len()) {
                return Err(Fail::at(
                    format!("meshes[{m}].primitives[{k}].attributes.POSITION"),
                    format!(
                        "accessors[{}] does not exist (the file has {} accessors)",
                        index.value(),
                        root.accessors.len()
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// `asset.version` must be 2.x: glTF 1.0 files parse as JSON but mean something else.
fn check_version(root: &json::Root) -> Result<(), Fail> {
    let version = &root.asset.version;
    let major = version.split('.').next().unwrap_or("");
    if major != "2" {
        return Err(Fail::at(
            "asset.version",
            format!("{version:?} is not glTF 2.0 (illum reads glTF 2.x only)"),
        ));
    }
    Ok(())
}

/// The first few validation errors of the crate, each with its JSON path.
fn validation_failure(error: gltf::Error) -> Fail {
    match error {
        gltf::Error::Validation(errors) => {
            const SHOWN: usize = 3;
            let mut parts: Vec<String> = errors
                .iter()
                .take(SHOWN)
                .map(|(path, e)| format!("{path}: {e}"))
                .collect();
            if errors.len() > SHOWN {
                parts.push(format!("and {} more", errors.len() - SHOWN));
            }
            let (at, message) = match errors.first() {
                Some((path, _)) if errors.len() == 1 => {
                    (path.to_string(), format!("{}", errors[0].1))
                }
                _ => (String::new(), format!("invalid glTF: {}", parts.join("; "))),
            };
            Fail::at(at, message)
        }
        other => Fail::file(format!("invalid glTF: {other}")),
    }
}

/// Splits a GLB container into its JSON chunk and its optional binary chunk, checking every
/// length against the bytes present.
fn split_glb(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), Fail> {
    let word = |at: usize| -> Option<u32> {
        let b = bytes.get(at..at.checked_add(4)?)?;
        Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let glb = |message: String| Fail::file(format!("not a valid GLB file: {message}"));
    let version = word(4).ok_or_else(|| glb("the 12-byte header is cut short".into()))?;
    if version != 2 {
        return Err(glb(format!("container version {version}, expected 2")));
    }
    let length = word(8).ok_or_else(|| glb("the 12-byte header is cut short".into()))? as usize;
    if length < 12 || length > bytes.len() {
        return Err(glb(format!(
            "the header gives a length of {length} bytes; the file has {}",
            bytes.len()
        )));
    }
    let mut chunks: Vec<(u32, &[u8])> = Vec::new();
    let mut at = 12usize;
    while at < length {
        let (Some(chunk_length), Some(kind)) = (word(at), word(at + 4)) else {
            return Err(glb(format!("chunk header at byte {at} is cut short")));
        };
        let start = at + 8;
        let end = start
            .checked_add(chunk_length as usize)
            .filter(|&end| end <= length)
            .ok_or_else(|| {
                glb(format!(
                    "chunk at byte {at} claims {chunk_length} bytes; {} remain",
                    length.saturating_sub(start)
                ))
            })?;
        chunks.push((kind, &bytes[start..end]));
        // Chunks are 4-byte aligned; the padding is counted in their length.
        at = end;
    }
    match chunks.as_slice() {
        [(CHUNK_JSON, json), rest @ ..] => {
            let bin = rest
                .iter()
                .find(|(kind, _)| *kind == CHUNK_BIN)
                .map(|(_, d)| *d);
            // The padding is spaces; some writers pad with zeros, which JSON parsers refuse.
            let end = json.iter().rposition(|&b| b != 0).map_or(0, |i| i + 1);
            Ok((&json[..end], bin))
        }
        _ => Err(glb("the first chunk must be the JSON chunk".into())),
    }
}

/// A buffer URI illum will load: a `data:` URI, or a relative path whose percent-encoding decodes
/// to UTF-8. Absolute paths and other schemes (`file:`, `http:`) are refused.
pub(super) fn check_uri(uri: &str) -> Result<(), String> {
    if uri.starts_with("data:") {
        return Ok(());
    }
    if let Some(colon) = uri.find(':') {
        let scheme = &uri[..colon];
        return Err(format!(
            "{uri:?}: the URI scheme {scheme:?} is not supported: only data: URIs and paths relative \
             to the glTF file are loaded"
        ));
    }
    let decoded = percent_decode(uri)?;
    if decoded.starts_with('/') || decoded.starts_with('\\') {
        return Err(format!(
            "{uri:?} is an absolute path: buffers must be data: URIs or paths relative to the glTF file"
        ));
    }
    Ok(())
}

/// Decodes `%XX` escapes, refusing a `%` not followed by two hex digits and a result that is not
/// UTF-8.
pub(super) fn percent_decode(uri: &str) -> Result<String, String> {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| {
                    format!("{uri:?}: bad percent-encoding at byte {i}: '%' must be followed by two hex digits")
                })?;
            out.push(hex);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out)
        .map_err(|_| format!("{uri:?}: the percent-encoding does not decode to UTF-8 text"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uris_are_checked_before_the_crate_sees_them() {
        assert!(check_uri("data:application/octet-stream;base64,AAAA").is_ok());
        assert!(check_uri("mesh.bin").is_ok());
        assert!(check_uri("../shared/mesh%20data.bin").is_ok());
        for (bad, says) in [
            ("mesh%FF.bin", "UTF-8"),
            ("mesh%2.bin", "percent-encoding"),
            ("mesh%", "percent-encoding"),
            ("http://example.com/a.bin", "\"http\""),
            ("file:///etc/passwd", "\"file\""),
            ("/etc/passwd", "absolute"),
            ("%2Fetc/passwd", "absolute"),
        ] {
            let message = check_uri(bad).unwrap_err();
            assert!(message.contains(says), "{bad}: {message}");
        }
    }

    fn glb(json: &[u8], bin: Option<&[u8]>, claimed: Option<u32>) -> Vec<u8> {
        let mut body = Vec::new();
        body.extend((json.len() as u32).to_le_bytes());
        body.extend(CHUNK_JSON.to_le_bytes());
        body.extend(json);
        if let Some(bin) = bin {
            body.extend((bin.len() as u32).to_le_bytes());
            body.extend(CHUNK_BIN.to_le_bytes());
            body.extend(bin);
        }
        let mut out = GLB_MAGIC.to_vec();
        out.extend(2u32.to_le_bytes());
        out.extend(claimed.unwrap_or(12 + body.len() as u32).to_le_bytes());
        out.extend(body);
        out
    }

    #[test]
    fn glb_chunks_are_split_with_every_length_checked() {
        let file = glb(b"{}  ", Some(&[1, 2, 3, 4]), None);
        let (json, bin) = split_glb(&file).expect("valid");
        assert_eq!((json, bin), (&b"{}  "[..], Some(&[1u8, 2, 3, 4][..])));
        let zero_padded = glb(b"{}\0\0", None, None);
        assert_eq!(split_glb(&zero_padded).expect("valid").0, b"{}");
        for (bytes, says) in [
            (glb(b"{}  ", None, Some(4)), "length of 4"),
            (glb(b"{}  ", None, Some(1 << 30)), "length of"),
            (b"glTF\x02\x00".to_vec(), "cut short"),
            (glb(b"{}  ", None, None)[..16].to_vec(), "length of"),
        ] {
            let message = split_glb(&bytes)
                .err()
                .map(|f| f.message)
                .unwrap_or_default();
            assert!(message.contains(says), "{message}");
        }
        let mut lying = glb(b"{}  ", None, None);
        lying[12..16].copy_from_slice(&1000u32.to_le_bytes());
        let message = split_glb(&lying)
            .err()
            .map(|f| f.message)
            .unwrap_or_default();
        assert!(message.contains("claims 1000 bytes"), "{message}");
    }
}
