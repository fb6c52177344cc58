//! What one scene may cost before anything is drawn, beyond the fixed limits of `check`: the mesh
//! data decoded from one model file, and the triangles a frame draws (every object's mesh, so a
//! mesh placed under many nodes counts once per node). Each has a default that fits a 2-core,
//! 24 GB machine and an option that raises it; a scene over one is refused before its meshes are
//! uploaded, with a message naming the file, the count and the option (`docs/scene-format.md`,
//! "Limits and budgets"). The bytes read from one file are budgeted by [`crate::input::ReadPolicy`].

use super::{Mesh, Object};

/// The budgets a [`super::SceneLoader`] holds its scenes to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Budgets {
    /// Bytes of mesh data decoded from one model file (vertices at 24 bytes, indices at 4, and
    /// each glTF accessor decoded); `--max-decoded-bytes`.
    pub max_decoded_bytes: u64,
    /// Triangles drawn in one frame: the sum over objects of their meshes' triangles;
    /// `--max-triangles`.
    pub max_triangles: u64,
}

impl Budgets {
    /// The default decoded bytes per file: 2 GiB (the host copy, the scene's copy and the GPU's
    /// together stay well inside 24 GB).
    pub const DEFAULT_MAX_DECODED_BYTES: u64 = 2 << 30;
    /// The default drawn triangles: 100 million, some seconds a frame on lavapipe with two cores.
    pub const DEFAULT_MAX_TRIANGLES: u64 = 100_000_000;
}

impl Default for Budgets {
    fn default() -> Self {
        Budgets {
            max_decoded_bytes: Budgets::DEFAULT_MAX_DECODED_BYTES,
            max_triangles: Budgets::DEFAULT_MAX_TRIANGLES,
        }
    }
}

/// Bytes a mesh holds: 24 a vertex (position and normal), 4 an index.
pub(super) fn mesh_bytes(mesh: &Mesh) -> u64 {
    mesh.positions.len() as u64 * 24 + mesh.indices.len() as u64 * 4
}

/// The triangles a frame of `objects` draws.
pub(super) fn drawn_triangles(meshes: &[Mesh], objects: &[Object]) -> u64 {
    objects.iter().fold(0u64, |total, object| {
        total.saturating_add(meshes[object.mesh].triangle_count() as u64)
    })
}
