//! serde types mirroring the scene file (`docs/scene-format.md`) key for key, and the parser that picks
//! TOML or JSON by the file's extension.
//!
//! These types only give the file its shape: every table rejects unknown keys (so a typo is an error
//! naming the key and its line rather than a silently ignored setting), every key but `objects[].mesh`
//! and `lights[].type` is optional and defaults to the contract's value, and enums are the contract's
//! lowercase strings. Numbers are taken as written; ranges, finiteness and references are checked by
//! `validate`, which can name the key and the allowed range. Integers that have a range (`width`,
//! `height`, `samples`) are read as `i64` for the same reason: `width = -1` then reports the range
//! instead of a type mismatch.

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use serde::de::{self, Deserializer, IgnoredAny, SeqAccess, Visitor};
use serde::Deserialize;

use super::syntax;
use crate::{Error, Result};

/// A whole scene file.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScene {
    /// A glTF file whose objects, lights and camera the scene starts from.
    #[serde(default)]
    pub include: Option<String>,
    #[serde(default)]
    pub image: RawImage,
    /// Omitted: the included file's camera, else the contract's default camera.
    #[serde(default)]
    pub camera: Option<RawCamera>,
    #[serde(default)]
    pub shading: RawShading,
    #[serde(default)]
    pub culling: RawCulling,
    /// Keyed by name. A `BTreeMap` gives a deterministic order (sorted by name) that is the same for TOML
    /// and JSON, whatever order either parser reports keys in.
    #[serde(default)]
    pub materials: BTreeMap<String, RawMaterial>,
    #[serde(default)]
    pub objects: Vec<RawObject>,
    #[serde(default)]
    pub lights: Vec<RawLight>,
}

/// `[image]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct RawImage {
    pub width: i64,
    pub height: i64,
    /// Omitted: the output file's extension decides.
    pub format: Option<RawFormat>,
    pub samples: i64,
    pub background: [f64; 3],
    /// What a frame writes: `"color"` and any AOVs (`docs/outputs.md`); omitted: colour only.
    pub outputs: Option<Vec<String>>,
    pub position_space: Option<RawSpace>,
    pub normal_space: Option<RawSpace>,
    pub aov_files: Option<RawAovFiles>,
    pub aov_name: Option<String>,
}

impl Default for RawImage {
    fn default() -> Self {
        RawImage {
            width: 640,
            height: 480,
            format: None,
            samples: 1,
            background: [0.0; 3],
            outputs: None,
            position_space: None,
            normal_space: None,
            aov_files: None,
            aov_name: None,
        }
    }
}

/// `image.position_space`, `image.normal_space`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(super) enum RawSpace {
    World,
    Eye,
}

/// `image.aov_files`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(super) enum RawAovFiles {
    Layers,
    Separate,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(super) enum RawFormat {
    Rgba8,
    Srgb8,
    Rgba32f,
}

/// `[camera]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct RawCamera {
    pub eye: [f64; 3],
    pub target: [f64; 3],
    pub up: [f64; 3],
    pub fov_y: f64,
    pub near: f64,
    /// Omitted: an infinite far plane.
    pub far: Option<f64>,
    /// Omitted: reversed-Z, and a caller's target may choose.
    pub depth: Option<RawDepth>,
}

impl Default for RawCamera {
    fn default() -> Self {
        RawCamera {
            eye: [0.0, 0.0, 5.0],
            target: [0.0; 3],
            up: [0.0, 1.0, 0.0],
            fov_y: 45.0,
            near: 0.1,
            far: None,
            depth: None,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(super) enum RawDepth {
    Reversed,
    Standard,
}

/// `[shading]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct RawShading {
    pub model: RawModel,
    pub rate: RawRate,
    pub ambient: [f64; 3],
    pub local_viewer: bool,
}

impl Default for RawShading {
    fn default() -> Self {
        RawShading {
            model: RawModel::BlinnPhong,
            rate: RawRate::Fragment,
            ambient: [0.2; 3],
            local_viewer: true,
        }
    }
}

/// `[culling]`: error-bounded tiled light culling (docs/culling.md).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct RawCulling {
    pub enabled: bool,
    pub epsilon: Option<f64>,
    pub min_lights: i64,
}

impl Default for RawCulling {
    fn default() -> Self {
        RawCulling {
            enabled: true,
            epsilon: None,
            min_lights: crate::scene::Culling::DEFAULT_MIN_LIGHTS as i64,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(super) enum RawModel {
    BlinnPhong,
    Phong,
    Lambert,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(super) enum RawRate {
    Fragment,
    Vertex,
}

/// `[materials.NAME]`; the defaults are OpenGL's default material, without maps.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct RawMaterial {
    pub ambient: [f64; 3],
    pub diffuse: [f64; 3],
    pub specular: [f64; 3],
    pub shininess: f64,
    pub emission: [f64; 3],
    /// Image paths, relative to the scene file.
    pub diffuse_map: Option<String>,
    pub specular_map: Option<String>,
    pub emission_map: Option<String>,
    pub normal_map: Option<String>,
    pub normal_scale: f64,
    pub occlusion_map: Option<String>,
    pub occlusion_strength: f64,
    /// Omitted: opaque.
    pub alpha_cutoff: Option<f64>,
    pub uv_set: i64,
    pub uv_transform: RawUvTransform,
    pub sampler: RawSampler,
}

impl Default for RawMaterial {
    fn default() -> Self {
        RawMaterial {
            ambient: [0.2; 3],
            diffuse: [0.8; 3],
            specular: [0.0; 3],
            shininess: 0.0,
            emission: [0.0; 3],
            diffuse_map: None,
            specular_map: None,
            emission_map: None,
            normal_map: None,
            normal_scale: 1.0,
            occlusion_map: None,
            occlusion_strength: 1.0,
            alpha_cutoff: None,
            uv_set: 0,
            uv_transform: RawUvTransform::default(),
            sampler: RawSampler::default(),
        }
    }
}

/// `uv_transform`, as KHR_texture_transform (rotation in radians).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct RawUvTransform {
    pub offset: [f64; 2],
    pub rotation: f64,
    pub scale: [f64; 2],
}

impl Default for RawUvTransform {
    fn default() -> Self {
        RawUvTransform {
            offset: [0.0; 2],
            rotation: 0.0,
            scale: [1.0; 2],
        }
    }
}

/// `sampler`: how every map of the material is sampled.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct RawSampler {
    pub wrap: RawWrap,
    pub filter: RawFilter,
    pub mipmaps: bool,
}

impl Default for RawSampler {
    fn default() -> Self {
        RawSampler {
            wrap: RawWrap([RawWrapMode::Repeat; 2]),
            filter: RawFilter::Linear,
            mipmaps: true,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(super) enum RawWrapMode {
    Repeat,
    MirroredRepeat,
    Clamp,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(super) enum RawFilter {
    Linear,
    Nearest,
}

/// `sampler.wrap`: one mode for both axes, or `[s, t]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct RawWrap(pub [RawWrapMode; 2]);

/// Hand-written for the same reason as [`RawScale`]'s: the message says what was expected.
impl<'de> Deserialize<'de> for RawWrap {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct WrapVisitor;

        const MODES: &[&str] = &["repeat", "mirrored_repeat", "clamp"];

        fn mode<E: de::Error>(v: &str) -> Result<RawWrapMode, E> {
            match v {
                "repeat" => Ok(RawWrapMode::Repeat),
                "mirrored_repeat" => Ok(RawWrapMode::MirroredRepeat),
                "clamp" => Ok(RawWrapMode::Clamp),
                other => Err(de::Error::unknown_variant(other, MODES)),
            }
        }

        impl<'de> Visitor<'de> for WrapVisitor {
            type Value = RawWrap;

            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "\"repeat\", \"mirrored_repeat\" or \"clamp\", or an array of two of them [s, t]",
                )
            }

            fn visit_str<E: de::Error>(self, v: &str) -> Result<RawWrap, E> {
                Ok(RawWrap([mode(v)?; 2]))
            }

            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<RawWrap, A::Error> {
                let mut modes = [RawWrapMode::Repeat; 2];
                for (i, slot) in modes.iter_mut().enumerate() {
                    let text = seq
                        .next_element::<String>()?
                        .ok_or_else(|| de::Error::invalid_length(i, &self))?;
                    *slot = mode(&text)?;
                }
                if seq.next_element::<IgnoredAny>()?.is_some() {
                    return Err(de::Error::invalid_length(3, &self));
                }
                Ok(RawWrap(modes))
            }
        }

        deserializer.deserialize_any(WrapVisitor)
    }
}

/// One `[[objects]]` entry. `mesh` is required, so the defaults are per field rather than a struct
/// `Default` (which would make a missing `mesh` an empty string instead of an error).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawObject {
    pub mesh: String,
    #[serde(default)]
    pub material: Option<String>,
    #[serde(default)]
    pub translate: [f64; 3],
    #[serde(default)]
    pub rotate: [f64; 3],
    #[serde(default)]
    pub scale: RawScale,
    #[serde(default)]
    pub cull: RawCull,
    /// Copies of the object, each placed by its own transform under the object's (drawn as
    /// instances of one mesh).
    #[serde(default)]
    pub instances: Option<Vec<RawInstance>>,
}

/// One of `objects[].instances`: a placement under the object's transform.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawInstance {
    #[serde(default)]
    pub translate: [f64; 3],
    #[serde(default)]
    pub rotate: [f64; 3],
    #[serde(default)]
    pub scale: RawScale,
}

impl RawObject {
    /// An object drawing `mesh` with every other key at its default.
    pub fn drawing(mesh: String) -> RawObject {
        RawObject {
            mesh,
            material: None,
            translate: [0.0; 3],
            rotate: [0.0; 3],
            scale: RawScale::default(),
            cull: RawCull::default(),
            instances: None,
        }
    }
}

/// `scale`: a number or `[sx, sy, sz]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum RawScale {
    Uniform(f64),
    PerAxis([f64; 3]),
}

impl Default for RawScale {
    fn default() -> Self {
        RawScale::Uniform(1.0)
    }
}

impl RawScale {
    pub fn per_axis(self) -> [f64; 3] {
        match self {
            RawScale::Uniform(s) => [s; 3],
            RawScale::PerAxis(xyz) => xyz,
        }
    }
}

/// Hand-written rather than `#[serde(untagged)]`: an untagged enum reports every mismatch as "data did
/// not match any variant", while this visitor says what was expected and what was found.
impl<'de> Deserialize<'de> for RawScale {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct ScaleVisitor;

        impl<'de> Visitor<'de> for ScaleVisitor {
            type Value = RawScale;

            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an array of three numbers [sx, sy, sz]")
            }

            fn visit_f64<E: de::Error>(self, v: f64) -> Result<RawScale, E> {
                Ok(RawScale::Uniform(v))
            }

            fn visit_i64<E: de::Error>(self, v: i64) -> Result<RawScale, E> {
                Ok(RawScale::Uniform(v as f64))
            }

            fn visit_u64<E: de::Error>(self, v: u64) -> Result<RawScale, E> {
                Ok(RawScale::Uniform(v as f64))
            }

            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<RawScale, A::Error> {
                let mut xyz = [0.0; 3];
                for (i, slot) in xyz.iter_mut().enumerate() {
                    *slot = seq
                        .next_element::<f64>()?
                        .ok_or_else(|| de::Error::invalid_length(i, &self))?;
                }
                let mut extra = 0;
                while seq.next_element::<IgnoredAny>()?.is_some() {
                    extra += 1;
                }
                if extra > 0 {
                    return Err(de::Error::invalid_length(3 + extra, &self));
                }
                Ok(RawScale::PerAxis(xyz))
            }
        }

        deserializer.deserialize_any(ScaleVisitor)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(super) enum RawCull {
    #[default]
    Auto,
    Back,
    None,
}

/// One `[[lights]]` entry; `type` is required, the rest default per field.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLight {
    #[serde(rename = "type")]
    pub kind: RawLightKind,
    #[serde(default = "white")]
    pub color: [f64; 3],
    #[serde(default = "down_negative_z")]
    pub direction: [f64; 3],
    #[serde(default)]
    pub position: [f64; 3],
    #[serde(default = "constant_attenuation")]
    pub attenuation: [f64; 3],
    #[serde(default = "no_cone")]
    pub cutoff: f64,
    #[serde(default)]
    pub exponent: f64,
    /// Omitted: unbounded.
    #[serde(default)]
    pub range: Option<f64>,
    /// Omitted: a hard cone edge.
    #[serde(default)]
    pub inner_cutoff: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(super) enum RawLightKind {
    Directional,
    Point,
    Spot,
}

fn white() -> [f64; 3] {
    [1.0; 3]
}

fn down_negative_z() -> [f64; 3] {
    [0.0, 0.0, -1.0]
}

fn constant_attenuation() -> [f64; 3] {
    [1.0, 0.0, 0.0]
}

fn no_cone() -> f64 {
    180.0
}

/// Parses scene text: JSON when `path` ends in `.json` (any case), TOML otherwise. Syntax and schema
/// errors become [`Error::SceneSyntax`] with the parser's message, which names the line and column (and,
/// for an unknown key, the key and the keys allowed there).
pub(super) fn parse(text: &str, path: &Path) -> Result<RawScene> {
    let is_json = path
        .extension()
        .is_some_and(|ext| ext.eq_ignore_ascii_case("json"));
    let parsed = if is_json {
        serde_json::from_str(text).map_err(|e| syntax::json_error(text, &e))
    } else {
        toml::from_str(text).map_err(|e| syntax::toml_error(text, &e))
    };
    parsed.map_err(|message| Error::SceneSyntax {
        path: path.to_path_buf(),
        message,
    })
}

/// Reads a scene document that is already a value (a sweep's base with overrides applied). Errors
/// name the file; a value has no lines, so the message names the key instead.
pub(super) fn from_value(value: &serde_json::Value, path: &Path) -> Result<RawScene> {
    RawScene::deserialize(value).map_err(|e| Error::SceneSyntax {
        path: path.to_path_buf(),
        message: syntax::shorten(&e.to_string(), syntax::MAX_MESSAGE),
    })
}

#[cfg(test)]
mod tests;
