//! What a lit pipeline fixes about its scene: the specialisation constants of
//! `shaders/include/blocks.glsl` (`constant_id` 0 to 12), derived from a scene by pure functions.
//!
//! Only the *shape* of the scene goes into the constants: the shading model, the viewer, the rate, the
//! count of each light type, and whether attenuation, spot exponents, ranges, smooth cones, emission or
//! specular terms occur at all. Every light and material *value* stays in the buffers, so a frame that moves a light or
//! changes a colour is a buffer write; a new pipeline is needed only when the shape changes (a light
//! type appears, a count changes, a material gains emission). Each `HAS_*` flag is false only where
//! the term it removes is exactly zero or one for every light and material, so the specialised and the
//! generic pipelines compute the same values.

use crate::scene::{LightKind, Scene, ShadingModel};
use crate::shading::{eye_lights, EyeLight};

/// `constant_id`s of blocks.glsl.
pub mod id {
    /// `SHADING_MODEL`: 0 Blinn-Phong, 1 Phong, 2 Lambert.
    pub const SHADING_MODEL: u32 = 0;
    /// `LOCAL_VIEWER` (bool).
    pub const LOCAL_VIEWER: u32 = 1;
    /// `VERTEX_RATE` (bool): Gouraud shading.
    pub const VERTEX_RATE: u32 = 2;
    /// `CLAMP_VERTEX_COLOR` (bool): clamp Gouraud colours at the vertices (8-bit targets).
    pub const CLAMP_VERTEX_COLOR: u32 = 3;
    /// `DIRECTIONAL_COUNT`: the exact count, or [`super::DYNAMIC_COUNT`].
    pub const DIRECTIONAL_COUNT: u32 = 4;
    /// `POINT_COUNT`: the exact count (spots without a cone included), or [`super::DYNAMIC_COUNT`].
    pub const POINT_COUNT: u32 = 5;
    /// `SPOT_COUNT`: the exact count of spots with a cone, or [`super::DYNAMIC_COUNT`].
    pub const SPOT_COUNT: u32 = 6;
    /// `HAS_ATTENUATION` (bool).
    pub const HAS_ATTENUATION: u32 = 7;
    /// `HAS_SPOT_EXPONENT` (bool).
    pub const HAS_SPOT_EXPONENT: u32 = 8;
    /// `HAS_EMISSION` (bool).
    pub const HAS_EMISSION: u32 = 9;
    /// `HAS_SPECULAR` (bool).
    pub const HAS_SPECULAR: u32 = 10;
    /// `HAS_RANGE` (bool).
    pub const HAS_RANGE: u32 = 11;
    /// `HAS_SMOOTH_CONE` (bool).
    pub const HAS_SMOOTH_CONE: u32 = 12;
}

/// A light count that tells the shader to read the count from `FrameBlock` (blocks.glsl's
/// `DYNAMIC_COUNT`): the generic pipeline.
pub const DYNAMIC_COUNT: u32 = u32::MAX;

/// The light and material features a pipeline is built for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct LightFeatures {
    /// Directional lights, or [`DYNAMIC_COUNT`].
    pub directional: u32,
    /// Point lights (spots without a cone included), or [`DYNAMIC_COUNT`].
    pub point: u32,
    /// Spot lights with a cone, or [`DYNAMIC_COUNT`].
    pub spot: u32,
    /// Some point or spot light has attenuation other than (1, 0, 0).
    pub attenuation: bool,
    /// Some spot light with a cone has a non-zero exponent.
    pub spot_exponent: bool,
    /// Some material has non-zero emission.
    pub emission: bool,
    /// Some material has non-zero k_s.
    pub specular: bool,
    /// Some point or spot light has a `range`.
    pub range: bool,
    /// Some spot light with a cone has an `inner_cutoff`.
    pub smooth_cone: bool,
}

impl LightFeatures {
    /// Every path present, counts read at run time: one pipeline serves any scene.
    pub const GENERIC: LightFeatures = LightFeatures {
        directional: DYNAMIC_COUNT,
        point: DYNAMIC_COUNT,
        spot: DYNAMIC_COUNT,
        attenuation: true,
        spot_exponent: true,
        emission: true,
        specular: true,
        range: true,
        smooth_cone: true,
    };

    /// For stages that shade nothing (the G-buffer pass): one canonical value, so light changes do
    /// not multiply its pipelines.
    pub const NONE: LightFeatures = LightFeatures {
        directional: 0,
        point: 0,
        spot: 0,
        attenuation: false,
        spot_exponent: false,
        emission: false,
        specular: false,
        range: false,
        smooth_cone: false,
    };

    /// Exactly what `scene` uses. Light types are those of [`eye_lights`] (a spot without a cone is
    /// a point light), the classification the upload sorts by.
    pub fn of_scene(scene: &Scene) -> LightFeatures {
        let lights = eye_lights(scene);
        let count = |kind: LightKind| lights.iter().filter(|l| l.kind == kind).count() as u32;
        let positional = |l: &&EyeLight| l.kind != LightKind::Directional;
        LightFeatures {
            directional: count(LightKind::Directional),
            point: count(LightKind::Point),
            spot: count(LightKind::Spot),
            attenuation: lights
                .iter()
                .filter(positional)
                .any(|l| l.attenuation != glam::DVec3::X),
            spot_exponent: lights
                .iter()
                .any(|l| l.kind == LightKind::Spot && l.exponent != 0.0),
            emission: scene
                .materials
                .iter()
                .any(|m| m.emission != glam::DVec3::ZERO),
            specular: scene
                .materials
                .iter()
                .any(|m| m.specular != glam::DVec3::ZERO),
            range: lights.iter().filter(positional).any(|l| l.range.is_some()),
            smooth_cone: lights
                .iter()
                .any(|l| l.kind == LightKind::Spot && l.cos_inner.is_some()),
        }
    }
}

/// Which pipeline a scene is drawn with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PipelineChoice {
    /// Specialised for the scene: only the work it uses ([`LightFeatures::of_scene`]).
    #[default]
    Specialized,
    /// Every light path, counts read at run time ([`LightFeatures::GENERIC`]); the comparison
    /// point for what specialisation buys.
    Generic,
}

/// Every specialisation constant of the lit pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Specialization {
    /// The specular model.
    pub model: ShadingModel,
    /// Local viewer (e = normalize(-p)) or infinite viewer (e = +Z).
    pub local_viewer: bool,
    /// Gouraud: the equation at the vertices.
    pub vertex_rate: bool,
    /// Gouraud colours clamped at the vertices.
    pub clamp_vertex_color: bool,
    /// Light counts and feature flags.
    pub lights: LightFeatures,
}

impl Specialization {
    /// The pipeline that runs exactly `scene`'s work; `vertex_rate` and `clamp_vertex_color` are
    /// decided by the caller (they depend on the pass and the output format).
    pub fn for_scene(scene: &Scene, vertex_rate: bool, clamp_vertex_color: bool) -> Specialization {
        Specialization {
            model: scene.shading.model,
            local_viewer: scene.shading.local_viewer,
            vertex_rate,
            clamp_vertex_color,
            lights: LightFeatures::of_scene(scene),
        }
    }

    /// `(constant_id, value)` for every constant; booleans are 0 or 1 (`VkBool32`).
    pub fn constants(&self) -> [(u32, u32); 13] {
        let l = &self.lights;
        [
            (id::SHADING_MODEL, model_constant(self.model)),
            (id::LOCAL_VIEWER, u32::from(self.local_viewer)),
            (id::VERTEX_RATE, u32::from(self.vertex_rate)),
            (id::CLAMP_VERTEX_COLOR, u32::from(self.clamp_vertex_color)),
            (id::DIRECTIONAL_COUNT, l.directional),
            (id::POINT_COUNT, l.point),
            (id::SPOT_COUNT, l.spot),
            (id::HAS_ATTENUATION, u32::from(l.attenuation)),
            (id::HAS_SPOT_EXPONENT, u32::from(l.spot_exponent)),
            (id::HAS_EMISSION, u32::from(l.emission)),
            (id::HAS_SPECULAR, u32::from(l.specular)),
            (id::HAS_RANGE, u32::from(l.range)),
            (id::HAS_SMOOTH_CONE, u32::from(l.smooth_cone)),
        ]
    }
}

/// `SHADING_MODEL` values (`MODEL_*` in blocks.glsl).
fn model_constant(model: ShadingModel) -> u32 {
    match model {
        ShadingModel::BlinnPhong => 0,
        ShadingModel::Phong => 1,
        ShadingModel::Lambert => 2,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn scene(toml: &str) -> Scene {
        Scene::from_str(toml, Path::new("spec.toml")).expect("valid scene")
    }

    #[test]
    fn features_follow_the_scene() {
        let s = scene(
            "[[lights]]\ntype = \"directional\"\n\
             [[lights]]\ntype = \"spot\"\n\
             [[lights]]\ntype = \"spot\"\ncutoff = 30\n\
             [[lights]]\ntype = \"point\"\n",
        );
        let f = LightFeatures::of_scene(&s);
        // The cone-less spot counts as a point light, as it is uploaded.
        assert_eq!((f.directional, f.point, f.spot), (1, 2, 1));
        assert!(!f.attenuation && !f.spot_exponent && !f.emission && !f.specular);

        let s = scene(
            "[materials.m]\nemission = [0, 0.1, 0]\nspecular = [0, 0, 0.5]\n\
             [[lights]]\ntype = \"point\"\nattenuation = [1, 0, 0.5]\n\
             [[lights]]\ntype = \"spot\"\ncutoff = 30\nexponent = 2\n",
        );
        let f = LightFeatures::of_scene(&s);
        assert!(f.attenuation && f.spot_exponent && f.emission && f.specular);
        assert!(!f.range && !f.smooth_cone);

        let s = scene(
            "[[lights]]\ntype = \"point\"\nrange = 4\n\
             [[lights]]\ntype = \"spot\"\ncutoff = 30\ninner_cutoff = 20\n",
        );
        let f = LightFeatures::of_scene(&s);
        assert!(f.range && f.smooth_cone);
    }

    #[test]
    fn a_directional_range_does_not_count() {
        // A directional light ignores its range.
        let s = scene("[[lights]]\ntype = \"directional\"\nrange = 4\n");
        let f = LightFeatures::of_scene(&s);
        assert!(!f.range && !f.smooth_cone);
    }

    #[test]
    fn attenuation_of_directional_lights_and_exponents_of_cone_less_spots_do_not_count() {
        // A directional light ignores attenuation, a spot without a cone ignores its exponent.
        let s = scene(
            "[[lights]]\ntype = \"directional\"\nattenuation = [0, 1, 0]\n\
             [[lights]]\ntype = \"spot\"\nexponent = 5\n",
        );
        let f = LightFeatures::of_scene(&s);
        assert!(!f.attenuation && !f.spot_exponent);
    }

    #[test]
    fn constants_cover_every_id_once() {
        let ids: Vec<u32> = Specialization::for_scene(&scene(""), false, false)
            .constants()
            .iter()
            .map(|(id, _)| *id)
            .collect();
        assert_eq!(ids, (0..13).collect::<Vec<_>>());
    }
}
