//! The renderer's own frames: drawing a prepared scene on illum's queue, one frame at a time or
//! pipelined, and reading the image back (whole, or a band of rows at a time into an encoder).
//!
//! **Lifetime.** The command pool, command buffer and fence are made on the first draw (never for
//! an engine that lent no queue) and live as long as the renderer; every submission here is waited
//! on before the call returns, so nothing it used is still pending afterwards.

use std::sync::Arc;

use ash::vk;

use super::{FramePixels, PreparedScene, RenderedImage, Renderer};
use crate::gpu::command::{self, CommandPool, Fence};
use crate::gpu::device::Device;
use crate::Result;

impl Renderer {
    /// One frame: records the pass into the renderer's command buffer (and, with `readback`, the
    /// copy to the host), submits it and waits for its fence.
    pub fn draw(&mut self, prepared: &PreparedScene, readback: bool) -> Result<()> {
        let commands = HeadlessCommands::get(&mut self.headless, &self.device)?;
        command::begin(&self.device, commands.cmd)?;
        prepared.record(&self.device, &self.layout, commands.cmd, readback);
        command::end(&self.device, commands.cmd)?;
        commands.fence.submit(commands.cmd)?;
        commands.fence.wait_and_reset()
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
        let in_flight = in_flight.max(1);
        let pool = CommandPool::new(&self.device, "pipelined command pool")?;
        let slots = (0..in_flight)
            .map(|i| {
                Ok((
                    pool.allocate(&format!("pipelined frame {i}"))?,
                    Fence::new(&self.device, &format!("pipelined fence {i}"))?,
                    false,
                ))
            })
            .collect::<Result<Vec<_>>>()?;
        let mut slots = slots;
        let mut intervals = Vec::with_capacity(frames);
        let mut last = None;
        let mut outcome = Ok(());
        for frame in 0..frames {
            let (cmd, fence, pending) = &mut slots[frame % in_flight];
            if *pending {
                if let Err(e) = fence.wait_and_reset() {
                    outcome = Err(e);
                    *pending = false;
                    break;
                }
                *pending = false;
                let now = std::time::Instant::now();
                if let Some(previous) = last.replace(now) {
                    intervals.push((now - previous).as_secs_f64() * 1e3);
                }
            }
            let step = command::begin(&self.device, *cmd)
                .map(|()| prepared.record(&self.device, &self.layout, *cmd, false))
                .and_then(|()| command::end(&self.device, *cmd))
                .and_then(|()| fence.submit(*cmd));
            match step {
                Ok(()) => *pending = true,
                Err(e) => {
                    outcome = Err(e);
                    break;
                }
            }
        }
        // Every submission is waited for before the command buffers and fences are dropped, error
        // or not.
        for (_, fence, pending) in &mut slots {
            if *pending {
                let waited = fence.wait_and_reset();
                if outcome.is_ok() {
                    outcome = waited;
                }
            }
        }
        outcome.map(|()| intervals)
    }

    /// Records `prepared`'s pass into `cmd`, which the caller submits (the viewer's frame); the
    /// output image (`PreparedScene::output_image`) is then ready for transfer reads.
    #[cfg(feature = "viewer")]
    pub(crate) fn record_prepared(&self, prepared: &PreparedScene, cmd: vk::CommandBuffer) {
        prepared.record(&self.device, &self.layout, cmd, false);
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
        let commands = HeadlessCommands::get(&mut self.headless, &self.device)?;
        prepared.stream_rows(&self.device, commands.cmd, &commands.fence, band_bytes, f)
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

/// The command buffer and fence of [`Renderer::draw`], one frame at a time.
pub(super) struct HeadlessCommands {
    // Field order is drop order: the fence, then the pool that owns `cmd`'s memory.
    fence: Fence,
    _pool: CommandPool,
    cmd: vk::CommandBuffer,
}

impl HeadlessCommands {
    /// The renderer's, made on first use.
    fn get<'a>(
        slot: &'a mut Option<HeadlessCommands>,
        device: &Arc<Device>,
    ) -> Result<&'a mut HeadlessCommands> {
        if slot.is_none() {
            // Refused before anything is made when the engine lent no queue.
            drop(device.queue()?);
            *slot = Some(HeadlessCommands::new(device)?);
        }
        slot.as_mut()
            .ok_or(crate::Error::Internal("headless commands just made"))
    }

    fn new(device: &Arc<Device>) -> Result<HeadlessCommands> {
        let pool = CommandPool::new(device, "renderer command pool")?;
        let cmd = pool.allocate("renderer frame commands")?;
        let fence = Fence::new(device, "renderer frame fence")?;
        Ok(HeadlessCommands {
            fence,
            _pool: pool,
            cmd,
        })
    }
}
