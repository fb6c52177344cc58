//! illum: the OpenGL local illumination model (emission, global ambient, Lambert diffuse, Blinn-Phong or
//! Phong specular; directional, point and spot lights) rendered with Vulkan in a depth-tested raster
//! pass, with an f64 reference evaluation of the same equation.
//!
//! - [`scene`]: what the user describes: a `Scene` built in code, or read (feature `scene-files`)
//!   from TOML/JSON scene files, OBJ/MTL (`obj`) and glTF (`gltf`), validated.
//! - [`gpu`]: Vulkan plumbing: instance and validation, device, buffers, images, pipelines, commands.
//! - [`render`]: the lit pass and the headless renderer that reads images back.
//! - [`shading`]: what the GPU path and the f64 reference share (eye-space lights, the culling model,
//!   the constants the shaders include).
//! - [`reference`](mod@reference): the contract's equation in f64 and a ray-cast reference image, the truth for tests.
//! - [`output`]: 8-bit/sRGB/float conversion, atomic writes, and PNG/EXR writing (feature
//!   `images`).
//! - `bench` (feature `cli`): speed against error, per variant, against the f64 reference.
//! - `batch` (feature `batch`): planning `illum batch`: sweep files, jobs and their output names,
//!   shards.
//! - [`input`]: the one reader of referenced files (regular files only, a byte budget, `--confine`).
//! - `compare` (feature `compare`): images against images or against the f64 reference, by
//!   per-channel tolerance and FLIP, with the artifacts a failing CI job keeps.
//! - `check` (feature `compare`): `illum check`, a device's conformance to the lighting model on
//!   bundled hard cases.
//! - [`host_heap`]: keeping freed host memory for the next frame, which a software driver needs.
//! - `view` (feature `viewer`): `illum view`, the scene in a window with an orbit camera and reload.
//!
//! **Cargo features.** With `default-features = false` illum is the lean core: the renderer, the
//! f64 reference and a `Scene` built in code (textures as RGBA8 texels), with no file format, codec
//! or C++ library compiled in. The features that add the rest (`scene-files`, `obj`, `gltf`,
//! `images`, `meshopt`, `batch`, `cli`, `compare`, `viewer`, `report`, `testing`) are listed with
//! their build-time cost in `docs/features.md`.
#![warn(missing_docs)]
#![warn(unsafe_op_in_unsafe_fn)]

#[cfg(feature = "batch")]
pub mod batch;
#[cfg(feature = "cli")]
pub mod bench;
#[cfg(feature = "compare")]
pub mod check;
#[cfg(feature = "compare")]
pub mod compare;
mod error;
pub mod gpu;
pub mod host_heap;
pub mod input;
pub mod output;
pub mod reference;
pub mod render;
pub mod scene;
pub mod shading;
#[cfg(feature = "viewer")]
pub mod view;

pub use error::{Error, Result};

/// The `ash` illum is built with: an engine embedding illum passes handles of this version.
pub use ash;
/// The `glam` illum's API is written in (`glam` 0.34: the scene's `DVec3`, `DMat4`, ...): an
/// engine that builds a [`scene::Scene`] in code uses these types through `illum::glam`, with no
/// version of its own to keep in step.
pub use glam;
/// The `gpu-allocator` illum is built with: an engine embedding illum shares an allocator of this
/// version.
pub use gpu_allocator;

// Linked for the libraries its build script names: on Debian it adds the glslang and SPIRV-Tools static libraries
// that `libshaderc_combined.a` lacks to every binary that links illum, so an engine that compiles
// its own shaders with the `shaderc` crate links with no configuration (crates/glslang-link).
use illum_glslang_link as _;
