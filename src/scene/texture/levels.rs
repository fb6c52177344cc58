//! Decoding an image into RGBA8 texels and building its mip chain, the same for the GPU upload and
//! the f64 reference. A mip level is a 2x2 box filter of the level above, averaged in linear light
//! for sRGB maps and stored in the map's own encoding (`docs/scene-format.md`, "Textures"):
//! level `k + 1` is `max(1, w / 2) x max(1, h / 2)` (rounded down), and its texel `(i, j)` averages
//! texels `(2i + a, 2j + b)`, `a, b` in {0, 1}, of level `k`, clamped to its size. There are
//! `floor(log2(max(w, h))) + 1` levels, down to 1x1, as Vulkan counts them.

use super::{codec, TextureImage, TexturePixels};

/// One mip level: RGBA8 texels, row 0 at the top (UV (0, 0) is the top-left texel).
#[derive(Debug, Clone, PartialEq)]
pub struct Level {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// `width * height * 4` bytes.
    pub rgba: Vec<u8>,
}

/// `image`'s texels as RGBA8: decoded (PNG or JPEG, feature `images`), or as given. Each channel
/// as stored (8-bit and 16-bit channels rounded to 8 bits). Fails with a message that says why
/// (not PNG or JPEG, damaged, larger than `max_size` in either dimension, RGBA8 bytes that do not
/// make `width` x `height` texels, a build without the `images` feature for an encoded image).
pub fn decode(image: &TextureImage, max_size: u32) -> Result<Level, String> {
    match &image.pixels {
        TexturePixels::Encoded(encoded) => codec::decode(encoded, max_size),
        TexturePixels::Rgba8(rgba) => {
            let (width, height) = (image.width, image.height);
            if width == 0 || height == 0 || width > max_size || height > max_size {
                return Err(format!(
                    "the image is {width} x {height} texels: each side must be in 1..={max_size}"
                ));
            }
            if rgba.len() as u64 != u64::from(width) * u64::from(height) * 4 {
                return Err(format!(
                    "{} bytes of RGBA8 texels do not make {width} x {height} texels",
                    rgba.len()
                ));
            }
            Ok(Level {
                width,
                height,
                rgba: rgba.to_vec(),
            })
        }
    }
}

/// The sRGB transfer function's inverse, exactly (IEC 61966-2-1), for an 8-bit code.
pub fn srgb_to_linear(code: u8) -> f64 {
    let c = f64::from(code) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// A linear value in [0, 1] as the nearest 8-bit sRGB code.
fn linear_to_srgb(linear: f64) -> u8 {
    let l = linear.clamp(0.0, 1.0);
    let c = if l <= 0.0031308 {
        l * 12.92
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    };
    (c * 255.0 + 0.5).floor() as u8
}

/// Every level of `base`'s mip chain, `base` first (module doc). `srgb`: the colour channels are
/// sRGB-encoded, so they are averaged in linear light; alpha is always linear.
pub fn mip_chain(base: Level, srgb: bool) -> Vec<Level> {
    let mut levels = vec![base];
    loop {
        let above = &levels[levels.len() - 1];
        if above.width == 1 && above.height == 1 {
            break;
        }
        let next = downsample(above, srgb);
        levels.push(next);
    }
    levels
}

fn downsample(above: &Level, srgb: bool) -> Level {
    let (w, h) = ((above.width / 2).max(1), (above.height / 2).max(1));
    let texel = |x: u32, y: u32, c: usize| {
        let x = x.min(above.width - 1) as usize;
        let y = y.min(above.height - 1) as usize;
        above.rgba[(y * above.width as usize + x) * 4 + c]
    };
    let mut rgba = Vec::with_capacity(w as usize * h as usize * 4);
    for j in 0..h {
        for i in 0..w {
            let corners = [
                (2 * i, 2 * j),
                (2 * i + 1, 2 * j),
                (2 * i, 2 * j + 1),
                (2 * i + 1, 2 * j + 1),
            ];
            for c in 0..4 {
                if srgb && c < 3 {
                    let sum: f64 = corners
                        .iter()
                        .map(|&(x, y)| srgb_to_linear(texel(x, y, c)))
                        .sum();
                    rgba.push(linear_to_srgb(sum / 4.0));
                } else {
                    let sum: u32 = corners
                        .iter()
                        .map(|&(x, y)| u32::from(texel(x, y, c)))
                        .sum();
                    rgba.push(((sum + 2) / 4) as u8);
                }
            }
        }
    }
    Level {
        width: w,
        height: h,
        rgba,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rgba8_images_decode_to_their_own_texels_and_are_checked() {
        let texels: Vec<u8> = (0..2 * 3 * 4).map(|i| i as u8 * 10).collect();
        let image = TextureImage::from_rgba8("checker", 2, 3, texels.clone()).expect("2 x 3");
        let level = decode(&image, 16).expect("decoded");
        assert_eq!(
            (level.width, level.height, level.rgba),
            (2, 3, texels.clone())
        );
        // Over the device's size, or bytes that do not match (a field edited after making it).
        assert!(decode(&image, 2)
            .unwrap_err()
            .contains("each side must be in 1..=2"));
        let mut edited = image.clone();
        edited.width = 3;
        assert!(decode(&edited, 16)
            .unwrap_err()
            .contains("24 bytes of RGBA8 texels"));
        // The constructor refuses what decode would.
        for (w, h, len, expected) in [
            (0, 3, 0, "0 x 3 texels"),
            (
                2,
                3,
                23,
                "23 bytes of RGBA8 texels, where 2 x 3 texels take 24",
            ),
            (
                crate::scene::MAX_IMAGE_SIZE + 1,
                1,
                0,
                "each side must be in 1..=16384",
            ),
        ] {
            let error = TextureImage::from_rgba8("bad", w, h, vec![0u8; len]).unwrap_err();
            assert!(matches!(error, crate::Error::InvalidUse { .. }));
            assert!(error.to_string().contains(expected), "{error}");
        }
    }

    #[test]
    fn srgb_codes_round_trip() {
        for code in 0..=255u8 {
            assert_eq!(linear_to_srgb(srgb_to_linear(code)), code);
        }
        assert_eq!(srgb_to_linear(0), 0.0);
        assert_eq!(srgb_to_linear(255), 1.0);
    }

    #[test]
    fn the_chain_halves_down_to_one_texel_and_averages_in_linear_light() {
        // 5 x 2: levels 5x2, 2x1, 1x1.
        let base = Level {
            width: 5,
            height: 2,
            rgba: (0..5 * 2)
                .flat_map(|i| [0, 255, (i * 20) as u8, 255])
                .collect(),
        };
        let chain = mip_chain(base, true);
        let sizes: Vec<(u32, u32)> = chain.iter().map(|l| (l.width, l.height)).collect();
        assert_eq!(sizes, [(5, 2), (2, 1), (1, 1)]);
        // Black and white average to linear 0.5, sRGB code 188, not 128.
        let half = Level {
            width: 2,
            height: 1,
            rgba: vec![0, 0, 0, 0, 255, 255, 255, 255],
        };
        let chain = mip_chain(half.clone(), true);
        assert_eq!(chain[1].rgba, [188, 188, 188, 128]);
        // A linear map averages its codes.
        let chain = mip_chain(half, false);
        assert_eq!(chain[1].rgba, [128, 128, 128, 128]);
    }
}
