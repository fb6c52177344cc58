//! The host heap under lavapipe (src/host_heap.rs): with glibc's default thresholds every frame
//! page-faults the driver's per-draw vertex storage in again, because lavapipe frees it on its
//! queue thread after each draw and glibc hands it back to the kernel; after
//! `host_heap::keep_freed_memory` a frame faults in (almost) nothing. Faults are the process's
//! minor page faults (`getrusage`), counted over the same frames of the same prepared scene, first
//! with the defaults this test process starts with, then with the setting.

mod common;

use common::{scene, with_validated_context};
use illum::render::Renderer;
use illum::scene::OutputFormat;

/// Frames counted in each half; warm-up frames before each.
const FRAMES: u64 = 40;
const WARMUP: usize = 5;

/// A frame faulting in fewer pages than this holds no per-frame allocation of the driver's
/// (4 KiB pages: 256 KiB). Measured on this scene (lavapipe 22.3.6, validation on): about 945 a
/// frame with the defaults, 0 to 26 kept.
const KEPT_FAULTS_PER_FRAME: u64 = 64;

fn minor_faults() -> u64 {
    // SAFETY: all-zero bytes are a valid `rusage`; the pointer is valid for the call.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: as above; RUSAGE_SELF counts every thread of this process, the driver's included.
    let status = unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut usage) };
    assert_eq!(status, 0, "getrusage: {}", std::io::Error::last_os_error());
    u64::try_from(usage.ru_minflt).expect("a fault count")
}

#[test]
fn freed_driver_memory_is_not_faulted_in_again_every_frame() {
    // Four spheres of 1986 vertices: four draws, each with its own vertex storage in lavapipe.
    let mut text = String::from(
        "[image]\nwidth = 96\nheight = 64\n[camera]\neye = [0, 0, 6]\n\
         [[lights]]\ntype = \"point\"\nposition = [2, 2, 4]\n",
    );
    for x in [-1.5, -0.5, 0.5, 1.5] {
        text += &format!("[[objects]]\nmesh = \"sphere\"\nscale = 0.45\ntranslate = [{x}, 0, 0]\n");
    }
    let scene = scene("host_heap", &text);
    with_validated_context(|context| {
        let mut renderer = Renderer::new(context).expect("renderer");
        let prepared = renderer
            .prepare(&scene, OutputFormat::Rgba8)
            .expect("prepare");
        let mut faults_per_frame = || {
            for _ in 0..WARMUP {
                renderer.draw(&prepared, false).expect("draw");
            }
            let before = minor_faults();
            for _ in 0..FRAMES {
                renderer.draw(&prepared, false).expect("draw");
            }
            (minor_faults() - before) / FRAMES
        };
        let by_default = faults_per_frame();
        assert!(
            illum::host_heap::keep_freed_memory(),
            "glibc took the thresholds"
        );
        let kept = faults_per_frame();
        eprintln!("minor faults a frame: {by_default} with glibc's defaults, {kept} kept");
        assert!(
            kept < KEPT_FAULTS_PER_FRAME,
            "{kept} page faults a frame with freed memory kept (bound {KEPT_FAULTS_PER_FRAME})"
        );
        // What the setting is for: the defaults fault the driver's memory in every frame.
        assert!(
            by_default >= 2 * KEPT_FAULTS_PER_FRAME && by_default >= 4 * kept.max(1),
            "{by_default} faults a frame by default against {kept} kept: the setting changes nothing"
        );
    });
}
