//! Physical-device properties that [`super::DeviceInfo`] does not carry (the pipeline cache's
//! identity, `maxStorageBufferRange`), read from the physical device a [`Device`] was made from (the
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
