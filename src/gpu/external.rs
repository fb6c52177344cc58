//! An engine's own Vulkan objects, lent to illum: [`ExternalContext`] and its contract.
//!
//! **Ownership.** illum borrows every handle here. It never destroys the instance, the device, the
//! engine's allocator or the engine's pipeline cache, never calls `vkDeviceWaitIdle` on them, and
//! creates no debug messenger: the engine's messenger sees every validation message illum causes.
//! What illum creates on the device (pipelines, render passes, framebuffers, buffers, and the
//! allocator when the engine lends none) it destroys when the [`Context`](super::Context) clone or
//! renderer owning it is dropped.
//!
//! **Lifetime.** The engine keeps the instance and device alive, and the `Entry` loaded, until the
//! last illum object made from them (every `Context` clone, renderer and scene) is dropped, and
//! drops those only once the GPU has finished every command buffer illum recorded into.
//!
//! **Checks.** Vulkan has no query for the API version an instance was created with or for the
//! features a device was created with, so [`Context::from_external`](super::Context::from_external)
//! checks what can be observed instead: the physical device's version, that every Vulkan 1.3
//! command illum records loads on the device (it does not when the instance's `apiVersion` is
//! below 1.3), that the debug-utils commands load when [`ExternalContext::debug_utils`] says they
//! do, and that every feature in [`ExternalContext::features`] is one the device offers. A use that
//! needs a feature the engine did not declare is refused with an error naming it.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use ash::vk;
use gpu_allocator::vulkan::Allocator;

/// The device features illum can use, as the engine enabled them when it created its device.
/// All are optional: what needs one says so, and is refused with
/// [`Error::InvalidUse`](crate::Error::InvalidUse) when it was not enabled.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct EnabledFeatures {
    /// `VkPhysicalDeviceVulkan13Features::dynamicRendering`: drawing inside the engine's
    /// `vkCmdBeginRendering` scope ([`Renderer::prepare_frame`](crate::render::Renderer::prepare_frame)).
    pub dynamic_rendering: bool,
    /// `VkPhysicalDeviceVulkan12Features::shaderFloat16`: the fp16 variant of `illum bench`.
    pub shader_float16: bool,
}

/// The `VkPipelineCache` illum creates its pipelines through on an engine's device.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub enum ExternalPipelineCache {
    /// A cache of illum's own that lives as long as the context; nothing is written to disk.
    #[default]
    None,
    /// The engine's cache: illum creates every pipeline through it, and never saves or destroys it.
    /// It must not be created `EXTERNALLY_SYNCHRONIZED` (illum does not lock around its use).
    Host(vk::PipelineCache),
    /// A cache of illum's own, seeded from this file and saved back to it (see
    /// [`crate::gpu::pipeline_cache`]).
    File(PathBuf),
}

/// The engine's instance, device and queue family, and optionally its queue, allocator and
/// pipeline cache, for [`Context::from_external`](super::Context::from_external).
///
/// Requirements: the instance was created with `apiVersion` 1.3 or later and the device supports
/// 1.3 (illum records core 1.3 commands: cull mode and front face, and dynamic rendering where the
/// engine asks for it). No extension is needed. [`ExternalContext::new`] fills the optional fields
/// with "not lent": no queue, illum's own allocator, no debug names, no optional feature, no
/// persisted pipeline cache.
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
    /// they return [`Error::InvalidUse`](crate::Error::InvalidUse), illum never touches a queue
    /// and creates no command pool, command buffer or fence of its own.
    pub queue: Option<Arc<Mutex<vk::Queue>>>,
    /// The engine's allocator, created on `device`: illum allocates its buffers and images from it
    /// and frees them when they are dropped. `None`: illum creates an allocator of its own on
    /// `device` and drops it with the last illum object.
    pub allocator: Option<Arc<Mutex<Allocator>>>,
    /// Whether the instance was created with `VK_EXT_debug_utils`: illum then gives its objects
    /// debug names (`lit pipeline ...`, `light block`, ...), so validation messages point at them.
    pub debug_utils: bool,
    /// The optional features the device was created with.
    pub features: EnabledFeatures,
    /// The pipeline cache; by default none is persisted.
    pub pipeline_cache: ExternalPipelineCache,
}

impl ExternalContext {
    /// The engine's instance, device and graphics queue family, with nothing else lent (see the
    /// fields for what each default means).
    pub fn new(
        entry: ash::Entry,
        instance: ash::Instance,
        physical_device: vk::PhysicalDevice,
        device: ash::Device,
        queue_family: u32,
    ) -> ExternalContext {
        ExternalContext {
            entry,
            instance,
            physical_device,
            device,
            queue_family,
            queue: None,
            allocator: None,
            debug_utils: false,
            features: EnabledFeatures::default(),
            pipeline_cache: ExternalPipelineCache::None,
        }
    }
}

impl std::fmt::Debug for ExternalContext {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ExternalContext")
            .field("physical_device", &self.physical_device)
            .field("device", &self.device.handle())
            .field("queue_family", &self.queue_family)
            .field("queue", &self.queue.is_some())
            .field("allocator", &self.allocator.is_some())
            .field("debug_utils", &self.debug_utils)
            .field("features", &self.features)
            .field("pipeline_cache", &self.pipeline_cache)
            .finish_non_exhaustive()
    }
}

/// The Vulkan 1.3 device commands illum records, by name: each must load on the engine's device.
pub(crate) const CORE_1_3_COMMANDS: [&std::ffi::CStr; 4] = [
    c"vkCmdSetCullMode",
    c"vkCmdSetFrontFace",
    c"vkCmdBeginRendering",
    c"vkCmdEndRendering",
];

/// The debug-utils commands illum calls when [`ExternalContext::debug_utils`] is set.
pub(crate) const DEBUG_UTILS_COMMANDS: [&std::ffi::CStr; 1] = [c"vkSetDebugUtilsObjectNameEXT"];
