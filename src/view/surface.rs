//! The window's Vulkan surface. It owns the window too, so the window outlives the surface made
//! from it; the surface holds the device (and through it the instance) so it goes before both.

use std::ffi::CStr;
use std::sync::Arc;

use ash::vk;
use raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use winit::window::Window;

use crate::error::vk_err;
use crate::gpu::device::Device;
use crate::{Error, Result};

/// The instance extensions a surface on `display` needs (`VK_KHR_surface` and the platform's).
pub(crate) fn required_extensions(display: &impl HasDisplayHandle) -> Result<Vec<&'static CStr>> {
    let handle = display.display_handle().map_err(|e| Error::Window {
        what: "cannot get the display handle",
        message: e.to_string(),
    })?;
    let names = ash_window::enumerate_required_extensions(handle.as_raw())
        .map_err(vk_err("ash_window::enumerate_required_extensions"))?;
    Ok(names
        .iter()
        // SAFETY: ash-window returns pointers to its own NUL-terminated 'static extension names.
        .map(|&name| unsafe { CStr::from_ptr(name) })
        .collect())
}

/// A `VkSurfaceKHR` on a winit window.
pub(crate) struct Surface {
    loader: ash::khr::surface::Instance,
    raw: vk::SurfaceKHR,
    device: Arc<Device>,
    // Dropped after `Drop::drop` has destroyed the surface.
    window: Arc<Window>,
}

impl Surface {
    /// A surface on `window`; fails unless `device`'s queue can present to it.
    pub(crate) fn new(device: &Arc<Device>, window: Arc<Window>) -> Result<Surface> {
        let handle_error = |e: raw_window_handle::HandleError| Error::Window {
            what: "cannot get the window's handles",
            message: e.to_string(),
        };
        let display = window.display_handle().map_err(handle_error)?.as_raw();
        let window_handle = window.window_handle().map_err(handle_error)?.as_raw();
        let instance = &device.instance;
        // SAFETY: the handles are those of a live window, which `Surface` keeps alive until the
        // surface is destroyed; the instance was created with `required_extensions`.
        let raw = unsafe {
            ash_window::create_surface(&instance.entry, &instance.raw, display, window_handle, None)
        }
        .map_err(vk_err("vkCreate*SurfaceKHR"))?;
        let loader = ash::khr::surface::Instance::new(&instance.entry, &instance.raw);
        let surface = Surface {
            loader,
            raw,
            device: Arc::clone(device),
            window,
        };
        // SAFETY: the physical device, its queue family and the surface belong to this instance.
        let supported = unsafe {
            surface.loader.get_physical_device_surface_support(
                device.physical,
                device.queue_family,
                raw,
            )
        }
        .map_err(vk_err("vkGetPhysicalDeviceSurfaceSupportKHR"))?;
        if !supported {
            return Err(Error::Window {
                what: "cannot present to the window",
                message: format!(
                    "the graphics queue of {} cannot present to this surface",
                    device.info.name
                ),
            });
        }
        Ok(surface)
    }

    pub(crate) fn raw(&self) -> vk::SurfaceKHR {
        self.raw
    }

    pub(crate) fn window(&self) -> &Window {
        &self.window
    }

    pub(crate) fn capabilities(&self) -> Result<vk::SurfaceCapabilitiesKHR> {
        // SAFETY: live surface and physical device of one instance.
        unsafe {
            self.loader
                .get_physical_device_surface_capabilities(self.device.physical, self.raw)
        }
        .map_err(vk_err("vkGetPhysicalDeviceSurfaceCapabilitiesKHR"))
    }

    pub(crate) fn formats(&self) -> Result<Vec<vk::SurfaceFormatKHR>> {
        // SAFETY: as above.
        unsafe {
            self.loader
                .get_physical_device_surface_formats(self.device.physical, self.raw)
        }
        .map_err(vk_err("vkGetPhysicalDeviceSurfaceFormatsKHR"))
    }
}

impl Drop for Surface {
    fn drop(&mut self) {
        // SAFETY: the swapchains made from the surface are gone (the viewer drops them first); the
        // window is still alive (a field, dropped after this).
        unsafe { self.loader.destroy_surface(self.raw, None) };
    }
}
