//! `illum render SCENE|MODEL -o OUT`: one frame, written atomically, a band of rows at a time.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{bail, Context as _, Result};
use clap::Args;
use illum::gpu::{Context, ValidationMessages};
use illum::render::{FrameOptions, FramePixels, PreparedScene, Renderer};
use illum::scene::OutputFormat;

use super::{check_validation, load_scene, parse_aovs, parse_size, GpuArgs, InputArgs, ModelArgs};

#[derive(Args)]
pub(super) struct RenderArgs {
    /// The scene file, or a model file: its lights and camera, else the auto camera and the
    /// light kit (docs/scene-format.md).
    scene: PathBuf,
    /// The output image: .png (rgba8, srgb8) or .exr (rgba32f). Written atomically.
    #[arg(short, long, required_unless_present = "reference")]
    output: Option<PathBuf>,
    /// Also write the f64 reference image (the ray cast: the contract's equation in f64 at each
    /// pixel centre): .exr (values rounded to f32, unclamped) or .png (8-bit). Without -o, only
    /// this is written, and no GPU is needed.
    #[arg(long, value_name = "REF")]
    reference: Option<PathBuf>,
    /// Write the render's error against the f64 reference as a PNG heat map (8-bit LSB: black 0,
    /// green 1, red to yellow from 2; blue: left out at edges) and print the figures.
    #[arg(long, value_name = "ERR.png", requires = "output")]
    error_map: Option<PathBuf>,
    /// The image size, WIDTHxHEIGHT (default: the scene's; a model file's is 640x480).
    #[arg(long, value_parser = parse_size)]
    size: Option<(u32, u32)>,
    /// Also write these outputs from the same draw (added to the scene's `image.outputs`):
    /// depth, position, normal, uv, object_id (or id), material_id, instance_id, coverage;
    /// into OUT's folder, named by `image.aov_name` (docs/outputs.md).
    #[arg(long, value_name = "LIST", value_parser = parse_aovs)]
    aov: Option<illum::scene::AovSet>,
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    input: InputArgs,
    #[command(flatten)]
    gpu: GpuArgs,
}

pub(super) fn run(args: &RenderArgs) -> Result<()> {
    let mut scene = load_scene(&args.scene, &args.model.options(args.size), &args.input)?;
    if let Some(aovs) = args.aov {
        scene.request_outputs(aovs)?;
    }
    let format = super::reference::render_format(&scene, args.output.as_deref())?;
    if let Some(path) = &args.error_map {
        super::reference::check_error_map_path(path)?;
    }
    if let Some(path) = &args.reference {
        super::reference::write_reference(&scene, format, path)?;
    }
    let Some(output) = args.output.as_deref() else {
        return Ok(());
    };
    let options = args.gpu.options();
    let messages: Arc<ValidationMessages>;
    {
        let context = Context::new(&options).context("cannot set up Vulkan")?;
        messages = context.validation_messages();
        let mut renderer = Renderer::new(&context)?;
        // rgba8 is quantised by the GPU into an 8-bit target (tests/color_target.rs holds it to
        // the f64 reference); sRGB and rgba32f keep the f32 target. One scene drawn once: its
        // lights and material are baked into its pipeline (src/render/baked.rs).
        let prepared = renderer.prepare_as(&scene, format, &FrameOptions::for_one_scene(format))?;
        // The frame stays on the GPU; the host holds a band of rows at a time (docs/performance.md,
        // "Host memory").
        // The error map needs the whole frame at once, and the extra outputs are read back with
        // the frame: drawn with readback.
        let aovs = !scene.image.outputs.aovs.is_empty();
        renderer.draw(&prepared, args.error_map.is_some() || aovs)?;
        check_validation(&messages, "while rendering; no image was written")?;
        // The extra outputs first, the colour image last (as a batch writes them).
        if let Some(images) = prepared.aovs()? {
            let stem = output.file_stem().unwrap_or_default().to_string_lossy();
            let files = scene
                .image
                .outputs
                .files(&illum::scene::outputs::FrameName {
                    color: output,
                    scene: &stem,
                    frame: 0,
                });
            illum::output::aov::write_aovs(&images, &files, output)?;
        }
        let written = write_rows(output, &mut renderer, &prepared, format, &messages);
        check_validation(&messages, "while reading back; no image was written")?;
        written?;
        if let Some(path) = &args.error_map {
            let image = renderer.read(&prepared)?;
            super::reference::write_error_map(&scene, format, &image.rgba, path)?;
        }
    }
    // The device is gone now, so leaked objects have been reported too.
    check_validation(&messages, "at shutdown")?;
    if !messages.instance_destroyed() {
        bail!("internal error: a Vulkan object outlived the renderer");
    }
    Ok(())
}

/// Bytes of the image the host holds at a time while `illum render` writes it.
const BAND_BYTES: u64 = 16 << 20;

/// Writes the drawn `prepared` to `output`: a PNG is encoded a band of rows at a time as they
/// come back; an EXR is gathered whole (its encoder takes the whole image) and written. Fails,
/// writing nothing, if the validation layer reports anything while the rows come back.
fn write_rows(
    output: &Path,
    renderer: &mut Renderer,
    prepared: &PreparedScene,
    format: OutputFormat,
    messages: &ValidationMessages,
) -> Result<()> {
    let (width, height) = prepared.extent();
    let checked = || match messages.count() {
        0 => Ok(()),
        _ => Err(illum::Error::Internal(
            "validation messages while reading back",
        )),
    };
    if format == OutputFormat::Rgba32f {
        let mut rgba = Vec::with_capacity(width as usize * height as usize * 4);
        renderer.read_rows(prepared, BAND_BYTES, &mut |_, pixels| {
            match pixels {
                FramePixels::Linear(values) => rgba.extend_from_slice(values),
                FramePixels::Rgba8(_) => return Err(illum::Error::Internal("an 8-bit EXR target")),
            }
            Ok(())
        })?;
        checked()?;
        illum::output::write_image(output, &rgba, width, height, format)?;
        return Ok(());
    }
    illum::output::write_rgba8_rows(
        output,
        width,
        height,
        &mut |sink: &mut dyn FnMut(&[u8]) -> illum::Result<()>| {
            renderer.read_rows(prepared, BAND_BYTES, &mut |_, pixels| match pixels {
                FramePixels::Rgba8(bytes) => sink(bytes),
                FramePixels::Linear(rgba) => sink(&illum::output::quantize_image(rgba, format)),
            })?;
            checked()
        },
    )?;
    Ok(())
}
