//! The `illum` command line: `illum render`, `illum bench`, `illum batch`, `illum view` (feature
//! `viewer`) and `illum info`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use anyhow::{bail, Context as _, Result};
use clap::{Args, Parser, Subcommand};
use illum::gpu::{Context, ContextOptions, ValidationMessages};
use illum::render::{FrameOptions, FramePixels, PreparedScene, Renderer};
use illum::scene::{is_model_path, CameraChoice, ModelOptions, OutputFormat, Scene, SceneLoader};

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
    /// Render a scene file (.toml or .json), or a model file (.gltf, .glb, .obj) in its place, to
    /// a PNG or OpenEXR image.
    Render {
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
        /// Above 1, every variant is also timed pipelined with this many submissions outstanding
        /// (the interval between completed frames, as `illum batch` renders); 1 times each frame
        /// alone only. Not with --readback.
        #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=8), conflicts_with = "readback")]
        frames_in_flight: u32,
        /// Run only this variant (its name or slug, e.g. `as-given`, `per-vertex-gouraud`);
        /// repeat for several. Default: all.
        #[arg(long = "variant")]
        variants: Vec<String>,
        /// Print JSON instead of a markdown table.
        #[arg(long)]
        json: bool,
        /// Write a per-variant error heat map (PNG) into this folder.
        #[arg(long)]
        heatmaps: Option<PathBuf>,
        /// Time only: skip the G-buffer, the f64 reference and the error columns, so timing
        /// starts at once (the error columns print as "–", `error` is null in the JSON).
        #[arg(long, conflicts_with = "heatmaps")]
        timing_only: bool,
        #[command(flatten)]
        gpu: GpuArgs,
    },
    /// Render many scenes and sweeps into a folder: frames in flight, encoding on worker threads,
    /// atomic outputs, resumable and shardable (docs/batch.md).
    Batch {
        /// Scene files, sweep files (a `[sweep]` table) or globs of them.
        #[arg(required = true)]
        inputs: Vec<String>,
        /// The output folder (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Write a JSON manifest: one record per frame (input, output, ms, status or error) and a
        /// summary.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Skip frames whose output already exists (outputs are written atomically, so an existing
        /// file is complete).
        #[arg(long)]
        resume: bool,
        /// Render shard K of N (0-based): jobs whose batch index is K mod N. Default: from
        /// SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT or JOB_COMPLETION_INDEX, else the whole batch.
        #[arg(long)]
        shard: Option<String>,
        /// The shard count for JOB_COMPLETION_INDEX (Kubernetes Indexed Jobs); also ILLUM_SHARD_COUNT.
        #[arg(long)]
        shard_count: Option<usize>,
        /// Frames submitted before the oldest is waited for.
        #[arg(long, default_value_t = 3)]
        frames_in_flight: usize,
        /// Encoder threads (default: the number of cores).
        #[arg(long)]
        encoders: Option<usize>,
        #[command(flatten)]
        gpu: GpuArgs,
    },
    /// Show a scene in a window: drag with the left button to orbit, scroll to zoom, R to reset the
    /// camera, Esc or Q to quit. The scene is reloaded when its file or meshes change. Needs the
    /// "viewer" feature (cargo build --features viewer).
    View {
        /// The scene file, or a model file (.gltf, .glb, .obj) in its place.
        scene: PathBuf,
        /// Window size in pixels, WIDTHxHEIGHT (default: the scene's image size).
        #[arg(long, value_parser = parse_size)]
        size: Option<(u32, u32)>,
        #[command(flatten)]
        model: ModelArgs,
        /// Draw continuously and exit after presenting N frames.
        #[arg(long)]
        frames: Option<u64>,
        /// Write the last presented frame, copied from the swapchain image, to this PNG.
        #[arg(long)]
        screenshot: Option<PathBuf>,
        /// Testing: ask for this window size half-way through --frames; the last frame is drawn at
        /// it.
        #[arg(long, hide = true, value_parser = parse_size, requires = "frames")]
        resize: Option<(u32, u32)>,
        /// Testing: exit at the first frame presented after K successful reloads.
        #[arg(long, hide = true)]
        exit_after_reloads: Option<u64>,
        #[command(flatten)]
        gpu: GpuArgs,
    },
    /// Show the Vulkan devices, the chosen one, its driver and the limits that matter.
    Info {
        #[command(flatten)]
        gpu: GpuArgs,
    },
}

/// What a model file in place of a scene needs besides its size.
#[derive(Args)]
struct ModelArgs {
    /// MSAA samples, 1, 2, 4 or 8 (default: the scene's; a model file's is 1).
    #[arg(long, value_parser = parse_samples)]
    samples: Option<u32>,
    /// A model file's camera: `auto` (the auto camera), a glTF camera index, or a camera's name.
    /// Default: the file's camera of lowest index, else auto.
    #[arg(long, value_parser = parse_camera)]
    camera: Option<CameraChoice>,
}

impl ModelArgs {
    fn options(&self, size: Option<(u32, u32)>) -> ModelOptions {
        ModelOptions {
            size,
            samples: self.samples,
            camera: self.camera.clone().unwrap_or_default(),
        }
    }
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
    // Rust ignores SIGPIPE, which turns `illum bench ... | head` into a panic in `println!` once
    // the reader is gone. Take the default action instead, like other command-line tools: stop
    // quietly (outputs are written atomically, so nothing partial is left).
    #[cfg(unix)]
    // SAFETY: called first thing in `main`, before any other thread exists; SIG_DFL is a valid
    // disposition for SIGPIPE.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // lavapipe frees and reallocates its per-draw vertex storage every frame; keep it in the heap
    // rather than fault it in again each frame (src/host_heap.rs).
    illum::host_heap::keep_freed_memory();
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Render {
            scene,
            output,
            size,
            model,
            gpu,
        } => render(scene, output, &model.options(*size), gpu),
        Command::Bench {
            scene,
            frames,
            warmup,
            readback,
            frames_in_flight,
            variants,
            json,
            heatmaps,
            timing_only,
            gpu,
        } => {
            let options = illum::bench::BenchOptions {
                frames: *frames,
                warmup: *warmup,
                readback: *readback,
                frames_in_flight: *frames_in_flight as usize,
                only: variants.clone(),
                heatmaps: heatmaps.clone(),
                timing_only: *timing_only,
            };
            bench(scene, &options, *json, gpu)
        }
        Command::Batch {
            inputs,
            out,
            json,
            resume,
            shard,
            shard_count,
            frames_in_flight,
            encoders,
            gpu,
        } => {
            let args = BatchArgs {
                inputs,
                out,
                json: json.as_deref(),
                resume: *resume,
                shard: shard.as_deref(),
                shard_count: *shard_count,
                frames_in_flight: *frames_in_flight,
                encoders: *encoders,
            };
            batch(&args, gpu)
        }
        Command::View {
            scene,
            size,
            model,
            frames,
            screenshot,
            resize,
            exit_after_reloads,
            gpu,
        } => {
            let args = ViewArgs {
                scene,
                size: *size,
                model: model.options(*size),
                frames: *frames,
                screenshot: screenshot.as_deref(),
                resize: *resize,
                exit_after_reloads: *exit_after_reloads,
            };
            view(&args, gpu)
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

/// Shows the scene's warnings on stderr.
fn show_warnings(scene: &Scene) {
    for warning in &scene.warnings {
        eprintln!("warning: {warning}");
    }
}

/// The scene of `path`: a model file with `options`, or a scene file with `options.size` and
/// `options.samples` in place of its own.
fn load_scene(path: &Path, options: &ModelOptions) -> Result<Scene> {
    let mut loader = SceneLoader::new();
    let scene = if is_model_path(path) {
        loader.load_model(path, options)?
    } else {
        if options.camera != CameraChoice::Default {
            bail!(
                "--camera picks a model file's camera; {} is a scene file: set its [camera] instead",
                path.display()
            );
        }
        let mut scene = loader.load(path)?;
        if let Some((width, height)) = options.size {
            (scene.image.width, scene.image.height) = (width, height);
        }
        if let Some(samples) = options.samples {
            scene.image.samples = samples;
        }
        scene
    };
    show_warnings(&scene);
    Ok(scene)
}

fn render(scene_path: &Path, output: &Path, model: &ModelOptions, gpu: &GpuArgs) -> Result<()> {
    let scene = load_scene(scene_path, model)?;
    let format = illum::output::format_for_path(output, scene.image.format)?;
    let options = gpu.options();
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

fn bench(
    scene_path: &Path,
    options: &illum::bench::BenchOptions,
    json: bool,
    gpu: &GpuArgs,
) -> Result<()> {
    let scene = Scene::load(scene_path)?;
    show_warnings(&scene);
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

struct BatchArgs<'a> {
    inputs: &'a [String],
    out: &'a Path,
    json: Option<&'a Path>,
    resume: bool,
    shard: Option<&'a str>,
    shard_count: Option<usize>,
    frames_in_flight: usize,
    encoders: Option<usize>,
}

fn batch(args: &BatchArgs, gpu: &GpuArgs) -> Result<()> {
    use illum::batch::{FrameStatus, Shard};
    use std::sync::atomic::{AtomicBool, Ordering};

    let explicit = args.shard.map(Shard::parse).transpose()?;
    let shard = Shard::from_env(explicit, args.shard_count)?;
    let planned = illum::batch::plan(args.inputs, args.out, illum::batch::default_ext)?;
    let jobs = shard.select(planned.jobs);
    std::fs::create_dir_all(args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    if args.resume {
        illum::output::remove_stale_temp_files(args.out)?;
    }

    // Ctrl-C: stop after the frames in flight; a second Ctrl-C exits at once.
    let stop = std::sync::Arc::new(AtomicBool::new(false));
    let handler_stop = std::sync::Arc::clone(&stop);
    ctrlc::set_handler(move || {
        if handler_stop.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    })
    .context("cannot install the Ctrl-C handler")?;

    // Hidden when stderr is not a terminal.
    let bar = indicatif::ProgressBar::new(jobs.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} frames  {per_sec}  ETA {eta}  {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let options = illum::batch::BatchOptions {
        frames_in_flight: args.frames_in_flight.max(1),
        encoders: args
            .encoders
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get())),
        resume: args.resume,
    };
    let mut loader = illum::scene::SceneLoader::new();
    let source = planned.source;
    let messages;
    let summary = {
        let context = Context::new(&gpu.options()).context("cannot set up Vulkan")?;
        messages = context.validation_messages();
        // Each warning once per batch: scenes sharing a mesh file would repeat its warnings.
        let mut warned = std::collections::HashSet::new();
        let mut scene_for = |job: &illum::batch::Job| {
            let scene = source.scene_for(job, &mut loader)?;
            for warning in &scene.warnings {
                if warned.insert(warning.clone()) {
                    bar.suspend(|| eprintln!("warning: {warning}"));
                }
            }
            Ok(scene)
        };
        let mut on_record = |record: &illum::batch::FrameRecord| {
            if record.status == FrameStatus::Failed {
                bar.suspend(|| {
                    eprintln!("error: {}", record.error.as_deref().unwrap_or("failed"));
                });
            }
            bar.inc(1);
        };
        illum::batch::run(
            &context,
            &jobs,
            &mut scene_for,
            &options,
            &stop,
            &mut on_record,
        )?
    };
    bar.finish_and_clear();
    check_validation(&messages, "during the batch")?;
    if let Some(path) = args.json {
        let manifest = serde_json::to_vec_pretty(&summary)?;
        illum::output::write_bytes_atomically(path, &manifest)?;
    }
    eprintln!(
        "{} written, {} skipped, {} failed, {} not started of {} frames (shard {}/{}) in {:.1} s, {:.1} frames/s{}",
        summary.written,
        summary.skipped,
        summary.failed,
        summary.cancelled,
        summary.jobs,
        shard.index,
        shard.count,
        summary.seconds,
        summary.fps,
        summary.peak_rss_kib.map_or(String::new(), |k| format!(", peak RSS {:.1} MiB", k as f64 / 1024.0)),
    );
    if stop.load(Ordering::SeqCst) {
        bail!("stopped by Ctrl-C after the frames in flight; rerun with --resume to finish");
    }
    if summary.failed > 0 {
        bail!("{} of {} frames failed", summary.failed, summary.jobs);
    }
    Ok(())
}

/// `WIDTHxHEIGHT`, both in 1..=16384.
fn parse_size(text: &str) -> std::result::Result<(u32, u32), String> {
    let max = illum::scene::MAX_IMAGE_SIZE;
    let parse = |t: &str| t.trim().parse::<u32>().ok().filter(|&n| n > 0 && n <= max);
    text.split_once(['x', 'X'])
        .and_then(|(w, h)| Some((parse(w)?, parse(h)?)))
        .ok_or_else(|| {
            format!("\"{text}\" is not WIDTHxHEIGHT with each in 1..={max} (e.g. 800x600)")
        })
}

/// An MSAA sample count: 1, 2, 4 or 8.
fn parse_samples(text: &str) -> std::result::Result<u32, String> {
    match text.trim().parse::<u32>() {
        Ok(n @ (1 | 2 | 4 | 8)) => Ok(n),
        _ => Err(format!("\"{text}\" is not a sample count: 1, 2, 4 or 8")),
    }
}

/// `auto`, a camera index, or a camera name.
fn parse_camera(text: &str) -> std::result::Result<CameraChoice, String> {
    if text.is_empty() {
        return Err("give auto, a camera index or a camera name".into());
    }
    text.parse().map_err(|e| format!("{e:?}"))
}

// Unread without the viewer feature, where `view` only explains how to get it.
#[cfg_attr(not(feature = "viewer"), allow(dead_code))]
struct ViewArgs<'a> {
    scene: &'a Path,
    size: Option<(u32, u32)>,
    model: ModelOptions,
    frames: Option<u64>,
    screenshot: Option<&'a Path>,
    resize: Option<(u32, u32)>,
    exit_after_reloads: Option<u64>,
}

#[cfg(feature = "viewer")]
fn view(args: &ViewArgs, gpu: &GpuArgs) -> Result<()> {
    let options = illum::view::ViewOptions {
        scene: args.scene.to_path_buf(),
        model: args.model.clone(),
        gpu: gpu.options(),
        size: args.size,
        frames: args.frames,
        resize: args.resize,
        exit_after_reloads: args.exit_after_reloads,
        screenshot: args.screenshot.map(Path::to_path_buf),
    };
    let summary = illum::view::run(&options)?;
    eprintln!(
        "illum view: {} frames presented, last at {}x{}; {} swapchain recreations, {} reloads, \
         {} scene uploads, {} targets",
        summary.frames,
        summary.size.0,
        summary.size.1,
        summary.recreations,
        summary.reloads,
        summary.uploads,
        summary.targets
    );
    if let Some([x, y, z]) = summary.eye {
        // Shortest round-trip formatting: pasted into the scene, it gives this exact view.
        println!("illum view: last view: eye = [{x}, {y}, {z}] (in [camera], keeps this view)");
    }
    // Every GPU object is gone by now, so leak reports are counted too.
    check_validation(&summary.messages, "while viewing")?;
    if !summary.messages.instance_destroyed() {
        bail!("internal error: a Vulkan object outlived the viewer");
    }
    Ok(())
}

#[cfg(not(feature = "viewer"))]
fn view(_: &ViewArgs, _: &GpuArgs) -> Result<()> {
    bail!(
        "this illum was built without the viewer: rebuild with `cargo build --release --features viewer`"
    )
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
