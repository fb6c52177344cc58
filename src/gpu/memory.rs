//! Device memory through an allocator the host may lend: the [`DeviceAllocator`] trait
//! (allocate, map, free), and [`GpuAllocator`], gpu-allocator's `Allocator` behind it (what illum
//! uses on its own devices, and what an engine already on gpu-allocator lends).
//!
//! **Contract.** illum asks for memory for one buffer or image at a time, binds it at the block's
//! offset, and frees it only after the GPU is done with the object (its frame rule, or a fence).
//! For [`MemoryUse::Upload`] and [`MemoryUse::Readback`] it calls [`DeviceAllocator::map`] once
//! and keeps the pointer until it frees the block; it writes (or reads) only the block's bytes,
//! from one thread at a time, and relies on host-coherent memory (no flush or invalidate calls).

use std::collections::HashMap;
use std::ptr::NonNull;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme, Allocator};
use gpu_allocator::MemoryLocation;

/// What a block of memory is for, which decides the memory type an allocator picks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MemoryUse {
    /// Read (and written) by the GPU only: attachments, textures, mesh buffers uploaded through
    /// a staging copy. `DEVICE_LOCAL`.
    DeviceLocal,
    /// Written by the host, read by the GPU (uniforms, staging, meshes on unified memory):
    /// `HOST_VISIBLE | HOST_COHERENT`, `DEVICE_LOCAL` too where the device has such a type.
    Upload,
    /// Written by the GPU, read by the host (image readback): `HOST_VISIBLE | HOST_COHERENT`,
    /// `HOST_CACHED` where available.
    Readback,
}

/// One allocation request: a buffer's or image's requirements.
#[derive(Debug, Clone, Copy)]
pub struct MemoryRequest<'a> {
    /// A name for the resource, for the allocator's reports.
    pub name: &'a str,
    /// What `vkGet{Buffer,Image}MemoryRequirements` said.
    pub requirements: vk::MemoryRequirements,
    /// What the memory is for.
    pub usage: MemoryUse,
    /// A buffer or a linear image (`true`), or an optimally tiled image (`false`): allocators
    /// that share pages between the two honour `bufferImageGranularity` with it.
    pub linear: bool,
}

/// A block the allocator gave: illum binds `memory` at `offset` and returns the block, whole,
/// to [`DeviceAllocator::free`].
#[derive(Debug)]
pub struct MemoryBlock {
    /// The `VkDeviceMemory` the block lies in.
    pub memory: vk::DeviceMemory,
    /// The block's offset in `memory` (aligned as the requirements ask).
    pub offset: vk::DeviceSize,
    /// The block's size, at least the requirements' size.
    pub size: vk::DeviceSize,
    /// The memory type's property flags, for reports.
    pub properties: vk::MemoryPropertyFlags,
    /// The allocator's own identifier of the block (illum never reads it).
    pub tag: u64,
}

/// Memory for illum's buffers and images, lent by the host
/// ([`ExternalContext::allocator`](super::ExternalContext::allocator)) or made by illum. Called
/// from any thread (behind `&self`).
pub trait DeviceAllocator: Send + Sync {
    /// A block satisfying `request`, or the allocator's reason for refusing.
    fn allocate(
        &self,
        request: &MemoryRequest<'_>,
    ) -> Result<MemoryBlock, Box<dyn std::error::Error + Send + Sync>>;

    /// The host address of `block`'s first byte, valid until `block` is freed: for blocks of
    /// [`MemoryUse::Upload`] and [`MemoryUse::Readback`] only, whose memory is host-coherent.
    fn map(
        &self,
        block: &MemoryBlock,
    ) -> Result<NonNull<u8>, Box<dyn std::error::Error + Send + Sync>>;

    /// Returns `block` (the GPU is done with the resource bound to it).
    fn free(&self, block: MemoryBlock);
}

/// gpu-allocator's `Allocator` as a [`DeviceAllocator`]: what illum allocates from on its own
/// devices, and how an engine already on gpu-allocator lends its `Allocator`.
pub struct GpuAllocator {
    allocator: Arc<Mutex<Allocator>>,
    // The allocations handed out, by tag: gpu-allocator frees by `Allocation`.
    live: Mutex<HashMap<u64, Allocation>>,
    next: AtomicU64,
}

impl std::fmt::Debug for GpuAllocator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuAllocator").finish_non_exhaustive()
    }
}

/// A lock whose holder panicked is still consistent for these maps and the allocator.
fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    mutex
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

impl GpuAllocator {
    /// `allocator` behind the trait (shared: the engine may keep allocating from it).
    pub fn new(allocator: Arc<Mutex<Allocator>>) -> GpuAllocator {
        GpuAllocator {
            allocator,
            live: Mutex::new(HashMap::new()),
            next: AtomicU64::new(1),
        }
    }
}

impl DeviceAllocator for GpuAllocator {
    fn allocate(
        &self,
        request: &MemoryRequest<'_>,
    ) -> Result<MemoryBlock, Box<dyn std::error::Error + Send + Sync>> {
        let location = match request.usage {
            MemoryUse::DeviceLocal => MemoryLocation::GpuOnly,
            MemoryUse::Upload => MemoryLocation::CpuToGpu,
            MemoryUse::Readback => MemoryLocation::GpuToCpu,
        };
        let allocation = lock(&self.allocator).allocate(&AllocationCreateDesc {
            name: request.name,
            requirements: request.requirements,
            location,
            linear: request.linear,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        })?;
        // SAFETY: the block's memory stays allocated until `free` takes it back.
        let block = MemoryBlock {
            memory: unsafe { allocation.memory() },
            offset: allocation.offset(),
            size: allocation.size(),
            properties: allocation.memory_properties(),
            tag: self.next.fetch_add(1, Ordering::Relaxed),
        };
        lock(&self.live).insert(block.tag, allocation);
        Ok(block)
    }

    fn map(
        &self,
        block: &MemoryBlock,
    ) -> Result<NonNull<u8>, Box<dyn std::error::Error + Send + Sync>> {
        lock(&self.live)
            .get(&block.tag)
            .and_then(Allocation::mapped_ptr)
            .map(NonNull::cast)
            .ok_or_else(|| {
                "the block is not host-visible (gpu-allocator maps CpuToGpu and GpuToCpu)".into()
            })
    }

    fn free(&self, block: MemoryBlock) {
        if let Some(allocation) = lock(&self.live).remove(&block.tag) {
            // A failed free leaks a sub-allocation; nothing better can be done for the caller.
            let _ = lock(&self.allocator).free(allocation);
        }
    }
}

/// A block bound to one of illum's buffers or images, with its host address where mapped.
pub(crate) struct BoundMemory {
    pub(crate) block: MemoryBlock,
    mapped: Option<NonNull<u8>>,
}

// SAFETY: `mapped` points into memory the allocator keeps mapped until the block is freed, and the
// owning buffer is the only one that reads or writes through it (behind `&mut self` for writes).
unsafe impl Send for BoundMemory {}
// SAFETY: as above; shared access only reads.
unsafe impl Sync for BoundMemory {}

impl BoundMemory {
    pub(crate) fn new(block: MemoryBlock, mapped: Option<NonNull<u8>>) -> BoundMemory {
        BoundMemory { block, mapped }
    }

    /// The mapped bytes (the block's size).
    pub(crate) fn bytes(&self) -> Option<&[u8]> {
        // SAFETY: the mapping covers the block's `size` bytes and lives as long as the block;
        // `&self` keeps writers out.
        self.mapped
            .map(|p| unsafe { std::slice::from_raw_parts(p.as_ptr(), self.block.size as usize) })
    }

    /// The mapped bytes, writable.
    pub(crate) fn bytes_mut(&mut self) -> Option<&mut [u8]> {
        // SAFETY: as above; `&mut self` makes this the only access.
        self.mapped.map(|p| unsafe {
            std::slice::from_raw_parts_mut(p.as_ptr(), self.block.size as usize)
        })
    }
}
