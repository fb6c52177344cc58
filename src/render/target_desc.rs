//! The caller's attachments, for [`Renderer::record`](super::Renderer::record): what they are
//! ([`TargetDesc`]: formats, samples, load/store ops, the layouts they arrive in and are left in),
//! which views this frame uses ([`TargetViews`]), and the classic render pass built from a
//! description, with the two external subpass dependencies that are the whole of the pass's
//! synchronisation with the caller's work ([`TargetDesc::subpass_dependencies`]).
//!
//! A classic render pass, as in the headless path: validation layer 1.3.239 applies
//! synchronisation validation to render-pass attachments, not to dynamic rendering.

use std::sync::Arc;

use ash::vk;

use crate::gpu::device::Device;
use crate::gpu::handle::Owned;
use crate::gpu::render_pass::{
    self as gpu_render_pass, attachment, incoming, outgoing, RenderPassDesc, ATTACHMENT_ACCESS,
    ATTACHMENT_WRITES, FRAGMENT_TESTS,
};
use crate::scene::{DepthMode, OutputFormat};
use crate::{Error, Result};

/// The caller's depth convention: the projection illum draws with, the compare op of its depth
/// test and the value a `CLEAR` load op clears to. This, not the scene file's `camera.depth`,
/// decides when illum draws into a caller's target; a scene file that sets `camera.depth` to the
/// other convention is refused rather than drawn against the wrong depth buffer.
#[derive(Debug, Clone, Copy)]
pub struct DepthTest {
    /// `Reversed`: 1 at the near plane, 0 at the far plane (or infinity). `Standard`: 0 at near, 1
    /// at far.
    pub mode: DepthMode,
    /// `GREATER` or `GREATER_OR_EQUAL` for reversed-Z, `LESS` or `LESS_OR_EQUAL` for standard
    /// (the `_OR_EQUAL` ops let illum draw over the caller's own depth pre-pass of the same
    /// surfaces).
    pub compare_op: vk::CompareOp,
    /// What a `CLEAR` depth load op writes (render-pass path only), in 0..=1; the far value of
    /// the convention unless the caller wants otherwise.
    pub clear_value: f32,
}

impl DepthTest {
    /// Reversed-Z: compare `GREATER`, cleared to 0 (illum's headless default).
    pub fn reversed() -> DepthTest {
        DepthTest {
            mode: DepthMode::Reversed,
            compare_op: vk::CompareOp::GREATER,
            clear_value: 0.0,
        }
    }

    /// Standard Z: compare `LESS`, cleared to 1 (OpenGL's and most engines' convention).
    pub fn standard() -> DepthTest {
        DepthTest {
            mode: DepthMode::Standard,
            compare_op: vk::CompareOp::LESS,
            clear_value: 1.0,
        }
    }

    /// The default test of `mode`: [`DepthTest::reversed`] or [`DepthTest::standard`].
    pub fn of(mode: DepthMode) -> DepthTest {
        match mode {
            DepthMode::Reversed => DepthTest::reversed(),
            DepthMode::Standard => DepthTest::standard(),
        }
    }

    /// Refuses a compare op of the other convention and a clear value outside 0..=1, naming
    /// `field`.
    pub(crate) fn check(&self, field: &str) -> Result<()> {
        let allowed = match self.mode {
            DepthMode::Reversed => [vk::CompareOp::GREATER, vk::CompareOp::GREATER_OR_EQUAL],
            DepthMode::Standard => [vk::CompareOp::LESS, vk::CompareOp::LESS_OR_EQUAL],
        };
        if !allowed.contains(&self.compare_op) {
            return Err(invalid(
                &format!("{field}.compare_op"),
                format!(
                    "{:?} does not fit {:?} depth: use {:?} or {:?}",
                    self.compare_op, self.mode, allowed[0], allowed[1]
                ),
            ));
        }
        if !(0.0..=1.0).contains(&self.clear_value) {
            return Err(invalid(
                &format!("{field}.clear_value"),
                format!("{} is out of range: must be in 0..=1", self.clear_value),
            ));
        }
        Ok(())
    }
}

impl PartialEq for DepthTest {
    fn eq(&self, other: &DepthTest) -> bool {
        self.mode == other.mode
            && self.compare_op == other.compare_op
            && self.clear_value.to_bits() == other.clear_value.to_bits()
    }
}

impl Eq for DepthTest {}

impl std::hash::Hash for DepthTest {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.mode.hash(state);
        self.compare_op.hash(state);
        self.clear_value.to_bits().hash(state);
    }
}

/// One attachment of the caller's target: its format, what the pass does with its contents on
/// entry and exit, and its layouts.
///
/// The pass transitions the image from `initial_layout` to the subpass layout
/// (`COLOR_ATTACHMENT_OPTIMAL`, or `DEPTH_STENCIL_ATTACHMENT_OPTIMAL` for depth) and, at its end,
/// to `final_layout`, within the render pass, ordered by its subpass dependencies. The image must
/// be in `initial_layout` when the pass begins (or `initial_layout` is `UNDEFINED`, and its
/// contents are discarded).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct AttachmentDesc {
    /// The view's format.
    pub format: vk::Format,
    /// `CLEAR`: to the scene's background (colour; alpha 1) or to [`DepthTest::clear_value`]
    /// (depth; stencil, if any, to 0). `LOAD`: keep what is there (drawn with the convention
    /// [`TargetDesc::depth_test`] states).
    /// `DONT_CARE`: for a resolve attachment, which is fully written.
    pub load_op: vk::AttachmentLoadOp,
    /// `STORE` keeps the result; `DONT_CARE` lets the driver discard it (a multisampled colour that
    /// is resolved, a depth buffer nobody reads afterwards).
    pub store_op: vk::AttachmentStoreOp,
    /// The layout the image is in when the pass begins; `UNDEFINED` discards the contents (not
    /// allowed with `LOAD`).
    pub initial_layout: vk::ImageLayout,
    /// The layout the pass leaves the image in; not `UNDEFINED` or `PREINITIALIZED`.
    pub final_layout: vk::ImageLayout,
}

impl AttachmentDesc {
    /// Cleared on entry (contents discarded: `UNDEFINED` initial layout), stored, left in
    /// `final_layout`.
    pub fn cleared(format: vk::Format, final_layout: vk::ImageLayout) -> AttachmentDesc {
        AttachmentDesc {
            format,
            load_op: vk::AttachmentLoadOp::CLEAR,
            store_op: vk::AttachmentStoreOp::STORE,
            initial_layout: vk::ImageLayout::UNDEFINED,
            final_layout,
        }
    }
}

/// What the caller's colour, depth and (optional) resolve attachments are. Render passes are cached
/// per distinct description, pipelines per specialisation and render-pass compatibility (formats
/// and samples), so a description can be built anew every frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TargetDesc {
    /// Samples of the colour and depth attachments: 1, 2, 4 or 8, offered by the device for both
    /// (see [`DeviceInfo::sample_counts`](crate::gpu::DeviceInfo::sample_counts)). This, not the
    /// scene's `image.samples`, decides.
    pub samples: u32,
    /// The colour attachment (a float format keeps per-vertex colours unclamped; any other clamps
    /// them at the vertices, as the 8-bit outputs do).
    pub color: AttachmentDesc,
    /// The depth (or depth/stencil) attachment. Stencil load and store follow the depth ops.
    pub depth: AttachmentDesc,
    /// A single-sampled attachment the colour is resolved into at the end of the subpass (only
    /// with `samples > 1`; same format as `color`).
    pub resolve: Option<AttachmentDesc>,
    /// The depth attachment's convention.
    pub depth_test: DepthTest,
}

impl TargetDesc {
    /// Single-sampled: colour cleared and stored, left in `COLOR_ATTACHMENT_OPTIMAL`; depth cleared
    /// and discarded, left in `DEPTH_STENCIL_ATTACHMENT_OPTIMAL`, with the convention `depth_test`.
    /// Adjust the fields to taste.
    pub fn new(
        color_format: vk::Format,
        depth_format: vk::Format,
        depth_test: DepthTest,
    ) -> TargetDesc {
        TargetDesc {
            samples: 1,
            color: AttachmentDesc::cleared(color_format, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL),
            depth: AttachmentDesc {
                store_op: vk::AttachmentStoreOp::DONT_CARE,
                ..AttachmentDesc::cleared(
                    depth_format,
                    vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
                )
            },
            resolve: None,
            depth_test,
        }
    }

    /// The render pass's two external subpass dependencies, which are all the synchronisation
    /// illum records. Everything else between the caller's work and the pass is the caller's to
    /// synchronise (a barrier, or a semaphore between submissions).
    ///
    /// 1. `EXTERNAL → 0`: source stages `COLOR_ATTACHMENT_OUTPUT | EARLY_FRAGMENT_TESTS |
    ///    LATE_FRAGMENT_TESTS | FRAGMENT_SHADER | TRANSFER`, source access
    ///    `COLOR_ATTACHMENT_WRITE | DEPTH_STENCIL_ATTACHMENT_WRITE | TRANSFER_WRITE`; destination
    ///    stages `COLOR_ATTACHMENT_OUTPUT | EARLY_FRAGMENT_TESTS | LATE_FRAGMENT_TESTS`, destination
    ///    access attachment reads and writes. Earlier commands in the same queue that wrote the
    ///    images as attachments or by transfer (a clear, a copy), or read them in a fragment shader
    ///    or by transfer (the previous frame sampling or copying them), are ordered before the
    ///    layout transition and the pass's loads. Other earlier uses (compute, vertex shaders) need
    ///    the caller's barrier.
    /// 2. `0 → EXTERNAL`: source stages `COLOR_ATTACHMENT_OUTPUT | EARLY_FRAGMENT_TESTS |
    ///    LATE_FRAGMENT_TESTS`, source access `COLOR_ATTACHMENT_WRITE |
    ///    DEPTH_STENCIL_ATTACHMENT_WRITE`; destination stages `FRAGMENT_SHADER | TRANSFER |
    ///    COLOR_ATTACHMENT_OUTPUT | EARLY_FRAGMENT_TESTS | LATE_FRAGMENT_TESTS`, destination access
    ///    `SHADER_READ | TRANSFER_READ | TRANSFER_WRITE` and attachment reads and writes. Later
    ///    commands that sample the images in a fragment shader, copy or blit them, or use them as
    ///    attachments see the pass's results in `final_layout`. Compute, presentation (wait on a
    ///    semaphore signalled after the pass) and host reads need the caller's synchronisation.
    pub fn subpass_dependencies() -> [vk::SubpassDependency; 2] {
        let attachment_stages = vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT | FRAGMENT_TESTS;
        let around = attachment_stages
            | vk::PipelineStageFlags::FRAGMENT_SHADER
            | vk::PipelineStageFlags::TRANSFER;
        [
            incoming(
                (around, ATTACHMENT_WRITES | vk::AccessFlags::TRANSFER_WRITE),
                (attachment_stages, ATTACHMENT_ACCESS),
            ),
            outgoing(
                (attachment_stages, ATTACHMENT_WRITES),
                (
                    around,
                    ATTACHMENT_ACCESS
                        | vk::AccessFlags::SHADER_READ
                        | vk::AccessFlags::TRANSFER_READ
                        | vk::AccessFlags::TRANSFER_WRITE,
                ),
            ),
        ]
    }

    /// What makes pipelines compatible across descriptions: formats, sample counts and the depth
    /// test.
    pub(crate) fn shape(&self) -> ShapeKey {
        ShapeKey {
            color: self.color.format,
            depth: self.depth.format,
            resolve: self.resolve.map(|r| r.format),
            samples: self.samples,
            compare: self.depth_test.compare_op,
            dynamic_stencil: None,
            colors: crate::render::attachments::ColorAttachments::single(self.color.format),
        }
    }
}

/// Whether per-vertex colours are clamped at the vertices in a `format` attachment (any non-float
/// format).
pub(crate) fn clamps(format: vk::Format) -> bool {
    !is_float(format)
}

/// The output encoding a `format` colour attachment stores, for the default culling bound
/// ([`OutputFormat::half_step`]): sRGB formats encode, the others store linear values
/// (8-bit or finer).
pub(crate) fn encoding(format: vk::Format) -> OutputFormat {
    match format {
        vk::Format::R8G8B8A8_SRGB
        | vk::Format::B8G8R8A8_SRGB
        | vk::Format::A8B8G8R8_SRGB_PACK32
        | vk::Format::R8G8B8_SRGB
        | vk::Format::B8G8R8_SRGB => OutputFormat::Srgb8,
        _ if is_float(format) => OutputFormat::Rgba32f,
        _ => OutputFormat::Rgba8,
    }
}

/// The image views the pass renders to this frame, and their size. Framebuffers are cached per
/// views and extent; tell the renderer before destroying a view
/// ([`Renderer::forget_view`](super::Renderer::forget_view)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TargetViews {
    /// Size of every view, pixels; also the render area, viewport and the projection's aspect.
    pub extent: vk::Extent2D,
    /// A 2D single-layer view of the colour image (usage `COLOR_ATTACHMENT`).
    pub color: vk::ImageView,
    /// A 2D single-layer view of the depth image (usage `DEPTH_STENCIL_ATTACHMENT`).
    pub depth: vk::ImageView,
    /// The resolve image's view, exactly when [`TargetDesc::resolve`] is set.
    pub resolve: Option<vk::ImageView>,
}

impl TargetViews {
    pub(crate) fn uses(&self, view: vk::ImageView) -> bool {
        self.color == view || self.depth == view || self.resolve == Some(view)
    }
}

/// What a pipeline for a caller's target is built against: render-pass compatibility (or the
/// dynamic-rendering formats) and the depth test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) struct ShapeKey {
    pub(crate) color: vk::Format,
    pub(crate) depth: vk::Format,
    pub(crate) resolve: Option<vk::Format>,
    pub(crate) samples: u32,
    pub(crate) compare: vk::CompareOp,
    /// `Some(stencil format)` for a dynamic-rendering scope, `None` for a render pass.
    pub(crate) dynamic_stencil: Option<vk::Format>,
    /// Every colour attachment of a dynamic-rendering scope and the one illum writes; `color`
    /// alone for a render pass.
    pub(crate) colors: crate::render::attachments::ColorAttachments,
}

fn is_float(format: vk::Format) -> bool {
    matches!(
        format,
        vk::Format::R16G16B16A16_SFLOAT
            | vk::Format::R32G32B32A32_SFLOAT
            | vk::Format::R16G16B16_SFLOAT
            | vk::Format::R32G32B32_SFLOAT
            | vk::Format::B10G11R11_UFLOAT_PACK32
            | vk::Format::E5B9G9R9_UFLOAT_PACK32
            | vk::Format::R64G64B64A64_SFLOAT
    )
}

pub(crate) fn has_stencil(format: vk::Format) -> bool {
    matches!(
        format,
        vk::Format::D16_UNORM_S8_UINT
            | vk::Format::D24_UNORM_S8_UINT
            | vk::Format::D32_SFLOAT_S8_UINT
    )
}

pub(crate) fn invalid(what: &str, message: String) -> Error {
    Error::InvalidUse {
        what: what.to_string(),
        message,
    }
}

/// Refuses a sample count the device does not offer for colour and depth, naming `field`.
pub(crate) fn check_samples(device: &Device, field: &str, samples: u32) -> Result<()> {
    if !device.info.sample_counts.contains(&samples) {
        return Err(invalid(
            field,
            format!(
                "{samples} samples are not offered by {} for colour and depth (it has {:?})",
                device.info.name, device.info.sample_counts
            ),
        ));
    }
    Ok(())
}

/// Refuses a `format` that the device cannot use as `needed` with optimal tiling, naming `field`.
pub(crate) fn check_format(
    device: &Device,
    field: &str,
    format: vk::Format,
    needed: vk::FormatFeatureFlags,
) -> Result<()> {
    if !crate::gpu::properties::optimal_tiling_supports(device, format, needed) {
        return Err(invalid(
            field,
            format!(
                "{format:?} is not usable as a {needed:?} on {}",
                device.info.name
            ),
        ));
    }
    Ok(())
}

/// Refuses descriptions Vulkan would reject, naming the field, before anything is created.
fn check(device: &Device, desc: &TargetDesc) -> Result<()> {
    check_samples(device, "TargetDesc.samples", desc.samples)?;
    desc.depth_test.check("TargetDesc.depth_test")?;
    let attachments = [
        (
            "color",
            Some(desc.color),
            vk::FormatFeatureFlags::COLOR_ATTACHMENT,
        ),
        (
            "depth",
            Some(desc.depth),
            vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT,
        ),
        (
            "resolve",
            desc.resolve,
            vk::FormatFeatureFlags::COLOR_ATTACHMENT,
        ),
    ];
    for (name, attachment, needed) in attachments {
        let Some(a) = attachment else { continue };
        let what = |field: &str| format!("TargetDesc.{name}.{field}");
        check_format(device, &what("format"), a.format, needed)?;
        if a.load_op == vk::AttachmentLoadOp::LOAD && a.initial_layout == vk::ImageLayout::UNDEFINED
        {
            return Err(invalid(
                &what("initial_layout"),
                "UNDEFINED discards the contents, so LOAD has nothing to load".to_string(),
            ));
        }
        if matches!(
            a.final_layout,
            vk::ImageLayout::UNDEFINED | vk::ImageLayout::PREINITIALIZED
        ) {
            return Err(invalid(
                &what("final_layout"),
                format!("{:?} cannot be a final layout", a.final_layout),
            ));
        }
    }
    if let Some(resolve) = desc.resolve {
        if desc.samples == 1 {
            return Err(invalid(
                "TargetDesc.resolve",
                "a resolve attachment needs a multisampled colour (samples > 1)".to_string(),
            ));
        }
        if resolve.format != desc.color.format {
            return Err(invalid(
                "TargetDesc.resolve.format",
                format!(
                    "{:?} differs from the colour format {:?}",
                    resolve.format, desc.color.format
                ),
            ));
        }
    }
    Ok(())
}

/// The render pass for `desc`: colour (0), depth (1) and resolve (2) attachments, one subpass,
/// [`TargetDesc::subpass_dependencies`].
pub(crate) fn create_render_pass(
    device: &Arc<Device>,
    desc: &TargetDesc,
) -> Result<Owned<vk::RenderPass>> {
    check(device, desc)?;
    let samples = vk::SampleCountFlags::from_raw(desc.samples);
    let describe = |a: &AttachmentDesc, samples, stencil: bool| {
        let described = attachment(a.format, samples, a.load_op, a.store_op, a.final_layout)
            .initial_layout(a.initial_layout);
        if stencil {
            described
                .stencil_load_op(a.load_op)
                .stencil_store_op(a.store_op)
        } else {
            described
        }
    };
    let mut attachments = vec![
        describe(&desc.color, samples, false),
        describe(&desc.depth, samples, has_stencil(desc.depth.format)),
    ];
    if let Some(resolve) = &desc.resolve {
        attachments.push(describe(resolve, vk::SampleCountFlags::TYPE_1, false));
    }
    let resolves: &[u32] = if desc.resolve.is_some() { &[2] } else { &[] };
    let dependencies = TargetDesc::subpass_dependencies();
    let pass = RenderPassDesc {
        attachments: &attachments,
        colors: &[0],
        depth: Some((1, vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL)),
        resolves,
        dependencies: &dependencies,
    };
    // `check` ruled out what the valid usage forbids and can be checked here.
    gpu_render_pass::create_render_pass(device, &pass, "embedded render pass")
}

/// A framebuffer over `views` for a render pass made from `desc`.
pub(crate) fn create_framebuffer(
    device: &Arc<Device>,
    render_pass: vk::RenderPass,
    desc: &TargetDesc,
    views: &TargetViews,
) -> Result<Owned<vk::Framebuffer>> {
    if desc.resolve.is_some() != views.resolve.is_some() {
        return Err(invalid(
            "TargetViews.resolve",
            "must be given exactly when TargetDesc.resolve is".to_string(),
        ));
    }
    let vk::Extent2D { width, height } = views.extent;
    let info = &device.info;
    let (max_width, max_height) = (info.max_framebuffer_width, info.max_framebuffer_height);
    if width == 0 || height == 0 || width > max_width || height > max_height {
        return Err(invalid(
            "TargetViews.extent",
            format!(
                "{width}x{height} is out of range: must be 1..={max_width} x 1..={max_height} \
                 (maxFramebufferWidth, maxFramebufferHeight of {})",
                info.name
            ),
        ));
    }
    let attachments: Vec<vk::ImageView> = [views.color, views.depth]
        .into_iter()
        .chain(views.resolve)
        .collect();
    gpu_render_pass::create_framebuffer(
        device,
        render_pass,
        &attachments,
        views.extent,
        "embedded framebuffer",
    )
}
