//! Buffers with their memory. A `Buffer` owns its `VkBuffer` and allocation and frees both on drop;
//! callers keep it alive until the GPU work that uses it has signalled its fence.

use std::sync::Arc;

use super::memory::{BoundMemory, MemoryUse};
use ash::vk;

use super::device::Device;
use crate::error::vk_err;
use crate::{Error, Result};

/// What a buffer is for and where it lives.
#[derive(Debug, Clone)]
pub(crate) struct BufferDesc<'a> {
    pub(crate) name: &'a str,
    pub(crate) size: vk::DeviceSize,
    pub(crate) usage: vk::BufferUsageFlags,
    pub(crate) location: MemoryUse,
}

impl<'a> BufferDesc<'a> {
    /// Host-written, GPU-read data (uniforms, meshes), persistently mapped.
    pub(crate) fn upload(name: &'a str, size: vk::DeviceSize, usage: vk::BufferUsageFlags) -> Self {
        BufferDesc {
            name,
            size,
            usage,
            location: MemoryUse::Upload,
        }
    }

    /// GPU-written, host-read data (image readback), persistently mapped.
    pub(crate) fn readback(name: &'a str, size: vk::DeviceSize) -> Self {
        BufferDesc {
            name,
            size,
            usage: vk::BufferUsageFlags::TRANSFER_DST,
            location: MemoryUse::Readback,
        }
    }
}

pub(crate) struct Buffer {
    device: Arc<Device>,
    raw: vk::Buffer,
    allocation: Option<BoundMemory>,
    size: vk::DeviceSize,
}

impl Buffer {
    pub(crate) fn new(device: &Arc<Device>, desc: &BufferDesc<'_>) -> Result<Buffer> {
        let info = vk::BufferCreateInfo::default()
            .size(desc.size.max(1))
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid create info; the buffer is destroyed in Drop.
        let raw =
            unsafe { device.raw.create_buffer(&info, None) }.map_err(vk_err("vkCreateBuffer"))?;
        let mut buffer = Buffer {
            device: Arc::clone(device),
            raw,
            allocation: None,
            size: desc.size,
        };
        // SAFETY: `raw` is a live buffer of this device.
        let requirements = unsafe { device.raw.get_buffer_memory_requirements(raw) };
        let allocation = device.allocate(desc.name, requirements, desc.location, true)?;
        // SAFETY: the allocation satisfies the buffer's requirements and is not bound elsewhere.
        unsafe {
            device
                .raw
                .bind_buffer_memory(raw, allocation.block.memory, allocation.block.offset)
        }
        .map_err(vk_err("vkBindBufferMemory"))?;
        buffer.allocation = Some(allocation);
        device.set_name(raw, desc.name);
        Ok(buffer)
    }

    /// The device the buffer lives on.
    pub(crate) fn device(&self) -> &Arc<Device> {
        &self.device
    }

    pub(crate) fn raw(&self) -> vk::Buffer {
        self.raw
    }

    pub(crate) fn size(&self) -> vk::DeviceSize {
        self.size
    }

    /// Copies `data` to the start of a host-visible buffer. Host writes before a queue submission are
    /// visible to it without a barrier (the memory is host-coherent).
    pub(crate) fn write<T: bytemuck::Pod>(&mut self, data: &[T]) -> Result<()> {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        let slice = self
            .allocation
            .as_mut()
            .and_then(BoundMemory::bytes_mut)
            .ok_or(Error::Internal(
                "write to a buffer that is not host-visible",
            ))?;
        let target = slice
            .get_mut(..bytes.len())
            .ok_or(Error::Internal("write of more data than the buffer holds"))?;
        target.copy_from_slice(bytes);
        Ok(())
    }

    /// Copies `bytes` into a host-visible buffer from byte `offset` on (see [`Buffer::write`]).
    pub(crate) fn write_at(&mut self, offset: u64, bytes: &[u8]) -> Result<()> {
        let slice = self
            .allocation
            .as_mut()
            .and_then(BoundMemory::bytes_mut)
            .ok_or(Error::Internal(
                "write to a buffer that is not host-visible",
            ))?;
        let start = usize::try_from(offset).map_err(|_| Error::Internal("offset past usize"))?;
        let target = start
            .checked_add(bytes.len())
            .and_then(|end| slice.get_mut(start..end))
            .ok_or(Error::Internal("write of more data than the buffer holds"))?;
        target.copy_from_slice(bytes);
        Ok(())
    }

    /// The mapped contents of a host-visible buffer, valid after the writing GPU work's fence has
    /// signalled and a transfer-to-host barrier was recorded.
    pub(crate) fn mapped(&self) -> Result<&[u8]> {
        self.allocation
            .as_ref()
            .and_then(BoundMemory::bytes)
            .map(|s| &s[..(self.size as usize).min(s.len())])
            .ok_or(Error::Internal("read of a buffer that is not host-visible"))
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees the GPU no longer uses the buffer (its fence has signalled).
        unsafe { self.device.raw.destroy_buffer(self.raw, None) };
        if let Some(allocation) = self.allocation.take() {
            self.device.free(allocation);
        }
    }
}
