//! The scene's objects with their meshes and materials resolved: built-in meshes created at most
//! once per scene, each OBJ or glTF file loaded once however many objects use it (and once per
//! [`super::SceneLoader`] across scenes), their materials appended after the scene's own, followed
//! by the default material when anything falls back to it.
//!
//! An object whose mesh is a glTF file (`mesh = "x.gltf"`) stands for every mesh node of the
//! file's drawn scene: one object per node and mesh group, with the node's world transform under
//! the object's own (`M_object * M_node`, in f64) and the file's materials unless `material`
//! overrides them; `cull = "auto"` takes each group's `doubleSided` rule. An included file
//! (`include = "x.glb"`) gives its objects first, with their own transforms.
//!
//! What the loaded files had that illum skipped comes back as [`Warning`]s, one set per file.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::DMat4;

use super::budget::{mesh_bytes, Budgets};
use super::check::{placed, transform, Check};
use super::gltf::GltfModel;
use super::limits::MAX_MATERIALS;
use super::mesh::BUILTINS;
use super::model::is_gltf_path;
use super::obj::LoadedObj;
use super::schema::{RawCull, RawMaterial, RawObject};
use super::texture::load::{ImageFiles, SceneImages};
use super::texture::{MapSlot, TextureImage};
use super::{gltf, obj, tangents, Cull, Material, Mesh, Object, ObjectIds, Warning};
use crate::input::ReadPolicy;
use crate::{Error, Result};

/// Model files loaded by canonical path, kept across scenes by a [`super::SceneLoader`] so a batch
/// of scenes sharing a mesh reads and checks it once.
#[derive(Debug, Default)]
pub(super) struct MeshFiles {
    /// How every file is read.
    pub policy: ReadPolicy,
    /// What a scene may cost.
    pub budgets: Budgets,
    objs: HashMap<PathBuf, LoadedObj>,
    gltfs: HashMap<PathBuf, Arc<GltfModel>>,
    /// Image files the scenes' maps name.
    pub images: ImageFiles,
}

impl MeshFiles {
    /// The glTF file at `path` (canonical), loaded once.
    pub fn gltf(&mut self, path: &Path) -> Result<Arc<GltfModel>> {
        if let Some(model) = self.gltfs.get(path) {
            return Ok(Arc::clone(model));
        }
        let model = Arc::new(gltf::load(path, &self.policy, &self.budgets)?);
        self.gltfs.insert(path.to_path_buf(), Arc::clone(&model));
        Ok(model)
    }

    fn obj(&mut self, path: &Path) -> Result<LoadedObj> {
        if let Some(loaded) = self.objs.get(path) {
            return Ok(loaded.clone());
        }
        let loaded = obj::load(path, &self.policy, &mut self.images).map_err(|message| {
            let shown = format!("{}: ", path.display());
            Error::Model {
                path: path.to_path_buf(),
                at: String::new(),
                message: message.strip_prefix(&shown).unwrap_or(&message).to_string(),
            }
        })?;
        let bytes = mesh_bytes(&loaded.mesh);
        if bytes > self.budgets.max_decoded_bytes {
            return Err(Error::Model {
                path: path.to_path_buf(),
                at: String::new(),
                message: format!(
                    "its mesh takes {bytes} bytes ({} vertices, {} indices), more than the budget \
                     of {} bytes of mesh data per file (--max-decoded-bytes raises it)",
                    loaded.mesh.positions.len(),
                    loaded.mesh.indices.len(),
                    self.budgets.max_decoded_bytes
                ),
            });
        }
        self.objs.insert(path.to_path_buf(), loaded.clone());
        Ok(loaded)
    }
}

/// A file named relative to the scene file's folder, canonical when it exists (so "a.obj" and
/// "./a.obj" are one file).
pub(super) fn scene_relative(check: &Check, name: &str) -> PathBuf {
    let base = check.path.parent().unwrap_or(Path::new(""));
    let joined = base.join(name);
    if check.model {
        // The model file itself, named in messages as the user gave it.
        return joined;
    }
    std::fs::canonicalize(&joined).unwrap_or(joined)
}

/// How an object names its mesh, as the key of the per-scene mesh cache.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
enum MeshKey {
    /// Index into [`BUILTINS`].
    Builtin(usize),
    Obj(PathBuf),
    /// A glTF file's mesh group.
    Gltf(PathBuf, usize),
}

/// The scene's objects, meshes and materials under construction.
struct Builder<'a> {
    check: &'a Check<'a>,
    files: &'a mut MeshFiles,
    materials: &'a mut Vec<Material>,
    meshes: Vec<Mesh>,
    /// Per mesh, its parts' materials from the file (indices into `materials`), if any.
    mesh_materials: Vec<Vec<Option<usize>>>,
    cache: HashMap<MeshKey, usize>,
    /// Where each glTF file's materials start in `materials`.
    gltf_materials: HashMap<PathBuf, usize>,
    /// Objects with per-part materials; `None` stands for the default material, whose index is
    /// known only once every file has added its materials.
    pending: Vec<(Object, Vec<Option<usize>>)>,
    /// The images the materials' maps read, each file loaded once per scene.
    images: &'a mut SceneImages,
    warnings: Vec<Warning>,
}

impl Builder<'_> {
    /// Queues an object of `mesh`; `parts` are its parts' materials, resolved at the end.
    fn push_object(
        &mut self,
        mesh: usize,
        (transform, ids): (DMat4, ObjectIds),
        cull: Cull,
        parts: Vec<Option<usize>>,
    ) {
        let object = Object {
            mesh,
            transform,
            cull,
            part_materials: Vec::new(),
            ids,
        };
        self.pending.push((object, parts));
    }

    fn warn(&mut self, path: &Path, messages: &[String]) {
        self.warnings.extend(messages.iter().map(|message| Warning {
            path: path.to_path_buf(),
            message: message.clone(),
        }));
    }

    /// Points `material`'s maps, which index the images of the file it came from (`image_of`), at
    /// the scene's images, dropping any whose image is gone.
    fn images_of(
        &mut self,
        material: &mut Material,
        image_of: impl Fn(usize) -> Option<TextureImage>,
    ) {
        for slot in MapSlot::ALL {
            let map = material.surface.maps.get_mut(slot);
            if let Some(m) = map.as_mut() {
                match image_of(m.image) {
                    Some(image) => m.image = self.images.add(image),
                    None => *map = None,
                }
            }
        }
    }

    fn add_mesh(&mut self, key: MeshKey, mesh: Mesh, materials: Vec<Option<usize>>) -> usize {
        self.meshes.push(mesh);
        self.mesh_materials.push(materials);
        self.cache.insert(key, self.meshes.len() - 1);
        self.meshes.len() - 1
    }

    /// A built-in or OBJ mesh, by `objects[i].mesh`.
    fn simple_mesh(&mut self, key: &str, name: &str) -> Result<usize> {
        let cache_key = match BUILTINS.iter().position(|(n, _)| *n == name) {
            Some(builtin) => MeshKey::Builtin(builtin),
            None => MeshKey::Obj(scene_relative(self.check, name)),
        };
        if let Some(&index) = self.cache.get(&cache_key) {
            return Ok(index);
        }
        Ok(match &cache_key {
            MeshKey::Builtin(builtin) => {
                let mesh = (BUILTINS[*builtin].1)();
                let parts = vec![None; mesh.parts.len()];
                self.add_mesh(cache_key, mesh, parts)
            }
            MeshKey::Obj(path) => {
                let path = path.clone();
                let loaded = self
                    .files
                    .obj(&path)
                    .map_err(|e| self.check.file_error(key, e))?;
                self.warn(&path, &loaded.warnings);
                let offset = self.materials.len();
                for mut material in loaded.materials {
                    self.images_of(&mut material, |i| loaded.images.get(i).cloned());
                    self.materials.push(material);
                }
                let parts = loaded
                    .part_materials
                    .iter()
                    .map(|m| m.map(|m| m + offset))
                    .collect();
                self.add_mesh(cache_key, loaded.mesh, parts)
            }
            MeshKey::Gltf(..) => {
                return Err(Error::Internal("a glTF mesh resolved as a simple mesh"));
            }
        })
    }

    /// One object per instance of the glTF file at `path`, under `parent`. `origin` numbers them:
    /// the scene file's object and its placement, or an included file's, numbered by node.
    fn gltf_objects(
        &mut self,
        key: &str,
        path: &Path,
        parent: DMat4,
        material: Option<usize>,
        cull: RawCull,
        origin: GltfOrigin,
    ) -> Result<()> {
        let model = self
            .files
            .gltf(path)
            .map_err(|e| self.check.file_error(key, e))?;
        let offset = match self.gltf_materials.get(path) {
            Some(&offset) => offset,
            None => {
                self.warn(path, &model.warnings);
                let offset = self.materials.len();
                for material in &model.materials {
                    let mut material = material.clone();
                    self.images_of(&mut material, |i| model.images.get(i).cloned().flatten());
                    self.materials.push(material);
                }
                self.gltf_materials.insert(path.to_path_buf(), offset);
                offset
            }
        };
        for instance in &model.instances {
            let cache_key = MeshKey::Gltf(path.to_path_buf(), instance.mesh);
            let mesh = match self.cache.get(&cache_key) {
                Some(&mesh) => mesh,
                None => {
                    let group = &model.meshes[instance.mesh];
                    let parts = group
                        .part_materials
                        .iter()
                        .map(|m| m.map(|m| m + offset))
                        .collect();
                    self.add_mesh(cache_key, group.mesh.clone(), parts)
                }
            };
            let transform = parent * instance.transform;
            if !gltf::drawable(&transform) {
                return Err(self.check.error(
                    key,
                    format!(
                        "the transform of {} under this object cannot be inverted in f64",
                        self.meshes[mesh].name
                    ),
                ));
            }
            let parts = match material {
                Some(m) => vec![Some(m); self.meshes[mesh].parts.len()],
                None => self.mesh_materials[mesh].clone(),
            };
            let cull = match cull {
                RawCull::Auto => model.cull(instance),
                RawCull::Back => Cull::Back,
                RawCull::None => Cull::None,
            };
            let (j, count) = instance.placement;
            let ids = match origin {
                GltfOrigin::Included { object_count } => ObjectIds {
                    object: (object_count + 1 + instance.node) as u32,
                    instance: j as u32 + 1,
                },
                GltfOrigin::Object { index, placement } => ObjectIds {
                    object: index as u32 + 1,
                    instance: (placement * count + j) as u32 + 1,
                },
            };
            self.push_object(mesh, (transform, ids), cull, parts);
        }
        Ok(())
    }
}

/// Where a glTF file's objects come from, for their [`ObjectIds`].
#[derive(Debug, Clone, Copy)]
enum GltfOrigin {
    /// `include`, in a scene file with `object_count` objects.
    Included { object_count: usize },
    /// `objects[index].mesh`, at its placement `placement` (of `objects[index].instances`).
    Object { index: usize, placement: usize },
}

/// Everything the objects resolve to.
pub(super) struct Resolved {
    pub meshes: Vec<Mesh>,
    pub objects: Vec<Object>,
    pub warnings: Vec<Warning>,
}

/// Resolves `include` (its objects first) and the objects' meshes and materials. `materials` holds
/// the scene's materials on entry and every material of the scene on return (the files'
/// materials, then the default if used).
pub(super) fn objects(
    check: &Check,
    include: Option<&Path>,
    raw: &[RawObject],
    named: &BTreeMap<String, RawMaterial>,
    materials: &mut Vec<Material>,
    images: &mut SceneImages,
    files: &mut MeshFiles,
) -> Result<Resolved> {
    let mut b = Builder {
        check,
        files,
        materials,
        meshes: Vec::new(),
        mesh_materials: Vec::new(),
        cache: HashMap::new(),
        gltf_materials: HashMap::new(),
        pending: Vec::with_capacity(raw.len()),
        images,
        warnings: Vec::new(),
    };
    if let Some(path) = include {
        let origin = GltfOrigin::Included {
            object_count: raw.len(),
        };
        b.gltf_objects(
            "include",
            path,
            DMat4::IDENTITY,
            None,
            RawCull::Auto,
            origin,
        )?;
    }
    // Scene materials come first in `materials`, in the map's order.
    let index_of: HashMap<&str, usize> = named
        .keys()
        .enumerate()
        .map(|(i, n)| (n.as_str(), i))
        .collect();
    for (i, o) in raw.iter().enumerate() {
        let key = format!("objects[{i}].mesh");
        let object_transform = transform(check, i, o)?;
        // Each instance is the object once more, under its own placement.
        let placements = match &o.instances {
            None => vec![object_transform],
            Some(list) => list
                .iter()
                .enumerate()
                .map(|(k, instance)| {
                    let at = format!("objects[{i}].instances[{k}]");
                    let local = placed(
                        check,
                        &at,
                        (instance.translate, instance.rotate, instance.scale),
                    )?;
                    let world = object_transform * local;
                    if gltf::drawable(&world) {
                        Ok(world)
                    } else {
                        Err(check.error(
                            format!("{at}.scale"),
                            "the instance's transform under the object's cannot be inverted in f64",
                        ))
                    }
                })
                .collect::<Result<Vec<_>>>()?,
        };
        if o.mesh.is_empty() {
            return Err(check.error(
                key,
                "must not be empty: use sphere, cube, plane or the path of an .obj, .gltf or .glb file",
            ));
        }
        let material = match &o.material {
            Some(name) => match index_of.get(name.as_str()) {
                Some(&index) => Some(index),
                None => return Err(unknown_material(check, i, name, named)),
            },
            None => None,
        };
        if is_gltf_path(Path::new(&o.mesh)) {
            let path = scene_relative(check, &o.mesh);
            for (placement, transform) in placements.into_iter().enumerate() {
                let origin = GltfOrigin::Object {
                    index: i,
                    placement,
                };
                b.gltf_objects(&key, &path, transform, material, o.cull, origin)?;
            }
            continue;
        }
        let mesh = b.simple_mesh(&key, &o.mesh)?;
        let parts: Vec<Option<usize>> = match material {
            Some(index) => vec![Some(index); b.meshes[mesh].parts.len()],
            None => b.mesh_materials[mesh].clone(),
        };
        let cull = match o.cull {
            RawCull::Auto if b.meshes[mesh].closed => Cull::Back,
            RawCull::Auto | RawCull::None => Cull::None,
            RawCull::Back => Cull::Back,
        };
        for (placement, transform) in placements.into_iter().enumerate() {
            let ids = ObjectIds {
                object: i as u32 + 1,
                instance: placement as u32 + 1,
            };
            b.push_object(mesh, (transform, ids), cull, parts.clone());
        }
    }

    let from_scene = named.len();
    let from_files = b.materials.len() - from_scene;
    let uses_default = b.pending.iter().any(|(_, parts)| parts.contains(&None));
    let default_index = b.materials.len();
    if uses_default {
        b.materials.push(Material::opengl_default("default"));
    }
    if b.materials.len() > MAX_MATERIALS {
        return Err(check.error(
            "materials",
            format!(
                "{} materials in total ({from_scene} in [materials], {from_files} from MTL and glTF \
                 files{}) exceed the limit: a scene may have at most {MAX_MATERIALS}",
                b.materials.len(),
                if uses_default { ", 1 default" } else { "" }
            ),
        ));
    }
    let objects = b
        .pending
        .into_iter()
        .map(|(object, parts)| Object {
            part_materials: parts
                .into_iter()
                .map(|m| m.unwrap_or(default_index))
                .collect(),
            ..object
        })
        .collect::<Vec<Object>>();
    let mut meshes = b.meshes;
    let mut warnings = b.warnings;
    prepare_surfaces(&mut meshes, &objects, b.materials, &mut warnings);
    Ok(Resolved {
        meshes,
        objects,
        warnings,
    })
}

/// What the maps drawn on each mesh need of it: MikkTSpace tangents where a normal map is drawn
/// on a mesh without tangents, and a warning where a map reads a UV set the mesh lacks (it then
/// reads the image's corner texel, UV (0, 0), everywhere).
fn prepare_surfaces(
    meshes: &mut [Mesh],
    objects: &[Object],
    materials: &[Material],
    warnings: &mut Vec<Warning>,
) {
    let mut warned = std::collections::HashSet::new();
    for object in objects {
        let mesh = &mut meshes[object.mesh];
        for &m in &object.part_materials {
            let Some(material) = materials.get(m) else {
                continue;
            };
            if let Some(normal) = &material.surface.maps.normal {
                tangents::add_tangents(mesh, normal.uv_set as usize);
            }
            for (slot, map) in material.surface.maps.iter() {
                let set = map.uv_set as usize;
                if mesh.attributes.uv[set].is_none() && warned.insert((object.mesh, set)) {
                    warnings.push(Warning {
                        path: PathBuf::from(&mesh.name),
                        message: format!(
                            "material {:?}'s {} reads UV set {set}, which this mesh does not have: \
                             it reads UV (0, 0) everywhere",
                            material.name,
                            slot.key()
                        ),
                    });
                }
            }
        }
    }
}

fn unknown_material(
    check: &Check,
    i: usize,
    name: &str,
    named: &BTreeMap<String, RawMaterial>,
) -> Error {
    let defined = if named.is_empty() {
        "the scene defines no [materials]".to_string()
    } else {
        // A long list would bury the message; the first few names show what is there.
        const SHOWN: usize = 10;
        let names: Vec<&str> = named.keys().take(SHOWN).map(String::as_str).collect();
        let more = named.len().saturating_sub(SHOWN);
        let rest = if more > 0 {
            format!(" and {more} more")
        } else {
            String::new()
        };
        format!("the scene defines {}{rest}", names.join(", "))
    };
    check.error(
        format!("objects[{i}].material"),
        format!("{name:?} is not a material of this scene ({defined})"),
    )
}
