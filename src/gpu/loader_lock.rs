//! A process-wide lock around the Vulkan loader's list of logical devices, which the loader itself
//! does not lock consistently.
//!
//! **The loader's bug.** The loader keeps one list of instances for the whole process, each with
//! its drivers' logical devices. `vkCreateDevice` adds a device to that list and `vkDestroyDevice`
//! has the driver free its `VkDevice`, then clears and frees the loader's entry for it; both run
//! under the loader's `loader_lock` only. Calls that look a device up in the list
//! (`loader_get_icd_and_device`) walk every instance's devices under another mutex,
//! `loader_global_instance_list_lock`, and read each entry's driver `VkDevice`. Among them:
//! `vkSetDebugUtilsObjectNameEXT` and the other debug-utils and debug-marker name and tag calls,
//! `vkCreateSwapchainKHR`, and `vkGetDeviceProcAddr` for a name outside the loader's own table.
//! So a lookup on one thread while another thread destroys a device of a newer instance reads
//! freed memory: valgrind reports an invalid 8-byte read 0 bytes inside lavapipe's freed 40,752-byte
//! `VkDevice`, from `vkSetDebugUtilsObjectNameEXT`, freed by `vkDestroyDevice` on the other thread.
//! Once the allocator has reused that memory, the read gives a wild pointer, which the loader then
//! dereferences: a SIGSEGV that comes rarely and at random. This is the crash seen once in
//! `tests/bench.rs` (issue 13), whose tests each create and destroy their own instance and device
//! while the others name their objects. Seen in Vulkan-Loader 1.3.239 (Debian 12), and reported
//! upstream for 1.4.341 as KhronosGroup/Vulkan-Loader#2018. A separate instance per thread does
//! not avoid it: the list is process-wide.
//!
//! **What illum does.** It creates and destroys its devices holding [`exclusive`], and makes the
//! calls that walk the list (object names, swapchain creation, device-level function lookups)
//! holding [`shared`]. Lookups still run concurrently with one another.
//!
//! **What an engine does.** An engine that creates or destroys Vulkan devices while illum works on
//! another thread of the same process holds [`exclusive`] around its own `vkCreateDevice` and
//! `vkDestroyDevice` (as `examples/embed.rs` does); its own name, tag and swapchain calls on other
//! threads are safe from illum's device changes only if it holds [`shared`] around them.
//!
//! **Lifetime.** The lock is a static: it lives as long as the process. Neither guard may be held
//! while taking the other on the same thread (the lock is not reentrant); illum takes each around
//! single Vulkan calls only.

use std::sync::{RwLock, RwLockReadGuard, RwLockWriteGuard};

static DEVICE_LIST: RwLock<()> = RwLock::new(());

/// Held while a device is created or destroyed: no lookup runs in the meantime.
///
/// A poisoned lock (a thread panicked holding it) is taken anyway: it guards no data of its own.
pub fn exclusive() -> RwLockWriteGuard<'static, ()> {
    DEVICE_LIST
        .write()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Held around a call that makes the loader look a device up: no device is created or destroyed
/// in the meantime.
pub fn shared() -> RwLockReadGuard<'static, ()> {
    DEVICE_LIST
        .read()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicBool, Ordering};

    #[test]
    fn lookups_share_and_device_changes_exclude_them() {
        let first = shared();
        // Another lookup runs alongside.
        let second = DEVICE_LIST.try_read();
        assert!(second.is_ok(), "a second lookup waited for the first");
        drop(second);
        // A device change waits for every lookup.
        assert!(
            DEVICE_LIST.try_write().is_err(),
            "a device change ran during a lookup"
        );
        drop(first);
        let change = exclusive();
        assert!(
            DEVICE_LIST.try_read().is_err(),
            "a lookup ran during a device change"
        );
        drop(change);
        // And a lookup taken on another thread waits for the change to end.
        let change = exclusive();
        let looked_up = AtomicBool::new(false);
        std::thread::scope(|s| {
            let lookup = s.spawn(|| {
                let _guard = shared();
                looked_up.store(true, Ordering::SeqCst);
            });
            std::thread::sleep(std::time::Duration::from_millis(50));
            assert!(!looked_up.load(Ordering::SeqCst), "the lookup did not wait");
            drop(change);
            lookup.join().expect("lookup thread");
        });
        assert!(looked_up.load(Ordering::SeqCst));
    }
}
