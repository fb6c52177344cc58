//! What a pipeline draws into: the colour attachments of a caller's rendering scope and the one
//! illum writes ([`ColorAttachments`]), and how a pipeline's attachments are given (a render pass,
//! or dynamic-rendering formats) with its sample count and depth test (`PassShape`).

use ash::vk;

use crate::{Error, Result};

/// Colour attachments a rendering scope may have (the most any Vulkan device offers in practice;
/// the device's `maxColorAttachments` is checked too).
pub const MAX_COLOR_ATTACHMENTS: usize = 8;

/// The colour attachments of a rendering scope, in order, and the one illum writes. The others
/// are left as they are: illum's pipelines write nothing to them (colour write mask 0), which is
/// what an engine's G-buffer or ID targets expect while another renderer draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ColorAttachments {
    formats: [vk::Format; MAX_COLOR_ATTACHMENTS],
    count: u8,
    illum: u8,
}

impl ColorAttachments {
    /// One colour attachment, illum's.
    pub fn single(format: vk::Format) -> ColorAttachments {
        let mut formats = [vk::Format::UNDEFINED; MAX_COLOR_ATTACHMENTS];
        formats[0] = format;
        ColorAttachments {
            formats,
            count: 1,
            illum: 0,
        }
    }

    /// `formats` in the scope's order (`UNDEFINED` for a location the scope leaves unbound), with
    /// illum writing `formats[illum]`.
    pub fn new(formats: &[vk::Format], illum: usize) -> Result<ColorAttachments> {
        if formats.is_empty() || formats.len() > MAX_COLOR_ATTACHMENTS || illum >= formats.len() {
            return Err(Error::InvalidUse {
                what: "ColorAttachments".to_string(),
                message: format!(
                    "{} attachment(s) with illum's at {illum}: must be 1..={MAX_COLOR_ATTACHMENTS} \
                     attachments and an index among them",
                    formats.len()
                ),
            });
        }
        let mut all = [vk::Format::UNDEFINED; MAX_COLOR_ATTACHMENTS];
        all[..formats.len()].copy_from_slice(formats);
        Ok(ColorAttachments {
            formats: all,
            count: formats.len() as u8,
            illum: illum as u8,
        })
    }

    /// The formats, in the scope's order.
    pub fn formats(&self) -> &[vk::Format] {
        &self.formats[..usize::from(self.count)]
    }

    /// The index of the attachment illum writes.
    pub fn illum(&self) -> usize {
        usize::from(self.illum)
    }

    /// The format of the attachment illum writes.
    pub fn illum_format(&self) -> vk::Format {
        self.formats[self.illum()]
    }
}

/// How a pipeline's attachments are given.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Attachments {
    /// A render pass, or one compatible with it (subpass 0).
    RenderPass(vk::RenderPass),
    /// A caller's dynamic-rendering scope (`VkPipelineRenderingCreateInfo`): its colour
    /// attachments (illum writes one), and the depth and stencil formats (`UNDEFINED` when
    /// absent).
    Dynamic {
        colors: ColorAttachments,
        depth: vk::Format,
        stencil: vk::Format,
    },
}

/// What a pipeline is built against: its attachments, its sample count and number of colour
/// attachments, and the depth test where the caller's target states it.
pub(crate) struct PassShape {
    pub(crate) attachments: Attachments,
    pub(crate) samples: vk::SampleCountFlags,
    pub(crate) color_count: usize,
    /// The depth attachment has a stencil aspect that the pass uses to keep only the first
    /// fragment per pixel (the EQUAL passes of `super::tiled`).
    pub(crate) first_drawn_stencil: bool,
    /// The caller's compare op (its target's [`DepthTest`](super::DepthTest)); `None`: the
    /// key's depth convention's.
    pub(crate) depth_compare: Option<vk::CompareOp>,
}
