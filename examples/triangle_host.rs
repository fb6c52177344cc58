//! A host written the way ash's own examples are (`ash-examples`: an `ExampleBase` with a window,
//! a swapchain, a depth image and a setup and a draw command buffer, memory found by hand with
//! `find_memorytype_index`, and a coloured triangle), extended to draw illum's scene in the same
//! frame, inside the same dynamic-rendering scope as its triangle.
//!
//! Unlike `examples/embed.rs` it lends illum no allocator (illum makes its own), no queue (illum
//! never submits), no pipeline cache; its depth buffer is `D16_UNORM` with standard Z
//! (cleared to 1, `LESS_OR_EQUAL`), as ash's example has it; and it renders into its swapchain
//! images. The lines that integrate illum sit between `// <illum>` and `// </illum>` markers:
//! `tests/triangle_host.rs` counts them and the README quotes them.
//!
//! ```text
//! cargo run --example triangle_host --features viewer -- [SCENE] [FRAMES] [SCREENSHOT.png]
//! ```
//! (defaults: `examples/showcase.toml`, 3 frames, no screenshot). Exits non-zero if the validation
//! layer said anything.

use std::ffi::{c_void, CStr};
use std::path::Path;
use std::sync::Mutex;

use anyhow::{anyhow, Context as _};
use illum::ash::{self, khr, vk};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::platform::x11::EventLoopBuilderExtX11;
use winit::raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use winit::window::{Window, WindowId};

/// The host's depth format and convention (ash's example: D16, standard Z).
pub const DEPTH_FORMAT: vk::Format = vk::Format::D16_UNORM;
/// The triangle, in clip space (x right, y down in Vulkan), at depth 0: in front of everything.
pub const TRIANGLE: [[f32; 2]; 3] = [[-0.95, -0.95], [-0.35, -0.95], [-0.65, -0.35]];
/// Its colour, linear RGB (stored unchanged in the UNORM swapchain).
pub const TRIANGLE_COLOR: [f32; 3] = [1.0, 0.5, 0.0];

const TRIANGLE_VERT: &str = "#version 450
layout(location = 0) in vec2 position;
void main() { gl_Position = vec4(position, 0.0, 1.0); }";
const TRIANGLE_FRAG: &str = "#version 450
layout(push_constant) uniform Color { vec4 color; } c;
layout(location = 0) out vec4 out_color;
void main() { out_color = c.color; }";

/// What a run produced.
pub struct Run {
    /// The swapchain's size.
    pub extent: vk::Extent2D,
    /// The last presented frame, RGBA8, rows top to bottom.
    pub screenshot: Vec<u8>,
    /// Everything the host's messenger received, device and instance destruction included.
    pub validation_messages: Vec<String>,
}

/// The host's debug callback: collects every message into the `Mutex<Vec<String>>` at
/// `user_data`.
unsafe extern "system" fn vulkan_debug_callback(
    _severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user_data: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the layer passes valid data; user_data is the host's list, alive until after the
    // messenger is destroyed.
    unsafe {
        let text = match data.as_ref() {
            Some(d) if !d.p_message.is_null() => CStr::from_ptr(d.p_message).to_string_lossy(),
            _ => "(no text)".into(),
        };
        eprintln!("[host validation] {text}");
        if let Some(list) = (user_data as *const Mutex<Vec<String>>).as_ref() {
            if let Ok(mut list) = list.lock() {
                list.push(text.into_owned());
            }
        }
    }
    vk::FALSE
}

/// Finds a memory type of `memory_req` with `flags` (ash's `find_memorytype_index`).
pub fn find_memorytype_index(
    memory_req: &vk::MemoryRequirements,
    memory_prop: &vk::PhysicalDeviceMemoryProperties,
    flags: vk::MemoryPropertyFlags,
) -> Option<u32> {
    memory_prop.memory_types[..memory_prop.memory_type_count as _]
        .iter()
        .enumerate()
        .find(|(index, memory_type)| {
            (1 << index) & memory_req.memory_type_bits != 0
                && memory_type.property_flags & flags == flags
        })
        .map(|(index, _)| index as _)
}

/// An image or buffer with its own memory.
pub struct Allocated<T> {
    pub handle: T,
    pub memory: vk::DeviceMemory,
}

/// ash's `ExampleBase`, for dynamic rendering: everything the frame loop needs.
pub struct ExampleBase {
    pub entry: ash::Entry,
    pub instance: ash::Instance,
    pub device: ash::Device,
    pub surface_loader: khr::surface::Instance,
    pub swapchain_loader: khr::swapchain::Device,
    pub debug_utils_loader: ash::ext::debug_utils::Instance,
    pub debug_call_back: vk::DebugUtilsMessengerEXT,
    pub pdevice: vk::PhysicalDevice,
    pub device_memory_properties: vk::PhysicalDeviceMemoryProperties,
    pub queue_family_index: u32,
    pub present_queue: vk::Queue,
    pub surface: vk::SurfaceKHR,
    pub surface_format: vk::SurfaceFormatKHR,
    pub surface_resolution: vk::Extent2D,
    pub swapchain: vk::SwapchainKHR,
    pub present_images: Vec<vk::Image>,
    pub pool: vk::CommandPool,
    pub draw_command_buffer: vk::CommandBuffer,
    pub depth_image: Allocated<vk::Image>,
    pub depth_image_view: vk::ImageView,
    pub present_image_views: Vec<vk::ImageView>,
    pub readback: Allocated<vk::Buffer>,
    pub present_complete_semaphore: vk::Semaphore,
    pub rendering_complete_semaphore: vk::Semaphore,
    pub draw_commands_reuse_fence: vk::Fence,
}

impl ExampleBase {
    pub fn new(window: &Window, messages: &Mutex<Vec<String>>) -> anyhow::Result<ExampleBase> {
        // SAFETY: loading the Vulkan library.
        let entry = unsafe { ash::Entry::load() }?;
        let display = window.display_handle()?.as_raw();
        let mut extension_names = ash_window::enumerate_required_extensions(display)?.to_vec();
        extension_names.push(ash::ext::debug_utils::NAME.as_ptr());
        let layer_names = [c"VK_LAYER_KHRONOS_validation".as_ptr()];
        let appinfo = vk::ApplicationInfo::default()
            .application_name(c"triangle host")
            .api_version(vk::API_VERSION_1_3);
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut validation =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        let create_info = vk::InstanceCreateInfo::default()
            .application_info(&appinfo)
            .enabled_layer_names(&layer_names)
            .enabled_extension_names(&extension_names)
            .push_next(&mut validation);
        // SAFETY: the create info points at locals.
        let instance = unsafe { entry.create_instance(&create_info, None) }?;
        let debug_info = vk::DebugUtilsMessengerCreateInfoEXT::default()
            .message_severity(
                vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
                    | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING,
            )
            .message_type(
                vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                    | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                    | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
            )
            .pfn_user_callback(Some(vulkan_debug_callback))
            .user_data(messages as *const Mutex<Vec<String>> as *mut c_void);
        let debug_utils_loader = ash::ext::debug_utils::Instance::new(&entry, &instance);
        // SAFETY: `messages` outlives the messenger (the caller drops it after the base).
        let debug_call_back =
            unsafe { debug_utils_loader.create_debug_utils_messenger(&debug_info, None) }?;
        // SAFETY: the window outlives the surface (destroyed in Drop before the window goes).
        let surface = unsafe {
            ash_window::create_surface(
                &entry,
                &instance,
                display,
                window.window_handle()?.as_raw(),
                None,
            )
        }?;
        let surface_loader = khr::surface::Instance::new(&entry, &instance);
        // SAFETY: plain queries on the live instance and surface.
        let pdevices = unsafe { instance.enumerate_physical_devices() }?;
        let (pdevice, queue_family_index) = pdevices
            .iter()
            .find_map(|&pdevice| {
                // SAFETY: as above.
                let families =
                    unsafe { instance.get_physical_device_queue_family_properties(pdevice) };
                families.iter().enumerate().find_map(|(index, info)| {
                    // SAFETY: as above.
                    let presents = unsafe {
                        surface_loader.get_physical_device_surface_support(
                            pdevice,
                            index as u32,
                            surface,
                        )
                    }
                    .unwrap_or(false);
                    (info.queue_flags.contains(vk::QueueFlags::GRAPHICS) && presents)
                        .then_some((pdevice, index as u32))
                })
            })
            .ok_or_else(|| anyhow!("no device presents to the window"))?;
        let device_extension_names = [khr::swapchain::NAME.as_ptr()];
        let priorities = [1.0];
        let queue_info = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(queue_family_index)
            .queue_priorities(&priorities)];
        let mut features13 = vk::PhysicalDeviceVulkan13Features::default().dynamic_rendering(true);
        let device_create_info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_info)
            .enabled_extension_names(&device_extension_names)
            .push_next(&mut features13);
        // SAFETY: the physical device is the instance's.
        let device = unsafe { instance.create_device(pdevice, &device_create_info, None) }?;
        // SAFETY: one queue was created in the family.
        let present_queue = unsafe { device.get_device_queue(queue_family_index, 0) };

        // SAFETY: plain queries.
        let surface_formats =
            unsafe { surface_loader.get_physical_device_surface_formats(pdevice, surface) }?;
        // UNORM: the values illum computes are stored as they are, as in its rgba8 PNGs.
        let surface_format = surface_formats
            .iter()
            .copied()
            .find(|f| f.format == vk::Format::B8G8R8A8_UNORM)
            .ok_or_else(|| anyhow!("the surface offers no B8G8R8A8_UNORM"))?;
        // SAFETY: as above.
        let capabilities =
            unsafe { surface_loader.get_physical_device_surface_capabilities(pdevice, surface) }?;
        let surface_resolution = match capabilities.current_extent.width {
            u32::MAX => {
                let size = window.inner_size();
                vk::Extent2D {
                    width: size.width,
                    height: size.height,
                }
            }
            _ => capabilities.current_extent,
        };
        let mut desired_image_count = capabilities.min_image_count + 1;
        if capabilities.max_image_count > 0 {
            desired_image_count = desired_image_count.min(capabilities.max_image_count);
        }
        let swapchain_loader = khr::swapchain::Device::new(&instance, &device);
        let swapchain_create_info = vk::SwapchainCreateInfoKHR::default()
            .surface(surface)
            .min_image_count(desired_image_count)
            .image_color_space(surface_format.color_space)
            .image_format(surface_format.format)
            .image_extent(surface_resolution)
            .image_usage(vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(vk::SurfaceTransformFlagsKHR::IDENTITY)
            .composite_alpha(vk::CompositeAlphaFlagsKHR::OPAQUE)
            .present_mode(vk::PresentModeKHR::FIFO)
            .clipped(true)
            .image_array_layers(1);
        // SAFETY: the create info points at locals.
        let swapchain = unsafe { swapchain_loader.create_swapchain(&swapchain_create_info, None) }?;

        let pool_create_info = vk::CommandPoolCreateInfo::default()
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER)
            .queue_family_index(queue_family_index);
        // SAFETY: valid create info.
        let pool = unsafe { device.create_command_pool(&pool_create_info, None) }?;
        let command_buffer_allocate_info = vk::CommandBufferAllocateInfo::default()
            .command_buffer_count(1)
            .command_pool(pool)
            .level(vk::CommandBufferLevel::PRIMARY);
        // SAFETY: the pool is live.
        let draw_command_buffer =
            unsafe { device.allocate_command_buffers(&command_buffer_allocate_info) }?[0];

        // SAFETY: the swapchain is live.
        let present_images = unsafe { swapchain_loader.get_swapchain_images(swapchain) }?;
        let present_image_views = present_images
            .iter()
            .map(|&image| {
                let create_view_info = vk::ImageViewCreateInfo::default()
                    .view_type(vk::ImageViewType::TYPE_2D)
                    .format(surface_format.format)
                    .subresource_range(subresource(vk::ImageAspectFlags::COLOR))
                    .image(image);
                // SAFETY: a swapchain image of this device.
                unsafe { device.create_image_view(&create_view_info, None) }
            })
            .collect::<Result<Vec<_>, _>>()?;
        // SAFETY: plain query.
        let device_memory_properties =
            unsafe { instance.get_physical_device_memory_properties(pdevice) };
        let depth_image_create_info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(DEPTH_FORMAT)
            .extent(surface_resolution.into())
            .mip_levels(1)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid create info.
        let depth_image = unsafe { device.create_image(&depth_image_create_info, None) }?;
        // SAFETY: a live image.
        let requirements = unsafe { device.get_image_memory_requirements(depth_image) };
        let depth_memory = allocate(
            &device,
            &requirements,
            &device_memory_properties,
            vk::MemoryPropertyFlags::DEVICE_LOCAL,
        )?;
        // SAFETY: fresh memory of a fitting type.
        unsafe { device.bind_image_memory(depth_image, depth_memory, 0) }?;
        let depth_image_view_info = vk::ImageViewCreateInfo::default()
            .subresource_range(subresource(vk::ImageAspectFlags::DEPTH))
            .image(depth_image)
            .format(DEPTH_FORMAT)
            .view_type(vk::ImageViewType::TYPE_2D);
        // SAFETY: the image is bound.
        let depth_image_view = unsafe { device.create_image_view(&depth_image_view_info, None) }?;

        let bytes = u64::from(surface_resolution.width) * u64::from(surface_resolution.height) * 4;
        let readback_info = vk::BufferCreateInfo::default()
            .size(bytes)
            .usage(vk::BufferUsageFlags::TRANSFER_DST);
        // SAFETY: valid create info.
        let readback_buffer = unsafe { device.create_buffer(&readback_info, None) }?;
        // SAFETY: a live buffer.
        let requirements = unsafe { device.get_buffer_memory_requirements(readback_buffer) };
        let readback_memory = allocate(
            &device,
            &requirements,
            &device_memory_properties,
            vk::MemoryPropertyFlags::HOST_VISIBLE | vk::MemoryPropertyFlags::HOST_COHERENT,
        )?;
        // SAFETY: as above.
        unsafe { device.bind_buffer_memory(readback_buffer, readback_memory, 0) }?;

        let semaphore_create_info = vk::SemaphoreCreateInfo::default();
        let fence_create_info =
            vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED);
        // SAFETY: valid create infos.
        let (present_complete_semaphore, rendering_complete_semaphore, draw_commands_reuse_fence) = unsafe {
            (
                device.create_semaphore(&semaphore_create_info, None)?,
                device.create_semaphore(&semaphore_create_info, None)?,
                device.create_fence(&fence_create_info, None)?,
            )
        };
        Ok(ExampleBase {
            entry,
            instance,
            device,
            surface_loader,
            swapchain_loader,
            debug_utils_loader,
            debug_call_back,
            pdevice,
            device_memory_properties,
            queue_family_index,
            present_queue,
            surface,
            surface_format,
            surface_resolution,
            swapchain,
            present_images,
            pool,
            draw_command_buffer,
            depth_image: Allocated {
                handle: depth_image,
                memory: depth_memory,
            },
            depth_image_view,
            present_image_views,
            readback: Allocated {
                handle: readback_buffer,
                memory: readback_memory,
            },
            present_complete_semaphore,
            rendering_complete_semaphore,
            draw_commands_reuse_fence,
        })
    }
}

fn allocate(
    device: &ash::Device,
    requirements: &vk::MemoryRequirements,
    properties: &vk::PhysicalDeviceMemoryProperties,
    flags: vk::MemoryPropertyFlags,
) -> anyhow::Result<vk::DeviceMemory> {
    let memory_type_index = find_memorytype_index(requirements, properties, flags)
        .ok_or_else(|| anyhow!("no memory type with {flags:?}"))?;
    let info = vk::MemoryAllocateInfo::default()
        .allocation_size(requirements.size)
        .memory_type_index(memory_type_index);
    // SAFETY: valid allocate info.
    Ok(unsafe { device.allocate_memory(&info, None) }?)
}

fn subresource(aspect_mask: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    }
}

impl Drop for ExampleBase {
    fn drop(&mut self) {
        // SAFETY: the host's teardown in reverse order of creation, with the GPU idle.
        unsafe {
            let _ = self.device.device_wait_idle();
            self.device
                .destroy_semaphore(self.present_complete_semaphore, None);
            self.device
                .destroy_semaphore(self.rendering_complete_semaphore, None);
            self.device
                .destroy_fence(self.draw_commands_reuse_fence, None);
            self.device.destroy_buffer(self.readback.handle, None);
            self.device.free_memory(self.readback.memory, None);
            self.device.destroy_image_view(self.depth_image_view, None);
            self.device.destroy_image(self.depth_image.handle, None);
            self.device.free_memory(self.depth_image.memory, None);
            for &view in &self.present_image_views {
                self.device.destroy_image_view(view, None);
            }
            self.device.destroy_command_pool(self.pool, None);
            self.swapchain_loader
                .destroy_swapchain(self.swapchain, None);
            self.device.destroy_device(None);
            self.surface_loader.destroy_surface(self.surface, None);
            self.debug_utils_loader
                .destroy_debug_utils_messenger(self.debug_call_back, None);
            self.instance.destroy_instance(None);
        }
    }
}

/// The triangle: its pipeline (for the swapchain's format and the D16 depth, dynamic rendering)
/// and vertex buffer.
struct Triangle {
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    vertices: Allocated<vk::Buffer>,
}

impl Triangle {
    fn new(base: &ExampleBase) -> anyhow::Result<Triangle> {
        let device = &base.device;
        let compiler = shaderc::Compiler::new().ok_or_else(|| anyhow!("shaderc"))?;
        let module = |source: &str, kind, name: &str| -> anyhow::Result<vk::ShaderModule> {
            let spirv = compiler.compile_into_spirv(source, kind, name, "main", None)?;
            let info = vk::ShaderModuleCreateInfo::default().code(spirv.as_binary());
            // SAFETY: glslang's SPIR-V.
            Ok(unsafe { device.create_shader_module(&info, None) }?)
        };
        let vert = module(TRIANGLE_VERT, shaderc::ShaderKind::Vertex, "triangle.vert")?;
        let frag = module(
            TRIANGLE_FRAG,
            shaderc::ShaderKind::Fragment,
            "triangle.frag",
        )?;
        let push = [vk::PushConstantRange {
            stage_flags: vk::ShaderStageFlags::FRAGMENT,
            offset: 0,
            size: 16,
        }];
        let layout_info = vk::PipelineLayoutCreateInfo::default().push_constant_ranges(&push);
        // SAFETY: valid create info.
        let layout = unsafe { device.create_pipeline_layout(&layout_info, None) }?;
        let stages = [
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::VERTEX)
                .module(vert)
                .name(c"main"),
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::FRAGMENT)
                .module(frag)
                .name(c"main"),
        ];
        let bindings = [vk::VertexInputBindingDescription {
            binding: 0,
            stride: 8,
            input_rate: vk::VertexInputRate::VERTEX,
        }];
        let attributes = [vk::VertexInputAttributeDescription {
            location: 0,
            binding: 0,
            format: vk::Format::R32G32_SFLOAT,
            offset: 0,
        }];
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&bindings)
            .vertex_attribute_descriptions(&attributes);
        let input_assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
            .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let viewports = [vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: base.surface_resolution.width as f32,
            height: base.surface_resolution.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        }];
        let scissors = [base.surface_resolution.into()];
        let viewport = vk::PipelineViewportStateCreateInfo::default()
            .viewports(&viewports)
            .scissors(&scissors);
        let raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .line_width(1.0);
        let multisample = vk::PipelineMultisampleStateCreateInfo::default()
            .rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let depth = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(true)
            .depth_write_enable(true)
            .depth_compare_op(vk::CompareOp::LESS_OR_EQUAL);
        let blend_attachments = [vk::PipelineColorBlendAttachmentState::default()
            .color_write_mask(vk::ColorComponentFlags::RGBA)];
        let blend =
            vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachments);
        let color_formats = [base.surface_format.format];
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(&color_formats)
            .depth_attachment_format(DEPTH_FORMAT);
        let info = vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&input_assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .depth_stencil_state(&depth)
            .color_blend_state(&blend)
            .layout(layout)
            .push_next(&mut rendering);
        // SAFETY: every referenced object is live.
        let pipeline =
            unsafe { device.create_graphics_pipelines(vk::PipelineCache::null(), &[info], None) }
                .map_err(|(_, e)| e)?[0];
        // SAFETY: the pipeline holds what it needs of the modules.
        unsafe {
            device.destroy_shader_module(vert, None);
            device.destroy_shader_module(frag, None);
        }
        let buffer_info = vk::BufferCreateInfo::default()
            .size(size_of_val(&TRIANGLE) as u64)
            .usage(vk::BufferUsageFlags::VERTEX_BUFFER);
        // SAFETY: valid create info.
        let buffer = unsafe { device.create_buffer(&buffer_info, None) }?;
        // SAFETY: a live buffer.
        let requirements = unsafe { device.get_buffer_memory_requirements(buffer) };
        let memory = allocate(
            device,
            &requirements,
            &base.device_memory_properties,
            vk::MemoryPropertyFlags::HOST_VISIBLE | vk::MemoryPropertyFlags::HOST_COHERENT,
        )?;
        // SAFETY: fresh host-visible memory of the buffer's size, written before any use.
        unsafe {
            device.bind_buffer_memory(buffer, memory, 0)?;
            let ptr =
                device.map_memory(memory, 0, requirements.size, vk::MemoryMapFlags::empty())?;
            std::ptr::copy_nonoverlapping(
                TRIANGLE.as_ptr().cast::<u8>(),
                ptr.cast::<u8>(),
                size_of_val(&TRIANGLE),
            );
            device.unmap_memory(memory);
        }
        Ok(Triangle {
            layout,
            pipeline,
            vertices: Allocated {
                handle: buffer,
                memory,
            },
        })
    }

    fn draw(&self, device: &ash::Device, cmd: vk::CommandBuffer) {
        let color = [
            TRIANGLE_COLOR[0],
            TRIANGLE_COLOR[1],
            TRIANGLE_COLOR[2],
            1.0f32,
        ];
        // SAFETY: inside the rendering scope the pipeline was made for.
        unsafe {
            device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipeline);
            device.cmd_bind_vertex_buffers(cmd, 0, &[self.vertices.handle], &[0]);
            device.cmd_push_constants(
                cmd,
                self.layout,
                vk::ShaderStageFlags::FRAGMENT,
                0,
                bytemuck_bytes(&color),
            );
            device.cmd_draw(cmd, 3, 1, 0, 0);
        }
    }

    fn destroy(&self, device: &ash::Device) {
        // SAFETY: the GPU is idle.
        unsafe {
            device.destroy_pipeline(self.pipeline, None);
            device.destroy_pipeline_layout(self.layout, None);
            device.destroy_buffer(self.vertices.handle, None);
            device.free_memory(self.vertices.memory, None);
        }
    }
}

fn bytemuck_bytes(values: &[f32; 4]) -> &[u8] {
    // SAFETY: four f32s are 16 plain bytes.
    unsafe { std::slice::from_raw_parts(values.as_ptr().cast::<u8>(), 16) }
}

fn image_barrier(
    image: vk::Image,
    aspect: vk::ImageAspectFlags,
    (old_layout, src_access): (vk::ImageLayout, vk::AccessFlags),
    (new_layout, dst_access): (vk::ImageLayout, vk::AccessFlags),
) -> vk::ImageMemoryBarrier<'static> {
    vk::ImageMemoryBarrier::default()
        .src_access_mask(src_access)
        .dst_access_mask(dst_access)
        .old_layout(old_layout)
        .new_layout(new_layout)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image)
        .subresource_range(subresource(aspect))
}

/// The window, the base, the triangle and illum, and the frames drawn so far.
struct App {
    scene: illum::scene::Scene,
    frames: u64,
    messages: &'static Mutex<Vec<String>>,
    state: Option<State>,
    drawn: u64,
    result: anyhow::Result<Option<Run>>,
}

struct State {
    // Field order is drop order: illum's objects, then the triangle (destroyed by hand), the base,
    // the window.
    illum: Illum,
    triangle: Triangle,
    base: ExampleBase,
    window: Window,
}

// <illum>
/// What the host keeps of illum.
struct Illum {
    renderer: illum::render::Renderer,
    scene: illum::render::LiveScene,
    desc: illum::render::RenderingDesc,
}
// </illum>

impl App {
    fn start(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<()> {
        let size = PhysicalSize::new(self.scene.image.width, self.scene.image.height);
        let window = event_loop.create_window(
            Window::default_attributes()
                .with_title("illum triangle host")
                .with_inner_size(size)
                .with_resizable(false),
        )?;
        let base = ExampleBase::new(&window, self.messages)?;
        let triangle = Triangle::new(&base)?;
        // <illum>
        use illum::gpu::{Context, EnabledFeatures, ExternalContext};
        use illum::render::{DepthTest, Renderer, RenderingDesc};
        let external = ExternalContext {
            debug_utils: true,
            features: EnabledFeatures {
                dynamic_rendering: true,
                ..EnabledFeatures::default()
            },
            ..ExternalContext::new(
                base.entry.clone(),
                base.instance.clone(),
                base.pdevice,
                base.device.clone(),
                base.queue_family_index,
            )
        };
        // SAFETY: the base's live handles, kept until illum's objects are dropped (State's order).
        let context = unsafe { Context::from_external(external) }?;
        let mut renderer = Renderer::with_frames_in_flight(&context, 1)?;
        let scene = renderer.prepare_live(&self.scene)?;
        let desc = RenderingDesc::new(
            base.surface_format.format,
            DEPTH_FORMAT,
            DepthTest {
                compare_op: vk::CompareOp::LESS_OR_EQUAL,
                ..DepthTest::standard()
            },
        );
        let illum = Illum {
            renderer,
            scene,
            desc,
        };
        // </illum>
        self.state = Some(State {
            illum,
            triangle,
            base,
            window,
        });
        Ok(())
    }

    /// One frame: wait for the previous one, acquire, draw the triangle and the scene in one
    /// rendering scope, copy the image out on the last frame, present.
    fn frame(&mut self) -> anyhow::Result<()> {
        let last = self.drawn + 1 == self.frames;
        let Some(state) = &mut self.state else {
            return Ok(());
        };
        let base = &state.base;
        let device = &base.device;
        let cmd = base.draw_command_buffer;
        // SAFETY: the fence guards the one draw command buffer (ash's record_submit_commandbuffer).
        unsafe {
            device.wait_for_fences(&[base.draw_commands_reuse_fence], true, u64::MAX)?;
            device.reset_fences(&[base.draw_commands_reuse_fence])?;
        }
        // SAFETY: the swapchain and semaphore are live.
        let (present_index, _) = unsafe {
            base.swapchain_loader.acquire_next_image(
                base.swapchain,
                u64::MAX,
                base.present_complete_semaphore,
                vk::Fence::null(),
            )
        }?;
        let image = base.present_images[present_index as usize];
        let view = base.present_image_views[present_index as usize];
        // SAFETY: the previous submission of cmd is complete (fence).
        unsafe {
            device.reset_command_buffer(cmd, vk::CommandBufferResetFlags::RELEASE_RESOURCES)?;
            device.begin_command_buffer(
                cmd,
                &vk::CommandBufferBeginInfo::default()
                    .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
            )?;
        }
        let color_write = vk::AccessFlags::COLOR_ATTACHMENT_WRITE;
        let depth_access = vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE
            | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ;
        let to_attachments = [
            image_barrier(
                image,
                vk::ImageAspectFlags::COLOR,
                (vk::ImageLayout::UNDEFINED, vk::AccessFlags::empty()),
                (vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL, color_write),
            ),
            image_barrier(
                base.depth_image.handle,
                vk::ImageAspectFlags::DEPTH,
                (
                    vk::ImageLayout::UNDEFINED,
                    vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
                ),
                (
                    vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
                    depth_access,
                ),
            ),
        ];
        let fragment_tests = vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS
            | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS;
        // <illum>
        let frame = self.drawn;
        let illum = &mut state.illum;
        // SAFETY: cmd is recording outside a rendering scope; one frame in flight, waited above.
        let pending = unsafe {
            illum.renderer.prepare_frame(
                cmd,
                &mut illum.scene,
                &illum.desc,
                base.surface_resolution,
                frame,
            )
        }?;
        // </illum>
        let background = self.scene.image.background.as_vec3();
        let color_attachments = [vk::RenderingAttachmentInfo::default()
            .image_view(view)
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(vk::ClearValue {
                color: vk::ClearColorValue {
                    float32: [background.x, background.y, background.z, 1.0],
                },
            })];
        let depth_attachment = vk::RenderingAttachmentInfo::default()
            .image_view(base.depth_image_view)
            .image_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::DONT_CARE)
            .clear_value(vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue {
                    depth: 1.0,
                    stencil: 0,
                },
            });
        let rendering_info = vk::RenderingInfo::default()
            .render_area(base.surface_resolution.into())
            .layer_count(1)
            .color_attachments(&color_attachments)
            .depth_attachment(&depth_attachment);
        // SAFETY: cmd is recording; the previous frame (fence) and the acquire (semaphore wait at
        // COLOR_ATTACHMENT_OUTPUT) are ordered before the transitions.
        unsafe {
            device.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT | fragment_tests,
                vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT | fragment_tests,
                vk::DependencyFlags::empty(),
                &[],
                &[],
                &to_attachments,
            );
            device.cmd_begin_rendering(cmd, &rendering_info);
        }
        state.triangle.draw(device, cmd);
        // <illum>
        // SAFETY: inside the scope, whose attachments are the ones `desc` describes.
        unsafe { pending.draw(cmd) };
        // </illum>
        // SAFETY: the scope was begun above.
        unsafe { device.cmd_end_rendering(cmd) };
        let color_stage = vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT;
        if last {
            copy_out(base, cmd, image);
        }
        let (old, src) = if last {
            (
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                vk::AccessFlags::empty(),
            )
        } else {
            (vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL, color_write)
        };
        let to_present = image_barrier(
            image,
            vk::ImageAspectFlags::COLOR,
            (old, src),
            (vk::ImageLayout::PRESENT_SRC_KHR, vk::AccessFlags::empty()),
        );
        let wait_semaphores = [base.present_complete_semaphore];
        let wait_stages = [color_stage];
        let signal_semaphores = [base.rendering_complete_semaphore];
        let cmds = [cmd];
        let submit = vk::SubmitInfo::default()
            .wait_semaphores(&wait_semaphores)
            .wait_dst_stage_mask(&wait_stages)
            .command_buffers(&cmds)
            .signal_semaphores(&signal_semaphores);
        let swapchains = [base.swapchain];
        let indices = [present_index];
        let present = vk::PresentInfoKHR::default()
            .wait_semaphores(&signal_semaphores)
            .swapchains(&swapchains)
            .image_indices(&indices);
        // SAFETY: cmd is recording; the queue is the host's alone (illum was lent none).
        unsafe {
            device.cmd_pipeline_barrier(
                cmd,
                if last {
                    vk::PipelineStageFlags::TRANSFER
                } else {
                    color_stage
                },
                vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                vk::DependencyFlags::empty(),
                &[],
                &[],
                &[to_present],
            );
            device.end_command_buffer(cmd)?;
            device.queue_submit(
                base.present_queue,
                &[submit],
                base.draw_commands_reuse_fence,
            )?;
            base.swapchain_loader
                .queue_present(base.present_queue, &present)?;
        }
        self.drawn += 1;
        if last {
            let screenshot = self.read_screenshot()?;
            let extent = self
                .state
                .as_ref()
                .map(|s| s.base.surface_resolution)
                .unwrap_or_default();
            self.result = Ok(Some(Run {
                extent,
                screenshot,
                validation_messages: Vec::new(),
            }));
        }
        Ok(())
    }
}

/// Copies the presented image into the readback buffer (left in TRANSFER_SRC_OPTIMAL).
fn copy_out(base: &ExampleBase, cmd: vk::CommandBuffer, image: vk::Image) {
    let to_transfer = image_barrier(
        image,
        vk::ImageAspectFlags::COLOR,
        (
            vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
        ),
        (
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            vk::AccessFlags::TRANSFER_READ,
        ),
    );
    let region = vk::BufferImageCopy::default()
        .image_subresource(vk::ImageSubresourceLayers {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        })
        .image_extent(base.surface_resolution.into());
    let to_host = vk::MemoryBarrier::default()
        .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
        .dst_access_mask(vk::AccessFlags::HOST_READ);
    // SAFETY: cmd is recording outside the scope.
    unsafe {
        base.device.cmd_pipeline_barrier(
            cmd,
            vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
            vk::PipelineStageFlags::TRANSFER,
            vk::DependencyFlags::empty(),
            &[],
            &[],
            &[to_transfer],
        );
        base.device.cmd_copy_image_to_buffer(
            cmd,
            image,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            base.readback.handle,
            &[region],
        );
        base.device.cmd_pipeline_barrier(
            cmd,
            vk::PipelineStageFlags::TRANSFER,
            vk::PipelineStageFlags::HOST,
            vk::DependencyFlags::empty(),
            &[to_host],
            &[],
            &[],
        );
    }
}

impl App {
    /// Waits for the last frame and reads the readback buffer as RGBA8 (the swapchain is BGRA).
    fn read_screenshot(&self) -> anyhow::Result<Vec<u8>> {
        let state = self.state.as_ref().ok_or_else(|| anyhow!("not started"))?;
        let base = &state.base;
        let extent = base.surface_resolution;
        let bytes = (extent.width * extent.height * 4) as usize;
        // SAFETY: the fence covers the copy; the memory is host-visible and coherent.
        unsafe {
            base.device
                .wait_for_fences(&[base.draw_commands_reuse_fence], true, u64::MAX)?;
            let ptr = base.device.map_memory(
                base.readback.memory,
                0,
                bytes as u64,
                vk::MemoryMapFlags::empty(),
            )?;
            let bgra = std::slice::from_raw_parts(ptr.cast::<u8>(), bytes);
            let rgba = bgra
                .chunks_exact(4)
                .flat_map(|p| [p[2], p[1], p[0], p[3]])
                .collect();
            base.device.unmap_memory(base.readback.memory);
            Ok(rgba)
        }
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.state.is_none() {
            if let Err(error) = self.start(event_loop) {
                self.result = Err(error);
                event_loop.exit();
                return;
            }
            if let Some(state) = &self.state {
                state.window.request_redraw();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::RedrawRequested => {
                if let Err(error) = self.frame() {
                    self.result = Err(error);
                    event_loop.exit();
                } else if self.drawn >= self.frames {
                    event_loop.exit();
                } else if let Some(state) = &self.state {
                    state.window.request_redraw();
                }
            }
            _ => {}
        }
    }
}

/// Opens a window on `$DISPLAY`, draws `frames` frames of the triangle and `scene`, and returns
/// the last one. The event loop may run on any thread, once per process (winit's rule).
pub fn run(scene: &illum::scene::Scene, frames: u64) -> anyhow::Result<Run> {
    // Leaked: the messenger may report until the instance is destroyed, after `App` is gone.
    let messages: &'static Mutex<Vec<String>> = Box::leak(Box::new(Mutex::new(Vec::new())));
    let event_loop = EventLoop::builder().with_any_thread(true).build()?;
    let mut app = App {
        scene: scene.clone(),
        frames: frames.max(1),
        messages,
        state: None,
        drawn: 0,
        result: Ok(None),
    };
    event_loop.run_app(&mut app)?;
    if let Some(state) = app.state.take() {
        // SAFETY: the host's teardown: the GPU is idle before anything is destroyed.
        unsafe { state.base.device.device_wait_idle() }?;
        state.triangle.destroy(&state.base.device);
        drop(state);
    }
    let mut run = app
        .result?
        .ok_or_else(|| anyhow!("the window closed before the last frame"))?;
    run.validation_messages = messages.lock().map(|m| m.clone()).unwrap_or_default();
    Ok(run)
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene_path = args
        .first()
        .map_or("examples/showcase.toml", String::as_str);
    let frames: u64 = match args.get(1) {
        Some(n) => n.parse().context("FRAMES must be a number")?,
        None => 3,
    };
    let mut scene = illum::scene::Scene::load(Path::new(scene_path))?;
    // The swapchain is single-sampled.
    scene.image.samples = 1;
    let run = run(&scene, frames)?;
    if let Some(out) = args.get(2) {
        illum::output::write_rgba8(
            Path::new(out),
            &run.screenshot,
            run.extent.width,
            run.extent.height,
        )?;
    }
    println!(
        "{frames} frames of {}x{} with the host's triangle and illum's scene",
        run.extent.width, run.extent.height
    );
    if !run.validation_messages.is_empty() {
        eprintln!("{} validation message(s)", run.validation_messages.len());
        std::process::exit(1);
    }
    Ok(())
}
