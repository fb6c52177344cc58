//! Reading an OBJ file and its MTL libraries (feature `obj`): the module doc of `obj` says how.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use glam::DVec3;

use super::{clean, maps, mtl, LoadedObj};
use crate::input::{read_referenced, ReadError, ReadPolicy};
use crate::scene::mesh::{area_weighted_normals, is_closed};
use crate::scene::texture::load::ImageFiles;
use crate::scene::{Material, Mesh, MeshPart, VertexAttributes};

/// Reads a file of the OBJ family under `policy` and decodes it, noting lossy decoding in
/// `warnings`.
fn read_text(
    path: &Path,
    what: &str,
    policy: &ReadPolicy,
    warnings: &mut Vec<String>,
) -> Result<String, ReadError> {
    let bytes = read_referenced(path, policy, None)?;
    let (text, replaced) = clean::decode(&bytes);
    if replaced {
        warnings.push(format!(
            "{what} {} is not valid UTF-8: its undecodable bytes were replaced by U+FFFD",
            path.display()
        ));
    }
    Ok(text)
}

/// The files of one `mtllib` statement, relative to `dir`: the whole argument when it names a file
/// (names may hold spaces), else each of its words.
fn mtl_files(dir: &Path, argument: &str) -> Vec<PathBuf> {
    let whole = dir.join(argument);
    if whole.is_file() {
        return vec![whole];
    }
    argument
        .split_whitespace()
        .map(|name| dir.join(name))
        .collect()
}

/// Loads `path` (and its MTL libraries, relative to its folder, and their maps' images, read
/// through `image_files`), reading the OBJ and MTL files under `policy`.
pub(in crate::scene) fn load(
    path: &Path,
    policy: &ReadPolicy,
    image_files: &mut ImageFiles,
) -> Result<LoadedObj, String> {
    let shown = path.display();
    let mut warnings = Vec::new();
    let text = read_text(path, "OBJ file", policy, &mut warnings)
        .map_err(|e| format!("cannot read OBJ file {e}"))?;
    let cleaned = clean::clean_obj(&text).map_err(|e| format!("{shown}: {e}"))?;
    warnings.extend(cleaned.warnings.iter().cloned());
    if cleaned.faces == 0 {
        return Err(if cleaned.points_and_lines > 0 {
            format!(
                "{shown}: no faces: the file has only points and lines ({} of them), which are not surfaces",
                cleaned.points_and_lines
            )
        } else {
            format!("{shown}: the file contains no faces")
        });
    }

    // The MTL libraries, read and rewritten here; tobj gets them by their index.
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut libraries: Vec<String> = Vec::new();
    // Every map statement, with the folder its file is relative to.
    let mut maps: Vec<(PathBuf, mtl::MtlMap)> = Vec::new();
    for argument in &cleaned.mtllibs {
        for file in mtl_files(dir, argument) {
            let mut mtl_warnings = Vec::new();
            match read_text(&file, "MTL file", policy, &mut mtl_warnings) {
                Ok(mtl) => {
                    let cleaned = mtl::clean_mtl(&mtl)
                        .map_err(|e| format!("{}: {e} (mtllib of {shown})", file.display()))?;
                    let (mtl, dropped) = (cleaned.text, cleaned.warnings);
                    let mtl_dir = file.parent().unwrap_or(Path::new("")).to_path_buf();
                    maps.extend(cleaned.maps.into_iter().map(|m| (mtl_dir.clone(), m)));
                    // Checked here so that a failure names the file (tobj reports a bare error).
                    tobj::load_mtl_buf(&mut mtl.as_bytes())
                        .map_err(|e| format!("cannot parse MTL file {}: {e}", file.display()))?;
                    warnings.extend(mtl_warnings);
                    warnings.extend(
                        dropped
                            .into_iter()
                            .map(|w| format!("{}: {w}", file.display())),
                    );
                    libraries.push(mtl);
                }
                // A file that cannot be read is one people forget to copy; one the policy refuses
                // (a device, a FIFO, outside --confine, over the budget) is not an accident.
                Err(e @ ReadError::Io { .. }) => warnings.push(format!(
                    "cannot read MTL file {e} (mtllib of {shown}): its materials fall back to the \
                     default material"
                )),
                Err(e) => return Err(format!("{shown}: mtllib: refused MTL file {e}")),
            }
        }
    }
    let mut tobj_text: String = (0..libraries.len())
        .map(|i| format!("mtllib {i}\n"))
        .collect();
    tobj_text += &cleaned.body;
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let loaded = tobj::load_obj_buf(&mut tobj_text.as_bytes(), &options, |mtl: &Path| {
        let library = mtl
            .to_str()
            .and_then(|i| i.parse::<usize>().ok())
            .and_then(|i| libraries.get(i))
            .ok_or(tobj::LoadError::OpenFileFailed)?;
        tobj::load_mtl_buf(&mut library.as_bytes())
    });
    let (models, materials) = loaded.map_err(|e| format!("cannot parse OBJ file {shown}: {e}"))?;
    // Every library parsed above, so the only error left is tobj's "no materials" marker for a file
    // without `mtllib`, which is not an error here.
    let materials = materials.unwrap_or_default();
    let defined: HashSet<&str> = materials.iter().map(|m| m.name.as_str()).collect();
    let unknown: Vec<&(usize, String)> = cleaned
        .usemtl
        .iter()
        .filter(|(_, name)| !defined.contains(name.as_str()))
        .collect();
    if let Some((line, name)) = unknown.first() {
        let more = match unknown.len() - 1 {
            0 => String::new(),
            n => format!(" (and {n} more)"),
        };
        warnings.push(format!(
            "line {line}: usemtl {name:?}{more}: no MTL material has that name: the default material is used"
        ));
    }

    let file_name = path
        .file_name()
        .map_or_else(|| shown.to_string(), |n| n.to_string_lossy().into());
    let mut materials = materials
        .iter()
        .map(|m| convert_material(m, &file_name))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|message| format!("{shown}: {message}"))?;
    let images = maps::attach(
        &mut materials,
        &file_name,
        &maps,
        image_files,
        &mut warnings,
    )?;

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
        warnings,
        images,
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
        surface: crate::scene::SurfaceMaterial::default(),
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
    // Per vertex; `None` until a model has them (then the vertices before get the neutral value).
    let mut uvs: Option<Vec<[f32; 2]>> = None;
    let mut colors: Option<Vec<[f32; 4]>> = None;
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

        // `vt` with v flipped (OBJ's v points up the image, illum's down), as every OBJ reader does.
        if m.texcoords.len() == 2 * vertex_count {
            let uv = uvs.get_or_insert_with(|| vec![[0.0; 2]; positions.len() - vertex_count]);
            uv.extend(m.texcoords.chunks_exact(2).map(|t| [t[0], 1.0 - t[1]]));
        } else if let Some(uv) = uvs.as_mut() {
            uv.resize(positions.len(), [0.0; 2]);
        }
        if let Some(bad) = m
            .vertex_color
            .chunks_exact(3)
            .find(|c| !c.iter().all(|v| v.is_finite()))
        {
            return Err(format!(
                "{shown}: object {}: a vertex colour is not finite: [{}, {}, {}]",
                model.name, bad[0], bad[1], bad[2]
            ));
        }
        if m.vertex_color.len() == 3 * vertex_count {
            let c = colors.get_or_insert_with(|| vec![[1.0; 4]; positions.len() - vertex_count]);
            c.extend(
                m.vertex_color
                    .chunks_exact(3)
                    .map(|c| [c[0], c[1], c[2], 1.0]),
            );
        } else if let Some(c) = colors.as_mut() {
            c.resize(positions.len(), [1.0; 4]);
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
        attributes: VertexAttributes {
            uv: [uvs, None],
            colors,
            tangents: None,
        },
    };
    Ok((mesh, part_materials))
}
