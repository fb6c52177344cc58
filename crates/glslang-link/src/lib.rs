//! Link-only crate: its build script names the glslang and SPIRV-Tools static libraries that
//! Debian's `libshaderc_combined.a` leaves out, for the final link of every binary that links this
//! crate. illum depends on it twice: as a build dependency, so that illum's build script (which
//! compiles illum's shaders with `shaderc`) links, and as a normal dependency, so that an engine
//! that depends on illum and compiles shaders of its own with `shaderc` links too. Neither needs
//! anything in its own `.cargo/config.toml`. There is no code: `use illum_glslang_link as _;` is
//! all a crate needs. Published with illum, which depends on it.
