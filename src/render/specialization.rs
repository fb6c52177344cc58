//! What a lit pipeline fixes about its scene: the specialisation constants of
//! `shaders/include/blocks.glsl` (`constant_id` 0 to 14), derived from a scene by pure functions.
//!
//! Only the *shape* of the scene goes into the constants: the shading model, the viewer, the rate, the
//! count of each light type, whether attenuation, spot exponents, ranges, smooth cones, emission,
//! specular terms or zero exponents occur at all, and whether any object is drawn two-sided. Every
//! light and material *value* stays in the buffers, so a frame that moves a light or
//! changes a colour is a buffer write; a new pipeline is needed only when the shape changes (a light
//! type appears, a count changes, a material gains emission). Each `HAS_*` flag is false only where
//! the term it removes is exactly zero or one for every light and material, so the specialised and the
//! generic pipelines compute the same values.

use super::surface::SurfaceFeatures;
use crate::gpu::shader::{
    aov_flat_light_capacity, flat_light_capacity, textured_flat_light_capacity, LitInterface,
};
use crate::scene::{Cull, LightKind, Scene, ShadingModel};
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
    /// `HAS_ZERO_EXPONENT` (bool).
    pub const HAS_ZERO_EXPONENT: u32 = 13;
    /// `TWO_SIDED` (bool).
    pub const TWO_SIDED: u32 = 14;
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
    /// Some exponent in use is 0: the shininess of a material with non-zero k_s, or the exponent of
    /// a spot light with a cone where `spot_exponent` (OpenGL's 0^0 = 1 is needed).
    pub zero_exponent: bool,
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
        zero_exponent: true,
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
        zero_exponent: false,
    };

    /// Exactly what `scene` uses. Light types are those of [`eye_lights`] (a spot without a cone is
    /// a point light), the classification the upload sorts by.
    pub fn of_scene(scene: &Scene) -> LightFeatures {
        let lights = eye_lights(scene);
        let count = |kind: LightKind| lights.iter().filter(|l| l.kind == kind).count() as u32;
        let positional = |l: &&EyeLight| l.kind != LightKind::Directional;
        let spot_exponent = lights
            .iter()
            .any(|l| l.kind == LightKind::Spot && l.exponent != 0.0);
        let zero_shininess = scene
            .materials
            .iter()
            .any(|m| m.specular != glam::DVec3::ZERO && m.shininess == 0.0);
        let zero_spot_exponent = spot_exponent
            && lights
                .iter()
                .any(|l| l.kind == LightKind::Spot && l.exponent == 0.0);
        LightFeatures {
            directional: count(LightKind::Directional),
            point: count(LightKind::Point),
            spot: count(LightKind::Spot),
            attenuation: lights
                .iter()
                .filter(positional)
                .any(|l| l.attenuation != glam::DVec3::X),
            spot_exponent,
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
            zero_exponent: zero_shininess || zero_spot_exponent,
        }
    }
}

/// Which pipeline a scene is drawn with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PipelineChoice {
    /// Specialised for the scene: only the work it uses (`LightFeatures::of_scene`).
    #[default]
    Specialized,
    /// Every light path, counts read at run time (`LightFeatures::GENERIC`); the comparison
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
    /// Some object is drawn two-sided (`cull = "none"`): back faces are shaded, with the flipped
    /// normal (per fragment) or the back colour (Gouraud).
    pub two_sided: bool,
    /// What the materials vary over the surface; `SurfaceFeatures::NONE`: untextured.
    pub surface: SurfaceFeatures,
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
            two_sided: scene.objects.iter().any(|o| o.cull == Cull::None),
            surface: if vertex_rate {
                SurfaceFeatures::NONE
            } else {
                SurfaceFeatures::of_scene(scene)
            },
        }
    }

    /// `(constant_id, value)` for every constant; booleans are 0 or 1 (`VkBool32`).
    pub fn constants(&self) -> [(u32, u32); 15] {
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
            (id::HAS_ZERO_EXPONENT, u32::from(l.zero_exponent)),
            (id::TWO_SIDED, u32::from(self.two_sided)),
        ]
    }
}

impl Specialization {
    /// The build of lit.vert and lit.frag that carries exactly what this pipeline's code reads,
    /// on a device whose stages have `max_stage_io_components` components
    /// (`DeviceInfo::max_stage_io_components`): Gouraud's; or per fragment the eye-space point only
    /// where a local viewer or a positional light needs it, and the lights as flat inputs where the
    /// counts are exact and all of them fit ([`flat_light_capacity`]), else read from LightBuffer.
    pub fn interface(&self, max_stage_io_components: u32) -> LitInterface {
        self.interface_for(max_stage_io_components, false)
    }

    /// [`Specialization::interface`] of a pipeline that also writes extra outputs (`aov`): its
    /// build carries the point always, and the flat lights fit in the locations the outputs'
    /// varyings leave ([`aov_flat_light_capacity`]).
    pub fn interface_for(&self, max_stage_io_components: u32, aov: bool) -> LitInterface {
        if self.vertex_rate {
            return LitInterface::Gouraud;
        }
        let l = &self.lights;
        let capacity = |textured: bool| match (aov, textured) {
            (true, _) => aov_flat_light_capacity(max_stage_io_components, textured),
            (false, true) => textured_flat_light_capacity(max_stage_io_components),
            (false, false) => flat_light_capacity(max_stage_io_components),
        };
        if self.surface.textured {
            let counts = [l.directional, l.point, l.spot];
            let total: u32 = counts.iter().sum();
            let fits = !counts.contains(&DYNAMIC_COUNT) && total <= capacity(true);
            return LitInterface::Textured {
                color: self.surface.vertex_color,
                tangent: self.surface.tangent(),
                flat_lights: if fits { total } else { 0 },
            };
        }
        // DYNAMIC_COUNT is non-zero: the generic pipeline keeps the point.
        let position = aov || self.local_viewer || l.point != 0 || l.spot != 0;
        let counts = [l.directional, l.point, l.spot];
        let flat_lights = if counts.contains(&DYNAMIC_COUNT) {
            0
        } else {
            let total: u32 = counts.iter().sum();
            if total <= capacity(false) {
                total
            } else {
                0
            }
        };
        LitInterface::Fragment {
            position,
            flat_lights,
        }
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
    fn zero_exponents_and_two_sided_objects_are_seen() {
        let spec = |toml: &str| Specialization::for_scene(&scene(toml), false, false);
        // OpenGL's default material has shininess 0 but no specular term: no 0^0 to evaluate.
        assert!(!spec("").lights.zero_exponent);
        let shiny = "[materials.m]\nspecular = [1, 1, 1]\nshininess = SHININESS\n\
                     [[objects]]\nmesh = \"sphere\"\nmaterial = \"m\"\ncull = \"CULL\"\n";
        let with = |s: &str, cull: &str| spec(&shiny.replace("SHININESS", s).replace("CULL", cull));
        assert!(with("0", "back").lights.zero_exponent);
        assert!(!with("8", "back").lights.zero_exponent);
        // A spot exponent of 0 counts only beside a non-zero one (else the exponent is compiled
        // out, t^0 = 1).
        let spots = |a: &str, b: &str| {
            spec(&format!(
                "[[lights]]\ntype = \"spot\"\ncutoff = 30\nexponent = {a}\n\
                 [[lights]]\ntype = \"spot\"\ncutoff = 30\nexponent = {b}\n"
            ))
            .lights
            .zero_exponent
        };
        assert!(!spots("0", "0") && spots("0", "2") && !spots("2", "3"));
        assert!(!with("8", "back").two_sided);
        assert!(with("8", "none").two_sided);
    }

    #[test]
    fn the_interface_carries_what_the_code_reads() {
        let per_fragment = |toml: &str| Specialization::for_scene(&scene(toml), false, false);
        let directional = "[shading]\nlocal_viewer = false\n[[lights]]\ntype = \"directional\"\n";
        // glmark2's cat: no point needed, the one light flat.
        assert_eq!(
            per_fragment(directional).interface(128),
            LitInterface::Fragment {
                position: false,
                flat_lights: 1
            }
        );
        // A local viewer or a positional light needs the point.
        let local = directional.replace("false", "true");
        let point = format!("{directional}[[lights]]\ntype = \"point\"\n");
        for toml in [local.as_str(), point.as_str()] {
            assert!(matches!(
                per_fragment(toml).interface(128),
                LitInterface::Fragment { position: true, .. }
            ));
        }
        // More lights than fit are read per fragment: 4 fit in 128 components, 2 in Vulkan's
        // minimum of 64.
        let lights = |n: usize| {
            directional
                .repeat(n)
                .replacen("[shading]\nlocal_viewer = false\n", "", n - 1)
        };
        let flat = |n: usize, components: u32| match per_fragment(&lights(n)).interface(components)
        {
            LitInterface::Fragment { flat_lights, .. } => flat_lights,
            other => panic!("{other:?}"),
        };
        assert_eq!((flat(4, 128), flat(5, 128)), (4, 0));
        assert_eq!((flat(2, 64), flat(3, 64)), (2, 0));
        // The generic pipeline reads every light per fragment and keeps the point.
        let mut generic = per_fragment(directional);
        generic.lights = LightFeatures::GENERIC;
        assert_eq!(
            generic.interface(128),
            LitInterface::Fragment {
                position: true,
                flat_lights: 0
            }
        );
        let gouraud = Specialization::for_scene(&scene(directional), true, false);
        assert_eq!(gouraud.interface(128), LitInterface::Gouraud);
    }

    #[test]
    fn constants_cover_every_id_once() {
        let ids: Vec<u32> = Specialization::for_scene(&scene(""), false, false)
            .constants()
            .iter()
            .map(|(id, _)| *id)
            .collect();
        assert_eq!(ids, (0..15).collect::<Vec<_>>());
    }
}
