//! Device limits a scene must fit, checked before anything is created, with messages that name the
//! scene file, the key, the value and the Vulkan limit.

use crate::gpu::device::Device;
use crate::gpu::properties::physical_properties;
use crate::scene::Scene;
use crate::{Error, Result};

use super::uniforms::LightStd140;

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
    // Only the images some map reads (a scene's images are all read, but check what is drawn).
    let max_texture = info.max_image_dimension_2d;
    for image in &scene.images {
        if image.width > max_texture || image.height > max_texture {
            return Err(refuse(
                &format!("image {}", image.name),
                format!(
                    "a {} x {} texture exceeds the device limit {max_texture} \
                     (maxImageDimension2D)",
                    image.width, image.height
                ),
            ));
        }
    }
    let max_storage = physical_properties(device).limits.max_storage_buffer_range;
    if let Err(message) = lights_fit(scene.lights.len(), max_storage) {
        return Err(refuse("lights", message));
    }
    Ok(())
}

/// The light buffer holds every light (at least one entry) in one storage-buffer binding of at most
/// `max_storage_buffer_range` bytes.
fn lights_fit(count: usize, max_storage_buffer_range: u32) -> std::result::Result<(), String> {
    let bytes = count.max(1) as u64 * size_of::<LightStd140>() as u64;
    if bytes > u64::from(max_storage_buffer_range) {
        return Err(format!(
            "{count} lights take {bytes} bytes, more than the device limit of \
             {max_storage_buffer_range} bytes for one storage buffer (maxStorageBufferRange)"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lights_are_refused_past_max_storage_buffer_range() {
        // 64 bytes a light: 1024 lights fill 64 KiB exactly.
        assert_eq!(lights_fit(1024, 65536), Ok(()));
        assert_eq!(lights_fit(0, 64), Ok(()));
        let message = lights_fit(1025, 65536).unwrap_err();
        assert_eq!(
            message,
            "1025 lights take 65600 bytes, more than the device limit of 65536 bytes for one \
             storage buffer (maxStorageBufferRange)"
        );
    }
}
