//! The lit pass (skeleton).
