//! `illum render SCENE|MODEL -o OUT`: one frame, written atomically, a band of rows at a time.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{bail, Context as _, Result};
use clap::Args;
use illum::gpu::{Context, ValidationMessages};
use illum::render::{FrameOptions, FramePixels, PreparedScene, Renderer};
use illum::scene::OutputFormat;

use super::{check_validation, load_scene, parse_size, GpuArgs, InputArgs, ModelArgs};

#[derive(Args)]
pub(super) struct RenderArgs {
    /// The scene file, or a model file: its lights and camera, else the auto camera and the
    /// default light rig (docs/scene-format.md).
    scene: PathBuf,
    /// The output image: .png (rgba8, srgb8) or .exr (rgba32f). Written atomically.
    #[arg(short, long)]
    output: PathBuf,
    /// The image size, WIDTHxHEIGHT (default: the scene's; a model file's is 640x480).
    #[arg(long, value_parser = parse_size)]
    size: Option<(u32, u32)>,
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    input: InputArgs,
    #[command(flatten)]
    gpu: GpuArgs,
}

pub(super) fn run(args: &RenderArgs) -> Result<()> {
    let scene = load_scene(&args.scene, &args.model.options(args.size), &args.input)?;
    let output = args.output.as_path();
    let format = illum::output::format_for_path(output, scene.image.format)?;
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
        renderer.draw(&prepared, false)?;
        check_validation(&messages, "while rendering; no image was written")?;
        let written = write_rows(output, &mut renderer, &prepared, format, &messages);
        check_validation(&messages, "while reading back; no image was written")?;
        written?;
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
