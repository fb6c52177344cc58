//! Turns the raw scene file into a validated [`Scene`]: every number finite and in the contract's range,
//! vectors that must be directions non-zero (and normalised), camera and object transforms usable, every
//! material and mesh reference resolved, and the scene within illum's fixed limits.
//!
//! Every failure is an [`Error::SceneValue`] naming the key as a path (`lights[2].cutoff`,
//! `materials.gold.shininess`) and stating the value and what is allowed, so the user can fix the file
//! without reading the documentation first. Validation stops at the first error, in file order.
//!
//! Meshes and materials are resolved by `resolve`. A model file given in place of a scene (`model`)
//! is validated here too, as a scene that includes it: with the file's camera or the auto camera,
//! and the light kit when it has no lights.

use std::path::Path;

use glam::DVec3;

use super::check::{num, unit, vec3, Check};
use super::limits::MAX_LIGHTS;
use super::model::{self, CameraChoice, ModelOptions};
use super::resolve::{self, MeshFiles};
use super::schema::{
    RawCamera, RawCulling, RawDepth, RawFormat, RawImage, RawLight, RawLightKind, RawMaterial,
    RawModel, RawRate, RawScene, RawShading,
};
use super::surface::{self, MapSource};
use super::texture::load::SceneImages;
use super::{budget, finite};
use super::{
    Camera, Culling, DepthMode, ImageSettings, Light, LightKind, Material, OutputFormat, Scene,
    Shading, ShadingModel, ShadingRate,
};
use crate::{Error, Result};

/// Below this sine of the angle between `camera.up` and the view direction, the camera's orientation
/// is numerically meaningless (the look-at basis would be built from a near-zero cross product).
const MIN_UP_SINE: f64 = 1e-6;

/// What a scene is validated as: a scene file, or a model file given in its place.
#[derive(Debug, Clone, Copy)]
pub(super) enum Source<'a> {
    /// A scene file (`.toml`, `.json`).
    SceneFile,
    /// A model file with its options: the raw scene includes it (glTF) or draws it (OBJ).
    Model(&'a ModelOptions),
}

pub(super) fn validate(
    raw: RawScene,
    path: &Path,
    files: &mut MeshFiles,
    source: Source,
) -> Result<Scene> {
    let check = Check {
        path,
        model: matches!(source, Source::Model(_)),
    };
    let image = image(&check, &raw.image)?;
    let shading = shading(&check, &raw.shading)?;
    if image.outputs.aovs.contains(super::Aov::Uv) && shading.rate == ShadingRate::Vertex {
        return Err(check.error(
            "image.outputs",
            "\"uv\" needs shading.rate = \"fragment\": per-vertex shading draws no UVs",
        ));
    }
    let culling = culling(&check, &raw.culling)?;
    let mut images = SceneImages::default();
    let mut warnings = Vec::new();
    let mut materials = Vec::with_capacity(raw.materials.len());
    for (name, m) in &raw.materials {
        let mut maps = MapSource {
            files: &mut files.images,
            images: &mut images,
            warnings: &mut warnings,
        };
        materials.push(material(&check, name, m, &mut maps)?);
    }
    if raw.lights.len() > MAX_LIGHTS {
        return Err(too_many_lights(&check, raw.lights.len()));
    }
    let own_lights = raw
        .lights
        .iter()
        .enumerate()
        .map(|(i, l)| light(&check, i, l))
        .collect::<Result<Vec<_>>>()?;
    let include = match &raw.include {
        Some(name) if model::is_gltf_path(Path::new(name)) => {
            Some(resolve::scene_relative(&check, name))
        }
        Some(name) => {
            return Err(check.error(
                "include",
                format!("{name:?} is not a glTF file: include takes a .gltf or .glb file"),
            ))
        }
        None => None,
    };
    let resolved = resolve::objects(
        &check,
        include.as_deref(),
        &raw.objects,
        &raw.materials,
        &mut materials,
        &mut images,
        files,
    )?;
    let triangles = budget::drawn_triangles(&resolved.meshes, &resolved.objects);
    let max_triangles = files.budgets.max_triangles;
    if triangles > max_triangles {
        return Err(check.error(
            if include.is_some() && raw.objects.is_empty() {
                "include"
            } else {
                "objects"
            },
            format!(
                "{triangles} triangles drawn per frame ({} objects, each mesh counted once per \
                 placement) exceed the budget of {max_triangles} (--max-triangles raises it)",
                resolved.objects.len()
            ),
        ));
    }
    warnings.extend(resolved.warnings.iter().cloned());
    let included = match &include {
        Some(path) => Some((path, files.gltf(path)?)),
        None => None,
    };
    // The included file's lights first, then the file's own.
    let mut lights: Vec<Light> = included
        .as_ref()
        .map(|(_, m)| m.lights.clone())
        .unwrap_or_default();
    lights.extend(own_lights);
    if lights.len() > MAX_LIGHTS {
        return Err(too_many_lights(&check, lights.len()));
    }
    let choice = match source {
        Source::Model(options) => options.camera.clone(),
        Source::SceneFile => CameraChoice::Default,
    };
    let camera = match (&raw.camera, &included) {
        (Some(raw_camera), _) => camera(&check, raw_camera)?,
        (None, Some((path, gltf))) => match model::gltf_camera(path, gltf, &choice)? {
            Some(camera) => camera,
            None => auto_camera(&check, &resolved, &image)?,
        },
        (None, None) if check.model => {
            if !matches!(choice, CameraChoice::Default | CameraChoice::Auto) {
                return Err(Error::Model {
                    path: path.to_path_buf(),
                    at: format!("--camera {choice}"),
                    message: "an OBJ file has no cameras: use --camera auto".into(),
                });
            }
            auto_camera(&check, &resolved, &image)?
        }
        (None, None) => camera(&check, &RawCamera::default())?,
    };
    if check.model && lights.is_empty() {
        lights.extend(model::light_kit(&camera));
    }
    surface_warnings(path, &shading, &materials, &mut warnings);
    let from_include = included.as_ref().map_or(0, |(_, m)| m.lights.len());
    let scene = Scene {
        source: path.to_path_buf(),
        image,
        camera,
        shading,
        culling,
        materials,
        meshes: resolved.meshes,
        images: images.images,
        objects: resolved.objects,
        lights,
        warnings,
    };
    finite::check(&check, &scene, from_include)?;
    Ok(scene)
}

/// What the maps of `materials` cannot do here: per-vertex shading samples nothing, and a pass
/// interpolates two UV channels per material.
fn surface_warnings(
    path: &Path,
    shading: &Shading,
    materials: &[Material],
    warnings: &mut Vec<super::Warning>,
) {
    let mut warn = |message: String| {
        warnings.push(super::Warning {
            path: path.to_path_buf(),
            message,
        })
    };
    let mapped = materials.iter().filter(|m| !m.surface.maps.is_empty());
    if shading.rate == ShadingRate::Vertex {
        if let Some(first) = mapped.clone().next() {
            warn(format!(
                "shading.rate = \"vertex\" evaluates the equation at the vertices, where there are \
                 no texels: the texture maps are left out (the first material with maps: {:?})",
                first.name
            ));
        }
    }
    for material in mapped {
        if let Some(slot) = material.surface.maps.uv_channels().unmatched {
            warn(format!(
                "material {:?}: its {} reads a third combination of UV set and transform (a pass \
                 interpolates two per material): it reads the first map's",
                material.name,
                slot.key()
            ));
        }
    }
}

fn too_many_lights(check: &Check, count: usize) -> Error {
    check.error(
        "lights",
        format!("{count} lights exceed the limit: a scene may have at most {MAX_LIGHTS}"),
    )
}

/// The auto camera framing every object, for the image's aspect.
fn auto_camera(
    check: &Check,
    resolved: &resolve::Resolved,
    image: &ImageSettings,
) -> Result<Camera> {
    let aspect = f64::from(image.width) / f64::from(image.height);
    match model::bounding_sphere(&resolved.meshes, &resolved.objects) {
        Some((centre, radius)) if centre.is_finite() && radius.is_finite() => {
            let camera = model::auto_camera(centre, radius, aspect);
            // The far side of the sphere, in eye space, is the camera's far plane.
            let reach = camera.far.unwrap_or(f64::INFINITY);
            if reach.is_nan() || reach > finite::MAX_EYE_COORDINATE {
                return Err(check.error(
                    "camera",
                    format!(
                        "the geometry's bounding sphere (radius {}) is too large for the auto \
                         camera: framing it puts its far side {} from the camera, beyond the {} \
                         the shaders' f32 arithmetic allows in eye space",
                        num(radius),
                        num(reach),
                        num(finite::MAX_EYE_COORDINATE)
                    ),
                ));
            }
            Ok(camera)
        }
        _ => Err(check.error(
            "camera",
            "the auto camera cannot frame the geometry: its bounds are empty or not finite",
        )),
    }
}

fn image(check: &Check, raw: &RawImage) -> Result<ImageSettings> {
    let samples = match raw.samples {
        s @ (1 | 2 | 4 | 8) => s as u32,
        s => {
            return Err(check.error(
                "image.samples",
                format!("{s} is not a supported sample count: must be 1, 2, 4 or 8"),
            ))
        }
    };
    Ok(ImageSettings {
        width: check.image_size("image.width", raw.width)?,
        height: check.image_size("image.height", raw.height)?,
        format: raw.format.map(|f| match f {
            RawFormat::Rgba8 => OutputFormat::Rgba8,
            RawFormat::Srgb8 => OutputFormat::Srgb8,
            RawFormat::Rgba32f => OutputFormat::Rgba32f,
        }),
        samples,
        background: check.non_negative3("image.background", raw.background)?,
        outputs: super::outputs::validate(check, raw)?,
    })
}

fn camera(check: &Check, raw: &RawCamera) -> Result<Camera> {
    let eye = check.finite3("camera.eye", raw.eye)?;
    let target = check.finite3("camera.target", raw.target)?;
    let up = check.finite3("camera.up", raw.up)?;
    let fov_y_deg = check.finite("camera.fov_y", raw.fov_y)?;
    if !(fov_y_deg > 0.0 && fov_y_deg < 180.0) {
        return Err(check.error(
            "camera.fov_y",
            format!(
                "{} is out of range: must be in 0 < fov_y < 180 (degrees)",
                num(fov_y_deg)
            ),
        ));
    }
    let near = check.finite("camera.near", raw.near)?;
    if near <= 0.0 {
        return Err(check.error(
            "camera.near",
            format!("{} is out of range: must be > 0", num(near)),
        ));
    }
    let far = match raw.far {
        None => None,
        Some(far) if check.finite("camera.far", far)? > near => Some(far),
        Some(far) => {
            return Err(check.error(
                "camera.far",
                format!(
                    "{} is out of range: must be > camera.near ({})",
                    num(far),
                    num(near)
                ),
            ))
        }
    };

    let view = target - eye;
    if !view.is_finite() {
        return Err(check.error(
            "camera.target",
            format!(
                "{} is too far from camera.eye {} to form a view direction",
                vec3(target),
                vec3(eye)
            ),
        ));
    }
    let Some(forward) = unit(view) else {
        return Err(check.error(
            "camera.target",
            format!(
                "{} equals camera.eye: the camera needs a view direction (target - eye != 0)",
                vec3(target)
            ),
        ));
    };
    let Some(up_unit) = unit(up) else {
        return Err(check.error(
            "camera.up",
            format!("{} is out of range: must be a non-zero vector", vec3(up)),
        ));
    };
    if forward.cross(up_unit).length() < MIN_UP_SINE {
        return Err(check.error(
            "camera.up",
            format!(
                "{} is parallel to the view direction (target - eye = {}): the camera's roll would be undefined",
                vec3(up),
                vec3(view)
            ),
        ));
    }
    let depth = match raw.depth {
        None | Some(RawDepth::Reversed) => DepthMode::Reversed,
        Some(RawDepth::Standard) => DepthMode::Standard,
    };
    Ok(Camera {
        eye,
        target,
        up: up_unit,
        fov_y_deg,
        near,
        far,
        depth,
        depth_explicit: raw.depth.is_some(),
        matrices: None,
    })
}

fn shading(check: &Check, raw: &RawShading) -> Result<Shading> {
    Ok(Shading {
        model: match raw.model {
            RawModel::BlinnPhong => ShadingModel::BlinnPhong,
            RawModel::Phong => ShadingModel::Phong,
            RawModel::Lambert => ShadingModel::Lambert,
        },
        rate: match raw.rate {
            RawRate::Fragment => ShadingRate::Fragment,
            RawRate::Vertex => ShadingRate::Vertex,
        },
        ambient: check.non_negative3("shading.ambient", raw.ambient)?,
        local_viewer: raw.local_viewer,
    })
}

fn culling(check: &Check, raw: &RawCulling) -> Result<Culling> {
    let epsilon = match raw.epsilon {
        Some(e) if !(e.is_finite() && e >= 0.0) => {
            return Err(check.error(
                "culling.epsilon",
                format!(
                "{e} is not a finite number >= 0 (linear output units; 0 culls only exact zeros)"
            ),
            ))
        }
        e => e,
    };
    let min_lights = usize::try_from(raw.min_lights).map_err(|_| {
        check.error(
            "culling.min_lights",
            format!("{} is not a count >= 0", raw.min_lights),
        )
    })?;
    Ok(Culling {
        enabled: raw.enabled,
        epsilon,
        min_lights,
    })
}

/// `materials.NAME`, quoted as TOML would need it when the name is not a bare key.
fn material_key(name: &str) -> String {
    let bare = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if bare {
        format!("materials.{name}")
    } else {
        format!("materials.{name:?}")
    }
}

fn material(
    check: &Check,
    name: &str,
    raw: &RawMaterial,
    maps: &mut MapSource,
) -> Result<Material> {
    let key = |field: &str| format!("{}.{field}", material_key(name));
    Ok(Material {
        name: name.to_string(),
        ambient: check.non_negative3(&key("ambient"), raw.ambient)?,
        diffuse: check.non_negative3(&key("diffuse"), raw.diffuse)?,
        specular: check.non_negative3(&key("specular"), raw.specular)?,
        shininess: check.non_negative(&key("shininess"), raw.shininess)?,
        emission: check.non_negative3(&key("emission"), raw.emission)?,
        surface: surface::material_surface(check, &key, raw, maps)?,
    })
}

fn light(check: &Check, i: usize, raw: &RawLight) -> Result<Light> {
    let key = |field: &str| format!("lights[{i}].{field}");
    // Every key is checked whatever the type, so a value that is wrong stays an error even where this
    // light type ignores it.
    let attenuation = check.non_negative3(&key("attenuation"), raw.attenuation)?;
    if attenuation == DVec3::ZERO {
        return Err(check.error(
            key("attenuation"),
            "[0, 0, 0] is out of range: at least one of k_c, k_l, k_q must be > 0",
        ));
    }
    let cutoff_deg = check.finite(&key("cutoff"), raw.cutoff)?;
    if !((0.0..=90.0).contains(&cutoff_deg) || cutoff_deg == 180.0) {
        return Err(check.error(
            key("cutoff"),
            format!(
                "{} is out of range: must be in 0..=90 or exactly 180",
                num(cutoff_deg)
            ),
        ));
    }
    let range = match raw.range {
        None => None,
        Some(r) if check.finite(&key("range"), r)? > 0.0 => Some(r),
        Some(r) => {
            return Err(check.error(
                key("range"),
                format!(
                    "{} is out of range: must be > 0 (omit it for an unbounded light)",
                    num(r)
                ),
            ))
        }
    };
    let inner_cutoff_deg = match raw.inner_cutoff {
        None => None,
        Some(inner) => Some(inner_cutoff(check, i, inner, cutoff_deg)?),
    };
    Ok(Light {
        kind: match raw.kind {
            RawLightKind::Directional => LightKind::Directional,
            RawLightKind::Point => LightKind::Point,
            RawLightKind::Spot => LightKind::Spot,
        },
        color: check.non_negative3(&key("color"), raw.color)?,
        direction: check.direction(&key("direction"), raw.direction)?,
        position: check.finite3(&key("position"), raw.position)?,
        attenuation,
        cutoff_deg,
        exponent: check.non_negative(&key("exponent"), raw.exponent)?,
        range,
        inner_cutoff_deg,
    })
}

/// `lights[i].inner_cutoff`: degrees, `0 <= inner < cutoff`.
fn inner_cutoff(check: &Check, i: usize, inner: f64, cutoff_deg: f64) -> Result<f64> {
    let key = format!("lights[{i}].inner_cutoff");
    let inner = check.finite(&key, inner)?;
    if !(inner >= 0.0 && inner < cutoff_deg) {
        return Err(check.error(
            key,
            format!(
                "{} is out of range: must be in 0 <= inner_cutoff < cutoff ({})",
                num(inner),
                num(cutoff_deg)
            ),
        ));
    }
    Ok(inner)
}
