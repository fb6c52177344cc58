//! Atomic writes: into a hidden temporary file in the destination's folder (named for the host
//! and process, so a later run can remove a killed process's leftovers), flushed and synced, then
//! renamed over the destination.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use image::ImageError;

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
    write_atomically(path, |writer| {
        writer.write_all(bytes).map_err(ImageError::IoError)
    })
}

pub(super) fn write_atomically(
    path: &Path,
    encode: impl FnOnce(&mut BufWriter<&mut File>) -> Result<(), ImageError>,
) -> Result<()> {
    write_atomically_with(path, |writer| {
        encode(writer).map_err(|e| match e {
            ImageError::IoError(source) => Error::Io {
                path: path.to_path_buf(),
                source,
            },
            other => Error::Output {
                path: path.to_path_buf(),
                message: format!("cannot encode the image: {other}"),
            },
        })
    })
}

/// Encodes into a temporary file next to `path`, syncs it, and renames it over `path`. On failure
/// the temporary file is dropped, which deletes it. The encoder reports illum's own errors.
pub(super) fn write_atomically_with(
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
    let mut builder = tempfile::Builder::new();
    let prefix = temp_prefix();
    builder.prefix(&prefix).suffix(TEMP_SUFFIX);
    #[cfg(unix)]
    {
        // The file becomes the output: the usual mode less the umask, not tempfile's 0600.
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut temp = builder.tempfile_in(&dir).map_err(io_error)?;
    {
        let mut writer = BufWriter::new(temp.as_file_mut());
        encode(&mut writer)?;
        writer.flush().map_err(io_error)?;
    }
    temp.as_file().sync_all().map_err(io_error)?;
    temp.persist(path).map_err(|e| io_error(e.error))?;
    Ok(())
}
