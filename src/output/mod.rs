//! Output: how rendered linear RGBA f32 values become file contents, and how files are written.
//!
//! - rgba8: clamp to [0, 1], round to the nearest 8-bit value (PNG).
//! - srgb8: clamp, sRGB-encode the colour channels (alpha stays linear), round (PNG).
//! - rgba32f: the values unchanged (OpenEXR).
//!
//! Files are written atomically: into a temporary file in the destination's folder, flushed and
//! synced, then renamed over the destination. A failed write leaves no file at the destination and
//! no temporary file behind.
//!
//! A PNG can also be written from rows that arrive a band at a time (`write_rgba8_rows`, the
//! same bytes as `write_rgba8`), so a large image is encoded without a whole copy of its pixels.
//!
//! The conversions are in the lean core; the PNG and OpenEXR writers (`write_image`,
//! `write_rgba8`, `write_rgba8_rows`) need the `images` cargo feature (the `image` crate's
//! codecs). [`write_bytes_atomically`] is in the core: the pipeline cache writes through it.

pub mod aov;
mod atomic;
#[cfg(feature = "images")]
mod encode;
#[cfg(feature = "images")]
mod png_rows;

use std::path::Path;

use crate::scene::OutputFormat;
use crate::{Error, Result};

pub use atomic::{remove_stale_temp_files, write_bytes_atomically};
#[cfg(feature = "images")]
pub use encode::{write_image, write_rgba8, write_rgba8_rows};
#[cfg(feature = "images")]
pub use png_rows::RowSource;

/// Clamps to [0, 1] and rounds to the nearest 8-bit value (UNORM conversion); the one exact tie, 0.5
/// (127.5 LSB), rounds up. NaN becomes 0, like a value below range, so that a NaN shows as black
/// rather than as an arbitrary value.
pub fn quantize_unorm8(v: f32) -> u8 {
    // max/min ignore a NaN operand, so NaN becomes 0. v * 255 is exact in f64 (24 + 8 bits), and
    // so is adding 0.5 for every v whose result can reach 1 (v >= 2^-9: both terms are multiples of
    // 2^-32), so truncating is exact round-half-up.
    // Not `clamp`: it keeps a NaN, which `to_int_unchecked` must not see.
    #[allow(clippy::manual_clamp)]
    let x = f64::from(v.max(0.0).min(1.0)) * 255.0 + 0.5;
    // SAFETY: x is finite and in [0.5, 255.5], so its truncation fits in a u8. The unchecked
    // conversion lets the image-wide loop vectorise (a saturating `as` does not).
    unsafe { x.to_int_unchecked::<u8>() }
}
/// The sRGB OETF (IEC 61966-2-1), linear to encoded, evaluated in f64. Meant for [0, 1]; below 0 it
/// continues the linear segment, above 1 the power curve; NaN stays NaN.
pub fn srgb_encode(linear: f32) -> f32 {
    let x = f64::from(linear);
    let encoded = if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    };
    encoded as f32
}

/// One RGBA pixel as an 8-bit format stores it. For rgba32f, the clamped and rounded value (used to
/// compare float images in 8-bit units).
pub fn quantize_pixel(rgba: [f32; 4], format: OutputFormat) -> [u8; 4] {
    let [r, g, b, a] = rgba;
    let color = |c: f32| match format {
        // A NaN survives the clamp and the encoding, and quantises to 0.
        OutputFormat::Srgb8 => quantize_unorm8(srgb_encode(c.clamp(0.0, 1.0))),
        OutputFormat::Rgba8 | OutputFormat::Rgba32f => quantize_unorm8(c),
    };
    [color(r), color(g), color(b), quantize_unorm8(a)]
}

/// The format for an output file: `.png` is rgba8 unless srgb8 is requested, `.exr` is rgba32f
/// (extensions compare case-insensitively). A requested format the extension cannot hold, or an
/// unknown extension, is an [`Error::Output`].
pub fn format_for_path(path: &Path, requested: Option<OutputFormat>) -> Result<OutputFormat> {
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let fail = |message: String| Error::Output {
        path: path.to_path_buf(),
        message,
    };
    match (extension.as_deref(), requested) {
        (Some("png"), None) => Ok(OutputFormat::Rgba8),
        (Some("png"), Some(f @ (OutputFormat::Rgba8 | OutputFormat::Srgb8))) => Ok(f),
        (Some("png"), Some(OutputFormat::Rgba32f)) => Err(fail(
            "format \"rgba32f\" is written as OpenEXR: name the output file .exr".to_string(),
        )),
        (Some("exr"), None | Some(OutputFormat::Rgba32f)) => Ok(OutputFormat::Rgba32f),
        (Some("exr"), Some(f)) => Err(fail(format!(
            "format \"{}\" is written as PNG: name the output file .png",
            format_name(f)
        ))),
        _ => Err(fail(
            "unknown output file extension: use .png (rgba8, srgb8) or .exr (rgba32f)".to_string(),
        )),
    }
}

/// Linear RGBA f32 pixels as `format` stores them in 8 bits ([`quantize_pixel`] for each pixel).
pub fn quantize_image(rgba: &[f32], format: OutputFormat) -> Vec<u8> {
    match format {
        // Every channel alike: a plain loop the compiler vectorises.
        OutputFormat::Rgba8 | OutputFormat::Rgba32f => {
            rgba.iter().map(|&v| quantize_unorm8(v)).collect()
        }
        OutputFormat::Srgb8 => rgba
            .chunks_exact(4)
            .flat_map(|p| quantize_pixel([p[0], p[1], p[2], p[3]], format))
            .collect(),
    }
}

fn format_name(format: OutputFormat) -> &'static str {
    match format {
        OutputFormat::Rgba8 => "rgba8",
        OutputFormat::Srgb8 => "srgb8",
        OutputFormat::Rgba32f => "rgba32f",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    /// The largest f32 below a positive value, and the smallest f32 at or above it.
    fn f32_around(x: f64) -> (f32, f32) {
        let near = x as f32;
        let (below, above) = if f64::from(near) == x {
            (f32::from_bits(near.to_bits() - 1), near)
        } else if f64::from(near) < x {
            (near, f32::from_bits(near.to_bits() + 1))
        } else {
            (f32::from_bits(near.to_bits() - 1), near)
        };
        assert!(f64::from(below) < x && x <= f64::from(above));
        (below, above)
    }

    fn temp_dir() -> tempfile::TempDir {
        tempfile::tempdir().expect("a temporary directory")
    }

    fn entries(dir: &Path) -> Vec<PathBuf> {
        let list = std::fs::read_dir(dir).expect("readable directory");
        list.map(|e| e.expect("directory entry").path()).collect()
    }

    #[test]
    fn unorm8_rounds_to_nearest_at_every_boundary() {
        // The one boundary that is an f32: 127.5 / 255 = 0.5. Ties round up (away from zero).
        assert_eq!(quantize_unorm8(0.5), 128);
        for k in 0..255u8 {
            let (below, above) = f32_around((f64::from(k) + 0.5) / 255.0);
            assert_eq!(quantize_unorm8(below), k);
            assert_eq!(quantize_unorm8(above), k + 1);
            assert_eq!(quantize_unorm8(f32::from(k) / 255.0), k);
        }
        assert_eq!(quantize_unorm8(1.0), 255);
    }

    #[test]
    fn unorm8_clamps_and_maps_nan_to_zero() {
        assert_eq!(quantize_unorm8(1.5), 255);
        assert_eq!(quantize_unorm8(f32::INFINITY), 255);
        assert_eq!(quantize_unorm8(-0.25), 0);
        assert_eq!(quantize_unorm8(-0.0), 0);
        assert_eq!(quantize_unorm8(f32::NEG_INFINITY), 0);
        assert_eq!(quantize_unorm8(f32::NAN), 0);
    }

    #[test]
    fn srgb_encoding_follows_the_standard_curve() {
        assert_eq!(srgb_encode(0.0), 0.0);
        assert_eq!(srgb_encode(1.0), 1.0);
        // The linear segment and its end.
        assert!((srgb_encode(0.001) - 0.012_92).abs() < 1e-9);
        assert!((srgb_encode(0.003_130_8) - 0.040_449_936).abs() < 1e-7);
        // Mid grey: linear 0.214041 encodes to 0.5; 0.5 encodes to 0.735357.
        assert!((srgb_encode(0.214_041_14) - 0.5).abs() < 1e-6);
        assert!((srgb_encode(0.5) - 0.735_357).abs() < 1e-6);
        assert!(srgb_encode(f32::NAN).is_nan());
    }

    #[test]
    fn pixels_quantise_per_format() {
        let pixel = [0.5, 2.0, -1.0, 0.5];
        assert_eq!(
            quantize_pixel(pixel, OutputFormat::Rgba8),
            [128, 255, 0, 128]
        );
        // Colour encoded after clamping, alpha left linear.
        assert_eq!(
            quantize_pixel(pixel, OutputFormat::Srgb8),
            [188, 255, 0, 128]
        );
        assert_eq!(quantize_pixel([f32::NAN; 4], OutputFormat::Srgb8), [0; 4]);
        assert_eq!(
            quantize_pixel(pixel, OutputFormat::Rgba32f),
            [128, 255, 0, 128]
        );
    }

    #[test]
    fn formats_follow_the_extension() {
        let png = Path::new("out/Image.PNG");
        let exr = Path::new("image.exr");
        assert_eq!(format_for_path(png, None).ok(), Some(OutputFormat::Rgba8));
        assert_eq!(
            format_for_path(png, Some(OutputFormat::Srgb8)).ok(),
            Some(OutputFormat::Srgb8)
        );
        assert_eq!(
            format_for_path(png, Some(OutputFormat::Rgba8)).ok(),
            Some(OutputFormat::Rgba8)
        );
        assert_eq!(format_for_path(exr, None).ok(), Some(OutputFormat::Rgba32f));
        assert_eq!(
            format_for_path(exr, Some(OutputFormat::Rgba32f)).ok(),
            Some(OutputFormat::Rgba32f)
        );

        let message = |path: &str, f| match format_for_path(Path::new(path), f) {
            Err(e @ Error::Output { .. }) => e.to_string(),
            other => panic!("{path}: expected an output error, got {other:?}"),
        };
        let m = message("a.png", Some(OutputFormat::Rgba32f));
        assert!(
            m.starts_with("a.png: ") && m.contains("rgba32f") && m.contains(".exr"),
            "{m}"
        );
        let m = message("a.exr", Some(OutputFormat::Srgb8));
        assert!(
            m.starts_with("a.exr: ") && m.contains("srgb8") && m.contains(".png"),
            "{m}"
        );
        let m = message("a.jpg", None);
        assert!(m.starts_with("a.jpg: ") && m.contains("extension"), "{m}");
        assert!(message("noextension", None).contains("extension"));
    }

    #[test]
    fn png_round_trip() {
        let dir = temp_dir();
        let path = dir.path().join("out.png");
        let rgba = [0.0, 0.5, 1.0, 1.0, 2.0, -1.0, 0.25, 0.5];
        write_image(&path, &rgba, 2, 1, OutputFormat::Rgba8).expect("written");
        let back = image::open(&path).expect("readable PNG");
        assert_eq!(back.color(), image::ColorType::Rgba8);
        assert_eq!(
            back.into_rgba8().into_raw(),
            [0, 128, 255, 255, 255, 0, 64, 128]
        );
        assert_eq!(entries(dir.path()), [path], "no temporary file left");
    }

    /// Writes `bytes` (rows of `width` pixels) with [`write_rgba8_rows`], handing them over in
    /// bands of `band_rows` rows; returns the outcome and how many passes the encoder made.
    fn write_in_bands(
        path: &Path,
        bytes: &[u8],
        (width, height): (u32, u32),
        band_rows: usize,
    ) -> (Result<()>, usize) {
        let mut passes = 0;
        let band_len = (width as usize * 4 * band_rows).max(1);
        let mut source = |sink: &mut dyn FnMut(&[u8]) -> Result<()>| -> Result<()> {
            passes += 1;
            for band in bytes.chunks(band_len) {
                sink(band)?;
            }
            Ok(())
        };
        let outcome = write_rgba8_rows(path, width, height, &mut source);
        (outcome, passes)
    }

    /// Rows written a band at a time make the very file the whole image makes (`image`'s PNG
    /// encoder): a flat image, a gradient, and noise, which compresses worse than stored and so
    /// takes the stored fallback, a second pass over the rows.
    #[test]
    fn png_rows_match_the_whole_image_encoder_byte_for_byte() {
        let dir = temp_dir();
        let (width, height) = (37u32, 23u32);
        let n = (width * height * 4) as usize;
        let flat: Vec<u8> = [10, 20, 30, 255].repeat(n / 4);
        let gradient: Vec<u8> = (0..n).map(|i| (i % 251 + i / 97) as u8).collect();
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let noise: Vec<u8> = (0..n)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 24) as u8
            })
            .collect();
        for (name, bytes, expected_passes) in [
            ("flat", &flat, 1),
            ("gradient", &gradient, 1),
            ("noise", &noise, 2),
        ] {
            let whole = dir.path().join(format!("{name}-whole.png"));
            write_rgba8(&whole, bytes, width, height).expect("written");
            let expected = std::fs::read(&whole).expect("read");
            for band_rows in [1, 4, height as usize] {
                let path = dir.path().join(format!("{name}-{band_rows}.png"));
                let (outcome, passes) = write_in_bands(&path, bytes, (width, height), band_rows);
                outcome.expect("written");
                let written = std::fs::read(&path).expect("read");
                assert!(
                    written == expected,
                    "{name} in bands of {band_rows} rows differs"
                );
                assert_eq!(passes, expected_passes, "{name}: passes over the rows");
            }
        }
    }

    /// A source with too few rows, or a band that is not whole rows, or one that fails, leaves
    /// no file; the error names the file.
    #[test]
    fn bad_row_sources_leave_nothing() {
        let dir = temp_dir();
        let bytes = [7u8; 4 * 4 * 3];
        let path = dir.path().join("rows.png");
        let (outcome, _) = write_in_bands(&path, &bytes[..32], (4, 3), 1);
        let err = outcome.unwrap_err();
        assert!(matches!(err, Error::Output { .. }), "{err:?}");
        let message = err.to_string();
        assert!(
            message.starts_with(&path.display().to_string()) && message.contains("2 rows"),
            "{message}"
        );
        // Bands of 40 bytes: not whole rows of 16.
        let mut ragged = |sink: &mut dyn FnMut(&[u8]) -> Result<()>| -> Result<()> {
            for band in bytes.chunks(40) {
                sink(band)?;
            }
            Ok(())
        };
        let err = write_rgba8_rows(&path, 4, 3, &mut ragged).unwrap_err();
        assert!(err.to_string().contains("not whole rows"), "{err}");
        let mut failing = |_: &mut dyn FnMut(&[u8]) -> Result<()>| -> Result<()> {
            Err(Error::Internal("the rows could not be read"))
        };
        let err = write_rgba8_rows(&path, 4, 3, &mut failing).unwrap_err();
        assert!(matches!(err, Error::Internal(_)), "{err:?}");
        let (outcome, passes) = write_in_bands(&path, &[], (0, 3), 1);
        assert!(outcome.is_err());
        assert_eq!(
            passes, 0,
            "an empty image is refused before any row is read"
        );
        assert!(entries(dir.path()).is_empty(), "no file, no temporary file");
    }

    #[test]
    fn srgb_png_round_trip() {
        let dir = temp_dir();
        let path = dir.path().join("out.png");
        write_image(&path, &[0.5, 0.5, 0.5, 1.0], 1, 1, OutputFormat::Srgb8).expect("written");
        let back = image::open(&path).expect("readable PNG").into_rgba8();
        assert_eq!(back.into_raw(), [188, 188, 188, 255]);
    }

    #[test]
    fn exr_round_trip_keeps_values_unclamped() {
        let dir = temp_dir();
        let path = dir.path().join("out.exr");
        let rgba = [
            0.1, 2.5, -0.75, 1.0, 1e-6, 1e6, 0.5, 0.25, 0.0, 1.0, 0.0, 1.0,
        ];
        write_image(&path, &rgba, 3, 1, OutputFormat::Rgba32f).expect("written");
        let back = image::open(&path).expect("readable EXR");
        assert_eq!((back.width(), back.height()), (3, 1));
        assert_eq!(back.into_rgba32f().into_raw(), rgba);
    }

    #[test]
    fn overwrites_an_existing_file() {
        let dir = temp_dir();
        let path = dir.path().join("out.png");
        std::fs::write(&path, b"old").expect("written");
        write_image(&path, &[1.0; 4], 1, 1, OutputFormat::Rgba8).expect("written");
        assert!(image::open(&path).is_ok());
        assert_eq!(entries(dir.path()), [path]);
    }

    #[test]
    fn failed_writes_leave_nothing() {
        let dir = temp_dir();
        // The folder does not exist.
        let missing = dir.path().join("missing").join("out.png");
        let err = write_image(&missing, &[0.0; 4], 1, 1, OutputFormat::Rgba8).unwrap_err();
        assert!(matches!(err, Error::Io { .. }), "{err:?}");
        assert!(err.to_string().contains("out.png"), "{err}");
        // The destination is a folder: the rename fails after encoding.
        let folder = dir.path().join("taken.png");
        std::fs::create_dir(&folder).expect("created");
        let err = write_image(&folder, &[0.0; 4], 1, 1, OutputFormat::Rgba8).unwrap_err();
        assert!(matches!(err, Error::Io { .. }), "{err:?}");
        // The data does not match the size.
        let short = dir.path().join("short.png");
        let err = write_image(&short, &[0.0; 3], 1, 1, OutputFormat::Rgba8).unwrap_err();
        assert!(matches!(err, Error::Output { .. }), "{err:?}");
        // The format does not match the extension.
        let mismatch = dir.path().join("float.png");
        assert!(write_image(&mismatch, &[0.0; 4], 1, 1, OutputFormat::Rgba32f).is_err());
        // An empty image.
        let empty = dir.path().join("empty.png");
        let err = write_image(&empty, &[], 0, 1, OutputFormat::Rgba8).unwrap_err();
        assert!(matches!(err, Error::Output { .. }), "{err:?}");
        assert_eq!(
            entries(dir.path()),
            [folder],
            "only the pre-existing folder remains"
        );
    }

    #[cfg(unix)]
    #[test]
    fn written_files_get_the_usual_permissions() {
        use std::os::unix::fs::PermissionsExt;
        let dir = temp_dir();
        let path = dir.path().join("out.png");
        write_image(&path, &[0.0; 4], 1, 1, OutputFormat::Rgba8).expect("written");
        let mode = std::fs::metadata(&path)
            .expect("metadata")
            .permissions()
            .mode();
        assert_ne!(
            mode & 0o044,
            0,
            "readable by others (mode {mode:o}), not tempfile's 0600"
        );
    }
}
