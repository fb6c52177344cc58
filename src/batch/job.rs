//! One image of a batch: its place in the whole batch, its input and frame, and its output.

use std::path::PathBuf;

/// One image to render.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Job {
    /// Position in the whole batch (before sharding), from 0.
    pub index: usize,
    /// The scene file, or the sweep file for a frame of a sweep.
    pub input: PathBuf,
    /// The sweep frame, from 0; `None` for a scene file.
    pub frame: Option<usize>,
    /// `OUT/<stem>.<ext>`, or `OUT/<stem>_<frame:05>.<ext>` for a sweep frame.
    pub output: PathBuf,
}

impl Job {
    /// The input, with the frame for a sweep (`orbit.toml frame 42`), for messages.
    pub fn describe(&self) -> String {
        match self.frame {
            Some(frame) => format!("{} frame {frame}", self.input.display()),
            None => self.input.display().to_string(),
        }
    }
}
