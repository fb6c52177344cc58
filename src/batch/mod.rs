//! Planning for `illum batch` (`docs/batch.md`).
//!
//! Scene documents are edited as `serde_json::Value`s with key paths (`lights[1].position`) in
//! `document`.

mod document;
mod sweep;

pub use sweep::{Sweep, MAX_FRAMES};
