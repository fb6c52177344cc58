//! An engine's own Vulkan objects, lent to illum: [`ExternalContext`] and its contract.
//!
//! **Ownership.** illum borrows every handle here. It never destroys the instance, the device or the
//! allocator, never calls `vkDeviceWaitIdle` on them, and creates no debug messenger: the engine's
//! messenger sees every validation message illum causes. What illum creates on the device (pipelines,
//! render passes, framebuffers, buffers from the engine's allocator) it destroys when the
//! [`Context`](super::Context) clone or renderer owning it is dropped.
//!
//! **Lifetime.** The engine keeps the instance, device and allocator alive, and the `Entry` loaded,
//! until the last illum object made from them (every `Context` clone, renderer and scene) is dropped,
//! and drops those only once the GPU has finished every command buffer illum recorded into.

use std::sync::{Arc, Mutex};

use ash::vk;
use gpu_allocator::vulkan::Allocator;

/// The engine's instance, device, queue family and allocator, for
/// [`Context::from_external`](super::Context::from_external).
///
/// Requirements: the instance and device were created for Vulkan 1.3 (`apiVersion` 1.3 or later),
/// so the core 1.3 commands illum records (extended dynamic state: cull mode and front face) are
/// there; no other feature or extension is needed. `shaderFloat16` is optional: say whether it was
/// enabled (Vulkan offers no query for the features a device was created with), and illum's fp16
/// variant is refused when it was not.
pub struct ExternalContext {
    /// The loader the instance was created with.
    pub entry: ash::Entry,
    /// The engine's instance.
    pub instance: ash::Instance,
    /// The physical device `device` was created on.
    pub physical_device: vk::PhysicalDevice,
    /// The engine's logical device.
    pub device: ash::Device,
    /// A queue family with graphics support: illum's command pools are created on it, and the
    /// command buffers illum records into must belong to it.
    pub queue_family: u32,
    /// A queue of `queue_family`, behind the mutex the engine itself locks around every submission
    /// to it (Vulkan requires that access to a queue is externally synchronised). Only illum's
    /// headless calls submit (`Renderer::render`, `draw`, `gbuffer`, `FrameQueue`); with `None`
    /// they return [`Error::InvalidUse`](crate::Error::InvalidUse) and illum never touches a
    /// queue.
    pub queue: Option<Arc<Mutex<vk::Queue>>>,
    /// The engine's allocator, created on `device`. illum allocates its buffers from it and frees
    /// them when they are dropped.
    pub allocator: Arc<Mutex<Allocator>>,
    /// Whether the instance was created with `VK_EXT_debug_utils`: illum then gives its objects
    /// debug names (`lit pipeline ...`, `light block`, ...), so validation messages point at them.
    pub debug_utils: bool,
    /// Whether the device was created with `shaderFloat16` enabled.
    pub shader_float16: bool,
}

impl std::fmt::Debug for ExternalContext {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ExternalContext")
            .field("physical_device", &self.physical_device)
            .field("device", &self.device.handle())
            .field("queue_family", &self.queue_family)
            .field("queue", &self.queue.is_some())
            .field("debug_utils", &self.debug_utils)
            .field("shader_float16", &self.shader_float16)
            .finish_non_exhaustive()
    }
}
