//! `Owned<H>`: one owner per Vulkan object that has no memory of its own (pipelines, layouts, render
//! passes, framebuffers, pools, fences, shader modules). It destroys the handle on drop and keeps the
//! device alive until then, so objects always go before their device.

use std::sync::Arc;

use ash::vk;

use super::device::Device;

/// Destroys a handle of type `H` on `device`.
pub(crate) type Destroy<H> = unsafe fn(&ash::Device, H);

pub(crate) struct Owned<H: vk::Handle + Copy> {
    device: Arc<Device>,
    raw: H,
    destroy: Destroy<H>,
}

impl<H: vk::Handle + Copy> Owned<H> {
    /// Takes ownership of `raw`, created from `device`, and names it.
    pub(crate) fn new(device: &Arc<Device>, raw: H, name: &str, destroy: Destroy<H>) -> Owned<H> {
        device.set_name(raw, name);
        Owned {
            device: Arc::clone(device),
            raw,
            destroy,
        }
    }

    pub(crate) fn raw(&self) -> H {
        self.raw
    }
}

impl<H: vk::Handle + Copy> Drop for Owned<H> {
    fn drop(&mut self) {
        // SAFETY: `raw` was created from this device and is owned only here; owners drop it after
        // the GPU work using it has completed (fence waited).
        unsafe { (self.destroy)(&self.device.raw, self.raw) };
    }
}

// The destroy functions, as plain `unsafe fn`s matching `Destroy<H>`.
macro_rules! destroyers {
    ($($(#[$attr:meta])* $name:ident: $handle:ty => $method:ident;)*) => {
        $(
            $(#[$attr])*
            /// # Safety
            /// `handle` must come from `device` and no longer be in use by the GPU.
            pub(crate) unsafe fn $name(device: &ash::Device, handle: $handle) {
                // SAFETY: forwarded from the caller's contract.
                unsafe { device.$method(handle, None) }
            }
        )*
    };
}

destroyers! {
    destroy_shader_module: vk::ShaderModule => destroy_shader_module;
    destroy_descriptor_set_layout: vk::DescriptorSetLayout => destroy_descriptor_set_layout;
    destroy_descriptor_pool: vk::DescriptorPool => destroy_descriptor_pool;
    destroy_pipeline_layout: vk::PipelineLayout => destroy_pipeline_layout;
    destroy_pipeline: vk::Pipeline => destroy_pipeline;
    destroy_render_pass: vk::RenderPass => destroy_render_pass;
    destroy_framebuffer: vk::Framebuffer => destroy_framebuffer;
    destroy_command_pool: vk::CommandPool => destroy_command_pool;
    destroy_fence: vk::Fence => destroy_fence;
    destroy_sampler: vk::Sampler => destroy_sampler;
    destroy_buffer_view: vk::BufferView => destroy_buffer_view;
    destroy_image_view: vk::ImageView => destroy_image_view;
    #[cfg(feature = "viewer")]
    destroy_semaphore: vk::Semaphore => destroy_semaphore;
}
