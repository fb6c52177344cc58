//! Device limits a scene must fit, checked before anything is created, with messages that name the
//! scene file, the key, the value and the Vulkan limit.

use crate::gpu::device::Device;
use crate::scene::Scene;
use crate::{Error, Result};

/// Refuses scenes the device cannot render, naming the key, the value, the limit and its Vulkan name.
pub(crate) fn check_limits(device: &Device, scene: &Scene) -> Result<()> {
    let info = &device.info;
    let refuse = |key: &str, message: String| Error::DeviceLimit {
        path: scene.source.clone(),
        key: key.to_string(),
        message: format!("{message} on {}", info.name),
    };
    let max_width = info.max_image_dimension_2d.min(info.max_framebuffer_width);
    let max_height = info.max_image_dimension_2d.min(info.max_framebuffer_height);
    let image = &scene.image;
    if image.width > max_width {
        let limits = "maxImageDimension2D, maxFramebufferWidth";
        return Err(refuse(
            "image.width",
            format!(
                "{} exceeds the device limit {max_width} ({limits})",
                image.width
            ),
        ));
    }
    if image.height > max_height {
        let limits = "maxImageDimension2D, maxFramebufferHeight";
        return Err(refuse(
            "image.height",
            format!(
                "{} exceeds the device limit {max_height} ({limits})",
                image.height
            ),
        ));
    }
    if !info.sample_counts.contains(&image.samples) {
        let offered: Vec<String> = info.sample_counts.iter().map(u32::to_string).collect();
        let limits = "framebufferColorSampleCounts & framebufferDepthSampleCounts";
        return Err(refuse(
            "image.samples",
            format!(
                "{} samples are not offered by the device, which has {} ({limits})",
                image.samples,
                offered.join(", ")
            ),
        ));
    }
    Ok(())
}
