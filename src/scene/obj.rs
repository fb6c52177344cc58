//! OBJ/MTL loading with `tobj`: every model of a file goes into one [`Mesh`], one [`MeshPart`] per
//! (model, material) range, with the file's MTL materials mapped to OpenGL material parameters.
//!
//! - Faces are triangulated (polygons as fans) and re-indexed to one index per vertex; `p` and `l`
//!   elements are skipped (they are not surfaces).
//! - Normals: a model whose every vertex has a `vn` keeps them; otherwise its normals are area-weighted
//!   over welded positions of the whole file (see `mesh`), so a smooth model split by `usemtl` stays
//!   smooth across the split. Degenerate triangles add nothing and never yield NaN.
//! - Materials: `Ka`, `Kd`, `Ks`, `Ns`, `Ke` become ambient, diffuse, specular, shininess, emission; a
//!   missing one takes OpenGL's default for that parameter. (tobj 4 parses `Ke` into `emissive`.) They are
//!   named `"<obj file name>:<mtl name>"`.
//! - A `mtllib` that cannot be read or parsed is an error naming the MTL file: silently shading a model
//!   with the default material would hide the mistake. A `usemtl` naming a material that no MTL defines
//!   leaves that range with no MTL material (tobj does not report the name), so the scene's usual fallback,
//!   the default material, applies.
//!
//! Errors are returned as messages that name the file; `validate` attaches the scene key.

use std::cell::RefCell;
use std::fs;
use std::path::Path;

use glam::DVec3;

use super::mesh::{area_weighted_normals, is_closed};
use super::{Material, Mesh, MeshPart};

/// A loaded OBJ file.
#[derive(Debug, Clone)]
pub(super) struct LoadedObj {
    pub mesh: Mesh,
    /// The MTL materials, checked, named `"<obj file name>:<mtl name>"`, in MTL order.
    pub materials: Vec<Material>,
    /// For each part of `mesh`, its index into `materials`, or `None` when it has no MTL material.
    pub part_materials: Vec<Option<usize>>,
}

/// Loads `path` (and its MTL libraries, relative to its folder).
pub(super) fn load(path: &Path) -> Result<LoadedObj, String> {
    let shown = path.display();
    // Read whole, so that a folder or a file that is not UTF-8 text fails with the OS's reason here
    // rather than as tobj's bare "read error".
    let text =
        fs::read_to_string(path).map_err(|e| format!("cannot read OBJ file {shown}: {e}"))?;
    let dir = path.parent().unwrap_or(Path::new(""));
    // tobj reports a failed MTL as a bare `LoadError`; the loader records which file and why.
    let mtl_errors = RefCell::new(Vec::new());
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let loaded = tobj::load_obj_buf(&mut text.as_bytes(), &options, |mtl: &Path| {
        let full = dir.join(mtl);
        let result = fs::read_to_string(&full)
            .map_err(|e| {
                format!(
                    "cannot read MTL file {} (mtllib of {shown}): {e}",
                    full.display()
                )
            })
            .and_then(|mtl_text| {
                tobj::load_mtl_buf(&mut mtl_text.as_bytes())
                    .map_err(|e| format!("cannot parse MTL file {}: {e}", full.display()))
            });
        result.map_err(|message| {
            mtl_errors.borrow_mut().push(message);
            tobj::LoadError::OpenFileFailed
        })
    });
    let (models, materials) = loaded.map_err(|e| format!("cannot parse OBJ file {shown}: {e}"))?;
    if let Some(message) = mtl_errors.into_inner().into_iter().next() {
        return Err(message);
    }
    // With every MTL read, the only error left is tobj's "no materials" marker for a file without
    // `mtllib`, which is not an error here.
    let materials = materials.unwrap_or_default();

    let file_name = path
        .file_name()
        .map_or_else(|| shown.to_string(), |n| n.to_string_lossy().into());
    let materials = materials
        .iter()
        .map(|m| convert_material(m, &file_name))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|message| format!("{shown}: {message}"))?;

    let (mesh, part_materials) = assemble(&models, path)?;
    if part_materials
        .iter()
        .flatten()
        .any(|&i| i >= materials.len())
    {
        // tobj only hands out ids of materials it loaded; checked so a bad id cannot index out of range.
        return Err(format!(
            "{shown}: a face refers to a material that was not loaded"
        ));
    }
    Ok(LoadedObj {
        mesh,
        materials,
        part_materials,
    })
}

/// Maps MTL parameters to a material, with OpenGL's default for each missing one, and checks them.
fn convert_material(m: &tobj::Material, file_name: &str) -> Result<Material, String> {
    let defaults = Material::opengl_default("");
    let colour = |key: &str, value: Option<[f32; 3]>, default: DVec3| {
        let Some(v) = value else { return Ok(default) };
        let v = DVec3::from_array(v.map(widen));
        if v.is_finite() && v.min_element() >= 0.0 {
            Ok(v)
        } else {
            Err(format!(
                "material {}: {key} [{}, {}, {}] is out of range: every component must be finite and >= 0",
                m.name, v.x, v.y, v.z
            ))
        }
    };
    let shininess = match m.shininess.map(widen) {
        None => defaults.shininess,
        Some(s) if s.is_finite() && s >= 0.0 => s,
        Some(s) => {
            return Err(format!(
                "material {}: Ns {s} is out of range: must be finite and >= 0",
                m.name
            ))
        }
    };
    Ok(Material {
        name: format!("{file_name}:{}", m.name),
        ambient: colour("Ka", m.ambient, defaults.ambient)?,
        diffuse: colour("Kd", m.diffuse, defaults.diffuse)?,
        specular: colour("Ks", m.specular, defaults.specular)?,
        shininess,
        emission: colour("Ke", m.emissive, defaults.emission)?,
    })
}

/// tobj reads MTL values as f32. Widening through the shortest decimal that round-trips the f32 gives
/// back what the file says in most cases (`Kd 0.1` becomes 0.1, not 0.100000001490116), so a material
/// is the same whether written in an MTL file or in the scene. Positions stay f32, as meshes store them.
fn widen(x: f32) -> f64 {
    x.to_string().parse().unwrap_or(f64::from(x))
}

/// Concatenates the models into one mesh (one part per non-empty model), checks the data, fills in
/// normals where a model lacks them, and works out whether the whole is closed.
fn assemble(models: &[tobj::Model], path: &Path) -> Result<(Mesh, Vec<Option<usize>>), String> {
    let shown = path.display();
    let mut positions: Vec<[f32; 3]> = Vec::new();
    let mut normals: Vec<[f32; 3]> = Vec::new();
    let mut indices: Vec<u32> = Vec::new();
    let mut parts = Vec::new();
    let mut part_materials = Vec::new();
    // Vertex ranges whose normals must be generated.
    let mut needs_normals = Vec::new();

    for model in models {
        let m = &model.mesh;
        if m.indices.is_empty() {
            continue;
        }
        let vertex_count = m.positions.len() / 3;
        if m.positions.len() % 3 != 0 || m.indices.len() % 3 != 0 {
            return Err(format!(
                "{shown}: object {}: malformed vertex or index data",
                model.name
            ));
        }
        let base = u32::try_from(positions.len())
            .ok()
            .filter(|b| u64::from(*b) + vertex_count as u64 <= u64::from(u32::MAX))
            .ok_or_else(|| format!("{shown}: more than 2^32 vertices"))?;

        for (i, p) in m.positions.chunks_exact(3).enumerate() {
            if !p.iter().all(|c| c.is_finite()) {
                return Err(format!(
                    "{shown}: object {}: vertex {} has a non-finite position [{}, {}, {}]",
                    model.name, i, p[0], p[1], p[2]
                ));
            }
            positions.push([p[0], p[1], p[2]]);
        }
        if m.normals.len() == m.positions.len() {
            for n in m.normals.chunks_exact(3) {
                if !n.iter().all(|c| c.is_finite()) {
                    return Err(format!(
                        "{shown}: object {}: a normal is not finite: [{}, {}, {}]",
                        model.name, n[0], n[1], n[2]
                    ));
                }
                normals.push([n[0], n[1], n[2]]);
            }
        } else {
            // No `vn` at all, or only on some faces (then tobj's normals do not line up with the
            // vertices): generate the whole model's.
            needs_normals.push(normals.len()..normals.len() + vertex_count);
            normals.resize(normals.len() + vertex_count, [0.0; 3]);
        }

        let first_index = indices.len() as u32;
        for &i in &m.indices {
            if i as usize >= vertex_count {
                return Err(format!(
                    "{shown}: object {}: index {i} out of range",
                    model.name
                ));
            }
            indices.push(base + i);
        }
        parts.push(MeshPart {
            first_index,
            index_count: m.indices.len() as u32,
        });
        part_materials.push(m.material_id);
    }
    if indices.is_empty() {
        return Err(format!("{shown}: the file contains no faces"));
    }
    if !needs_normals.is_empty() {
        let generated = area_weighted_normals(&positions, &indices);
        for range in needs_normals {
            normals[range.clone()].copy_from_slice(&generated[range]);
        }
    }
    let closed = is_closed(&positions, &indices);
    let mesh = Mesh {
        name: shown.to_string(),
        positions,
        normals,
        indices,
        parts,
        closed,
    };
    Ok((mesh, part_materials))
}
