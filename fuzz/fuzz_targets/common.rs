//! What every target shares: a scratch folder for the input file, and a loader confined to it,
//! so that whatever an input names, only the files the target wrote can be read.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use illum::input::ReadPolicy;
use illum::scene::SceneLoader;

/// This process's scratch folder (one per fuzzing job, left in the system's temp folder).
pub fn folder() -> &'static Path {
    static FOLDER: OnceLock<PathBuf> = OnceLock::new();
    FOLDER.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("illum-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch folder");
        dir
    })
}

/// Writes `bytes` as `name` in the scratch folder and returns its path.
pub fn put(name: &str, bytes: &[u8]) -> PathBuf {
    let path = folder().join(name);
    std::fs::write(&path, bytes).expect("write the input");
    path
}

/// A loader that reads nothing outside the scratch folder.
pub fn loader() -> SceneLoader {
    let policy = ReadPolicy::new()
        .confined(folder())
        .expect("the scratch folder")
        .with_max_file_bytes(1 << 20);
    SceneLoader::with_policy(policy)
}
