//! Vulkan plumbing, one file per concept: `instance` (loader, validation layer, messenger), `debug`
//! (the validation counter), `device` (choice, logical device, queue, allocator), `buffer` and `image`
//! (objects with memory), `handle` (RAII for memory-less objects), `command` (pools, fences),
//! `frame_ring` (the ring of command buffers, fences and retained values every submit-and-wait goes
//! through), `shader` (embedded SPIR-V), `render_pass` (render passes and framebuffers from
//! descriptions), `graphics_pipeline` (graphics pipelines from descriptions, created through the
//! pipeline cache), `descriptors` (set layouts, pipeline layouts, one-set pools and their writes),
//! `external` (an engine's objects lent to illum), `pipeline_cache` (the `VkPipelineCache` persisted
//! on disk), `properties` (physical-device properties beyond [`DeviceInfo`]), [`loader_lock`] (the
//! process-wide lock around the Vulkan loader's device list).
//!
//! **Lifetime.** Every object has exactly one owner whose `Drop` destroys it, and holds an
//! `Arc<Device>`; the device holds the instance. Destruction therefore runs objects → allocator →
//! device → messenger → instance, and the validation layer's leak report at `vkDestroyDevice` is seen
//! by the messenger.
//!
//! **Synchronisation.** Devices are created and destroyed holding [`loader_lock::exclusive`], and
//! object names set holding [`loader_lock::shared`], because the Vulkan loader does not synchronise
//! the two across threads (see [`loader_lock`]). Work is submitted through a `frame_ring::FrameRing`,
//! with a fence per slot, and the fence is waited before the host reads results or frees what the
//! work used; there is no device-wide `wait_idle` except in
//! the device's own teardown. Host writes to host-coherent mapped memory happen before the submit that
//! reads them, which makes them visible without barriers.
//!
//! **Embedding.** [`Context::from_external`] borrows an engine's instance, device, queue and
//! allocator instead of creating them; see [`ExternalContext`] for what illum then does and does not
//! do with them.

pub(crate) mod buffer;
mod cache_location;
pub(crate) mod command;
mod debug;
pub(crate) mod descriptors;
pub(crate) mod device;
mod external;
pub(crate) mod frame_ring;
pub(crate) mod graphics_pipeline;
pub(crate) mod handle;
pub(crate) mod image;
mod instance;
pub mod loader_lock;
pub mod memory;
mod output_location;
pub mod pipeline_cache;
pub(crate) mod properties;
pub(crate) mod render_pass;
pub mod shader;
pub(crate) mod staged;
pub(crate) mod texture;

use std::ffi::CStr;
use std::sync::Arc;

pub use debug::ValidationMessages;
pub use device::DeviceInfo;
pub use external::{EnabledFeatures, ExternalContext, ExternalPipelineCache};
pub use memory::{DeviceAllocator, GpuAllocator, MemoryBlock, MemoryRequest, MemoryUse};

use crate::Result;

/// How to create a [`Context`].
#[derive(Debug, Clone, Default)]
pub struct ContextOptions {
    /// Enable `VK_LAYER_KHRONOS_validation` with synchronisation validation and count its messages.
    pub validation: bool,
    /// A device index or a case-insensitive part of its name; `None` prefers a real GPU, then lavapipe.
    pub device: Option<String>,
}

impl ContextOptions {
    /// Options from the environment: `ILLUM_VALIDATION=1` turns validation on, `ILLUM_DEVICE` picks
    /// the device.
    pub fn from_env() -> ContextOptions {
        let validation = std::env::var("ILLUM_VALIDATION").is_ok_and(|v| !v.is_empty() && v != "0");
        let device = std::env::var("ILLUM_DEVICE")
            .ok()
            .filter(|d| !d.trim().is_empty());
        ContextOptions { validation, device }
    }
}

/// Extensions enabled besides illum's own (debug utils when available).
#[derive(Debug, Clone, Default)]
pub(crate) struct Extensions {
    /// Instance extensions.
    pub(crate) instance: Vec<&'static CStr>,
    /// Device extensions.
    pub(crate) device: Vec<&'static CStr>,
}

/// An instance plus the device illum renders with: illum's own ([`Context::new`], headless), or an
/// engine's, borrowed ([`Context::from_external`]). Cloning shares it.
#[derive(Debug, Clone)]
pub struct Context {
    pub(crate) device: Arc<device::Device>,
    messages: Arc<ValidationMessages>,
}

impl Context {
    /// Creates the instance (with validation if asked) and the chosen device.
    pub fn new(options: &ContextOptions) -> Result<Context> {
        Context::with_extensions(options, &Extensions::default())
    }

    /// [`Context::new`] with extra instance and device extensions enabled (the viewer's surface and
    /// swapchain extensions).
    pub(crate) fn with_extensions(
        options: &ContextOptions,
        extensions: &Extensions,
    ) -> Result<Context> {
        let instance = instance::Instance::new(options.validation, &extensions.instance)?;
        let messages = instance.messages();
        let device = device::Device::new(instance, options.device.as_deref(), &extensions.device)?;
        Ok(Context { device, messages })
    }

    /// A context on an engine's instance and device (and, if lent, its queue, allocator and
    /// pipeline cache), which illum borrows and never destroys (see [`ExternalContext`]).
    ///
    /// Fails, before anything is created, with [`Error::InvalidUse`](crate::Error::InvalidUse)
    /// naming the field when: the physical device offers less than Vulkan 1.3; the instance was
    /// created with an `apiVersion` below 1.3 (a Vulkan 1.3 command illum records does not load on
    /// the device); `debug_utils` is claimed but `VK_EXT_debug_utils` does not load; a declared
    /// feature is not offered by the device; the physical device is not the instance's; or
    /// `queue_family` has no graphics support.
    ///
    /// # Safety
    /// Every handle in `external` is valid and belongs together (the device was created from
    /// `physical_device` of `instance`, the allocator and pipeline cache on that device, the queue
    /// from `queue_family`), and `features` says no more than the device was created with. They
    /// stay valid until the last illum object made from this context is dropped, and the engine
    /// drops those only after the GPU has finished the work illum recorded. The engine locks
    /// `external.queue`'s mutex around its own submissions to that queue.
    pub unsafe fn from_external(external: ExternalContext) -> Result<Context> {
        let device = device::Device::external(external)?;
        let messages = device.instance.messages();
        Ok(Context { device, messages })
    }

    /// The chosen device.
    pub fn device_info(&self) -> &DeviceInfo {
        &self.device.info
    }

    /// Every usable device on this machine.
    pub fn devices(&self) -> Result<Vec<DeviceInfo>> {
        device::list(&self.device.instance)
    }

    /// Whether illum turned the validation layer on (always false for an engine's context: the
    /// engine decides, and its own messenger receives the messages).
    pub fn validation(&self) -> bool {
        self.device.instance.validation
    }

    /// The validation messages counted so far. The handle stays valid after the context is dropped,
    /// so leak reports from device destruction can be checked too. For an engine's context nothing
    /// is counted here (the engine's messenger sees the messages), and
    /// [`ValidationMessages::instance_destroyed`] turns true once illum has let go of the last
    /// object it made on the engine's device.
    pub fn validation_messages(&self) -> Arc<ValidationMessages> {
        Arc::clone(&self.messages)
    }
}
