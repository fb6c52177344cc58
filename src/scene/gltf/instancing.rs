//! EXT_mesh_gpu_instancing: a node that draws its mesh once per instance, each under its own TRS
//! (the TRANSLATION, ROTATION and SCALE accessors, one element per instance; a missing one is the
//! identity), composed as `world * T * R * S` in f64. The mesh is converted and uploaded once;
//! each instance is one more placement of it.

use glam::{DMat4, DQuat, DVec3};
use gltf::json::accessor::Type;

use super::accessor::{read_floats, Budget, Data};
use super::Fail;

/// The instance transforms of node `node` (in its own space), or `None` without the extension.
pub(super) fn instances(
    data: &Data,
    budget: &mut Budget,
    node: usize,
) -> Result<Option<Vec<DMat4>>, Fail> {
    let Some(value) = data
        .root
        .nodes
        .get(node)
        .and_then(|n| n.extensions.as_ref())
        .and_then(|e| e.others.get("EXT_mesh_gpu_instancing"))
    else {
        return Ok(None);
    };
    let at = format!("nodes[{node}].extensions.EXT_mesh_gpu_instancing");
    let attribute = |name: &str| -> Result<Option<usize>, Fail> {
        match value.get("attributes").and_then(|a| a.get(name)) {
            None => Ok(None),
            Some(index) => index.as_u64().map(|i| Some(i as usize)).ok_or_else(|| {
                Fail::at(
                    format!("{at}.attributes.{name}"),
                    "must be an accessor index",
                )
            }),
        }
    };
    let read = |budget: &mut Budget, name: &str, types: &[Type], fill: [f32; 4]| {
        attribute(name)?
            .map(|a| read_floats::<4>(data, budget, a, types, fill))
            .transpose()
    };
    let translations = read(budget, "TRANSLATION", &[Type::Vec3], [0.0; 4])?;
    let rotations = read(budget, "ROTATION", &[Type::Vec4], [0.0, 0.0, 0.0, 1.0])?;
    let scales = read(budget, "SCALE", &[Type::Vec3], [1.0; 4])?;
    let counts: Vec<usize> = [&translations, &rotations, &scales]
        .iter()
        .filter_map(|v| v.as_ref().map(Vec::len))
        .collect();
    let Some(&count) = counts.first() else {
        return Err(Fail::at(
            format!("{at}.attributes"),
            "has none of TRANSLATION, ROTATION and SCALE",
        ));
    };
    if counts.iter().any(|&c| c != count) {
        return Err(Fail::at(
            format!("{at}.attributes"),
            format!("its accessors have different counts {counts:?}: one element per instance"),
        ));
    }
    let get = |v: &Option<Vec<[f32; 4]>>, i: usize, fill: [f32; 4]| {
        v.as_ref().map_or(fill, |v| v[i]).map(f64::from)
    };
    let mut out = Vec::with_capacity(count);
    for i in 0..count {
        let [tx, ty, tz, _] = get(&translations, i, [0.0; 4]);
        let [x, y, z, w] = get(&rotations, i, [0.0, 0.0, 0.0, 1.0]);
        let [sx, sy, sz, _] = get(&scales, i, [1.0; 4]);
        let rotation = DQuat::from_xyzw(x, y, z, w);
        if rotation.length_squared().is_nan() || rotation.length_squared() <= 0.0 {
            return Err(Fail::at(
                format!("{at}.attributes.ROTATION"),
                format!("element {i} is not a rotation (a zero quaternion)"),
            ));
        }
        out.push(DMat4::from_scale_rotation_translation(
            DVec3::new(sx, sy, sz),
            rotation.normalize(),
            DVec3::new(tx, ty, tz),
        ));
    }
    Ok(Some(out))
}
