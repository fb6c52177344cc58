//! Host memory in proportion to the image (docs/performance.md, "Host memory"): `illum render`'s
//! peak resident set grows with the image by at most 3 bytes per byte of output pixels. The
//! growth is measured between a 64 x 64 and a 4096 x 4096 render of the same sphere (64 MiB of
//! 8-bit pixels), so the fixed cost (the driver, the validation layer, the binary) cancels out;
//! each peak comes from the child's own resource usage (`wait4`). Before streaming, the growth was
//! 8 bytes per pixel byte (target, depth, readback, f32 copy, 8-bit copy); now it is about 2.3
//! (target, depth, a 16 MiB band). `scripts/bench-host-memory.sh` measures the 16384 x 16384 case.

use std::path::Path;
use std::process::{Command, Stdio};

/// The peak resident set of `illum render scene -o out` under validation, in bytes; asserts exit 0.
fn render_peak_rss(scene: &Path, out: &Path) -> u64 {
    // Reaped by `wait4` below, which `Child::wait` cannot stand in for: it drops the rusage.
    #[allow(clippy::zombie_processes)]
    let child = Command::new(env!("CARGO_BIN_EXE_illum"))
        .arg("render")
        .arg(scene)
        .arg("-o")
        .arg(out)
        .env_remove("ILLUM_DEVICE")
        .env("ILLUM_VALIDATION", "1")
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("the illum binary runs");
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: all-zero bytes are a valid `rusage`.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: `pid` is our child, not yet reaped (`child` is never waited on); both pointers are
    // valid for the call.
    let reaped = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(reaped, pid, "wait4: {}", std::io::Error::last_os_error());
    assert!(
        libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
        "illum render failed: status {status:#x}"
    );
    // ru_maxrss is in KiB on Linux.
    u64::try_from(usage.ru_maxrss).expect("a peak RSS") * 1024
}

fn sphere(size: u32) -> String {
    format!(
        "[image]\nwidth = {size}\nheight = {size}\n\n[camera]\neye = [0, 0, 3]\ntarget = [0, 0, 0]\n\n\
         [[objects]]\nmesh = \"sphere\"\n\n[[lights]]\ntype = \"point\"\nposition = [2, 2, 2]\n"
    )
}

#[test]
fn render_peak_memory_grows_at_most_three_times_the_pixel_bytes() {
    let dir = tempfile::tempdir().expect("temp dir");
    let peak = |size: u32| {
        let scene = dir.path().join(format!("sphere-{size}.toml"));
        std::fs::write(&scene, sphere(size)).expect("write scene");
        let out = dir.path().join(format!("sphere-{size}.png"));
        let rss = render_peak_rss(&scene, &out);
        let image = image::open(&out).expect("a readable PNG").into_rgba8();
        assert_eq!(image.dimensions(), (size, size));
        // The sphere fills the middle; the background is the default black.
        let middle = image.get_pixel(size / 2, size / 2).0;
        assert!(
            middle[..3].iter().any(|&c| c > 40),
            "lit middle: {middle:?}"
        );
        assert_eq!(image.get_pixel(0, 0).0, [0, 0, 0, 255], "background corner");
        rss
    };
    let small = peak(64);
    let size = 4096u32;
    let large = peak(size);
    let pixel_bytes = u64::from(size) * u64::from(size) * 4;
    let growth = large.saturating_sub(small);
    let ratio = growth as f64 / pixel_bytes as f64;
    println!(
        "peak RSS {} MiB at 64x64, {} MiB at {size}x{size}: growth {ratio:.2} x the pixel bytes",
        small >> 20,
        large >> 20
    );
    assert!(
        ratio <= 3.0,
        "peak RSS grew by {} MiB for {} MiB of pixels ({ratio:.2} x, limit 3 x)",
        growth >> 20,
        pixel_bytes >> 20
    );
}
