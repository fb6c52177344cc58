//! An Xvfb server of a test's own, for the tests that open windows (`tests/view.rs`,
//! `tests/triangle_host.rs`).

use std::io::{BufRead, BufReader};
use std::process::{Child, ChildStdout, Command, Stdio};

/// An Xvfb server on a display number it picks itself (`-displayfd`), killed on drop.
pub struct Xvfb {
    child: Child,
    /// `:N`, for `DISPLAY`.
    pub display: String,
    // Held open: a closed pipe would kill Xvfb (SIGPIPE) if it wrote to it again.
    _stdout: BufReader<ChildStdout>,
}

impl Xvfb {
    /// Starts the server and waits until it accepts connections.
    pub fn start() -> Xvfb {
        let mut child = Command::new("Xvfb")
            .args([
                "-displayfd",
                "1",
                "-screen",
                "0",
                "1024x768x24",
                "-nolisten",
                "tcp",
            ])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("Xvfb runs (Debian: xvfb; scripts/setup.sh installs it)");
        // Xvfb writes the display number once it accepts connections.
        let mut line = String::new();
        let mut stdout = BufReader::new(child.stdout.take().expect("piped stdout"));
        stdout
            .read_line(&mut line)
            .expect("Xvfb reports its display");
        let number: u32 = line
            .trim()
            .parse()
            .unwrap_or_else(|_| panic!("Xvfb reported {line:?} as its display"));
        Xvfb {
            child,
            display: format!(":{number}"),
            _stdout: stdout,
        }
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
