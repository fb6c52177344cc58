//! Triangle meshes: the built-in sphere, cube and plane, area-weighted normals, and the watertightness
//! test that `cull = "auto"` uses.

/// An indexed triangle mesh in object space. Front faces wind counter-clockwise.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// "sphere", "cube", "plane", or the OBJ file's path.
    pub name: String,
    pub positions: Vec<[f32; 3]>,
    /// One per position; may be zero-length for vertices of degenerate triangles only.
    pub normals: Vec<[f32; 3]>,
    /// Three per triangle.
    pub indices: Vec<u32>,
    /// Index ranges that take a material each (one for built-ins, one per OBJ material).
    pub parts: Vec<MeshPart>,
    /// Every edge is shared by exactly two triangles with opposite orientation.
    pub closed: bool,
}

/// A range of [`Mesh::indices`] drawn with one material.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MeshPart {
    pub first_index: u32,
    pub index_count: u32,
}
