//! Frames in flight: a ring of command buffers and fences, one per slot, each slot holding the
//! prepared scene it last submitted until its fence is waited. `reclaim` waits for the oldest slot
//! only when every slot is busy, so the host prepares and encodes frame N+1.. while the device still
//! renders frame N; memory is bounded by the slot count.

use std::sync::Arc;

use ash::vk;

use super::{FramePixels, PreparedScene, RenderedImage, Renderer};
use crate::gpu::command::{self, CommandPool, Fence};
use crate::gpu::device::Device;
use crate::gpu::Context;
use crate::{Error, Result};

struct Slot<T> {
    cmd: vk::CommandBuffer,
    fence: Fence,
    pending: Option<(T, PreparedScene)>,
}

/// Submits prepared scenes without waiting for them, up to `frames_in_flight` at once, and hands
/// back each finished frame's image with the caller's tag, in submission order.
pub struct FrameQueue<T> {
    // Drop order: slots (waited in Drop), their pool, then the renderer and its caches.
    slots: Vec<Slot<T>>,
    _commands: CommandPool,
    next: usize,
    renderer: Renderer,
    device: Arc<Device>,
}

impl<T> std::fmt::Debug for FrameQueue<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FrameQueue")
            .field("frames_in_flight", &self.slots.len())
            .finish_non_exhaustive()
    }
}

impl<T> FrameQueue<T> {
    /// A queue with `frames_in_flight` slots (at least 1) on `context`'s device.
    pub fn new(context: &Context, frames_in_flight: usize) -> Result<FrameQueue<T>> {
        let device = Arc::clone(&context.device);
        let renderer = Renderer::new(context)?;
        let commands = CommandPool::new(&device, "frame queue command pool")?;
        let slots = (0..frames_in_flight.max(1))
            .map(|i| {
                Ok(Slot {
                    cmd: commands.allocate(&format!("frame slot {i} commands"))?,
                    fence: Fence::new(&device, &format!("frame slot {i} fence"))?,
                    pending: None,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(FrameQueue {
            slots,
            _commands: commands,
            next: 0,
            renderer,
            device,
        })
    }

    /// The renderer whose pipelines and meshes the queue's frames share: prepare scenes with it.
    pub fn renderer(&mut self) -> &mut Renderer {
        &mut self.renderer
    }

    /// Frames submitted and not yet reclaimed.
    pub fn in_flight(&self) -> usize {
        self.slots.iter().filter(|s| s.pending.is_some()).count()
    }

    /// If the next slot is busy (every slot is), waits for its frame and returns it; else `None`.
    pub fn reclaim(&mut self) -> Result<Option<(T, RenderedImage)>> {
        self.reclaim_with(|_, width, height, pixels| RenderedImage {
            width,
            height,
            rgba: pixels.to_linear(),
        })
    }

    /// [`FrameQueue::reclaim`], handing the frame's tag, size and pixels to `f` where they lie in
    /// mapped memory (for example to quantise or encode them without an intermediate copy).
    pub fn reclaim_with<R>(
        &mut self,
        f: impl FnOnce(&T, u32, u32, FramePixels<'_>) -> R,
    ) -> Result<Option<(T, R)>> {
        let slot = &mut self.slots[self.next];
        let Some((tag, prepared)) = slot.pending.take() else {
            return Ok(None);
        };
        slot.fence.wait_and_reset()?;
        let (width, height) = prepared.extent();
        let result = prepared.with_pixels(0, |pixels| f(&tag, width, height, pixels))?;
        Ok(Some((tag, result)))
    }

    /// Records and submits `prepared` (with readback) in the next slot, which must be free (call
    /// [`FrameQueue::reclaim`] first).
    pub fn submit(&mut self, prepared: PreparedScene, tag: T) -> Result<()> {
        let slot = &mut self.slots[self.next];
        if slot.pending.is_some() {
            return Err(Error::Internal(
                "FrameQueue::submit on a busy slot: reclaim first",
            ));
        }
        command::begin(&self.device, slot.cmd)?;
        prepared.record(&self.device, &self.renderer.layout, slot.cmd, true);
        command::end(&self.device, slot.cmd)?;
        slot.fence.submit(slot.cmd)?;
        slot.pending = Some((tag, prepared));
        self.next = (self.next + 1) % self.slots.len();
        Ok(())
    }

    /// Waits for every frame in flight and returns them in submission order.
    pub fn drain(&mut self) -> Result<Vec<(T, RenderedImage)>> {
        self.drain_with(|_, width, height, pixels| RenderedImage {
            width,
            height,
            rgba: pixels.to_linear(),
        })
    }

    /// [`FrameQueue::drain`] through `f`, as [`FrameQueue::reclaim_with`].
    pub fn drain_with<R>(
        &mut self,
        mut f: impl FnMut(&T, u32, u32, FramePixels<'_>) -> R,
    ) -> Result<Vec<(T, R)>> {
        let mut done = Vec::new();
        for _ in 0..self.slots.len() {
            if let Some(frame) = self.reclaim_with(&mut f)? {
                done.push(frame);
            }
            self.next = (self.next + 1) % self.slots.len();
        }
        Ok(done)
    }
}

impl<T> Drop for FrameQueue<T> {
    fn drop(&mut self) {
        // A prepared scene may be freed only after its submission completed.
        for slot in &mut self.slots {
            if let Some(pending) = slot.pending.take() {
                let _ = slot.fence.wait_and_reset();
                drop(pending);
            }
        }
    }
}
