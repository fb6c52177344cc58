//! The `illum` command line: `illum render SCENE -o OUT` and `illum info`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use anyhow::{bail, Context as _, Result};
use clap::{Args, Parser, Subcommand};
use illum::gpu::{Context, ContextOptions, ValidationMessages};
use illum::render::Renderer;
use illum::scene::Scene;

#[derive(Parser)]
#[command(
    name = "illum",
    version,
    about = "Render scenes lit by the OpenGL local illumination model with Vulkan"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file (.toml or .json) to a PNG or OpenEXR image.
    Render {
        /// The scene file.
        scene: PathBuf,
        /// The output image: .png (rgba8, srgb8) or .exr (rgba32f). Written atomically.
        #[arg(short, long)]
        output: PathBuf,
        #[command(flatten)]
        gpu: GpuArgs,
    },
    /// Time a scene in several variants and measure each one's error against the f64 reference.
    Bench {
        /// The scene file.
        scene: PathBuf,
        /// Timed frames per variant (a frame: record, submit, wait for the fence).
        #[arg(long, default_value_t = 100)]
        frames: usize,
        /// Untimed frames before the timed ones.
        #[arg(long, default_value_t = 10)]
        warmup: usize,
        /// Include the copy of the image to the host in every frame.
        #[arg(long)]
        readback: bool,
        /// Print JSON instead of a markdown table.
        #[arg(long)]
        json: bool,
        /// Write a per-variant error heat map (PNG) into this folder.
        #[arg(long)]
        heatmaps: Option<PathBuf>,
        #[command(flatten)]
        gpu: GpuArgs,
    },
    /// Show the Vulkan devices, the chosen one, its driver and the limits that matter.
    Info {
        #[command(flatten)]
        gpu: GpuArgs,
    },
}

#[derive(Args)]
struct GpuArgs {
    /// Run under VK_LAYER_KHRONOS_validation (with synchronisation validation) and fail on any
    /// error or warning. Also on with ILLUM_VALIDATION=1.
    #[arg(long)]
    validate: bool,
    /// Device index or part of its name (see `illum info`). Also ILLUM_DEVICE. Default: a real GPU,
    /// else lavapipe.
    #[arg(long)]
    device: Option<String>,
}

impl GpuArgs {
    fn options(&self) -> ContextOptions {
        let env = ContextOptions::from_env();
        ContextOptions {
            validation: self.validate || env.validation,
            device: self.device.clone().or(env.device),
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Render { scene, output, gpu } => render(scene, output, gpu),
        Command::Bench {
            scene,
            frames,
            warmup,
            readback,
            json,
            heatmaps,
            gpu,
        } => {
            let options = illum::bench::BenchOptions {
                frames: *frames,
                warmup: *warmup,
                readback: *readback,
                heatmaps: heatmaps.clone(),
            };
            bench(scene, &options, *json, gpu)
        }
        Command::Info { gpu } => info(gpu),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error:#}");
            ExitCode::FAILURE
        }
    }
}

/// Fails when the validation layer reported anything.
fn check_validation(messages: &ValidationMessages, when: &str) -> Result<()> {
    if messages.count() > 0 {
        let first = messages.texts().into_iter().next().unwrap_or_default();
        bail!(
            "the validation layer reported {} error(s) and {} warning(s) {when}; first: {first}",
            messages.errors(),
            messages.warnings()
        );
    }
    Ok(())
}

fn render(scene_path: &Path, output: &Path, gpu: &GpuArgs) -> Result<()> {
    let scene = Scene::load(scene_path)?;
    let format = illum::output::format_for_path(output, scene.image.format)?;
    let options = gpu.options();
    let messages: Arc<ValidationMessages>;
    {
        let context = Context::new(&options).context("cannot set up Vulkan")?;
        messages = context.validation_messages();
        let mut renderer = Renderer::new(&context)?;
        let image = renderer.render(&scene, format)?;
        check_validation(&messages, "while rendering; no image was written")?;
        illum::output::write_image(output, &image.rgba, image.width, image.height, format)?;
    }
    // The device is gone now, so leaked objects have been reported too.
    check_validation(&messages, "at shutdown")?;
    if !messages.instance_destroyed() {
        bail!("internal error: a Vulkan object outlived the renderer");
    }
    Ok(())
}

fn bench(
    scene_path: &Path,
    options: &illum::bench::BenchOptions,
    json: bool,
    gpu: &GpuArgs,
) -> Result<()> {
    let scene = Scene::load(scene_path)?;
    let messages;
    let report = {
        let context = Context::new(&gpu.options()).context("cannot set up Vulkan")?;
        messages = context.validation_messages();
        illum::bench::run(&context, &scene, options)?
    };
    check_validation(&messages, "while benchmarking")?;
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", report.to_markdown());
    }
    Ok(())
}

fn info(gpu: &GpuArgs) -> Result<()> {
    let options = gpu.options();
    let context = Context::new(&options).context("cannot set up Vulkan")?;
    let chosen = context.device_info();
    println!("devices:");
    for device in context.devices()? {
        let mark = if device.index == chosen.index {
            "*"
        } else {
            " "
        };
        println!(
            "  {mark} {}: {} ({})",
            device.index, device.name, device.kind
        );
    }
    println!("chosen: {} ({})", chosen.name, chosen.kind);
    println!("  Vulkan API:           {}", chosen.api_version);
    println!(
        "  driver:               {} {}",
        chosen.driver_name, chosen.driver_info
    );
    println!("  maxImageDimension2D:  {}", chosen.max_image_dimension_2d);
    println!(
        "  maxFramebuffer:       {} x {}",
        chosen.max_framebuffer_width, chosen.max_framebuffer_height
    );
    println!(
        "  maxUniformBufferRange: {}",
        chosen.max_uniform_buffer_range
    );
    println!("  maxPushConstantsSize: {}", chosen.max_push_constants_size);
    let samples: Vec<String> = chosen.sample_counts.iter().map(u32::to_string).collect();
    println!("  MSAA sample counts:   {}", samples.join(", "));
    println!(
        "  validation:           {}",
        if context.validation() { "on" } else { "off" }
    );
    let messages = context.validation_messages();
    drop(context);
    check_validation(&messages, "")
}
