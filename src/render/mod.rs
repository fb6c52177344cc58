//! The lit pass and the headless renderer.
//!
//! `Renderer::render` checks the scene against the device's limits, uploads it (`gpu_scene`), builds
//! the render target (`target`) and the specialised pipeline (`lit_pass`), records one command buffer
//! (render pass, then a copy of the resolved colour into a host-visible buffer, then a
//! transfer-to-host barrier), submits it with a fence, waits for that fence, and returns the linear
//! RGBA32F pixels. Everything the submission used is dropped only after the fence has signalled.

mod gpu_scene;
mod lit_pass;
mod target;
pub mod uniforms;

use std::sync::Arc;

use ash::vk;

use crate::gpu::buffer::{Buffer, BufferDesc};
use crate::gpu::command::{self, CommandPool, Fence};
use crate::gpu::device::Device;
use crate::gpu::Context;
use crate::scene::{Cull, OutputFormat, Scene};
use crate::{Error, Result};
use gpu_scene::GpuScene;
use lit_pass::{create_pipeline, depth_convention, LitLayout, PipelineKey};
use target::RenderTarget;
use uniforms::pack_draw;

/// A rendered frame: linear RGBA, f32, row 0 at the top, unclamped.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderedImage {
    pub width: u32,
    pub height: u32,
    /// `width * height * 4` values.
    pub rgba: Vec<f32>,
}

/// Renders scenes headless on a [`Context`]'s device.
pub struct Renderer {
    // Drop order: command state, then layouts, then the device reference.
    fence: Fence,
    // Owns `cmd`'s memory.
    _commands: CommandPool,
    cmd: vk::CommandBuffer,
    layout: LitLayout,
    device: Arc<Device>,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer")
            .field("device", &self.device.info.name)
            .finish_non_exhaustive()
    }
}

impl Renderer {
    /// A renderer on `context`'s device.
    pub fn new(context: &Context) -> Result<Renderer> {
        let device = Arc::clone(&context.device);
        let commands = CommandPool::new(&device, "renderer command pool")?;
        let cmd = commands.allocate("renderer frame commands")?;
        let fence = Fence::new(&device, "renderer frame fence")?;
        let layout = LitLayout::new(&device)?;
        Ok(Renderer {
            fence,
            _commands: commands,
            cmd,
            layout,
            device,
        })
    }

    /// Renders `scene` for output in `format`: the 8-bit formats clamp Gouraud colours at the
    /// vertices (as OpenGL does); rgba32f keeps them unclamped. The pixels are not quantised here.
    pub fn render(&mut self, scene: &Scene, format: OutputFormat) -> Result<RenderedImage> {
        check_limits(&self.device, scene)?;
        let device = &self.device;
        let extent = vk::Extent2D {
            width: scene.image.width,
            height: scene.image.height,
        };
        let gpu_scene = GpuScene::new(device, &self.layout, scene)?;
        let target = RenderTarget::new(device, extent, scene.image.samples)?;
        let key = PipelineKey::for_scene(scene, format.is_8bit());
        let pipeline = create_pipeline(device, &self.layout, &target, &key)?;
        let pixel_count = u64::from(extent.width) * u64::from(extent.height);
        let readback = Buffer::new(
            device,
            &BufferDesc::readback("colour readback", pixel_count * 16),
        )?;

        command::begin(device, self.cmd)?;
        self.record_pass(scene, &gpu_scene, &target, pipeline.raw());
        record_readback(device, self.cmd, &target, &readback);
        command::end(device, self.cmd)?;
        self.fence.submit(self.cmd)?;
        self.fence.wait_and_reset()?;

        let bytes = readback.mapped()?;
        let rgba: Vec<f32> = bytes
            .chunks_exact(4)
            .map(|c| f32::from_ne_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        Ok(RenderedImage {
            width: extent.width,
            height: extent.height,
            rgba,
        })
    }

    fn record_pass(
        &self,
        scene: &Scene,
        gpu_scene: &GpuScene,
        target: &RenderTarget,
        pipeline: vk::Pipeline,
    ) {
        let raw = &self.device.raw;
        let cmd = self.cmd;
        let background = scene.image.background.as_vec3();
        let (clear_depth, _) = depth_convention(scene.camera.depth);
        let clear_values = [
            vk::ClearValue {
                color: vk::ClearColorValue {
                    float32: [background.x, background.y, background.z, 1.0],
                },
            },
            vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue {
                    depth: clear_depth,
                    stencil: 0,
                },
            },
        ];
        let area = vk::Rect2D {
            offset: vk::Offset2D::default(),
            extent: target.extent,
        };
        let begin = vk::RenderPassBeginInfo::default()
            .render_pass(target.render_pass.raw())
            .framebuffer(target.framebuffer.raw())
            .render_area(area)
            .clear_values(&clear_values);
        let viewport = vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: target.extent.width as f32,
            height: target.extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        // SAFETY: cmd is recording; every handle is live until the fence is waited in `render`.
        unsafe {
            raw.cmd_begin_render_pass(cmd, &begin, vk::SubpassContents::INLINE);
            raw.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline);
            raw.cmd_set_viewport(cmd, 0, &[viewport]);
            raw.cmd_set_scissor(cmd, 0, &[area]);
            raw.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                self.layout.pipeline_layout.raw(),
                0,
                &[gpu_scene.set],
                &[],
            );
        }
        for (index, object) in scene.objects.iter().enumerate() {
            let mesh = &scene.meshes[object.mesh];
            let buffers = &gpu_scene.meshes[object.mesh];
            let mirrored = crate::scene::camera::mirrors(&scene.model_view(index));
            let (cull, two_sided) = match object.cull {
                Cull::Back => (vk::CullModeFlags::BACK, false),
                Cull::None => (vk::CullModeFlags::NONE, true),
            };
            // The projection flips Y, which keeps counter-clockwise front faces counter-clockwise in
            // framebuffer space; a mirroring transform reverses them.
            let front = if mirrored {
                vk::FrontFace::CLOCKWISE
            } else {
                vk::FrontFace::COUNTER_CLOCKWISE
            };
            // SAFETY: as above.
            unsafe {
                raw.cmd_set_cull_mode(cmd, cull);
                raw.cmd_set_front_face(cmd, front);
                raw.cmd_bind_vertex_buffers(cmd, 0, &[buffers.vertices.raw()], &[0]);
                raw.cmd_bind_index_buffer(cmd, buffers.indices.raw(), 0, vk::IndexType::UINT32);
            }
            for (part, &material) in mesh.parts.iter().zip(&object.part_materials) {
                let push = pack_draw(scene, index, material, two_sided);
                // SAFETY: as above; the push range matches the pipeline layout.
                unsafe {
                    raw.cmd_push_constants(
                        cmd,
                        self.layout.pipeline_layout.raw(),
                        vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
                        0,
                        bytemuck::bytes_of(&push),
                    );
                    raw.cmd_draw_indexed(cmd, part.index_count, 1, part.first_index, 0, 0);
                }
            }
        }
        // SAFETY: as above.
        unsafe { raw.cmd_end_render_pass(cmd) };
    }
}

/// Copies the pass's output image into `readback` and makes the copy visible to host reads.
fn record_readback(
    device: &Device,
    cmd: vk::CommandBuffer,
    target: &RenderTarget,
    readback: &Buffer,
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
            width: target.extent.width,
            height: target.extent.height,
            depth: 1,
        },
    };
    let to_host = vk::BufferMemoryBarrier::default()
        .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
        .dst_access_mask(vk::AccessFlags::HOST_READ)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .buffer(readback.raw())
        .offset(0)
        .size(vk::WHOLE_SIZE);
    // SAFETY: cmd is recording outside a render pass; the image is in TRANSFER_SRC_OPTIMAL (the
    // render pass's final layout, ordered by its external dependency).
    unsafe {
        device.raw.cmd_copy_image_to_buffer(
            cmd,
            target.output_image(),
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            readback.raw(),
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

/// Refuses scenes the device cannot render, naming the key, the value, the limit and its Vulkan name.
fn check_limits(device: &Device, scene: &Scene) -> Result<()> {
    let info = &device.info;
    let refuse = |key: &str, message: String| Error::DeviceLimit {
        path: scene.source.clone(),
        key: key.to_string(),
        message: format!("{message} on {}", info.name),
    };
    let max_width = info.max_image_dimension_2d.min(info.max_framebuffer_width);
    let max_height = info.max_image_dimension_2d.min(info.max_framebuffer_height);
    let image = &scene.image;
    if image.width > max_width {
        let limits = "maxImageDimension2D, maxFramebufferWidth";
        return Err(refuse(
            "image.width",
            format!(
                "{} exceeds the device limit {max_width} ({limits})",
                image.width
            ),
        ));
    }
    if image.height > max_height {
        let limits = "maxImageDimension2D, maxFramebufferHeight";
        return Err(refuse(
            "image.height",
            format!(
                "{} exceeds the device limit {max_height} ({limits})",
                image.height
            ),
        ));
    }
    if !info.sample_counts.contains(&image.samples) {
        let offered: Vec<String> = info.sample_counts.iter().map(u32::to_string).collect();
        let limits = "framebufferColorSampleCounts & framebufferDepthSampleCounts";
        return Err(refuse(
            "image.samples",
            format!(
                "{} samples are not offered by the device, which has {} ({limits})",
                image.samples,
                offered.join(", ")
            ),
        ));
    }
    Ok(())
}
