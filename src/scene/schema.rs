//! serde types mirroring the scene file (skeleton; filled in by the scene work).
use std::path::Path;

use crate::Result;

pub(super) struct RawScene;

pub(super) fn parse(_text: &str, path: &Path) -> Result<RawScene> {
    Err(crate::Error::SceneSyntax {
        path: path.to_path_buf(),
        message: "not implemented yet".into(),
    })
}
