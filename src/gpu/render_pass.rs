//! Render passes and framebuffers from descriptions: `render/` says which attachments a pass has,
//! how each is loaded, stored and left, and which dependencies order it; this module assembles the
//! Vulkan structs and owns the result ([`Owned`]).
//!
//! Every pass illum makes has one graphics subpass. Colour and resolve attachments are used in
//! `COLOR_ATTACHMENT_OPTIMAL`; the depth attachment in the layout its description names (a
//! read-only depth pass differs). A framebuffer must be dropped before the views it names, and
//! both before their render pass is no longer compatible — owners hold them in that order.

use std::sync::Arc;

use ash::vk;

use super::device::Device;
use super::handle::{destroy_framebuffer, destroy_render_pass, Owned};
use crate::error::vk_err;
use crate::Result;

/// One attachment: `format` at `samples`, starting `UNDEFINED` with its contents and stencil
/// ignored (`DONT_CARE`) unless the builder methods say otherwise.
pub(crate) fn attachment(
    format: vk::Format,
    samples: vk::SampleCountFlags,
    load: vk::AttachmentLoadOp,
    store: vk::AttachmentStoreOp,
    final_layout: vk::ImageLayout,
) -> vk::AttachmentDescription {
    vk::AttachmentDescription::default()
        .format(format)
        .samples(samples)
        .load_op(load)
        .store_op(store)
        .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
        .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
        .initial_layout(vk::ImageLayout::UNDEFINED)
        .final_layout(final_layout)
}

/// A single-subpass render pass: which of `attachments` are colour, depth and resolve targets.
pub(crate) struct RenderPassDesc<'a> {
    pub(crate) attachments: &'a [vk::AttachmentDescription],
    /// Indices into `attachments`, in the fragment stage's output order.
    pub(crate) colors: &'a [u32],
    /// The depth(-stencil) attachment and its layout during the subpass.
    pub(crate) depth: Option<(u32, vk::ImageLayout)>,
    /// Empty, or one resolve target per colour attachment.
    pub(crate) resolves: &'a [u32],
    pub(crate) dependencies: &'a [vk::SubpassDependency],
}

/// The render pass `desc` describes, named `name`.
pub(crate) fn create_render_pass(
    device: &Arc<Device>,
    desc: &RenderPassDesc,
    name: &str,
) -> Result<Owned<vk::RenderPass>> {
    debug_assert!(desc.resolves.is_empty() || desc.resolves.len() == desc.colors.len());
    let color_refs = color_references(desc.colors);
    let resolve_refs = color_references(desc.resolves);
    let depth_ref = desc
        .depth
        .map(|(attachment, layout)| vk::AttachmentReference { attachment, layout });
    let mut subpass = vk::SubpassDescription::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .color_attachments(&color_refs);
    if let Some(depth_ref) = &depth_ref {
        subpass = subpass.depth_stencil_attachment(depth_ref);
    }
    if !resolve_refs.is_empty() {
        subpass = subpass.resolve_attachments(&resolve_refs);
    }
    let subpasses = [subpass];
    let info = vk::RenderPassCreateInfo::default()
        .attachments(desc.attachments)
        .subpasses(&subpasses)
        .dependencies(desc.dependencies);
    // SAFETY: the create info points at locals and at `desc`, which outlive the call.
    let raw = unsafe { device.raw.create_render_pass(&info, None) }
        .map_err(vk_err("vkCreateRenderPass"))?;
    Ok(Owned::new(device, raw, name, destroy_render_pass))
}

fn color_references(indices: &[u32]) -> Vec<vk::AttachmentReference> {
    indices
        .iter()
        .map(|&attachment| vk::AttachmentReference {
            attachment,
            layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        })
        .collect()
}

/// The early and late fragment tests, where depth and stencil are read and written.
pub(crate) const FRAGMENT_TESTS: vk::PipelineStageFlags = vk::PipelineStageFlags::from_raw(
    vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS.as_raw()
        | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS.as_raw(),
);

/// Writes to colour and depth-stencil attachments.
pub(crate) const ATTACHMENT_WRITES: vk::AccessFlags = vk::AccessFlags::from_raw(
    vk::AccessFlags::COLOR_ATTACHMENT_WRITE.as_raw()
        | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE.as_raw(),
);

/// Every access to colour and depth-stencil attachments.
pub(crate) const ATTACHMENT_ACCESS: vk::AccessFlags = vk::AccessFlags::from_raw(
    ATTACHMENT_WRITES.as_raw()
        | vk::AccessFlags::COLOR_ATTACHMENT_READ.as_raw()
        | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ.as_raw(),
);

/// A dependency of the subpass on what came before the pass: `src`'s stages and accesses
/// before `dst`'s.
pub(crate) fn incoming(
    src: (vk::PipelineStageFlags, vk::AccessFlags),
    dst: (vk::PipelineStageFlags, vk::AccessFlags),
) -> vk::SubpassDependency {
    dependency(vk::SUBPASS_EXTERNAL, 0, src, dst)
}

/// A dependency of what comes after the pass on the subpass.
pub(crate) fn outgoing(
    src: (vk::PipelineStageFlags, vk::AccessFlags),
    dst: (vk::PipelineStageFlags, vk::AccessFlags),
) -> vk::SubpassDependency {
    dependency(0, vk::SUBPASS_EXTERNAL, src, dst)
}

fn dependency(
    from: u32,
    to: u32,
    (src_stages, src_access): (vk::PipelineStageFlags, vk::AccessFlags),
    (dst_stages, dst_access): (vk::PipelineStageFlags, vk::AccessFlags),
) -> vk::SubpassDependency {
    vk::SubpassDependency::default()
        .src_subpass(from)
        .dst_subpass(to)
        .src_stage_mask(src_stages)
        .src_access_mask(src_access)
        .dst_stage_mask(dst_stages)
        .dst_access_mask(dst_access)
}

/// The outgoing dependency of a pass whose colour is copied to the host next: colour writes →
/// transfer reads.
pub(crate) fn color_to_transfer() -> vk::SubpassDependency {
    outgoing(
        (
            vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
            vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
        ),
        (
            vk::PipelineStageFlags::TRANSFER,
            vk::AccessFlags::TRANSFER_READ,
        ),
    )
}

/// A framebuffer of `extent` over `views`, which must match `render_pass`'s attachments in order,
/// format and sample count.
pub(crate) fn create_framebuffer(
    device: &Arc<Device>,
    render_pass: vk::RenderPass,
    views: &[vk::ImageView],
    extent: vk::Extent2D,
    name: &str,
) -> Result<Owned<vk::Framebuffer>> {
    let info = vk::FramebufferCreateInfo::default()
        .render_pass(render_pass)
        .attachments(views)
        .width(extent.width)
        .height(extent.height)
        .layers(1);
    // SAFETY: the views are live and match the render pass's attachments (the caller's contract
    // above); the extent is within the device's framebuffer limits (checked by the callers).
    let raw = unsafe { device.raw.create_framebuffer(&info, None) }
        .map_err(vk_err("vkCreateFramebuffer"))?;
    Ok(Owned::new(device, raw, name, destroy_framebuffer))
}

/// One instance of a render pass: its framebuffer, the render area (the whole `extent`) and the
/// clear values of its attachments in attachment order.
pub(crate) struct PassInstance<'a> {
    /// The render pass.
    pub(crate) render_pass: vk::RenderPass,
    /// A framebuffer made for `render_pass`.
    pub(crate) framebuffer: vk::Framebuffer,
    /// The render area, from the origin.
    pub(crate) extent: vk::Extent2D,
    /// One value per attachment, in order (ignored for attachments that are not cleared).
    pub(crate) clears: &'a [vk::ClearValue],
}

/// The clear values of `colors` colour attachments, then a depth/stencil attachment cleared to
/// `depth` (stencil 0), then `trailing` attachments that are not cleared (resolves).
pub(crate) fn clear_values(
    colors: &[[f32; 4]],
    depth: f32,
    trailing: usize,
) -> Vec<vk::ClearValue> {
    let mut values: Vec<vk::ClearValue> = colors
        .iter()
        .map(|&float32| vk::ClearValue {
            color: vk::ClearColorValue { float32 },
        })
        .collect();
    values.push(vk::ClearValue {
        depth_stencil: vk::ClearDepthStencilValue { depth, stencil: 0 },
    });
    values.extend(std::iter::repeat_n(vk::ClearValue::default(), trailing));
    values
}

/// Records `body` inside `instance` (begin with its clears, inline contents, end): the one place
/// a render pass instance is begun and ended, for every frame illum records.
///
/// # Safety
/// `cmd` is recording, outside a render pass; the render pass and framebuffer are live and
/// compatible, and outlive the submission; `body` records only commands valid inside it.
pub(crate) unsafe fn record_in_pass(
    device: &Device,
    cmd: vk::CommandBuffer,
    instance: &PassInstance<'_>,
    body: impl FnOnce(),
) {
    let begin = vk::RenderPassBeginInfo::default()
        .render_pass(instance.render_pass)
        .framebuffer(instance.framebuffer)
        .render_area(vk::Rect2D {
            offset: vk::Offset2D::default(),
            extent: instance.extent,
        })
        .clear_values(instance.clears);
    // SAFETY: the caller's contract above.
    unsafe {
        device
            .raw
            .cmd_begin_render_pass(cmd, &begin, vk::SubpassContents::INLINE)
    };
    body();
    // SAFETY: the pass was begun just above and `body` left it current.
    unsafe { device.raw.cmd_end_render_pass(cmd) };
}
