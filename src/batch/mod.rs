//! Planning for `illum batch` (`docs/batch.md`).
//!
//! Scene documents are edited as `serde_json::Value`s with key paths (`lights[1].position`) in
//! `document`.

mod document;
mod jobs;
mod sweep;

pub use jobs::{default_ext, expand, plan, Batch, Job, JobSource};
pub use sweep::{Sweep, MAX_FRAMES};
