//! The `illum` binary: the command line is in `cli/`, a file per command.

mod cli;

use std::process::ExitCode;

use clap::Parser;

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
    match cli::Cli::parse().run() {
        Ok(code) => code,
        Err(error) => {
            eprintln!("error: {error:#}");
            ExitCode::FAILURE
        }
    }
}
