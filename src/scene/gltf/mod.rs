//! glTF 2.0 import (`.gltf` with external or `data:` buffers, and `.glb`), with the `gltf` crate for
//! the document and its buffers and illum's own bounds-checked reading of everything else:
//!
//! - `container`: the file, the GLB chunks, required extensions, buffer URIs, the buffers;
//! - `accessor`: accessors, sparse ones included, with every range checked first;
//! - `primitive`: primitives as triangle meshes, grouped by `doubleSided`;
//! - `material`: metallic-roughness as Blinn-Phong;
//! - `nodes`: the drawn scene's hierarchy and world transforms, in f64.
//!
//! This module joins them into a `GltfModel`: meshes, materials, instances (a mesh under a node's
//! world transform), KHR_lights_punctual lights and cameras, all in world space, plus the warnings
//! for what was skipped. Images are never decoded. Every refusal is an [`crate::Error::Model`] naming the
//! file and the element (`meshes[0].primitives[1].indices`); nothing a file contains can make the
//! import panic or allocate memory the file's bytes do not account for.
//!
//! The importer (`import` and the modules it reads with) needs the `gltf` cargo feature, on by
//! default; without it every glTF file is refused with an error that names the file and the
//! feature, and the types of `model` stay for the model-file code that matches on them. The
//! metallic-roughness mapping (`material`: [`PbrFactors`], [`blinn_phong`]) is in the lean core:
//! a programmatic scene's materials may use it.
//!
//! **Lifetime.** A `GltfModel` owns its data outright (the file's buffers are dropped once read)
//! and is shared (`Arc`) by every object of a scene file that names the same file.

#[cfg(feature = "gltf")]
mod accessor;
#[cfg(feature = "gltf")]
mod container;
#[cfg(feature = "gltf")]
mod declared;
#[cfg(feature = "gltf")]
mod import;
#[cfg(feature = "gltf")]
mod instancing;
mod material;
#[cfg(feature = "gltf")]
mod meshopt;
#[cfg(feature = "scene-files")]
mod model;
#[cfg(feature = "gltf")]
mod nodes;
#[cfg(feature = "gltf")]
mod primitive;
#[cfg(feature = "gltf")]
mod textures;

#[cfg(feature = "gltf")]
pub(crate) use import::load;
#[cfg(feature = "gltf")]
use import::Fail;
pub use material::{blinn_phong, PbrFactors};
#[cfg(all(feature = "scene-files", not(feature = "gltf")))]
pub(crate) use model::load;
#[cfg(feature = "scene-files")]
pub(crate) use model::{drawable, GltfModel, PlacedCamera, Projection};
#[cfg(feature = "gltf")]
pub(crate) use model::{Instance, MeshGroup};
