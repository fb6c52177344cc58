//! Instanced draws: objects that repeat one mesh with one set of part materials and one cull mode
//! (EXT_mesh_gpu_instancing, a scene file's `instances`, or simply consecutive copies) are drawn
//! as instances of one draw per part, each instance's transforms read from a per-instance vertex
//! stream (binding 2) instead of the push constants. On lavapipe a draw costs about 10 µs of
//! fixed work, so a thousand copies of a small mesh drawn one by one cost several times what they
//! cost as one draw.
//!
//! A scene is drawn instanced when some run of such objects has two or more, and it is drawn by
//! the single lit pass (a culled or pre-pass frame draws object by object). Then every draw of the
//! scene is instanced (a lone object is one instance), with the vertex stages built with
//! `ILLUM_INSTANCED`; any other scene keeps the push-constant pipelines unchanged. Instances keep
//! the objects' order, and Vulkan rasterises an instanced draw instance by instance, so the image
//! is the one the separate draws give.

use bytemuck::{Pod, Zeroable};

use crate::scene::camera::{mirrors, normal_matrix};
use crate::scene::{Object, Scene};

/// One instance's transforms (binding 2): the camera-relative model-view composed in f64 and
/// rounded to f32, and its normal matrix, column by column.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct InstanceData {
    pub(crate) model_view: [[f32; 4]; 4],
    pub(crate) normal_matrix: [[f32; 3]; 3],
}

const _: () = assert!(size_of::<InstanceData>() == 100);

/// Whether objects `a` and `b` can be instances of one draw: the same mesh, part materials and
/// cull mode (the front face, which mirroring decides, is compared per draw).
fn same_draw(a: &Object, b: &Object) -> bool {
    a.mesh == b.mesh && a.cull == b.cull && a.part_materials == b.part_materials
}

/// The runs of objects that become one instanced draw each: `(first object, count)`, in object
/// order. Consecutive objects of the same draw and the same mirroring share a run.
pub(crate) fn runs(scene: &Scene) -> Vec<(usize, usize)> {
    let mut out: Vec<(usize, usize)> = Vec::new();
    let mut last_mirror = false;
    for (index, object) in scene.objects.iter().enumerate() {
        let mirror = mirrors(&scene.model_view(index));
        match out.last_mut() {
            Some((first, count))
                if same_draw(&scene.objects[*first], object) && mirror == last_mirror =>
            {
                *count += 1;
            }
            _ => out.push((index, 1)),
        }
        last_mirror = mirror;
    }
    out
}

/// Whether `scene` is drawn with instanced draws (module doc) when drawn by the single lit pass.
pub(crate) fn worth_it(scene: &Scene) -> bool {
    runs(scene).iter().any(|&(_, count)| count > 1)
}

/// Binding 2's contents: every object's transforms, in object order.
pub(crate) fn pack_instances(scene: &Scene) -> Vec<InstanceData> {
    (0..scene.objects.len())
        .map(|index| {
            let model_view = scene.model_view(index);
            let n = normal_matrix(&model_view).as_mat3().to_cols_array_2d();
            InstanceData {
                model_view: model_view.as_mat4().to_cols_array_2d(),
                normal_matrix: n,
            }
        })
        .collect()
}
