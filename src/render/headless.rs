//! The renderer's own frames: drawing a prepared scene on illum's queue, one frame at a time or
//! pipelined, and reading the image back (whole, or a band of rows at a time into an encoder).
//!
//! **Lifetime.** One-frame-at-a-time work (`draw`, `read_rows`) goes through the renderer's
//! one-slot [`FrameRing`], made on the first draw (never for an engine that lent no queue: the
//! queue is checked before anything is created) and kept as long as the renderer;
//! `draw_pipelined` makes a ring of `in_flight` slots for the call. Every submission here is
//! waited on before the call returns (an error included: the ring's `Drop` waits), so nothing it
//! used is still pending afterwards.

use std::sync::Arc;

use super::{FramePixels, PreparedScene, RenderedImage, Renderer};
use crate::gpu::device::Device;
use crate::gpu::frame_ring::FrameRing;
use crate::Result;

impl Renderer {
    /// One frame: records the pass into the renderer's command buffer (and, with `readback`, the
    /// copy to the host), submits it and waits for its fence.
    pub fn draw(&mut self, prepared: &PreparedScene, readback: bool) -> Result<()> {
        let ring = renderer_ring(&mut self.headless, &self.device)?;
        ring.run(|cmd| prepared.record(&self.device, &self.layout, cmd, readback))
    }

    /// `frames` frames of `prepared` (no readback) with up to `in_flight` submissions outstanding,
    /// each in its own command buffer with its own fence. Returns, per frame after the first
    /// `in_flight`, the time between two consecutive fence waits, in ms: in steady state, the
    /// pipelined frame time. Frames share the target; the render pass's incoming dependency orders
    /// each frame's attachment writes after the previous frame's.
    pub fn draw_pipelined(
        &mut self,
        prepared: &PreparedScene,
        frames: usize,
        in_flight: usize,
    ) -> Result<Vec<f64>> {
        let mut ring = FrameRing::<()>::new(&self.device, in_flight, "pipelined")?;
        let mut intervals = Vec::with_capacity(frames);
        let mut last = None;
        for _ in 0..frames {
            if ring.reclaim()?.is_some() {
                let now = std::time::Instant::now();
                if let Some(previous) = last.replace(now) {
                    intervals.push((now - previous).as_secs_f64() * 1e3);
                }
            }
            let frame = ring.begin()?;
            prepared.record(&self.device, &self.layout, frame.cmd(), false);
            frame.submit()?;
        }
        // On an error above, the ring's `Drop` waits for every submission before the command
        // buffers and fences go.
        ring.wait_idle()?;
        Ok(intervals)
    }

    /// The image of the last [`Renderer::draw`] (with readback or without) copied to the host a
    /// band of rows at a time: `f` gets each band's first row and pixels (whole rows, top to
    /// bottom, as [`PreparedScene`]'s colour target holds them). The host holds one band of about
    /// `band_bytes` (at least one row) rather than the image: for images too large to copy whole.
    pub fn read_rows(
        &mut self,
        prepared: &PreparedScene,
        band_bytes: u64,
        f: &mut dyn FnMut(u32, FramePixels<'_>) -> Result<()>,
    ) -> Result<()> {
        let ring = renderer_ring(&mut self.headless, &self.device)?;
        prepared.stream_rows(&self.device, ring, band_bytes, f)
    }

    /// The image of the last [`Renderer::draw`] with readback.
    pub fn read(&self, prepared: &PreparedScene) -> Result<RenderedImage> {
        let (width, height) = prepared.extent();
        Ok(RenderedImage {
            width,
            height,
            rgba: prepared.read(0)?,
        })
    }
}

/// The renderer's one-slot ring, made on first use; refused before anything is made when the
/// engine lent no queue.
fn renderer_ring<'a>(
    ring: &'a mut Option<FrameRing<()>>,
    device: &Arc<Device>,
) -> Result<&'a mut FrameRing<()>> {
    if ring.is_none() {
        drop(device.queue()?);
        *ring = Some(FrameRing::new(device, 1, "renderer")?);
    }
    ring.as_mut()
        .ok_or(crate::Error::Internal("renderer frame ring just made"))
}
