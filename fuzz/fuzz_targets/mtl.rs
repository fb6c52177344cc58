//! MTL files, through an OBJ file that names them.
#![no_main]

#[path = "common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let obj = common::put(
        "m.obj",
        b"mtllib case.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nusemtl red\nf 1 2 3\nusemtl blue\nf 2 4 3\n",
    );
    common::put("case.mtl", data);
    let _ = common::loader().load(&obj);
});
