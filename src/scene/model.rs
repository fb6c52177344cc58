//! A model file (`.gltf`, `.glb`, `.obj`) in place of a scene file: what it brings (geometry,
//! materials, and for glTF its lights and cameras), and what illum adds when it brings none — the
//! auto camera that frames the geometry, and the light kit. Pure functions of the loaded
//! meshes; `validate` assembles the scene.
//!
//! - **The auto camera** frames the world-space bounding sphere of all geometry, computed in f64:
//!   its centre is the centre of the axis-aligned box of every vertex under its object's transform,
//!   its radius the largest distance from there to a vertex (1 for geometry that is a single
//!   point). It looks at the centre from azimuth 30° (from +Z towards +X) and elevation 20°, with
//!   +Y up and `fov_y` 45°, from the distance at which the sphere, grown by 5%, is tangent to the
//!   narrower of the vertical and horizontal fields of view: `d = 1.05 r / sin(min(fov_y, fov_x) / 2)`.
//!   `near = d - 1.05 r` and `far = d + 1.05 r`.
//! - **The light kit**, used when the model has no lights: VTK's `vtkLightKit` with its default
//!   placements and ratios, as white directional lights fixed to the camera: a key light (0.75,
//!   elevation 50°, azimuth 10°), a fill light (a third of the key, elevation -75°, azimuth -10°),
//!   two back lights (the key / 3.5 each, elevation 0°, azimuth ±110°) and a head light (a third of
//!   the key, from the eye), with the contract's global ambient (0.2). Elevation is measured up
//!   from the view direction's plane, azimuth from the eye towards the camera's right.
//! - **The background** of a model file is a neutral grey ([`MODEL_BACKGROUND`]), so that nothing
//!   dark is lost against black.

use std::path::Path;

use glam::{DMat4, DVec3};

use super::gltf::{GltfModel, PlacedCamera, Projection};
use super::{Camera, DepthMode, Light, Mesh, Object};
use crate::{Error, Result};

/// The auto camera's full vertical field of view, degrees.
pub const AUTO_FOV_Y_DEG: f64 = 45.0;
/// Azimuth of the auto camera, degrees from +Z towards +X.
pub const AUTO_AZIMUTH_DEG: f64 = 30.0;
/// Elevation of the auto camera above the horizontal plane, degrees.
pub const AUTO_ELEVATION_DEG: f64 = 20.0;
/// The bounding sphere's radius is grown by this factor before it is fitted.
pub const AUTO_MARGIN: f64 = 1.05;

/// A model file's background (linear RGB): a neutral grey, 51 of 255 in rgba8.
pub const MODEL_BACKGROUND: [f64; 3] = [0.2, 0.2, 0.2];

/// The light kit's key light intensity; the others are fractions of it (VTK's ratios).
const KIT_KEY: f64 = 0.75;
/// The light kit (module doc): (intensity, elevation, azimuth in degrees) of each light.
const LIGHT_KIT: [(f64, f64, f64); 5] = [
    (KIT_KEY, 50.0, 10.0),
    (KIT_KEY / 3.0, -75.0, -10.0),
    (KIT_KEY / 3.5, 0.0, 110.0),
    (KIT_KEY / 3.5, 0.0, -110.0),
    (KIT_KEY / 3.0, 0.0, 0.0),
];

/// Options for a model file given in place of a scene (`illum render MODEL`).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ModelOptions {
    /// The image size; `None`: 640 x 480.
    pub size: Option<(u32, u32)>,
    /// MSAA samples; `None`: 1.
    pub samples: Option<u32>,
    /// Which camera draws it.
    pub camera: CameraChoice,
}

/// `--camera`: which of a glTF file's cameras to use, or the auto camera.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub enum CameraChoice {
    /// The file's camera of lowest index placed in the drawn scene, else the auto camera.
    #[default]
    Default,
    /// The auto camera, whatever cameras the file has.
    Auto,
    /// `cameras[i]`.
    Index(usize),
    /// The camera (or, failing that, the camera node) of this name.
    Name(String),
}

impl std::str::FromStr for CameraChoice {
    type Err = std::convert::Infallible;

    /// `auto`, an index, or a name.
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        Ok(match text {
            "auto" => CameraChoice::Auto,
            t => match t.parse::<usize>() {
                Ok(i) => CameraChoice::Index(i),
                Err(_) => CameraChoice::Name(t.to_string()),
            },
        })
    }
}

impl std::fmt::Display for CameraChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CameraChoice::Default => f.write_str("default"),
            CameraChoice::Auto => f.write_str("auto"),
            CameraChoice::Index(i) => write!(f, "{i}"),
            CameraChoice::Name(n) => f.write_str(n),
        }
    }
}

/// True for the extensions of model files: `.gltf`, `.glb`, `.obj` (any case).
pub fn is_model_path(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| {
        ["gltf", "glb", "obj"]
            .iter()
            .any(|m| e.eq_ignore_ascii_case(m))
    })
}

/// True for `.gltf` and `.glb` (any case).
pub(super) fn is_gltf_path(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"))
}

/// The world-space bounding sphere (centre, radius) of `objects`' meshes, in f64; `None` without
/// vertices.
pub fn bounding_sphere(meshes: &[Mesh], objects: &[Object]) -> Option<(DVec3, f64)> {
    let world = || {
        objects.iter().flat_map(move |o| {
            let m: DMat4 = o.transform;
            meshes[o.mesh]
                .positions
                .iter()
                .map(move |p| m.transform_point3(glam::Vec3::from_array(*p).as_dvec3()))
        })
    };
    let (lo, hi) = world().fold(None, |acc: Option<(DVec3, DVec3)>, p| match acc {
        None => Some((p, p)),
        Some((lo, hi)) => Some((lo.min(p), hi.max(p))),
    })?;
    let centre = (lo + hi) * 0.5;
    let radius = world().map(|p| p.distance(centre)).fold(0.0, f64::max);
    Some((centre, radius))
}

/// The auto camera (module doc) for a sphere and an image aspect (width / height).
pub fn auto_camera(centre: DVec3, radius: f64, aspect: f64) -> Camera {
    let r = if radius > 0.0 && radius.is_finite() {
        radius * AUTO_MARGIN
    } else {
        AUTO_MARGIN
    };
    let half_y = (AUTO_FOV_Y_DEG / 2.0).to_radians();
    let half_x = (half_y.tan() * aspect).atan();
    let distance = r / half_y.min(half_x).sin();
    let (az, el) = (
        AUTO_AZIMUTH_DEG.to_radians(),
        AUTO_ELEVATION_DEG.to_radians(),
    );
    let toward_eye = DVec3::new(el.cos() * az.sin(), el.sin(), el.cos() * az.cos());
    Camera {
        eye: centre + toward_eye * distance,
        target: centre,
        up: DVec3::Y,
        fov_y_deg: AUTO_FOV_Y_DEG,
        near: distance - r,
        far: Some(distance + r),
        depth: DepthMode::Reversed,
        depth_explicit: false,
        matrices: None,
    }
}

/// The light kit for `camera` (module doc): key, fill, two back lights and a head light, each a
/// directional light placed relative to the camera.
pub fn light_kit(camera: &Camera) -> Vec<Light> {
    let forward = (camera.target - camera.eye).normalize();
    let right = forward.cross(camera.up).normalize();
    let up = right.cross(forward);
    LIGHT_KIT
        .iter()
        .map(|&(intensity, elevation, azimuth)| {
            let (el, az) = (elevation.to_radians(), azimuth.to_radians());
            // Where the light sits, seen from the target: behind the eye at azimuth 0.
            let toward_light =
                el.cos() * az.sin() * right + el.sin() * up - el.cos() * az.cos() * forward;
            Light::directional(-toward_light.normalize(), DVec3::splat(intensity))
        })
        .collect()
}

fn camera_error(path: &Path, choice: &CameraChoice, message: String) -> Error {
    Error::Model {
        path: path.to_path_buf(),
        at: format!("--camera {choice}"),
        message,
    }
}

/// The glTF camera `choice` picks from `model` (of file `path`), or `None` for the auto camera.
pub(super) fn gltf_camera(
    path: &Path,
    model: &GltfModel,
    choice: &CameraChoice,
) -> Result<Option<Camera>> {
    let placed: Option<&PlacedCamera> = match choice {
        CameraChoice::Auto => return Ok(None),
        CameraChoice::Default => model.cameras.iter().min_by_key(|c| c.index),
        CameraChoice::Index(i) => Some(model.cameras.iter().find(|c| c.index == *i).ok_or_else(
            || camera_error(path, choice, unplaced(model, &format!("cameras[{i}]"))),
        )?),
        CameraChoice::Name(name) => Some(
            model
                .cameras
                .iter()
                .find(|c| c.name.as_deref() == Some(name))
                .ok_or_else(|| {
                    camera_error(
                        path,
                        choice,
                        unplaced(model, &format!("no camera is named {name:?}")),
                    )
                })?,
        ),
    };
    let Some(placed) = placed else {
        return Ok(None);
    };
    match placed.projection {
        Projection::Perspective {
            fov_y_deg,
            near,
            far,
        } => Ok(Some(Camera {
            eye: placed.eye,
            target: placed.eye + placed.forward,
            up: placed.up,
            fov_y_deg,
            near,
            far,
            depth: DepthMode::Reversed,
            depth_explicit: false,
            matrices: None,
        })),
        Projection::Orthographic => Err(Error::Model {
            path: path.to_path_buf(),
            at: format!("cameras[{}]", placed.index),
            message: "an orthographic camera: illum draws perspective projections only \
                      (give --camera auto to frame the model with the auto camera)"
                .into(),
        }),
    }
}

/// What the file offers, for a camera it does not have.
fn unplaced(model: &GltfModel, wanted: &str) -> String {
    if model.cameras.is_empty() {
        return format!("{wanted}: the drawn scene places no camera (use --camera auto)");
    }
    let offered: Vec<String> = model
        .cameras
        .iter()
        .map(|c| match &c.name {
            Some(name) => format!("{} ({name:?})", c.index),
            None => c.index.to_string(),
        })
        .collect();
    format!(
        "{wanted}: not placed in the drawn scene; its cameras are {}, or auto",
        offered.join(", ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_auto_camera_fits_the_sphere_in_both_fields_of_view() {
        for aspect in [0.5, 1.0, 4.0 / 3.0, 3.0] {
            let centre = DVec3::new(1e6, -2.0, 3.0);
            let c = auto_camera(centre, 2.0, aspect);
            let d = c.eye.distance(centre);
            let half_y = 22.5f64.to_radians();
            let half_x = (half_y.tan() * aspect).atan();
            // The grown sphere's angular radius equals the narrower half field of view.
            let angular = (2.0 * AUTO_MARGIN / d).asin();
            assert!((angular - half_y.min(half_x)).abs() < 1e-9, "{aspect}");
            assert!((c.near - (d - 2.1)).abs() < 1e-9);
            assert!((c.far.unwrap_or(0.0) - (d + 2.1)).abs() < 1e-9);
            // Azimuth 30 degrees from +Z towards +X, elevation 20 degrees.
            let v = (c.eye - centre) / d;
            assert!((v.y - 20f64.to_radians().sin()).abs() < 1e-9);
            assert!((v.x.atan2(v.z) - 30f64.to_radians()).abs() < 1e-9);
        }
        assert_eq!(
            auto_camera(DVec3::ZERO, 0.0, 1.0),
            auto_camera(DVec3::ZERO, 1.0, 1.0)
        );
    }

    #[test]
    fn the_light_kit_is_placed_around_the_camera() {
        let camera = auto_camera(DVec3::new(3.0, -1.0, 2.0), 1.0, 1.0);
        let kit = light_kit(&camera);
        let view = camera.view();
        // Eye-space directions the lights travel along.
        let d: Vec<DVec3> = kit
            .iter()
            .map(|l| view.transform_vector3(l.direction))
            .collect();
        for light in &kit {
            assert!((light.direction.length() - 1.0).abs() < 1e-12);
            assert_eq!(light.kind, super::super::LightKind::Directional);
        }
        // The key comes from above and a little to the right, towards the scene (-Z).
        assert!(d[0].y < 0.0 && d[0].x < 0.0 && d[0].z < 0.0, "{}", d[0]);
        assert!((d[0].y + 50f64.to_radians().sin()).abs() < 1e-12);
        // The fill from below, the back lights from behind the model, the head light from the eye.
        assert!(d[1].y > 0.0 && d[1].z < 0.0, "{}", d[1]);
        assert!(d[2].z > 0.0 && d[2].x < 0.0 && d[3].z > 0.0 && d[3].x > 0.0);
        assert!((d[4] - DVec3::NEG_Z).length() < 1e-12, "{}", d[4]);
        // VTK's ratios: key to fill 3, key to back 3.5, key to head 3.
        let c: Vec<f64> = kit.iter().map(|l| l.color.x).collect();
        assert_eq!(c, [0.75, 0.25, 0.75 / 3.5, 0.75 / 3.5, 0.25]);
    }

    #[test]
    fn camera_choices_parse() {
        assert_eq!("auto".parse(), Ok(CameraChoice::Auto));
        assert_eq!("2".parse(), Ok(CameraChoice::Index(2)));
        assert_eq!("Main".parse(), Ok(CameraChoice::Name("Main".into())));
        assert!(is_model_path(Path::new("a/B.GLB")) && !is_model_path(Path::new("a.toml")));
    }
}
