//! The hard caps on a scene, whoever made it (a scene file, a model file, an engine): they keep
//! sizes sane before any device is involved; each device's own limits are checked when rendering.

/// Largest `image.width` / `image.height`. A hard cap that keeps sizes sane before any device is
/// involved; the device's own image limit is checked when rendering.
pub const MAX_IMAGE_SIZE: u32 = 16384;
/// Most lights a scene may have, of any mix of types. The lit pass keeps them in one storage buffer
/// sized to the scene (4 MiB at this limit, far under the 128 MiB every device's
/// `maxStorageBufferRange` allows; the device's own limit is checked when rendering).
pub const MAX_LIGHTS: usize = 65536;
/// Most materials a scene may have in total: its own, its OBJ files', and the default.
pub const MAX_MATERIALS: usize = 256;
