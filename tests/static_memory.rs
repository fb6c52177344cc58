//! Static scene buffers (mesh vertices, surface attributes, indices) in device-local memory
//! through a staging copy, the path a discrete GPU takes, forced on lavapipe
//! (`StaticMemory::DeviceLocal`): the same images as the host-visible path, bit for bit, under
//! the validation layer with synchronisation validation; a mesh bigger than the 16 MiB staging
//! buffer goes through it in several submissions; and on lavapipe's unified memory `Auto` keeps
//! the direct path.

mod common;

use std::path::Path;

use illum::render::{Renderer, StaticMemory};
use illum::scene::{Mesh, MeshPart, OutputFormat, Scene, VertexAttributes};

fn example(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name);
    Scene::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// A `n` x `n` vertex grid in the z = 0 plane, facing +Z: (n - 1)² quads.
fn grid(n: u32) -> Mesh {
    let mut positions = Vec::new();
    for y in 0..n {
        for x in 0..n {
            let f = |i: u32| i as f32 / (n - 1) as f32 * 2.0 - 1.0;
            positions.push([f(x), f(y), 0.0]);
        }
    }
    let mut indices = Vec::new();
    for y in 0..n - 1 {
        for x in 0..n - 1 {
            let i = y * n + x;
            indices.extend([i, i + 1, i + n, i + 1, i + n + 1, i + n]);
        }
    }
    Mesh {
        name: "grid".to_string(),
        normals: vec![[0.0, 0.0, 1.0]; positions.len()],
        positions,
        parts: vec![MeshPart {
            first_index: 0,
            index_count: indices.len() as u32,
        }],
        indices,
        closed: false,
        attributes: VertexAttributes::default(),
    }
}

/// `scene` rendered with `placement`: its RGBA32F pixels and the bytes staged.
fn render(scene: &Scene, placement: StaticMemory) -> (Vec<f32>, u64) {
    common::with_validated_context(|context| {
        let mut renderer = Renderer::new(context).expect("renderer");
        renderer.set_static_memory(placement);
        let image = renderer.render(scene, OutputFormat::Rgba8).expect("render");
        (image.rgba, renderer.stats().static_bytes_staged)
    })
}

#[test]
fn device_local_meshes_render_the_same_image_as_host_visible_ones() {
    for name in ["showcase.toml", "textured.toml"] {
        let scene = example(name);
        let (direct, none) = render(&scene, StaticMemory::HostVisible);
        let (staged, bytes) = render(&scene, StaticMemory::DeviceLocal);
        assert_eq!(none, 0, "{name}: the host-visible path stages nothing");
        let mesh_bytes: u64 = scene
            .meshes
            .iter()
            .map(|m| (m.positions.len() * 24 + m.indices.len() * 4) as u64)
            .sum();
        assert!(
            bytes >= mesh_bytes,
            "{name}: {bytes} bytes staged of {mesh_bytes}"
        );
        assert!(
            direct == staged,
            "{name}: the staged meshes draw another image"
        );
        let lit = direct.chunks_exact(4).filter(|p| p[0] != direct[0]).count();
        assert!(lit * 10 > direct.len() / 4, "{name}: the scene is missing");
    }
}

#[test]
fn a_mesh_bigger_than_the_staging_buffer_is_copied_in_several_submissions() {
    let mut scene = common::scene(
        "static_memory_grid",
        "[image]\nwidth = 64\nheight = 48\n[camera]\neye = [0, 0, 3]\n\
         [[objects]]\nmesh = \"plane\"\n[[lights]]\ntype = \"directional\"\n",
    );
    // 1000² vertices: 24 MB of vertices and 24 MB of indices, about three staging buffers.
    scene.meshes[0] = grid(1000);
    let (direct, _) = render(&scene, StaticMemory::HostVisible);
    let (staged, bytes) = render(&scene, StaticMemory::DeviceLocal);
    assert!(bytes > 2 * (16 << 20), "{bytes} bytes staged");
    assert!(direct == staged, "the chunked copy draws another image");
}

#[test]
fn unified_memory_keeps_the_direct_path_by_default() {
    let scene = example("showcase.toml");
    let (_, bytes) = render(&scene, StaticMemory::Auto);
    let unified = common::with_validated_context(|context| context.device_info().unified_memory);
    assert!(unified, "lavapipe's device-local memory is host-visible");
    assert_eq!(bytes, 0, "Auto stages nothing on unified memory");
}
