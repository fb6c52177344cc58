//! `illum batch` (`docs/batch.md`): planning which images a batch renders, what each is called and
//! which of them this process renders, then rendering them.
//!
//! - [`sweep`](Sweep): sweep files, one base scene and per-frame overrides (a camera orbit, a light's
//!   path, a material parameter's range), each frame's scene built and validated on demand.
//! - [`jobs`](plan): command-line inputs (scenes, sweeps, globs) expanded into [`Job`]s with
//!   predictable output names, and the [`JobSource`] that gives a job its scene.
//! - [`shard`](Shard): a deterministic, disjoint split of the jobs across N processes, taken from
//!   `--shard K/N`, a Slurm job array, or a Kubernetes Indexed Job.
//!
//! - [`run`]: the render loop — one device, reused pipelines, frames in flight, an encoder pool
//!   with backpressure, atomic outputs, resume, and a stop flag for Ctrl-C.
//!
//! Scene documents are edited as `serde_json::Value`s with key paths (`lights[1].position`) in
//! `document`, then validated by [`SceneLoader::from_value`](crate::scene::SceneLoader::from_value),
//! which also keeps each OBJ file loaded once across the whole batch.
//!
//! **Lifetime.** One `Context` and one `FrameQueue` (its renderer and frames in flight) serve the
//! whole batch; each frame's `PreparedScene` lives until its fence is reclaimed and its pixels are
//! handed to the encoder pool, which owns them until the file is written (atomically: a temporary
//! file renamed into place).

mod document;
mod encode;
mod job;
mod jobs;
mod run;
mod shard;
mod sweep;

pub use encode::{EncodePool, EncodeResult, EncodeTask, Pixels};
pub use jobs::{default_ext, expand, plan, plan_with, Batch, Job, JobSource, PlanOptions};
pub use run::{peak_rss_kib, run, BatchOptions, BatchSummary, FrameRecord, FrameStatus};
pub use shard::Shard;
pub use sweep::{Sweep, MAX_FRAMES};

#[cfg(test)]
mod tests {
    use std::path::Path;

    /// `docs/batch.md` shows these files in full; they must not drift apart.
    #[test]
    fn the_docs_embed_the_example_sweep_and_deployment_files_verbatim() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let read = |rel: &str| std::fs::read_to_string(root.join(rel)).unwrap();
        let doc = read("docs/batch.md");
        for file in [
            "examples/sweeps/tour.toml",
            "docs/batch/slurm-array.sh",
            "docs/batch/k8s-indexed-job.yaml",
        ] {
            assert!(
                doc.contains(&read(file)),
                "docs/batch.md does not show {file} as it is"
            );
        }
    }
}
