//! A ring of frames in flight (Granite's model): N slots, each with a primary command buffer from
//! one pool the ring owns, a fence, and a deletion queue of values the slot's submission uses
//! (a prepared scene, an `Arc` of one, a tag, a capture buffer). Every submit-and-wait in illum
//! goes through one: the renderer's one-frame-at-a-time draws and row reads (one slot), the
//! pipelined bench, `FrameQueue`, the viewer's frames and the standalone culling pass.
//!
//! **Use.** [`FrameRing::begin`] takes the next slot (waiting for its fence only if that slot is
//! still pending, and dropping what it retained) and begins its command buffer; the [`Frame`] it
//! returns records into [`Frame::cmd`], keeps values alive with [`Frame::retain`] and is ended and
//! submitted with the slot's fence by [`Frame::submit`] (or, for the viewer,
//! `Frame::submit_with_semaphores`), which advances the ring. [`FrameRing::reclaim`] waits for the
//! next slot and hands its values back instead of dropping them; [`FrameRing::wait_idle`] waits
//! for every pending slot and hands back their values, oldest first.
//!
//! **Lifetime.** A retained value enters a slot only once its submission is queued (a frame that
//! is dropped unsubmitted, or whose submission fails, drops its values: the GPU never saw them),
//! and leaves the slot only after the slot's fence was waited: through `begin`, `reclaim`,
//! `wait_idle`, or the ring's `Drop`, which waits for every pending slot before anything is freed
//! (a failed wait there, a lost device, leaves nothing better to do than to go on destroying). A
//! failed wait elsewhere leaves the slot pending with its values. Field order is drop order: the
//! slots (fences and what they retained) before the pool that owns the command buffers' memory.

use std::sync::Arc;

use ash::vk;

use super::command::{self, CommandPool, Fence};
use super::device::Device;
use crate::Result;

/// One slot: a command buffer, its fence, and what its pending submission uses.
struct Slot<T> {
    /// Values the submission uses, dropped or handed back once `fence` has signalled.
    retained: Vec<T>,
    fence: Fence,
    cmd: vk::CommandBuffer,
    /// Whether a submission signalling `fence` was queued and not yet waited.
    pending: bool,
}

/// N slots of command buffer, fence and retained values `T`, used round-robin.
pub(crate) struct FrameRing<T> {
    // Field order is drop order: the slots (waited in `Drop`), then the pool of their command
    // buffers, then the device reference.
    slots: Vec<Slot<T>>,
    next: usize,
    _pool: CommandPool,
    device: Arc<Device>,
}

impl<T> FrameRing<T> {
    /// A ring of `slots` slots (at least 1) on `device`'s graphics queue; its objects are named
    /// after `name` ("`name` command pool", "`name` frame `i` commands", "`name` frame `i` fence").
    pub(crate) fn new(device: &Arc<Device>, slots: usize, name: &str) -> Result<FrameRing<T>> {
        let pool = CommandPool::new(device, &format!("{name} command pool"))?;
        let slots = (0..slots.max(1))
            .map(|i| {
                Ok(Slot {
                    retained: Vec::new(),
                    fence: Fence::new(device, &format!("{name} frame {i} fence"))?,
                    cmd: pool.allocate(&format!("{name} frame {i} commands"))?,
                    pending: false,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(FrameRing {
            slots,
            next: 0,
            _pool: pool,
            device: Arc::clone(device),
        })
    }

    /// The number of slots.
    pub(crate) fn slot_count(&self) -> usize {
        self.slots.len()
    }

    /// The index of the slot the next [`FrameRing::begin`] records into (for per-slot objects the
    /// caller keeps, such as the viewer's acquire semaphores).
    #[cfg(feature = "viewer")]
    pub(crate) fn next_slot(&self) -> usize {
        self.next
    }

    /// Whether the next slot's submission is still pending (every slot is busy).
    pub(crate) fn next_pending(&self) -> bool {
        self.slots[self.next].pending
    }

    /// Submissions queued and not yet waited.
    pub(crate) fn in_flight(&self) -> usize {
        self.slots.iter().filter(|s| s.pending).count()
    }

    /// If the next slot is pending, waits for its fence and hands back what it retained; `None`
    /// when it was free. The ring does not advance.
    pub(crate) fn reclaim(&mut self) -> Result<Option<Vec<T>>> {
        let slot = &mut self.slots[self.next];
        if !slot.pending {
            return Ok(None);
        }
        slot.wait()?;
        Ok(Some(std::mem::take(&mut slot.retained)))
    }

    /// Takes the next slot: waits for it if pending (dropping what it retained), then begins its
    /// command buffer. Submit the returned frame to queue it; dropped unsubmitted, it ends the
    /// command buffer and queues nothing.
    pub(crate) fn begin(&mut self) -> Result<Frame<'_, T>> {
        drop(self.reclaim()?);
        command::begin(&self.device, self.slots[self.next].cmd)?;
        Ok(Frame {
            ring: self,
            retained: Vec::new(),
            recording: true,
        })
    }

    /// One frame at a time: records `record` into the next slot's command buffer, submits it and
    /// waits for every pending slot (so for this frame too), dropping what they retained.
    pub(crate) fn run(&mut self, record: impl FnOnce(vk::CommandBuffer)) -> Result<()> {
        let frame = self.begin()?;
        record(frame.cmd());
        frame.submit()?;
        self.wait_idle().map(drop)
    }

    /// Waits for every pending slot and hands back what they retained, oldest submission first.
    /// The ring does not advance.
    pub(crate) fn wait_idle(&mut self) -> Result<Vec<T>> {
        let count = self.slots.len();
        let mut done = Vec::new();
        for offset in 0..count {
            let slot = &mut self.slots[(self.next + offset) % count];
            if slot.pending {
                slot.wait()?;
                done.append(&mut slot.retained);
            }
        }
        Ok(done)
    }
}

impl<T> Slot<T> {
    /// Waits for the pending submission and marks the slot free; on failure it stays pending.
    fn wait(&mut self) -> Result<()> {
        self.fence.wait_and_reset()?;
        self.pending = false;
        Ok(())
    }
}

impl<T> Drop for FrameRing<T> {
    fn drop(&mut self) {
        // Nothing a submission uses may go while it runs: its command buffer (freed with the pool)
        // and its retained values. A failed wait (a lost device) leaves nothing better to do than
        // to go on destroying.
        for slot in &mut self.slots {
            if slot.pending {
                let _ = slot.wait();
            }
            slot.retained.clear();
        }
    }
}

/// The frame being recorded in a [`FrameRing`]'s next slot (from [`FrameRing::begin`]).
pub(crate) struct Frame<'a, T> {
    ring: &'a mut FrameRing<T>,
    /// Values to move into the slot once the submission is queued.
    retained: Vec<T>,
    /// Whether the command buffer is still recording (not yet ended).
    recording: bool,
}

impl<T> Frame<'_, T> {
    /// The slot's primary command buffer, recording.
    pub(crate) fn cmd(&self) -> vk::CommandBuffer {
        self.ring.slots[self.ring.next].cmd
    }

    /// Keeps `value` alive until this frame's fence has signalled (it is then dropped, or handed
    /// back by [`FrameRing::reclaim`] or [`FrameRing::wait_idle`]).
    pub(crate) fn retain(&mut self, value: T) {
        self.retained.push(value);
    }

    /// Ends the command buffer and submits it to the graphics queue with the slot's fence; the
    /// ring moves on to its next slot.
    pub(crate) fn submit(self) -> Result<()> {
        self.finish(|fence, cmd| fence.submit(cmd))
    }

    /// [`Frame::submit`], first waiting for each semaphore of `waits` at its stage and signalling
    /// `signals` when done (the viewer's acquire and present semaphores).
    #[cfg(feature = "viewer")]
    pub(crate) fn submit_with_semaphores(
        self,
        waits: &[(vk::Semaphore, vk::PipelineStageFlags)],
        signals: &[vk::Semaphore],
    ) -> Result<()> {
        self.finish(|fence, cmd| fence.submit_with_semaphores(cmd, waits, signals))
    }

    fn finish(
        mut self,
        submit: impl FnOnce(&Fence, vk::CommandBuffer) -> Result<()>,
    ) -> Result<()> {
        self.recording = false;
        let ring = &mut *self.ring;
        let slot = &mut ring.slots[ring.next];
        command::end(&ring.device, slot.cmd)?;
        submit(&slot.fence, slot.cmd)?;
        // Queued: from here on only a wait for the fence lets the values go.
        slot.pending = true;
        slot.retained.append(&mut self.retained);
        ring.next = (ring.next + 1) % ring.slots.len();
        Ok(())
    }
}

impl<T> Drop for Frame<'_, T> {
    fn drop(&mut self) {
        // Unsubmitted: end the recording so that the slot's next `begin` (an implicit reset, the
        // pool allows it) finds the command buffer executable. Nothing was queued, so the values
        // in `retained` may go now. A failed end leaves it invalid, which `begin` also resets.
        if self.recording {
            let _ = command::end(&self.ring.device, self.cmd());
        }
    }
}
