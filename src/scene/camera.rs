//! Camera matrices, composed in f64 so that model-view products stay accurate far from the origin.

use glam::{DMat4, DVec3};

use super::{Camera, DepthMode};

impl Camera {
    /// World to eye space (right-handed, looking down -Z, Y up).
    pub fn view(&self) -> DMat4 {
        glam::dcamera::rh::view::look_at_mat4(self.eye, self.target, self.up.normalize())
    }

    /// Eye space to Vulkan clip space (Y down, depth in 0..=1) for the camera's depth mode.
    pub fn projection(&self, aspect: f64) -> DMat4 {
        use glam::dcamera::rh::proj::vulkan;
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
        let tan_half = (self.fov_y_deg.to_radians() * 0.5).tan();
        let aspect = f64::from(width) / f64::from(height);
        let ndc_x = (x + 0.5) / f64::from(width) * 2.0 - 1.0;
        let ndc_y = 1.0 - (y + 0.5) / f64::from(height) * 2.0;
        DVec3::new(ndc_x * tan_half * aspect, ndc_y * tan_half, -1.0).normalize()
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
