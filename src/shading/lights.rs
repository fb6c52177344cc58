//! Lights in eye space, as the shaders receive them and as the f64 reference evaluates them: the
//! world-to-eye transform of lights exists once, here ([`eye_lights`]), for the GPU upload
//! (`render::uniforms`), the pipeline specialisation and the culling pass, and for the oracle.

use glam::DVec3;

use crate::scene::{LightKind, Scene};

/// A light in eye space, as the shaders receive it (the upload casts each field to f32).
#[derive(Debug, Clone, PartialEq)]
pub struct EyeLight {
    /// A spot light without a cone (cutoff 180) is [`LightKind::Point`] here: its spot factor is 1.
    pub kind: LightKind,
    /// c_l, linear RGB.
    pub color: DVec3,
    /// Eye-space position.
    pub position: DVec3,
    /// Unit vector, the way the light travels.
    pub direction: DVec3,
    /// k_c, k_l, k_q.
    pub attenuation: DVec3,
    /// The spot cone's cosine; `None` unless `kind` is [`LightKind::Spot`].
    pub cos_cutoff: Option<f64>,
    /// Spot cosine exponent.
    pub exponent: f64,
    /// The range window's R (point and spot); `None`: unbounded.
    pub range: Option<f64>,
    /// The smooth cone's inner cosine; `None` unless `kind` is [`LightKind::Spot`] with an
    /// `inner_cutoff`.
    pub cos_inner: Option<f64>,
}

/// The scene's lights in eye space: positions through the view matrix as points, directions through
/// its rotation and renormalised.
pub fn eye_lights(scene: &Scene) -> Vec<EyeLight> {
    let view = scene.camera.view();
    scene
        .lights
        .iter()
        .map(|light| {
            let cos_cutoff = light.cos_cutoff();
            let kind = match (light.kind, cos_cutoff) {
                (LightKind::Spot, None) => LightKind::Point,
                (kind, _) => kind,
            };
            EyeLight {
                kind,
                color: light.color,
                position: view.transform_point3(light.position),
                direction: safe_normalize(view.transform_vector3(light.direction)),
                attenuation: light.attenuation,
                cos_cutoff,
                exponent: light.spot_exponent(),
                range: light.positional_range(),
                cos_inner: light.cos_inner_cutoff(),
            }
        })
        .collect()
}

/// Unit vector, or zero for a zero-length input (the GLSL `safe_normalize`).
pub fn safe_normalize(v: DVec3) -> DVec3 {
    let len2 = v.dot(v);
    if len2 > 0.0 {
        v / len2.sqrt()
    } else {
        DVec3::ZERO
    }
}
