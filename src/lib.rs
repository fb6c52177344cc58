//! illum: the OpenGL local illumination model (emission, global ambient, Lambert diffuse, Blinn-Phong or
//! Phong specular; directional, point and spot lights) rendered with Vulkan in a depth-tested raster
//! pass, with an f64 reference evaluation of the same equation.
//!
//! - [`scene`]: what the user describes (TOML/JSON scene files, meshes, OBJ/MTL), validated.
//! - [`gpu`]: Vulkan plumbing: instance and validation, device, buffers, images, pipelines, commands.
//! - [`render`]: the lit pass and the headless renderer that reads images back.
//! - [`shading`]: what the GPU path and the f64 reference share (eye-space lights, the culling model,
//!   the constants the shaders include).
//! - [`reference`](mod@reference): the contract's equation in f64 and a ray-cast reference image, the truth for tests.
//! - [`output`]: 8-bit/sRGB/float conversion and atomic PNG/EXR writing.
//! - [`bench`](mod@bench): speed against error, per variant, against the f64 reference.
//! - [`batch`]: planning `illum batch`: sweep files, jobs and their output names, shards.
//! - [`input`]: the one reader of referenced files (regular files only, a byte budget, `--confine`).
//! - `compare` (feature `compare`): images against images or against the f64 reference, by
//!   per-channel tolerance and FLIP, with the artifacts a failing CI job keeps.
//! - `check` (feature `compare`): `illum check`, a device's conformance to the lighting model on
//!   bundled hard cases.
//! - [`host_heap`]: keeping freed host memory for the next frame, which a software driver needs.
//! - `view` (feature `viewer`): `illum view`, the scene in a window with an orbit camera and reload.
#![warn(missing_docs)]
#![warn(unsafe_op_in_unsafe_fn)]

pub mod batch;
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
/// The `glam` whose types illum's API takes and returns (scene, camera and light vectors and
/// matrices): an engine builds them with this version.
pub use glam;
/// The `gpu-allocator` illum is built with: an engine embedding illum shares an allocator of this
/// version.
pub use gpu_allocator;
