//! The validation oracle: a debug-utils messenger callback that counts validation errors and warnings
//! and keeps their text. Tests assert the count is zero after everything, device included, is
//! destroyed, so leaked objects (reported at `vkDestroyDevice`) fail them too.

use std::ffi::{c_void, CStr};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

use ash::vk;

/// Messages are kept up to this count; the counters keep counting past it.
const KEPT_MESSAGES: usize = 64;

/// Validation messages seen by an instance. Shared (`Arc`) so it outlives the instance it watches.
#[derive(Debug, Default)]
pub struct ValidationMessages {
    errors: AtomicUsize,
    warnings: AtomicUsize,
    texts: Mutex<Vec<String>>,
    instance_destroyed: AtomicBool,
}

impl ValidationMessages {
    /// Errors reported so far.
    pub fn errors(&self) -> usize {
        self.errors.load(Ordering::SeqCst)
    }

    /// Warnings reported so far (synchronisation hazards are reported as errors).
    pub fn warnings(&self) -> usize {
        self.warnings.load(Ordering::SeqCst)
    }

    /// Errors plus warnings.
    pub fn count(&self) -> usize {
        self.errors() + self.warnings()
    }

    /// True once the instance (and so every device and object, which keep it alive) is destroyed.
    /// Tests check it: an object leaked together with its `Arc<Device>` would keep the device
    /// alive, and the layer's leak report at `vkDestroyDevice` would never run.
    pub fn instance_destroyed(&self) -> bool {
        self.instance_destroyed.load(Ordering::SeqCst)
    }

    pub(crate) fn mark_instance_destroyed(&self) {
        self.instance_destroyed.store(true, Ordering::SeqCst);
    }

    /// The first messages' text, for reports.
    pub fn texts(&self) -> Vec<String> {
        self.texts.lock().map(|t| t.clone()).unwrap_or_default()
    }

    fn record(&self, severity: vk::DebugUtilsMessageSeverityFlagsEXT, text: String) {
        if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
            self.errors.fetch_add(1, Ordering::SeqCst);
        } else {
            self.warnings.fetch_add(1, Ordering::SeqCst);
        }
        eprintln!("[vulkan validation] {text}");
        if let Ok(mut texts) = self.texts.lock() {
            if texts.len() < KEPT_MESSAGES {
                texts.push(text);
            }
        }
    }
}

/// Severities the messenger is created for: those that count as failures.
pub(crate) fn counted_severities() -> vk::DebugUtilsMessageSeverityFlagsEXT {
    vk::DebugUtilsMessageSeverityFlagsEXT::ERROR | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
}

/// # Safety
/// Called by the validation layer with `user_data` pointing at the `ValidationMessages` that the
/// owning instance keeps alive for as long as the messenger exists.
pub(crate) unsafe extern "system" fn messenger_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user_data: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the layer passes a valid callback-data pointer for the duration of the call.
    let text = match unsafe { data.as_ref() } {
        Some(data) if !data.p_message.is_null() => {
            // SAFETY: p_message is a NUL-terminated string owned by the layer during the call.
            unsafe { CStr::from_ptr(data.p_message) }
                .to_string_lossy()
                .into_owned()
        }
        _ => String::from("(no message text)"),
    };
    // SAFETY: user_data is the pointer registered at messenger creation (see the function's contract).
    if let Some(messages) = unsafe { (user_data as *const ValidationMessages).as_ref() } {
        messages.record(severity, text);
    }
    vk::FALSE
}
