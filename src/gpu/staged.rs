//! Static buffers (a mesh's vertices and indices) in device-local memory, filled through a
//! staging copy ([`StagedUploads`]), for devices where device-local memory is not host-visible
//! (a discrete GPU), where reading vertices over the bus every frame is the slow path.
//!
//! **Upload.** The bytes go through one host-visible staging buffer (at most
//! [`STAGING_BYTES`](super::texture::STAGING_BYTES)); when it fills, the recorded copies are
//! submitted on the device's queue and waited for (a one-slot `FrameRing`), and it is reused. The
//! last submission ends with a barrier that makes the copies visible to vertex-input reads; every
//! draw is submitted after the upload's fence, so nothing else orders them. Uploads happen when a
//! scene is prepared, never inside a frame.

use std::sync::Arc;

use ash::vk;

use super::buffer::{Buffer, BufferDesc};
use super::device::Device;
use super::frame_ring::FrameRing;
use super::memory::MemoryUse;
use super::texture::STAGING_BYTES;
use crate::{Error, Result};

/// Where a scene's static buffers (mesh vertices, surface attributes, indices) live.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum StaticMemory {
    /// Device-local memory through a staging copy where the device has device-local memory that
    /// the host cannot see (a discrete GPU) and illum has a queue; else host-visible memory
    /// written in place (unified memory: lavapipe, integrated GPUs, where that memory is
    /// device-local already).
    #[default]
    Auto,
    /// Host-visible memory, written in place.
    HostVisible,
    /// Device-local memory through a staging copy, whatever the device (on unified memory too:
    /// how the tests run the discrete GPU's path on lavapipe). Needs a queue.
    DeviceLocal,
}

/// One recorded copy: `size` bytes from the staging buffer's `from` to `to`'s start plus `at`.
struct Copy {
    to: vk::Buffer,
    from: u64,
    at: u64,
    size: u64,
}

/// Copies into device-local buffers through a staging buffer.
pub(crate) struct StagedUploads {
    // Drop order: the ring (waiting for a pending upload) before the staging buffer it reads.
    ring: FrameRing<()>,
    staging: Buffer,
    used: u64,
    copies: Vec<Copy>,
    /// Bytes copied so far.
    pub(crate) bytes: u64,
    device: Arc<Device>,
}

impl StagedUploads {
    /// Uploads of about `bytes` in all (the staging buffer is no larger than needed); an error
    /// naming the missing queue where illum was lent none.
    pub(crate) fn new(device: &Arc<Device>, bytes: u64) -> Result<StagedUploads> {
        drop(device.queue().map_err(|_| {
            Error::InvalidUse {
                what: "StaticMemory::DeviceLocal".to_string(),
                message: "uploading meshes to device-local memory needs a queue: lend illum one \
                      (ExternalContext::queue), or keep StaticMemory::HostVisible"
                    .to_string(),
            }
        })?);
        Ok(StagedUploads {
            ring: FrameRing::new(device, 1, "mesh upload")?,
            staging: Buffer::new(
                device,
                &BufferDesc {
                    name: "mesh staging",
                    size: bytes.clamp(4, STAGING_BYTES),
                    usage: vk::BufferUsageFlags::TRANSFER_SRC,
                    location: MemoryUse::Upload,
                },
            )?,
            used: 0,
            copies: Vec::new(),
            bytes: 0,
            device: Arc::clone(device),
        })
    }

    /// A device-local buffer for `usage` holding `bytes`, its copies recorded (submitted when the
    /// staging buffer fills, and by [`StagedUploads::finish`]).
    pub(crate) fn buffer(
        &mut self,
        name: &str,
        usage: vk::BufferUsageFlags,
        bytes: &[u8],
    ) -> Result<Buffer> {
        let buffer = Buffer::new(
            &self.device,
            &BufferDesc {
                name,
                size: bytes.len() as u64,
                usage: usage | vk::BufferUsageFlags::TRANSFER_DST,
                location: MemoryUse::DeviceLocal,
            },
        )?;
        let capacity = self.staging.size();
        let mut at = 0u64;
        for chunk in bytes.chunks(capacity as usize) {
            let size = chunk.len() as u64;
            if capacity - self.used < size {
                self.flush()?;
            }
            self.staging.write_at(self.used, chunk)?;
            self.copies.push(Copy {
                to: buffer.raw(),
                from: self.used,
                at,
                size,
            });
            // Copy regions need no alignment; keep each start on 4 bytes all the same.
            self.used += size.next_multiple_of(4).min(capacity);
            at += size;
        }
        self.bytes += bytes.len() as u64;
        Ok(buffer)
    }

    /// Submits every recorded copy and waits for it.
    pub(crate) fn finish(mut self) -> Result<u64> {
        self.flush()?;
        Ok(self.bytes)
    }

    fn flush(&mut self) -> Result<()> {
        if self.copies.is_empty() {
            return Ok(());
        }
        let copies = std::mem::take(&mut self.copies);
        let (device, staging) = (&self.device, self.staging.raw());
        self.ring.run(|cmd| record(device, cmd, staging, &copies))?;
        self.used = 0;
        Ok(())
    }
}

/// The copies, then one barrier that makes them visible to vertex and index fetches.
fn record(device: &Device, cmd: vk::CommandBuffer, staging: vk::Buffer, copies: &[Copy]) {
    let to_vertex_input = vk::MemoryBarrier::default()
        .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
        .dst_access_mask(vk::AccessFlags::VERTEX_ATTRIBUTE_READ | vk::AccessFlags::INDEX_READ);
    // SAFETY: cmd is recording outside a render pass; the staging buffer and every destination
    // are live until the submission's fence has been waited (`flush` waits).
    unsafe {
        for c in copies {
            let region = vk::BufferCopy {
                src_offset: c.from,
                dst_offset: c.at,
                size: c.size,
            };
            device.raw.cmd_copy_buffer(cmd, staging, c.to, &[region]);
        }
        device.raw.cmd_pipeline_barrier(
            cmd,
            vk::PipelineStageFlags::TRANSFER,
            vk::PipelineStageFlags::VERTEX_INPUT,
            vk::DependencyFlags::empty(),
            &[to_vertex_input],
            &[],
            &[],
        );
    }
}
