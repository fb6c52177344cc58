//! The library's error type. Every variant carries the context a user needs to act: the file, the key
//! or line, the Vulkan call, or the limit that was exceeded.

use std::path::PathBuf;

use ash::vk;

/// Everything that can go wrong in illum.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The scene file is not valid TOML/JSON or does not match the schema. `message` comes from the
    /// parser and names the line and column.
    #[error("{}: {message}", path.display())]
    SceneSyntax {
        /// The scene file.
        path: PathBuf,
        /// The parser's message, with line and column.
        message: String,
    },

    /// A value in the scene file is out of range or inconsistent. `key` is a path such as
    /// `lights[1].cutoff`.
    #[error("{}: {key}: {message}", path.display())]
    SceneValue {
        /// The scene file.
        path: PathBuf,
        /// The offending key, e.g. `lights[1].cutoff`.
        key: String,
        /// The value and what is allowed.
        message: String,
    },

    /// A model file (glTF, GLB, OBJ) cannot be imported. `at` names the element: a glTF path such
    /// as `meshes[0].primitives[1].indices` or `extensions.KHR_lights_punctual.lights[2].range`, an
    /// OBJ line; empty when the message concerns the whole file.
    #[error("{}: {}{message}", path.display(), at_prefix(at))]
    Model {
        /// The model file.
        path: PathBuf,
        /// The element, or empty.
        at: String,
        /// What is wrong, and what is allowed.
        message: String,
    },

    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },

    /// A referenced file was refused or could not be read ([`crate::input`]): not a regular file,
    /// outside the confinement folder, over the byte budget.
    /// (A file that cannot be opened or read at all is [`Error::Io`].)
    #[error(transparent)]
    Read(crate::input::ReadError),

    /// The output image could not be encoded or written.
    #[error("{}: {message}", path.display())]
    Output {
        /// The output file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },

    /// The Vulkan loader (libvulkan.so.1) could not be opened.
    #[error("cannot load the Vulkan library: {0}")]
    Loader(#[from] ash::LoadingError),

    /// A Vulkan call failed.
    #[error("{call} failed: {result}")]
    Vulkan {
        /// The Vulkan function's name.
        call: &'static str,
        /// The result it returned.
        result: vk::Result,
    },

    /// GPU memory could not be allocated.
    #[error("cannot allocate GPU memory for {what}: {source}")]
    Allocation {
        /// The resource the memory was for.
        what: String,
        /// The allocator's error.
        source: Box<dyn std::error::Error + Send + Sync>,
    },

    /// The validation layer was requested but is not installed.
    #[error("VK_LAYER_KHRONOS_validation was requested but is not installed (Debian: vulkan-validationlayers)")]
    ValidationLayerMissing,

    /// No usable Vulkan device, or none matching the user's choice.
    #[error("no suitable Vulkan device: {0}")]
    NoDevice(String),

    /// An invariant of illum itself was broken (a bug, not bad input).
    #[error("internal error: {0}")]
    Internal(&'static str),

    /// A batch input or option cannot be used. `what` names it: a file pattern, an output path,
    /// `--shard`, an environment variable.
    #[error("{what}: {message}")]
    Batch {
        /// The input or option.
        what: String,
        /// What is wrong with it.
        message: String,
    },

    /// The embedding API was used against its documented contract. `what` names the argument, such
    /// as `TargetDesc.color.initial_layout` or `frame`; `message` says what is wrong and what is
    /// allowed.
    #[error("{what}: {message}")]
    InvalidUse {
        /// The argument or call.
        what: String,
        /// What is wrong with it.
        message: String,
    },

    /// The scene needs more than the device offers. `message` gives the value, the limit, the
    /// limit's Vulkan name and the device.
    #[error("{}: {key}: {message}", path.display())]
    DeviceLimit {
        /// The scene file.
        path: PathBuf,
        /// What exceeds the device: a scene key such as `image.width`, or a feature.
        key: String,
        /// The value, the limit, its Vulkan name and the device.
        message: String,
    },

    /// Two images cannot be compared (`illum compare`, `illum::compare`): one cannot be read or
    /// decoded, or their sizes differ. `what` names the file or both sizes.
    #[error("{what}: {message}")]
    Compare {
        /// The image file, or both images.
        what: String,
        /// What is wrong.
        message: String,
    },

    /// The window system failed (`illum view`): the event loop, the window, its handles, or a
    /// surface the device cannot present to.
    #[error("{what}: {message}")]
    Window {
        /// What was being done, e.g. "cannot open the window".
        what: &'static str,
        /// The window system's or Vulkan's message.
        message: String,
    },
}

impl From<crate::input::ReadError> for Error {
    fn from(error: crate::input::ReadError) -> Error {
        match error {
            crate::input::ReadError::Io { path, source } => Error::Io { path, source },
            refused => Error::Read(refused),
        }
    }
}

/// `at: ` for a non-empty element path.
fn at_prefix(at: &str) -> String {
    if at.is_empty() {
        String::new()
    } else {
        format!("{at}: ")
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Maps a failed Vulkan call to [`Error::Vulkan`] with the call's name, for `map_err`.
pub(crate) fn vk_err(call: &'static str) -> impl FnOnce(vk::Result) -> Error {
    move |result| Error::Vulkan { call, result }
}
