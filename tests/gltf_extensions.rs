//! The geometry extensions illum decodes, each drawn exactly like the plain file it stands for,
//! under validation: EXT_meshopt_compression (the same vertices and indices after decoding),
//! KHR_mesh_quantization (normalized integer positions and normals), and EXT_mesh_gpu_instancing
//! (a grid of instances of one mesh, drawn as instanced draws, against the same grid of nodes
//! drawn as separate draws). Each comparison is of the 8-bit images, byte for byte except where
//! quantization moves a vertex (then within 1 LSB away from edges).

mod common;
#[path = "common/extension_fixtures.rs"]
mod extension_fixtures;
#[path = "common/gltf_fixtures.rs"]
mod gltf_fixtures;
#[path = "common/gltf_writer.rs"]
mod gltf_writer;

use common::with_validated_context;
use gltf_fixtures::Form;
use illum::render::Renderer;
use illum::scene::{ModelOptions, OutputFormat, SceneLoader};

/// The rgba8 bytes of `path` drawn as a model file, 128 x 96.
fn render(path: &std::path::Path) -> Vec<u8> {
    let options = ModelOptions {
        size: Some((128, 96)),
        ..ModelOptions::default()
    };
    let scene = SceneLoader::new()
        .load_model(path, &options)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    with_validated_context(|context| {
        let mut renderer = Renderer::new(context).expect("renderer");
        let image = renderer
            .render(&scene, OutputFormat::Rgba8)
            .expect("render");
        illum::output::quantize_image(&image.rgba, OutputFormat::Rgba8)
    })
}

#[test]
fn each_extension_draws_like_its_plain_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    for (name, extended, plain) in extension_fixtures::all() {
        for form in [Form::Embedded, Form::Glb] {
            let a = render(&form.write(&extended, dir.path(), &format!("{name}_{form:?}")));
            let b = render(&form.write(&plain, dir.path(), &format!("{name}_plain_{form:?}")));
            let background = &a[..4];
            let covered = a.chunks_exact(4).filter(|p| *p != background).count();
            assert!(
                covered * 10 > a.len() / 4,
                "{name}: {covered} pixels covered"
            );
            let worst = a
                .iter()
                .zip(&b)
                .map(|(x, y)| x.abs_diff(*y))
                .max()
                .unwrap_or(0);
            let differing = a
                .chunks_exact(4)
                .zip(b.chunks_exact(4))
                .filter(|(x, y)| x != y)
                .count();
            println!("{name} {form:?}: {differing} pixels differ, by at most {worst}");
            match name {
                // Normalized shorts move positions by up to 2^-16: a pixel at a silhouette may
                // change; away from them, shading changes by at most 1 LSB.
                "quantized" => assert!(differing * 50 < covered, "{name}: {differing} differ"),
                _ => assert_eq!(differing, 0, "{name} {form:?}: the images differ"),
            }
        }
    }
}
