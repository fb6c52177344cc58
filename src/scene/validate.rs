//! Validation of the raw scene (skeleton; filled in by the scene work).
use std::path::Path;

use super::{schema::RawScene, Scene};
use crate::Result;

pub(super) fn validate(_raw: RawScene, path: &Path) -> Result<Scene> {
    Err(crate::Error::SceneSyntax {
        path: path.to_path_buf(),
        message: "not implemented yet".into(),
    })
}
