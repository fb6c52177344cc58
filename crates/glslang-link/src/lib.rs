//! Link-only crate: its build script adds the glslang and SPIRV-Tools static libraries that
//! Debian's `libshaderc_combined.a` leaves out, to every binary that links this crate. illum's build
//! script links it beside `shaderc`, so a crate that depends on illum builds on Debian with nothing
//! copied into its own `.cargo/config.toml`. There is no code: `use illum_glslang_link as _;` is all
//! a build script needs.
