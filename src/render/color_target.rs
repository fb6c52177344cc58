//! The lit colour attachment's format ([`ColorTarget`]): f32, or 8-bit UNORM for `rgba8` output.

use ash::vk;

/// The lit colour attachment's format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ColorTarget {
    /// RGBA32F: the unquantised frame is read back and the host quantises it in f64 (the default;
    /// what the accuracy figures and the f32 readback rely on).
    #[default]
    Float32,
    /// R8G8B8A8_UNORM, for `rgba8` output: the GPU clamps and rounds each channel, a quarter of the
    /// bytes per pixel to clear, write and read back (on lavapipe, whose clear copies wide pixels
    /// one at a time, the cheaper target). The read-back image holds k / 255.
    Unorm8,
}

impl ColorTarget {
    /// The cheapest target that renders `format` within the contract's 1 LSB: `Unorm8` for
    /// `rgba8`, else `Float32` (sRGB encoding and rgba32f stay on the host, in f64).
    pub fn for_output(format: crate::scene::OutputFormat) -> ColorTarget {
        match format {
            crate::scene::OutputFormat::Rgba8 => ColorTarget::Unorm8,
            _ => ColorTarget::Float32,
        }
    }

    pub(crate) fn format(self) -> vk::Format {
        match self {
            ColorTarget::Float32 => vk::Format::R32G32B32A32_SFLOAT,
            ColorTarget::Unorm8 => vk::Format::R8G8B8A8_UNORM,
        }
    }

    pub(crate) fn bytes_per_pixel(self) -> u64 {
        match self {
            ColorTarget::Float32 => 16,
            ColorTarget::Unorm8 => 4,
        }
    }
}
