//! Output conversion and writing (skeleton).
