//! A glTF mesh's primitives as illum meshes: triangles from TRIANGLES, TRIANGLE_STRIP and
//! TRIANGLE_FAN (indexed by u8, u16 or u32, or not indexed), points and lines skipped, normals
//! from NORMAL or, without it, flat (each triangle gets its own three vertices with its face
//! normal, as the glTF specification requires). Primitives are grouped by face culling, which
//! comes from their material's `doubleSided`: one [`MeshGroup`] for the culled primitives and one
//! for the two-sided ones, each primitive a part of its group's mesh. Primitives of a group that
//! draw the same vertices (the same attribute accessors) share one copy of them in its mesh, so a
//! file cannot multiply one accessor's vertices by its primitive count; every byte a group grows by
//! is counted against the decoded-bytes budget.

use std::collections::HashMap;
use std::sync::Arc;

use gltf::json::mesh::{Mode, Semantic};
use gltf::json::validation::Checked;

use gltf::json::accessor::Type;

use super::accessor::{read_floats, Budget, Data, Reader};
use super::{Fail, MeshGroup};
use crate::scene::mesh::is_closed;
use crate::scene::{Cull, Mesh, MeshPart, VertexAttributes};

/// What was skipped while converting, for the warnings.
#[derive(Debug, Default)]
pub(super) struct Skipped {
    /// POINTS, LINES, LINE_LOOP and LINE_STRIP primitives.
    pub points_and_lines: usize,
    /// Primitives without POSITION.
    pub no_position: usize,
    /// Primitives with morph targets (drawn without them).
    pub morph_targets: usize,
    /// Trailing indices that do not make a whole triangle.
    pub stray_indices: usize,
}

/// The triangles of `indices` drawn as `mode`, as corner index triples (glTF 2.0 §3.7.2.1).
fn triangles(mode: Mode, indices: &[u32]) -> Vec<[u32; 3]> {
    let n = indices.len();
    match mode {
        Mode::TriangleStrip => (0..n.saturating_sub(2))
            .map(|i| {
                let odd = i % 2;
                [indices[i], indices[i + 1 + odd], indices[i + 2 - odd]]
            })
            .collect(),
        Mode::TriangleFan => (1..n.saturating_sub(1))
            .map(|i| [indices[i], indices[i + 1], indices[0]])
            .collect(),
        _ => indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect(),
    }
}

/// The unit face normal of a triangle (computed in f64), or zero when it is degenerate.
fn face_normal(p: &[[f32; 3]], t: [u32; 3]) -> [f32; 3] {
    let v = |i: u32| glam::Vec3::from_array(p[i as usize]).as_dvec3();
    let cross = (v(t[1]) - v(t[0])).cross(v(t[2]) - v(t[0]));
    let length = cross.length();
    if length > 0.0 && length.is_finite() {
        (cross / length).as_vec3().to_array()
    } else {
        [0.0; 3]
    }
}

/// A primitive's optional vertex attributes, one per vertex each.
#[derive(Default)]
struct Attributes {
    uv: [Option<Vec<[f32; 2]>>; 2],
    colors: Option<Vec<[f32; 4]>>,
    tangents: Option<Vec<[f32; 4]>>,
}

impl Attributes {
    /// The attributes of the vertices `corners` (for flat normals: three per triangle).
    fn gather(&self, corners: impl Iterator<Item = u32> + Clone) -> Attributes {
        fn pick<T: Copy>(v: &Option<Vec<T>>, c: impl Iterator<Item = u32>) -> Option<Vec<T>> {
            v.as_ref().map(|v| c.map(|i| v[i as usize]).collect())
        }
        Attributes {
            uv: [
                pick(&self.uv[0], corners.clone()),
                pick(&self.uv[1], corners.clone()),
            ],
            colors: pick(&self.colors, corners.clone()),
            // Tangents belong to the shared normals; flat normals get MikkTSpace's instead.
            tangents: None,
        }
    }
}

/// One attribute of a group's mesh: its values, and whether any primitive had it (the others
/// get `fill`).
struct Column<T> {
    values: Vec<T>,
    any: bool,
    all: bool,
}

impl<T: Copy> Column<T> {
    fn new() -> Column<T> {
        Column {
            values: Vec::new(),
            any: false,
            all: true,
        }
    }

    fn extend(&mut self, given: Option<Vec<T>>, count: usize, fill: T) {
        match given {
            Some(v) => {
                self.any = true;
                self.values.extend(v);
            }
            None => {
                self.all = false;
                self.values.extend(std::iter::repeat_n(fill, count));
            }
        }
    }

    fn finish(self, need_all: bool) -> Option<Vec<T>> {
        (self.any && (self.all || !need_all)).then_some(self.values)
    }
}

/// What makes two primitives' vertices the same: their attribute accessors (and, for flat
/// normals, which are made per triangle, their indices and mode too).
type VertexKey = (Vec<(String, usize)>, Option<(Option<usize>, u32)>);

/// Bytes of one vertex's position and normal, and of one index, as the budget counts them.
const VERTEX_BYTES: u64 = 24;
const INDEX_BYTES: u64 = 4;

impl Attributes {
    /// Bytes of the attributes given, for the budget.
    fn bytes(&self) -> u64 {
        let len = |n: Option<usize>, size: usize| n.map_or(0, |n| (n * size) as u64);
        len(self.uv[0].as_ref().map(Vec::len), 8)
            + len(self.uv[1].as_ref().map(Vec::len), 8)
            + len(self.colors.as_ref().map(Vec::len), 16)
            + len(self.tangents.as_ref().map(Vec::len), 16)
    }
}

/// One group's mesh under construction.
struct Builder {
    cull: Cull,
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    uv: [Column<[f32; 2]>; 2],
    colors: Column<[f32; 4]>,
    tangents: Column<[f32; 4]>,
    indices: Vec<u32>,
    parts: Vec<MeshPart>,
    part_materials: Vec<Option<usize>>,
    /// Where each set of vertices already in `positions` starts.
    shared: HashMap<VertexKey, u32>,
}

impl Builder {
    fn new(cull: Cull) -> Builder {
        Builder {
            cull,
            positions: Vec::new(),
            normals: Vec::new(),
            uv: [Column::new(), Column::new()],
            colors: Column::new(),
            tangents: Column::new(),
            indices: Vec::new(),
            parts: Vec::new(),
            part_materials: Vec::new(),
            shared: HashMap::new(),
        }
    }

    /// Where the vertices of `key` start, if this group holds them already.
    fn shared_base(&self, key: &VertexKey) -> Option<u32> {
        self.shared.get(key).copied()
    }

    /// Appends the vertices of `key` (with one normal each, and their attributes), counted
    /// against the budget; returns where they start.
    fn add_vertices(
        &mut self,
        reader: &mut Reader,
        at: &str,
        key: VertexKey,
        (positions, normals): (Vec<[f32; 3]>, Vec<[f32; 3]>),
        attributes: Attributes,
    ) -> Result<u32, Fail> {
        let too_big = || Fail::at(at, "the mesh has more than 2^32 vertices or indices");
        let base = u32::try_from(self.positions.len()).map_err(|_| too_big())?;
        u32::try_from(self.positions.len() + positions.len()).map_err(|_| too_big())?;
        let n = positions.len();
        reader.decoded(at, n as u64 * VERTEX_BYTES + attributes.bytes())?;
        let [uv0, uv1] = attributes.uv;
        self.uv[0].extend(uv0, n, [0.0; 2]);
        self.uv[1].extend(uv1, n, [0.0; 2]);
        self.colors.extend(attributes.colors, n, [1.0; 4]);
        self.tangents
            .extend(attributes.tangents, n, [0.0, 0.0, 0.0, 1.0]);
        self.positions.extend(positions);
        self.normals.extend(normals);
        self.shared.insert(key, base);
        Ok(base)
    }

    /// Appends `triangles` over the vertices starting at `base` as one part.
    fn add_part(
        &mut self,
        reader: &mut Reader,
        at: &str,
        base: u32,
        triangles: &[[u32; 3]],
        material: Option<usize>,
    ) -> Result<(), Fail> {
        let too_big = || Fail::at(at, "the mesh has more than 2^32 vertices or indices");
        let first_index = u32::try_from(self.indices.len()).map_err(|_| too_big())?;
        let index_count = u32::try_from(triangles.len() * 3).map_err(|_| too_big())?;
        first_index.checked_add(index_count).ok_or_else(too_big)?;
        reader.decoded(at, u64::from(index_count) * INDEX_BYTES)?;
        self.indices
            .extend(triangles.iter().flatten().map(|&i| base + i));
        self.parts.push(MeshPart {
            first_index,
            index_count,
        });
        self.part_materials.push(material);
        Ok(())
    }

    fn finish(self, name: String) -> Option<MeshGroup> {
        if self.parts.is_empty() {
            return None;
        }
        let closed = is_closed(&self.positions, &self.indices);
        let [uv0, uv1] = self.uv;
        // Tangents only where every primitive gave them; else MikkTSpace makes all of them.
        let attributes = VertexAttributes {
            uv: [uv0.finish(false), uv1.finish(false)],
            colors: self.colors.finish(false),
            tangents: self.tangents.finish(true),
        };
        Some(MeshGroup {
            cull: self.cull,
            mesh: Mesh {
                name,
                positions: self.positions,
                normals: self.normals,
                indices: self.indices,
                parts: self.parts,
                closed,
                attributes,
            },
            part_materials: self.part_materials,
        })
    }
}

/// Converts mesh `index`: its drawable primitives in (at most) two groups, culled first.
pub(super) fn convert(
    reader: &mut Reader,
    index: usize,
    mesh_name: &str,
    skipped: &mut Skipped,
) -> Result<Vec<MeshGroup>, Fail> {
    let root = reader.data.root;
    let Some(mesh) = root.meshes.get(index) else {
        return Err(Fail::at(format!("meshes[{index}]"), "no such mesh"));
    };
    let mut groups = [Builder::new(Cull::Back), Builder::new(Cull::None)];
    for (k, primitive) in mesh.primitives.iter().enumerate() {
        let at = format!("meshes[{index}].primitives[{k}]");
        let mode = match primitive.mode {
            Checked::Valid(mode) => mode,
            Checked::Invalid => return Err(Fail::at(format!("{at}.mode"), "invalid mode")),
        };
        if matches!(
            mode,
            Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip
        ) {
            skipped.points_and_lines += 1;
            continue;
        }
        let attribute = |semantic: Semantic| {
            primitive
                .attributes
                .get(&Checked::Valid(semantic))
                .map(|a| a.value())
        };
        let Some(position) = attribute(Semantic::Positions) else {
            skipped.no_position += 1;
            continue;
        };
        if primitive.targets.as_ref().is_some_and(|t| !t.is_empty()) {
            skipped.morph_targets += 1;
        }
        let positions = reader.vec3(position)?;
        let vertices = positions.len();
        let indices: Arc<[u32]> = match primitive.indices {
            Some(accessor) => {
                let indices = reader.indices(accessor.value())?;
                if let Some((i, &bad)) = indices
                    .iter()
                    .enumerate()
                    .find(|(_, &v)| v as usize >= vertices)
                {
                    return Err(Fail::at(
                        format!("{at}.indices"),
                        format!(
                            "index {bad} (entry {i} of accessors[{}]) is out of range: the \
                             primitive has {vertices} vertices",
                            accessor.value()
                        ),
                    ));
                }
                indices
            }
            None => (0..vertices as u32).collect::<Vec<u32>>().into(),
        };
        if mode == Mode::Triangles {
            skipped.stray_indices += indices.len() % 3;
        }
        let tris = triangles(mode, &indices);
        let material = primitive.material.map(|m| m.value());
        let double_sided = material
            .and_then(|m| root.materials.get(m))
            .is_some_and(|m| m.double_sided);
        let group = &mut groups[usize::from(double_sided)];
        let accessors: Vec<(String, usize)> = primitive
            .attributes
            .iter()
            .map(|(semantic, a)| (format!("{semantic:?}"), a.value()))
            .collect();
        match attribute(Semantic::Normals) {
            Some(normal) => {
                let key = (accessors, None);
                let base = match group.shared_base(&key) {
                    Some(base) => base,
                    None => {
                        let normals = reader.vec3(normal)?;
                        if normals.len() != vertices {
                            return Err(Fail::at(
                                format!("{at}.attributes.NORMAL"),
                                format!(
                                    "{} normals for {vertices} positions: every vertex needs one",
                                    normals.len()
                                ),
                            ));
                        }
                        let attributes = read_attributes(
                            &reader.data,
                            &mut reader.budget,
                            &at,
                            &attribute,
                            vertices,
                        )?;
                        let vertices = (positions.to_vec(), normals.to_vec());
                        group.add_vertices(reader, &at, key, vertices, attributes)?
                    }
                };
                group.add_part(reader, &at, base, &tris, material)?;
            }
            None => {
                // Flat: three vertices of its own per triangle, with its face normal.
                let key = (
                    accessors,
                    Some((primitive.indices.map(|i| i.value()), mode.as_gl_enum())),
                );
                let base = match group.shared_base(&key) {
                    Some(base) => base,
                    None => {
                        let attributes = read_attributes(
                            &reader.data,
                            &mut reader.budget,
                            &at,
                            &attribute,
                            vertices,
                        )?;
                        let mut flat_positions = Vec::with_capacity(tris.len() * 3);
                        let mut flat_normals = Vec::with_capacity(tris.len() * 3);
                        for &t in &tris {
                            let n = face_normal(&positions, t);
                            for i in t {
                                flat_positions.push(positions[i as usize]);
                                flat_normals.push(n);
                            }
                        }
                        let corners = tris.iter().flatten().copied();
                        let flat_attributes = attributes.gather(corners);
                        let vertices = (flat_positions, flat_normals);
                        group.add_vertices(reader, &at, key, vertices, flat_attributes)?
                    }
                };
                let flat: Vec<[u32; 3]> = (0..tris.len() as u32)
                    .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
                    .collect();
                group.add_part(reader, &at, base, &flat, material)?;
            }
        }
    }
    let [culled, two_sided] = groups;
    Ok([
        culled.finish(mesh_name.to_string()),
        two_sided.finish(format!("{mesh_name} (double-sided)")),
    ]
    .into_iter()
    .flatten()
    .collect())
}

/// TEXCOORD_0 and _1, COLOR_0 and TANGENT of a primitive of `vertices` vertices, each checked to
/// have one value per vertex. `attribute` finds an accessor by semantic.
fn read_attributes(
    data: &Data,
    budget: &mut Budget,
    at: &str,
    attribute: &dyn Fn(Semantic) -> Option<usize>,
    vertices: usize,
) -> Result<Attributes, Fail> {
    let counted = |name: &str, n: usize| {
        if n == vertices {
            Ok(())
        } else {
            Err(Fail::at(
                format!("{at}.attributes.{name}"),
                format!("{n} values for {vertices} positions: every vertex needs one"),
            ))
        }
    };
    let mut out = Attributes::default();
    for set in 0..2 {
        if let Some(a) = attribute(Semantic::TexCoords(set)) {
            let uv = read_floats(data, budget, a, &[Type::Vec2], [0.0; 2])?;
            counted(&format!("TEXCOORD_{set}"), uv.len())?;
            out.uv[set as usize] = Some(uv);
        }
    }
    if let Some(a) = attribute(Semantic::Colors(0)) {
        let colors = read_floats(data, budget, a, &[Type::Vec3, Type::Vec4], [1.0; 4])?;
        counted("COLOR_0", colors.len())?;
        out.colors = Some(colors);
    }
    if let Some(a) = attribute(Semantic::Tangents) {
        let tangents = read_floats(data, budget, a, &[Type::Vec4], [0.0; 4])?;
        counted("TANGENT", tangents.len())?;
        out.tangents = Some(tangents);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_and_fans_follow_the_specification() {
        let v = [10, 11, 12, 13, 14];
        assert_eq!(
            triangles(Mode::TriangleStrip, &v),
            [[10, 11, 12], [11, 13, 12], [12, 13, 14]]
        );
        assert_eq!(
            triangles(Mode::TriangleFan, &v),
            [[11, 12, 10], [12, 13, 10], [13, 14, 10]]
        );
        assert_eq!(triangles(Mode::Triangles, &v), [[10, 11, 12]]);
        assert!(triangles(Mode::TriangleStrip, &v[..2]).is_empty());
        assert!(triangles(Mode::TriangleFan, &[]).is_empty());
    }

    #[test]
    fn face_normals_are_unit_or_zero() {
        let p = [
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [0.0, 3.0, 0.0],
            [4.0, 0.0, 0.0],
        ];
        assert_eq!(face_normal(&p, [0, 1, 2]), [0.0, 0.0, 1.0]);
        assert_eq!(face_normal(&p, [0, 2, 1]), [0.0, 0.0, -1.0]);
        assert_eq!(face_normal(&p, [0, 1, 3]), [0.0; 3]);
    }
}
