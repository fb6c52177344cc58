//! Triangle order of a mesh's GPU index buffer. The scene keeps the file's order (the f64 reference
//! and the watertightness check read it); the GPU copy is reordered per part, first for the
//! post-transform vertex cache (fewer vertex-shader invocations), then for overdraw (triangles that
//! tend to face the viewer first from any direction, so the early depth test rejects more fragments).
//! Both only permute whole triangles and keep each triangle's winding, so the image is unchanged
//! except where two surfaces have exactly equal depth.
//!
//! The reordering is meshoptimizer's (C++, built by the `meshopt` crate), under the `meshopt`
//! cargo feature (on by default, and with `gltf`). Without it [`TriangleOrder::Optimized`] is the
//! file's order: the same image (up to exactly equal depths), with the vertex-shader work and
//! overdraw of the order the engine gave.

use glam::DMat4;

use crate::scene::Mesh;

/// How much vertex-cache efficiency the overdraw pass may give up (meshoptimizer's suggested 1.05).
#[cfg(feature = "meshopt")]
const OVERDRAW_THRESHOLD: f32 = 1.05;

/// Which triangle order the GPU copy of a mesh gets.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub enum TriangleOrder {
    /// meshoptimizer's vertex-cache order, then its overdraw order, per part (the default).
    /// Without the `meshopt` cargo feature, the file's order (the module doc says what that
    /// changes).
    #[default]
    Optimized,
    /// The file's order, unchanged (`illum bench`'s `file triangle order` variant measures what
    /// the reordering gains).
    File,
    /// Nearest triangle first for the model-view of the first object that uses the mesh (the
    /// optimised order among equals); view-dependent, so only for a fixed camera. Meshes that no
    /// object uses, and meshes of live scenes, keep the optimised order.
    FrontToBack,
}

/// The mesh's indices in `order`: each part's range reordered in place, ranges unchanged.
/// `model_view` places the mesh in eye space for [`TriangleOrder::FrontToBack`].
pub(crate) fn ordered_indices(
    mesh: &Mesh,
    order: TriangleOrder,
    model_view: Option<&DMat4>,
) -> Vec<u32> {
    match (order, model_view) {
        (TriangleOrder::File, _) => mesh.indices.clone(),
        (TriangleOrder::FrontToBack, Some(model_view)) => {
            let mut indices = gpu_indices(mesh);
            // Eye space looks down -z: the nearest corner has the largest z.
            let nearest = |t: &[u32]| {
                t.iter()
                    .map(|&i| {
                        model_view
                            .transform_point3(
                                glam::Vec3::from(mesh.positions[i as usize]).as_dvec3(),
                            )
                            .z
                    })
                    .fold(f64::NEG_INFINITY, f64::max)
            };
            for part in &mesh.parts {
                let start = part.first_index as usize;
                let range = &mut indices[start..start + part.index_count as usize];
                let mut triangles: Vec<[u32; 3]> =
                    range.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
                // Stable: equal depths keep the optimised order.
                triangles.sort_by(|a, b| nearest(b).total_cmp(&nearest(a)));
                range.copy_from_slice(triangles.as_flattened());
            }
            indices
        }
        _ => gpu_indices(mesh),
    }
}

/// The mesh's indices in GPU order: each part's range reordered in place, ranges unchanged.
///
/// Each part is optimised over its own vertices only: meshoptimizer's passes take time and
/// memory in the vertex count they are given, so handing every part the whole mesh made a file
/// of many small parts (an OBJ of 40,000 `o` groups) quadratic.
#[cfg(feature = "meshopt")]
pub(crate) fn gpu_indices(mesh: &Mesh) -> Vec<u32> {
    let mut indices = mesh.indices.clone();
    for part in &mesh.parts {
        let start = part.first_index as usize;
        let range = &mut indices[start..start + part.index_count as usize];
        let mut part = Local::of(range, &mesh.positions);
        meshopt::optimize_vertex_cache_in_place(&mut part.indices, part.positions.len());
        meshopt::optimize_overdraw_in_place_decoder(
            &mut part.indices,
            &part.positions,
            OVERDRAW_THRESHOLD,
        );
        for (slot, &i) in range.iter_mut().zip(&part.indices) {
            *slot = part.used[i as usize];
        }
    }
    indices
}

/// Without the `meshopt` feature, the GPU order is the file's.
#[cfg(not(feature = "meshopt"))]
pub(crate) fn gpu_indices(mesh: &Mesh) -> Vec<u32> {
    mesh.indices.clone()
}

/// A part renumbered over the vertices it uses.
#[cfg(feature = "meshopt")]
struct Local {
    /// The part's indices into `used` (and `positions`).
    indices: Vec<u32>,
    /// The mesh's vertices the part uses, ascending.
    used: Vec<u32>,
    /// Their positions.
    positions: Vec<[f32; 3]>,
}

#[cfg(feature = "meshopt")]
impl Local {
    fn of(range: &[u32], positions: &[[f32; 3]]) -> Local {
        let mut used = range.to_vec();
        used.sort_unstable();
        used.dedup();
        let indices = range
            .iter()
            // Every index of `range` is in `used`, so the search finds it.
            .map(|i| used.binary_search(i).unwrap_or_else(|at| at) as u32)
            .collect();
        let positions = used.iter().map(|&i| positions[i as usize]).collect();
        Local {
            indices,
            used,
            positions,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each triangle rotated so its smallest index comes first: equal for the same triangle with the
    /// same winding, whatever vertex it starts at.
    fn canonical(indices: &[u32]) -> Vec<[u32; 3]> {
        let mut triangles: Vec<[u32; 3]> = indices
            .chunks_exact(3)
            .map(|t| {
                let k = (0..3).min_by_key(|&k| t[k]).unwrap_or(0);
                [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
            })
            .collect();
        triangles.sort_unstable();
        triangles
    }

    #[cfg(feature = "meshopt")]
    fn acmr(indices: &[u32], vertex_count: usize) -> f32 {
        meshopt::analyze_vertex_cache(indices, vertex_count, 16, 0, 0).acmr
    }

    #[test]
    fn reordering_permutes_whole_triangles_and_keeps_winding() {
        for name in ["sphere", "cube", "plane"] {
            let mesh = Mesh::builtin_named(name).expect("built-in mesh");
            let reordered = gpu_indices(&mesh);
            assert_eq!(reordered.len(), mesh.indices.len(), "{name}");
            assert_eq!(canonical(&reordered), canonical(&mesh.indices), "{name}");
        }
    }

    #[test]
    fn front_to_back_puts_the_nearest_triangles_first() {
        let mesh = Mesh::builtin_named("sphere").expect("sphere");
        // Camera 3 units in front of the sphere, looking down -z.
        let model_view = DMat4::from_translation(glam::DVec3::new(0.0, 0.0, -3.0));
        let ordered = ordered_indices(&mesh, TriangleOrder::FrontToBack, Some(&model_view));
        assert_eq!(canonical(&ordered), canonical(&mesh.indices));
        let nearest: Vec<f64> = ordered
            .chunks_exact(3)
            .map(|t| {
                t.iter()
                    .map(|&i| f64::from(mesh.positions[i as usize][2]) - 3.0)
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect();
        assert!(
            nearest.windows(2).all(|w| w[0] >= w[1]),
            "not nearest first"
        );
        // Without a model-view (no object uses the mesh) it is the optimised order.
        assert_eq!(
            ordered_indices(&mesh, TriangleOrder::FrontToBack, None),
            gpu_indices(&mesh)
        );
        assert_eq!(
            ordered_indices(&mesh, TriangleOrder::File, None),
            mesh.indices
        );
    }

    #[cfg(feature = "meshopt")]
    #[test]
    fn vertex_cache_order_is_no_worse_on_the_sphere() {
        let mesh = Mesh::builtin_named("sphere").expect("sphere");
        let before = acmr(&mesh.indices, mesh.positions.len());
        let after = acmr(&gpu_indices(&mesh), mesh.positions.len());
        // A 16-entry FIFO: the generated row-by-row sphere misses more than the reordered one.
        assert!(after <= before, "ACMR {after} after vs {before} before");
        assert!(after < 1.0, "ACMR {after}");
    }
}
