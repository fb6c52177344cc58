//! Definitions the shipped GPU path and the f64 oracle (`reference`) share, so that neither mirrors
//! the other: lights in eye space ([`eye_lights`]), the culling model (tile and block sizes, the
//! default bound, the culling pass's lights and their intensity bounds: [`culling`]), and the
//! numbers the shaders use too ([`constants`], which `build.rs` turns into the GLSL header
//! `shared.glsl`). Pure functions of a [`Scene`](crate::scene::Scene): no device, no state.
//!
//! Layering: `scene` knows nothing of this module; `shading` reads `scene`; `render` and
//! `reference` read `shading`; `render` never reads `reference`.

/// The integer constants of the culling pass and the light texel layout, also written into the
/// shaders' `shared.glsl` by `build.rs`.
pub mod constants;
pub mod culling;
mod lights;

pub use lights::{eye_lights, safe_normalize, EyeLight};
