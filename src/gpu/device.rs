//! Physical-device choice, the logical device, its graphics queue and the memory allocator.
//!
//! Lifetime: every GPU object holds an `Arc<Device>`, so the device is destroyed only after the last
//! of them; the allocator is dropped just before `vkDestroyDevice`, and the device holds the instance
//! alive. Queue submission is serialised by a mutex (Vulkan requires external queue synchronisation).
//! `vkCreateDevice` and `vkDestroyDevice` run holding [`loader_lock::exclusive`], and object naming
//! holding [`loader_lock::shared`], which the loader's own locking leaves racy (see [`loader_lock`]).
//!
//! An engine's device ([`Device::external`]) is borrowed: illum uses the engine's allocator and queue
//! mutex, and its Drop neither waits for the device nor destroys it.

use std::ffi::CStr;
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex, MutexGuard};

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

use super::cache_location::CacheLocation;
use super::external::{
    check_external_versions, external_error, version_string, EnabledFeatures, ExternalContext,
    ExternalPipelineCache,
};
use super::instance::Instance;
use super::loader_lock;
use super::memory::{BoundMemory, DeviceAllocator, GpuAllocator, MemoryRequest, MemoryUse};
use crate::error::vk_err;
use crate::{Error, Result};

/// Depth format of the lit pass.
pub(crate) const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

/// What a device is and the limits that matter to illum.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DeviceInfo {
    /// Index among the instance's physical devices (what `--device` accepts).
    pub index: usize,
    /// The device's name (`deviceName`).
    pub name: String,
    /// "discrete GPU", "integrated GPU", "CPU", ...
    pub kind: String,
    /// Vulkan API version the device supports, `MAJOR.MINOR.PATCH`.
    pub api_version: String,
    /// Driver name (`driverName`).
    pub driver_name: String,
    /// Driver version details (`driverInfo`).
    pub driver_info: String,
    /// `maxImageDimension2D`, pixels.
    pub max_image_dimension_2d: u32,
    /// `maxFramebufferWidth`, pixels.
    pub max_framebuffer_width: u32,
    /// `maxFramebufferHeight`, pixels.
    pub max_framebuffer_height: u32,
    /// `maxColorAttachments`.
    pub max_color_attachments: u32,
    /// Every device-local memory type is also host-visible (lavapipe, integrated GPUs): meshes
    /// written in place are in device-local memory already (see
    /// [`StaticMemory`](crate::render::StaticMemory)).
    pub unified_memory: bool,
    /// The property flags of each memory type, in the device's order.
    pub memory_types: Vec<vk::MemoryPropertyFlags>,
    /// `maxUniformBufferRange`, bytes.
    pub max_uniform_buffer_range: u32,
    /// `maxPushConstantsSize`, bytes.
    pub max_push_constants_size: u32,
    /// Sample counts usable for both the colour and the depth target.
    pub sample_counts: Vec<u32>,
    /// float16 shader arithmetic (`shaderFloat16`), enabled when offered.
    pub shader_float16: bool,
    /// The smaller of `maxVertexOutputComponents` and `maxFragmentInputComponents`: what the lit
    /// pass's stage interface may use (see [`crate::gpu::shader::flat_light_capacity`]).
    pub max_stage_io_components: u32,
}

/// The logical device and what it owns.
pub(crate) struct Device {
    pub(crate) raw: ash::Device,
    pub(crate) instance: Arc<Instance>,
    // Surface queries (the viewer), pipeline-cache identity.
    pub(crate) physical: vk::PhysicalDevice,
    // None: an engine's device whose queue illum was not given; illum then never submits.
    queue: Option<Arc<Mutex<vk::Queue>>>,
    pub(crate) queue_family: u32,
    allocator: ManuallyDrop<Arc<dyn DeviceAllocator>>,
    debug_utils: Option<ash::ext::debug_utils::Device>,
    pub(crate) info: DeviceInfo,
    // The optional features enabled on the device (by illum, or as the engine declared them).
    pub(crate) features: EnabledFeatures,
    // Where the lit layout's pipeline cache lives: the environment's choice for illum's own device,
    // the engine's for a lent one.
    pub(crate) pipeline_cache: CacheLocation,
    // False for an engine's device: Drop leaves it alone.
    owned: bool,
}

impl std::fmt::Debug for Device {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Device")
            .field("info", &self.info)
            .finish_non_exhaustive()
    }
}

fn kind_name(kind: vk::PhysicalDeviceType) -> &'static str {
    match kind {
        vk::PhysicalDeviceType::DISCRETE_GPU => "discrete GPU",
        vk::PhysicalDeviceType::INTEGRATED_GPU => "integrated GPU",
        vk::PhysicalDeviceType::VIRTUAL_GPU => "virtual GPU",
        vk::PhysicalDeviceType::CPU => "CPU",
        _ => "other",
    }
}

/// Lower is preferred: a real GPU first, the CPU driver (lavapipe) last.
fn preference(kind: vk::PhysicalDeviceType) -> u32 {
    match kind {
        vk::PhysicalDeviceType::DISCRETE_GPU => 0,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 4,
        _ => 3,
    }
}

fn sample_counts(flags: vk::SampleCountFlags) -> Vec<u32> {
    [1u32, 2, 4, 8, 16, 32, 64]
        .into_iter()
        .filter(|&n| flags.contains(vk::SampleCountFlags::from_raw(n)))
        .collect()
}

/// The property flags of `physical`'s memory types.
fn memory_types(
    instance: &ash::Instance,
    physical: vk::PhysicalDevice,
) -> Vec<vk::MemoryPropertyFlags> {
    // SAFETY: `physical` was enumerated from this instance; plain query.
    let props = unsafe { instance.get_physical_device_memory_properties(physical) };
    props.memory_types[..props.memory_type_count as usize]
        .iter()
        .map(|t| t.property_flags)
        .collect()
}

/// Whether every device-local memory type of `physical` is also host-visible.
fn unified_memory(instance: &ash::Instance, physical: vk::PhysicalDevice) -> bool {
    memory_types(instance, physical)
        .iter()
        .filter(|t| t.contains(vk::MemoryPropertyFlags::DEVICE_LOCAL))
        .all(|t| t.contains(vk::MemoryPropertyFlags::HOST_VISIBLE))
}

struct Candidate {
    physical: vk::PhysicalDevice,
    maintenance4: bool,
    dynamic_rendering: bool,
    independent_blend: bool,
    queue_family: u32,
    info: DeviceInfo,
    kind: vk::PhysicalDeviceType,
}

fn describe(instance: &Instance, index: usize, physical: vk::PhysicalDevice) -> Option<Candidate> {
    let raw = &instance.raw;
    let mut driver = vk::PhysicalDeviceDriverProperties::default();
    let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver);
    // SAFETY: `physical` was enumerated from this instance; the chain points at locals.
    unsafe { raw.get_physical_device_properties2(physical, &mut props2) };
    let props = props2.properties;
    if props.api_version < vk::API_VERSION_1_3 {
        return None;
    }
    // SAFETY: as above.
    let families = unsafe { raw.get_physical_device_queue_family_properties(physical) };
    let queue_family = families
        .iter()
        .position(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS))
        .and_then(|i| u32::try_from(i).ok())?;
    let limits = props.limits;
    let c_str = |chars: &[std::ffi::c_char]| {
        // SAFETY: Vulkan fills these fixed arrays with NUL-terminated strings.
        unsafe { CStr::from_ptr(chars.as_ptr()) }
            .to_string_lossy()
            .into_owned()
    };
    let mut features12 = vk::PhysicalDeviceVulkan12Features::default();
    let mut features13 = vk::PhysicalDeviceVulkan13Features::default();
    let mut features2 = vk::PhysicalDeviceFeatures2::default()
        .push_next(&mut features12)
        .push_next(&mut features13);
    // SAFETY: as above.
    unsafe { raw.get_physical_device_features2(physical, &mut features2) };
    let features10 = features2.features;
    let info = DeviceInfo {
        index,
        name: c_str(&props.device_name),
        kind: kind_name(props.device_type).to_string(),
        api_version: version_string(props.api_version),
        driver_name: c_str(&driver.driver_name),
        driver_info: c_str(&driver.driver_info),
        max_image_dimension_2d: limits.max_image_dimension2_d,
        max_framebuffer_width: limits.max_framebuffer_width,
        max_framebuffer_height: limits.max_framebuffer_height,
        max_color_attachments: limits.max_color_attachments,
        unified_memory: unified_memory(raw, physical),
        memory_types: memory_types(raw, physical),
        max_uniform_buffer_range: limits.max_uniform_buffer_range,
        max_push_constants_size: limits.max_push_constants_size,
        sample_counts: sample_counts(
            limits.framebuffer_color_sample_counts & limits.framebuffer_depth_sample_counts,
        ),
        shader_float16: features12.shader_float16 == vk::TRUE,
        max_stage_io_components: limits
            .max_vertex_output_components
            .min(limits.max_fragment_input_components),
    };
    Some(Candidate {
        physical,
        maintenance4: features13.maintenance4 == vk::TRUE,
        dynamic_rendering: features13.dynamic_rendering == vk::TRUE,
        independent_blend: features10.independent_blend == vk::TRUE,
        queue_family,
        info,
        kind: props.device_type,
    })
}

/// Every usable device (Vulkan 1.3 with a graphics queue), in enumeration order.
pub(crate) fn list(instance: &Instance) -> Result<Vec<DeviceInfo>> {
    Ok(candidates(instance)?.into_iter().map(|c| c.info).collect())
}

fn candidates(instance: &Instance) -> Result<Vec<Candidate>> {
    // SAFETY: plain query on a live instance.
    let physicals = unsafe { instance.raw.enumerate_physical_devices() }
        .map_err(vk_err("vkEnumeratePhysicalDevices"))?;
    Ok(physicals
        .into_iter()
        .enumerate()
        .filter_map(|(i, p)| describe(instance, i, p))
        .collect())
}

/// Picks by `choice` (an index, or a case-insensitive part of the name), else the most preferred.
fn choose(mut all: Vec<Candidate>, choice: Option<&str>) -> Result<Candidate> {
    let names = || all_names(&all);
    if let Some(choice) = choice {
        let wanted = choice.trim();
        let position = match wanted.parse::<usize>() {
            Ok(index) => all.iter().position(|c| c.info.index == index),
            Err(_) => {
                let lower = wanted.to_lowercase();
                all.iter()
                    .position(|c| c.info.name.to_lowercase().contains(&lower))
            }
        };
        return match position {
            Some(p) => Ok(all.swap_remove(p)),
            None => Err(Error::NoDevice(format!(
                "no device matches \"{wanted}\"; available: {}",
                names()
            ))),
        };
    }
    all.sort_by_key(|c| (preference(c.kind), c.info.index));
    all.into_iter()
        .next()
        .ok_or_else(|| Error::NoDevice("no Vulkan 1.3 device with a graphics queue".to_string()))
}

fn all_names(all: &[Candidate]) -> String {
    if all.is_empty() {
        return "none".to_string();
    }
    all.iter()
        .map(|c| format!("{}: {}", c.info.index, c.info.name))
        .collect::<Vec<_>>()
        .join(", ")
}

impl Device {
    /// `extensions`: device extensions to enable (the viewer's `VK_KHR_swapchain`).
    pub(crate) fn new(
        instance: Arc<Instance>,
        choice: Option<&str>,
        extensions: &[&CStr],
    ) -> Result<Arc<Device>> {
        let chosen = choose(candidates(&instance)?, choice)?;
        let priorities = [1.0f32];
        let queue_info = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(chosen.queue_family)
            .queue_priorities(&priorities)];
        // maintenance4 (core in 1.3) relaxes interface matching: the G-buffer pass reuses lit.vert,
        // whose Gouraud colour outputs its fragment stage does not read.
        let mut features12 = vk::PhysicalDeviceVulkan12Features::default()
            .shader_float16(chosen.info.shader_float16);
        // dynamicRendering: an engine may record illum into its own rendering scope on a context
        // illum made (`Renderer::prepare_view`).
        let mut features13 = vk::PhysicalDeviceVulkan13Features::default()
            .maintenance4(chosen.maintenance4)
            .dynamic_rendering(chosen.dynamic_rendering);
        // independentBlend: a scope with several colour attachments, illum writing one.
        let features10 =
            vk::PhysicalDeviceFeatures::default().independent_blend(chosen.independent_blend);
        let extension_ptrs: Vec<_> = extensions.iter().map(|e| e.as_ptr()).collect();
        let create_info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_info)
            .enabled_features(&features10)
            .enabled_extension_names(&extension_ptrs)
            .push_next(&mut features12)
            .push_next(&mut features13);
        let raw = {
            // The loader adds the device to its process-wide list (and ash loads the device's
            // functions) while no other thread of illum looks a device up in it.
            let _change = loader_lock::exclusive();
            // SAFETY: the physical device comes from this instance; create_info points at locals.
            unsafe {
                instance
                    .raw
                    .create_device(chosen.physical, &create_info, None)
            }
        }
        .map_err(vk_err("vkCreateDevice"))?;
        // SAFETY: the family was created with one queue.
        let queue = unsafe { raw.get_device_queue(chosen.queue_family, 0) };

        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.raw.clone(),
            device: raw.clone(),
            physical_device: chosen.physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        });
        let allocator = match allocator {
            Ok(a) => a,
            Err(source) => {
                let _change = loader_lock::exclusive();
                // SAFETY: nothing was created from the device yet.
                unsafe { raw.destroy_device(None) };
                return Err(Error::Allocation {
                    what: "the allocator".to_string(),
                    source: Box::new(source),
                });
            }
        };
        let debug_utils = instance.debug_utils.as_ref().map(|_| {
            let _lookup = loader_lock::shared();
            ash::ext::debug_utils::Device::new(&instance.raw, &raw)
        });
        let features = EnabledFeatures {
            dynamic_rendering: chosen.dynamic_rendering,
            shader_float16: chosen.info.shader_float16,
            independent_blend: chosen.independent_blend,
        };
        let device = Device {
            raw,
            instance,
            physical: chosen.physical,
            queue: Some(Arc::new(Mutex::new(queue))),
            queue_family: chosen.queue_family,
            allocator: ManuallyDrop::new(Arc::new(GpuAllocator::new(Arc::new(Mutex::new(
                allocator,
            ))))),
            debug_utils,
            info: chosen.info,
            features,
            pipeline_cache: CacheLocation::from_env(),
            owned: true,
        };
        device.set_name(queue, "illum graphics queue");
        Ok(Arc::new(device))
    }

    /// Borrows an engine's device (see [`ExternalContext`] for the contract), checking what can be
    /// checked before anything is created or recorded: the device's and the instance's Vulkan
    /// version, the queue family, the debug-utils claim and the declared features.
    pub(crate) fn external(external: ExternalContext) -> Result<Arc<Device>> {
        let ExternalContext {
            entry,
            instance,
            physical_device,
            device,
            queue_family,
            queue,
            allocator,
            debug_utils,
            features,
            pipeline_cache,
        } = external;
        check_external_versions(&entry, &instance, physical_device, &device, debug_utils)?;
        let instance = Instance::external(entry, instance, debug_utils);
        // One enumeration per context: the index is what `illum info` and `--device` show.
        // SAFETY: plain query on the engine's live instance.
        let physicals = unsafe { instance.raw.enumerate_physical_devices() }
            .map_err(vk_err("vkEnumeratePhysicalDevices"))?;
        let index = physicals
            .iter()
            .position(|&p| p == physical_device)
            .ok_or_else(|| {
                external_error(
                    "ExternalContext.physical_device",
                    "is not a device of ExternalContext.instance".to_string(),
                )
            })?;
        let mut candidate = describe(&instance, index, physical_device).ok_or_else(|| {
            external_error(
                "ExternalContext.physical_device",
                "illum needs Vulkan 1.3 and a graphics queue".to_string(),
            )
        })?;
        // SAFETY: as above.
        let families = unsafe {
            instance
                .raw
                .get_physical_device_queue_family_properties(physical_device)
        };
        let graphics = families
            .get(queue_family as usize)
            .is_some_and(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS));
        if !graphics {
            return Err(external_error(
                "ExternalContext.queue_family",
                format!("family {queue_family} does not exist or has no graphics queue"),
            ));
        }
        let offered = [
            (
                "dynamic_rendering",
                "dynamicRendering",
                features.dynamic_rendering,
                candidate.dynamic_rendering,
            ),
            (
                "shader_float16",
                "shaderFloat16",
                features.shader_float16,
                candidate.info.shader_float16,
            ),
            (
                "independent_blend",
                "independentBlend",
                features.independent_blend,
                candidate.independent_blend,
            ),
        ];
        for (field, vulkan_name, declared, offered) in offered {
            if declared && !offered {
                return Err(external_error(
                    &format!("ExternalContext.features.{field}"),
                    format!(
                        "{} does not offer {vulkan_name}, so the device cannot have been created \
                         with it",
                        candidate.info.name
                    ),
                ));
            }
        }
        // What the device offers is not what the engine enabled, which cannot be queried.
        candidate.info.shader_float16 = features.shader_float16;
        let allocator: Arc<dyn DeviceAllocator> = match allocator {
            Some(lent) => lent,
            None => Arc::new(GpuAllocator::new(Arc::new(Mutex::new(
                Allocator::new(&AllocatorCreateDesc {
                    instance: instance.raw.clone(),
                    device: device.clone(),
                    physical_device,
                    debug_settings: Default::default(),
                    buffer_device_address: false,
                    allocation_sizes: Default::default(),
                })
                .map_err(|source| Error::Allocation {
                    what: "illum's allocator on the engine's device".to_string(),
                    source: Box::new(source),
                })?,
            )))),
        };
        let pipeline_cache = match pipeline_cache {
            ExternalPipelineCache::None => CacheLocation::Off,
            ExternalPipelineCache::Host(cache) => CacheLocation::Borrowed(cache),
            ExternalPipelineCache::File(path) => CacheLocation::File(path),
        };
        let debug_utils = instance.debug_utils.as_ref().map(|_| {
            let _lookup = loader_lock::shared();
            ash::ext::debug_utils::Device::new(&instance.raw, &device)
        });
        Ok(Arc::new(Device {
            raw: device,
            instance,
            physical: physical_device,
            queue,
            queue_family,
            allocator: ManuallyDrop::new(allocator),
            debug_utils,
            info: candidate.info,
            features,
            pipeline_cache,
            owned: false,
        }))
    }

    /// Memory for a buffer (`linear`) or an optimally tiled image with `requirements`, named
    /// `name`, from the device's allocator; mapped for the host uses.
    pub(crate) fn allocate(
        &self,
        name: &str,
        requirements: vk::MemoryRequirements,
        usage: MemoryUse,
        linear: bool,
    ) -> Result<BoundMemory> {
        let failed = |source| Error::Allocation {
            what: format!("{name} ({} bytes)", requirements.size),
            source,
        };
        let block = self
            .allocator
            .allocate(&MemoryRequest {
                name,
                requirements,
                usage,
                linear,
            })
            .map_err(failed)?;
        let mapped = match usage {
            MemoryUse::DeviceLocal => None,
            MemoryUse::Upload | MemoryUse::Readback => match self.allocator.map(&block) {
                Ok(pointer) => Some(pointer),
                Err(source) => {
                    self.allocator.free(block);
                    return Err(failed(source));
                }
            },
        };
        Ok(BoundMemory::new(block, mapped))
    }

    /// Returns memory taken by [`Device::allocate`] (the GPU is done with its resource).
    pub(crate) fn free(&self, memory: BoundMemory) {
        self.allocator.free(memory.block);
    }

    /// The graphics queue, locked for submission; an error for an engine's device given without one.
    pub(crate) fn queue(&self) -> Result<MutexGuard<'_, vk::Queue>> {
        let queue = self.queue.as_ref().ok_or_else(|| Error::InvalidUse {
            what: "ExternalContext.queue".to_string(),
            message: "illum was given no queue, so it cannot submit; record into your own command \
                      buffer with Renderer::record instead"
                .to_string(),
        })?;
        Ok(queue
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner()))
    }

    /// Gives `handle` a debug-utils name so validation messages point at it. No-op without the
    /// extension.
    pub(crate) fn set_name<H: vk::Handle>(&self, handle: H, name: &str) {
        let Some(debug_utils) = &self.debug_utils else {
            return;
        };
        let Ok(name) = std::ffi::CString::new(name) else {
            return;
        };
        let info = vk::DebugUtilsObjectNameInfoEXT::default()
            .object_handle(handle)
            .object_name(&name);
        // The loader looks this device up in its process-wide list (see `loader_lock`).
        let _lookup = loader_lock::shared();
        // SAFETY: `handle` is a live object of this device; naming has no other effect. A failure to
        // name is harmless, so the result is ignored.
        let _ = unsafe { debug_utils.set_debug_utils_object_name(&info) };
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        if !self.owned {
            // The engine's device: only illum's reference to the allocator goes. The engine keeps
            // the device and waits for it as it sees fit.
            // SAFETY: the allocator is not used after this.
            unsafe { ManuallyDrop::drop(&mut self.allocator) };
            return;
        }
        // SAFETY: the last Arc is gone, so no object created from this device remains except the
        // allocator's memory blocks, which it frees on drop, before the device goes.
        unsafe {
            let _ = self.raw.device_wait_idle();
            ManuallyDrop::drop(&mut self.allocator);
            // The driver frees its device and the loader its entry while no other thread of
            // illum looks a device up (see `loader_lock`).
            let _change = loader_lock::exclusive();
            self.raw.destroy_device(None);
        }
    }
}
