//! Triangle meshes: the built-in sphere, cube and plane, area-weighted normals, and the watertightness
//! test that `cull = "auto"` uses.
//!
//! Both the normals and the watertightness test work on *welded* positions: two vertices are the same
//! point when their coordinates are bit-for-bit equal (after mapping -0.0 to +0.0, which compare equal
//! but differ in bits). No epsilon is used, so welding never merges points that a modeller kept apart;
//! OBJ files share a `v` line between faces, which is exactly what this catches, even when `vn`/`vt`
//! indices split the vertex in the single-index buffers.

use std::collections::HashMap;

use glam::DVec3;

use crate::{Error, Result};

/// An indexed triangle mesh in object space. Front faces wind counter-clockwise.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// "sphere", "cube", "plane", or the OBJ file's path.
    pub name: String,
    /// Object-space vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// One per position; may be zero-length for vertices of degenerate triangles only.
    pub normals: Vec<[f32; 3]>,
    /// Three per triangle.
    pub indices: Vec<u32>,
    /// Index ranges that take a material each (one for built-ins, one per OBJ material).
    pub parts: Vec<MeshPart>,
    /// Every edge is shared by exactly two triangles with opposite orientation.
    pub closed: bool,
    /// What varies over the surface besides the normal: UV sets, colours, tangents.
    pub attributes: VertexAttributes,
}

/// A mesh's optional per-vertex attributes, each one per position when present.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct VertexAttributes {
    /// UV sets 0 and 1 (glTF TEXCOORD_0 and _1, OBJ `vt` flipped to v' = 1 - v); (0, 0) is the
    /// image's top-left corner.
    pub uv: [Option<Vec<[f32; 2]>>; 2],
    /// Linear RGBA vertex colours (glTF COLOR_0, OBJ `v x y z r g b`); they multiply the base colour.
    pub colors: Option<Vec<[f32; 4]>>,
    /// Object-space tangents with the bitangent's sign in w (glTF TANGENT, or MikkTSpace).
    pub tangents: Option<Vec<[f32; 4]>>,
}

impl VertexAttributes {
    /// True when the mesh has none.
    pub fn is_empty(&self) -> bool {
        self.uv.iter().all(Option::is_none) && self.colors.is_none() && self.tangents.is_none()
    }
}

/// A range of [`Mesh::indices`] drawn with one material.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MeshPart {
    /// First index into [`Mesh::indices`].
    pub first_index: u32,
    /// Number of indices (three per triangle).
    pub index_count: u32,
}

/// Builds a built-in mesh.
pub(crate) type MakeMesh = fn() -> Mesh;

/// The built-in meshes by name, as `objects[].mesh` spells them.
pub(crate) const BUILTINS: [(&str, MakeMesh); 3] = [
    ("sphere", Mesh::sphere),
    ("cube", Mesh::cube),
    ("plane", Mesh::plane),
];

/// Segments around the built-in sphere's axis (longitude steps).
const SPHERE_SEGMENTS: u32 = 64;
/// Rings from pole to pole (latitude steps); the poles are single vertices with triangle fans.
const SPHERE_RINGS: u32 = 32;

impl Mesh {
    /// The built-in `sphere`: radius 1, centred at the origin, a UV sphere of 64 segments and 32 rings
    /// whose normals are the (unit) positions. UVs: `u = phi / 2 pi` around the axis (from +X
    /// towards -Z, so a map reads left to right seen from outside), `v = theta / pi` from the north
    /// pole (+Y, the image's top row). The seam is a column of its own (u = 1 beside u = 0, at the
    /// same points), and each pole is one vertex per segment (the same point, at the segment's
    /// middle u), so no triangle spans the seam or shares a pole UV; the positions weld into one
    /// closed surface, with no degenerate triangle.
    pub fn sphere() -> Mesh {
        let mut positions = Vec::new();
        let mut normals = Vec::new();
        let mut uvs = Vec::new();
        let mut push = |p: [f32; 3], uv: [f64; 2]| {
            positions.push(p);
            normals.push(p);
            uvs.push([uv[0] as f32, uv[1] as f32]);
        };
        // The position is already unit length; normalising in f64 and rounding both from the same
        // value keeps normal == position exactly.
        let unit = |p: DVec3| p.normalize().as_vec3().to_array();
        let (segments, rings) = (f64::from(SPHERE_SEGMENTS), f64::from(SPHERE_RINGS));
        for seg in 0..SPHERE_SEGMENTS {
            push(unit(DVec3::Y), [(f64::from(seg) + 0.5) / segments, 0.0]);
        }
        for ring in 1..SPHERE_RINGS {
            let theta = std::f64::consts::PI * f64::from(ring) / rings;
            let v = f64::from(ring) / rings;
            let mut first = [0.0; 3];
            for seg in 0..=SPHERE_SEGMENTS {
                let u = f64::from(seg) / segments;
                // The seam column repeats the first column's points bit for bit.
                if seg == SPHERE_SEGMENTS {
                    push(first, [1.0, v]);
                    continue;
                }
                let phi = std::f64::consts::TAU * u;
                // z = -sin(theta) sin(phi): walking towards increasing phi and decreasing latitude is
                // then counter-clockwise seen from outside.
                let p = unit(DVec3::new(
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    -theta.sin() * phi.sin(),
                ));
                if seg == 0 {
                    first = p;
                }
                push(p, [u, v]);
            }
        }
        for seg in 0..SPHERE_SEGMENTS {
            push(unit(DVec3::NEG_Y), [(f64::from(seg) + 0.5) / segments, 1.0]);
        }

        let columns = SPHERE_SEGMENTS + 1;
        let ring_start = |ring: u32| SPHERE_SEGMENTS + (ring - 1) * columns;
        let at = |ring: u32, seg: u32| ring_start(ring) + seg;
        let south = |seg: u32| ring_start(SPHERE_RINGS) + seg;
        let mut indices = Vec::new();
        for seg in 0..SPHERE_SEGMENTS {
            indices.extend([seg, at(1, seg), at(1, seg + 1)]);
        }
        for ring in 1..SPHERE_RINGS - 1 {
            for seg in 0..SPHERE_SEGMENTS {
                let (a, b) = (at(ring, seg), at(ring + 1, seg));
                let (c, d) = (at(ring + 1, seg + 1), at(ring, seg + 1));
                indices.extend([a, b, c, a, c, d]);
            }
        }
        let last = SPHERE_RINGS - 1;
        for seg in 0..SPHERE_SEGMENTS {
            indices.extend([at(last, seg), south(seg), at(last, seg + 1)]);
        }
        let mut mesh = Mesh::builtin("sphere", positions, normals, indices, true);
        mesh.attributes.uv[0] = Some(uvs);
        mesh
    }

    /// The built-in `cube`: edge 2, centred at the origin, 24 vertices (4 per face) with flat face
    /// normals, 12 triangles. Closed: the faces meet at welded positions. Each face maps the whole
    /// image, upright and unmirrored seen from outside (the face's +V axis is the image's up).
    pub fn cube() -> Mesh {
        // (normal, u, v) with u x v = normal, so n - u - v, n + u - v, n + u + v, n - u + v runs
        // counter-clockwise seen from outside.
        let faces = [
            (DVec3::X, DVec3::Y, DVec3::Z),
            (DVec3::NEG_X, DVec3::Z, DVec3::Y),
            (DVec3::Y, DVec3::Z, DVec3::X),
            (DVec3::NEG_Y, DVec3::X, DVec3::Z),
            (DVec3::Z, DVec3::X, DVec3::Y),
            (DVec3::NEG_Z, DVec3::Y, DVec3::X),
        ];
        let mut positions = Vec::with_capacity(24);
        let mut normals = Vec::with_capacity(24);
        let mut uvs = Vec::with_capacity(24);
        let mut indices = Vec::with_capacity(36);
        for (n, u, v) in faces {
            let base = positions.len() as u32;
            for (corner, uv) in [
                (n - u - v, [0.0, 1.0]),
                (n + u - v, [1.0, 1.0]),
                (n + u + v, [1.0, 0.0]),
                (n - u + v, [0.0, 0.0]),
            ] {
                positions.push(corner.as_vec3().to_array());
                normals.push(n.as_vec3().to_array());
                uvs.push(uv);
            }
            indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        }
        let mut mesh = Mesh::builtin("cube", positions, normals, indices, true);
        mesh.attributes.uv[0] = Some(uvs);
        mesh
    }

    /// The built-in `plane`: the square x, z in [-1, 1] at y = 0, normal +Y, two triangles that are
    /// counter-clockwise seen from +Y. Open, so `cull = "auto"` draws both sides. UVs `u = (x + 1) / 2`,
    /// `v = (z + 1) / 2`: seen from +Y with -Z up, the image upright.
    pub fn plane() -> Mesh {
        let positions = vec![
            [-1.0, 0.0, -1.0],
            [-1.0, 0.0, 1.0],
            [1.0, 0.0, 1.0],
            [1.0, 0.0, -1.0],
        ];
        let normals = vec![[0.0, 1.0, 0.0]; 4];
        let indices = vec![0, 1, 2, 0, 2, 3];
        let mut mesh = Mesh::builtin("plane", positions, normals, indices, false);
        mesh.attributes.uv[0] = Some(vec![[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]]);
        mesh
    }

    /// The built-in mesh called `name` ("sphere", "cube", "plane"), if it is one.
    pub fn builtin_named(name: &str) -> Option<Mesh> {
        BUILTINS
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, make)| make())
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// A mesh of one part (drawn with one material) from `positions` and `indices` (three per
    /// triangle, front faces counter-clockwise), as an engine builds one: area-weighted normals
    /// over welded positions, and [`Mesh::closed`] from the watertightness test, as an OBJ file
    /// without `vn` lines gets them. Set [`Mesh::attributes`] afterwards for UVs and colours.
    /// Fails with [`Error::InvalidUse`] when there is no triangle, the index count is not a
    /// multiple of three or exceeds `u32`, an index is out of range, or a position is not finite.
    pub fn from_triangles(
        name: impl Into<String>,
        positions: Vec<[f32; 3]>,
        indices: Vec<u32>,
    ) -> Result<Mesh> {
        let name = name.into();
        let fail = |message: String| Error::InvalidUse {
            what: format!("Mesh::from_triangles ({name})"),
            message,
        };
        if indices.is_empty()
            || !indices.len().is_multiple_of(3)
            || u32::try_from(indices.len()).is_err()
        {
            return Err(fail(format!(
                "{} indices: a mesh takes whole triangles, at least one, and at most u32::MAX indices",
                indices.len()
            )));
        }
        if let Some(i) = indices.iter().find(|&&i| i as usize >= positions.len()) {
            return Err(fail(format!(
                "index {i} is out of range for {} positions",
                positions.len()
            )));
        }
        if let Some(p) = positions.iter().find(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(fail(format!("position {p:?} is not finite")));
        }
        let normals = area_weighted_normals(&positions, &indices);
        let closed = is_closed(&positions, &indices);
        Ok(Mesh::builtin(&name, positions, normals, indices, closed))
    }

    pub(crate) fn builtin(
        name: &str,
        positions: Vec<[f32; 3]>,
        normals: Vec<[f32; 3]>,
        indices: Vec<u32>,
        closed: bool,
    ) -> Mesh {
        // The flag is stated rather than computed: the unit tests check it against `is_closed`.
        let parts = vec![MeshPart {
            first_index: 0,
            index_count: indices.len() as u32,
        }];
        Mesh {
            name: name.to_string(),
            positions,
            normals,
            indices,
            parts,
            closed,
            attributes: VertexAttributes::default(),
        }
    }
}

/// Bits of a position for welding; `x + 0.0` turns -0.0 into +0.0 so that both zeros weld.
fn weld_key(p: &[f32; 3]) -> [u32; 3] {
    p.map(|c| (c + 0.0).to_bits())
}

/// For each vertex, the index of the first vertex with the same (bit-exact) position.
fn weld(positions: &[[f32; 3]]) -> Vec<u32> {
    let mut first: HashMap<[u32; 3], u32> = HashMap::with_capacity(positions.len());
    positions
        .iter()
        .enumerate()
        .map(|(i, p)| *first.entry(weld_key(p)).or_insert(i as u32))
        .collect()
}

/// The triangles of `indices` as welded corner ids, skipping any triangle with an index outside
/// `welded` (callers validate indices first; this only keeps the helpers panic-free).
fn welded_triangles<'a>(
    welded: &'a [u32],
    indices: &'a [u32],
) -> impl Iterator<Item = [u32; 3]> + 'a {
    indices.chunks_exact(3).filter_map(move |t| {
        let corner = |i: u32| welded.get(i as usize).copied();
        Some([corner(t[0])?, corner(t[1])?, corner(t[2])?])
    })
}

/// Area-weighted vertex normals: every triangle adds its un-normalised cross product (twice its area
/// times its unit normal) to each of its corners' welded positions; each vertex gets its position's sum,
/// normalised. A vertex whose triangles are all degenerate (zero area) gets a zero normal, never NaN.
pub(crate) fn area_weighted_normals(positions: &[[f32; 3]], indices: &[u32]) -> Vec<[f32; 3]> {
    let welded = weld(positions);
    let mut sums = vec![DVec3::ZERO; positions.len()];
    for t in indices.chunks_exact(3) {
        let corner = |i: u32| {
            positions
                .get(i as usize)
                .map(|p| glam::Vec3::from_array(*p).as_dvec3())
        };
        let (Some(a), Some(b), Some(c)) = (corner(t[0]), corner(t[1]), corner(t[2])) else {
            continue;
        };
        let cross = (b - a).cross(c - a);
        for &i in t {
            sums[welded[i as usize] as usize] += cross;
        }
    }
    welded
        .iter()
        .map(|&w| {
            let sum = sums[w as usize];
            let length = sum.length();
            if length > 0.0 && length.is_finite() {
                (sum / length).as_vec3().to_array()
            } else {
                [0.0; 3]
            }
        })
        .collect()
}

/// Watertightness on welded positions: every undirected edge is used by exactly two triangles, once in
/// each direction (so the surface is closed and consistently oriented, and back faces are never seen
/// from outside).
///
/// A triangle with two welded corners the same has collapsed to a segment or a point; it covers no
/// surface, and counting its edges would turn a closed mesh with a stray collapsed triangle into an open
/// one, so it is ignored. Triangles with three distinct corners count even when they are collinear
/// (zero area): their edges are real edges of the surface. A mesh without triangles is not closed.
pub(crate) fn is_closed(positions: &[[f32; 3]], indices: &[u32]) -> bool {
    let welded = weld(positions);
    // Key: (low, high) corner ids; value: (uses low -> high, uses high -> low).
    let mut edges: HashMap<(u32, u32), (u32, u32)> = HashMap::new();
    let mut any = false;
    for [a, b, c] in welded_triangles(&welded, indices) {
        if a == b || b == c || c == a {
            continue;
        }
        any = true;
        for (from, to) in [(a, b), (b, c), (c, a)] {
            let entry = edges.entry((from.min(to), from.max(to))).or_insert((0, 0));
            if from < to {
                entry.0 += 1;
            } else {
                entry.1 += 1;
            }
        }
    }
    any && edges.values().all(|&uses| uses == (1, 1))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(p: [f32; 3]) -> DVec3 {
        glam::Vec3::from_array(p).as_dvec3()
    }

    /// Every triangle's geometric normal points away from the origin (the built-ins are centred).
    fn assert_outward(mesh: &Mesh) {
        for t in mesh.indices.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| v(mesh.positions[i as usize]));
            let n = (b - a).cross(c - a);
            assert!(n.length() > 0.0, "{}: degenerate triangle {t:?}", mesh.name);
            assert!(
                n.dot(a + b + c) > 0.0,
                "{}: triangle {t:?} faces inwards",
                mesh.name
            );
        }
    }

    #[test]
    fn sphere_is_closed_outward_and_unit() {
        let s = Mesh::sphere();
        // A pole vertex per segment, and a seam column of its own per ring.
        assert_eq!(s.positions.len(), 2 * 64 + 31 * 65);
        assert_eq!(s.triangle_count(), 2 * 64 + 30 * 64 * 2);
        assert!(s.closed && is_closed(&s.positions, &s.indices));
        // The positions weld to the 2 + 31 * 64 points of the sphere.
        let mut distinct: Vec<[u32; 3]> = s.positions.iter().map(weld_key).collect();
        distinct.sort_unstable();
        distinct.dedup();
        assert_eq!(distinct.len(), 2 + 31 * 64);
        // No triangle spans the seam: its UVs differ by less than a segment and a half.
        let uv = s.attributes.uv[0].as_deref().unwrap_or(&[]);
        assert_eq!(uv.len(), s.positions.len());
        for t in s.indices.chunks_exact(3) {
            let u: Vec<f32> = t.iter().map(|&i| uv[i as usize][0]).collect();
            let spread = u.iter().copied().fold(f32::MIN, f32::max)
                - u.iter().copied().fold(f32::MAX, f32::min);
            assert!(spread <= 1.5 / 64.0, "{t:?}: {u:?}");
        }
        assert_outward(&s);
        for (p, n) in s.positions.iter().zip(&s.normals) {
            assert_eq!(p, n);
            assert!((v(*p).length() - 1.0).abs() < 1e-6);
        }
        assert_eq!(
            s.parts,
            vec![MeshPart {
                first_index: 0,
                index_count: s.indices.len() as u32
            }]
        );
    }

    #[test]
    fn the_cube_and_plane_map_the_image_upright() {
        // On the +Z face (seen from +Z, +Y up) u grows with x and v falls with y.
        let c = Mesh::cube();
        let uv = c.attributes.uv[0].clone().unwrap_or_default();
        for (i, p) in c.positions.iter().enumerate() {
            if c.normals[i] == [0.0, 0.0, 1.0] {
                assert_eq!(uv[i], [(p[0] + 1.0) / 2.0, (1.0 - p[1]) / 2.0]);
            }
        }
        let plane = Mesh::plane();
        let uv = plane.attributes.uv[0].clone().unwrap_or_default();
        for (p, t) in plane.positions.iter().zip(&uv) {
            assert_eq!(*t, [(p[0] + 1.0) / 2.0, (p[2] + 1.0) / 2.0]);
        }
    }

    #[test]
    fn cube_is_closed_outward_and_flat() {
        let c = Mesh::cube();
        assert_eq!((c.positions.len(), c.triangle_count()), (24, 12));
        assert!(c.closed && is_closed(&c.positions, &c.indices));
        assert_outward(&c);
        for t in c.indices.chunks_exact(3) {
            let [a, b, d] = [t[0], t[1], t[2]].map(|i| v(c.positions[i as usize]));
            let face = (b - a).cross(d - a).normalize();
            for &i in t {
                assert_eq!(v(c.normals[i as usize]), face);
            }
        }
        for p in &c.positions {
            assert!(p.iter().all(|x| x.abs() == 1.0));
        }
    }

    #[test]
    fn meshes_from_triangles_get_normals_and_closedness() {
        let cube = Mesh::cube();
        // The cube's own positions and indices: flat faces, closed.
        let made = Mesh::from_triangles("box", cube.positions.clone(), cube.indices.clone())
            .expect("a valid mesh");
        assert_eq!((made.name.as_str(), made.closed), ("box", true));
        assert_eq!(made.parts, cube.parts);
        // Welded corners: each normal sums the faces that meet there (not one face's), outward.
        for (p, n) in made.positions.iter().zip(&made.normals) {
            let n = v(*n);
            assert!((n.length() - 1.0).abs() < 1e-6);
            assert!((0..3).all(|k| n[k] * f64::from(p[k]) > 0.3), "{p:?}: {n}");
        }
        let open = Mesh::from_triangles(
            "tri",
            vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            vec![0, 1, 2],
        )
        .expect("a triangle");
        assert!(!open.closed);
        assert_eq!(open.normals, vec![[0.0, 0.0, 1.0]; 3]);
        assert!(open.attributes.is_empty());
    }

    #[test]
    fn inconsistent_triangles_are_refused_by_name() {
        let three = vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        type Case = (Vec<[f32; 3]>, Vec<u32>, &'static str);
        let cases: [Case; 4] = [
            (three.clone(), vec![], "0 indices"),
            (three.clone(), vec![0, 1], "2 indices"),
            (
                three.clone(),
                vec![0, 1, 3],
                "index 3 is out of range for 3 positions",
            ),
            (
                vec![[0.0; 3], [f32::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]],
                vec![0, 1, 2],
                "is not finite",
            ),
        ];
        for (positions, indices, expected) in cases {
            let error = Mesh::from_triangles("bad", positions, indices).unwrap_err();
            let text = error.to_string();
            assert!(matches!(error, Error::InvalidUse { .. }), "{text}");
            assert!(
                text.contains("Mesh::from_triangles (bad)") && text.contains(expected),
                "{text}"
            );
        }
    }

    #[test]
    fn plane_faces_up_and_is_open() {
        let p = Mesh::plane();
        assert_eq!(p.triangle_count(), 2);
        assert!(!p.closed && !is_closed(&p.positions, &p.indices));
        for t in p.indices.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| v(p.positions[i as usize]));
            let n = (b - a).cross(c - a);
            assert!(n.y > 0.0 && n.x == 0.0 && n.z == 0.0);
        }
    }

    #[test]
    fn area_weighting_and_welding() {
        // Two triangles sharing the edge (0,0,0)-(1,0,0), with the shared corners duplicated (as OBJ
        // single-index buffers do) and one zero written as -0.0: a large one in the z = 0 plane
        // (area 2, normal +Z) and a small one in the y = 0 plane (area 0.5, normal -Y).
        let positions = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 4.0, 0.0],
            [-0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let indices = [0, 1, 2, 3, 4, 5];
        let n = area_weighted_normals(&positions, &indices);
        // Shared corners: (0,0,4) + (0,-1,0) normalised.
        let shared = DVec3::new(0.0, -1.0, 4.0).normalize().as_vec3().to_array();
        assert_eq!([n[0], n[1], n[3], n[4]], [shared; 4]);
        assert_eq!(n[2], [0.0, 0.0, 1.0]);
        assert_eq!(n[5], [0.0, -1.0, 0.0]);
    }

    #[test]
    fn degenerate_triangles_give_zero_normals_and_are_ignored_by_closedness() {
        let mut cube = Mesh::cube();
        let extra = cube.positions.len() as u32;
        cube.positions.push([5.0, 5.0, 5.0]);
        cube.positions.push([5.0, 5.0, 5.0]);
        // A triangle collapsed to a point, off the cube.
        cube.indices.extend([extra, extra + 1, extra]);
        let n = area_weighted_normals(&cube.positions, &cube.indices);
        assert_eq!(n[extra as usize], [0.0; 3]);
        assert!(n.iter().flatten().all(|x| x.is_finite()));
        assert!(is_closed(&cube.positions, &cube.indices));
    }

    #[test]
    fn flipped_or_missing_triangles_are_not_closed() {
        let cube = Mesh::cube();
        let mut flipped = cube.indices.clone();
        flipped.swap(0, 1);
        assert!(!is_closed(&cube.positions, &flipped));
        assert!(!is_closed(&cube.positions, &cube.indices[3..]));
        assert!(!is_closed(&cube.positions, &[]));
        // Out-of-range indices neither panic nor count.
        assert!(!is_closed(&cube.positions, &[0, 1, 99]));
        assert_eq!(
            area_weighted_normals(&cube.positions, &[0, 1, 99])[0],
            [0.0; 3]
        );
    }
}
