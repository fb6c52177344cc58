//! The engine's own Vulkan objects, none of them illum's: an instance with the validation layer,
//! synchronisation validation and its own messenger; a Vulkan 1.3 device with dynamic rendering
//! and its queue; a gpu-allocator `Allocator`, lent to illum through illum's `DeviceAllocator`
//! trait by the engine's own implementation ([`EngineMemory`]); a window's attachments (any colour formats, a depth
//! buffer) with their readbacks; command buffers and a fence per frame in flight.

use std::ffi::{c_void, CStr};
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex};

use anyhow::{anyhow, Context as _};
use illum::ash::vk;
use illum::gpu_allocator::vulkan::{
    Allocation, AllocationCreateDesc, AllocationScheme, Allocator, AllocatorCreateDesc,
};
use illum::gpu_allocator::MemoryLocation;

/// Frames the engine lets run ahead of the host.
pub const FRAMES_IN_FLIGHT: usize = 2;
/// The engine's depth format.
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

/// The engine's instance, device, queue and allocator.
pub struct Engine {
    pub entry: illum::ash::Entry,
    pub instance: illum::ash::Instance,
    debug_utils: illum::ash::ext::debug_utils::Instance,
    messenger: vk::DebugUtilsMessengerEXT,
    pub physical: vk::PhysicalDevice,
    pub device: illum::ash::Device,
    pub queue_family: u32,
    pub queue: Arc<Mutex<vk::Queue>>,
    pub allocator: ManuallyDrop<Arc<Mutex<Allocator>>>,
    pool: vk::CommandPool,
    // Boxed: the messenger holds its address.
    messages: Box<Mutex<Vec<String>>>,
}

/// The engine's debug-utils callback: keeps each message in the list `user_data` points at.
///
/// # Safety
/// Called by the validation layer only: `data` is valid for the call, and `user_data` points at
/// the engine's `Mutex<Vec<String>>`, which outlives the messenger.
unsafe extern "system" fn on_message(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user_data: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the layer's contract above.
    unsafe {
        let text = match data.as_ref() {
            Some(d) if !d.p_message.is_null() => {
                CStr::from_ptr(d.p_message).to_string_lossy().into_owned()
            }
            _ => "(no text)".to_string(),
        };
        eprintln!("[engine validation {severity:?}] {text}");
        if let Some(list) = (user_data as *const Mutex<Vec<String>>).as_ref() {
            if let Ok(mut list) = list.lock() {
                list.push(text);
            }
        }
    }
    vk::FALSE
}

impl Engine {
    pub fn new() -> anyhow::Result<Engine> {
        let messages = Box::new(Mutex::new(Vec::new()));
        // SAFETY: loading the Vulkan library.
        let entry = unsafe { illum::ash::Entry::load() }?;
        let app = vk::ApplicationInfo::default()
            .application_name(c"illum engine host")
            .api_version(vk::API_VERSION_1_3);
        let layers = [c"VK_LAYER_KHRONOS_validation".as_ptr()];
        let extensions = [illum::ash::ext::debug_utils::NAME.as_ptr()];
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        let user_data = &*messages as *const Mutex<Vec<String>> as *mut c_void;
        let messenger_info = || {
            vk::DebugUtilsMessengerCreateInfoEXT::default()
                .message_severity(
                    vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
                        | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING,
                )
                .message_type(
                    vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                        | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                        | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
                )
                .pfn_user_callback(Some(on_message))
                .user_data(user_data)
        };
        let mut instance_messenger = messenger_info();
        let info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layers)
            .enabled_extension_names(&extensions)
            .push_next(&mut features)
            .push_next(&mut instance_messenger);
        // SAFETY: the create info points at locals.
        let instance = unsafe { entry.create_instance(&info, None) }
            .context("vkCreateInstance with VK_LAYER_KHRONOS_validation")?;
        let debug_utils = illum::ash::ext::debug_utils::Instance::new(&entry, &instance);
        // SAFETY: as above; `messages` outlives the messenger (destroyed in Drop first).
        let messenger =
            unsafe { debug_utils.create_debug_utils_messenger(&messenger_info(), None) }?;
        // SAFETY: plain queries on the live instance.
        let (physical, queue_family) = unsafe { instance.enumerate_physical_devices() }?
            .into_iter()
            .find_map(|p| {
                // SAFETY: as above.
                let props = unsafe { instance.get_physical_device_properties(p) };
                let families = unsafe { instance.get_physical_device_queue_family_properties(p) };
                let family = families
                    .iter()
                    .position(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS))?;
                (props.api_version >= vk::API_VERSION_1_3).then_some((p, family as u32))
            })
            .ok_or_else(|| anyhow!("no Vulkan 1.3 device with a graphics queue"))?;
        let priorities = [1.0];
        let queues = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(queue_family)
            .queue_priorities(&priorities)];
        let mut features13 = vk::PhysicalDeviceVulkan13Features::default()
            .dynamic_rendering(true)
            .synchronization2(true);
        // independentBlend: illum writes one of several colour attachments.
        let features10 = vk::PhysicalDeviceFeatures::default().independent_blend(true);
        let info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queues)
            .enabled_features(&features10)
            .push_next(&mut features13);
        // The loader's device list is not locked against illum's lookups on other threads.
        let change = illum::gpu::loader_lock::exclusive();
        // SAFETY: the physical device is the instance's; the create info points at locals.
        let device = unsafe { instance.create_device(physical, &info, None) }?;
        drop(change);
        // SAFETY: one queue was created in the family.
        let queue = unsafe { device.get_device_queue(queue_family, 0) };
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device: physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        })?;
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid create info; destroyed in Drop.
        let pool = unsafe { device.create_command_pool(&pool_info, None) }?;
        Ok(Engine {
            entry,
            instance,
            debug_utils,
            messenger,
            physical,
            device,
            queue_family,
            queue: Arc::new(Mutex::new(queue)),
            allocator: ManuallyDrop::new(Arc::new(Mutex::new(allocator))),
            pool,
            messages,
        })
    }

    /// Every message the engine's messenger received so far.
    pub fn messages(&self) -> Vec<String> {
        self.messages.lock().map(|m| m.clone()).unwrap_or_default()
    }

    fn allocate(
        &self,
        name: &str,
        requirements: vk::MemoryRequirements,
        location: MemoryLocation,
        linear: bool,
    ) -> anyhow::Result<Allocation> {
        let mut allocator = self
            .allocator
            .lock()
            .map_err(|_| anyhow!("allocator lock"))?;
        Ok(allocator.allocate(&AllocationCreateDesc {
            name,
            requirements,
            location,
            linear,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        })?)
    }

    fn free(&self, allocation: Allocation) {
        if let Ok(mut allocator) = self.allocator.lock() {
            let _ = allocator.free(allocation);
        }
    }

    /// Command buffers of `level`, from the engine's pool.
    pub fn command_buffers(
        &self,
        level: vk::CommandBufferLevel,
        count: usize,
    ) -> anyhow::Result<Vec<vk::CommandBuffer>> {
        let info = vk::CommandBufferAllocateInfo::default()
            .command_pool(self.pool)
            .level(level)
            .command_buffer_count(count as u32);
        // SAFETY: the pool is live and used from this thread only.
        Ok(unsafe { self.device.allocate_command_buffers(&info) }?)
    }

    /// An unsignalled fence.
    pub fn fence(&self) -> anyhow::Result<vk::Fence> {
        // SAFETY: valid create info; destroyed by `destroy_fence`.
        Ok(unsafe {
            self.device
                .create_fence(&vk::FenceCreateInfo::default(), None)
        }?)
    }

    /// Ends `cmd` and submits it, signalling `fence`.
    pub fn submit(&self, cmd: vk::CommandBuffer, fence: vk::Fence) -> anyhow::Result<()> {
        // SAFETY: cmd is recording.
        unsafe { self.device.end_command_buffer(cmd) }?;
        let cmds = [cmd];
        let submit = [vk::SubmitInfo::default().command_buffers(&cmds)];
        let queue = self.queue.lock().map_err(|_| anyhow!("queue lock"))?;
        // SAFETY: the queue is locked (illum shares it); the fence is unsignalled.
        unsafe { self.device.queue_submit(*queue, &submit, fence) }?;
        Ok(())
    }

    /// Waits for `fence` and resets it.
    pub fn wait(&self, fence: vk::Fence) -> anyhow::Result<()> {
        // SAFETY: the fence was submitted.
        unsafe {
            self.device.wait_for_fences(&[fence], true, u64::MAX)?;
            self.device.reset_fences(&[fence])?;
        }
        Ok(())
    }
}

impl Drop for Engine {
    fn drop(&mut self) {
        // SAFETY: the engine's teardown with the GPU idle, after illum's objects are gone.
        unsafe {
            let _ = self.device.device_wait_idle();
            self.device.destroy_command_pool(self.pool, None);
            ManuallyDrop::drop(&mut self.allocator);
            let change = illum::gpu::loader_lock::exclusive();
            self.device.destroy_device(None);
            drop(change);
            self.debug_utils
                .destroy_debug_utils_messenger(self.messenger, None);
            self.instance.destroy_instance(None);
        }
    }
}

/// An attachment image with its memory, view and the value the scope clears it to.
pub struct Attachment {
    pub image: vk::Image,
    pub view: vk::ImageView,
    pub format: vk::Format,
    pub clear: vk::ClearValue,
    allocation: Allocation,
}

fn range(aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: aspect,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    }
}

fn aspect_of(format: vk::Format) -> vk::ImageAspectFlags {
    if format == DEPTH_FORMAT {
        vk::ImageAspectFlags::DEPTH
    } else {
        vk::ImageAspectFlags::COLOR
    }
}

/// Bytes per pixel of the formats the host uses.
pub fn pixel_bytes(format: vk::Format) -> usize {
    match format {
        vk::Format::R16G16B16A16_SFLOAT => 8,
        _ => 4,
    }
}

impl Attachment {
    fn new(
        engine: &Engine,
        extent: vk::Extent2D,
        format: vk::Format,
        clear: vk::ClearValue,
    ) -> anyhow::Result<Attachment> {
        let usage = if format == DEPTH_FORMAT {
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
        } else {
            vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC
        };
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D {
                width: extent.width,
                height: extent.height,
                depth: 1,
            })
            .mip_levels(1)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        let device = &engine.device;
        // SAFETY: valid create info; destroyed in `destroy`.
        let image = unsafe { device.create_image(&info, None) }?;
        // SAFETY: a live image of this device.
        let requirements = unsafe { device.get_image_memory_requirements(image) };
        let allocation = engine.allocate(
            "engine attachment",
            requirements,
            MemoryLocation::GpuOnly,
            false,
        )?;
        // SAFETY: fresh memory that satisfies the requirements.
        unsafe { device.bind_image_memory(image, allocation.memory(), allocation.offset()) }?;
        let view_info = vk::ImageViewCreateInfo::default()
            .image(image)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(format)
            .subresource_range(range(aspect_of(format)));
        // SAFETY: the image is bound to memory.
        let view = unsafe { device.create_image_view(&view_info, None) }?;
        Ok(Attachment {
            image,
            view,
            format,
            clear,
            allocation,
        })
    }

    fn destroy(self, engine: &Engine) {
        // SAFETY: every fence has been waited, so the GPU is done with the image.
        unsafe {
            engine.device.destroy_image_view(self.view, None);
            engine.device.destroy_image(self.image, None);
        }
        engine.free(self.allocation);
    }
}

/// A window's attachments (recreated on a resize) and, per frame in flight, a readback of every
/// colour attachment.
pub struct Window {
    pub extent: vk::Extent2D,
    pub colors: Vec<Attachment>,
    pub depth: Attachment,
    readbacks: Vec<Vec<(vk::Buffer, Allocation)>>,
}

impl Window {
    pub fn new(
        engine: &Engine,
        extent: vk::Extent2D,
        colors: &[(vk::Format, vk::ClearValue)],
        depth_clear: f32,
    ) -> anyhow::Result<Window> {
        let colors = colors
            .iter()
            .map(|&(format, clear)| Attachment::new(engine, extent, format, clear))
            .collect::<anyhow::Result<Vec<_>>>()?;
        let depth_clear = vk::ClearValue {
            depth_stencil: vk::ClearDepthStencilValue {
                depth: depth_clear,
                stencil: 0,
            },
        };
        let depth = Attachment::new(engine, extent, DEPTH_FORMAT, depth_clear)?;
        let mut readbacks = Vec::new();
        for _ in 0..FRAMES_IN_FLIGHT {
            let mut slot = Vec::new();
            for color in &colors {
                let bytes = u64::from(extent.width)
                    * u64::from(extent.height)
                    * pixel_bytes(color.format) as u64;
                let info = vk::BufferCreateInfo::default()
                    .size(bytes)
                    .usage(vk::BufferUsageFlags::TRANSFER_DST);
                // SAFETY: valid create info; destroyed in `destroy`.
                let buffer = unsafe { engine.device.create_buffer(&info, None) }?;
                // SAFETY: a live buffer.
                let requirements = unsafe { engine.device.get_buffer_memory_requirements(buffer) };
                let allocation = engine.allocate(
                    "engine readback",
                    requirements,
                    MemoryLocation::GpuToCpu,
                    true,
                )?;
                // SAFETY: fresh memory that satisfies the requirements.
                unsafe {
                    engine.device.bind_buffer_memory(
                        buffer,
                        allocation.memory(),
                        allocation.offset(),
                    )
                }?;
                slot.push((buffer, allocation));
            }
            readbacks.push(slot);
        }
        Ok(Window {
            extent,
            colors,
            depth,
            readbacks,
        })
    }

    /// Begins the engine's scope: every attachment cleared to its value (from whatever the
    /// previous frame left: its copies and depth writes are ordered before the transitions).
    pub fn begin_scope(&self, engine: &Engine, cmd: vk::CommandBuffer, flags: vk::RenderingFlags) {
        let transition = |a: &Attachment, layout, stage, access| {
            vk::ImageMemoryBarrier2::default()
                .src_stage_mask(
                    vk::PipelineStageFlags2::COPY
                        | vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT
                        | vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
                        | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
                )
                .src_access_mask(
                    vk::AccessFlags2::COLOR_ATTACHMENT_WRITE
                        | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
                )
                .dst_stage_mask(stage)
                .dst_access_mask(access)
                .old_layout(vk::ImageLayout::UNDEFINED)
                .new_layout(layout)
                .image(a.image)
                .subresource_range(range(aspect_of(a.format)))
        };
        let color_stage = vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT;
        let color_access =
            vk::AccessFlags2::COLOR_ATTACHMENT_WRITE | vk::AccessFlags2::COLOR_ATTACHMENT_READ;
        let mut barriers: Vec<_> = self
            .colors
            .iter()
            .map(|c| {
                transition(
                    c,
                    vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                    color_stage,
                    color_access,
                )
            })
            .collect();
        barriers.push(transition(
            &self.depth,
            vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
            vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
                | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
            vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE
                | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ,
        ));
        let colors: Vec<_> = self
            .colors
            .iter()
            .map(|c| {
                vk::RenderingAttachmentInfo::default()
                    .image_view(c.view)
                    .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                    .load_op(vk::AttachmentLoadOp::CLEAR)
                    .store_op(vk::AttachmentStoreOp::STORE)
                    .clear_value(c.clear)
            })
            .collect();
        let depth = vk::RenderingAttachmentInfo::default()
            .image_view(self.depth.view)
            .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::DONT_CARE)
            .clear_value(self.depth.clear);
        let info = vk::RenderingInfo::default()
            .flags(flags)
            .render_area(vk::Rect2D {
                offset: vk::Offset2D::default(),
                extent: self.extent,
            })
            .layer_count(1)
            .color_attachments(&colors)
            .depth_attachment(&depth);
        let dependency = vk::DependencyInfo::default().image_memory_barriers(&barriers);
        // SAFETY: cmd is recording outside any rendering scope.
        unsafe {
            engine.device.cmd_pipeline_barrier2(cmd, &dependency);
            engine.device.cmd_begin_rendering(cmd, &info);
        }
    }

    /// Clears `rect` of colour attachment `color` to `value` and of the depth to its clear value,
    /// inside the scope: each view starts from its own background and an empty depth buffer.
    pub fn clear_rect(
        &self,
        engine: &Engine,
        cmd: vk::CommandBuffer,
        color: usize,
        value: [f32; 4],
        rect: vk::Rect2D,
    ) {
        let clears = [
            vk::ClearAttachment {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                color_attachment: color as u32,
                clear_value: vk::ClearValue {
                    color: vk::ClearColorValue { float32: value },
                },
            },
            vk::ClearAttachment {
                aspect_mask: vk::ImageAspectFlags::DEPTH,
                color_attachment: 0,
                clear_value: self.depth.clear,
            },
        ];
        let rects = [vk::ClearRect {
            rect,
            base_array_layer: 0,
            layer_count: 1,
        }];
        // SAFETY: cmd is inside the scope (or a secondary that continues it); rect is inside it.
        unsafe { engine.device.cmd_clear_attachments(cmd, &clears, &rects) };
    }

    /// Ends the scope and copies every colour attachment into frame slot `slot`'s readbacks,
    /// visible to the host after the fence.
    pub fn end_scope_and_copy(&self, engine: &Engine, cmd: vk::CommandBuffer, slot: usize) {
        let to_transfer: Vec<_> = self
            .colors
            .iter()
            .map(|c| {
                vk::ImageMemoryBarrier2::default()
                    .src_stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)
                    .src_access_mask(vk::AccessFlags2::COLOR_ATTACHMENT_WRITE)
                    .dst_stage_mask(vk::PipelineStageFlags2::COPY)
                    .dst_access_mask(vk::AccessFlags2::TRANSFER_READ)
                    .old_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                    .new_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
                    .image(c.image)
                    .subresource_range(range(vk::ImageAspectFlags::COLOR))
            })
            .collect();
        let to_host = [vk::MemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COPY)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::HOST)
            .dst_access_mask(vk::AccessFlags2::HOST_READ)];
        let region = vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            })
            .image_extent(vk::Extent3D {
                width: self.extent.width,
                height: self.extent.height,
                depth: 1,
            });
        let device = &engine.device;
        // SAFETY: cmd is inside the scope `begin_scope` began; the copies read what it wrote.
        unsafe {
            device.cmd_end_rendering(cmd);
            device.cmd_pipeline_barrier2(
                cmd,
                &vk::DependencyInfo::default().image_memory_barriers(&to_transfer),
            );
            for (color, (buffer, _)) in self.colors.iter().zip(&self.readbacks[slot]) {
                device.cmd_copy_image_to_buffer(
                    cmd,
                    color.image,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    *buffer,
                    &[region],
                );
            }
            device.cmd_pipeline_barrier2(
                cmd,
                &vk::DependencyInfo::default().memory_barriers(&to_host),
            );
        }
    }

    /// Colour attachment `color` as frame slot `slot` left it (after its fence), rows top to
    /// bottom.
    pub fn read(&self, slot: usize, color: usize) -> anyhow::Result<Vec<u8>> {
        let bytes = self.extent.width as usize
            * self.extent.height as usize
            * pixel_bytes(self.colors[color].format);
        let mapped = self.readbacks[slot][color]
            .1
            .mapped_slice()
            .ok_or_else(|| anyhow!("readback buffer is not mapped"))?;
        Ok(mapped[..bytes].to_vec())
    }

    /// Destroys the window's objects; every fence that used them has been waited.
    pub fn destroy(self, engine: &Engine) {
        for slot in self.readbacks {
            for (buffer, allocation) in slot {
                // SAFETY: the GPU is done with it.
                unsafe { engine.device.destroy_buffer(buffer, None) };
                engine.free(allocation);
            }
        }
        for color in self.colors {
            color.destroy(engine);
        }
        self.depth.destroy(engine);
    }
}

/// The engine's memory as illum sees it: its own implementation of illum's `DeviceAllocator`
/// (not illum's `GpuAllocator`), over the engine's gpu-allocator, counting what illum holds.
pub struct EngineMemory {
    allocator: Arc<Mutex<Allocator>>,
    live: Mutex<std::collections::HashMap<u64, Allocation>>,
    next: std::sync::atomic::AtomicU64,
    /// Blocks allocated for illum so far.
    pub allocated: std::sync::atomic::AtomicU64,
}

impl EngineMemory {
    pub fn new(engine: &Engine) -> EngineMemory {
        EngineMemory {
            allocator: Arc::clone(&engine.allocator),
            live: Mutex::new(Default::default()),
            next: 1.into(),
            allocated: 0.into(),
        }
    }

    /// Blocks illum holds now.
    pub fn live(&self) -> usize {
        self.live.lock().map(|l| l.len()).unwrap_or(usize::MAX)
    }
}

type BoxError = Box<dyn std::error::Error + Send + Sync>;

impl illum::gpu::DeviceAllocator for EngineMemory {
    fn allocate(
        &self,
        request: &illum::gpu::MemoryRequest<'_>,
    ) -> Result<illum::gpu::MemoryBlock, BoxError> {
        use illum::gpu::MemoryUse;
        let location = match request.usage {
            MemoryUse::DeviceLocal => MemoryLocation::GpuOnly,
            MemoryUse::Upload => MemoryLocation::CpuToGpu,
            MemoryUse::Readback => MemoryLocation::GpuToCpu,
        };
        let allocation = self
            .allocator
            .lock()
            .map_err(|_| "allocator lock")?
            .allocate(&AllocationCreateDesc {
                name: request.name,
                requirements: request.requirements,
                location,
                linear: request.linear,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })?;
        let tag = self.next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let block = illum::gpu::MemoryBlock {
            // SAFETY: the memory stays allocated until `free` takes the block back.
            memory: unsafe { allocation.memory() },
            offset: allocation.offset(),
            size: allocation.size(),
            properties: allocation.memory_properties(),
            tag,
        };
        self.live
            .lock()
            .map_err(|_| "live lock")?
            .insert(tag, allocation);
        self.allocated
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Ok(block)
    }

    fn map(&self, block: &illum::gpu::MemoryBlock) -> Result<std::ptr::NonNull<u8>, BoxError> {
        let live = self.live.lock().map_err(|_| "live lock")?;
        let allocation = live.get(&block.tag).ok_or("not an engine block")?;
        Ok(allocation.mapped_ptr().ok_or("not host-visible")?.cast())
    }

    fn free(&self, block: illum::gpu::MemoryBlock) {
        let allocation = self.live.lock().ok().and_then(|mut l| l.remove(&block.tag));
        if let (Some(allocation), Ok(mut allocator)) = (allocation, self.allocator.lock()) {
            let _ = allocator.free(allocation);
        }
    }
}
