//! The Vulkan instance: loader, optional `VK_LAYER_KHRONOS_validation` with synchronisation validation,
//! and the debug-utils messenger that feeds [`ValidationMessages`]. Destroyed after every device
//! (devices hold an `Arc` to it); the messenger is destroyed just before the instance. An engine's
//! instance ([`Instance::external`]) is only borrowed: illum creates no messenger on it and never
//! destroys it.

use std::ffi::{c_char, CStr};
use std::sync::Arc;

use ash::vk;

use super::debug::{counted_severities, messenger_callback, ValidationMessages};
use crate::error::vk_err;
use crate::{Error, Result};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// The instance and what hangs off it. Shared by devices.
pub(crate) struct Instance {
    // Keeps libvulkan loaded for as long as the instance's function pointers are used; the viewer
    // makes its surface with it.
    #[cfg_attr(not(feature = "viewer"), allow(dead_code))]
    pub(crate) entry: ash::Entry,
    pub(crate) raw: ash::Instance,
    pub(crate) debug_utils: Option<ash::ext::debug_utils::Instance>,
    messenger: vk::DebugUtilsMessengerEXT,
    // Boxed behind an Arc so its address is stable for the callback's user-data pointer.
    messages: Arc<ValidationMessages>,
    pub(crate) validation: bool,
    // False for an engine's instance: Drop leaves it alone.
    owned: bool,
}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("validation", &self.validation)
            .finish_non_exhaustive()
    }
}

impl Instance {
    /// `extra` extensions are enabled besides debug utils (the viewer's surface extensions).
    pub(crate) fn new(validation: bool, extra: &[&CStr]) -> Result<Arc<Instance>> {
        // SAFETY: loading libvulkan runs its initialisers; nothing else in illum is loading it concurrently.
        let entry = unsafe { ash::Entry::load() }?;

        // SAFETY: plain queries on a loaded entry.
        let layers = unsafe { entry.enumerate_instance_layer_properties() }
            .map_err(vk_err("vkEnumerateInstanceLayerProperties"))?;
        let has_validation = layers.iter().any(|l| {
            l.layer_name_as_c_str()
                .is_ok_and(|name| name == VALIDATION_LAYER)
        });
        if validation && !has_validation {
            return Err(Error::ValidationLayerMissing);
        }
        // SAFETY: as above.
        let extensions = unsafe { entry.enumerate_instance_extension_properties(None) }
            .map_err(vk_err("vkEnumerateInstanceExtensionProperties"))?;
        let has_debug_utils = extensions.iter().any(|e| {
            e.extension_name_as_c_str()
                .is_ok_and(|n| n == ash::ext::debug_utils::NAME)
        });

        let app = vk::ApplicationInfo::default()
            .application_name(c"illum")
            .engine_name(c"illum")
            .api_version(vk::API_VERSION_1_3);
        let layer_ptrs: Vec<*const c_char> = if validation {
            vec![VALIDATION_LAYER.as_ptr()]
        } else {
            Vec::new()
        };
        let extension_ptrs: Vec<*const c_char> = has_debug_utils
            .then_some(ash::ext::debug_utils::NAME)
            .into_iter()
            .chain(extra.iter().copied())
            .map(CStr::as_ptr)
            .collect();

        let messages = Arc::new(ValidationMessages::default());
        let mut messenger_info = messenger_create_info(&messages);
        let enabled_features = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut validation_features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enabled_features);

        let mut create_info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layer_ptrs)
            .enabled_extension_names(&extension_ptrs);
        if validation {
            create_info = create_info.push_next(&mut validation_features);
            if has_debug_utils {
                // Also catches messages from vkCreateInstance/vkDestroyInstance themselves.
                create_info = create_info.push_next(&mut messenger_info);
            }
        }
        // SAFETY: every pointer in create_info refers to locals that outlive the call.
        let raw = unsafe { entry.create_instance(&create_info, None) }
            .map_err(vk_err("vkCreateInstance"))?;

        let debug_utils =
            has_debug_utils.then(|| ash::ext::debug_utils::Instance::new(&entry, &raw));
        let mut instance = Instance {
            entry,
            raw,
            debug_utils,
            messenger: vk::DebugUtilsMessengerEXT::null(),
            messages,
            validation,
            owned: true,
        };
        if validation {
            if let Some(debug_utils) = &instance.debug_utils {
                let info = messenger_create_info(&instance.messages);
                // SAFETY: the callback's user data is `instance.messages`, which lives until after the
                // messenger is destroyed in Drop.
                instance.messenger =
                    unsafe { debug_utils.create_debug_utils_messenger(&info, None) }
                        .map_err(vk_err("vkCreateDebugUtilsMessengerEXT"))?;
            }
        }
        Ok(Arc::new(instance))
    }

    /// Wraps an engine's instance without taking ownership. `debug_utils` says whether the engine
    /// enabled `VK_EXT_debug_utils` (illum then names its objects); the engine's own messenger sees
    /// every validation message, so the counter here stays at zero.
    pub(crate) fn external(
        entry: ash::Entry,
        raw: ash::Instance,
        debug_utils: bool,
    ) -> Arc<Instance> {
        let debug_utils = debug_utils.then(|| ash::ext::debug_utils::Instance::new(&entry, &raw));
        Arc::new(Instance {
            entry,
            raw,
            debug_utils,
            messenger: vk::DebugUtilsMessengerEXT::null(),
            messages: Arc::new(ValidationMessages::default()),
            validation: false,
            owned: false,
        })
    }

    pub(crate) fn messages(&self) -> Arc<ValidationMessages> {
        Arc::clone(&self.messages)
    }
}

fn messenger_create_info(
    messages: &Arc<ValidationMessages>,
) -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(counted_severities())
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(messenger_callback))
        .user_data(Arc::as_ptr(messages) as *mut _)
}

impl Drop for Instance {
    fn drop(&mut self) {
        if !self.owned {
            // The engine's instance: illum's last object on it is gone, nothing else to do.
            self.messages.mark_instance_destroyed();
            return;
        }
        if let Some(debug_utils) = &self.debug_utils {
            if self.messenger != vk::DebugUtilsMessengerEXT::null() {
                // SAFETY: created from this instance; no device is left (devices hold an Arc to us).
                unsafe { debug_utils.destroy_debug_utils_messenger(self.messenger, None) };
            }
        }
        // SAFETY: every child object is gone: devices keep the instance alive until they are destroyed.
        unsafe { self.raw.destroy_instance(None) };
        self.messages.mark_instance_destroyed();
    }
}
