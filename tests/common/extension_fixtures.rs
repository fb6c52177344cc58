//! glTF files with the geometry extensions illum decodes, each beside the plain file it must draw
//! exactly like: EXT_meshopt_compression (a cube's vertices and indices compressed with the
//! `meshopt` crate's encoders, a fallback buffer that holds nothing), KHR_mesh_quantization (the
//! cube's positions as normalized shorts under a node scale) and EXT_mesh_gpu_instancing (a grid
//! of instances against the same grid of nodes). The Khronos glTF-Validator checks all of them
//! (tests/gltf_validator.rs).

#![allow(dead_code)] // each test binary uses a different part

use serde_json::json;

use super::gltf_fixtures::dielectric;
use super::gltf_writer::{cube, Gltf};

/// (name, the file with the extension, the plain file it must draw like).
pub fn all() -> Vec<(&'static str, Gltf, Gltf)> {
    vec![
        ("meshopt", meshopt_cube(), plain_cube()),
        ("quantized", quantized_cube(), plain_cube()),
        ("instanced", instanced_grid(), node_grid()),
    ]
}

fn material(g: &mut Gltf) -> usize {
    g.material(dielectric([0.8, 0.5, 0.3], 0.5, false))
}

/// The cube of half-edge 0.5 under a rotated node.
pub fn plain_cube() -> Gltf {
    let mut g = Gltf::new();
    let m = material(&mut g);
    let mesh = g.mesh(&cube(0.5), Some(m), true);
    let node = g.node(json!({"mesh": mesh, "rotation": [0.2, 0.3, 0.1, 0.927]}));
    g.scene(&[node]);
    g
}

/// The same cube with its vertex stream (position and normal, 24 bytes each) and its indices
/// compressed: buffer 0 holds the streams, buffer 1 is the fallback the views point into.
pub fn meshopt_cube() -> Gltf {
    #[repr(C)]
    #[derive(Clone, Copy, Default)]
    struct Vertex {
        position: [f32; 3],
        normal: [f32; 3],
    }
    let data = cube(0.5);
    let vertices: Vec<Vertex> = data
        .positions
        .iter()
        .zip(&data.normals)
        .map(|(&position, &normal)| Vertex { position, normal })
        .collect();
    let vertex_stream = meshopt::encode_vertex_buffer(&vertices).expect("encode vertices");
    let index_stream =
        meshopt::encode_index_buffer(&data.indices, vertices.len()).expect("encode indices");
    let mut g = Gltf::new();
    g.uses("EXT_meshopt_compression");
    g.doc["extensionsRequired"] = json!(["EXT_meshopt_compression"]);
    // Buffer 0 (the file's own buffer): the two compressed streams, 4-byte aligned.
    let vertex_at = g.bin.len();
    g.bin.extend_from_slice(&vertex_stream);
    while !g.bin.len().is_multiple_of(4) {
        g.bin.push(0);
    }
    let index_at = g.bin.len();
    g.bin.extend_from_slice(&index_stream);
    while !g.bin.len().is_multiple_of(4) {
        g.bin.push(0);
    }
    let vertex_bytes = vertices.len() * 24;
    let index_bytes = data.indices.len() * 4;
    let vertex_view = g.add(
        "bufferViews",
        json!({"buffer": 1, "byteOffset": 0, "byteLength": vertex_bytes, "byteStride": 24,
               "target": 34962,
               "extensions": {"EXT_meshopt_compression": {"buffer": 0, "byteOffset": vertex_at,
                   "byteLength": vertex_stream.len(), "byteStride": 24,
                   "count": vertices.len(), "mode": "ATTRIBUTES"}}}),
    );
    let index_view = g.add(
        "bufferViews",
        json!({"buffer": 1, "byteOffset": vertex_bytes, "byteLength": index_bytes,
               "target": 34963,
               "extensions": {"EXT_meshopt_compression": {"buffer": 0, "byteOffset": index_at,
                   "byteLength": index_stream.len(), "byteStride": 4,
                   "count": data.indices.len(), "mode": "TRIANGLES"}}}),
    );
    let position = g.add(
        "accessors",
        json!({"bufferView": vertex_view, "componentType": 5126, "count": vertices.len(),
               "type": "VEC3", "min": [-0.5, -0.5, -0.5], "max": [0.5, 0.5, 0.5]}),
    );
    let normal = g.add(
        "accessors",
        json!({"bufferView": vertex_view, "byteOffset": 12, "componentType": 5126,
               "count": vertices.len(), "type": "VEC3"}),
    );
    let indices = g.add(
        "accessors",
        json!({"bufferView": index_view, "componentType": 5125, "count": data.indices.len(),
               "type": "SCALAR"}),
    );
    let m = material(&mut g);
    let mesh = g.add(
        "meshes",
        json!({"primitives": [{"attributes": {"POSITION": position, "NORMAL": normal},
               "indices": indices, "material": m}]}),
    );
    let node = g.node(json!({"mesh": mesh, "rotation": [0.2, 0.3, 0.1, 0.927]}));
    g.scene(&[node]);
    // The fallback buffer: declared, holding nothing (`Gltf` writes buffer 0 itself).
    g.doc["extraBuffers"] = json!([{"byteLength": vertex_bytes + index_bytes,
        "extensions": {"EXT_meshopt_compression": {"fallback": true}}}]);
    g
}

/// The cube with positions as normalized shorts (x 32767 / 0.5) and normals as normalized
/// bytes, the node scaled by 0.5 x 32767 / 32767: KHR_mesh_quantization.
pub fn quantized_cube() -> Gltf {
    let data = cube(0.5);
    let mut g = Gltf::new();
    g.uses("KHR_mesh_quantization");
    g.doc["extensionsRequired"] = json!(["KHR_mesh_quantization"]);
    let positions: Vec<u8> = data
        .positions
        .iter()
        .flat_map(|p| {
            // Each position of ±0.5 as ±32767, padded to 8 bytes (attributes are 4-byte aligned).
            let q = p.map(|c| (c * 2.0 * 32767.0).round() as i16);
            [q[0], q[1], q[2], 0].into_iter().flat_map(i16::to_le_bytes)
        })
        .collect();
    let normals: Vec<u8> = data
        .normals
        .iter()
        .flat_map(|n| {
            let q = n.map(|c| (c * 127.0).round() as i8);
            [q[0] as u8, q[1] as u8, q[2] as u8, 0]
        })
        .collect();
    let pv = g.view(&positions, Some(34962));
    g.doc["bufferViews"][pv]["byteStride"] = json!(8);
    let nv = g.view(&normals, Some(34962));
    g.doc["bufferViews"][nv]["byteStride"] = json!(4);
    let position = g.add(
        "accessors",
        json!({"bufferView": pv, "componentType": 5122, "normalized": true,
               "count": data.positions.len(), "type": "VEC3",
               "min": [-32767, -32767, -32767], "max": [32767, 32767, 32767]}),
    );
    let normal = g.add(
        "accessors",
        json!({"bufferView": nv, "componentType": 5120, "normalized": true,
               "count": data.normals.len(), "type": "VEC3"}),
    );
    let indices = g.indices(&data.indices, 5123);
    let m = material(&mut g);
    let mesh = g.add(
        "meshes",
        json!({"primitives": [{"attributes": {"POSITION": position, "NORMAL": normal},
               "indices": indices, "material": m}]}),
    );
    // Normalized ±1 back to ±0.5: the node's scale.
    let inner = g.node(json!({"mesh": mesh, "scale": [0.5, 0.5, 0.5]}));
    let node = g.node(json!({"children": [inner], "rotation": [0.2, 0.3, 0.1, 0.927]}));
    g.scene(&[node]);
    g
}

/// The instance transforms of the grid: 3 x 3 cubes, each turned and scaled a little.
fn grid() -> Vec<([f32; 3], [f32; 4], [f32; 3])> {
    let mut out = Vec::new();
    for j in 0..3 {
        for i in 0..3 {
            let angle = 0.2 * (i + 3 * j) as f32;
            let (s, c) = (angle / 2.0).sin_cos();
            out.push((
                [i as f32 * 1.4 - 1.4, j as f32 * 1.4 - 1.4, 0.0],
                [0.0, s, 0.0, c],
                [0.4 + 0.05 * i as f32; 3],
            ));
        }
    }
    out
}

/// The grid as one node with EXT_mesh_gpu_instancing.
pub fn instanced_grid() -> Gltf {
    let mut g = Gltf::new();
    g.uses("EXT_mesh_gpu_instancing");
    let m = material(&mut g);
    let mesh = g.mesh(&cube(1.0), Some(m), true);
    let grid = grid();
    let t: Vec<[f32; 3]> = grid.iter().map(|i| i.0).collect();
    let s: Vec<[f32; 3]> = grid.iter().map(|i| i.2).collect();
    let translation = g.vec3(&t);
    let scale = g.vec3(&s);
    let bytes: Vec<u8> = grid
        .iter()
        .flat_map(|i| i.1)
        .flat_map(f32::to_le_bytes)
        .collect();
    let view = g.view(&bytes, None);
    let rotation = g.add(
        "accessors",
        json!({"bufferView": view, "componentType": 5126, "count": grid.len(), "type": "VEC4"}),
    );
    // Instance attributes have no vertex target.
    for a in [translation, scale] {
        let v = g.doc["accessors"][a]["bufferView"].as_u64().unwrap_or(0) as usize;
        g.doc["bufferViews"][v]
            .as_object_mut()
            .map(|o| o.remove("target"));
    }
    let node = g.node(
        json!({"mesh": mesh, "extensions": {"EXT_mesh_gpu_instancing":
        {"attributes": {"TRANSLATION": translation, "ROTATION": rotation, "SCALE": scale}}}}),
    );
    g.scene(&[node]);
    g
}

/// The same grid as nine nodes, each with a mesh of its own (the same cube), so that they are
/// drawn as nine separate draws rather than instances of one.
pub fn node_grid() -> Gltf {
    let mut g = Gltf::new();
    let m = material(&mut g);
    let nodes: Vec<usize> = grid()
        .into_iter()
        .map(|(t, r, s)| {
            let mesh = g.mesh(&cube(1.0), Some(m), true);
            g.node(json!({"mesh": mesh, "translation": t, "rotation": r, "scale": s}))
        })
        .collect();
    g.scene(&nodes);
    g
}
