//! The f64 reference (placeholder until the reference branch lands).
use glam::DVec3;

use crate::scene::LightKind;

#[derive(Debug, Clone, PartialEq)]
pub struct EyeLight {
    pub kind: LightKind,
    pub color: DVec3,
    pub position: DVec3,
    pub direction: DVec3,
    pub attenuation: DVec3,
    pub cos_cutoff: Option<f64>,
    pub exponent: f64,
}

pub fn eye_lights(scene: &crate::scene::Scene) -> Vec<EyeLight> {
    let view = scene.camera.view();
    scene
        .lights
        .iter()
        .map(|l| EyeLight {
            kind: l.kind,
            color: l.color,
            position: view.transform_point3(l.position),
            direction: view.transform_vector3(l.direction).normalize(),
            attenuation: l.attenuation,
            cos_cutoff: l.cos_cutoff(),
            exponent: l.exponent,
        })
        .collect()
}
