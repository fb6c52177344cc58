//! Triangle order of a mesh's GPU index buffer. The scene keeps the file's order (the f64 reference
//! and the watertightness check read it); the GPU copy is reordered per part, first for the
//! post-transform vertex cache (fewer vertex-shader invocations), then for overdraw (triangles that
//! tend to face the viewer first from any direction, so the early depth test rejects more fragments).
//! Both only permute whole triangles and keep each triangle's winding, so the image is unchanged
//! except where two surfaces have exactly equal depth.

use crate::scene::Mesh;

/// How much vertex-cache efficiency the overdraw pass may give up (meshoptimizer's suggested 1.05).
const OVERDRAW_THRESHOLD: f32 = 1.05;

/// Which triangle order the GPU copy of a mesh gets.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub enum TriangleOrder {
    /// meshoptimizer's vertex-cache order, then its overdraw order, per part (the default).
    #[default]
    Optimized,
    /// The file's order, unchanged (`illum bench`'s `file triangle order` variant measures what
    /// the reordering gains).
    File,
}

/// The mesh's indices in `order`: each part's range reordered in place, ranges unchanged.
pub(crate) fn ordered_indices(mesh: &Mesh, order: TriangleOrder) -> Vec<u32> {
    match order {
        TriangleOrder::Optimized => gpu_indices(mesh),
        TriangleOrder::File => mesh.indices.clone(),
    }
}

/// The mesh's indices in GPU order: each part's range reordered in place, ranges unchanged.
pub(crate) fn gpu_indices(mesh: &Mesh) -> Vec<u32> {
    let mut indices = mesh.indices.clone();
    for part in &mesh.parts {
        let start = part.first_index as usize;
        let range = &mut indices[start..start + part.index_count as usize];
        meshopt::optimize_vertex_cache_in_place(range, mesh.positions.len());
        meshopt::optimize_overdraw_in_place_decoder(range, &mesh.positions, OVERDRAW_THRESHOLD);
    }
    indices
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
    fn vertex_cache_order_is_no_worse_on_the_sphere() {
        let mesh = Mesh::builtin_named("sphere").expect("sphere");
        let before = acmr(&mesh.indices, mesh.positions.len());
        let after = acmr(&gpu_indices(&mesh), mesh.positions.len());
        // A 16-entry FIFO: the generated row-by-row sphere misses more than the reordered one.
        assert!(after <= before, "ACMR {after} after vs {before} before");
        assert!(after < 1.0, "ACMR {after}");
    }
}
