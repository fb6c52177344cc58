//! The one reader for files that a scene, a model or a batch names (`docs/untrusted-input.md`):
//! scene and sweep files, glTF files and their buffers, OBJ and MTL files, included files, batch
//! inputs. Such a file may come from someone the operator does not trust, so before a byte is read:
//!
//! - the path is resolved with every symlink followed, and with a confinement folder set
//!   ([`ReadPolicy::confined`], `--confine DIR`) a path that resolves outside it is refused;
//! - only a regular file is opened, as its metadata says (a FIFO, a device, a socket or a folder is
//!   an error naming it), and it is opened with `O_NONBLOCK`, so even a file swapped for a FIFO
//!   after the check cannot block the open;
//! - the opened file is checked again (it must be the regular file that was checked, and on Linux
//!   the file actually opened, as `/proc/self/fd` names it, must lie inside the confinement folder,
//!   which catches a folder swapped for a symlink between the check and the open);
//! - no more is read than the format declares for it (a glTF buffer's `byteLength`), and a file
//!   that would need more than the per-file budget ([`ReadPolicy::max_file_bytes`],
//!   `--max-file-bytes`) is refused before it is read.
//!
//! Reading is the only thing this module does: what the bytes mean is for the format's reader.

use std::fs::{File, Metadata};
use std::io::Read;
use std::path::{Path, PathBuf};

/// Where referenced files may come from and how large they may be.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReadPolicy {
    /// The confinement folder, canonical; `None`: any path.
    confine: Option<PathBuf>,
    max_file_bytes: u64,
}

impl Default for ReadPolicy {
    /// No confinement folder, [`ReadPolicy::DEFAULT_MAX_FILE_BYTES`] per file.
    fn default() -> Self {
        ReadPolicy {
            confine: None,
            max_file_bytes: ReadPolicy::DEFAULT_MAX_FILE_BYTES,
        }
    }
}

impl ReadPolicy {
    /// The default per-file budget: 2 GiB, a large scanned model's buffer, and a twelfth of a
    /// 24 GB machine's memory.
    pub const DEFAULT_MAX_FILE_BYTES: u64 = 2 << 30;

    /// Any path, [`ReadPolicy::DEFAULT_MAX_FILE_BYTES`] per file.
    pub fn new() -> ReadPolicy {
        ReadPolicy::default()
    }

    /// Only files that resolve (symlinks followed) inside `dir`, which must be an existing folder.
    pub fn confined(self, dir: &Path) -> Result<ReadPolicy, ReadError> {
        let root = std::fs::canonicalize(dir).map_err(|source| ReadError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        if !root.is_dir() {
            return Err(ReadError::NotAFolder {
                path: dir.to_path_buf(),
            });
        }
        Ok(ReadPolicy {
            confine: Some(root),
            ..self
        })
    }

    /// At most `bytes` bytes read from any one file.
    pub fn with_max_file_bytes(self, bytes: u64) -> ReadPolicy {
        ReadPolicy {
            max_file_bytes: bytes,
            ..self
        }
    }

    /// The confinement folder (canonical), if any.
    pub fn confine_dir(&self) -> Option<&Path> {
        self.confine.as_deref()
    }

    /// The most bytes read from any one file.
    pub fn max_file_bytes(&self) -> u64 {
        self.max_file_bytes
    }

    /// Where `path` resolves (symlinks followed), checked against the confinement folder: for a
    /// caller that must know whether a reference is allowed before it reads it.
    pub fn resolve(&self, path: &Path) -> Result<PathBuf, ReadError> {
        let resolved = std::fs::canonicalize(path).map_err(|source| ReadError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        self.check_inside(path, &resolved)?;
        Ok(resolved)
    }

    fn check_inside(&self, path: &Path, resolved: &Path) -> Result<(), ReadError> {
        match &self.confine {
            Some(root) if !resolved.starts_with(root) => Err(ReadError::Outside {
                path: path.to_path_buf(),
                resolved: resolved.to_path_buf(),
                root: root.clone(),
            }),
            _ => Ok(()),
        }
    }
}

/// Why a referenced file was not read. Each names the path as it was given; [`ReadError::reason`]
/// is the message without it, for a caller that names the file itself.
#[derive(Debug)]
pub enum ReadError {
    /// The file could not be resolved, opened or read.
    Io {
        /// The path as given.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// Not a regular file: only regular files are read.
    NotRegular {
        /// The path as given.
        path: PathBuf,
        /// What it is: `a FIFO (named pipe)`, `a character device`, `a folder`...
        kind: &'static str,
    },
    /// The confinement folder is not a folder.
    NotAFolder {
        /// The path as given.
        path: PathBuf,
    },
    /// The path resolves outside the confinement folder.
    Outside {
        /// The path as given.
        path: PathBuf,
        /// Where it resolves, symlinks followed.
        resolved: PathBuf,
        /// The confinement folder.
        root: PathBuf,
    },
    /// Reading it would take more than the per-file budget.
    TooLarge {
        /// The path as given.
        path: PathBuf,
        /// The bytes that would be read.
        size: u64,
        /// The budget.
        limit: u64,
    },
    /// The file changed between its check and its open (another file, or no longer regular).
    Changed {
        /// The path as given.
        path: PathBuf,
    },
    /// A text file that is not UTF-8.
    NotText {
        /// The path as given.
        path: PathBuf,
    },
}

impl ReadError {
    /// The path as given.
    pub fn path(&self) -> &Path {
        match self {
            ReadError::Io { path, .. }
            | ReadError::NotRegular { path, .. }
            | ReadError::NotAFolder { path }
            | ReadError::Outside { path, .. }
            | ReadError::TooLarge { path, .. }
            | ReadError::Changed { path }
            | ReadError::NotText { path } => path,
        }
    }

    /// What is wrong, without the path.
    pub fn reason(&self) -> String {
        match self {
            ReadError::Io { source, .. } => source.to_string(),
            ReadError::NotRegular { kind, .. } => {
                format!("is {kind}, not a regular file: only regular files are read")
            }
            ReadError::NotAFolder { .. } => "is not a folder (--confine takes a folder)".into(),
            ReadError::Outside { resolved, root, .. } => format!(
                "resolves to {}, outside the confinement folder {} (--confine): refused",
                resolved.display(),
                root.display()
            ),
            ReadError::TooLarge { size, limit, .. } => format!(
                "{size} bytes to read exceed the budget of {limit} bytes per file \
                 (--max-file-bytes raises it)"
            ),
            ReadError::Changed { .. } => "changed while it was being opened: refused".into(),
            ReadError::NotText { .. } => "is not UTF-8 text".into(),
        }
    }
}

impl std::fmt::Display for ReadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.path().display(), self.reason())
    }
}

impl std::error::Error for ReadError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ReadError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// Reads the referenced file `path` under `policy`: the whole file, or its first `declared` bytes
/// when the format declares how many it holds (a glTF buffer's `byteLength`; a longer file's tail
/// is not read). A shorter file gives what it has: the format's reader checks the length.
pub fn read_referenced(
    path: &Path,
    policy: &ReadPolicy,
    declared: Option<u64>,
) -> Result<Vec<u8>, ReadError> {
    let io = |source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    };
    let resolved = policy.resolve(path)?;
    let checked = std::fs::metadata(&resolved).map_err(io)?;
    regular(path, &checked)?;
    let mut file = open_nonblocking(&resolved).map_err(io)?;
    let opened = file.metadata().map_err(io)?;
    if !opened.is_file() || !same_file(&checked, &opened) {
        return Err(ReadError::Changed {
            path: path.to_path_buf(),
        });
    }
    if let Some(actual) = opened_path(&file) {
        policy.check_inside(path, &actual)?;
    }
    let size = declared.map_or(opened.len(), |d| d.min(opened.len()));
    if size > policy.max_file_bytes {
        return Err(ReadError::TooLarge {
            path: path.to_path_buf(),
            size,
            limit: policy.max_file_bytes,
        });
    }
    // The capacity is the file's real size (at most the budget), never a claim.
    let mut bytes = Vec::with_capacity(size as usize);
    file.by_ref()
        .take(size)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    Ok(bytes)
}

/// [`read_referenced`] for a text file (a scene, a sweep): the whole file, as UTF-8.
pub fn read_text(path: &Path, policy: &ReadPolicy) -> Result<String, ReadError> {
    let bytes = read_referenced(path, policy, None)?;
    String::from_utf8(bytes).map_err(|_| ReadError::NotText {
        path: path.to_path_buf(),
    })
}

/// Whether `path` is a regular file that `policy` lets illum read, without reading it (for a
/// reader that picks among candidate names).
pub fn is_readable_file(path: &Path, policy: &ReadPolicy) -> bool {
    policy
        .resolve(path)
        .ok()
        .and_then(|resolved| std::fs::metadata(resolved).ok())
        .is_some_and(|m| m.is_file())
}

/// Refuses anything but a regular file, naming what it is.
fn regular(path: &Path, metadata: &Metadata) -> Result<(), ReadError> {
    if metadata.is_file() {
        return Ok(());
    }
    Err(ReadError::NotRegular {
        path: path.to_path_buf(),
        kind: kind_of(metadata),
    })
}

fn kind_of(metadata: &Metadata) -> &'static str {
    let kind = metadata.file_type();
    if kind.is_dir() {
        return "a folder";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if kind.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if kind.is_char_device() {
            return "a character device";
        }
        if kind.is_block_device() {
            return "a block device";
        }
        if kind.is_socket() {
            return "a socket";
        }
    }
    "not a regular file"
}

/// Opens for reading without blocking (a FIFO swapped in after the check opens at once, and is
/// then refused as not regular) and without following a final symlink swapped in after the check.
fn open_nonblocking(path: &Path) -> std::io::Result<File> {
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK | libc::O_NOFOLLOW);
    }
    options.open(path)
}

#[cfg(unix)]
fn same_file(a: &Metadata, b: &Metadata) -> bool {
    use std::os::unix::fs::MetadataExt;
    a.dev() == b.dev() && a.ino() == b.ino()
}

#[cfg(not(unix))]
fn same_file(_: &Metadata, _: &Metadata) -> bool {
    true
}

/// The path of the file actually opened, where the system says (Linux: `/proc/self/fd`).
#[cfg(target_os = "linux")]
fn opened_path(file: &File) -> Option<PathBuf> {
    use std::os::fd::AsRawFd;
    std::fs::read_link(format!("/proc/self/fd/{}", file.as_raw_fd())).ok()
}

#[cfg(not(target_os = "linux"))]
fn opened_path(_: &File) -> Option<PathBuf> {
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_a_regular_file_up_to_its_declared_length() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.bin");
        std::fs::write(&path, b"0123456789").unwrap();
        let policy = ReadPolicy::new();
        assert_eq!(
            read_referenced(&path, &policy, None).unwrap(),
            b"0123456789"
        );
        assert_eq!(read_referenced(&path, &policy, Some(4)).unwrap(), b"0123");
        assert_eq!(
            read_referenced(&path, &policy, Some(99)).unwrap(),
            b"0123456789"
        );
        let small = ReadPolicy::new().with_max_file_bytes(5);
        let err = read_referenced(&path, &small, None).unwrap_err();
        assert!(
            matches!(
                err,
                ReadError::TooLarge {
                    size: 10,
                    limit: 5,
                    ..
                }
            ),
            "{err}"
        );
        assert!(err.to_string().contains("--max-file-bytes"), "{err}");
        // Within the budget when only the declared bytes are read.
        assert_eq!(read_referenced(&path, &small, Some(5)).unwrap(), b"01234");
    }

    #[test]
    fn special_files_are_refused_by_kind() {
        let dir = tempfile::tempdir().unwrap();
        let policy = ReadPolicy::new();
        let err = read_referenced(dir.path(), &policy, None).unwrap_err();
        assert!(err.to_string().contains("is a folder"), "{err}");
        let err = read_referenced(Path::new("/dev/zero"), &policy, None).unwrap_err();
        assert!(err.to_string().contains("a character device"), "{err}");
        let fifo = dir.path().join("fifo");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: `c` is a NUL-terminated path that outlives the call.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let err = read_referenced(&fifo, &policy, None).unwrap_err();
        assert!(err.to_string().contains("a FIFO (named pipe)"), "{err}");
        let link = dir.path().join("zero.bin");
        std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
        let err = read_referenced(&link, &policy, None).unwrap_err();
        assert!(err.to_string().contains("a character device"), "{err}");
        let err = read_referenced(&dir.path().join("missing"), &policy, None).unwrap_err();
        assert!(matches!(err, ReadError::Io { .. }), "{err}");
    }

    #[test]
    fn confinement_follows_symlinks_and_dot_dot() {
        let dir = tempfile::tempdir().unwrap();
        let inside = dir.path().join("inside");
        std::fs::create_dir(&inside).unwrap();
        std::fs::write(inside.join("ok.bin"), b"ok").unwrap();
        std::fs::write(dir.path().join("secret.bin"), b"secret").unwrap();
        std::os::unix::fs::symlink("../secret.bin", inside.join("link.bin")).unwrap();
        std::os::unix::fs::symlink("ok.bin", inside.join("good-link.bin")).unwrap();
        let policy = ReadPolicy::new().confined(&inside).unwrap();
        assert_eq!(
            read_referenced(&inside.join("ok.bin"), &policy, None).unwrap(),
            b"ok"
        );
        assert_eq!(
            read_referenced(&inside.join("good-link.bin"), &policy, None).unwrap(),
            b"ok"
        );
        for escape in [inside.join("../secret.bin"), inside.join("link.bin")] {
            let err = read_referenced(&escape, &policy, None).unwrap_err();
            assert!(matches!(err, ReadError::Outside { .. }), "{err}");
            assert!(err.to_string().contains("--confine"), "{err}");
        }
        assert!(is_readable_file(&inside.join("ok.bin"), &policy));
        assert!(!is_readable_file(&inside.join("link.bin"), &policy));
        let err = ReadPolicy::new()
            .confined(&inside.join("ok.bin"))
            .unwrap_err();
        assert!(err.to_string().contains("is not a folder"), "{err}");
    }

    #[test]
    fn text_must_be_utf8() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.toml");
        std::fs::write(&path, b"a = \xff").unwrap();
        let err = read_text(&path, &ReadPolicy::new()).unwrap_err();
        assert!(err.to_string().ends_with("is not UTF-8 text"), "{err}");
    }
}
