//! What a glTF import gives the scene loader (feature `scene-files`): a `GltfModel` of meshes,
//! materials, instances, lights and cameras. Without the `gltf` feature [`load`] refuses every
//! glTF file, by name, and the types stay for the model-file code that matches on them.

#[cfg(not(feature = "gltf"))]
use std::path::Path;

use glam::{DMat4, DVec3};

use crate::scene::{Cull, Light, Material, Mesh};
#[cfg(not(feature = "gltf"))]
use crate::{Error, Result};

/// A mesh drawn under a node.
#[derive(Debug, Clone)]
pub(crate) struct Instance {
    /// Index into [`GltfModel::meshes`].
    pub mesh: usize,
    /// The node's world transform (invertible).
    pub transform: DMat4,
    /// The node's index in the file (the `object_id` output's provenance).
    pub node: usize,
    /// Its EXT_mesh_gpu_instancing placement, and the node's count of them: (0, 1) for a node
    /// without the extension.
    pub placement: (usize, usize),
}

/// A camera's projection.
#[derive(Debug, Clone, Copy, PartialEq)]
// Only the importer makes one; without the `gltf` feature model files still match on it.
#[cfg_attr(not(feature = "gltf"), allow(dead_code))]
pub(crate) enum Projection {
    /// `yfov` in degrees, `znear`, `zfar` (`None`: infinite).
    Perspective {
        fov_y_deg: f64,
        near: f64,
        far: Option<f64>,
    },
    /// illum draws perspective projections only.
    Orthographic,
}

/// A camera placed by a node of the drawn scene, in world space.
#[derive(Debug, Clone)]
pub(crate) struct PlacedCamera {
    /// Index into the file's `cameras`.
    pub index: usize,
    /// The camera's name, else its node's.
    pub name: Option<String>,
    pub eye: DVec3,
    /// Unit vector along the node's -Z.
    pub forward: DVec3,
    /// Unit vector along the node's +Y.
    pub up: DVec3,
    pub projection: Projection,
}

/// A glTF file, imported.
#[derive(Debug, Clone)]
pub(crate) struct GltfModel {
    /// Drawable mesh groups (a glTF mesh gives one or two: culled, double-sided).
    pub meshes: Vec<MeshGroup>,
    /// One per `materials[]` entry, mapped (`material`); their maps index `images`.
    pub materials: Vec<Material>,
    /// The images the materials' maps read, by glTF image index (`None`: not read, or left out).
    pub images: Vec<Option<crate::scene::texture::TextureImage>>,
    /// In the drawn scene's node order.
    pub instances: Vec<Instance>,
    /// KHR_lights_punctual lights, world space, in node order.
    pub lights: Vec<Light>,
    /// In node order.
    pub cameras: Vec<PlacedCamera>,
    /// What was skipped or ignored, one message each (without the file's name).
    pub warnings: Vec<String>,
}

impl GltfModel {
    /// Culling of an instance's mesh group.
    pub fn cull(&self, instance: &Instance) -> Cull {
        self.meshes[instance.mesh].cull
    }
}

/// The primitives of one glTF mesh that share a culling mode.
#[derive(Debug, Clone)]
pub(crate) struct MeshGroup {
    pub cull: Cull,
    pub mesh: Mesh,
    /// Per part, the glTF material index; `None` for a primitive without a material.
    pub part_materials: Vec<Option<usize>>,
}

/// A transform the renderer can draw with: invertible in f64, with a normal matrix.
pub(crate) fn drawable(world: &DMat4) -> bool {
    let m3 = glam::DMat3::from_mat4(*world);
    m3.determinant().is_normal() && m3.inverse().is_finite() && world.inverse().is_finite()
}

/// Without the `gltf` feature, every glTF file is refused, by name.
#[cfg(not(feature = "gltf"))]
pub(crate) fn load(
    path: &Path,
    _policy: &crate::input::ReadPolicy,
    _budgets: &crate::scene::Budgets,
) -> Result<GltfModel> {
    Err(Error::Model {
        path: path.to_path_buf(),
        at: String::new(),
        message: "glTF import needs illum's `gltf` cargo feature (on by default), which this \
                  build was made without"
            .to_string(),
    })
}
