//! The f64 reference (skeleton).
