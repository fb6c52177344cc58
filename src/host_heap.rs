//! The host heap a software driver allocates from, kept instead of handed back to the kernel.
//!
//! lavapipe executes a submission on its own queue thread, and for every draw it allocates the
//! draw module's vertex storage (a few MiB for a mesh of several thousand vertices: 3.3 MB for
//! glmark2's cat) and frees it when the draw is done. glibc serves that thread from a heap of its
//! own and, with its default thresholds, returns the freed top of that heap to the kernel
//! (`madvise(MADV_DONTNEED)`) after every draw, so the next frame page-faults the same memory back
//! in: about 800 minor faults and 1.5 ms of system time a frame for the cat, two thirds of a
//! 16×12 frame (`docs/performance.md`, "The fixed cost"). [`keep_freed_memory`] raises glibc's
//! thresholds so the freed memory stays in the heap for the next frame.
//!
//! The setting is process-wide, so the library never makes it on its own: the `illum` binary and
//! the benches call it first thing, and an engine that embeds illum on a software driver may.

/// Allocations up to this size come from glibc's heaps rather than from their own `mmap` (and
/// `munmap` when freed): glibc's ceiling for the setting on 64-bit targets.
pub const MMAP_THRESHOLD: usize = 32 << 20;

/// Free memory at the top of a heap that glibc keeps rather than returns to the kernel.
pub const TRIM_THRESHOLD: usize = 128 << 20;

/// Keeps freed host memory in the process's heaps (glibc `mallopt`: [`MMAP_THRESHOLD`] and
/// [`TRIM_THRESHOLD`]), so a driver that allocates and frees the same buffers every frame does not
/// fault them in again every frame. Call it once, at start-up, before the hot loop; it changes
/// the allocator of the whole process. Returns whether the setting was applied: `false` where the
/// C library is not glibc (nothing is changed there).
pub fn keep_freed_memory() -> bool {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // The thresholds are ints in glibc's interface; both constants fit.
        const _: () = assert!(TRIM_THRESHOLD <= i32::MAX as usize);
        const _: () = assert!(MMAP_THRESHOLD <= TRIM_THRESHOLD);
        // SAFETY: `mallopt` only sets glibc's allocator parameters, under glibc's own arena lock;
        // it touches no memory of ours and is safe to call from any thread at any time.
        unsafe {
            libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD as libc::c_int) == 1
                && libc::mallopt(libc::M_TRIM_THRESHOLD, TRIM_THRESHOLD as libc::c_int) == 1
        }
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        false
    }
}
