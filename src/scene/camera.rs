//! Camera matrices, composed in f64 so that model-view products stay accurate far from the origin.
//!
//! A camera is either the look-at and field of view of `[camera]`, or a host's own matrices
//! ([`CameraMatrices`]): a rigid view and any perspective projection into Vulkan clip space
//! (jittered, asymmetric or with an oblique near plane). Everything downstream (the lit pass's
//! uniforms, the culling pass's tile frusta, the f64 reference) reads the camera through
//! [`Camera::view`] and [`Camera::projection`], so the two kinds are drawn by the same code.

use glam::{DMat4, DVec3, DVec4};

use super::{Camera, DepthMode};

/// A host's own camera: `view` takes world space to eye space and must be rigid (a rotation and a
/// translation: lighting is evaluated in eye space, where distances and angles must be the
/// world's); `projection` takes eye space to Vulkan clip space (Y down, depth in 0..=1 in the
/// camera's [`DepthMode`]) and must be a perspective one, whose clip w is `-s·z` for some `s > 0`
/// (the eye is the centre of projection). Column-major, as glam stores them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraMatrices {
    /// World to eye space (right-handed, looking down -Z).
    pub view: DMat4,
    /// Eye space to Vulkan clip space.
    pub projection: DMat4,
}

impl Camera {
    /// A camera for the host's own matrices, with `depth` the convention its projection follows.
    /// `eye`, `target`, `up`, `fov_y_deg`, `near` and `far` are filled from the matrices (the
    /// field of view from the projection's Y scale, near and far where the projection has the
    /// usual form), for whatever reads them; the matrices themselves are what is drawn. Check it
    /// with the scene's validation ([`LiveScene::set_camera`](crate::render::LiveScene::set_camera)
    /// does) before drawing.
    pub fn from_matrices(view: DMat4, projection: DMat4, depth: DepthMode) -> Camera {
        let to_world = view.inverse();
        let eye = to_world.transform_point3(DVec3::ZERO);
        let forward = to_world.transform_vector3(DVec3::NEG_Z);
        let up = to_world.transform_vector3(DVec3::Y);
        let y_scale = projection.y_axis.y.abs();
        let fov_y_deg = (2.0 * (1.0 / y_scale).atan()).to_degrees();
        let (near, far) = near_far(&projection, depth).unwrap_or((1e-3, None));
        Camera {
            eye,
            target: eye + forward,
            up,
            fov_y_deg,
            near,
            far,
            depth,
            depth_explicit: true,
            matrices: Some(CameraMatrices { view, projection }),
        }
    }

    /// World to eye space (right-handed, looking down -Z, Y up).
    pub fn view(&self) -> DMat4 {
        if let Some(matrices) = &self.matrices {
            return matrices.view;
        }
        glam::dcamera::rh::view::look_at_mat4(self.eye, self.target, self.up.normalize())
    }

    /// Eye space to Vulkan clip space (Y down, depth in 0..=1) for the camera's depth mode; the
    /// host's own projection, whatever the aspect, where it gave one.
    pub fn projection(&self, aspect: f64) -> DMat4 {
        use glam::dcamera::rh::proj::vulkan;
        if let Some(matrices) = &self.matrices {
            return matrices.projection;
        }
        let fov = self.fov_y_deg.to_radians();
        match (self.depth, self.far) {
            (DepthMode::Reversed, None) => {
                vulkan::perspective_infinite_reverse(fov, aspect, self.near)
            }
            // Swapping near and far maps near to 1 and far to 0.
            (DepthMode::Reversed, Some(far)) => vulkan::perspective(fov, aspect, far, self.near),
            (DepthMode::Standard, None) => vulkan::perspective_infinite(fov, aspect, self.near),
            (DepthMode::Standard, Some(far)) => vulkan::perspective(fov, aspect, self.near, far),
        }
    }

    /// Unit vector from the eye through the centre of pixel (x, y) of a `width` x `height` image, in eye
    /// space (row 0 at the top, pixel centres at +0.5).
    pub fn eye_ray(&self, x: f64, y: f64, width: u32, height: u32) -> DVec3 {
        let ndc_x = (x + 0.5) / f64::from(width) * 2.0 - 1.0;
        if let Some(matrices) = &self.matrices {
            // Vulkan's NDC is Y-down: row 0 is -1.
            let ndc_y = (y + 0.5) / f64::from(height) * 2.0 - 1.0;
            let point = matrices.projection.inverse() * DVec4::new(ndc_x, ndc_y, 0.5, 1.0);
            let point = point.truncate() / point.w;
            // The eye is the centre of projection, so the ray is the point's direction, forward.
            return (point * -point.z.signum()).normalize();
        }
        let tan_half = (self.fov_y_deg.to_radians() * 0.5).tan();
        let aspect = f64::from(width) / f64::from(height);
        let ndc_y = 1.0 - (y + 0.5) / f64::from(height) * 2.0;
        DVec3::new(ndc_x * tan_half * aspect, ndc_y * tan_half, -1.0).normalize()
    }

    /// Whether the projection mirrors the image (its X and Y scales have the same sign, where
    /// `[camera]`'s flip Y): triangles then wind the other way on screen.
    pub fn projection_mirrors(&self) -> bool {
        self.matrices
            .is_some_and(|m| m.projection.x_axis.x * m.projection.y_axis.y > 0.0)
    }

    /// The clip-space half-spaces an eye-space point must lie in to be drawn (`f · (p, 1) >= 0`
    /// each): depth >= 0 and depth <= 1 (Vulkan's `0 <= z <= w`). Only for the host's matrices;
    /// `[camera]` clips by its near and far distances.
    pub fn depth_planes(&self) -> Option<[DVec4; 2]> {
        let p = self.matrices?.projection.transpose();
        Some([p.z_axis, p.w_axis - p.z_axis])
    }
}

/// Near and far distances of a projection of the usual form (clip z = `a·z + b·w`, clip w = `-z`)
/// in `depth`'s convention: `None` when it has another form (an oblique near plane).
fn near_far(projection: &DMat4, depth: DepthMode) -> Option<(f64, Option<f64>)> {
    let rows = projection.transpose();
    let (z_row, w_row) = (rows.z_axis, rows.w_axis);
    if z_row.x != 0.0 || z_row.y != 0.0 || w_row != DVec4::new(0.0, 0.0, -1.0, 0.0) {
        return None;
    }
    let (a, b) = (z_row.z, z_row.w);
    // Depth d(t) at distance t = -z: (b - a t) / t. It is 0 at b / a and 1 at b / (a + 1).
    let at_zero = (a != 0.0).then(|| b / a);
    let at_one = (a + 1.0 != 0.0).then(|| b / (a + 1.0));
    let finite = |t: Option<f64>| t.filter(|t| t.is_finite() && *t > 0.0);
    match depth {
        DepthMode::Standard => Some((finite(at_zero)?, finite(at_one))),
        DepthMode::Reversed => Some((finite(at_one)?, finite(at_zero))),
    }
}

impl super::Scene {
    /// Object to eye space for object `index`, composed in f64 (camera-relative).
    pub fn model_view(&self, index: usize) -> DMat4 {
        self.camera.view() * self.objects[index].transform
    }
}

/// The normal matrix: inverse transpose of the model-view's upper 3x3 (invertible for validated scenes).
pub fn normal_matrix(model_view: &DMat4) -> glam::DMat3 {
    glam::DMat3::from_mat4(*model_view).inverse().transpose()
}

/// True when a transform mirrors (negative determinant): its triangles wind the other way on screen,
/// so the front face is clockwise for it.
pub fn mirrors(model_view: &DMat4) -> bool {
    glam::DMat3::from_mat4(*model_view).determinant() < 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn look_at() -> Camera {
        Camera {
            eye: DVec3::new(1.0, 2.0, 5.0),
            target: DVec3::new(0.0, 0.5, 0.0),
            up: DVec3::Y,
            fov_y_deg: 50.0,
            near: 0.1,
            far: Some(40.0),
            depth: DepthMode::Standard,
            depth_explicit: false,
            matrices: None,
        }
    }

    #[test]
    fn matrices_of_a_look_at_camera_give_its_rays_and_planes() {
        for depth in [DepthMode::Standard, DepthMode::Reversed] {
            for far in [Some(40.0), None] {
                let camera = Camera {
                    depth,
                    far,
                    ..look_at()
                };
                let aspect = 4.0 / 3.0;
                let from = Camera::from_matrices(camera.view(), camera.projection(aspect), depth);
                assert!((from.eye - camera.eye).length() < 1e-12);
                assert!((from.fov_y_deg - 50.0).abs() < 1e-9);
                assert!(
                    (from.near - 0.1).abs() < 1e-12,
                    "{depth:?} {far:?} {}",
                    from.near
                );
                match (from.far, far) {
                    (Some(a), Some(b)) => assert!((a - b).abs() < 1e-9, "{a} {b}"),
                    (a, b) => assert_eq!(a, b),
                }
                for (x, y) in [(0.0, 0.0), (63.0, 0.0), (10.0, 47.0), (31.5, 23.5)] {
                    let ray = from.eye_ray(x, y, 64, 48);
                    let want = camera.eye_ray(x, y, 64, 48);
                    assert!((ray - want).length() < 1e-12, "{x},{y}: {ray} vs {want}");
                }
                // A point just past near is inside both planes; one just before is outside.
                let planes = from.depth_planes().unwrap();
                let inside = |z: f64| {
                    planes
                        .iter()
                        .all(|f| f.dot(DVec4::new(0.0, 0.0, z, 1.0)) >= 0.0)
                };
                assert!(inside(-0.1001) && !inside(-0.0999));
                assert!(inside(-39.99));
                assert_eq!(inside(-40.01), far.is_none());
                assert!(!from.projection_mirrors() && !camera.projection_mirrors());
            }
        }
    }

    #[test]
    fn an_oblique_projection_has_no_usual_near_plane() {
        let camera = look_at();
        let mut projection = camera.projection(1.0);
        projection.x_axis.z = 0.3;
        let from = Camera::from_matrices(camera.view(), projection, DepthMode::Standard);
        assert_eq!(near_far(&projection, DepthMode::Standard), None);
        assert!(from.matrices.is_some() && from.near > 0.0);
    }
}
