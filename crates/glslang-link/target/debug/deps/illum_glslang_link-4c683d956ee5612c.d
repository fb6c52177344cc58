/work/main/crates/glslang-link/target/debug/deps/illum_glslang_link-4c683d956ee5612c.d: src/lib.rs

/work/main/crates/glslang-link/target/debug/deps/libillum_glslang_link-4c683d956ee5612c.rmeta: src/lib.rs

src/lib.rs:
