//! Finds the static libraries that Debian (and Ubuntu) ship split out of `libshaderc_combined.a`
//! and links them *unbundled*, so they go on the final link line after every rlib, shaderc-sys's
//! bundled `shaderc_combined` included, and resolve what it leaves undefined.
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
        // `-bundle`: passed to the final link, after the rlibs, instead of copied into this rlib.
        println!("cargo:rustc-link-lib=static:-bundle={name}");
    }
    println!("cargo:rustc-link-lib=dylib=stdc++");
}
