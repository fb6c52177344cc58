//! Atomic writes: into a hidden temporary file in the destination's folder (named for the host
//! and process, so a later run can remove a killed process's leftovers), flushed and synced, then
//! renamed over the destination.
//!
//! Only `std`: the temporary file is created with `create_new` (it fails rather than opens a file
//! that exists), under a name no other process uses (host, process id, a per-process counter), and
//! removed on every error. That is all `tempfile` did here, and this module is in the lean core
//! (the pipeline cache writes through it), where tempfile's tree (rustix, getrandom, fastrand)
//! would cost more than the 30 lines below.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::{Error, Result};

/// Every temporary file ends so.
const TEMP_SUFFIX: &str = ".tmp";

fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().replace(['-', '/'], "_"))
        .unwrap_or_else(|_| "host".to_string())
}

/// Temporary files are hidden and carry the host and process that wrote them, so a later run can
/// tell the leftovers of a killed process from the files of one still writing (several shards may
/// share an output folder).
fn temp_prefix() -> String {
    format!(".illum-{}-{}-", host_name(), std::process::id())
}

/// Removes the temporary files that a killed illum process on this host left in `dir` (those whose
/// process is gone). Returns how many were removed.
pub fn remove_stale_temp_files(dir: &Path) -> Result<usize> {
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(source) => {
            return Err(Error::Io {
                path: dir.to_path_buf(),
                source,
            })
        }
    };
    let ours = format!(".illum-{}-", host_name());
    let mut removed = 0;
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(rest) = name.strip_prefix(&ours) else {
            continue;
        };
        if !name.ends_with(TEMP_SUFFIX) {
            continue;
        }
        let Some(pid) = rest.split('-').next().and_then(|p| p.parse::<u32>().ok()) else {
            continue;
        };
        let alive = Path::new("/proc").join(pid.to_string()).exists();
        if !alive && std::fs::remove_file(entry.path()).is_ok() {
            removed += 1;
        }
    }
    Ok(removed)
}

/// Writes `bytes` to `path` atomically (a temporary file in the same folder, then a rename).
pub fn write_bytes_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomically_with(path, |writer| {
        writer.write_all(bytes).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
    })
}

/// Numbers this process's temporary files, so two writes at once never pick one name.
static NEXT_TEMP: AtomicU64 = AtomicU64::new(0);

/// A temporary file that is removed when dropped, unless it was renamed into place.
struct TempFile {
    path: PathBuf,
    file: File,
    persisted: bool,
}

impl TempFile {
    /// A new file in `dir`, named [`temp_prefix`], a counter, [`TEMP_SUFFIX`]. A name that exists
    /// (a leftover of an earlier process with this id) is skipped, a bounded number of times.
    fn create(dir: &Path) -> std::io::Result<TempFile> {
        const TRIES: u32 = 1000;
        let prefix = temp_prefix();
        let mut last = None;
        for _ in 0..TRIES {
            let n = NEXT_TEMP.fetch_add(1, Ordering::Relaxed);
            let path = dir.join(format!("{prefix}{n}{TEMP_SUFFIX}"));
            let mut options = OpenOptions::new();
            options.write(true).create_new(true);
            #[cfg(unix)]
            {
                // The file becomes the output: the usual mode less the umask.
                use std::os::unix::fs::OpenOptionsExt;
                options.mode(0o666);
            }
            match options.open(&path) {
                Ok(file) => {
                    return Ok(TempFile {
                        path,
                        file,
                        persisted: false,
                    })
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
                Err(e) => return Err(e),
            }
        }
        Err(last.unwrap_or_else(|| std::io::ErrorKind::AlreadyExists.into()))
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if !self.persisted {
            // Best effort: the error that got here is the one to report.
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// Encodes into a temporary file next to `path`, syncs it, and renames it over `path`. On failure
/// the temporary file is removed. The encoder reports illum's own errors.
pub(crate) fn write_atomically_with(
    path: &Path,
    encode: impl FnOnce(&mut BufWriter<&mut File>) -> Result<()>,
) -> Result<()> {
    let io_error = |source: std::io::Error| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let mut temp = TempFile::create(&dir).map_err(io_error)?;
    {
        let mut writer = BufWriter::new(&mut temp.file);
        encode(&mut writer)?;
        writer.flush().map_err(io_error)?;
    }
    temp.file.sync_all().map_err(io_error)?;
    std::fs::rename(&temp.path, path).map_err(io_error)?;
    temp.persisted = true;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .expect("a folder")
            .map(|e| {
                e.expect("an entry")
                    .file_name()
                    .to_string_lossy()
                    .into_owned()
            })
            .collect();
        names.sort();
        names
    }

    #[test]
    fn a_failed_write_leaves_nothing_and_a_taken_name_is_skipped() {
        let dir = tempfile::tempdir().expect("a temporary folder");
        let path = dir.path().join("out.bin");
        let error = write_atomically_with(&path, |writer| {
            writer.write_all(b"half").map_err(|source| Error::Io {
                path: path.clone(),
                source,
            })?;
            Err(Error::Internal("the encoder failed"))
        })
        .unwrap_err();
        assert!(matches!(error, Error::Internal(_)), "{error}");
        assert!(names(dir.path()).is_empty(), "{:?}", names(dir.path()));

        // The next names this process would take, left by an earlier process with its id.
        let next = NEXT_TEMP.load(Ordering::Relaxed);
        let taken: Vec<String> = (next..next + 3)
            .map(|n| format!("{}{n}{TEMP_SUFFIX}", temp_prefix()))
            .collect();
        for name in &taken {
            std::fs::write(dir.path().join(name), b"left over").expect("written");
        }
        write_bytes_atomically(&path, b"whole").expect("written past the taken names");
        assert_eq!(std::fs::read(&path).expect("read"), b"whole");
        let mut expected = taken.clone();
        expected.push("out.bin".into());
        expected.sort();
        assert_eq!(names(dir.path()), expected, "the leftovers are not touched");
    }
}
