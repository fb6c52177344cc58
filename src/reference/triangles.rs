//! Triangles in eye space for the ray cast: transformed from the f32 mesh in f64, culled, bounded
//! on screen, and the ray operations on them (Möller–Trumbore and attribute interpolation).

use glam::{DMat4, DVec2, DVec3, DVec4};

use super::{shade, EyeLight};
use crate::scene::camera::{mirrors, normal_matrix};
use crate::scene::{Cull, OutputFormat, Scene, ShadingRate};
use crate::shading::safe_normalize;

/// A triangle in eye space, ready to intersect.
pub(super) struct Triangle {
    pub(super) object: usize,
    pub(super) material: usize,
    /// Index of the triangle in its mesh.
    pub(super) index: usize,
    pub(super) front: bool,
    pub(super) v: [DVec3; 3],
    pub(super) e1: DVec3,
    pub(super) e2: DVec3,
    /// Unit or zero eye-space vertex normals.
    pub(super) n: [DVec3; 3],
    /// The vertices' UV set 0 (zero where the mesh has none).
    pub(super) uv: [DVec2; 3],
    /// Per-vertex shading: the vertex colours for this triangle's facing.
    pub(super) colors: Option<[DVec3; 3]>,
    /// Inclusive pixel bounds: x0, y0, x1, y1.
    pub(super) bounds: [usize; 4],
}

/// Transforms every drawn triangle to eye space, drops culled and edge-on ones and those entirely
/// outside [near, far] or off screen, and shades the vertices for per-vertex shading.
pub(super) fn setup_triangles(
    scene: &Scene,
    lights: &[EyeLight],
    format: OutputFormat,
) -> Vec<Triangle> {
    let camera = &scene.camera;
    let (width, height) = (scene.image.width, scene.image.height);
    let projection = camera.projection(scene.aspect());
    let gouraud = scene.shading.rate == ShadingRate::Vertex;
    let mut triangles = Vec::new();
    for (object_index, object) in scene.objects.iter().enumerate() {
        let mesh = &scene.meshes[object.mesh];
        let model_view = scene.model_view(object_index);
        let normals = normal_matrix(&model_view);
        let mirrored = mirrors(&model_view);
        let to_f64 = |p: &[f32; 3]| DVec3::from(p.map(f64::from));
        let positions: Vec<DVec3> = mesh
            .positions
            .iter()
            .map(|p| model_view.transform_point3(to_f64(p)))
            .collect();
        let vertex_normals: Vec<DVec3> = mesh
            .normals
            .iter()
            .map(|n| safe_normalize(normals * to_f64(n)))
            .collect();

        for (part, &material) in mesh.parts.iter().zip(&object.part_materials) {
            let range = part.first_index as usize..(part.first_index + part.index_count) as usize;
            let first_triangle = range.start / 3;
            for (offset, corner) in mesh.indices[range].chunks_exact(3).enumerate() {
                let ids = [corner[0], corner[1], corner[2]].map(|i| i as usize);
                let v = ids.map(|i| positions[i]);
                let (e1, e2) = (v[1] - v[0], v[2] - v[0]);
                // Counter-clockwise as seen from the eye <=> the geometric normal faces the eye.
                let winding = e1.cross(e2).dot(v[0]);
                if winding == 0.0 {
                    continue; // edge-on: covers no pixel centre
                }
                let front = (winding < 0.0) != mirrored;
                if object.cull == Cull::Back && !front {
                    continue;
                }
                let bounds = match camera.depth_planes() {
                    None => screen_bounds(&v, camera.near, camera.far, &projection, width, height),
                    Some(planes) => clipped_bounds(&v, &planes, &projection, width, height),
                };
                let Some(bounds) = bounds else {
                    continue;
                };
                let n = ids.map(|i| vertex_normals[i]);
                let uv_set = mesh.attributes.uv[0].as_deref();
                let uv = ids.map(|i| {
                    uv_set.and_then(|set| set.get(i)).map_or(DVec2::ZERO, |t| {
                        DVec2::new(f64::from(t[0]), f64::from(t[1]))
                    })
                });
                let colors = gouraud.then(|| {
                    let m = &scene.materials[material];
                    [0, 1, 2].map(|k| {
                        let normal = if front { n[k] } else { -n[k] };
                        let c = shade(v[k], normal, m, lights, &scene.shading);
                        if format.is_8bit() {
                            c.clamp(DVec3::ZERO, DVec3::ONE)
                        } else {
                            c
                        }
                    })
                });
                triangles.push(Triangle {
                    object: object_index,
                    material,
                    index: first_triangle + offset,
                    front,
                    v,
                    e1,
                    e2,
                    n,
                    uv,
                    colors,
                    bounds,
                });
            }
        }
    }
    triangles
}

/// The inclusive pixel range whose centres the triangle may cover, with a pixel of margin: the
/// triangle is clipped to the near plane (-z >= near), then projected. `None` when it lies entirely
/// in front of near, beyond far, or off screen.
fn screen_bounds(
    v: &[DVec3; 3],
    near: f64,
    far: Option<f64>,
    projection: &DMat4,
    width: u32,
    height: u32,
) -> Option<[usize; 4]> {
    if far.is_some_and(|far| v.iter().all(|p| -p.z > far)) {
        return None;
    }
    let inside = |p: DVec3| -p.z >= near;
    let mut clipped = Vec::with_capacity(4);
    for i in 0..3 {
        let (a, b) = (v[i], v[(i + 1) % 3]);
        if inside(a) {
            clipped.push(a);
        }
        if inside(a) != inside(b) {
            let t = (-near - a.z) / (b.z - a.z);
            clipped.push(a + (b - a) * t);
        }
    }
    pixel_bounds(&clipped, projection, width, height)
}

/// [`screen_bounds`] for a host's projection: the triangle clipped to each of the half-spaces
/// `plane · (p, 1) >= 0` (its depth range, `Camera::depth_planes`), then projected.
fn clipped_bounds(
    v: &[DVec3; 3],
    planes: &[DVec4; 2],
    projection: &DMat4,
    width: u32,
    height: u32,
) -> Option<[usize; 4]> {
    let mut polygon: Vec<DVec3> = v.to_vec();
    for plane in planes {
        let side = |p: DVec3| plane.dot(p.extend(1.0));
        let mut clipped = Vec::with_capacity(polygon.len() + 1);
        for (i, &a) in polygon.iter().enumerate() {
            let b = polygon[(i + 1) % polygon.len()];
            let (fa, fb) = (side(a), side(b));
            if fa >= 0.0 {
                clipped.push(a);
            }
            if (fa >= 0.0) != (fb >= 0.0) {
                clipped.push(a + (b - a) * (fa / (fa - fb)));
            }
        }
        polygon = clipped;
    }
    pixel_bounds(&polygon, projection, width, height)
}

/// The pixel bounds of a clipped polygon's projection (see [`screen_bounds`]).
fn pixel_bounds(
    clipped: &[DVec3],
    projection: &DMat4,
    width: u32,
    height: u32,
) -> Option<[usize; 4]> {
    if clipped.is_empty() {
        return None;
    }
    let (mut lo, mut hi) = (DVec2::INFINITY, DVec2::NEG_INFINITY);
    for &p in clipped {
        let clip = *projection * p.extend(1.0);
        // Vulkan NDC is Y-down, so NDC -1 is row 0, as in the image.
        let ndc = clip.truncate().truncate() / clip.w;
        let pixel = (ndc + 1.0) * 0.5 * DVec2::new(f64::from(width), f64::from(height));
        lo = lo.min(pixel);
        hi = hi.max(pixel);
    }
    // Centres sit at i + 0.5; one more pixel each way absorbs rounding.
    let span = |lo: f64, hi: f64, size: u32| -> Option<(usize, usize)> {
        let last = f64::from(size) - 1.0;
        let (first, end) = ((lo - 0.5).ceil() - 1.0, (hi - 0.5).floor() + 1.0);
        if end < 0.0 || first > last || first.is_nan() || end.is_nan() {
            return None;
        }
        Some((first.max(0.0) as usize, end.min(last) as usize))
    };
    let (x0, x1) = span(lo.x, hi.x, width)?;
    let (y0, y1) = span(lo.y, hi.y, height)?;
    Some([x0, y0, x1, y1])
}

impl Triangle {
    /// Möller–Trumbore from the eye (the origin) along unit `d`, without the bounds test: ray
    /// distance and barycentrics (u, v) of vertices 1 and 2 in the triangle's plane. `None` if the
    /// ray is parallel to it.
    pub(super) fn barycentrics(&self, d: DVec3) -> Option<(f64, f64, f64)> {
        let pvec = d.cross(self.e2);
        let det = self.e1.dot(pvec);
        if det == 0.0 {
            return None;
        }
        let inv_det = 1.0 / det;
        let tvec = -self.v[0];
        let qvec = tvec.cross(self.e1);
        let u = tvec.dot(pvec) * inv_det;
        let v = d.dot(qvec) * inv_det;
        Some((self.e2.dot(qvec) * inv_det, u, v))
    }

    /// The hit of unit ray `d` on the triangle, edges and vertices included: eye depth -z and (u,
    /// v).
    pub(super) fn intersect(&self, d: DVec3) -> Option<(f64, f64, f64)> {
        let (distance, u, v) = self.barycentrics(d)?;
        let inside = u >= 0.0 && v >= 0.0 && u + v <= 1.0;
        inside.then_some((-d.z * distance, u, v))
    }

    /// The triangle's shading normal at barycentrics (u, v), flipped on back faces: unit or zero.
    pub(super) fn shading_normal(&self, u: f64, v: f64) -> DVec3 {
        let n = safe_normalize((1.0 - u - v) * self.n[0] + u * self.n[1] + v * self.n[2]);
        if self.front {
            n
        } else {
            -n
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bounds(v: [DVec3; 3], far: Option<f64>) -> Option<[usize; 4]> {
        let projection = glam::dcamera::rh::proj::vulkan::perspective_infinite_reverse(
            90f64.to_radians(),
            1.0,
            0.1,
        );
        screen_bounds(&v, 0.1, far, &projection, 100, 100)
    }

    #[test]
    fn bounds_cover_the_projection_with_a_pixel_of_margin() {
        // At depth 1 with a 90 degree field of view, x = y = 0.5 is three quarters across.
        let v = [
            DVec3::new(0.0, 0.0, -1.0),
            DVec3::new(0.5, 0.0, -1.0),
            DVec3::new(0.0, 0.5, -1.0),
        ];
        // Columns 50..75 right of the centre; rows 25..50 above it (row 0 is the top).
        assert_eq!(bounds(v, None), Some([49, 24, 75, 50]));
    }

    #[test]
    fn triangles_outside_the_depth_range_or_the_screen_have_no_bounds() {
        let at = |z: f64| {
            [
                DVec3::new(0.0, 0.0, z),
                DVec3::new(0.1, 0.0, z),
                DVec3::new(0.0, 0.1, z),
            ]
        };
        assert_eq!(bounds(at(-0.05), None), None, "in front of near");
        assert_eq!(bounds(at(-0.5), Some(0.4)), None, "beyond far");
        assert!(bounds(at(-0.5), Some(0.6)).is_some());
        let aside = at(-1.0).map(|p| p + DVec3::new(5.0, 0.0, 0.0));
        assert_eq!(bounds(aside, None), None, "right of the screen");
    }

    #[test]
    fn triangles_through_the_near_plane_are_clipped_to_it() {
        // From in front of the camera to behind it, along the floor below the axis.
        let v = [
            DVec3::new(-1.0, -1.0, -2.0),
            DVec3::new(1.0, -1.0, -2.0),
            DVec3::new(0.0, -1.0, 2.0),
        ];
        let [x0, y0, x1, y1] = bounds(v, None).expect("visible");
        // At depth 0.1, y = -1 is far below the screen: the bounds reach the bottom row, and they
        // start at the projection of the far edge, y = -1 at depth 2 (row 75).
        assert_eq!((y0, y1), (74, 99));
        assert!(x0 < 25 && x1 > 75);
    }
}
