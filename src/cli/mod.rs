//! The `illum` command line, a file per command: `render`, `bench`, `batch`, `view` (feature
//! `viewer`), `info`, `compare` and `check`. This module holds the parser, the arguments the commands share (the
//! device, a model file's options) and the checks every command ends with (validation messages).

mod batch;
mod bench;
mod check;
mod compare;
mod info;
mod reference;
mod render;
mod view;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Result};
use clap::{Args, Parser, Subcommand};
use illum::gpu::{ContextOptions, ValidationMessages};
use illum::input::ReadPolicy;
use illum::scene::{is_model_path, Budgets, CameraChoice, ModelOptions, Scene, SceneLoader};

#[derive(Parser)]
#[command(
    name = "illum",
    version,
    about = "Render scenes lit by the OpenGL local illumination model with Vulkan"
)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file (.toml or .json), or a model file (.gltf, .glb, .obj) in its place, to
    /// a PNG or OpenEXR image.
    Render(render::RenderArgs),
    /// Time a scene in several variants and measure each one's error against the f64 reference.
    Bench(bench::BenchArgs),
    /// Render many scenes and sweeps into a folder: frames in flight, encoding on worker threads,
    /// atomic outputs, resumable and shardable (docs/batch.md).
    Batch(batch::BatchArgs),
    /// Show a scene in a window: drag with the left button to orbit, scroll to zoom, R to reset the
    /// camera, Esc or Q to quit. The scene is reloaded when its file or meshes change. Needs the
    /// "viewer" feature (cargo build --features viewer).
    View(view::ViewArgs),
    /// Show the Vulkan devices, the chosen one, its driver and the limits that matter.
    Info {
        #[command(flatten)]
        gpu: GpuArgs,
    },
    /// Compare an image with an expected one (PNG or OpenEXR, any pairing) within a tolerance;
    /// exit 0 when it passes, 1 when it fails, 2 for bad input.
    Compare(compare::CompareArgs),
    /// Check a Vulkan device against the lighting model: render the bundled hard cases (or the
    /// given scenes) under validation and hold each to the f64 reference; exit 1 on any failure.
    Check(check::CheckArgs),
}

impl Cli {
    /// Runs the parsed command: its exit status, or an error (status 1).
    pub fn run(&self) -> Result<ExitCode> {
        let done = |()| ExitCode::SUCCESS;
        match &self.command {
            Command::Render(args) => render::run(args).map(done),
            Command::Bench(args) => bench::run(args).map(done),
            Command::Batch(args) => batch::run(args).map(done),
            Command::View(args) => view::run(args).map(done),
            Command::Info { gpu } => info::run(gpu).map(done),
            Command::Compare(args) => Ok(compare::run(args)),
            Command::Check(args) => Ok(check::run(args)),
        }
    }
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

/// How input files are read and what a scene may cost (docs/untrusted-input.md): for files the
/// operator did not write.
#[derive(Args, Default)]
struct InputArgs {
    /// Refuse every file that resolves, symlinks followed, outside DIR: the scene or model itself
    /// and everything it names (meshes, includes, buffers, MTL files, a sweep's base).
    #[arg(long, value_name = "DIR")]
    confine: Option<PathBuf>,
    /// The most bytes read from one file [default: 2G]. Takes a number with an optional K, M or
    /// G suffix (powers of 1024).
    #[arg(long, value_name = "BYTES", value_parser = parse_bytes)]
    max_file_bytes: Option<u64>,
    /// The most bytes of mesh data decoded from one model file [default: 2G].
    #[arg(long, value_name = "BYTES", value_parser = parse_bytes)]
    max_decoded_bytes: Option<u64>,
    /// The most triangles one frame draws, each mesh counted once per placement [default:
    /// 100000000].
    #[arg(long, value_name = "N")]
    max_triangles: Option<u64>,
}

impl InputArgs {
    fn policy(&self) -> Result<ReadPolicy> {
        let mut policy = ReadPolicy::new();
        if let Some(bytes) = self.max_file_bytes {
            policy = policy.with_max_file_bytes(bytes);
        }
        if let Some(dir) = &self.confine {
            policy = policy.confined(dir)?;
        }
        Ok(policy)
    }

    fn budgets(&self) -> Budgets {
        let default = Budgets::default();
        Budgets {
            max_decoded_bytes: self.max_decoded_bytes.unwrap_or(default.max_decoded_bytes),
            max_triangles: self.max_triangles.unwrap_or(default.max_triangles),
        }
    }

    fn loader(&self) -> Result<SceneLoader> {
        Ok(SceneLoader::with_policy(self.policy()?).with_budgets(self.budgets()))
    }
}

/// A byte count: digits with an optional K, M, G or T suffix (powers of 1024; `B`, `iB` allowed).
fn parse_bytes(text: &str) -> std::result::Result<u64, String> {
    let t = text.trim();
    let t = t
        .strip_suffix("iB")
        .or_else(|| t.strip_suffix('B'))
        .unwrap_or(t);
    let (digits, shift) = match t.char_indices().last() {
        Some((i, c)) if c.is_ascii_alphabetic() => {
            let shift = match c.to_ascii_uppercase() {
                'K' => 10,
                'M' => 20,
                'G' => 30,
                'T' => 40,
                _ => return Err(format!("\"{text}\" is not a byte count (e.g. 512M, 4G)")),
            };
            (&t[..i], shift)
        }
        _ => (t, 0),
    };
    digits
        .parse::<u64>()
        .ok()
        .and_then(|n| n.checked_mul(1u64 << shift))
        .ok_or_else(|| format!("\"{text}\" is not a byte count (e.g. 512M, 4G)"))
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
/// `options.samples` in place of its own, read under `input`.
fn load_scene(path: &Path, options: &ModelOptions, input: &InputArgs) -> Result<Scene> {
    let mut loader = input.loader()?;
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

/// `--aov`: output names separated by commas (`depth,normal,id`), as `image.outputs` takes them
/// (`id` is `object_id`; `color` is always written).
fn parse_aovs(text: &str) -> std::result::Result<illum::scene::AovSet, String> {
    let mut set = illum::scene::AovSet::NONE;
    for name in text.split(',').map(str::trim).filter(|n| !n.is_empty()) {
        if name == "color" {
            continue;
        }
        let aov = illum::scene::Aov::from_name(name).ok_or_else(|| {
            let names: Vec<&str> = illum::scene::Aov::ALL.iter().map(|a| a.name()).collect();
            format!(
                "\"{name}\" is not an output: use {} (or id)",
                names.join(", ")
            )
        })?;
        set = set.with(aov);
    }
    Ok(set)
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

#[cfg(test)]
mod tests {
    use super::parse_bytes;

    #[test]
    fn byte_counts_take_binary_suffixes() {
        assert_eq!(parse_bytes("1024"), Ok(1024));
        assert_eq!(parse_bytes("4K"), Ok(4096));
        assert_eq!(parse_bytes("2G"), Ok(2 << 30));
        assert_eq!(parse_bytes("512MiB"), Ok(512 << 20));
        assert_eq!(parse_bytes("3 GB".replace(' ', "").as_str()), Ok(3 << 30));
        for bad in ["", "G", "12Q", "-1", "99999999999T"] {
            assert!(parse_bytes(bad).is_err(), "{bad}");
        }
    }
}
