//! The viewer's orbit and zoom camera: the eye moves on a sphere about the scene camera's target,
//! keeping its `up`. Pure maths on the scene's [`Camera`], tested without a window.
//!
//! The orbit is parametrised by yaw (about `up`), pitch (above the plane normal to `up`) and
//! distance, relative to a frame fixed at the scene's eye, so that yaw = pitch = 0 at the distance
//! of the file is exactly the scene's camera.

use glam::DVec3;

use crate::scene::Camera;

/// Radians of yaw or pitch per pixel dragged.
pub(crate) const RADIANS_PER_PIXEL: f64 = 0.01;
/// Distance factor per wheel step (one notch zooms in by 10 %).
pub(crate) const ZOOM_PER_STEP: f64 = 0.9;
/// Pitch stays this far from the poles, where the view direction would be parallel to `up`.
const POLE_MARGIN: f64 = 1e-3;
/// Zoom stays within this factor of the file's distance either way.
const ZOOM_RANGE: f64 = 1000.0;

/// An orbit about a scene camera's target.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Orbit {
    target: DVec3,
    up: DVec3,
    /// Unit vector normal to `up` toward the file's eye (yaw 0).
    forward: DVec3,
    /// `up × forward`: yaw +90°.
    side: DVec3,
    yaw: f64,
    pitch: f64,
    distance: f64,
    file_distance: f64,
}

impl Orbit {
    /// The orbit through `camera`'s eye (validated: eye ≠ target, `up` unit and not parallel to the
    /// view direction).
    pub(crate) fn new(camera: &Camera) -> Orbit {
        let up = camera.up.normalize();
        let offset = camera.eye - camera.target;
        let distance = offset.length();
        let direction = offset / distance;
        let along_up = direction.dot(up);
        // Validated scenes keep the view direction off `up`, so the projection is not zero; any
        // normal to `up` would do otherwise.
        let forward = (direction - along_up * up)
            .try_normalize()
            .unwrap_or_else(|| up.any_orthonormal_vector());
        Orbit {
            target: camera.target,
            up,
            forward,
            side: up.cross(forward),
            yaw: 0.0,
            pitch: along_up.clamp(-1.0, 1.0).asin(),
            distance,
            file_distance: distance,
        }
    }

    /// Drags by (`dx`, `dy`) pixels: right turns the eye to the left about `up` (the scene follows
    /// the mouse), down raises it.
    pub(crate) fn drag(&mut self, dx: f64, dy: f64) {
        let limit = std::f64::consts::FRAC_PI_2 - POLE_MARGIN;
        self.yaw -= dx * RADIANS_PER_PIXEL;
        self.pitch = (self.pitch + dy * RADIANS_PER_PIXEL).clamp(-limit, limit);
    }

    /// Zooms by `steps` wheel notches (positive: closer).
    pub(crate) fn zoom(&mut self, steps: f64) {
        let min = self.file_distance / ZOOM_RANGE;
        let max = self.file_distance * ZOOM_RANGE;
        self.distance = (self.distance * ZOOM_PER_STEP.powf(steps)).clamp(min, max);
    }

    /// The eye position for the current yaw, pitch and distance.
    pub(crate) fn eye(&self) -> DVec3 {
        let (sin_yaw, cos_yaw) = self.yaw.sin_cos();
        let (sin_pitch, cos_pitch) = self.pitch.sin_cos();
        let horizontal = cos_yaw * self.forward + sin_yaw * self.side;
        self.target + self.distance * (cos_pitch * horizontal + sin_pitch * self.up)
    }

    /// `camera` with this orbit's eye (target, `up`, projection unchanged).
    pub(crate) fn apply(&self, camera: &Camera) -> Camera {
        Camera {
            eye: self.eye(),
            ..camera.clone()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::DepthMode;

    fn camera(eye: DVec3, target: DVec3, up: DVec3) -> Camera {
        Camera {
            eye,
            target,
            up,
            fov_y_deg: 45.0,
            near: 0.1,
            far: None,
            depth: DepthMode::Reversed,
            depth_explicit: false,
            matrices: None,
        }
    }

    /// Equal up to rounding at the scale of `a`, `b` and the target (a target 1e6 from the origin
    /// makes the eye's ulp 1e-10).
    fn close(a: DVec3, b: DVec3, target: DVec3) -> bool {
        (a - b).length() <= 1e-12 * (1.0 + b.length() + target.length())
    }

    #[test]
    fn starts_at_the_scene_eye() {
        let cases = [
            camera(
                DVec3::new(0.0, 2.2, 7.5),
                DVec3::new(0.0, 0.6, 0.0),
                DVec3::Y,
            ),
            camera(
                DVec3::new(3.0, -4.0, 1.0),
                DVec3::new(1e6, 2.0, -3.0),
                DVec3::Z,
            ),
            camera(
                DVec3::new(0.0, 0.0, 5.0),
                DVec3::ZERO,
                DVec3::new(1.0, 1.0, 0.0).normalize(),
            ),
        ];
        for c in cases {
            let orbit = Orbit::new(&c);
            assert!(
                close(orbit.eye(), c.eye, c.target),
                "{:?} vs {:?}",
                orbit.eye(),
                c.eye
            );
            assert_eq!(orbit.apply(&c).target, c.target);
            assert_eq!(orbit.apply(&c).up, c.up);
        }
    }

    #[test]
    fn drag_keeps_distance_and_height_changes_only_with_pitch() {
        let c = camera(
            DVec3::new(0.0, 2.0, 5.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::Y,
        );
        let mut orbit = Orbit::new(&c);
        let distance = (c.eye - c.target).length();
        // Horizontal drag: a turn about `up` through the target, same height.
        orbit.drag(100.0, 0.0);
        let eye = orbit.eye();
        assert!(((eye - c.target).length() - distance).abs() < 1e-12);
        assert!((eye.y - c.eye.y).abs() < 1e-12);
        // Dragging right moves the eye toward -x (the scene turns with the mouse).
        assert!(eye.x < 0.0, "{eye:?}");
        // A full turn comes back.
        let turn = std::f64::consts::TAU / RADIANS_PER_PIXEL;
        orbit.drag(turn - 100.0, 0.0);
        assert!(close(orbit.eye(), c.eye, c.target));
        // Dragging down raises the eye.
        orbit.drag(0.0, 10.0);
        assert!(orbit.eye().y > c.eye.y);
    }

    #[test]
    fn pitch_stops_short_of_the_poles() {
        let c = camera(DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, DVec3::Y);
        let mut orbit = Orbit::new(&c);
        orbit.drag(0.0, 1e6);
        let from_up = orbit.eye().normalize().dot(DVec3::Y).acos();
        assert!((from_up - POLE_MARGIN).abs() < 1e-9, "{from_up}");
        orbit.drag(0.0, -2e6);
        let from_down = orbit.eye().normalize().dot(-DVec3::Y).acos();
        assert!((from_down - POLE_MARGIN).abs() < 1e-9, "{from_down}");
    }

    #[test]
    fn zoom_scales_distance_within_range() {
        let c = camera(DVec3::new(0.0, 0.0, 10.0), DVec3::ZERO, DVec3::Y);
        let mut orbit = Orbit::new(&c);
        orbit.zoom(1.0);
        assert!(((orbit.eye() - c.target).length() - 9.0).abs() < 1e-12);
        orbit.zoom(-2.0);
        assert!(((orbit.eye() - c.target).length() - 10.0 / 0.9).abs() < 1e-12);
        orbit.zoom(1e4);
        assert!(((orbit.eye() - c.target).length() - 10.0 / ZOOM_RANGE).abs() < 1e-12);
        orbit.zoom(-1e5);
        assert!(((orbit.eye() - c.target).length() - 10.0 * ZOOM_RANGE).abs() < 1e-9);
    }
}
