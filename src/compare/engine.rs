//! A scene drawn the way an engine draws it, through [`Renderer::record`] into a command buffer
//! and images that are not illum's headless target, then held to the f64 reference: what an
//! engine's own tests call to check illum on the engine's device ([`record_against_reference`]).
//!
//! **Synchronisation and lifetime.** One command buffer from a one-slot [`FrameRing`] on the
//! context's queue: the render pass (its outgoing dependency makes the colour writes visible to
//! transfer reads in `TRANSFER_SRC_OPTIMAL`), a copy into a host-visible buffer, a transfer → host
//! barrier; submitted with the slot's fence and waited before the buffer is read. The target, the
//! buffer and the renderer live on this function's stack and go once that fence has signalled.

use std::sync::Arc;

use ash::vk;

use super::{against_reference, Report, Tolerance};
use crate::gpu::buffer::{Buffer, BufferDesc};
use crate::gpu::command::memory_barrier;
use crate::gpu::device::{Device, DEPTH_FORMAT};
use crate::gpu::frame_ring::FrameRing;
use crate::gpu::image::Image;
use crate::gpu::Context;
use crate::reference::render_reference_as;
use crate::render::{AttachmentDesc, DepthTest, Renderer, TargetDesc, TargetViews};
use crate::scene::{OutputFormat, Scene};
use crate::Result;

/// The colour attachment: RGBA32F, so the host quantises in f64 as the headless path does.
const COLOR_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// Renders `scene` on `context`'s device through [`Renderer::prepare_live`] and
/// [`Renderer::record`] (the engine path: illum's render pass instance over an RGBA32F colour
/// attachment, resolved when the scene is multisampled, and a `D32_SFLOAT` depth attachment with
/// the scene's depth convention) at the scene's image size, and compares the frame with the f64
/// ray-cast reference in the scene's format (rgba8 when it names none) away from the
/// reference's edge mask. The context needs a queue (an engine's [`Context::from_external`]
/// lends one with `ExternalContext::queue`).
pub fn record_against_reference(
    context: &Context,
    scene: &Scene,
    tolerance: &Tolerance,
) -> Result<Report> {
    let format = scene.image.format.unwrap_or(OutputFormat::Rgba8);
    let rgba = record_frame(context, scene)?;
    let reference = render_reference_as(scene, format);
    let mut report = against_reference(&rgba, &reference, format, tolerance)?;
    report.actual = format!("{} (Renderer::record)", scene.source.display());
    Ok(report)
}

/// One frame of `scene` through `Renderer::record`, read back as linear RGBA f32.
fn record_frame(context: &Context, scene: &Scene) -> Result<Vec<f32>> {
    let device = &context.device;
    let extent = vk::Extent2D {
        width: scene.image.width,
        height: scene.image.height,
    };
    // Declared before the renderer, so dropped after it (and after its framebuffers over them).
    let target = Target::new(
        device,
        extent,
        scene.image.samples,
        DepthTest::of(scene.camera.depth),
    )?;
    let size = u64::from(extent.width) * u64::from(extent.height) * 16;
    let readback = Buffer::new(device, &BufferDesc::readback("compare readback", size))?;
    let mut renderer = Renderer::with_frames_in_flight(context, 1)?;
    let mut live = renderer.prepare_live(scene)?;
    let mut ring: FrameRing<()> = FrameRing::new(device, 1, "compare")?;
    let frame = ring.begin()?;
    let cmd = frame.cmd();
    // SAFETY: cmd is the ring's command buffer, recording, outside a render pass, from a pool of
    // the context's queue family, and submitted to its queue below. Frame 0 is the renderer's
    // first and only frame. The target's views live until after the ring's fence is waited; the
    // copy below is ordered after the pass by its outgoing dependency.
    unsafe { renderer.record(cmd, &mut live, &target.desc, &target.views(), 0)? };
    record_copy(device, cmd, target.output(), extent, &readback);
    // SAFETY: cmd is recording, outside a render pass.
    unsafe {
        memory_barrier(
            device,
            cmd,
            (
                vk::PipelineStageFlags::TRANSFER,
                vk::AccessFlags::TRANSFER_WRITE,
            ),
            (vk::PipelineStageFlags::HOST, vk::AccessFlags::HOST_READ),
        );
    }
    frame.submit()?;
    ring.wait_idle()?;
    let bytes = readback.mapped()?;
    Ok(bytes
        .chunks_exact(4)
        .map(|c| f32::from_ne_bytes([c[0], c[1], c[2], c[3]]))
        .collect())
}

/// The target [`record_frame`] draws into: colour (and its resolve under MSAA) left in
/// `TRANSFER_SRC_OPTIMAL`, depth discarded.
struct Target {
    desc: TargetDesc,
    extent: vk::Extent2D,
    resolve: Option<Image>,
    color: Image,
    depth: Image,
}

impl Target {
    fn new(
        device: &Arc<Device>,
        extent: vk::Extent2D,
        samples: u32,
        depth_test: DepthTest,
    ) -> Result<Target> {
        let transfer_src = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
        let msaa = samples > 1;
        let mut desc = TargetDesc::new(COLOR_FORMAT, DEPTH_FORMAT, depth_test);
        desc.samples = samples;
        if msaa {
            desc.color.store_op = vk::AttachmentStoreOp::DONT_CARE;
            desc.resolve = Some(AttachmentDesc {
                load_op: vk::AttachmentLoadOp::DONT_CARE,
                ..AttachmentDesc::cleared(COLOR_FORMAT, transfer_src)
            });
        } else {
            desc.color.final_layout = transfer_src;
        }
        let kept = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
        let color_aspect = vk::ImageAspectFlags::COLOR;
        let many = vk::SampleCountFlags::from_raw(samples);
        let one = vk::SampleCountFlags::TYPE_1;
        let image = |name, samples, format, usage| {
            let aspect = if format == DEPTH_FORMAT {
                vk::ImageAspectFlags::DEPTH
            } else {
                color_aspect
            };
            Image::attachment(device, name, extent, format, samples, (usage, aspect))
        };
        let color_usage = if msaa {
            vk::ImageUsageFlags::COLOR_ATTACHMENT
        } else {
            kept
        };
        let color = image("compare colour", many, COLOR_FORMAT, color_usage)?;
        let resolve = if msaa {
            Some(image("compare resolve", one, COLOR_FORMAT, kept)?)
        } else {
            None
        };
        let depth_usage = vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT;
        let depth = image("compare depth", many, DEPTH_FORMAT, depth_usage)?;
        Ok(Target {
            desc,
            extent,
            resolve,
            color,
            depth,
        })
    }

    fn views(&self) -> TargetViews {
        TargetViews {
            extent: self.extent,
            color: self.color.view(),
            depth: self.depth.view(),
            resolve: self.resolve.as_ref().map(Image::view),
        }
    }

    /// The single-sampled image holding the frame.
    fn output(&self) -> vk::Image {
        self.resolve.as_ref().unwrap_or(&self.color).raw()
    }
}

/// Copies the whole `image` (in `TRANSFER_SRC_OPTIMAL`) into `buffer`, tightly packed.
fn record_copy(
    device: &Device,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    extent: vk::Extent2D,
    buffer: &Buffer,
) {
    let region = vk::BufferImageCopy {
        buffer_offset: 0,
        buffer_row_length: 0,
        buffer_image_height: 0,
        image_subresource: vk::ImageSubresourceLayers {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        },
        image_offset: vk::Offset3D::default(),
        image_extent: vk::Extent3D {
            width: extent.width,
            height: extent.height,
            depth: 1,
        },
    };
    // SAFETY: cmd is recording outside a render pass; the image is in TRANSFER_SRC_OPTIMAL (the
    // pass's final layout) and the buffer holds the whole image.
    unsafe {
        device.raw.cmd_copy_image_to_buffer(
            cmd,
            image,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            buffer.raw(),
            &[region],
        );
    }
}
