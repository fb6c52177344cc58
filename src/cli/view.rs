//! `illum view SCENE|MODEL` (feature `viewer`): the scene in a window; without the feature, a
//! message that says how to get it.

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::Args;

use super::{parse_size, GpuArgs, ModelArgs};

// Unread without the viewer feature, where `view` only explains how to get it.
#[cfg_attr(not(feature = "viewer"), allow(dead_code))]
#[derive(Args)]
pub(super) struct ViewArgs {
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
}

#[cfg(feature = "viewer")]
pub(super) fn run(args: &ViewArgs) -> Result<()> {
    let options = illum::view::ViewOptions {
        scene: args.scene.clone(),
        model: args.model.options(args.size),
        gpu: args.gpu.options(),
        size: args.size,
        frames: args.frames,
        resize: args.resize,
        exit_after_reloads: args.exit_after_reloads,
        screenshot: args.screenshot.clone(),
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
    super::check_validation(&summary.messages, "while viewing")?;
    if !summary.messages.instance_destroyed() {
        bail!("internal error: a Vulkan object outlived the viewer");
    }
    Ok(())
}

#[cfg(not(feature = "viewer"))]
pub(super) fn run(_: &ViewArgs) -> Result<()> {
    bail!(
        "this illum was built without the viewer: rebuild with `cargo build --release --features viewer`"
    )
}
