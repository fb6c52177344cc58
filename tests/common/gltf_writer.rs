//! Writes the glTF 2.0 test files: a small builder over the JSON document and one binary buffer,
//! saved as `.gltf` with a `data:` URI, as `.gltf` with an external `.bin`, or as `.glb`. Every
//! valid file the tests write goes through the Khronos glTF-Validator (tests/gltf_validator.rs);
//! a test that needs an invalid file says so by its name in `INVALID_ON_PURPOSE` of that test.

#![allow(dead_code)] // each test binary uses a different part

use std::path::Path;

use serde_json::{json, Value};

/// A glTF document under construction with its binary buffer.
#[derive(Debug, Clone)]
pub struct Gltf {
    pub doc: Value,
    pub bin: Vec<u8>,
}

fn push(doc: &mut Value, key: &str, item: Value) -> usize {
    let list = doc
        .as_object_mut()
        .expect("the document is an object")
        .entry(key)
        .or_insert_with(|| json!([]));
    let array = list.as_array_mut().expect("a list");
    array.push(item);
    array.len() - 1
}

/// Standard base64 with padding (RFC 4648), for `data:` URIs.
pub fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = u32::from(b[0]) << 16 | u32::from(b[1]) << 8 | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ALPHABET[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

impl Default for Gltf {
    fn default() -> Self {
        Gltf::new()
    }
}

impl Gltf {
    pub fn new() -> Gltf {
        Gltf {
            doc: json!({"asset": {"version": "2.0", "generator": "illum tests"}}),
            bin: Vec::new(),
        }
    }

    /// Appends `bytes` (4-byte aligned) as a buffer view of buffer 0.
    pub fn view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        let mut view = json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len()});
        if let Some(target) = target {
            view["target"] = json!(target);
        }
        push(&mut self.doc, "bufferViews", view)
    }

    /// A VEC3 float accessor (with min and max, which POSITION requires).
    pub fn vec3(&mut self, values: &[[f32; 3]]) -> usize {
        let bytes: Vec<u8> = values
            .iter()
            .flatten()
            .flat_map(|c| c.to_le_bytes())
            .collect();
        let view = self.view(&bytes, Some(34962));
        let mut min = [f32::INFINITY; 3];
        let mut max = [f32::NEG_INFINITY; 3];
        for v in values {
            for k in 0..3 {
                min[k] = min[k].min(v[k]);
                max[k] = max[k].max(v[k]);
            }
        }
        push(
            &mut self.doc,
            "accessors",
            json!({"bufferView": view, "componentType": 5126, "count": values.len(),
                   "type": "VEC3", "min": min, "max": max}),
        )
    }

    /// A VEC2 float accessor (texture coordinates).
    pub fn vec2(&mut self, values: &[[f32; 2]]) -> usize {
        let bytes: Vec<u8> = values
            .iter()
            .flatten()
            .flat_map(|c| c.to_le_bytes())
            .collect();
        let view = self.view(&bytes, Some(34962));
        push(
            &mut self.doc,
            "accessors",
            json!({"bufferView": view, "componentType": 5126, "count": values.len(), "type": "VEC2"}),
        )
    }

    /// An index accessor of `component` (5121 u8, 5123 u16, 5125 u32).
    pub fn indices(&mut self, indices: &[u32], component: u32) -> usize {
        let bytes: Vec<u8> = match component {
            5121 => indices.iter().map(|&i| i as u8).collect(),
            5123 => indices
                .iter()
                .flat_map(|&i| (i as u16).to_le_bytes())
                .collect(),
            _ => indices.iter().flat_map(|&i| i.to_le_bytes()).collect(),
        };
        let view = self.view(&bytes, Some(34963));
        push(
            &mut self.doc,
            "accessors",
            json!({"bufferView": view, "componentType": component, "count": indices.len(),
                   "type": "SCALAR"}),
        )
    }

    pub fn add(&mut self, key: &str, item: Value) -> usize {
        push(&mut self.doc, key, item)
    }

    pub fn material(&mut self, material: Value) -> usize {
        self.add("materials", material)
    }

    /// A mesh of one primitive from `mesh` with `material`; NORMAL only when `normals`.
    pub fn mesh(&mut self, mesh: &MeshData, material: Option<usize>, normals: bool) -> usize {
        let positions = self.vec3(&mesh.positions);
        let mut attributes = json!({"POSITION": positions});
        if normals {
            attributes["NORMAL"] = json!(self.vec3(&mesh.normals));
        }
        let indices = self.indices(&mesh.indices, 5123);
        let mut primitive = json!({"attributes": attributes, "indices": indices});
        if let Some(m) = material {
            primitive["material"] = json!(m);
        }
        self.add("meshes", json!({"primitives": [primitive]}))
    }

    pub fn node(&mut self, node: Value) -> usize {
        self.add("nodes", node)
    }

    /// A KHR_lights_punctual light (declared used).
    pub fn light(&mut self, light: Value) -> usize {
        self.uses("KHR_lights_punctual");
        let doc = self.doc.as_object_mut().expect("object");
        let extensions = doc.entry("extensions").or_insert_with(|| json!({}));
        let lights = extensions
            .as_object_mut()
            .expect("object")
            .entry("KHR_lights_punctual")
            .or_insert_with(|| json!({"lights": []}));
        let list = lights["lights"].as_array_mut().expect("list");
        list.push(light);
        list.len() - 1
    }

    /// Declares an extension used.
    pub fn uses(&mut self, extension: &str) {
        let doc = self.doc.as_object_mut().expect("object");
        let used = doc.entry("extensionsUsed").or_insert_with(|| json!([]));
        let list = used.as_array_mut().expect("list");
        if !list.iter().any(|e| e == extension) {
            list.push(json!(extension));
        }
    }

    /// The default scene, of these root nodes.
    pub fn scene(&mut self, nodes: &[usize]) {
        let scene = self.add("scenes", json!({"nodes": nodes}));
        self.doc["scene"] = json!(scene);
    }

    fn with_buffer(&self, uri: Option<String>) -> Value {
        let mut doc = self.doc.clone();
        // (A document the fuzz test mutated into something other than an object is written as is.)
        if !self.bin.is_empty() && doc.is_object() {
            let mut buffer = json!({"byteLength": self.bin.len()});
            if let Some(uri) = uri {
                buffer["uri"] = json!(uri);
            }
            // Buffers after the file's own (`extraBuffers`, e.g. a meshopt fallback) follow it.
            let extra = doc
                .as_object_mut()
                .and_then(|o| o.remove("extraBuffers"))
                .and_then(|v| v.as_array().cloned())
                .unwrap_or_default();
            let mut buffers = vec![buffer];
            buffers.extend(extra);
            doc["buffers"] = json!(buffers);
        }
        doc
    }

    /// The `.gltf` text with the buffer as a `data:` URI.
    pub fn embedded(&self) -> String {
        let uri = format!("data:application/octet-stream;base64,{}", base64(&self.bin));
        serde_json::to_string_pretty(&self.with_buffer(Some(uri))).expect("JSON")
    }

    pub fn write_embedded(&self, path: &Path) {
        std::fs::write(path, self.embedded()).expect("write .gltf");
    }

    /// `path` (.gltf) and `bin_name` next to it.
    pub fn write_with_bin(&self, path: &Path, bin_name: &str) {
        let doc = self.with_buffer(Some(bin_name.to_string()));
        std::fs::write(path, serde_json::to_string_pretty(&doc).expect("JSON")).expect("write");
        let bin = path.with_file_name(bin_name);
        std::fs::write(bin, &self.bin).expect("write .bin");
    }

    /// The `.glb` bytes: header, JSON chunk (space-padded), BIN chunk (zero-padded).
    pub fn glb(&self) -> Vec<u8> {
        let mut json = serde_json::to_vec(&self.with_buffer(None)).expect("JSON");
        while !json.len().is_multiple_of(4) {
            json.push(b' ');
        }
        let mut bin = self.bin.clone();
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let mut out = Vec::new();
        out.extend_from_slice(b"glTF");
        out.extend(2u32.to_le_bytes());
        let total = 12 + 8 + json.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
        out.extend((total as u32).to_le_bytes());
        out.extend((json.len() as u32).to_le_bytes());
        out.extend(b"JSON");
        out.extend(&json);
        if !bin.is_empty() {
            out.extend((bin.len() as u32).to_le_bytes());
            out.extend(b"BIN\0");
            out.extend(&bin);
        }
        out
    }

    pub fn write_glb(&self, path: &Path) {
        std::fs::write(path, self.glb()).expect("write .glb");
    }
}

/// Triangle mesh data for the builder.
#[derive(Debug, Clone, Default)]
pub struct MeshData {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub indices: Vec<u32>,
}

/// The square x, z in [-h, h] at y = 0, facing +Y, as `n` x `n` quads (finer grids keep
/// interpolated positions close for the culling tests).
pub fn ground(h: f32, n: u32) -> MeshData {
    let mut m = MeshData::default();
    for j in 0..=n {
        for i in 0..=n {
            let x = -h + 2.0 * h * i as f32 / n as f32;
            let z = -h + 2.0 * h * j as f32 / n as f32;
            m.positions.push([x, 0.0, z]);
            m.normals.push([0.0, 1.0, 0.0]);
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            let (b, c, d) = (a + 1, a + n + 1, a + n + 2);
            // Counter-clockwise seen from +Y.
            m.indices.extend([a, c, b, b, c, d]);
        }
    }
    m
}

/// A cube of half-edge `h`, 24 vertices with flat normals.
pub fn cube(h: f32) -> MeshData {
    let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
        ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
        ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
        ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
        ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ([0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
    ];
    let mut m = MeshData::default();
    for (n, u, v) in faces {
        let base = m.positions.len() as u32;
        for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let p: [f32; 3] = std::array::from_fn(|k| h * (n[k] + su * u[k] + sv * v[k]));
            m.positions.push(p);
            m.normals.push(n);
        }
        m.indices
            .extend([base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    m
}

/// A UV sphere of `radius`, `segments` around and `rings` from pole to pole, smooth normals.
pub fn sphere(radius: f32, segments: u32, rings: u32) -> MeshData {
    let mut m = MeshData::default();
    for r in 0..=rings {
        let theta = std::f64::consts::PI * f64::from(r) / f64::from(rings);
        for s in 0..=segments {
            let phi = std::f64::consts::TAU * f64::from(s) / f64::from(segments);
            let n = [
                (theta.sin() * phi.cos()) as f32,
                theta.cos() as f32,
                (-theta.sin() * phi.sin()) as f32,
            ];
            m.positions.push(n.map(|c| c * radius));
            m.normals.push(n);
        }
    }
    for r in 0..rings {
        for s in 0..segments {
            let a = r * (segments + 1) + s;
            let (b, c, d) = (a + segments + 1, a + segments + 2, a + 1);
            if r != 0 {
                m.indices.extend([a, b, d]);
            }
            if r != rings - 1 {
                m.indices.extend([d, b, c]);
            }
        }
    }
    m
}

/// The rotation quaternion [x, y, z, w] that turns -Z (a light's or camera's forward) to `dir`.
pub fn facing(dir: [f64; 3]) -> [f64; 4] {
    let len = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
    let d = dir.map(|c| c / len);
    let from = [0.0, 0.0, -1.0];
    let dot = from[0] * d[0] + from[1] * d[1] + from[2] * d[2];
    if dot < -0.999_999 {
        return [0.0, 1.0, 0.0, 0.0];
    }
    let cross = [
        from[1] * d[2] - from[2] * d[1],
        from[2] * d[0] - from[0] * d[2],
        from[0] * d[1] - from[1] * d[0],
    ];
    let q = [cross[0], cross[1], cross[2], 1.0 + dot];
    let n = q.iter().map(|c| c * c).sum::<f64>().sqrt();
    q.map(|c| c / n)
}
