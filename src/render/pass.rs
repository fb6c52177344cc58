//! A render pass instance for one pipeline key and image size: the target (attachments, render
//! pass, framebuffer) and the specialised pipeline. Shared (`Arc`) by every frame drawn with the same
//! key and size; frames in flight on one queue reuse its attachments in submission order, which the
//! render pass's external dependencies make safe (each frame's clears wait for the previous frame's
//! copies and attachment writes). A key with `coverage` under MSAA also has the coverage pass's
//! pipeline (`super::coverage`).

use std::sync::Arc;

use ash::vk;

use super::coverage::CoveragePipeline;
use super::lit_pass::{create_pipeline_for, LitLayout, PipelineKey};
use super::target::RenderTarget;
use crate::gpu::device::Device;
use crate::gpu::handle::Owned;
use crate::Result;

pub(crate) struct Pass {
    // Drop order: the pipeline, then the target whose render pass it was built against.
    pub(crate) pipeline: Owned<vk::Pipeline>,
    pub(crate) target: RenderTarget,
    /// The coverage pass's pipeline: only for coverage under MSAA.
    pub(crate) coverage: Option<CoveragePipeline>,
}

impl Pass {
    /// `names` names the colour attachments.
    pub(crate) fn new(
        device: &Arc<Device>,
        layout: &LitLayout,
        key: &PipelineKey,
        extent: vk::Extent2D,
        names: &[&str],
    ) -> Result<Pass> {
        let target = RenderTarget::new(device, extent, key.samples, key.color, (names, key.aov))?;
        let pipeline = create_pipeline_for(device, layout, &target.pass_shape(), key)?;
        let coverage = if key.aov.coverage_samples() {
            Some(CoveragePipeline::new(device, &layout.cache)?)
        } else {
            None
        };
        Ok(Pass {
            pipeline,
            target,
            coverage,
        })
    }
}
