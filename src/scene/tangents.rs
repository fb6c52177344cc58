//! MikkTSpace tangents for meshes that a normal map is drawn on but that bring none (glTF
//! requires MikkTSpace's, and OBJ files and the built-in meshes have no tangents at all), with
//! the `bevy_mikktspace` crate. MikkTSpace reads UVs with v up (OpenGL's texture space), so it is
//! given `(u, 1 - v)` of illum's top-left-origin UVs: its bitangent `B = w (N x T)` then points
//! towards the image's top, where a normal map's +Y points (glTF's convention, and what the
//! sample viewer's screen-space frame gives). MikkTSpace works per triangle corner; a vertex whose corners get
//! different tangents (a UV seam, a mirrored island) is split into one vertex per tangent, so the
//! indexed mesh carries exactly the per-corner result.
//!
//! In the lean core: a loaded scene gets tangents where a normal map needs them, and a
//! programmatic mesh through [`Mesh::generate_tangents`] (bevy_mikktspace is pure Rust and
//! small, and the tangents a glTF normal map was authored against are MikkTSpace's).

use std::collections::HashMap;

use bevy_mikktspace::{generate_tangents, Geometry, TangentSpace};

use super::Mesh;
use crate::{Error, Result};

/// The mesh as MikkTSpace reads it: its triangles, and a tangent per corner out.
struct Corners<'a> {
    mesh: &'a Mesh,
    uv: &'a [[f32; 2]],
    tangents: Vec<[f32; 4]>,
}

impl Corners<'_> {
    fn vertex(&self, face: usize, vert: usize) -> usize {
        self.mesh.indices[face * 3 + vert] as usize
    }
}

impl Geometry for Corners<'_> {
    fn num_faces(&self) -> usize {
        self.mesh.indices.len() / 3
    }

    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }

    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.positions[self.vertex(face, vert)]
    }

    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.normals[self.vertex(face, vert)]
    }

    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        let [u, v] = self.uv[self.vertex(face, vert)];
        [u, 1.0 - v]
    }

    fn set_tangent(&mut self, tangent: Option<TangentSpace>, face: usize, vert: usize) {
        // No tangent (a degenerate triangle with no neighbour to borrow from): the zero tangent,
        // which leaves the normal map's x and y out (the shader's frame then has no T and B).
        self.tangents[face * 3 + vert] = tangent.map_or([0.0; 4], |t| t.tangent_encoded());
    }
}

impl Mesh {
    /// Gives the mesh MikkTSpace tangents computed from UV set `uv_set` (0 or 1), what a normal
    /// map drawn on it needs: vertices whose triangle corners get different tangents (a UV seam, a
    /// mirrored island) are split, copying their other attributes. Does nothing when the mesh has
    /// tangents already or lacks that UV set. A loaded scene does this itself; a programmatic
    /// mesh calls it (or brings its own tangents). Fails with [`Error::InvalidUse`], changing
    /// nothing, when the mesh is not consistent: an index out of range, an attribute that is not
    /// one per position, or an index count that is not a multiple of three.
    pub fn generate_tangents(&mut self, uv_set: usize) -> Result<()> {
        let vertices = self.positions.len();
        let fail = |message: String| Error::InvalidUse {
            what: format!("Mesh::generate_tangents ({})", self.name),
            message,
        };
        if !self.indices.len().is_multiple_of(3) {
            return Err(fail(format!(
                "{} indices are not whole triangles",
                self.indices.len()
            )));
        }
        if let Some(i) = self.indices.iter().find(|&&i| i as usize >= vertices) {
            return Err(fail(format!(
                "index {i} is out of range for {vertices} positions"
            )));
        }
        let [uv0, uv1] = &self.attributes.uv;
        let lengths = [
            ("normals", Some(self.normals.len())),
            ("UV set 0 coordinates", uv0.as_ref().map(Vec::len)),
            ("UV set 1 coordinates", uv1.as_ref().map(Vec::len)),
            ("colours", self.attributes.colors.as_ref().map(Vec::len)),
        ];
        for (what, len) in lengths {
            if let Some(len) = len.filter(|&len| len != vertices) {
                return Err(fail(format!(
                    "{len} {what} for {vertices} positions: one per position is needed"
                )));
            }
        }
        add_tangents(self, uv_set);
        Ok(())
    }
}

/// Gives `mesh` MikkTSpace tangents computed from UV set `uv_set`, splitting vertices whose
/// corners disagree. Does nothing when the mesh has tangents already or lacks that UV set.
pub(super) fn add_tangents(mesh: &mut Mesh, uv_set: usize) {
    if mesh.attributes.tangents.is_some() {
        return;
    }
    let Some(uv) = mesh.attributes.uv.get(uv_set).and_then(Option::as_ref) else {
        return;
    };
    let mut corners = Corners {
        mesh,
        uv,
        tangents: vec![[0.0; 4]; mesh.indices.len()],
    };
    // The crate's error type has no variants: generation cannot fail.
    if generate_tangents(&mut corners).is_err() {
        return;
    }
    let tangents = corners.tangents;
    let old = mesh.positions.len();
    let mut per_vertex: Vec<Option<[f32; 4]>> = vec![None; old];
    let mut splits: HashMap<(u32, [u32; 4]), u32> = HashMap::new();
    let mut copies: Vec<u32> = Vec::new();
    for (corner, index) in mesh.indices.iter_mut().enumerate() {
        let t = tangents[corner];
        let v = *index as usize;
        match per_vertex[v] {
            None => per_vertex[v] = Some(t),
            Some(first) if first.map(f32::to_bits) == t.map(f32::to_bits) => {}
            Some(_) => {
                let next = (old + copies.len()) as u32;
                let copy = *splits
                    .entry((*index, t.map(f32::to_bits)))
                    .or_insert_with(|| {
                        copies.push(*index);
                        next
                    });
                *index = copy;
                if copy == next {
                    per_vertex.push(Some(t));
                }
            }
        }
    }
    fn extend<T: Copy>(values: &mut Vec<T>, copies: &[u32]) {
        let added: Vec<T> = copies.iter().map(|&i| values[i as usize]).collect();
        values.extend(added);
    }
    extend(&mut mesh.positions, &copies);
    extend(&mut mesh.normals, &copies);
    for set in mesh.attributes.uv.iter_mut().flatten() {
        extend(set, &copies);
    }
    if let Some(colors) = mesh.attributes.colors.as_mut() {
        extend(colors, &copies);
    }
    mesh.attributes.tangents = Some(
        per_vertex
            .into_iter()
            .map(|t| t.unwrap_or([0.0; 4]))
            .collect(),
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cube_gets_unit_tangents_along_its_u_axis() {
        let mut cube = Mesh::cube();
        add_tangents(&mut cube, 0);
        let tangents = cube.attributes.tangents.clone().unwrap_or_default();
        assert_eq!(tangents.len(), cube.positions.len());
        // Every face maps u along its own u axis, so no vertex is split.
        assert_eq!(cube.positions.len(), 24);
        for (i, t) in tangents.iter().enumerate() {
            let n = glam::Vec3::from_array(cube.normals[i]);
            let t3 = glam::Vec3::new(t[0], t[1], t[2]);
            assert!((t3.length() - 1.0).abs() < 1e-5, "{t:?}");
            assert!(t3.dot(n).abs() < 1e-5, "{t:?} against {n}");
            assert!(t[3] == 1.0 || t[3] == -1.0);
        }
        // On the +Z face u grows with +X (T), and B = w (N x T) points to the image's top, +Y.
        let front = (0..24)
            .find(|&i| cube.normals[i] == [0.0, 0.0, 1.0])
            .unwrap_or(0);
        let t = tangents[front];
        let t3 = glam::Vec3::new(t[0], t[1], t[2]);
        assert!((t3 - glam::Vec3::X).length() < 1e-5, "{t:?}");
        let b = glam::Vec3::Z.cross(t3) * t[3];
        assert!((b - glam::Vec3::Y).length() < 1e-5, "{b}");
    }

    #[test]
    fn a_mesh_without_the_uv_set_is_left_alone() {
        let mut plane = Mesh::plane();
        add_tangents(&mut plane, 1);
        assert!(plane.attributes.tangents.is_none());
        plane
            .generate_tangents(7)
            .expect("no such set: nothing to do");
        assert!(plane.attributes.tangents.is_none());
    }

    #[test]
    fn the_public_entry_gives_what_loaded_scenes_get_and_refuses_inconsistent_meshes() {
        let mut loaded = Mesh::sphere();
        add_tangents(&mut loaded, 0);
        let mut made = Mesh::sphere();
        made.generate_tangents(0).expect("a consistent mesh");
        assert_eq!(made, loaded);
        assert!(made.attributes.tangents.is_some());

        let mut broken = Mesh::cube();
        broken.normals.pop();
        let before = broken.clone();
        let error = broken.generate_tangents(0).unwrap_err().to_string();
        assert!(error.contains("23 normals for 24 positions"), "{error}");
        assert_eq!(broken, before, "nothing changed");
        let mut out_of_range = Mesh::cube();
        out_of_range.indices[5] = 99;
        let error = out_of_range.generate_tangents(0).unwrap_err().to_string();
        assert!(
            error.contains("index 99 is out of range for 24 positions"),
            "{error}"
        );
        let mut short_uv = Mesh::cube();
        if let Some(uv) = short_uv.attributes.uv[0].as_mut() {
            uv.truncate(3);
        }
        let error = short_uv.generate_tangents(0).unwrap_err().to_string();
        assert!(
            error.contains("3 UV set 0 coordinates for 24 positions"),
            "{error}"
        );
    }
}
