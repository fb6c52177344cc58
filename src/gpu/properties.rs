//! Physical-device properties that [`super::DeviceInfo`] does not carry (the pipeline cache's
//! identity, `maxStorageBufferRange`), read again from the physical device a [`Device`] was made from.

use ash::vk;

use super::device::Device;
use crate::error::vk_err;
use crate::{Error, Result};

/// `VkPhysicalDeviceProperties` of `device`'s physical device (`DeviceInfo::index` is its index in
/// the instance's enumeration, which does not change while the instance lives).
pub(crate) fn physical_properties(device: &Device) -> Result<vk::PhysicalDeviceProperties> {
    let physical = physical_device(device)?;
    // SAFETY: `physical` was enumerated from this instance.
    Ok(unsafe { device.instance.raw.get_physical_device_properties(physical) })
}

/// Whether `format` offers all of `features` with optimal tiling on `device`.
pub(crate) fn optimal_tiling_supports(
    device: &Device,
    format: vk::Format,
    features: vk::FormatFeatureFlags,
) -> Result<bool> {
    let physical = physical_device(device)?;
    // SAFETY: `physical` was enumerated from this instance.
    let properties = unsafe {
        device
            .instance
            .raw
            .get_physical_device_format_properties(physical, format)
    };
    Ok(properties.optimal_tiling_features.contains(features))
}

fn physical_device(device: &Device) -> Result<vk::PhysicalDevice> {
    let instance = &device.instance.raw;
    // SAFETY: plain query on a live instance.
    let physical = unsafe { instance.enumerate_physical_devices() }
        .map_err(vk_err("vkEnumeratePhysicalDevices"))?;
    physical
        .get(device.info.index)
        .copied()
        .ok_or(Error::Internal(
            "the device's physical device is no longer enumerated",
        ))
}
