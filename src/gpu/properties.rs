//! Physical-device properties that [`super::DeviceInfo`] does not carry (the pipeline cache's
//! identity, `maxStorageBufferRange`, the memory heaps and, with VK_EXT_memory_budget, what is
//! left of them), read from the physical device a [`Device`] was made from (the
//! handle kept at creation: physical devices are enumerated once per context).

use ash::vk;

use super::device::Device;

/// `VkPhysicalDeviceProperties` of `device`'s physical device.
pub(crate) fn physical_properties(device: &Device) -> vk::PhysicalDeviceProperties {
    // SAFETY: `device.physical` was enumerated from this instance, which outlives the device.
    unsafe {
        device
            .instance
            .raw
            .get_physical_device_properties(device.physical)
    }
}

/// Whether `format` offers all of `features` with optimal tiling on `device`.
pub(crate) fn optimal_tiling_supports(
    device: &Device,
    format: vk::Format,
    features: vk::FormatFeatureFlags,
) -> bool {
    // SAFETY: as above.
    let properties = unsafe {
        device
            .instance
            .raw
            .get_physical_device_format_properties(device.physical, format)
    };
    properties.optimal_tiling_features.contains(features)
}

/// A memory heap: its size, and (with VK_EXT_memory_budget) how much of it the process may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Heap {
    pub index: usize,
    pub size: u64,
    /// `heapBudget`, where the device offers VK_EXT_memory_budget: what this process may use of
    /// the heap, given what other processes use (its own allocations, such as a batch's cached
    /// targets, are part of it, not taken from it).
    pub available: Option<u64>,
}

impl Heap {
    /// What may be allocated from it: the budget where known, else its size.
    pub fn usable(&self) -> u64 {
        self.available.unwrap_or(self.size)
    }
}

/// The heaps images (device-local memory) and readback buffers (host-visible memory) come from:
/// the largest heap of a memory type with those properties.
pub(crate) fn memory_heaps(device: &Device) -> (Option<Heap>, Option<Heap>) {
    let raw = &device.instance.raw;
    let budget_ext = has_memory_budget(device);
    let mut budget = vk::PhysicalDeviceMemoryBudgetPropertiesEXT::default();
    let mut props2 = vk::PhysicalDeviceMemoryProperties2::default();
    if budget_ext {
        props2 = props2.push_next(&mut budget);
    }
    // SAFETY: the physical device comes from this instance; the chain holds a structure of an
    // extension the device offers, and points at locals.
    unsafe { raw.get_physical_device_memory_properties2(device.physical, &mut props2) };
    let props = props2.memory_properties;
    let heap = |index: usize| Heap {
        index,
        size: props.memory_heaps[index].size,
        available: budget_ext.then(|| budget.heap_budget[index]),
    };
    let largest = |wanted: vk::MemoryPropertyFlags| {
        props.memory_types[..props.memory_type_count as usize]
            .iter()
            .filter(|t| t.property_flags.contains(wanted))
            .map(|t| t.heap_index as usize)
            .filter(|&h| h < props.memory_heap_count as usize)
            .max_by_key(|&h| props.memory_heaps[h].size)
            .map(heap)
    };
    (
        largest(vk::MemoryPropertyFlags::DEVICE_LOCAL),
        largest(vk::MemoryPropertyFlags::HOST_VISIBLE),
    )
}

/// Whether the physical device offers VK_EXT_memory_budget (a physical-device query, so offering
/// is enough).
fn has_memory_budget(device: &Device) -> bool {
    // SAFETY: as above.
    let extensions = unsafe {
        device
            .instance
            .raw
            .enumerate_device_extension_properties(device.physical)
    };
    extensions.is_ok_and(|list| {
        list.iter().any(|e| {
            e.extension_name_as_c_str()
                .is_ok_and(|name| name == ash::ext::memory_budget::NAME)
        })
    })
}

/// `maxResourceSize` of an optimally tiled 2D image of `format` with `usage`
/// (`vkGetPhysicalDeviceImageFormatProperties`), or `None` where the device does not offer the
/// combination (which image creation then reports).
pub(crate) fn max_image_resource_size(
    device: &Device,
    format: vk::Format,
    usage: vk::ImageUsageFlags,
) -> Option<u64> {
    // SAFETY: as above; plain query.
    let properties = unsafe {
        device
            .instance
            .raw
            .get_physical_device_image_format_properties(
                device.physical,
                format,
                vk::ImageType::TYPE_2D,
                vk::ImageTiling::OPTIMAL,
                usage,
                vk::ImageCreateFlags::empty(),
            )
    };
    properties.ok().map(|p| p.max_resource_size)
}
