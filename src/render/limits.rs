//! Device limits a scene must fit, checked before anything is created, with messages that name the
//! scene file, the key, the value and the Vulkan limit; and the GPU memory its image needs
//! ([`check_image_memory`]), checked against the device's heaps before anything is allocated.

use ash::vk;

use crate::gpu::device::{Device, DEPTH_FORMAT};
use crate::gpu::properties::{max_image_resource_size, memory_heaps, physical_properties, Heap};
use crate::scene::Scene;
use crate::{Error, Result};

use super::lit_pass::ColorTarget;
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

/// The GPU memory one frame of a scene's image takes, in bytes: what the renderer allocates for
/// it whatever the scene draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct ImageMemory {
    /// Colour attachments, every sample (device-local).
    pub color: u64,
    /// The resolve targets under MSAA (device-local).
    pub resolve: u64,
    /// The depth attachment, every sample (device-local).
    pub depth: u64,
    /// The readback copy of each colour attachment (host-visible).
    pub readback: u64,
}

impl ImageMemory {
    /// `attachments` colour attachments of `bytes_per_pixel` at the scene's size and samples.
    pub fn of(scene: &Scene, bytes_per_pixel: u64, attachments: u64) -> ImageMemory {
        let pixels = u64::from(scene.image.width) * u64::from(scene.image.height);
        let samples = u64::from(scene.image.samples);
        let plane = pixels * bytes_per_pixel * attachments;
        ImageMemory {
            color: plane * samples,
            resolve: if samples > 1 { plane } else { 0 },
            depth: pixels * 4 * samples,
            readback: plane,
        }
    }

    fn device_local(&self) -> u64 {
        self.color + self.resolve + self.depth
    }
}

/// Bytes as a person reads them: `17.2 GB`.
fn gigabytes(bytes: u64) -> String {
    format!("{:.2} GB", bytes as f64 / 1e9)
}

/// Host memory the system reports available (Linux `MemAvailable`), for a CPU device.
fn host_available() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Refuses a scene whose image needs more memory than the device's heaps can give: the
/// device-local heap for the attachments, the host-visible heap for the readback (the same heap
/// on a device with one), each heap's VK_EXT_memory_budget `heapBudget` where the device offers
/// the extension, else its size. A CPU device (lavapipe) allocates host memory past the heap size it
/// reports, so for it the host's available memory counts where it is larger.
pub(crate) fn check_image_memory(device: &Device, scene: &Scene, color: ColorTarget) -> Result<()> {
    let need = ImageMemory::of(scene, color.bytes_per_pixel(), 1);
    let image = &scene.image;
    // One image may be no larger than the device allows for its format (`maxResourceSize`).
    let attachment = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
    let depth_usage = vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT;
    for (what, format, usage, bytes) in [
        ("colour", color.format(), attachment, need.color),
        ("depth", DEPTH_FORMAT, depth_usage, need.depth),
    ] {
        let Some(max) = max_image_resource_size(device, format, usage) else {
            continue;
        };
        if bytes > max {
            return Err(Error::DeviceLimit {
                path: scene.source.clone(),
                key: "image".to_string(),
                message: format!(
                    "{}x{} at {} sample(s): its {what} attachment ({format:?}) takes {bytes} \
                     bytes, more than the device's limit of {max} bytes for one image \
                     (maxResourceSize) on {}: lower image.width, image.height or image.samples",
                    image.width, image.height, image.samples, device.info.name
                ),
            });
        }
    }
    let (local, host) = memory_heaps(device);
    let cpu = device.info.kind == "CPU";
    let usable = |heap: &Heap| {
        let from_heap = heap.usable();
        match host_available() {
            Some(host) if cpu => from_heap.max(host),
            _ => from_heap,
        }
    };
    let check = |heap: Option<Heap>, bytes: u64| -> Result<()> {
        let Some(heap) = heap else { return Ok(()) };
        let can = usable(&heap);
        if bytes <= can {
            return Ok(());
        }
        let of = match (heap.available, cpu) {
            (_, true) => "the host's available memory".to_string(),
            (Some(_), false) => {
                format!("the VK_EXT_memory_budget of heap {}", heap.index)
            }
            (None, false) => format!("heap {}", heap.index),
        };
        Err(Error::DeviceLimit {
            path: scene.source.clone(),
            key: "image".to_string(),
            message: format!(
                "{}x{} at {} sample(s) needs {} of GPU memory (colour {}, resolve {}, depth {}, \
                 readback {}), more than the {} that {of} has on {}: lower image.width, \
                 image.height or image.samples",
                image.width,
                image.height,
                image.samples,
                gigabytes(bytes),
                gigabytes(need.color),
                gigabytes(need.resolve),
                gigabytes(need.depth),
                gigabytes(need.readback),
                gigabytes(can),
                device.info.name
            ),
        })
    };
    match (local, host) {
        (Some(l), Some(h)) if l.index == h.index => {
            check(Some(l), need.device_local() + need.readback)
        }
        (l, h) => {
            check(l, need.device_local())?;
            check(h, need.readback)
        }
    }
}

/// A failed GPU allocation while preparing `scene`, as an error that names the scene and its
/// image (the allocator names only the resource and its size).
pub(crate) fn name_allocation(error: Error, scene: &Scene) -> Error {
    match error {
        Error::Allocation { what, source } => Error::DeviceLimit {
            path: scene.source.clone(),
            key: "image".to_string(),
            message: format!(
                "{}x{} at {} sample(s): cannot allocate GPU memory for {what}: {source}",
                scene.image.width, scene.image.height, scene.image.samples
            ),
        },
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_image_memory_counts_every_sample_and_copy() {
        let mut scene = crate::scene::Scene::from_str(
            "[image]\nwidth = 16384\nheight = 16384\nsamples = 4\n",
            std::path::Path::new("s.toml"),
        )
        .unwrap();
        let plane = 16384u64 * 16384 * 16;
        let need = ImageMemory::of(&scene, 16, 1);
        assert_eq!(need.color, 4 * plane);
        assert_eq!((need.resolve, need.readback), (plane, plane));
        assert_eq!(need.depth, 16384 * 16384 * 4 * 4);
        assert_eq!(need.device_local(), 4 * plane + plane + need.depth);
        scene.image.samples = 1;
        assert_eq!(ImageMemory::of(&scene, 4, 2).resolve, 0);
        assert_eq!(gigabytes(25_769_803_776), "25.77 GB");
    }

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
