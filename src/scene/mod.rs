//! What the user describes, as plain data: the [`Scene`] a renderer draws and the f64 reference
//! evaluates, with the built-in meshes (`mesh`), texture maps (`texture`), MikkTSpace tangents
//! (`tangents`) and the checks of per-frame edits (`edit`). That much is the lean core: an engine
//! builds a `Scene` in code, with no file format compiled in.
//!
//! With the `scene-files` cargo feature, a scene can also be read: a scene file (TOML or JSON,
//! schema in `docs/scene-format.md`) parsed with serde (`schema`), checked value by value
//! (`validate`), with its meshes loaded from OBJ/MTL (`obj`, feature `obj`) or glTF (`gltf`,
//! feature `gltf`) and resolved with their materials (`resolve`); or a model file in place of a
//! scene file (`model`: the auto camera, the light kit, a grey background), all through
//! `SceneLoader` (`loader`). A loaded scene is validated: every number is finite and in range,
//! every reference resolved, every transform invertible. What the loaded files had that illum
//! skipped or replaced comes back as [`Warning`]s on the scene, for the caller to show; the
//! library prints nothing.
//!
//! **Lifetime.** A `Scene` is plain owned data (`Clone`), independent of any device; meshes are
//! loaded once per file and shared between the objects that use them.

#[cfg(feature = "scene-files")]
mod budget;
pub mod camera;
pub use camera::CameraMatrices;
#[cfg(feature = "scene-files")]
mod check;
pub(crate) mod edit;
#[cfg(feature = "scene-files")]
mod finite;
pub mod gltf;
mod limits;
#[cfg(feature = "scene-files")]
mod loader;
mod mesh;
#[cfg(feature = "scene-files")]
pub mod model;
#[cfg(feature = "scene-files")]
mod obj;
pub mod outputs;
#[cfg(feature = "scene-files")]
mod resolve;
#[cfg(feature = "scene-files")]
mod schema;
#[cfg(feature = "scene-files")]
mod surface;
#[cfg(feature = "scene-files")]
pub(crate) mod syntax;
mod tangents;
pub mod texture;
#[cfg(feature = "scene-files")]
mod validate;

use std::path::PathBuf;

use glam::{DMat4, DVec3};

#[cfg(feature = "scene-files")]
pub use budget::Budgets;
#[cfg(feature = "scene-files")]
pub use finite::MAX_EYE_COORDINATE;
pub use limits::{MAX_IMAGE_SIZE, MAX_LIGHTS, MAX_MATERIALS};
#[cfg(feature = "scene-files")]
pub use loader::SceneLoader;
pub use mesh::{Mesh, MeshPart, VertexAttributes};
#[cfg(feature = "scene-files")]
pub use model::{is_model_path, CameraChoice, ModelOptions};
pub use outputs::{Aov, AovFiles, AovSet, Outputs, Space};

/// A validated scene, ready to render.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The file it was read from (used in messages).
    pub source: PathBuf,
    /// The `[image]` settings.
    pub image: ImageSettings,
    /// The `[camera]` settings (world space).
    pub camera: Camera,
    /// The `[shading]` settings.
    pub shading: Shading,
    /// The `[culling]` settings.
    pub culling: Culling,
    /// Every material objects refer to: the scene's `[materials]`, then those of OBJ/MTL files, then
    /// the default material if anything uses it.
    pub materials: Vec<Material>,
    /// Distinct meshes; objects refer to them by index.
    pub meshes: Vec<Mesh>,
    /// The images the materials' maps read ([`texture::TextureMap::image`]), each loaded once.
    pub images: Vec<texture::TextureImage>,
    /// The `[[objects]]` entries, in file order.
    pub objects: Vec<Object>,
    /// The included glTF file's lights, then the `[[lights]]` entries, in file order (world
    /// space); for a model file without lights, the light kit.
    pub lights: Vec<Light>,
    /// What the loaded files had that illum skipped or replaced (a missing MTL file, ignored
    /// textures), one per message.
    pub warnings: Vec<Warning>,
}

/// Something a loaded file has that illum skipped or replaced; the scene renders regardless.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Warning {
    /// The file it concerns.
    pub path: PathBuf,
    /// What was skipped or replaced, and what is drawn instead.
    pub message: String,
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.message)
    }
}

impl Scene {
    /// Adds `aovs` to the outputs the scene asks for (`illum render --aov`), with the checks
    /// `image.outputs` gets.
    pub fn request_outputs(&mut self, aovs: AovSet) -> crate::Result<()> {
        if aovs.contains(Aov::Uv) && self.shading.rate == ShadingRate::Vertex {
            return Err(crate::Error::SceneValue {
                path: self.source.clone(),
                key: "image.outputs".to_string(),
                message: "\"uv\" needs shading.rate = \"fragment\": per-vertex shading draws no \
                          UVs"
                .to_string(),
            });
        }
        self.image.outputs.aovs = aovs.iter().chain(self.image.outputs.aovs.iter()).collect();
        Ok(())
    }

    /// Width / height.
    pub fn aspect(&self) -> f64 {
        f64::from(self.image.width) / f64::from(self.image.height)
    }
}

/// `[image]`.
#[derive(Debug, Clone, PartialEq)]
pub struct ImageSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// `None` when the file leaves it out: the output file's extension decides (`.exr` is rgba32f,
    /// otherwise rgba8).
    pub format: Option<OutputFormat>,
    /// MSAA sample count: 1, 2, 4 or 8.
    pub samples: u32,
    /// Linear RGB; alpha is 1.
    pub background: DVec3,
    /// `image.outputs` and its keys: what a frame writes beside its colour.
    pub outputs: Outputs,
}

/// How the rendered values are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputFormat {
    /// PNG, clamped to 0..=1, no gamma.
    Rgba8,
    /// PNG, clamped, then sRGB-encoded.
    Srgb8,
    /// OpenEXR, linear, unclamped.
    Rgba32f,
}

impl OutputFormat {
    /// True for the 8-bit formats, which clamp (and, per vertex, clamp at the vertices).
    pub fn is_8bit(self) -> bool {
        !matches!(self, OutputFormat::Rgba32f)
    }

    /// Half an 8-bit step of the output, in linear output units: the default culling bound. For
    /// srgb8 the encoding's steepest slope (12.92, at 0) turns a linear change into up to 12.92
    /// times as much encoded value, so the linear bound is 12.92 times smaller; rgba32f gets the
    /// rgba8 value.
    pub fn half_step(self) -> f64 {
        let half_step = 0.5 / 255.0;
        match self {
            OutputFormat::Srgb8 => half_step / 12.92,
            _ => half_step,
        }
    }
}

/// `[camera]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    /// Camera position, world space.
    pub eye: DVec3,
    /// The point looked at, world space (distinct from `eye`).
    pub target: DVec3,
    /// Up direction, world space, unit length, not parallel to the view direction.
    pub up: DVec3,
    /// Full vertical angle, degrees, in (0, 180).
    pub fov_y_deg: f64,
    /// Near plane distance, > 0.
    pub near: f64,
    /// `None`: infinite far plane.
    pub far: Option<f64>,
    /// Depth convention.
    pub depth: DepthMode,
    /// Whether the scene file set `depth` (else it is the default, reversed-Z). Drawn into a
    /// caller's target, the target's convention decides, and one that contradicts an explicit
    /// `depth` is an error.
    pub depth_explicit: bool,
    /// The host's own view and projection matrices (jittered TAA, oblique clip planes, VR eyes).
    /// When set they replace what `eye`, `target`, `up`, `fov_y_deg`, `near` and `far` would
    /// make; [`Camera::from_matrices`] fills those from the matrices for what reads them. Scene
    /// files never set it.
    pub matrices: Option<CameraMatrices>,
}

/// Depth convention of the raster pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DepthMode {
    /// 1 at near, clear 0, compare GREATER.
    Reversed,
    /// 0 at near, clear 1, compare LESS.
    Standard,
}

/// `[shading]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Shading {
    /// Specular model.
    pub model: ShadingModel,
    /// Where the equation is evaluated.
    pub rate: ShadingRate,
    /// Global ambient light c_a.
    pub ambient: DVec3,
    /// false: e = (0,0,1) in eye space.
    pub local_viewer: bool,
}

/// `[culling]`: error-bounded tiled light culling (`docs/culling.md`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Culling {
    /// Cull where it applies: per-fragment shading, one sample, point or spot lights of finite range.
    pub enabled: bool,
    /// The bound on any pixel's change, linear output units; `None`: half an 8-bit step of the
    /// output format ([`OutputFormat::half_step`]).
    pub epsilon: Option<f64>,
    /// Cull only scenes with at least this many point and spot lights: below it, the pre-pass and
    /// the compute pass cost more than they save.
    pub min_lights: usize,
}

impl Default for Culling {
    /// What a scene file without `[culling]` gets.
    fn default() -> Self {
        Culling {
            enabled: true,
            epsilon: None,
            min_lights: Culling::DEFAULT_MIN_LIGHTS,
        }
    }
}

impl Culling {
    /// [`Culling::min_lights`] when the scene file does not say (measured on lavapipe,
    /// docs/culling.md).
    pub const DEFAULT_MIN_LIGHTS: usize = 8;

    /// The bound for output in `format`.
    pub fn epsilon_for(&self, format: OutputFormat) -> f64 {
        self.epsilon.unwrap_or_else(|| format.half_step())
    }
}

/// `shading.model`: the specular term.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ShadingModel {
    /// Specular max(n.h, 0)^s with the halfway vector h = normalize(L + e).
    BlinnPhong,
    /// Specular max(R.e, 0)^s with R = 2(n.L)n - L.
    Phong,
    /// Diffuse only: no specular term.
    Lambert,
}

/// `shading.rate`: where the lighting equation is evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShadingRate {
    /// Per pixel.
    Fragment,
    /// Per vertex, colours interpolated (Gouraud).
    Vertex,
}

/// A material (OpenGL's `glMaterial` parameters).
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// The `[materials]` key, `OBJFILE:NAME` for an MTL material (OBJ file name, no folder), or `default`.
    pub name: String,
    /// k_a, linear RGB, >= 0.
    pub ambient: DVec3,
    /// k_d, linear RGB, >= 0.
    pub diffuse: DVec3,
    /// k_s, linear RGB, >= 0.
    pub specular: DVec3,
    /// Specular exponent s, >= 0.
    pub shininess: f64,
    /// Emitted colour, linear RGB, >= 0.
    pub emission: DVec3,
    /// What varies over the surface (maps, alpha, the glTF model); its default varies nothing, and
    /// the constants above are then the whole material.
    pub surface: SurfaceMaterial,
}

impl Material {
    /// OpenGL's default material.
    pub fn opengl_default(name: &str) -> Material {
        Material {
            name: name.to_string(),
            ambient: DVec3::splat(0.2),
            diffuse: DVec3::splat(0.8),
            specular: DVec3::ZERO,
            shininess: 0.0,
            emission: DVec3::ZERO,
            surface: SurfaceMaterial::default(),
        }
    }
}

/// The part of a material that varies over its surface: its maps, its alpha and, for glTF, the
/// metallic-roughness mapping evaluated per fragment (`docs/scene-format.md`, "Textures").
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceMaterial {
    /// The texture maps.
    pub maps: texture::MaterialMaps,
    /// How the maps and the mesh's vertex colours become the equation's coefficients.
    pub kind: MaterialKind,
    /// The alpha factor (glTF `baseColorFactor.a`; 1 for scene and MTL materials), multiplied by
    /// the diffuse map's and the vertex colour's alpha.
    pub alpha: f64,
    /// Fragments whose alpha is below this are discarded (glTF `alphaMode` MASK); `None`: opaque.
    pub alpha_cutoff: Option<f64>,
}

impl Default for SurfaceMaterial {
    fn default() -> Self {
        SurfaceMaterial {
            maps: texture::MaterialMaps::default(),
            kind: MaterialKind::Phong,
            alpha: 1.0,
            alpha_cutoff: None,
        }
    }
}

/// How a material's maps and vertex colours become the equation's coefficients per fragment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MaterialKind {
    /// OpenGL's material (scene files, MTL): the diffuse map and the vertex colour multiply k_d
    /// and k_a, the specular map k_s, the emission map the emission.
    Phong,
    /// glTF metallic-roughness: the base colour (factor, map, vertex colour), metallic and
    /// roughness (factors and map) mapped per fragment to k_d, k_s, s and k_a.
    MetallicRoughness(gltf::PbrFactors),
    /// KHR_materials_unlit: the base colour (factor, map, vertex colour) plus the emission, no
    /// lights and no ambient term. The material's constant `emission` is their sum, the whole
    /// colour where nothing varies.
    Unlit {
        /// `baseColorFactor.rgb`.
        base_color: DVec3,
        /// `emissiveFactor * emissiveStrength`.
        emission: DVec3,
    },
}

/// One `[[objects]]` entry.
#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    /// Index into [`Scene::meshes`].
    pub mesh: usize,
    /// Model matrix M = T * Rz * Ry * Rx * S, invertible.
    pub transform: DMat4,
    /// Face culling, resolved.
    pub cull: Cull,
    /// One material index (into [`Scene::materials`]) per part of the mesh.
    pub part_materials: Vec<usize>,
    /// Where it came from, as the `object_id` and `instance_id` outputs number it.
    pub ids: ObjectIds,
}

/// An object's `object_id` and `instance_id` ([`Aov::ObjectId`], [`Aov::InstanceId`]): both at
/// least 1 (0 is background).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ObjectIds {
    /// 1 + its `objects[]` index, or 1 + the scene file's object count + its glTF node for an
    /// object of an included glTF file or a model file.
    pub object: u32,
    /// 1 + its placement's index among its object's instances; 1 for an object placed once.
    pub instance: u32,
}

impl ObjectIds {
    /// Object `object` (0-based), placed once.
    pub fn single(object: usize) -> ObjectIds {
        ObjectIds {
            object: object as u32 + 1,
            instance: 1,
        }
    }
}

/// Face culling, resolved from `cull = "auto"` with the mesh's closedness.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cull {
    /// Back faces culled.
    Back,
    /// Both sides drawn; back faces are lit with the flipped normal.
    None,
}

/// `lights[].type`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LightKind {
    /// Parallel light from a direction; no attenuation.
    Directional,
    /// Light from a position in every direction.
    Point,
    /// Light from a position within a cone about `direction`.
    Spot,
}

/// One `[[lights]]` entry, world space.
#[derive(Debug, Clone, PartialEq)]
pub struct Light {
    /// Directional, point or spot.
    pub kind: LightKind,
    /// c_l, linear RGB, >= 0 (may exceed 1).
    pub color: DVec3,
    /// Unit vector, the way the light travels (directional and spot).
    pub direction: DVec3,
    /// World-space position (point and spot).
    pub position: DVec3,
    /// k_c, k_l, k_q: non-negative, not all zero.
    pub attenuation: DVec3,
    /// Spot cone half-angle in degrees: 0..=90, or 180 for no cone.
    pub cutoff_deg: f64,
    /// Spot cosine exponent, >= 0.
    pub exponent: f64,
    /// Point and spot: the distance R at which the light is cut off, with the window
    /// `clamp(1 - (d/R)^4, 0, 1)` on its attenuation (KHR_lights_punctual's); > 0. `None`: unbounded.
    pub range: Option<f64>,
    /// Spot: the smooth cone's inner half-angle in degrees, `0 <= inner_cutoff < cutoff`. `None`:
    /// the cone's edge is hard. With cutoff 180 (no cone) the smooth factor still applies, with
    /// cos(cutoff) = -1, as the contract's formula says.
    pub inner_cutoff_deg: Option<f64>,
}

impl Light {
    /// A directional light shining along `direction` (a unit vector, from the light), of
    /// `color`, with the contract's defaults for every other key.
    pub fn directional(direction: DVec3, color: DVec3) -> Light {
        Light {
            kind: LightKind::Directional,
            color,
            direction,
            position: DVec3::ZERO,
            attenuation: DVec3::X,
            cutoff_deg: 180.0,
            exponent: 0.0,
            range: None,
            inner_cutoff_deg: None,
        }
    }

    /// The spot cone's cosine, exact at 90 degrees (so the boundary t = 0 is inside), or `None` when
    /// there is no cone (cutoff 180, or not a spot light). A cutoff of 180 with an `inner_cutoff` is
    /// the cone cos = -1, which every direction is inside: the smooth factor needs the cone.
    pub fn cos_cutoff(&self) -> Option<f64> {
        if self.kind != LightKind::Spot {
            None
        } else if self.cutoff_deg == 180.0 {
            self.inner_cutoff_deg.map(|_| -1.0)
        } else if self.cutoff_deg == 90.0 {
            Some(0.0)
        } else {
            Some(self.cutoff_deg.to_radians().cos())
        }
    }

    /// The smooth cone's inner cosine, or `None` without a smooth cone (no `inner_cutoff`, or not a
    /// spot light).
    pub fn cos_inner_cutoff(&self) -> Option<f64> {
        self.cos_cutoff()?;
        self.inner_cutoff_deg.map(|deg| deg.to_radians().cos())
    }

    /// The spot exponent as the equation uses it: 0 without a cone (cutoff 180 gives spot = 1
    /// whatever the exponent; with an `inner_cutoff`, that 1 times the smooth factor).
    pub fn spot_exponent(&self) -> f64 {
        if self.cutoff_deg == 180.0 {
            0.0
        } else {
            self.exponent
        }
    }

    /// The range, for the light types it applies to (point and spot).
    pub fn positional_range(&self) -> Option<f64> {
        self.range.filter(|_| self.kind != LightKind::Directional)
    }
}
