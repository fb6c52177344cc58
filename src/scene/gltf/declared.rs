//! What a document says its drawn scene costs, from the JSON alone, before any accessor is
//! decoded: the triangles of every mesh placement (by each primitive's declared index or vertex
//! count and mode; a node with EXT_mesh_gpu_instancing places its mesh once per instance). A file that puts one large mesh under many nodes is refused here, in time
//! proportional to its JSON, when it exceeds the drawn-triangles budget (`--max-triangles`).

use std::collections::HashMap;

use gltf::json::mesh::Mode;
use gltf::json::validation::Checked;
use gltf::json::Root;

use super::nodes::Placed;
use super::Fail;

/// Triangles mesh `index` declares (0 for a mesh that does not exist: the import reports it).
fn mesh_triangles(root: &Root, index: usize) -> u64 {
    let Some(mesh) = root.meshes.get(index) else {
        return 0;
    };
    mesh.primitives
        .iter()
        .map(|p| {
            let count = |a: usize| root.accessors.get(a).map_or(0, |a| a.count.0);
            let corners = match p.indices {
                Some(i) => count(i.value()),
                None => p
                    .attributes
                    .iter()
                    .find(|(s, _)| matches!(s, Checked::Valid(gltf::Semantic::Positions)))
                    .map_or(0, |(_, a)| count(a.value())),
            };
            match p.mode {
                Checked::Valid(Mode::Triangles) => corners / 3,
                Checked::Valid(Mode::TriangleStrip | Mode::TriangleFan) => {
                    corners.saturating_sub(2)
                }
                _ => 0,
            }
        })
        .fold(0u64, u64::saturating_add)
}

/// How many times node `node` draws its mesh: its EXT_mesh_gpu_instancing instances (the count of
/// its attributes' accessors, the largest), else once.
fn instances(root: &Root, node: usize) -> u64 {
    let Some(attributes) = root
        .nodes
        .get(node)
        .and_then(|n| n.extensions.as_ref())
        .and_then(|e| e.others.get("EXT_mesh_gpu_instancing"))
        .and_then(|v| v.get("attributes"))
        .and_then(|a| a.as_object())
    else {
        return 1;
    };
    attributes
        .values()
        .filter_map(|index| index.as_u64())
        .filter_map(|index| root.accessors.get(index as usize))
        .map(|a| a.count.0)
        .max()
        .unwrap_or(1)
}

/// Refuses a drawn scene whose placements declare more than `max` triangles.
pub(super) fn check_triangles(root: &Root, placed: &[Placed], max: u64) -> Result<(), Fail> {
    let mut per_mesh: HashMap<usize, u64> = HashMap::new();
    let mut total = 0u64;
    let mut placements = 0usize;
    for p in placed {
        let Some(mesh) = root.nodes[p.node].mesh else {
            continue;
        };
        if !super::drawable(&p.world) {
            continue;
        }
        let m = mesh.value();
        let triangles = *per_mesh.entry(m).or_insert_with(|| mesh_triangles(root, m));
        let copies = instances(root, p.node);
        total = total.saturating_add(triangles.saturating_mul(copies));
        placements = placements.saturating_add(copies as usize);
    }
    if total > max {
        return Err(Fail::file(format!(
            "the drawn scene declares {total} triangles ({placements} mesh placements, each \
             mesh counted once per node and instance), more than the budget of {max} triangles a frame \
             (--max-triangles raises it)"
        )));
    }
    Ok(())
}
