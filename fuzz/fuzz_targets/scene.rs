//! Scene files (TOML): parsing, validation, and everything a scene may reference (within the
//! scratch folder: a fixed OBJ and GLB are there to be named).
#![no_main]

#[path = "common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    static SUPPORT: std::sync::Once = std::sync::Once::new();
    SUPPORT.call_once(|| {
        common::put(
            "m.obj",
            b"mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n",
        );
        common::put("m.mtl", b"newmtl red\nKd 0.8 0.1 0.1\nNs 32\n");
    });
    let path = common::put("case.toml", data);
    let _ = common::loader().load(&path);
});
