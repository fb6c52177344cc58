//! A scene prepared for drawing: its GPU data, what draws it (a possibly shared pass — render target
//! and pipeline — or, culled, a tiled frame), per-draw push constants and host-visible readback
//! buffers, all created up front so a frame is only record, submit and wait. Its owner keeps it until the fence of the submission that
//! used it has signalled (`Renderer::draw` waits before returning; `FrameQueue` retains it
//! in the slot of its `FrameRing` that submitted it).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use ash::vk;

use super::aov::{AovDecoder, AovSlot, SlotWords};
use super::coverage::CoverageFrame;
use super::draws::{draws_numbered, Draw, LitDraws, ViewArea};
use super::gpu_scene::GpuScene;
use super::lit_pass::{depth_convention, ColorTarget, LitLayout, PipelineKey};
use super::pass::Pass;
use super::tiled::TiledFrame;
use crate::gpu::buffer::{Buffer, BufferDesc};
use crate::gpu::command;
use crate::gpu::device::Device;
use crate::gpu::frame_ring::FrameRing;
use crate::gpu::render_pass::{clear_values, PassInstance};
use crate::scene::Scene;
use crate::Result;

/// A read-back frame where it lies in mapped memory, RGBA, row 0 at the top.
#[derive(Debug, Clone, Copy)]
pub enum FramePixels<'a> {
    /// Linear f32, unclamped (the f32 colour target).
    Linear(&'a [f32]),
    /// rgba8 bytes as the GPU quantised them (`ColorTarget::Unorm8`): already the PNG's bytes.
    Rgba8(&'a [u8]),
}

impl FramePixels<'_> {
    /// Linear f32 values; an 8-bit frame gives k / 255, which quantises back to exactly k.
    pub fn to_linear(self) -> Vec<f32> {
        match self {
            FramePixels::Linear(rgba) => rgba.to_vec(),
            FramePixels::Rgba8(bytes) => bytes.iter().map(|&k| f32::from(k) / 255.0).collect(),
        }
    }
}

/// What draws a prepared scene. A culled (or pre-pass) scene has no use for a pass, so it gets none:
/// the tiled frame has its own targets and pipelines.
pub(crate) enum Drawing {
    Pass(Arc<Pass>),
    Tiled(Box<TiledFrame>),
}

/// The extra outputs' readback buffers (by attachment index and slot), the coverage pass's
/// (coverage under MSAA) and their decoder.
struct AovReadback {
    buffers: Vec<(usize, AovSlot, Buffer)>,
    coverage: Option<CoverageFrame>,
    decoder: AovDecoder,
}

/// Everything needed to draw one scene again and again.
pub struct PreparedScene {
    // First in drop order: the tiled frame's descriptors view `gpu_scene`'s light buffer.
    drawing: Drawing,
    readbacks: Vec<Buffer>,
    /// The extra outputs' readbacks and their decoder; `None` for a scene with none.
    aovs: Option<AovReadback>,
    key: PipelineKey,
    extent: vk::Extent2D,
    gpu_scene: GpuScene,
    draws: Vec<Draw>,
    clear_colors: Vec<[f32; 4]>,
    clear_depth: f32,
    // Set once a frame has been recorded: the output image then holds a frame.
    drawn: AtomicBool,
}

impl std::fmt::Debug for PreparedScene {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PreparedScene")
            .field("extent", &self.extent)
            .field("culled", &matches!(self.drawing, Drawing::Tiled(_)))
            .field("draws", &self.draws.len())
            .finish_non_exhaustive()
    }
}

impl PreparedScene {
    /// `gpu_scene` holds `scene`'s uniforms and meshes; `drawing` was made for `key` at the scene's
    /// size; `clear_colors` has one colour per colour attachment (one for a tiled frame).
    pub(crate) fn new(
        device: &Arc<Device>,
        scene: &Scene,
        key: &PipelineKey,
        gpu_scene: GpuScene,
        drawing: Drawing,
        clear_colors: Vec<[f32; 4]>,
    ) -> Result<PreparedScene> {
        let extent = vk::Extent2D {
            width: scene.image.width,
            height: scene.image.height,
        };
        let mut clear_colors = clear_colors;
        let mut aov_slots = Vec::new();
        if let Drawing::Pass(pass) = &drawing {
            for (attachment, slot) in pass.target.aov_attachments() {
                aov_slots.push((attachment, slot));
                clear_colors.push(slot.clear());
            }
        }
        let color_count = clear_colors.len() - aov_slots.len();
        if key.aov.any() == aov_slots.is_empty()
            || matches!(drawing, Drawing::Tiled(_)) && color_count != 1
        {
            return Err(crate::Error::Internal(
                "a clear colour per colour attachment, and extra outputs only on a pass",
            ));
        }
        let pixel_bytes =
            u64::from(extent.width) * u64::from(extent.height) * key.color.bytes_per_pixel();
        let readbacks = (0..color_count)
            .map(|i| {
                Buffer::new(
                    device,
                    &BufferDesc::readback(&format!("attachment {i} readback"), pixel_bytes),
                )
            })
            .collect::<Result<Vec<_>>>()?;
        let pixels = u64::from(extent.width) * u64::from(extent.height);
        let aovs = if aov_slots.is_empty() {
            None
        } else {
            let coverage = match &drawing {
                Drawing::Pass(pass) => {
                    match (&pass.coverage, pass.target.coverage_samples_view()) {
                        (Some(pipeline), Some(view)) => {
                            Some(CoverageFrame::new(device, pipeline, view, scene)?)
                        }
                        (None, None) => None,
                        _ => {
                            return Err(crate::Error::Internal(
                                "a coverage pipeline goes with kept samples",
                            ))
                        }
                    }
                }
                Drawing::Tiled(_) => None,
            };
            let buffers = aov_slots
                .into_iter()
                .map(|(attachment, slot)| {
                    let bytes = pixels * 4 * slot.words() as u64;
                    let name = format!("{} readback", slot.name());
                    let desc = BufferDesc::readback(&name, bytes);
                    Ok((attachment, slot, Buffer::new(device, &desc)?))
                })
                .collect::<Result<Vec<_>>>()?;
            Some(AovReadback {
                buffers,
                coverage,
                decoder: AovDecoder::new(scene),
            })
        };
        let (clear_depth, _) = depth_convention(key.depth);
        Ok(PreparedScene {
            drawing,
            readbacks,
            aovs,
            key: *key,
            extent,
            gpu_scene,
            draws: draws_numbered(scene, key.instanced, key.aov.any()),
            clear_colors,
            clear_depth,
            drawn: AtomicBool::new(false),
        })
    }

    /// Width and height in pixels.
    pub fn extent(&self) -> (u32, u32) {
        (self.extent.width, self.extent.height)
    }

    /// Where its pipeline takes the lights and material from: [`super::Constants::Baked`] only
    /// where baking was asked for and the scene allows it.
    pub fn constants(&self) -> super::Constants {
        if self.key.baked.is_some() {
            super::Constants::Baked
        } else {
            super::Constants::Inputs
        }
    }

    /// The single-sampled image the pass leaves its colour in, in `TRANSFER_SRC_OPTIMAL` with the
    /// pass's writes made available to transfer reads.
    pub(crate) fn output_image(&self) -> vk::Image {
        // A culled (or pre-pass) scene draws into the tiled frame's image, not the pass's.
        match &self.drawing {
            Drawing::Tiled(tiled) => tiled.output_image(),
            Drawing::Pass(pass) => pass.target.output_image(0),
        }
    }

    /// Records the pass (and, with `readback`, the copies to the host) into `cmd`.
    pub(crate) fn record(
        &self,
        device: &Device,
        layout: &LitLayout,
        cmd: vk::CommandBuffer,
        readback: bool,
    ) {
        let extent = self.extent;
        self.drawn.store(true, Ordering::Release);
        let pass = match &self.drawing {
            Drawing::Pass(pass) => pass,
            Drawing::Tiled(tiled) => {
                tiled.record(
                    device,
                    cmd,
                    &self.gpu_scene,
                    &self.draws,
                    self.clear_colors[0],
                    self.clear_depth,
                );
                if readback {
                    let whole = (extent.width, 0, extent.height);
                    record_copy(device, cmd, tiled.output_image(), whole, &self.readbacks[0]);
                    tiled.record_bins_readback(device, cmd);
                    record_host_barrier(device, cmd);
                }
                return;
            }
        };
        self.record_pass(device, layout, cmd, pass);
        if readback {
            let coverage = self.aovs.as_ref().and_then(|a| a.coverage.as_ref());
            if let (Some(frame), Some(pipeline)) = (coverage, &pass.coverage) {
                frame.record(device, pipeline, cmd);
            }
            let whole = (extent.width, 0, extent.height);
            for (index, buffer) in self.readbacks.iter().enumerate() {
                let image = pass.target.output_image(index);
                record_copy(device, cmd, image, whole, buffer);
            }
            for (index, _, buffer) in self.aovs.iter().flat_map(|a| &a.buffers) {
                record_copy(device, cmd, pass.target.output_image(*index), whole, buffer);
            }
            record_host_barrier(device, cmd);
        }
    }

    /// The extra outputs its scene asked for (`image.outputs`), as last drawn with readback;
    /// `None` for a scene that asked for none.
    pub fn aovs(&self) -> Result<Option<crate::output::aov::AovImages>> {
        let Some(AovReadback {
            buffers,
            coverage,
            decoder,
        }) = &self.aovs
        else {
            return Ok(None);
        };
        let mut words = Vec::with_capacity(buffers.len());
        for (_, slot, buffer) in buffers {
            let bytes = buffer.mapped()?;
            // Mapped allocations are at least 4-byte aligned; a copy covers any other case.
            let values: std::borrow::Cow<'_, [u32]> = match bytemuck::try_cast_slice(bytes) {
                Ok(values) => values.into(),
                Err(_) => bytes
                    .chunks_exact(4)
                    .map(|c| u32::from_ne_bytes([c[0], c[1], c[2], c[3]]))
                    .collect::<Vec<_>>()
                    .into(),
            };
            words.push((*slot, values));
        }
        let slots: Vec<SlotWords<'_>> = words
            .iter()
            .map(|(slot, values)| SlotWords {
                slot: *slot,
                words: values,
            })
            .collect();
        let fractions = coverage
            .as_ref()
            .map(CoverageFrame::fractions)
            .transpose()?;
        Ok(Some(decoder.decode(
            self.extent(),
            &slots,
            fractions.as_deref(),
        )))
    }

    /// What the culling pass kept per tile in the last frame drawn with readback; `None` when the
    /// scene is not drawn culled (`docs/culling.md`), an [`crate::Error::InvalidUse`] when it was
    /// prepared without [`Renderer::set_tile_readback`](super::Renderer::set_tile_readback).
    pub fn tile_bins(&self) -> Option<Result<super::cull_pass::TileBins>> {
        match &self.drawing {
            Drawing::Tiled(tiled) => tiled.bins(),
            Drawing::Pass(_) => None,
        }
    }

    /// Bytes of host-visible memory this scene holds for readback: its colour attachments' copies,
    /// plus, culled with tile readback asked for, the tile lists' and statistics' copies.
    pub fn host_readback_bytes(&self) -> u64 {
        let images: u64 = self.readbacks.iter().map(Buffer::size).sum::<u64>()
            + self
                .aovs
                .iter()
                .flat_map(|a| &a.buffers)
                .map(|(_, _, b)| b.size())
                .sum::<u64>()
            + self
                .aovs
                .iter()
                .flat_map(|a| &a.coverage)
                .map(CoverageFrame::readback_bytes)
                .sum::<u64>();
        let bins = match &self.drawing {
            Drawing::Tiled(tiled) => tiled.bins_readback_bytes(),
            Drawing::Pass(_) => 0,
        };
        images + bins
    }

    /// Colour attachment `index` as last read back: linear RGBA f32, row 0 at the top.
    pub(crate) fn read(&self, index: usize) -> Result<Vec<f32>> {
        self.with_pixels(index, |pixels| pixels.to_linear())
    }

    /// Calls `f` on colour attachment `index` as last read back, in place in the mapped memory.
    pub(crate) fn with_pixels<R>(
        &self,
        index: usize,
        f: impl FnOnce(FramePixels<'_>) -> R,
    ) -> Result<R> {
        let bytes = self.readbacks[index].mapped()?;
        Ok(pixels_in(self.key.color, bytes, f))
    }

    /// Copies colour attachment 0 as last drawn (by any frame, with readback or not) to the host a
    /// band of rows at a time, through one readback buffer of about `band_bytes` (at least a row),
    /// and calls `f` with each band's first row and pixels, top to bottom: host memory in
    /// proportion to the band, not the image. Each band is one frame of `ring`, waited for before
    /// `f` sees it; the buffer is freed before returning.
    pub(crate) fn stream_rows(
        &self,
        device: &Arc<Device>,
        ring: &mut FrameRing<()>,
        band_bytes: u64,
        f: &mut dyn FnMut(u32, FramePixels<'_>) -> Result<()>,
    ) -> Result<()> {
        if !self.drawn.load(Ordering::Acquire) {
            return Err(crate::Error::InvalidUse {
                what: "Renderer::read_rows".to_string(),
                message: "the scene has not been drawn yet".to_string(),
            });
        }
        let (width, height) = (self.extent.width, self.extent.height);
        let row_bytes = u64::from(width) * self.key.color.bytes_per_pixel();
        let band_rows = (band_bytes / row_bytes).clamp(1, u64::from(height)) as u32;
        let buffer = Buffer::new(
            device,
            &BufferDesc::readback("row band readback", row_bytes * u64::from(band_rows)),
        )?;
        let image = self.output_image();
        let mut first_row = 0;
        while first_row < height {
            let rows = band_rows.min(height - first_row);
            ring.run(|cmd| {
                record_copy(device, cmd, image, (width, first_row, rows), &buffer);
                record_host_barrier(device, cmd);
            })?;
            let len = (row_bytes * u64::from(rows)) as usize;
            let bytes = buffer.mapped()?.get(..len).ok_or(crate::Error::Internal(
                "a row band larger than its readback buffer",
            ))?;
            pixels_in(self.key.color, bytes, |pixels| f(first_row, pixels))?;
            first_row += rows;
        }
        Ok(())
    }

    fn record_pass(
        &self,
        device: &Device,
        layout: &LitLayout,
        cmd: vk::CommandBuffer,
        pass: &Pass,
    ) {
        let target = &pass.target;
        let extent = target.extent;
        let clears = clear_values(&self.clear_colors, self.clear_depth, 0);
        let instance = PassInstance {
            render_pass: target.render_pass.raw(),
            framebuffer: target.framebuffer.raw(),
            extent,
            clears: &clears,
        };
        let lit = LitDraws {
            pipeline: pass.pipeline.raw(),
            pipeline_layout: layout.for_key(&self.key),
            set: self.gpu_scene.set(),
            tile_set: None,
            meshes: &self.gpu_scene.meshes,
            draws: &self.draws,
            area: ViewArea::full(extent),
            material_sets: self.gpu_scene.material_sets(),
            instances: self
                .gpu_scene
                .instance_buffer()
                .filter(|_| self.key.instanced),
        };
        // SAFETY: cmd is recording outside a render pass; every handle is owned by `self` or the
        // renderer and outlives the submission, whose fence the renderer's ring waits.
        unsafe { lit.record_in(device, cmd, &instance) };
    }
}

/// Calls `f` on read-back `bytes` of a `color` target, in place where they are aligned as f32.
fn pixels_in<R>(color: ColorTarget, bytes: &[u8], f: impl FnOnce(FramePixels<'_>) -> R) -> R {
    if color == ColorTarget::Unorm8 {
        return f(FramePixels::Rgba8(bytes));
    }
    // Mapped allocations are at least 4-byte aligned; a copy covers any other case.
    match bytemuck::try_cast_slice::<u8, f32>(bytes) {
        Ok(pixels) => f(FramePixels::Linear(pixels)),
        Err(_) => {
            let pixels: Vec<f32> = bytes
                .chunks_exact(4)
                .map(|c| f32::from_ne_bytes([c[0], c[1], c[2], c[3]]))
                .collect();
            f(FramePixels::Linear(&pixels))
        }
    }
}

/// Copies `rows` of an output image, from `first_row` down, into the start of `buffer`, tightly
/// packed (the render pass's external dependency orders the attachment writes before this transfer
/// read).
fn record_copy(
    device: &Device,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    (width, first_row, rows): (u32, u32, u32),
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
        image_offset: vk::Offset3D {
            x: 0,
            y: first_row as i32,
            z: 0,
        },
        image_extent: vk::Extent3D {
            width,
            height: rows,
            depth: 1,
        },
    };
    // SAFETY: cmd is recording outside a render pass; the image is in TRANSFER_SRC_OPTIMAL (the
    // render pass's final layout).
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

/// Makes the copies' writes (the image's, and the culling pass's tile lists') visible to host
/// reads after the fence.
fn record_host_barrier(device: &Device, cmd: vk::CommandBuffer) {
    let transfer = (
        vk::PipelineStageFlags::TRANSFER,
        vk::AccessFlags::TRANSFER_WRITE,
    );
    let host = (vk::PipelineStageFlags::HOST, vk::AccessFlags::HOST_READ);
    // SAFETY: cmd is recording outside a render pass.
    unsafe { command::memory_barrier(device, cmd, transfer, host) };
}
