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

use std::ffi::CStr;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use super::memory::DeviceAllocator;
use ash::vk;

use super::loader_lock;
use crate::{Error, Result};

/// The device features illum can use, as the engine enabled them when it created its device.
/// All are optional: what needs one says so, and is refused with
/// [`Error::InvalidUse`](crate::Error::InvalidUse) when it was not enabled.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct EnabledFeatures {
    /// `VkPhysicalDeviceVulkan13Features::dynamicRendering`: drawing inside the engine's
    /// `vkCmdBeginRendering` scope ([`Renderer::prepare_view`](crate::render::Renderer::prepare_view)).
    pub dynamic_rendering: bool,
    /// `VkPhysicalDeviceVulkan12Features::shaderFloat16`: the fp16 variant of `illum bench`.
    pub shader_float16: bool,
    /// `VkPhysicalDeviceFeatures::independentBlend`: a rendering scope with several colour
    /// attachments ([`ColorAttachments`](crate::render::ColorAttachments)), where illum writes
    /// one and masks the others off.
    pub independent_blend: bool,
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
    /// The engine's allocator, on `device`, behind the small [`DeviceAllocator`] trait
    /// (allocate, map, free; [`GpuAllocator`](super::GpuAllocator) wraps a gpu-allocator
    /// `Allocator`): illum allocates
    /// its buffers and images from it and frees them when they are dropped. `None`: illum creates
    /// a gpu-allocator `Allocator` of its own on `device` and drops it with the last illum object.
    pub allocator: Option<Arc<dyn DeviceAllocator>>,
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

pub(super) fn version_string(v: u32) -> String {
    format!(
        "{}.{}.{}",
        vk::api_version_major(v),
        vk::api_version_minor(v),
        vk::api_version_patch(v)
    )
}

pub(super) fn external_error(what: &str, message: String) -> Error {
    Error::InvalidUse {
        what: what.to_string(),
        message,
    }
}

/// Vulkan 1.3 on both sides, with Vulkan 1.0 calls only: the physical device's version, then every
/// 1.3 command illum records, which loads on the device only when the instance's `apiVersion` is
/// 1.3 or later too (the device's effective version is the lower of the two). Vulkan offers no
/// query for the instance's own `apiVersion`, and illum makes no 1.1 call before this has passed.
pub(super) fn check_external_versions(
    entry: &ash::Entry,
    instance: &ash::Instance,
    physical_device: vk::PhysicalDevice,
    device: &ash::Device,
    debug_utils: bool,
) -> Result<()> {
    // SAFETY: by `from_external`'s contract the handles are live and belong together.
    let props = unsafe { instance.get_physical_device_properties(physical_device) };
    if props.api_version < vk::API_VERSION_1_3 {
        return Err(external_error(
            "ExternalContext.physical_device",
            format!(
                "supports Vulkan {}; illum needs 1.3",
                version_string(props.api_version)
            ),
        ));
    }
    let loads = |name: &CStr| {
        // A name outside the loader's table makes it look the device up (see `loader_lock`).
        let _lookup = loader_lock::shared();
        // SAFETY: as above; the name is NUL-terminated.
        unsafe { instance.get_device_proc_addr(device.handle(), name.as_ptr()) }.is_some()
    };
    if let Some(missing) = CORE_1_3_COMMANDS.iter().find(|name| !loads(name)) {
        return Err(external_error(
            "ExternalContext.instance",
            format!(
                "{} (Vulkan 1.3) does not load on the device: the instance was created with an \
                 apiVersion below 1.3 (VkApplicationInfo::apiVersion); illum needs 1.3",
                missing.to_string_lossy()
            ),
        ));
    }
    // The device-level query answers for debug-utils commands whether or not the extension is
    // enabled (the loader has trampolines for them); the instance-level one answers truly.
    let instance_loads = |name: &CStr| {
        // SAFETY: as above.
        unsafe { entry.get_instance_proc_addr(instance.handle(), name.as_ptr()) }.is_some()
    };
    if debug_utils {
        if let Some(missing) = DEBUG_UTILS_COMMANDS
            .iter()
            .find(|name| !instance_loads(name))
        {
            return Err(external_error(
                "ExternalContext.debug_utils",
                format!(
                    "is true, but {} does not load: the instance was created without \
                     VK_EXT_debug_utils",
                    missing.to_string_lossy()
                ),
            ));
        }
    }
    Ok(())
}
