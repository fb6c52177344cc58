//! The swapchain: its images, the format that shows the scene's output encoding, and one
//! "rendered" semaphore per image.
//!
//! **Format.** The lit pass renders linear RGBA32F; a frame blits it into the swapchain image, and
//! the blit's float-to-8-bit conversion does what `output.rs` does for the PNG: an `_UNORM` image
//! for `rgba8` (clamp, round, no gamma) and an `_SRGB` image for `srgb8` (clamp, encode, round), so
//! the window shows the bytes `illum render` writes. `rgba32f` scenes show clamped linear values.
//!
//! **Recreation.** On a resize, `VK_ERROR_OUT_OF_DATE_KHR` or `VK_SUBOPTIMAL_KHR` the viewer makes a
//! new swapchain with the old one as `oldSwapchain`, after the frames in flight and the queue's
//! presents have completed (a resize is rare, so that wait is not per frame), then drops the old one.
//!
//! **Semaphores.** A present waits on the semaphore its frame's submission signalled. That wait is
//! known to be over only when the same image is acquired again, so the semaphore belongs to the
//! image, not to the frame in flight.

use std::sync::Arc;

use ash::vk;

use super::surface::Surface;
use crate::error::vk_err;
use crate::gpu::command::semaphore;
use crate::gpu::device::Device;
use crate::gpu::handle::Owned;
use crate::render::ColorTarget;
use crate::scene::OutputFormat;
use crate::{Error, Result};

/// Swapchain formats by preference for an encoding: 8-bit BGRA or RGBA, in the sRGB colour space.
fn preferred_formats(output: OutputFormat) -> [vk::Format; 2] {
    match output {
        OutputFormat::Srgb8 => [vk::Format::B8G8R8A8_SRGB, vk::Format::R8G8B8A8_SRGB],
        OutputFormat::Rgba8 | OutputFormat::Rgba32f => {
            [vk::Format::B8G8R8A8_UNORM, vk::Format::R8G8B8A8_UNORM]
        }
    }
}

/// The surface format that shows `output`'s bytes, among those `offered` that `usable` accepts.
pub(crate) fn choose_format(
    offered: &[vk::SurfaceFormatKHR],
    output: OutputFormat,
    usable: impl Fn(vk::Format) -> bool,
) -> Option<vk::SurfaceFormatKHR> {
    preferred_formats(output).into_iter().find_map(|format| {
        offered
            .iter()
            .find(|f| f.format == format && f.color_space == vk::ColorSpaceKHR::SRGB_NONLINEAR)
            .filter(|f| usable(f.format))
            .copied()
    })
}

/// Reorders a copy of a swapchain image of `format` (one [`choose_format`] picks) to RGBA.
pub(crate) fn to_rgba8(format: vk::Format, mut bytes: Vec<u8>) -> Vec<u8> {
    if matches!(
        format,
        vk::Format::B8G8R8A8_UNORM | vk::Format::B8G8R8A8_SRGB
    ) {
        for pixel in bytes.chunks_exact_mut(4) {
            pixel.swap(0, 2);
        }
    }
    bytes
}

/// What [`Swapchain::present`] and [`Swapchain::acquire`] report besides success.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Fit {
    /// The swapchain matches the surface.
    Good,
    /// It still works but should be recreated (`VK_SUBOPTIMAL_KHR`).
    Suboptimal,
    /// It must be recreated (`VK_ERROR_OUT_OF_DATE_KHR`); the operation did not happen.
    OutOfDate,
}

pub(crate) struct Swapchain {
    loader: ash::khr::swapchain::Device,
    raw: vk::SwapchainKHR,
    images: Vec<vk::Image>,
    rendered: Vec<Owned<vk::Semaphore>>,
    format: vk::Format,
    output: OutputFormat,
    extent: vk::Extent2D,
    device: Arc<Device>,
}

impl Swapchain {
    /// A swapchain on `surface` showing `output`'s encoding, `size` pixels unless the surface
    /// dictates its extent. `old`, if any, is retired (the caller drops it afterwards).
    pub(crate) fn new(
        device: &Arc<Device>,
        surface: &Surface,
        size: vk::Extent2D,
        output: OutputFormat,
        old: Option<&Swapchain>,
    ) -> Result<Swapchain> {
        let caps = surface.capabilities()?;
        let extent = if caps.current_extent.width == u32::MAX {
            vk::Extent2D {
                width: size
                    .width
                    .clamp(caps.min_image_extent.width, caps.max_image_extent.width),
                height: size
                    .height
                    .clamp(caps.min_image_extent.height, caps.max_image_extent.height),
            }
        } else {
            caps.current_extent
        };
        let usage = vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC;
        if !caps.supported_usage_flags.contains(usage) {
            return Err(Error::Window {
                what: "cannot make a swapchain",
                message: format!(
                    "the surface offers image usage {:?}, the viewer needs {usage:?}",
                    caps.supported_usage_flags
                ),
            });
        }
        let format = pick_format(device, surface, output)?;
        // One image more than the minimum, so that acquiring rarely waits on the presentation engine.
        let mut image_count = caps.min_image_count + 1;
        if caps.max_image_count != 0 {
            image_count = image_count.min(caps.max_image_count);
        }
        let composite = [
            vk::CompositeAlphaFlagsKHR::OPAQUE,
            vk::CompositeAlphaFlagsKHR::INHERIT,
            vk::CompositeAlphaFlagsKHR::PRE_MULTIPLIED,
            vk::CompositeAlphaFlagsKHR::POST_MULTIPLIED,
        ]
        .into_iter()
        .find(|&c| caps.supported_composite_alpha.contains(c))
        .unwrap_or(vk::CompositeAlphaFlagsKHR::OPAQUE);
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(surface.raw())
            .min_image_count(image_count)
            .image_format(format.format)
            .image_color_space(format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(usage)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(composite)
            // FIFO: always supported, and it paces the viewer to the display.
            .present_mode(vk::PresentModeKHR::FIFO)
            .clipped(true)
            .old_swapchain(old.map_or(vk::SwapchainKHR::null(), |o| o.raw));
        let (loader, raw) = {
            // Both look the device up in the loader's process-wide list (see
            // `crate::gpu::loader_lock`).
            let _lookup = crate::gpu::loader_lock::shared();
            let loader = ash::khr::swapchain::Device::new(&device.instance.raw, &device.raw);
            // SAFETY: the create info is valid for this surface (extent, usage, format and
            // composite alpha checked against its capabilities); `old`, if any, is a swapchain of
            // the same surface.
            let raw = unsafe { loader.create_swapchain(&info, None) };
            (loader, raw)
        };
        let raw = raw.map_err(vk_err("vkCreateSwapchainKHR"))?;
        let mut swapchain = Swapchain {
            loader,
            raw,
            images: Vec::new(),
            rendered: Vec::new(),
            format: format.format,
            output,
            extent,
            device: Arc::clone(device),
        };
        // SAFETY: a live swapchain.
        swapchain.images = unsafe { swapchain.loader.get_swapchain_images(raw) }
            .map_err(vk_err("vkGetSwapchainImagesKHR"))?;
        for (i, &image) in swapchain.images.iter().enumerate() {
            device.set_name(image, &format!("swapchain image {i}"));
            let rendered = semaphore(device, &format!("swapchain image {i} rendered"))?;
            swapchain.rendered.push(rendered);
        }
        Ok(swapchain)
    }

    pub(crate) fn extent(&self) -> vk::Extent2D {
        self.extent
    }

    pub(crate) fn format(&self) -> vk::Format {
        self.format
    }

    /// The scene encoding this swapchain was made for.
    pub(crate) fn output(&self) -> OutputFormat {
        self.output
    }

    pub(crate) fn image(&self, index: u32) -> vk::Image {
        self.images[index as usize]
    }

    /// The semaphore the frame drawing into image `index` signals and its present waits on.
    pub(crate) fn rendered(&self, index: u32) -> vk::Semaphore {
        self.rendered[index as usize].raw()
    }

    /// The next image to draw into, once `signal` is signalled; `None` with [`Fit::OutOfDate`].
    pub(crate) fn acquire(&self, signal: vk::Semaphore) -> Result<(Option<u32>, Fit)> {
        // SAFETY: `signal` is unsignalled with no pending operation (its frame's fence was waited).
        let result = unsafe {
            self.loader
                .acquire_next_image(self.raw, u64::MAX, signal, vk::Fence::null())
        };
        match result {
            Ok((index, false)) => Ok((Some(index), Fit::Good)),
            Ok((index, true)) => Ok((Some(index), Fit::Suboptimal)),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok((None, Fit::OutOfDate)),
            Err(e) => Err(vk_err("vkAcquireNextImageKHR")(e)),
        }
    }

    /// Presents image `index` once its `rendered` semaphore is signalled.
    pub(crate) fn present(&self, index: u32) -> Result<Fit> {
        let waits = [self.rendered(index)];
        let swapchains = [self.raw];
        let indices = [index];
        let info = vk::PresentInfoKHR::default()
            .wait_semaphores(&waits)
            .swapchains(&swapchains)
            .image_indices(&indices);
        let queue = self.device.queue()?;
        // SAFETY: the queue is locked; the image was acquired and its frame submitted, signalling
        // `waits`, with the image left in PRESENT_SRC_KHR.
        match unsafe { self.loader.queue_present(*queue, &info) } {
            Ok(false) => Ok(Fit::Good),
            Ok(true) => Ok(Fit::Suboptimal),
            // The wait on the semaphore still happens.
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(Fit::OutOfDate),
            Err(e) => Err(vk_err("vkQueuePresentKHR")(e)),
        }
    }
}

/// A surface format for `output` that the blit can write from the lit pass's RGBA32F.
fn pick_format(
    device: &Device,
    surface: &Surface,
    output: OutputFormat,
) -> Result<vk::SurfaceFormatKHR> {
    let features = |format| {
        // SAFETY: a plain query on the device's physical device.
        unsafe {
            device
                .instance
                .raw
                .get_physical_device_format_properties(device.physical, format)
        }
        .optimal_tiling_features
    };
    // The viewer draws the lit pass on the f32 target and blits it.
    let source = ColorTarget::Float32.format();
    if !features(source).contains(vk::FormatFeatureFlags::BLIT_SRC) {
        return Err(Error::Window {
            what: "cannot show the lit pass",
            message: format!("{} cannot blit from {source:?}", device.info.name),
        });
    }
    let offered = surface.formats()?;
    let blit_dst = |format| features(format).contains(vk::FormatFeatureFlags::BLIT_DST);
    choose_format(&offered, output, blit_dst).ok_or_else(|| Error::Window {
        what: "cannot make a swapchain",
        message: format!(
            "none of {:?} (sRGB colour space, blit destination) among the surface's formats {:?}",
            preferred_formats(output),
            offered.iter().map(|f| f.format).collect::<Vec<_>>()
        ),
    })
}

impl Drop for Swapchain {
    fn drop(&mut self) {
        // Presents have no fence, so a frame's fence says nothing about the present that waits on
        // the image's "rendered" semaphore: only the queue going idle does. A swapchain goes at a
        // resize or at exit, so this wait is never per frame. A failed wait (a lost device) leaves
        // nothing better to do than to go on destroying.
        if let Ok(queue) = self.device.queue() {
            // SAFETY: the queue is locked for the call.
            let _ = unsafe { self.device.raw.queue_wait_idle(*queue) };
        }
        // SAFETY: the viewer drops a swapchain only after its frames' fences have signalled, and the
        // wait above covers its presents; the images are owned by the swapchain and go with it. The
        // semaphores (fields) are destroyed after it.
        unsafe { self.loader.destroy_swapchain(self.raw, None) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn surface_format(format: vk::Format) -> vk::SurfaceFormatKHR {
        vk::SurfaceFormatKHR {
            format,
            color_space: vk::ColorSpaceKHR::SRGB_NONLINEAR,
        }
    }

    #[test]
    fn format_follows_the_output_encoding() {
        // What lavapipe offers on X11.
        let offered = [
            surface_format(vk::Format::B8G8R8A8_SRGB),
            surface_format(vk::Format::B8G8R8A8_UNORM),
        ];
        let any = |_| true;
        let pick = |output| choose_format(&offered, output, any).map(|f| f.format);
        assert_eq!(pick(OutputFormat::Rgba8), Some(vk::Format::B8G8R8A8_UNORM));
        assert_eq!(
            pick(OutputFormat::Rgba32f),
            Some(vk::Format::B8G8R8A8_UNORM)
        );
        assert_eq!(pick(OutputFormat::Srgb8), Some(vk::Format::B8G8R8A8_SRGB));
    }

    #[test]
    fn format_needs_the_colour_space_and_the_blit() {
        let rgba = surface_format(vk::Format::R8G8B8A8_UNORM);
        let mut bgra_hdr = surface_format(vk::Format::B8G8R8A8_UNORM);
        bgra_hdr.color_space = vk::ColorSpaceKHR::EXTENDED_SRGB_LINEAR_EXT;
        let offered = [bgra_hdr, rgba];
        let chosen = choose_format(&offered, OutputFormat::Rgba8, |_| true);
        assert_eq!(chosen, Some(rgba));
        let no_blit = choose_format(&offered, OutputFormat::Rgba8, |f| {
            f != vk::Format::R8G8B8A8_UNORM
        });
        assert_eq!(no_blit, None);
        // An encoding is never shown through the other one's format.
        assert_eq!(choose_format(&[rgba], OutputFormat::Srgb8, |_| true), None);
    }

    #[test]
    fn readback_is_reordered_to_rgba() {
        let bgra = vec![1, 2, 3, 4, 5, 6, 7, 8];
        assert_eq!(
            to_rgba8(vk::Format::B8G8R8A8_UNORM, bgra.clone()),
            [3, 2, 1, 4, 7, 6, 5, 8]
        );
        assert_eq!(to_rgba8(vk::Format::R8G8B8A8_SRGB, bgra.clone()), bgra);
    }
}
