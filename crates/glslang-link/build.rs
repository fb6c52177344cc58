//! Finds the static libraries that Debian (and Ubuntu) ship split out of `libshaderc_combined.a`
//! and names them for the final link of every binary that links this crate, *after every rlib*,
//! shaderc-sys's bundled `shaderc_combined` included, so they resolve what it leaves undefined.
//!
//! The kind is `dylib` for that position alone: rustc puts an upstream crate's `static:-bundle`
//! libraries right after that crate's rlib, which a single-pass linker (GNU ld) reads before
//! shaderc-sys's rlib whenever the crate comes first on the line (it depends on the order in which
//! the final crate names its dependencies), but an upstream crate's `dylib` libraries after all
//! rlibs. For `-lglslang` a linker takes `libglslang.so` if there is one and `libglslang.a`
//! otherwise (Debian 12 has only the archives), as `-Bdynamic` allows. Checked with rust-lld and
//! GNU ld by `tests/dependent_crate.rs`.
//!
//! Where `libshaderc_combined.a` really is combined (the Vulkan SDK, a from-source build of
//! shaderc-sys) the extra archives are harmless: a linker takes members from an archive only for
//! symbols still undefined. Libraries that are not present are not named, so nothing changes on a
//! system without them.

use std::env;
use std::path::{Path, PathBuf};

/// In the order a single-pass linker needs: each library before the ones it uses.
const LIBRARIES: &[&str] = &[
    "glslang",
    "SPIRV",
    "MachineIndependent",
    "GenericCodeGen",
    "OSDependent",
    "OGLCompiler",
    "glslang-default-resource-limits",
    "SPIRV-Tools-opt",
    "SPIRV-Tools",
];

/// Where shaderc-sys looks for `libshaderc_combined.a` when nothing is set, in its order.
fn search_dirs() -> Vec<PathBuf> {
    if let Some(dir) = env::var_os("SHADERC_LIB_DIR") {
        return vec![PathBuf::from(dir)];
    }
    if let Some(sdk) = env::var_os("VULKAN_SDK") {
        return vec![Path::new(&sdk).join("lib")];
    }
    let arch = env::var("CARGO_CFG_TARGET_ARCH").unwrap_or_default();
    let debian_arch = if arch == "x86" {
        "i386".to_owned()
    } else {
        arch
    };
    vec![
        PathBuf::from(format!("/usr/lib/{debian_arch}-linux-gnu")),
        PathBuf::from("/usr/lib64"),
        PathBuf::from("/usr/lib"),
    ]
}

fn main() {
    println!("cargo:rerun-if-env-changed=SHADERC_LIB_DIR");
    println!("cargo:rerun-if-env-changed=VULKAN_SDK");
    if env::var("CARGO_CFG_TARGET_OS").as_deref() != Ok("linux") {
        return;
    }
    // The first folder that holds shaderc's static library is the one shaderc-sys links from.
    let Some(dir) = search_dirs()
        .into_iter()
        .find(|dir| dir.join("libshaderc_combined.a").is_file())
    else {
        return;
    };
    let present: Vec<&str> = LIBRARIES
        .iter()
        .copied()
        .filter(|name| dir.join(format!("lib{name}.a")).is_file())
        .collect();
    if present.is_empty() {
        return;
    }
    println!("cargo:rustc-link-search=native={}", dir.display());
    for name in present {
        println!(
            "cargo:rerun-if-changed={}",
            dir.join(format!("lib{name}.a")).display()
        );
        // `dylib`: named on the final link line after every rlib (module doc); the linker takes
        // the archive when there is no shared library.
        println!("cargo:rustc-link-lib=dylib={name}");
    }
    println!("cargo:rustc-link-lib=dylib=stdc++");
}
