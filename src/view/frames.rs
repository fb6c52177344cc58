//! Frames in flight: a two-slot [`FrameRing`] (command buffer and fence per slot) plus an
//! "acquired" semaphore per slot; each slot retains the target its submission renders into (and
//! the capture buffer it writes) until that fence has signalled (so a resize or a reload can
//! replace the target while the previous frame is still on the GPU).
//!
//! One frame, in one command buffer: the lit pass of the live scene, recorded by
//! [`Renderer::record`] as frame `F` into the viewer's RGBA32F target (`super::target`, left in
//! `TRANSFER_SRC_OPTIMAL`, its writes made available to transfer reads by the render pass's external
//! dependency), then the swapchain image `UNDEFINED → TRANSFER_DST`, a 1:1 nearest blit that converts
//! to the swapchain's 8-bit encoding, and `→ PRESENT_SRC_KHR`. The submission waits for the acquire
//! semaphore at the transfer stage (where the first barrier starts) and signals the image's
//! "rendered" semaphore, which the present waits for.
//!
//! **Frame numbers.** Frame `F` is the `F`-th frame recorded (from 0) and goes to slot `F % 2`:
//! the ring advances once per submitted frame, as the number does, and waits for the slot's fence
//! (frame `F − 2`) before recording into it. That is [`Renderer::record`]'s frame rule for a
//! renderer of [`FRAMES_IN_FLIGHT`] frames in flight: the live scene's uniform slot for `F` and
//! anything the renderer retired in frame `F − 2` or earlier are no longer read by the GPU.
//!
//! Both slots render into the same target: the next frame's clear is ordered after this frame's
//! blit by the render pass's incoming dependency (its source scope includes transfers), so the GPU
//! serialises the passes while the host records the next frame.
//!
//! **Capture** (`--screenshot`): after a present the image belongs to the presentation engine and a
//! later acquire may return another image, or this one with undefined contents. So the frame to
//! capture copies its swapchain image to a host buffer in the same submission, after the blit and
//! before the transition to `PRESENT_SRC_KHR`: exactly the bytes then presented. A capture stays with
//! its slot (the buffer is written by that slot's submission) until it is taken or replaced by the
//! slot's next frame: in the ring while the submission runs, then, once the ring hands it back
//! after the fence, in `Frames::captures`.

use std::sync::Arc;

use ash::vk;

use super::swapchain::{to_rgba8, Fit, Swapchain};
use super::target::ViewTarget;
use crate::gpu::buffer::{Buffer, BufferDesc};
use crate::gpu::command::semaphore;
use crate::gpu::device::Device;
use crate::gpu::frame_ring::FrameRing;
use crate::gpu::handle::Owned;
use crate::render::{LiveScene, Renderer};
use crate::Result;

/// Frames the host may record ahead of the GPU (and the viewer's renderer's frames in flight).
pub(crate) const FRAMES_IN_FLIGHT: usize = 2;

/// What a slot's submission uses, retained by the ring until its fence has signalled.
struct InFlight {
    /// The slot it was submitted in.
    slot: usize,
    /// What the submission renders into and blits from.
    _target: Arc<ViewTarget>,
    /// What it writes for the host: kept past the fence (in `Frames::captures`), until taken or
    /// until the slot's next frame.
    capture: Option<PendingCapture>,
}

/// A presented image read back to the host: RGBA8, row 0 at the top.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Capture {
    pub(crate) width: u32,
    pub(crate) height: u32,
    pub(crate) rgba: Vec<u8>,
}

struct PendingCapture {
    buffer: Buffer,
    extent: vk::Extent2D,
    format: vk::Format,
}

/// What became of a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Outcome {
    /// Presented; the swapchain should be recreated unless the fit is [`Fit::Good`].
    Presented(Fit),
    /// Nothing was drawn: the swapchain is out of date.
    OutOfDate,
}

pub(crate) struct Frames {
    // Drop order: the ring (which waits for its slots), then the semaphores its submissions wait
    // on.
    ring: FrameRing<InFlight>,
    /// Per slot: the semaphore its frame's acquire signals and its submission waits for.
    acquired: Vec<Owned<vk::Semaphore>>,
    /// Per slot: the capture of its last frame, once the ring handed it back (its fence waited).
    captures: Vec<Option<PendingCapture>>,
    /// The slot of the last frame drawn with a capture.
    captured: Option<usize>,
    /// The number of the next frame recorded (see the module's "Frame numbers").
    frame: u64,
    device: Arc<Device>,
}

impl Frames {
    pub(crate) fn new(device: &Arc<Device>) -> Result<Frames> {
        let ring = FrameRing::new(device, FRAMES_IN_FLIGHT, "viewer")?;
        let acquired = (0..ring.slot_count())
            .map(|i| semaphore(device, &format!("viewer frame {i} acquired")))
            .collect::<Result<Vec<_>>>()?;
        Ok(Frames {
            captures: acquired.iter().map(|_| None).collect(),
            ring,
            acquired,
            captured: None,
            frame: 0,
            device: Arc::clone(device),
        })
    }

    /// Keeps the capture of frames the ring handed back (their fences waited) with their slots;
    /// their targets go.
    fn finished(&mut self, done: Vec<InFlight>) {
        for frame in done {
            self.captures[frame.slot] = frame.capture;
        }
    }

    /// Waits for every frame in flight and releases what they used.
    pub(crate) fn wait_all(&mut self) -> Result<()> {
        let done = self.ring.wait_idle()?;
        self.finished(done);
        Ok(())
    }

    /// Draws `scene` into `target` (at the swapchain's extent), blits it into the next swapchain
    /// image and presents it; with `capture`, also copies the image for [`Frames::take_capture`].
    /// `renderer` has [`FRAMES_IN_FLIGHT`] frames in flight and records only here.
    pub(crate) fn draw(
        &mut self,
        renderer: &mut Renderer,
        scene: &mut LiveScene,
        target: &Arc<ViewTarget>,
        swapchain: &Swapchain,
        capture: bool,
    ) -> Result<Outcome> {
        let device = Arc::clone(&self.device);
        let slot = self.ring.next_slot();
        // The slot's previous submission has finished before its semaphore is signalled again.
        if let Some(done) = self.ring.reclaim()? {
            self.finished(done);
        }
        let acquired = self.acquired[slot].raw();
        let (index, fit) = swapchain.acquire(acquired)?;
        let Some(index) = index else {
            return Ok(Outcome::OutOfDate);
        };
        let pending = if capture {
            let extent = swapchain.extent();
            let size = u64::from(extent.width) * u64::from(extent.height) * 4;
            Some(PendingCapture {
                buffer: Buffer::new(&device, &BufferDesc::readback("viewer capture", size))?,
                extent,
                format: swapchain.format(),
            })
        } else {
            None
        };

        let mut frame = self.ring.begin()?;
        // SAFETY: the slot's command buffer is recording, outside a render pass, from the ring's
        // pool on the context's queue family, and is submitted to its queue below. Frame numbers
        // increase by one per submitted frame as the ring's slots do, and `begin` waited for this
        // slot's fence, so frame `self.frame − 2` is complete (the module's "Frame numbers"). The
        // target's views stay alive in the slot until its fence; `ViewTarget::forget` retires
        // their framebuffers before a target is let go. The blit below is the pass's only other
        // use of the target, ordered by the render pass's dependencies.
        unsafe {
            renderer.record(
                frame.cmd(),
                scene,
                target.desc(),
                &target.views(),
                self.frame,
            )?;
        }
        record_blit(
            &device,
            frame.cmd(),
            target.output_image(),
            swapchain,
            index,
            pending.as_ref(),
        );
        let captures = pending.is_some();
        frame.retain(InFlight {
            slot,
            _target: Arc::clone(target),
            capture: pending,
        });
        frame.submit_with_semaphores(
            &[(acquired, vk::PipelineStageFlags::TRANSFER)],
            &[swapchain.rendered(index)],
        )?;
        self.frame += 1;
        // The slot's previous capture, if any, is replaced: its fence was waited above.
        self.captures[slot] = None;
        if captures {
            self.captured = Some(slot);
        } else if self.captured == Some(slot) {
            self.captured = None;
        }
        let presented = swapchain.present(index)?;
        Ok(Outcome::Presented(if fit == Fit::Good {
            presented
        } else {
            fit
        }))
    }

    /// The image captured by the last [`Frames::draw`] with `capture`, once its frame is done.
    pub(crate) fn take_capture(&mut self) -> Result<Option<Capture>> {
        self.wait_all()?;
        let Some(pending) = self
            .captured
            .take()
            .and_then(|slot| self.captures[slot].take())
        else {
            return Ok(None);
        };
        let bytes = pending.buffer.mapped()?.to_vec();
        Ok(Some(Capture {
            width: pending.extent.width,
            height: pending.extent.height,
            rgba: to_rgba8(pending.format, bytes),
        }))
    }
}

fn color_range() -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    }
}

fn color_layers() -> vk::ImageSubresourceLayers {
    vk::ImageSubresourceLayers {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        mip_level: 0,
        base_array_layer: 0,
        layer_count: 1,
    }
}

/// A layout transition of swapchain image `image` with its scopes.
fn transition(
    image: vk::Image,
    (old, new): (vk::ImageLayout, vk::ImageLayout),
    (src_access, dst_access): (vk::AccessFlags, vk::AccessFlags),
) -> vk::ImageMemoryBarrier<'static> {
    vk::ImageMemoryBarrier::default()
        .src_access_mask(src_access)
        .dst_access_mask(dst_access)
        .old_layout(old)
        .new_layout(new)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image)
        .subresource_range(color_range())
}

/// Records the blit of the lit pass's output `source` into swapchain image `index`, the optional
/// copy to `capture`, and the transition to `PRESENT_SRC_KHR`.
fn record_blit(
    device: &Device,
    cmd: vk::CommandBuffer,
    source: vk::Image,
    swapchain: &Swapchain,
    index: u32,
    capture: Option<&PendingCapture>,
) {
    let raw = &device.raw;
    let image = swapchain.image(index);
    let extent = swapchain.extent();
    let barrier = |src_stage, dst_stage, barrier: vk::ImageMemoryBarrier<'_>| {
        // SAFETY: cmd is recording outside a render pass; `image` is the acquired swapchain image.
        unsafe {
            raw.cmd_pipeline_barrier(
                cmd,
                src_stage,
                dst_stage,
                vk::DependencyFlags::empty(),
                &[],
                &[],
                &[barrier],
            );
        }
    };
    let transfer = vk::PipelineStageFlags::TRANSFER;
    // Starts at the stage the acquire semaphore is waited at, so the transition follows the acquire.
    barrier(
        transfer,
        transfer,
        transition(
            image,
            (
                vk::ImageLayout::UNDEFINED,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            ),
            (vk::AccessFlags::empty(), vk::AccessFlags::TRANSFER_WRITE),
        ),
    );
    let corner = vk::Offset3D {
        x: extent.width as i32,
        y: extent.height as i32,
        z: 1,
    };
    let region = vk::ImageBlit {
        src_subresource: color_layers(),
        src_offsets: [vk::Offset3D::default(), corner],
        dst_subresource: color_layers(),
        dst_offsets: [vk::Offset3D::default(), corner],
    };
    // SAFETY: the source is the pass's single-sampled output in TRANSFER_SRC_OPTIMAL, made at the
    // swapchain's extent (1:1, so NEAREST copies each pixel); the destination was just transitioned.
    unsafe {
        raw.cmd_blit_image(
            cmd,
            source,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            image,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            &[region],
            vk::Filter::NEAREST,
        );
    }
    let to_present = vk::ImageLayout::PRESENT_SRC_KHR;
    let last_layout = match capture {
        None => vk::ImageLayout::TRANSFER_DST_OPTIMAL,
        Some(capture) => {
            barrier(
                transfer,
                transfer,
                transition(
                    image,
                    (
                        vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                        vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    ),
                    (
                        vk::AccessFlags::TRANSFER_WRITE,
                        vk::AccessFlags::TRANSFER_READ,
                    ),
                ),
            );
            record_capture_copy(device, cmd, image, capture);
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL
        }
    };
    // The blit's writes (or the copy's reads) before the present; the present needs no access
    // scope: the semaphore signalled at the end of the submission makes the writes visible to it.
    barrier(
        transfer,
        vk::PipelineStageFlags::BOTTOM_OF_PIPE,
        transition(
            image,
            (last_layout, to_present),
            (
                if capture.is_some() {
                    vk::AccessFlags::empty()
                } else {
                    vk::AccessFlags::TRANSFER_WRITE
                },
                vk::AccessFlags::empty(),
            ),
        ),
    );
}

/// Copies the swapchain image (in `TRANSFER_SRC_OPTIMAL`) into the capture buffer and makes the
/// copy visible to host reads after the fence.
fn record_capture_copy(
    device: &Device,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    capture: &PendingCapture,
) {
    let region = vk::BufferImageCopy {
        buffer_offset: 0,
        buffer_row_length: 0,
        buffer_image_height: 0,
        image_subresource: color_layers(),
        image_offset: vk::Offset3D::default(),
        image_extent: vk::Extent3D {
            width: capture.extent.width,
            height: capture.extent.height,
            depth: 1,
        },
    };
    let to_host = vk::BufferMemoryBarrier::default()
        .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
        .dst_access_mask(vk::AccessFlags::HOST_READ)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .buffer(capture.buffer.raw())
        .offset(0)
        .size(vk::WHOLE_SIZE);
    // SAFETY: cmd is recording outside a render pass; the buffer holds width * height texels of
    // 4 bytes; the image is in TRANSFER_SRC_OPTIMAL after the preceding barrier.
    unsafe {
        device.raw.cmd_copy_image_to_buffer(
            cmd,
            image,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            capture.buffer.raw(),
            &[region],
        );
        device.raw.cmd_pipeline_barrier(
            cmd,
            vk::PipelineStageFlags::TRANSFER,
            vk::PipelineStageFlags::HOST,
            vk::DependencyFlags::empty(),
            &[],
            &[to_host],
            &[],
        );
    }
}
