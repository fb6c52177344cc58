//! Frames in flight: a [`FrameRing`] whose slots each retain the caller's tag and the prepared
//! scene they last submitted until their fence is waited. `reclaim` waits for the oldest slot only
//! when every slot is busy, so the host prepares and encodes frame N+1.. while the device still
//! renders frame N; memory is bounded by the slot count. Dropping the queue waits for every frame
//! in flight before its scene is freed (the ring's `Drop`).

use super::{FramePixels, PreparedScene, RenderedImage, Renderer};
use crate::gpu::frame_ring::FrameRing;
use crate::gpu::Context;
use crate::output::aov::AovImages;
use crate::{Error, Result};

/// Submits prepared scenes without waiting for them, up to `frames_in_flight` at once, and hands
/// back each finished frame's image with the caller's tag, in submission order.
pub struct FrameQueue<T> {
    // Drop order: the ring (which waits for its slots before their scenes go), then the renderer
    // and its caches.
    ring: FrameRing<(T, PreparedScene)>,
    renderer: Renderer,
}

impl<T> std::fmt::Debug for FrameQueue<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FrameQueue")
            .field("frames_in_flight", &self.ring.slot_count())
            .finish_non_exhaustive()
    }
}

impl<T> FrameQueue<T> {
    /// A queue with `frames_in_flight` slots (at least 1) on `context`'s device.
    pub fn new(context: &Context, frames_in_flight: usize) -> Result<FrameQueue<T>> {
        let renderer = Renderer::new(context)?;
        let ring = FrameRing::new(&context.device, frames_in_flight, "frame queue")?;
        Ok(FrameQueue { ring, renderer })
    }

    /// The renderer whose pipelines and meshes the queue's frames share: prepare scenes with it.
    pub fn renderer(&mut self) -> &mut Renderer {
        &mut self.renderer
    }

    /// Frames submitted and not yet reclaimed.
    pub fn in_flight(&self) -> usize {
        self.ring.in_flight()
    }

    /// If the next slot is busy (every slot is), waits for its frame and returns it; else `None`.
    pub fn reclaim(&mut self) -> Result<Option<(T, RenderedImage)>> {
        self.reclaim_with(to_image)
    }

    /// [`FrameQueue::reclaim`], handing the frame's tag, size and pixels to `f` where they lie in
    /// mapped memory (for example to quantise or encode them without an intermediate copy).
    pub fn reclaim_with<R>(
        &mut self,
        f: impl FnOnce(&T, u32, u32, FramePixels<'_>) -> R,
    ) -> Result<Option<(T, R)>> {
        let Some(frame) = self.ring.reclaim()?.and_then(|mut done| done.pop()) else {
            return Ok(None);
        };
        finish(frame, f).map(Some)
    }

    /// [`FrameQueue::reclaim_with`], also handing `f` the frame's extra outputs (its scene's
    /// `image.outputs`; `None` for colour only).
    pub fn reclaim_with_outputs<R>(
        &mut self,
        f: impl FnOnce(&T, u32, u32, FramePixels<'_>, Option<AovImages>) -> R,
    ) -> Result<Option<(T, R)>> {
        let Some(frame) = self.ring.reclaim()?.and_then(|mut done| done.pop()) else {
            return Ok(None);
        };
        finish_with_outputs(frame, f).map(Some)
    }

    /// [`FrameQueue::drain_with`], with each frame's extra outputs as
    /// [`FrameQueue::reclaim_with_outputs`] gives them.
    pub fn drain_with_outputs<R>(
        &mut self,
        mut f: impl FnMut(&T, u32, u32, FramePixels<'_>, Option<AovImages>) -> R,
    ) -> Result<Vec<(T, R)>> {
        self.ring
            .wait_idle()?
            .into_iter()
            .map(|frame| finish_with_outputs(frame, &mut f))
            .collect()
    }

    /// Records and submits `prepared` (with readback) in the next slot, which must be free (call
    /// [`FrameQueue::reclaim`] first).
    pub fn submit(&mut self, prepared: PreparedScene, tag: T) -> Result<()> {
        if self.ring.next_pending() {
            return Err(Error::Internal(
                "FrameQueue::submit on a busy slot: reclaim first",
            ));
        }
        let mut frame = self.ring.begin()?;
        let renderer = &self.renderer;
        prepared.record(&renderer.device, &renderer.layout, frame.cmd(), true);
        frame.retain((tag, prepared));
        frame.submit()
    }

    /// Waits for every frame in flight and returns them in submission order.
    pub fn drain(&mut self) -> Result<Vec<(T, RenderedImage)>> {
        self.drain_with(to_image)
    }

    /// [`FrameQueue::drain`] through `f`, as [`FrameQueue::reclaim_with`].
    pub fn drain_with<R>(
        &mut self,
        mut f: impl FnMut(&T, u32, u32, FramePixels<'_>) -> R,
    ) -> Result<Vec<(T, R)>> {
        self.ring
            .wait_idle()?
            .into_iter()
            .map(|frame| finish(frame, &mut f))
            .collect()
    }
}

/// A finished frame's tag and `f` of its size and pixels.
fn finish<T, R>(
    (tag, prepared): (T, PreparedScene),
    f: impl FnOnce(&T, u32, u32, FramePixels<'_>) -> R,
) -> Result<(T, R)> {
    let (width, height) = prepared.extent();
    let result = prepared.with_pixels(0, |pixels| f(&tag, width, height, pixels))?;
    Ok((tag, result))
}

/// [`finish`] with the frame's extra outputs.
fn finish_with_outputs<T, R>(
    (tag, prepared): (T, PreparedScene),
    f: impl FnOnce(&T, u32, u32, FramePixels<'_>, Option<AovImages>) -> R,
) -> Result<(T, R)> {
    let (width, height) = prepared.extent();
    let aovs = prepared.aovs()?;
    let result = prepared.with_pixels(0, |pixels| f(&tag, width, height, pixels, aovs))?;
    Ok((tag, result))
}

/// The linear RGBA32F image of a frame's pixels.
fn to_image<T>(_: &T, width: u32, height: u32, pixels: FramePixels<'_>) -> RenderedImage {
    RenderedImage {
        width,
        height,
        rgba: pixels.to_linear(),
    }
}
