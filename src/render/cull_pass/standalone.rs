//! The culling pass run alone over a given depth image (upload, one dispatch, readback), for the
//! tests that hold it to its f64 rule (`reference::culling`), as one frame of a one-slot
//! `FrameRing` waited for before the bins are read. Only with the `testing` feature.

use ash::vk;

use crate::gpu::buffer::{Buffer, BufferDesc};
use crate::gpu::command;
use crate::gpu::device::DEPTH_FORMAT;
use crate::gpu::frame_ring::FrameRing;
use crate::gpu::image::{subresource_range, Image, ImageDesc};
use crate::gpu::Context;
use crate::scene::Scene;
use crate::shading::culling::CullLights;
use crate::Result;

use super::pipeline::CullPipeline;
use super::resources::{CullResources, TileBins};

/// Bins `scene`'s point and spot lights over a given depth image (`depth`: row-major, one f32 per
/// pixel, the clear value where there is no surface), as the depth pre-pass would leave it, with
/// budget `epsilon`. Runs the compute pass alone: upload, one dispatch, readback.
pub fn bin_depth_image(
    context: &Context,
    scene: &Scene,
    depth: &[f32],
    epsilon: f64,
) -> Result<TileBins> {
    let device = &context.device;
    let (width, height) = (scene.image.width, scene.image.height);
    if depth.len() != (width * height) as usize {
        return Err(crate::Error::Internal(
            "depth image size does not match the scene",
        ));
    }
    let light_count = CullLights::new(scene).lights.len();
    let extent = vk::Extent2D { width, height };
    // A one-off pipeline for a test: no cache.
    let pipeline = CullPipeline::new(device, None, light_count)?;
    let image = Image::new(
        device,
        &ImageDesc {
            name: "given depth",
            extent,
            format: DEPTH_FORMAT,
            samples: vk::SampleCountFlags::TYPE_1,
            // A depth attachment like the pre-pass's, so DEPTH_STENCIL_READ_ONLY_OPTIMAL applies.
            usage: vk::ImageUsageFlags::SAMPLED
                | vk::ImageUsageFlags::TRANSFER_DST
                | vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
            aspect: vk::ImageAspectFlags::DEPTH,
        },
    )?;
    let mut staging = Buffer::new(
        device,
        &BufferDesc::upload(
            "depth staging",
            size_of_val(depth) as u64,
            vk::BufferUsageFlags::TRANSFER_SRC,
        ),
    )?;
    staging.write(depth)?;
    let resources = CullResources::new(device, &pipeline, scene, image.view(), epsilon, true)?;

    // One frame on a one-slot ring, waited for before the bins are read: every object recorded
    // below outlives that wait (the ring is dropped first).
    let mut ring = FrameRing::<()>::new(device, 1, "cull")?;
    let frame = ring.begin()?;
    let cmd = frame.cmd();
    let range = subresource_range(vk::ImageAspectFlags::DEPTH);
    let to_transfer = vk::ImageMemoryBarrier::default()
        .src_access_mask(vk::AccessFlags::empty())
        .dst_access_mask(vk::AccessFlags::TRANSFER_WRITE)
        .old_layout(vk::ImageLayout::UNDEFINED)
        .new_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image.raw())
        .subresource_range(range);
    let to_compute = vk::ImageMemoryBarrier::default()
        .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
        .dst_access_mask(vk::AccessFlags::SHADER_READ)
        .old_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
        .new_layout(vk::ImageLayout::DEPTH_STENCIL_READ_ONLY_OPTIMAL)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image.raw())
        .subresource_range(range);
    let region = vk::BufferImageCopy {
        buffer_offset: 0,
        buffer_row_length: 0,
        buffer_image_height: 0,
        image_subresource: vk::ImageSubresourceLayers {
            aspect_mask: vk::ImageAspectFlags::DEPTH,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        },
        image_offset: vk::Offset3D::default(),
        image_extent: vk::Extent3D {
            width,
            height,
            depth: 1,
        },
    };
    let raw = &device.raw;
    // SAFETY: cmd is recording; every object lives until after the fence wait below.
    unsafe {
        raw.cmd_pipeline_barrier(
            cmd,
            vk::PipelineStageFlags::TOP_OF_PIPE,
            vk::PipelineStageFlags::TRANSFER,
            vk::DependencyFlags::empty(),
            &[],
            &[],
            &[to_transfer],
        );
        raw.cmd_copy_buffer_to_image(
            cmd,
            staging.raw(),
            image.raw(),
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            &[region],
        );
        raw.cmd_pipeline_barrier(
            cmd,
            vk::PipelineStageFlags::TRANSFER,
            vk::PipelineStageFlags::COMPUTE_SHADER,
            vk::DependencyFlags::empty(),
            &[],
            &[],
            &[to_compute],
        );
    }
    resources.record(device, &pipeline, cmd);
    resources.record_readback(device, cmd);
    // SAFETY: as above.
    unsafe {
        command::memory_barrier(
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
    resources.read()
}
