//! glTF and GLB files (the content decides): the container, the document, accessors, nodes,
//! materials, lights and cameras, with a buffer file next to them to be named.
#![no_main]

#[path = "common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    static SUPPORT: std::sync::Once = std::sync::Once::new();
    SUPPORT.call_once(|| {
        let triangle: Vec<u8> = [0f32, 0., 0., 1., 0., 0., 0., 1., 0.]
            .iter()
            .flat_map(|c| c.to_le_bytes())
            .collect();
        common::put("b.bin", &triangle);
    });
    let path = common::put("case.gltf", data);
    let _ = common::loader().load(&path);
});
