//! A host cannot misuse illum's engine module: `Context::from_external` on a Vulkan 1.0 instance,
//! a false `debug_utils` claim, or a dynamic-rendering draw on a device created without
//! `dynamicRendering` is an error that names what is missing, never a panic, and causes no
//! validation message. A host that lends neither a queue nor an allocator gets frames that match
//! the headless renders, and illum creates no command pool or fence on its device.

mod common;

#[path = "common/scattered.rs"]
mod scattered;

#[path = "../examples/embed.rs"]
#[allow(dead_code)] // the example's `main` is not called here
mod embed;

use std::ffi::c_void;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

use illum::ash::{self, vk};
use illum::gpu::{Context, ExternalContext};
use illum::output::quantize_image;
use illum::reference::render_reference_as;
use illum::scene::{OutputFormat, Scene};

fn showcase() -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/showcase.toml");
    Scene::load(&path).expect("examples/showcase.toml")
}

/// A bare host: an instance of `api_version` with the validation layer (and, with `debug_utils`,
/// the extension and a messenger that collects every warning and error), and a device with one
/// graphics queue and no feature enabled.
struct BareHost {
    messages: Box<Mutex<Vec<String>>>,
    entry: ash::Entry,
    instance: ash::Instance,
    messenger: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    physical: vk::PhysicalDevice,
    device: ash::Device,
    queue_family: u32,
}

impl BareHost {
    fn new(api_version: u32, debug_utils: bool) -> BareHost {
        let messages = Box::new(Mutex::new(Vec::new()));
        // SAFETY: loading the Vulkan library.
        let entry = unsafe { ash::Entry::load() }.expect("libvulkan");
        let app = vk::ApplicationInfo::default()
            .application_name(c"bare host")
            .api_version(api_version);
        let layers = [c"VK_LAYER_KHRONOS_validation".as_ptr()];
        let extensions: Vec<_> = debug_utils
            .then_some(ash::ext::debug_utils::NAME.as_ptr())
            .into_iter()
            .collect();
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        let info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layers)
            .enabled_extension_names(&extensions)
            .push_next(&mut features);
        // SAFETY: the create info points at locals.
        let instance = unsafe { entry.create_instance(&info, None) }.expect("vkCreateInstance");
        let messenger = debug_utils.then(|| {
            let loader = ash::ext::debug_utils::Instance::new(&entry, &instance);
            let info = vk::DebugUtilsMessengerCreateInfoEXT::default()
                .message_severity(
                    vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
                        | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING,
                )
                .message_type(
                    vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                        | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                        | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
                )
                .pfn_user_callback(Some(embed::on_message))
                .user_data(&*messages as *const Mutex<Vec<String>> as *mut c_void);
            // SAFETY: `messages` is boxed and outlives the messenger (destroyed in Drop).
            let messenger =
                unsafe { loader.create_debug_utils_messenger(&info, None) }.expect("messenger");
            (loader, messenger)
        });
        // SAFETY: plain queries on the live instance.
        let physical = unsafe { instance.enumerate_physical_devices() }.expect("devices")[0];
        // SAFETY: as above.
        let families = unsafe { instance.get_physical_device_queue_family_properties(physical) };
        let queue_family = families
            .iter()
            .position(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS))
            .expect("a graphics queue") as u32;
        let priorities = [1.0];
        let queues = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(queue_family)
            .queue_priorities(&priorities)];
        let info = vk::DeviceCreateInfo::default().queue_create_infos(&queues);
        // Other tests' illum contexts name objects meanwhile (see illum::gpu::loader_lock).
        let change = illum::gpu::loader_lock::exclusive();
        // SAFETY: the physical device is the instance's.
        let device = unsafe { instance.create_device(physical, &info, None) }.expect("device");
        drop(change);
        BareHost {
            messages,
            entry,
            instance,
            messenger,
            physical,
            device,
            queue_family,
        }
    }

    fn external(&self) -> ExternalContext {
        ExternalContext::new(
            self.entry.clone(),
            self.instance.clone(),
            self.physical,
            self.device.clone(),
            self.queue_family,
        )
    }

    /// Tears the host down and returns every message its messenger received.
    fn finish(self) -> Vec<String> {
        // SAFETY: nothing of illum's is left (every context was dropped); reverse creation order.
        unsafe {
            let change = illum::gpu::loader_lock::exclusive();
            self.device.destroy_device(None);
            drop(change);
            if let Some((loader, messenger)) = &self.messenger {
                loader.destroy_debug_utils_messenger(*messenger, None);
            }
            self.instance.destroy_instance(None);
        }
        let messages = self.messages.lock().map(|m| m.clone()).unwrap_or_default();
        messages
    }
}

fn expect_error(result: illum::Result<Context>) -> String {
    match result {
        Ok(_) => panic!("a misconfigured host was accepted"),
        Err(error) => error.to_string(),
    }
}

#[test]
fn a_vulkan_1_0_instance_is_an_error_naming_the_api_version() {
    let host = BareHost::new(vk::API_VERSION_1_0, true);
    // SAFETY: the handles are live and belong together (the point of the test is the version).
    let error = expect_error(unsafe { Context::from_external(host.external()) });
    assert!(
        error.contains("ExternalContext.instance")
            && error.contains("apiVersion below 1.3")
            && error.contains("vkCmdSetCullMode"),
        "{error}"
    );
    let messages = host.finish();
    assert!(messages.is_empty(), "validation messages: {messages:#?}");
}

#[test]
fn a_false_debug_utils_claim_is_an_error() {
    let host = BareHost::new(vk::API_VERSION_1_3, false);
    let external = ExternalContext {
        debug_utils: true,
        ..host.external()
    };
    // SAFETY: as above; only the debug-utils claim is false.
    let error = expect_error(unsafe { Context::from_external(external) });
    assert!(
        error.contains("ExternalContext.debug_utils") && error.contains("VK_EXT_debug_utils"),
        "{error}"
    );
    host.finish();
}

/// A device created without `dynamicRendering`: the render-pass path works, the dynamic one is
/// refused before anything is recorded, naming the feature.
#[test]
fn dynamic_rendering_without_the_feature_is_an_error() {
    let options = embed::Options {
        dynamic_rendering: false,
        ..embed::Options::dynamic()
    };
    let error = match embed::run_with(&showcase(), 1, 1, &[], options, embed::move_light) {
        Ok(_) => panic!("drew inside a rendering scope without dynamicRendering"),
        Err(error) => format!("{error:#}"),
    };
    assert!(
        error.contains("features.dynamic_rendering") && error.contains("dynamicRendering"),
        "{error}"
    );
}

// What illum creates through the device it is given, counted by wrapping two entry points.
static COMMAND_POOLS: AtomicU64 = AtomicU64::new(0);
static FENCES: AtomicU64 = AtomicU64::new(0);
// The wrapped device's own entry points, replaced at each wrap: a pointer from an earlier device
// may point into a layer library unloaded with that device's instance.
type Entries = (vk::PFN_vkCreateCommandPool, vk::PFN_vkCreateFence);
static REAL: Mutex<Option<Entries>> = Mutex::new(None);

fn real() -> Entries {
    REAL.lock()
        .ok()
        .and_then(|entries| *entries)
        .expect("wrapped before use")
}

unsafe extern "system" fn counted_command_pool(
    device: vk::Device,
    info: *const vk::CommandPoolCreateInfo<'_>,
    allocator: *const vk::AllocationCallbacks<'_>,
    pool: *mut vk::CommandPool,
) -> vk::Result {
    COMMAND_POOLS.fetch_add(1, Ordering::SeqCst);
    let (create, _) = real();
    // SAFETY: forwarded unchanged to the driver's entry point.
    unsafe { create(device, info, allocator, pool) }
}

unsafe extern "system" fn counted_fence(
    device: vk::Device,
    info: *const vk::FenceCreateInfo<'_>,
    allocator: *const vk::AllocationCallbacks<'_>,
    fence: *mut vk::Fence,
) -> vk::Result {
    FENCES.fetch_add(1, Ordering::SeqCst);
    let (_, create) = real();
    // SAFETY: as above.
    unsafe { create(device, info, allocator, fence) }
}

fn counting(device: &ash::Device) -> ash::Device {
    let mut v1_0 = device.fp_v1_0().clone();
    *REAL.lock().expect("not poisoned") = Some((v1_0.create_command_pool, v1_0.create_fence));
    v1_0.create_command_pool = counted_command_pool;
    v1_0.create_fence = counted_fence;
    ash::Device::from_parts_1_3(
        device.handle(),
        v1_0,
        device.fp_v1_1().clone(),
        device.fp_v1_2().clone(),
        device.fp_v1_3().clone(),
    )
}

/// No queue and no allocator lent, in both paths: illum makes its own allocator, creates no
/// command pool and no fence (it has nothing to submit), and every frame matches the headless
/// render; a culled scene included.
#[test]
fn a_host_that_lends_no_queue_and_no_allocator() {
    let base = showcase();
    for options in [embed::Options::default(), embed::Options::dynamic()] {
        let options = embed::Options {
            lend_queue: false,
            lend_allocator: false,
            wrap_device: Some(counting),
            ..options
        };
        let run = embed::run_with(&base, 2, 1, &[], options, embed::move_light).expect("run");
        assert!(
            run.validation_messages.is_empty(),
            "{:#?}",
            run.validation_messages
        );
        assert_eq!(COMMAND_POOLS.load(Ordering::SeqCst), 0, "command pools");
        assert_eq!(FENCES.load(Ordering::SeqCst), 0, "fences");
        for (frame, image) in run.frames.iter().enumerate() {
            let mut scene = base.clone();
            let (index, light) = embed::light_at(&scene, frame as u64).expect("a point light");
            scene.lights[index] = light;
            let headless = common::render_validated(&scene, OutputFormat::Rgba8);
            let expected = quantize_image(&headless.rgba, OutputFormat::Rgba8);
            let mask = render_reference_as(&scene, OutputFormat::Rgba8).edge_mask();
            let worst = image
                .chunks_exact(4)
                .zip(expected.chunks_exact(4))
                .zip(&mask)
                .filter(|(_, &edge)| !edge)
                .map(|((p, q), _)| (0..4).map(|c| p[c].abs_diff(q[c])).max().unwrap_or(0))
                .max()
                .unwrap_or(u8::MAX);
            assert!(worst <= 1, "{:?}, frame {frame}: {worst} LSB", options.path);
        }
    }
    // The wrappers do count: illum's headless renderer makes its pool and fence through them.
    let host = BareHost::new(vk::API_VERSION_1_3, true);
    let queue = std::sync::Arc::new(Mutex::new(
        // SAFETY: the family was created with one queue.
        unsafe { host.device.get_device_queue(host.queue_family, 0) },
    ));
    {
        let external = ExternalContext {
            device: counting(&host.device),
            queue: Some(queue),
            debug_utils: true,
            ..host.external()
        };
        // SAFETY: the bare host's live handles; dropped before the host is torn down.
        let context = unsafe { Context::from_external(external) }.expect("context");
        let mut renderer = illum::render::Renderer::new(&context).expect("renderer");
        let mut scene = showcase();
        scene.image.width = 64;
        scene.image.height = 48;
        renderer
            .render(&scene, OutputFormat::Rgba8)
            .expect("a headless render on the host's queue");
    }
    assert!(COMMAND_POOLS.load(Ordering::SeqCst) >= 1);
    assert!(FENCES.load(Ordering::SeqCst) >= 1);
    let messages = host.finish();
    assert!(messages.is_empty(), "validation messages: {messages:#?}");
}

// The caches illum passes to vkCreate{Graphics,Compute}Pipelines, and its physical-device
// enumerations, recorded by a second pair of wrappers (this test alone uses them).
static CACHES_USED: Mutex<Vec<vk::PipelineCache>> = Mutex::new(Vec::new());
static ENUMERATIONS: AtomicU64 = AtomicU64::new(0);
type PipelineEntries = (
    vk::PFN_vkCreateGraphicsPipelines,
    vk::PFN_vkCreateComputePipelines,
    vk::PFN_vkEnumeratePhysicalDevices,
);
static REAL_PIPELINES: Mutex<Option<PipelineEntries>> = Mutex::new(None);

fn real_pipelines() -> PipelineEntries {
    REAL_PIPELINES
        .lock()
        .ok()
        .and_then(|entries| *entries)
        .expect("wrapped before use")
}

fn note_cache(cache: vk::PipelineCache) {
    if let Ok(mut used) = CACHES_USED.lock() {
        used.push(cache);
    }
}

unsafe extern "system" fn noted_graphics(
    device: vk::Device,
    cache: vk::PipelineCache,
    count: u32,
    infos: *const vk::GraphicsPipelineCreateInfo<'_>,
    allocator: *const vk::AllocationCallbacks<'_>,
    pipelines: *mut vk::Pipeline,
) -> vk::Result {
    note_cache(cache);
    // SAFETY: forwarded unchanged to the driver's entry point.
    unsafe { (real_pipelines().0)(device, cache, count, infos, allocator, pipelines) }
}

unsafe extern "system" fn noted_compute(
    device: vk::Device,
    cache: vk::PipelineCache,
    count: u32,
    infos: *const vk::ComputePipelineCreateInfo<'_>,
    allocator: *const vk::AllocationCallbacks<'_>,
    pipelines: *mut vk::Pipeline,
) -> vk::Result {
    note_cache(cache);
    // SAFETY: as above.
    unsafe { (real_pipelines().1)(device, cache, count, infos, allocator, pipelines) }
}

unsafe extern "system" fn counted_enumeration(
    instance: vk::Instance,
    count: *mut u32,
    devices: *mut vk::PhysicalDevice,
) -> vk::Result {
    // Vulkan's two-call idiom: the count query is the enumeration; the fill is its second half.
    if devices.is_null() {
        ENUMERATIONS.fetch_add(1, Ordering::SeqCst);
    }
    // SAFETY: as above.
    unsafe { (real_pipelines().2)(instance, count, devices) }
}

fn noting(host: &BareHost) -> (ash::Instance, ash::Device) {
    let mut instance_v1_0 = host.instance.fp_v1_0().clone();
    let mut device_v1_0 = host.device.fp_v1_0().clone();
    *REAL_PIPELINES.lock().expect("not poisoned") = Some((
        device_v1_0.create_graphics_pipelines,
        device_v1_0.create_compute_pipelines,
        instance_v1_0.enumerate_physical_devices,
    ));
    device_v1_0.create_graphics_pipelines = noted_graphics;
    device_v1_0.create_compute_pipelines = noted_compute;
    instance_v1_0.enumerate_physical_devices = counted_enumeration;
    let instance = ash::Instance::from_parts_1_3(
        host.instance.handle(),
        instance_v1_0,
        host.instance.fp_v1_1().clone(),
        host.instance.fp_v1_3().clone(),
    );
    let device = ash::Device::from_parts_1_3(
        host.device.handle(),
        device_v1_0,
        host.device.fp_v1_1().clone(),
        host.device.fp_v1_2().clone(),
        host.device.fp_v1_3().clone(),
    );
    (instance, device)
}

/// The pipeline cache an engine's context uses: by default illum's own, never written to disk;
/// the engine's `VkPipelineCache`, through which every pipeline (the culling pass's compute
/// pipeline included) is created and which illum neither saves nor destroys; or a file. A whole
/// culled render enumerates physical devices once.
#[test]
fn the_pipeline_cache_is_the_engines_choice_and_devices_are_enumerated_once() {
    use illum::gpu::pipeline_cache::CacheOrigin;
    use illum::gpu::ExternalPipelineCache;

    let host = BareHost::new(vk::API_VERSION_1_3, true);
    let queue = std::sync::Arc::new(Mutex::new(
        // SAFETY: the family was created with one queue.
        unsafe { host.device.get_device_queue(host.queue_family, 0) },
    ));
    let toml = format!(
        "{}[[lights]]\ntype = \"directional\"\n",
        scattered::ground_toml(64, 48)
    );
    let mut culled = common::scene("external_cache", &toml);
    culled
        .lights
        .extend(scattered::scattered_lights(16, 3, true));
    // SAFETY: a live device; destroyed after every illum object.
    let host_cache = unsafe {
        host.device
            .create_pipeline_cache(&vk::PipelineCacheCreateInfo::default(), None)
    }
    .expect("a pipeline cache");
    let folder = tempfile::tempdir().expect("a temporary folder");
    let file = folder.path().join("illum.bin");
    let choices = [
        ExternalPipelineCache::None,
        ExternalPipelineCache::Host(host_cache),
        ExternalPipelineCache::File(file.clone()),
    ];
    for choice in choices {
        let (instance, device) = noting(&host);
        ENUMERATIONS.store(0, Ordering::SeqCst);
        CACHES_USED.lock().expect("not poisoned").clear();
        let external = ExternalContext {
            instance,
            device,
            queue: Some(std::sync::Arc::clone(&queue)),
            debug_utils: true,
            pipeline_cache: choice.clone(),
            ..host.external()
        };
        {
            // SAFETY: the bare host's live handles, dropped before the host is torn down.
            let context = unsafe { Context::from_external(external) }.expect("context");
            let mut renderer = illum::render::Renderer::new(&context).expect("renderer");
            renderer
                .render(&culled, OutputFormat::Rgba8)
                .expect("a culled headless render");
            let cache = renderer.pipeline_cache();
            match &choice {
                ExternalPipelineCache::None => {
                    assert_eq!(cache.origin(), &CacheOrigin::Off);
                    assert_eq!(cache.path(), None, "nothing is persisted");
                }
                ExternalPipelineCache::Host(_) => {
                    assert_eq!(cache.origin(), &CacheOrigin::Borrowed);
                    assert_eq!(cache.path(), None);
                }
                ExternalPipelineCache::File(path) => {
                    assert_eq!(cache.path(), Some(path.as_path()));
                }
            }
        }
        let used = CACHES_USED.lock().expect("not poisoned").clone();
        // The depth pre-pass, the culled lit pass and the culling pass.
        assert!(used.len() >= 3, "{choice:?}: {} pipelines", used.len());
        match &choice {
            ExternalPipelineCache::Host(cache) => {
                assert!(used.iter().all(|c| c == cache), "{choice:?}: {used:?}")
            }
            _ => assert!(
                used.iter()
                    .all(|&c| c != vk::PipelineCache::null() && c != host_cache),
                "{choice:?}: {used:?}"
            ),
        }
        assert_eq!(
            ENUMERATIONS.load(Ordering::SeqCst),
            1,
            "{choice:?}: physical devices enumerated more than once"
        );
    }
    assert!(file.is_file(), "the File cache was saved");
    // The engine's cache is still the engine's to destroy.
    // SAFETY: no pipeline creation is in flight; illum's objects are gone.
    unsafe { host.device.destroy_pipeline_cache(host_cache, None) };
    let messages = host.finish();
    assert!(messages.is_empty(), "validation messages: {messages:#?}");
}
