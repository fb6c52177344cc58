//! A tiny host "engine" on raw ash that embeds illum.
//!
//! The engine owns everything Vulkan: the instance (with the validation layer, synchronisation
//! validation and its own messenger), the device and queue, a gpu-allocator `Allocator`, its colour
//! (multisampled when the scene asks), resolve and depth images, command buffers and a fence per
//! frame in flight. illum is created on those handles, records its lit pass into the engine's
//! command buffer every frame while a point light moves (in illum's own render pass, or with
//! [`Options::dynamic`] inside the engine's `vkCmdBeginRendering` scope), and the engine copies the
//! result to the host. The process exits non-zero if the validation layer said anything.
//!
//! ```text
//! cargo run --example embed [SCENE] [FRAMES] [OUT.png]
//! ```
//! (defaults: `examples/showcase.toml`, 4 frames, no image written). `tests/embed.rs` runs the
//! same code and compares the frames with illum's headless renders.

use std::ffi::{c_void, CStr};
use std::mem::ManuallyDrop;
use std::path::Path;
use std::sync::{Arc, Mutex};

use anyhow::{anyhow, Context as _};
use illum::ash::vk;
use illum::gpu::{Context, DeviceAllocator, EnabledFeatures, ExternalContext, GpuAllocator};
use illum::gpu_allocator::vulkan::{
    Allocation, AllocationCreateDesc, AllocationScheme, Allocator, AllocatorCreateDesc,
};
use illum::gpu_allocator::MemoryLocation;
use illum::render::{
    AttachmentDesc, DepthTest, LiveScene, Renderer, RendererStats, RenderingDesc, TargetDesc,
    TargetViews,
};
use illum::scene::{Light, LightKind, Scene};

/// Frames the engine lets run ahead of the host.
pub const FRAMES_IN_FLIGHT: usize = 2;
/// The engine's colour format: 8-bit UNORM, as a typical engine's.
pub const COLOR_FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;
const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

/// How the engine hands illum its attachments.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DrawPath {
    /// illum's own render pass instance ([`Renderer::record`]).
    RenderPass,
    /// The engine's `vkCmdBeginRendering` scope ([`Renderer::prepare_frame`], then
    /// [`illum::render::PreparedView::draw`]).
    Dynamic,
}

/// What the engine lends illum, and how it draws.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// Render pass or dynamic rendering.
    pub path: DrawPath,
    /// Whether the engine's device is created with `dynamicRendering` (and says so to illum).
    pub dynamic_rendering: bool,
    /// The engine's depth convention.
    pub depth_test: DepthTest,
    /// Lend the engine's gpu-allocator `Allocator`; without it illum makes its own.
    pub lend_allocator: bool,
    /// Lend the queue; without it illum must not create a command pool or fence of its own.
    pub lend_queue: bool,
    /// Makes the `ash::Device` illum is given from the engine's (a test counts what illum
    /// creates through it).
    pub wrap_device: Option<fn(&illum::ash::Device) -> illum::ash::Device>,
}

impl Default for Options {
    /// The render pass path, reversed-Z, the engine's queue and allocator lent.
    fn default() -> Options {
        Options {
            path: DrawPath::RenderPass,
            dynamic_rendering: false,
            depth_test: DepthTest::reversed(),
            lend_allocator: true,
            lend_queue: true,
            wrap_device: None,
        }
    }
}

impl Options {
    /// Drawing inside the engine's dynamic-rendering scope, on a device created with
    /// `dynamicRendering`.
    pub fn dynamic() -> Options {
        Options {
            path: DrawPath::Dynamic,
            dynamic_rendering: true,
            ..Options::default()
        }
    }
}

/// What a run produced.
pub struct Run {
    pub width: u32,
    pub height: u32,
    /// Per frame, RGBA8 rows top to bottom.
    pub frames: Vec<Vec<u8>>,
    /// Per extra view ([`run_views`]), per frame, RGBA8 rows top to bottom.
    pub extra_views: Vec<Vec<Vec<u8>>>,
    /// The renderer's counters after each frame was recorded.
    pub stats: Vec<RendererStats>,
    /// Everything the engine's messenger received, device and instance destruction included.
    pub validation_messages: Vec<String>,
}

/// The demo's moving light for `frame`: the scene's first point light, moved along x. `None` if
/// the scene has no point light.
pub fn light_at(scene: &Scene, frame: u64) -> Option<(usize, Light)> {
    let index = scene
        .lights
        .iter()
        .position(|l| l.kind == LightKind::Point)?;
    let mut light = scene.lights[index].clone();
    light.position.x = 3.0 - 2.0 * frame as f64;
    Some((index, light))
}

/// The per-frame update of the demo: a buffer write, no pipeline rebuild.
pub fn move_light(scene: &mut LiveScene, frame: u64) -> illum::Result<()> {
    match light_at(scene.scene(), frame) {
        Some((index, light)) => scene.set_light(index, light),
        None => Ok(()),
    }
}

/// Renders `frames` frames of `scene` in the host engine, calling `update` before each; one
/// frame per submission.
pub fn run(
    scene: &Scene,
    frames: u64,
    update: impl FnMut(&mut LiveScene, u64) -> illum::Result<()>,
) -> anyhow::Result<Run> {
    run_batched(scene, frames, 1, update)
}

/// [`run`] with `frames_per_submit` consecutive frames recorded into each command buffer, so that
/// the validation layer (whose synchronisation checks in 1.3.239 stay within a command buffer)
/// also checks one frame's pass against the previous frame's use of the same images.
pub fn run_batched(
    scene: &Scene,
    frames: u64,
    frames_per_submit: usize,
    update: impl FnMut(&mut LiveScene, u64) -> illum::Result<()>,
) -> anyhow::Result<Run> {
    run_views(scene, frames, frames_per_submit, &[], update)
}

/// [`run_batched`] with each frame also recorded, in the same command buffer and with the same
/// frame number (so into the same slot of the scene), into one more target per entry of `extra`
/// (a thumbnail, a second camera's viewport: here the same camera at another size).
pub fn run_views(
    scene: &Scene,
    frames: u64,
    frames_per_submit: usize,
    extra: &[vk::Extent2D],
    update: impl FnMut(&mut LiveScene, u64) -> illum::Result<()>,
) -> anyhow::Result<Run> {
    run_with(
        scene,
        frames,
        frames_per_submit,
        extra,
        Options::default(),
        update,
    )
}

/// [`run_views`] with the engine's `options`.
pub fn run_with(
    scene: &Scene,
    frames: u64,
    frames_per_submit: usize,
    extra: &[vk::Extent2D],
    options: Options,
    mut update: impl FnMut(&mut LiveScene, u64) -> illum::Result<()>,
) -> anyhow::Result<Run> {
    let messages = Box::new(Mutex::new(Vec::new()));
    let (mut views_out, stats) = {
        let host = Host::new(&messages, options.dynamic_rendering)?;
        let result = render(
            &host,
            scene,
            frames,
            frames_per_submit.max(1),
            extra,
            &options,
            &mut update,
        );
        // Whatever happened, the GPU is idle before anything is destroyed.
        // SAFETY: the engine's own device; its teardown.
        unsafe { host.device.device_wait_idle() }?;
        result?
    };
    let width = scene.image.width;
    let height = scene.image.height;
    let validation_messages = messages.lock().map(|m| m.clone()).unwrap_or_default();
    let frames_out = views_out.remove(0);
    Ok(Run {
        width,
        height,
        frames: frames_out,
        extra_views: views_out,
        stats,
        validation_messages,
    })
}

/// One RGBA8 image, rows top to bottom.
type Image8 = Vec<u8>;

fn render(
    host: &Host,
    scene: &Scene,
    frames: u64,
    per_submit: usize,
    extra: &[vk::Extent2D],
    options: &Options,
    update: &mut dyn FnMut(&mut LiveScene, u64) -> illum::Result<()>,
) -> anyhow::Result<(Vec<Vec<Image8>>, Vec<RendererStats>)> {
    let extent = vk::Extent2D {
        width: scene.image.width,
        height: scene.image.height,
    };
    let samples = scene.image.samples;
    // The first view's targets also hold the command buffers and fences.
    let view_targets = std::iter::once(extent)
        .chain(extra.iter().copied())
        .map(|e| Targets::new(host, e, samples, FRAMES_IN_FLIGHT * per_submit))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let targets = &view_targets[0];

    // illum on the engine's handles. The engine keeps them alive until illum's objects are gone
    // (they are dropped at the end of this function, after the last fence).
    // SAFETY: the handles are live, belong together and were created for Vulkan 1.3; `host`
    // outlives `context`, `renderer` and `live`; the engine locks `host.queue` to submit.
    let device = match options.wrap_device {
        Some(wrap) => wrap(&host.device),
        None => host.device.clone(),
    };
    let context = unsafe {
        Context::from_external(ExternalContext {
            queue: options.lend_queue.then(|| Arc::clone(&host.queue)),
            allocator: options.lend_allocator.then(|| {
                Arc::new(GpuAllocator::new(Arc::clone(&*host.allocator)))
                    as Arc<dyn DeviceAllocator>
            }),
            debug_utils: true,
            features: EnabledFeatures {
                dynamic_rendering: options.dynamic_rendering,
                shader_float16: false,
                independent_blend: false,
            },
            ..ExternalContext::new(
                host.entry.clone(),
                host.instance.clone(),
                host.physical,
                device,
                host.queue_family,
            )
        })
    }?;
    // Submission q is recorded after waiting for submission q - N, so frames up to
    // (q - N + 1) * per_submit - 1 are complete: illum may count N * per_submit frames in flight.
    let mut renderer = Renderer::with_frames_in_flight(&context, FRAMES_IN_FLIGHT * per_submit)?;
    let mut live = renderer.prepare_live(scene)?;

    // The engine's choice of layouts: the multisampled colour is resolved and discarded; the
    // single-sampled result is left ready for the engine's copy.
    let msaa = samples > 1;
    let output_layout = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
    let mut desc = TargetDesc::new(COLOR_FORMAT, DEPTH_FORMAT, options.depth_test);
    desc.samples = samples;
    let rendering = RenderingDesc {
        samples,
        ..RenderingDesc::new(COLOR_FORMAT, DEPTH_FORMAT, options.depth_test)
    };
    let background = scene.image.background.as_vec3().to_array();
    if msaa {
        desc.color.store_op = vk::AttachmentStoreOp::DONT_CARE;
        desc.resolve = Some(AttachmentDesc {
            load_op: vk::AttachmentLoadOp::DONT_CARE,
            ..AttachmentDesc::cleared(COLOR_FORMAT, output_layout)
        });
    } else {
        desc.color.final_layout = output_layout;
    }
    let views: Vec<TargetViews> = view_targets
        .iter()
        .map(|t| TargetViews {
            extent: t.extent,
            color: t.color.view,
            depth: t.depth.view,
            resolve: t.resolve.as_ref().map(|r| r.view),
        })
        .collect();

    let mut images = Vec::new();
    let mut stats = Vec::new();
    let readbacks = (FRAMES_IN_FLIGHT * per_submit) as u64;
    let readback = |frame: u64| (frame % readbacks) as usize;
    let mut pending: Vec<Vec<u64>> = vec![Vec::new(); FRAMES_IN_FLIGHT];
    let mut frame = 0;
    let mut submission = 0;
    while frame < frames {
        let slot = submission % FRAMES_IN_FLIGHT;
        // The frame rule illum relies on: frame F - N is complete before frame F is recorded.
        if !pending[slot].is_empty() {
            targets.wait(host, slot)?;
            for done in pending[slot].drain(..) {
                images.push((done, read_views(&view_targets, readback(done))?));
            }
        }
        let cmd = targets.begin(host, slot)?;
        while frame < frames && pending[slot].len() < per_submit {
            update(&mut live, frame)?;
            for (view, view_target) in views.iter().zip(&view_targets) {
                match options.path {
                    // SAFETY: cmd is recording outside a render pass, from the context's queue
                    // family; frame F - N is complete (waited above); the views live until the
                    // run ends.
                    DrawPath::RenderPass => {
                        unsafe { renderer.record(cmd, &mut live, &desc, view, frame) }?
                    }
                    DrawPath::Dynamic => {
                        // SAFETY: as above, and cmd is outside any rendering scope.
                        let pending = unsafe {
                            renderer.prepare_frame(cmd, &mut live, &rendering, view.extent, frame)
                        }?;
                        view_target.begin_rendering(host, cmd, background, &options.depth_test);
                        // SAFETY: inside the scope just begun, with the attachments `rendering`
                        // describes.
                        unsafe { pending.draw(cmd) };
                        view_target.end_rendering(host, cmd);
                    }
                }
                view_target.copy_out(host, readback(frame), cmd);
            }
            stats.push(renderer.stats());
            pending[slot].push(frame);
            frame += 1;
        }
        targets.submit(host, slot, cmd)?;
        submission += 1;
    }
    for slot in (0..FRAMES_IN_FLIGHT).map(|i| (submission + i) % FRAMES_IN_FLIGHT) {
        if !pending[slot].is_empty() {
            targets.wait(host, slot)?;
            for done in pending[slot].drain(..) {
                images.push((done, read_views(&view_targets, readback(done))?));
            }
        }
    }
    images.sort_by_key(|(frame, _)| *frame);
    // Every fence has been waited: illum's objects can go, then the engine's targets.
    drop(live);
    drop(renderer);
    drop(context);
    let view_count = view_targets.len();
    for view_target in view_targets {
        view_target.destroy(host);
    }
    // Per view, per frame.
    let mut per_view = vec![Vec::new(); view_count];
    for (_, frame_views) in images {
        for (view, image) in per_view.iter_mut().zip(frame_views) {
            view.push(image);
        }
    }
    Ok((per_view, stats))
}

/// Readback `index` of every view.
fn read_views(view_targets: &[Targets], index: usize) -> anyhow::Result<Vec<Image8>> {
    view_targets.iter().map(|t| t.read(index)).collect()
}

/// The engine's Vulkan objects.
pub struct Host {
    entry: illum::ash::Entry,
    instance: illum::ash::Instance,
    debug_utils: illum::ash::ext::debug_utils::Instance,
    messenger: vk::DebugUtilsMessengerEXT,
    physical: vk::PhysicalDevice,
    device: illum::ash::Device,
    queue_family: u32,
    queue: Arc<Mutex<vk::Queue>>,
    // Dropped by hand, before the device.
    allocator: ManuallyDrop<Arc<Mutex<Allocator>>>,
}

/// The engine's debug-utils callback: prints each message and appends it to the `Mutex<Vec<String>>`
/// that `user_data` points at.
///
/// # Safety
/// Called by the validation layer only: `data` is valid for the call, and `user_data` points at a
/// `Mutex<Vec<String>>` that outlives the messenger.
pub unsafe extern "system" fn on_message(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user_data: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the layer passes valid callback data for the call; user_data is the host's message
    // list, alive until after the messenger is destroyed.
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

impl Host {
    fn new(messages: &Mutex<Vec<String>>, dynamic_rendering: bool) -> anyhow::Result<Host> {
        // SAFETY: loading the Vulkan library.
        let entry = unsafe { illum::ash::Entry::load() }?;
        let app = vk::ApplicationInfo::default()
            .application_name(c"illum embed example")
            .api_version(vk::API_VERSION_1_3);
        let layers = [c"VK_LAYER_KHRONOS_validation".as_ptr()];
        let extensions = [illum::ash::ext::debug_utils::NAME.as_ptr()];
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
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
                .user_data(messages as *const Mutex<Vec<String>> as *mut c_void)
        };
        // Also sees vkCreateInstance and vkDestroyInstance.
        let mut instance_messenger = messenger_info();
        let info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layers)
            .enabled_extension_names(&extensions)
            .push_next(&mut features)
            .push_next(&mut instance_messenger);
        // SAFETY: the create info points at locals.
        let instance = unsafe { entry.create_instance(&info, None) }.context(
            "vkCreateInstance with VK_LAYER_KHRONOS_validation (Debian: vulkan-validationlayers)",
        )?;
        let debug_utils = illum::ash::ext::debug_utils::Instance::new(&entry, &instance);
        // SAFETY: as above; `messages` outlives the host (the caller drops it after the host).
        let messenger =
            unsafe { debug_utils.create_debug_utils_messenger(&messenger_info(), None) }?;

        // The first Vulkan 1.3 device with a graphics queue (lavapipe in CI).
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
        let mut features13 =
            vk::PhysicalDeviceVulkan13Features::default().dynamic_rendering(dynamic_rendering);
        let info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queues)
            .push_next(&mut features13);
        // The Vulkan loader does not lock its device list against lookups from other threads,
        // which illum may be making (object names): create the device holding illum's lock.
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
        Ok(Host {
            entry,
            instance,
            debug_utils,
            messenger,
            physical,
            device,
            queue_family,
            queue: Arc::new(Mutex::new(queue)),
            allocator: ManuallyDrop::new(Arc::new(Mutex::new(allocator))),
        })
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
            .map_err(|_| anyhow!("allocator lock poisoned"))?;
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
}

impl Drop for Host {
    fn drop(&mut self) {
        // SAFETY: the engine's teardown, in reverse order of creation, with the GPU idle; illum's
        // objects and its clone of the allocator are gone (its context was dropped first).
        unsafe {
            let _ = self.device.device_wait_idle();
            ManuallyDrop::drop(&mut self.allocator);
            // As at creation: illum's lock around the loader's device list.
            let change = illum::gpu::loader_lock::exclusive();
            self.device.destroy_device(None);
            drop(change);
            self.debug_utils
                .destroy_debug_utils_messenger(self.messenger, None);
            self.instance.destroy_instance(None);
        }
    }
}

/// An image with its memory and view.
struct Image {
    image: vk::Image,
    view: vk::ImageView,
    allocation: Allocation,
}

impl Image {
    fn new(
        host: &Host,
        name: &str,
        extent: vk::Extent2D,
        format: vk::Format,
        samples: u32,
        usage: vk::ImageUsageFlags,
        aspect: vk::ImageAspectFlags,
    ) -> anyhow::Result<Image> {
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
            .samples(vk::SampleCountFlags::from_raw(samples))
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid create info; destroyed in `destroy`.
        let image = unsafe { host.device.create_image(&info, None) }?;
        // SAFETY: a live image of this device.
        let requirements = unsafe { host.device.get_image_memory_requirements(image) };
        let allocation = host.allocate(name, requirements, MemoryLocation::GpuOnly, false)?;
        // SAFETY: fresh memory that satisfies the requirements.
        unsafe {
            host.device
                .bind_image_memory(image, allocation.memory(), allocation.offset())
        }?;
        let view_info = vk::ImageViewCreateInfo::default()
            .image(image)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(format)
            .subresource_range(range(aspect));
        // SAFETY: the image is bound to memory.
        let view = unsafe { host.device.create_image_view(&view_info, None) }?;
        Ok(Image {
            image,
            view,
            allocation,
        })
    }

    fn destroy(self, host: &Host) {
        // SAFETY: the GPU is done with the image (every fence waited).
        unsafe {
            host.device.destroy_image_view(self.view, None);
            host.device.destroy_image(self.image, None);
        }
        host.free(self.allocation);
    }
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

/// The engine's render targets and per-frame-in-flight command buffers, fences and readbacks.
struct Targets {
    extent: vk::Extent2D,
    color: Image,
    depth: Image,
    resolve: Option<Image>,
    readbacks: Vec<(vk::Buffer, Allocation)>,
    pool: vk::CommandPool,
    cmds: Vec<vk::CommandBuffer>,
    fences: Vec<vk::Fence>,
}

impl Targets {
    fn new(
        host: &Host,
        extent: vk::Extent2D,
        samples: u32,
        readback_count: usize,
    ) -> anyhow::Result<Targets> {
        let attachment = vk::ImageUsageFlags::COLOR_ATTACHMENT;
        let copy = vk::ImageUsageFlags::TRANSFER_SRC;
        let color_usage = if samples > 1 {
            attachment
        } else {
            attachment | copy
        };
        let color = Image::new(
            host,
            "engine colour",
            extent,
            COLOR_FORMAT,
            samples,
            color_usage,
            vk::ImageAspectFlags::COLOR,
        )?;
        let depth = Image::new(
            host,
            "engine depth",
            extent,
            DEPTH_FORMAT,
            samples,
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
            vk::ImageAspectFlags::DEPTH,
        )?;
        let resolve = if samples > 1 {
            Some(Image::new(
                host,
                "engine resolve",
                extent,
                COLOR_FORMAT,
                1,
                attachment | copy,
                vk::ImageAspectFlags::COLOR,
            )?)
        } else {
            None
        };
        let bytes = u64::from(extent.width) * u64::from(extent.height) * 4;
        let mut readbacks = Vec::new();
        for i in 0..readback_count {
            let info = vk::BufferCreateInfo::default()
                .size(bytes)
                .usage(vk::BufferUsageFlags::TRANSFER_DST);
            // SAFETY: valid create info; destroyed in `destroy`.
            let buffer = unsafe { host.device.create_buffer(&info, None) }?;
            // SAFETY: a live buffer.
            let requirements = unsafe { host.device.get_buffer_memory_requirements(buffer) };
            let allocation = host.allocate(
                &format!("engine readback {i}"),
                requirements,
                MemoryLocation::GpuToCpu,
                true,
            )?;
            // SAFETY: fresh memory that satisfies the requirements.
            unsafe {
                host.device
                    .bind_buffer_memory(buffer, allocation.memory(), allocation.offset())
            }?;
            readbacks.push((buffer, allocation));
        }
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(host.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid create info.
        let pool = unsafe { host.device.create_command_pool(&pool_info, None) }?;
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(FRAMES_IN_FLIGHT as u32);
        // SAFETY: the pool is live.
        let cmds = unsafe { host.device.allocate_command_buffers(&alloc) }?;
        let fences = (0..FRAMES_IN_FLIGHT)
            // SAFETY: valid create info.
            .map(|_| unsafe {
                host.device
                    .create_fence(&vk::FenceCreateInfo::default(), None)
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Targets {
            extent,
            color,
            depth,
            resolve,
            readbacks,
            pool,
            cmds,
            fences,
        })
    }

    fn begin(&self, host: &Host, slot: usize) -> anyhow::Result<vk::CommandBuffer> {
        let cmd = self.cmds[slot];
        let info = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: the slot's previous submission has completed (its fence was waited).
        unsafe { host.device.begin_command_buffer(cmd, &info) }?;
        Ok(cmd)
    }

    /// Copies the rendered image (left in TRANSFER_SRC_OPTIMAL by illum's pass, whose outgoing
    /// dependency covers this transfer read) into readback buffer `index`, visible to the host
    /// after the fence.
    fn copy_out(&self, host: &Host, index: usize, cmd: vk::CommandBuffer) {
        let image = self.resolve.as_ref().unwrap_or(&self.color).image;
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
        let to_host = vk::MemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
            .dst_access_mask(vk::AccessFlags::HOST_READ);
        // SAFETY: cmd is recording outside a render pass; the image is in TRANSFER_SRC_OPTIMAL.
        unsafe {
            host.device.cmd_copy_image_to_buffer(
                cmd,
                image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                self.readbacks[index].0,
                &[region],
            );
            host.device.cmd_pipeline_barrier(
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

    /// Begins the engine's rendering scope over its attachments: the colour (resolved into the
    /// resolve image when multisampled) cleared to `background`, the depth cleared to the
    /// convention's far value. The barriers first order the previous frame's copy and depth
    /// writes before this frame's layout transitions.
    fn begin_rendering(
        &self,
        host: &Host,
        cmd: vk::CommandBuffer,
        background: [f32; 3],
        depth_test: &DepthTest,
    ) {
        // From whatever the previous frame left (its contents are not needed): its attachment
        // writes and its transfer read are ordered before the layout transition.
        let to_attachment = |image: vk::Image, aspect, layout, writes: vk::AccessFlags, reads| {
            vk::ImageMemoryBarrier::default()
                .src_access_mask(writes)
                .dst_access_mask(writes | reads)
                .old_layout(vk::ImageLayout::UNDEFINED)
                .new_layout(layout)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .image(image)
                .subresource_range(range(aspect))
        };
        let color_stages = vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT;
        let depth_stages = vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS
            | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS;
        let color_layout = vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL;
        let color_write = vk::AccessFlags::COLOR_ATTACHMENT_WRITE;
        let color_read = vk::AccessFlags::COLOR_ATTACHMENT_READ;
        let mut barriers = vec![
            to_attachment(
                self.color.image,
                vk::ImageAspectFlags::COLOR,
                color_layout,
                color_write,
                color_read,
            ),
            to_attachment(
                self.depth.image,
                vk::ImageAspectFlags::DEPTH,
                vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
                vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
                vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ,
            ),
        ];
        if let Some(resolve) = &self.resolve {
            barriers.push(to_attachment(
                resolve.image,
                vk::ImageAspectFlags::COLOR,
                color_layout,
                color_write,
                color_read,
            ));
        }
        let color_clear = vk::ClearValue {
            color: vk::ClearColorValue {
                float32: [background[0], background[1], background[2], 1.0],
            },
        };
        let mut color = vk::RenderingAttachmentInfo::default()
            .image_view(self.color.view)
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(color_clear);
        if let Some(resolve) = &self.resolve {
            color = color
                .store_op(vk::AttachmentStoreOp::DONT_CARE)
                .resolve_mode(vk::ResolveModeFlags::AVERAGE)
                .resolve_image_view(resolve.view)
                .resolve_image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
        }
        let colors = [color];
        let depth = vk::RenderingAttachmentInfo::default()
            .image_view(self.depth.view)
            .image_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::DONT_CARE)
            .clear_value(vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue {
                    depth: depth_test.clear_value,
                    stencil: 0,
                },
            });
        let info = vk::RenderingInfo::default()
            .render_area(vk::Rect2D {
                offset: vk::Offset2D::default(),
                extent: self.extent,
            })
            .layer_count(1)
            .color_attachments(&colors)
            .depth_attachment(&depth);
        // SAFETY: cmd is recording outside any rendering scope; the previous frame's copy (a
        // transfer read) and depth writes are ordered before the transitions.
        unsafe {
            host.device.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::TRANSFER | depth_stages | color_stages,
                color_stages | depth_stages,
                vk::DependencyFlags::empty(),
                &[],
                &[],
                &barriers,
            );
            host.device.cmd_begin_rendering(cmd, &info);
        }
    }

    /// Ends the scope and leaves the output image in TRANSFER_SRC_OPTIMAL for `copy_out`.
    fn end_rendering(&self, host: &Host, cmd: vk::CommandBuffer) {
        let image = self.resolve.as_ref().unwrap_or(&self.color).image;
        let to_transfer = vk::ImageMemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
            .dst_access_mask(vk::AccessFlags::TRANSFER_READ)
            .old_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .new_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .image(image)
            .subresource_range(range(vk::ImageAspectFlags::COLOR));
        // SAFETY: cmd is inside the scope `begin_rendering` began.
        unsafe {
            host.device.cmd_end_rendering(cmd);
            host.device.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
                vk::PipelineStageFlags::TRANSFER,
                vk::DependencyFlags::empty(),
                &[],
                &[],
                &[to_transfer],
            );
        }
    }

    fn submit(&self, host: &Host, slot: usize, cmd: vk::CommandBuffer) -> anyhow::Result<()> {
        // SAFETY: cmd is recording.
        unsafe { host.device.end_command_buffer(cmd) }?;
        let cmds = [cmd];
        let submit = [vk::SubmitInfo::default().command_buffers(&cmds)];
        let queue = host
            .queue
            .lock()
            .map_err(|_| anyhow!("queue lock poisoned"))?;
        // SAFETY: the queue is locked (shared with illum); the fence is unsignalled.
        unsafe { host.device.queue_submit(*queue, &submit, self.fences[slot]) }?;
        Ok(())
    }

    fn wait(&self, host: &Host, slot: usize) -> anyhow::Result<()> {
        let fences = [self.fences[slot]];
        // SAFETY: the fence was submitted.
        unsafe {
            host.device.wait_for_fences(&fences, true, u64::MAX)?;
            host.device.reset_fences(&fences)?;
        }
        Ok(())
    }

    fn read(&self, index: usize) -> anyhow::Result<Vec<u8>> {
        let bytes = (self.extent.width * self.extent.height * 4) as usize;
        let mapped = self.readbacks[index]
            .1
            .mapped_slice()
            .ok_or_else(|| anyhow!("readback buffer is not mapped"))?;
        Ok(mapped[..bytes].to_vec())
    }

    fn destroy(self, host: &Host) {
        // SAFETY: every fence has been waited, so nothing here is in use.
        unsafe {
            for fence in &self.fences {
                host.device.destroy_fence(*fence, None);
            }
            host.device.destroy_command_pool(self.pool, None);
            for (buffer, _) in &self.readbacks {
                host.device.destroy_buffer(*buffer, None);
            }
        }
        for (_, allocation) in self.readbacks {
            host.free(allocation);
        }
        self.color.destroy(host);
        self.depth.destroy(host);
        if let Some(resolve) = self.resolve {
            resolve.destroy(host);
        }
    }
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene_path = args
        .first()
        .map_or("examples/showcase.toml", String::as_str);
    let frames: u64 = match args.get(1) {
        Some(n) => n.parse().context("FRAMES must be a number")?,
        None => 4,
    };
    let scene = Scene::load(Path::new(scene_path))?;
    let run = run(&scene, frames, move_light)?;
    if let (Some(out), Some(last)) = (args.get(2), run.frames.last()) {
        illum::output::write_rgba8(Path::new(out), last, run.width, run.height)?;
    }
    let last = run.stats.last().copied().unwrap_or_default();
    println!(
        "{} frames of {}x{} rendered by illum inside the host engine; {} pipeline(s), {} render pass(es), {} framebuffer(s) created",
        run.frames.len(),
        run.width,
        run.height,
        last.pipelines_created,
        last.render_passes_created,
        last.framebuffers_created
    );
    if !run.validation_messages.is_empty() {
        eprintln!("{} validation message(s)", run.validation_messages.len());
        std::process::exit(1);
    }
    Ok(())
}
