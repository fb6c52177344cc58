//! The import itself, with the `gltf` crate: the file and its buffers (`container`), the drawn
//! scene's nodes (`nodes`), primitives (`primitive`), materials (`material`), lights and cameras,
//! joined into a [`GltfModel`]. Only with the `gltf` feature.

use std::collections::HashMap;
use std::path::Path;

use glam::{DMat4, DVec3};
use gltf::json::validation::Checked;

use super::{
    accessor, container, declared, instancing, material, meshopt, nodes, primitive, textures,
    GltfModel, Instance, MeshGroup, PlacedCamera, Projection,
};
use crate::input::ReadPolicy;
use crate::scene::{Budgets, Light, LightKind};
use crate::{Error, Result};

#[derive(Debug, Clone)]
pub(super) struct Fail {
    pub at: String,
    pub message: String,
}

impl Fail {
    pub(super) fn at(at: impl Into<String>, message: impl Into<String>) -> Fail {
        Fail {
            at: at.into(),
            message: message.into(),
        }
    }

    pub(super) fn file(message: impl Into<String>) -> Fail {
        Fail::at(String::new(), message)
    }

    fn into_error(self, path: &Path) -> Error {
        Error::Model {
            path: path.to_path_buf(),
            at: self.at,
            message: self.message,
        }
    }
}

/// Imports `path`, reading it and its buffers under `policy`, within `budgets`.
pub(crate) fn load(path: &Path, policy: &ReadPolicy, budgets: &Budgets) -> Result<GltfModel> {
    import(path, policy, budgets).map_err(|fail| fail.into_error(path))
}

fn import(path: &Path, policy: &ReadPolicy, budgets: &Budgets) -> Result<GltfModel, Fail> {
    let loaded = container::load(path, policy)?;
    let root = loaded.document.as_json();
    let decoded = meshopt::decode_views(root, &loaded.buffers)?;
    let data = accessor::Data {
        root,
        buffers: &loaded.buffers,
        decoded: &decoded,
    };
    let mut reader = accessor::Reader::new(data, loaded.bytes_read, budgets.max_decoded_bytes);
    let mut warnings = Vec::new();
    let file_name = path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into(),
    );
    let base = path.parent().unwrap_or(Path::new(""));
    let images = textures::images(
        &loaded.document,
        &loaded.buffers,
        (base, policy),
        &file_name,
        &mut warnings,
    )?;
    let materials = material::convert(&loaded.document, &file_name, &images, &mut warnings)?;
    let (_, placed) = nodes::walk(root)?;
    declared::check_triangles(root, &placed, budgets.max_triangles)?;

    let mut skipped = primitive::Skipped::default();
    let mut meshes: Vec<MeshGroup> = Vec::new();
    // glTF mesh index -> its groups' indices in `meshes`, converted when first instanced.
    let mut converted: HashMap<usize, Vec<usize>> = HashMap::new();
    let mut model = GltfModel {
        meshes: Vec::new(),
        materials,
        images,
        instances: Vec::new(),
        lights: Vec::new(),
        cameras: Vec::new(),
        warnings: Vec::new(),
    };
    let mut singular = Vec::new();
    let mut skinned = 0usize;
    for p in &placed {
        let node = &root.nodes[p.node];
        skinned += usize::from(node.skin.is_some() && node.mesh.is_some());
        if let Some(mesh) = node.mesh {
            let m = mesh.value();
            let groups = match converted.entry(m) {
                std::collections::hash_map::Entry::Occupied(entry) => entry.into_mut(),
                std::collections::hash_map::Entry::Vacant(entry) => {
                    let name = match root.meshes.get(m).and_then(|mesh| mesh.name.as_deref()) {
                        Some(name) => format!("{file_name}:{name}"),
                        None => format!("{file_name}:meshes[{m}]"),
                    };
                    let groups = primitive::convert(&mut reader, m, &name, &mut skipped)?;
                    let first = meshes.len();
                    meshes.extend(groups);
                    entry.insert((first..meshes.len()).collect())
                }
            };
            // EXT_mesh_gpu_instancing: the mesh once per instance, under the node.
            let placements = match instancing::instances(&reader.data, &mut reader.budget, p.node)?
            {
                Some(local) => local.iter().map(|m| p.world * *m).collect(),
                None => vec![p.world],
            };
            let count = placements.len();
            for (k, world) in placements.into_iter().enumerate() {
                if !super::drawable(&world) {
                    singular.push(p.node);
                    continue;
                }
                for &g in groups.iter() {
                    model.instances.push(Instance {
                        mesh: g,
                        transform: world,
                        node: p.node,
                        placement: (k, count),
                    });
                }
            }
        }
        if let Some(light) = node
            .extensions
            .as_ref()
            .and_then(|e| e.khr_lights_punctual.as_ref())
        {
            model
                .lights
                .extend(light_at(root, light.light.value(), &p.world)?);
        }
        if let Some(camera) = node.camera {
            model
                .cameras
                .extend(camera_at(root, camera.value(), p.node, &p.world)?);
        }
    }
    model.meshes = meshes;
    if model.instances.is_empty() {
        let drawable = model.meshes.len();
        return Err(Fail::file(format!(
            "nothing to draw: the drawn scene has no triangles ({} mesh group(s) drawable, {} \
             point or line primitive(s) skipped, {} primitive(s) without POSITION, {} node(s) \
             with a singular transform)",
            drawable,
            skipped.points_and_lines,
            skipped.no_position,
            singular.len()
        )));
    }
    collect_warnings(root, &skipped, &singular, skinned, &mut warnings);
    model.warnings = warnings;
    Ok(model)
}

fn collect_warnings(
    root: &gltf::json::Root,
    skipped: &primitive::Skipped,
    singular: &[usize],
    skinned: usize,
    warnings: &mut Vec<String>,
) {
    if skipped.points_and_lines > 0 {
        warnings.push(format!(
            "{} point or line primitive(s) skipped: only triangles are drawn",
            skipped.points_and_lines
        ));
    }
    if skipped.no_position > 0 {
        warnings.push(format!(
            "{} primitive(s) without a POSITION attribute skipped",
            skipped.no_position
        ));
    }
    if skipped.stray_indices > 0 {
        warnings.push(format!(
            "{} trailing index/indices that make no whole triangle ignored",
            skipped.stray_indices
        ));
    }
    if let Some(first) = singular.first() {
        warnings.push(format!(
            "{} node(s) with a singular world transform (a zero scale) not drawn, the first nodes[{first}]",
            singular.len()
        ));
    }
    if skipped.morph_targets > 0 {
        warnings.push(format!(
            "morph targets are ignored ({} primitive(s) drawn without them)",
            skipped.morph_targets
        ));
    }
    if skinned > 0 {
        warnings.push(format!(
            "skins are ignored: {skinned} skinned mesh node(s) drawn under their node transforms"
        ));
    }
    if !root.animations.is_empty() {
        warnings.push(format!(
            "{} animation(s) ignored: the model is drawn at rest",
            root.animations.len()
        ));
    }
}

/// `extensions.KHR_lights_punctual.lights[index]` placed by a node with `world`: `None` (skipped)
/// when the transform collapses its direction.
fn light_at(root: &gltf::json::Root, index: usize, world: &DMat4) -> Result<Option<Light>, Fail> {
    use gltf::json::extensions::scene::khr_lights_punctual::Type;
    let at = format!("extensions.KHR_lights_punctual.lights[{index}]");
    let light = root
        .extensions
        .as_ref()
        .and_then(|e| e.khr_lights_punctual.as_ref())
        .and_then(|l| l.lights.get(index))
        .ok_or_else(|| Fail::at(&at, "no such light"))?;
    let Checked::Valid(kind) = light.type_ else {
        return Err(Fail::at(format!("{at}.type"), "invalid light type"));
    };
    let color = DVec3::from_array(light.color.map(f64::from));
    let intensity = f64::from(light.intensity);
    if !(color.min_element() >= 0.0 && color.is_finite()) {
        return Err(Fail::at(
            format!("{at}.color"),
            "every component must be a finite number >= 0",
        ));
    }
    if !(intensity >= 0.0 && intensity.is_finite()) {
        return Err(Fail::at(
            format!("{at}.intensity"),
            format!("{intensity} is out of range: must be >= 0"),
        ));
    }
    // Each is finite; the product the GPU receives must be too.
    if !(color * intensity)
        .to_array()
        .iter()
        .all(|&c| (c as f32).is_finite())
    {
        return Err(Fail::at(
            &at,
            format!(
                "color {:?} times intensity {:e} is not finite once rounded to f32 for the GPU \
                 (largest {:e})",
                light.color,
                light.intensity,
                f32::MAX
            ),
        ));
    }
    let range = match light.range.map(f64::from) {
        Some(r) if !(r > 0.0 && r.is_finite()) => {
            return Err(Fail::at(
                format!("{at}.range"),
                format!("{r} is out of range: must be > 0"),
            ))
        }
        r => r,
    };
    let direction = world.transform_vector3(DVec3::NEG_Z);
    let Some(direction) = direction.try_normalize() else {
        return Ok(None);
    };
    let (kind, cutoff_deg, inner_cutoff_deg) = match kind {
        Type::Directional => (LightKind::Directional, 180.0, None),
        Type::Point => (LightKind::Point, 180.0, None),
        Type::Spot => {
            let spot = light.spot.as_ref().ok_or_else(|| {
                Fail::at(format!("{at}.spot"), "a spot light needs its spot object")
            })?;
            let (inner, outer) = (spot.inner_cone_angle, spot.outer_cone_angle);
            // pi/2 rounded to f32 lies just above pi/2: it is the hemisphere, cutoff 90.
            let outer_deg = if outer == std::f32::consts::FRAC_PI_2 {
                90.0
            } else {
                f64::from(outer).to_degrees()
            };
            if !(outer > 0.0 && outer_deg <= 90.0) {
                return Err(Fail::at(
                    format!("{at}.spot.outerConeAngle"),
                    format!("{outer} is out of range: must be in 0 < outerConeAngle <= pi/2"),
                ));
            }
            if !(inner >= 0.0 && inner < outer) {
                return Err(Fail::at(
                    format!("{at}.spot.innerConeAngle"),
                    format!("{inner} is out of range: must be in 0 <= innerConeAngle < outerConeAngle ({outer})"),
                ));
            }
            (
                LightKind::Spot,
                outer_deg,
                Some(f64::from(inner).to_degrees()),
            )
        }
    };
    let positional = kind != LightKind::Directional;
    Ok(Some(Light {
        kind,
        color: color * intensity,
        direction,
        position: world.transform_point3(DVec3::ZERO),
        attenuation: if positional { DVec3::Z } else { DVec3::X },
        cutoff_deg,
        exponent: 0.0,
        range: range.filter(|_| positional),
        inner_cutoff_deg,
    }))
}

/// `cameras[index]` placed by node `node` with `world`: `None` (skipped) when the transform
/// collapses its orientation.
fn camera_at(
    root: &gltf::json::Root,
    index: usize,
    node: usize,
    world: &DMat4,
) -> Result<Option<PlacedCamera>, Fail> {
    use gltf::json::camera::Type;
    let at = format!("cameras[{index}]");
    let camera = root
        .cameras
        .get(index)
        .ok_or_else(|| Fail::at(&at, "no such camera"))?;
    let projection = match (camera.type_, &camera.perspective) {
        (Checked::Valid(Type::Perspective), Some(p)) => {
            let fov_y_deg = f64::from(p.yfov).to_degrees();
            let near = f64::from(p.znear);
            let far = p.zfar.map(f64::from);
            if !(fov_y_deg > 0.0 && fov_y_deg < 180.0) {
                return Err(Fail::at(
                    format!("{at}.perspective.yfov"),
                    format!("{} is out of range: must be in 0 < yfov < pi", p.yfov),
                ));
            }
            if !(near > 0.0 && near.is_finite()) {
                return Err(Fail::at(
                    format!("{at}.perspective.znear"),
                    format!("{near} is out of range: must be > 0"),
                ));
            }
            if let Some(far) = far.filter(|&f| !(f > near && f.is_finite())) {
                return Err(Fail::at(
                    format!("{at}.perspective.zfar"),
                    format!("{far} is out of range: must be > znear ({near})"),
                ));
            }
            Projection::Perspective {
                fov_y_deg,
                near,
                far,
            }
        }
        (Checked::Valid(Type::Orthographic), _) => Projection::Orthographic,
        _ => {
            return Err(Fail::at(
                &at,
                "a camera needs a type and its perspective or orthographic object",
            ))
        }
    };
    let forward = world.transform_vector3(DVec3::NEG_Z).try_normalize();
    let up = world.transform_vector3(DVec3::Y).try_normalize();
    let (Some(forward), Some(up)) = (forward, up) else {
        return Ok(None);
    };
    if forward.cross(up).length() < 1e-6 {
        return Ok(None);
    }
    Ok(Some(PlacedCamera {
        index,
        name: camera
            .name
            .clone()
            .or_else(|| root.nodes[node].name.clone()),
        eye: world.transform_point3(DVec3::ZERO),
        forward,
        up,
        projection,
    }))
}
