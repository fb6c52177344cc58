//! OBJ files, as a model file in place of a scene (auto camera, default light).
#![no_main]

#[path = "common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    static SUPPORT: std::sync::Once = std::sync::Once::new();
    SUPPORT.call_once(|| {
        common::put("m.mtl", b"newmtl red\nKd 0.8 0.1 0.1\nNs 32\n");
    });
    let path = common::put("case.obj", data);
    let _ = common::loader().load(&path);
});
