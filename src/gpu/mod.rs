//! Vulkan plumbing (skeleton).
