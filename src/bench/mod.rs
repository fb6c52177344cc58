//! `illum bench`: speed against error. Renders a scene in several variants (the scene as given, the
//! same on the generic pipeline (every light path, counts read at run time), the same on an 8-bit
//! colour target where the GPU quantises (rgba8 output only: what `illum render` writes), the per-fragment
//! Blinn-Phong baseline, Phong, per-vertex, MSAA 4x, standard-Z, reversed-Z, and fp16
//! arithmetic where the device offers `shaderFloat16`), times N
//! frames of each after K warm-up frames, and measures each variant's error against the f64
//! reference evaluated at the G-buffer points of the scene (see [`crate::reference::shade_gbuffer`]).
//!
//! A frame is: record the pass, submit it, wait for its fence; with `readback` the copy of the image
//! to the host is part of it. Errors are counted away from geometric and cone edges (the ray-cast
//! edge mask) in 8-bit LSB of the scene's output format.

use std::path::PathBuf;
use std::time::Instant;

use serde::Serialize;

use crate::gpu::Context;
use crate::reference::{
    compare, render_reference_as, shade_gbuffer, shade_textured_gbuffer, write_error_heatmap,
    ErrorStats, SurfaceBuffers,
};
use crate::render::{
    bench_shaders_apply, ColorTarget, FrameOptions, FrameShape, Precision, Renderer,
};
use crate::scene::{OutputFormat, Scene, ShadingModel, ShadingRate};
use crate::Result;

mod report;
mod variants;

use variants::{Variant, VARIANTS};

/// How to run a benchmark.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// Timed frames per variant.
    pub frames: usize,
    /// Untimed frames before them.
    pub warmup: usize,
    /// Include the copy of the image to the host in each frame.
    pub readback: bool,
    /// Every variant is timed one frame at a time: record, submit, wait. Above 1 it is also timed
    /// pipelined, with this many submissions outstanding: the interval between consecutive
    /// completed frames, recording and submission overlapping the previous frames' execution (what
    /// `illum batch` does). Needs `readback` off.
    pub frames_in_flight: usize,
    /// Run only the variants with these names or slugs ("as-given", "per-vertex-gouraud", ...);
    /// empty runs them all.
    pub only: Vec<String>,
    /// Write an error heat map per variant into this folder.
    pub heatmaps: Option<PathBuf>,
    /// Time only: skip the G-buffer, the f64 reference and every error measurement (each row's
    /// `error` is `None`), so a timing run of a large scene starts timing at once.
    pub timing_only: bool,
}

/// The result for one scene.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// The scene file's path.
    pub scene: String,
    /// The device's name.
    pub device: String,
    /// The driver's name and info.
    pub driver: String,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Timed frames per variant (at least 1).
    pub frames: usize,
    /// Untimed warm-up frames per variant.
    pub warmup: usize,
    /// Whether each frame included the copy to the host.
    pub readback: bool,
    /// Submissions outstanding at once in the pipelined timing (1: each frame timed alone only).
    pub frames_in_flight: usize,
    /// Whether the errors were left unmeasured (`BenchOptions::timing_only`).
    pub timing_only: bool,
    /// Median frame time of the scene as given, each frame alone, ms.
    pub median_ms: f64,
    /// 1000 / `median_ms`.
    pub fps: f64,
    /// Median pipelined frame interval of the scene as given, ms (`frames_in_flight` > 1).
    pub pipelined_median_ms: Option<f64>,
    /// 1000 / `pipelined_median_ms`.
    pub pipelined_fps: Option<f64>,
    /// One per variant the device supports, the scene as given first.
    pub variants: Vec<VariantReport>,
}

/// One row of the table.
#[derive(Debug, Clone, Serialize)]
pub struct VariantReport {
    /// The variant's name.
    pub name: String,
    /// Median frame time, each frame alone (record, submit, wait), ms.
    pub median_ms: f64,
    /// Fastest frame time, ms.
    pub min_ms: f64,
    /// Slowest frame time, ms.
    pub max_ms: f64,
    /// 1000 / `median_ms`.
    pub fps: f64,
    /// The interval between completed frames with `frames_in_flight` submissions outstanding
    /// (`BenchOptions::frames_in_flight` > 1, no readback).
    pub pipelined: Option<Timing>,
    /// Error against the f64 reference; `None` in a timing-only run.
    pub error: Option<ErrorSummary>,
    /// Where the heat map went, if one was written.
    pub heatmap: Option<PathBuf>,
}

/// Frame times of one way of timing, ms.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Timing {
    /// Median, ms.
    pub median_ms: f64,
    /// Fastest, ms.
    pub min_ms: f64,
    /// Slowest, ms.
    pub max_ms: f64,
    /// 1000 / `median_ms`.
    pub fps: f64,
}

impl Timing {
    /// Of ascending `sorted` times.
    fn of(sorted: &[f64]) -> Timing {
        let median_ms = median(sorted);
        Timing {
            median_ms,
            min_ms: sorted.first().copied().unwrap_or(f64::NAN),
            max_ms: sorted.last().copied().unwrap_or(f64::NAN),
            fps: 1e3 / median_ms,
        }
    }
}

/// Error against the f64 reference, away from edges.
#[derive(Debug, Clone, Serialize)]
pub struct ErrorSummary {
    /// Pixels compared (outside the edge mask).
    pub compared_pixels: usize,
    /// Largest channel difference, 8-bit LSB.
    pub max_lsb: u8,
    /// 99th percentile of each pixel's largest channel difference, LSB.
    pub p99_lsb: u8,
    /// Mean of each pixel's largest channel difference, LSB.
    pub mean_lsb: f64,
    /// Largest |f32 - f64| / max(|f64|, 1e-3) of the unquantised values.
    pub max_relative: f64,
    /// `None` when the images are identical (infinite PSNR).
    pub psnr_db: Option<f64>,
    /// Non-finite values in the rendered image.
    pub non_finite: usize,
}

impl From<&ErrorStats> for ErrorSummary {
    fn from(s: &ErrorStats) -> Self {
        ErrorSummary {
            compared_pixels: s.compared,
            max_lsb: s.max_lsb,
            p99_lsb: s.p99_lsb,
            mean_lsb: s.mean_lsb,
            max_relative: s.max_relative,
            psnr_db: s.psnr_db.is_finite().then_some(s.psnr_db),
            non_finite: s.non_finite,
        }
    }
}

fn median(sorted: &[f64]) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => sorted[n / 2],
        n => 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]),
    }
}

fn slug(name: &str) -> String {
    let mut slug: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .collect();
    while slug.contains("--") {
        slug = slug.replace("--", "-");
    }
    slug.trim_matches('-').to_string()
}

/// Runs every variant the device supports (MSAA 4x is left out where 4 samples are not offered,
/// fp16 where `shaderFloat16` is not).
pub fn run(context: &Context, scene: &Scene, options: &BenchOptions) -> Result<BenchReport> {
    let format = scene.image.format.unwrap_or(OutputFormat::Rgba8);
    let mut renderer = Renderer::new(context)?;
    // The G-buffer, the f64 reference at its points and the edge mask; none in a timing-only run.
    let truth_inputs = if options.timing_only {
        None
    } else {
        let gbuffer = renderer.gbuffer(scene)?;
        let reference = render_reference_as(scene, format);
        let mask = reference.edge_mask();
        Some((gbuffer, reference, mask))
    };
    let stem = scene
        .source
        .file_stem()
        .map_or("scene".into(), |s| s.to_string_lossy().into_owned());
    if options.timing_only && options.heatmaps.is_some() {
        return Err(crate::Error::InvalidUse {
            what: "heat maps in a timing-only bench".to_string(),
            message: "a timing-only run measures no error to map".to_string(),
        });
    }
    if let Some(dir) = &options.heatmaps {
        std::fs::create_dir_all(dir).map_err(|source| crate::Error::Io {
            path: dir.clone(),
            source,
        })?;
    }

    let mut variants = Vec::new();
    let mut truths: Vec<(ShadingModel, Option<&str>, crate::reference::ReferenceImage)> =
        Vec::new();
    if let Some(unknown) = options.only.iter().find(|o| {
        *o != "walk"
            && !VARIANTS
                .iter()
                .any(|v| v.name == o.as_str() || slug(v.name) == **o)
    }) {
        let known: Vec<String> = VARIANTS.iter().map(|v| slug(v.name)).collect();
        return Err(crate::Error::InvalidUse {
            what: format!("--variant {unknown}"),
            message: format!(
                "no such variant; the variants are {}, and `walk` for every walk step",
                known.join(", ")
            ),
        });
    }
    let named = |name: &str| options.only.iter().any(|o| o == name || *o == slug(name));
    let wanted = |v: &Variant| {
        if v.walk {
            named(v.name) || options.only.iter().any(|o| o == "walk")
        } else {
            options.only.is_empty() || named(v.name)
        }
    };
    for variant in VARIANTS.iter().filter(|v| wanted(v)) {
        let mut varied = scene.clone();
        (variant.apply)(&mut varied);
        let info = context.device_info();
        let fp16_missing = variant.precision == Precision::F16 && !info.shader_float16;
        let unorm_mismatch = variant.color == ColorTarget::Unorm8 && format != OutputFormat::Rgba8;
        let no_pre_pass = variant.pre_pass
            && (varied.shading.rate != ShadingRate::Fragment || varied.image.samples != 1);
        let shaders_refused = variant
            .shaders
            .is_some_and(|shaders| !bench_shaders_apply(&varied, shaders));
        // The pre-pass and fp16 frames draw untextured scenes; texture variants need textures.
        let textured = crate::render::is_textured(scene);
        let texture_mismatch = (textured
            && (variant.pre_pass || variant.precision == Precision::F16))
            || (variant.textured && !textured);
        if fp16_missing
            || unorm_mismatch
            || no_pre_pass
            || shaders_refused
            || texture_mismatch
            || !info.sample_counts.contains(&varied.image.samples)
        {
            continue;
        }
        renderer.set_triangle_order(variant.triangle_order);
        let shape = match (variant.shaders, variant.pre_pass) {
            (Some(shaders), _) => FrameShape::BenchShaders(shaders),
            (None, true) => FrameShape::PrePass,
            (None, false) => FrameShape::Auto,
        };
        let frame = FrameOptions {
            precision: variant.precision,
            pipeline: variant.choice,
            color: variant.color,
            shape,
            constants: variant.constants,
        };
        let prepared = renderer.prepare_as(&varied, format, &frame)?;
        for _ in 0..options.warmup {
            renderer.draw(&prepared, options.readback)?;
        }
        let mut times = Vec::with_capacity(options.frames);
        for _ in 0..options.frames.max(1) {
            let start = Instant::now();
            renderer.draw(&prepared, options.readback)?;
            times.push(start.elapsed().as_secs_f64() * 1e3);
        }
        times.sort_by(f64::total_cmp);
        let pipelined = if options.frames_in_flight > 1 && !options.readback {
            let in_flight = options.frames_in_flight;
            // The first `in_flight` submissions fill the pipeline and the first wait starts the
            // clock, so `frames` intervals need `frames + in_flight + 1` submissions.
            let mut intervals = renderer.draw_pipelined(
                &prepared,
                options.frames.max(1) + in_flight + 1,
                in_flight,
            )?;
            intervals.sort_by(f64::total_cmp);
            Some(Timing::of(&intervals))
        } else {
            None
        };
        let (error, heatmap) = match &truth_inputs {
            None => (None, None),
            Some((gbuffer, reference, mask)) => {
                if !options.readback {
                    renderer.draw(&prepared, true)?;
                }
                let image = renderer.read(&prepared)?;
                // Truth: the variant's model per fragment, at the points the GPU rasterised. Only
                // the model differs between variants' truths (and for a texture variant, its
                // sampling, with a G-buffer of its own), so each is evaluated once.
                let model = varied.shading.model;
                let tag = variant.textured.then_some(variant.name);
                let truth = match truths.iter().position(|(m, t, _)| *m == model && *t == tag) {
                    Some(i) => &truths[i].2,
                    None => {
                        let mut truth_scene = varied.clone();
                        truth_scene.shading.rate = ShadingRate::Fragment;
                        let own = match variant.textured {
                            true => Some(renderer.gbuffer(&truth_scene)?),
                            false => None,
                        };
                        let points = own.as_ref().unwrap_or(gbuffer);
                        let colors = truth_at(&truth_scene, points)?;
                        truths.push((model, tag, reference.with_colors(&colors)));
                        &truths[truths.len() - 1].2
                    }
                };
                let stats = compare(&image.rgba, truth, format, mask);
                let heatmap = match &options.heatmaps {
                    Some(dir) => {
                        let path = dir.join(format!("{stem}-{}.png", slug(variant.name)));
                        write_error_heatmap(&path, &image.rgba, truth, mask, format)?;
                        Some(path)
                    }
                    None => None,
                };
                (Some(ErrorSummary::from(&stats)), heatmap)
            }
        };
        let serial = Timing::of(&times);
        variants.push(VariantReport {
            name: variant.name.to_string(),
            median_ms: serial.median_ms,
            min_ms: serial.min_ms,
            max_ms: serial.max_ms,
            fps: serial.fps,
            pipelined,
            error,
            heatmap,
        });
    }
    let info = context.device_info();
    let as_given = variants.first().map_or(f64::NAN, |v| v.median_ms);
    let pipelined_ms = variants
        .first()
        .and_then(|v| v.pipelined.as_ref())
        .map(|p| p.median_ms);
    Ok(BenchReport {
        scene: scene.source.display().to_string(),
        device: info.name.clone(),
        driver: format!("{} {}", info.driver_name, info.driver_info),
        width: scene.image.width,
        height: scene.image.height,
        frames: options.frames.max(1),
        warmup: options.warmup,
        readback: options.readback,
        frames_in_flight: if options.readback {
            1
        } else {
            options.frames_in_flight.max(1)
        },
        timing_only: options.timing_only,
        median_ms: as_given,
        fps: 1e3 / as_given,
        pipelined_median_ms: pipelined_ms,
        pipelined_fps: pipelined_ms.map(|ms| 1e3 / ms),
        variants,
    })
}

/// The f64 colour at each G-buffer point of `scene` (its textured materials sampled where the
/// G-buffer has their varyings; a scene whose maps were taken off shades the unmapped materials).
fn truth_at(scene: &Scene, gbuffer: &crate::render::GBuffer) -> Result<Vec<Option<glam::DVec3>>> {
    match &gbuffer.surface {
        Some(surface) if crate::render::is_textured(scene) => {
            let buffers = SurfaceBuffers {
                width: gbuffer.width as usize,
                uv: &surface.uv,
                color: &surface.color,
                tangent: &surface.tangent,
            };
            shade_textured_gbuffer(scene, &gbuffer.position, &gbuffer.normal_material, &buffers)
                .map_err(|message| crate::Error::SceneValue {
                    path: scene.source.clone(),
                    key: "images".to_string(),
                    message,
                })
        }
        _ => Ok(shade_gbuffer(
            scene,
            &gbuffer.position,
            &gbuffer.normal_material,
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&[1.0, 2.0, 9.0]), 2.0);
        assert_eq!(median(&[1.0, 2.0, 4.0, 9.0]), 3.0);
        assert!(median(&[]).is_nan());
    }

    #[test]
    fn variant_slugs_are_file_names() {
        assert_eq!(
            slug("blinn-phong per fragment (baseline)"),
            "blinn-phong-per-fragment-baseline"
        );
        assert_eq!(slug("msaa 4x"), "msaa-4x");
    }
}
