//! What the GPU receives must be finite after it is rounded to f32, and so must what the shaders
//! make of it (the contract promises output that is never NaN or Inf). Validation checks every
//! value in f64; this checks the validated scene as the upload rounds it:
//!
//! - every colour, coefficient, exponent and the background, rounded to f32, is finite, and a
//!   non-zero attenuation coefficient does not round to zero (which would make `1/attenuation`
//!   infinite where the file says it is finite);
//! - every object's model-view and normal matrix, and every vertex and positional light in eye
//!   space, lie within [`MAX_EYE_COORDINATE`], so the shaders' differences and dot products of eye
//!   positions stay finite in f32;
//! - the brightest value a pixel can take, bounded from above (`base + (k_d + k_s) * sum of each
//!   light's colour times its largest attenuation factor 1/k_c`), stays within f32, light by light
//!   and all together. A light with `k_c = 0` has no largest factor (it grows without bound as a
//!   surface nears the light, as the contract's formula says) and is left out of the sum.
//!
//! Each failure names the key and the value.

use glam::{DMat4, DVec3};

use super::camera::normal_matrix;
use super::check::{num, vec3, Check};
use super::{Light, LightKind, Material, Mesh, Object, Scene};
use crate::Result;

/// The largest eye-space coordinate (of a vertex, a light, a camera-relative transform) the
/// shaders get: two such points differ by at most 2e18 per axis, and the square of that length,
/// 1.2e37, is still finite in f32 (whose largest value is 3.4e38).
pub const MAX_EYE_COORDINATE: f64 = 1e18;

const F32_MAX: f64 = f32::MAX as f64;

/// Whether `v` rounds to a finite f32.
fn finite_f32(v: f64) -> bool {
    (v as f32).is_finite()
}

/// Checks `scene` as the GPU will receive it. `included` is how many of its lights came from the
/// included glTF file (their keys name that file's lights).
pub(super) fn check(check: &Check, scene: &Scene, included: usize) -> Result<()> {
    let light_key = |i: usize| {
        if i < included {
            format!("light {i} of the included file")
        } else {
            format!("lights[{}]", i - included)
        }
    };
    let rounded = |key: &str, v: DVec3| -> Result<()> {
        if v.to_array().iter().all(|&c| finite_f32(c)) {
            Ok(())
        } else {
            Err(check.error(key, overflow(&vec3(v))))
        }
    };
    rounded("image.background", scene.image.background)?;
    rounded("shading.ambient", scene.shading.ambient)?;
    for m in &scene.materials {
        let key = |field: &str| format!("{}.{field}", material_key(m));
        rounded(&key("ambient"), m.ambient)?;
        rounded(&key("diffuse"), m.diffuse)?;
        rounded(&key("specular"), m.specular)?;
        rounded(&key("emission"), m.emission)?;
        rounded(&key("shininess"), DVec3::splat(m.shininess))?;
    }
    let view = scene.camera.view();
    for (i, light) in scene.lights.iter().enumerate() {
        let key = light_key(i);
        rounded(&format!("{key}.color"), light.color)?;
        rounded(&format!("{key}.exponent"), DVec3::splat(light.exponent))?;
        attenuation(check, &format!("{key}.attenuation"), light)?;
        if light.kind != LightKind::Directional {
            let eye = view.transform_point3(light.position);
            if !within(eye) {
                return Err(check.error(format!("{key}.position"), too_far(&vec3(eye))));
            }
        }
    }
    // Each mesh's bounds once, however many objects place it.
    let mesh_bounds: Vec<Option<(DVec3, DVec3)>> =
        scene.meshes.iter().map(|m| bounds(&m.positions)).collect();
    for (i, object) in scene.objects.iter().enumerate() {
        let mesh = &scene.meshes[object.mesh];
        let model_view = view * object.transform;
        transform(check, mesh, mesh_bounds[object.mesh], i, &model_view)?;
    }
    brightest(check, scene, &light_key)
}

/// The scene key of a material: `materials.NAME` for the scene's own, its name (`file:name`) for
/// a file's.
fn material_key(m: &Material) -> String {
    if m.name.contains(':') || m.name == "default" {
        format!("material {:?}", m.name)
    } else {
        format!("materials.{}", m.name)
    }
}

fn overflow(value: &str) -> String {
    format!(
        "{value} is not finite once rounded to f32 for the GPU (largest {:e}): every value must be",
        f32::MAX
    )
}

fn too_far(value: &str) -> String {
    format!(
        "{value} in eye space lies beyond {} of the camera, where the shaders' f32 arithmetic \
         would overflow: move or scale it nearer",
        num(MAX_EYE_COORDINATE)
    )
}

fn within(p: DVec3) -> bool {
    p.is_finite() && p.abs().max_element() <= MAX_EYE_COORDINATE
}

/// `1/(k_c + k_l d + k_q d^2)` stays what the file says: a coefficient that is not zero does not
/// round to zero (or to infinity).
fn attenuation(check: &Check, key: &str, light: &Light) -> Result<()> {
    let k = light.attenuation;
    for (name, v) in [("k_c", k.x), ("k_l", k.y), ("k_q", k.z)] {
        let f = v as f32;
        if !f.is_finite() || (v != 0.0 && f == 0.0) {
            return Err(check.error(
                key,
                format!(
                    "{}: {name} = {} rounds to {f} in f32 for the GPU, so 1/attenuation would \
                     not be the finite value the file gives: every non-zero coefficient must be \
                     within {:e}..={:e}",
                    vec3(k),
                    num(v),
                    f32::MIN_POSITIVE,
                    f32::MAX
                ),
            ));
        }
    }
    Ok(())
}

/// An object's model-view and normal matrix, rounded to f32, and its mesh's bounds in eye space.
fn transform(
    check: &Check,
    mesh: &Mesh,
    bounds: Option<(DVec3, DVec3)>,
    index: usize,
    model_view: &DMat4,
) -> Result<()> {
    let key = || format!("objects ({}, object {index} of the scene)", mesh.name);
    let translation = model_view.w_axis.truncate();
    if !within(translation) {
        return Err(check.error(
            key(),
            format!(
                "its origin {}",
                too_far(&format!("at {}", vec3(translation)))
            ),
        ));
    }
    let normal = normal_matrix(model_view);
    let finite = model_view.to_cols_array().iter().all(|&c| finite_f32(c))
        && normal.to_cols_array().iter().all(|&c| finite_f32(c));
    if !finite {
        return Err(check.error(
            key(),
            "its scale is too small or too large: the transform or its normal matrix (the \
             inverse) is not finite once rounded to f32 for the GPU",
        ));
    }
    let Some((lo, hi)) = bounds else {
        return Ok(());
    };
    for corner in 0..8 {
        let pick = |bit: usize, a: f64, b: f64| if corner & bit == 0 { a } else { b };
        let p = DVec3::new(
            pick(1, lo.x, hi.x),
            pick(2, lo.y, hi.y),
            pick(4, lo.z, hi.z),
        );
        let eye = model_view.transform_point3(p);
        if !within(eye) {
            return Err(check.error(
                key(),
                format!(
                    "a corner of its bounds, {}, {}",
                    vec3(p),
                    too_far(&format!("at {}", vec3(eye)))
                ),
            ));
        }
    }
    Ok(())
}

/// The mesh's axis-aligned bounds, in f64.
fn bounds(positions: &[[f32; 3]]) -> Option<(DVec3, DVec3)> {
    positions.iter().fold(None, |acc, p| {
        let p = glam::Vec3::from_array(*p).as_dvec3();
        Some(match acc {
            None => (p, p),
            Some((lo, hi)) => (lo.min(p), hi.max(p)),
        })
    })
}

/// The bound on a pixel's value, light by light and for all lights together, for the materials
/// the objects draw with.
fn brightest(check: &Check, scene: &Scene, light_key: &dyn Fn(usize) -> String) -> Result<()> {
    // Each light's colour times its largest attenuation factor (1 without attenuation).
    let peaks: Vec<f64> = scene
        .lights
        .iter()
        .map(|l| {
            let k_c = l.attenuation.x;
            let factor = if l.kind == LightKind::Directional {
                1.0
            } else if k_c > 0.0 {
                1.0 / k_c
            } else {
                0.0
            };
            l.color.max_element() * factor
        })
        .collect();
    let used = used_materials(&scene.objects, scene.materials.len());
    let Some(reflect) = used
        .iter()
        .map(|&m| {
            let m = &scene.materials[m];
            m.diffuse.max_element() + m.specular.max_element()
        })
        .reduce(f64::max)
    else {
        return Ok(());
    };
    for (i, &peak) in peaks.iter().enumerate() {
        let light = &scene.lights[i];
        let what = format!(
            "{} with attenuation {}",
            vec3(light.color),
            vec3(light.attenuation)
        );
        let key = format!("{}.color", light_key(i));
        if peak > F32_MAX {
            return Err(check.error(
                key,
                format!(
                    "{what} reaches {peak:e} (colour / k_c) at the light, beyond the f32 range of \
                     the GPU's arithmetic ({:e})",
                    f32::MAX
                ),
            ));
        }
        if peak * reflect > F32_MAX {
            return Err(check.error(
                key,
                format!(
                    "{what} adds up to {:e} to a pixel of the brightest material (k_d + k_s = {}), \
                     beyond the f32 range of the GPU's arithmetic ({:e})",
                    peak * reflect,
                    num(reflect),
                    f32::MAX
                ),
            ));
        }
    }
    let sum: f64 = peaks.iter().sum();
    for &m in &used {
        let mat = &scene.materials[m];
        let base = (mat.ambient * scene.shading.ambient + mat.emission).max_element();
        let total = base + (mat.diffuse.max_element() + mat.specular.max_element()) * sum;
        if total.is_nan() || total > F32_MAX {
            return Err(check.error(
                "lights",
                format!(
                    "the {} lights together can give a pixel of {} a value up to {total:e}, beyond \
                     the f32 range of the GPU's arithmetic ({:e})",
                    scene.lights.len(),
                    material_key(mat),
                    f32::MAX
                ),
            ));
        }
    }
    Ok(())
}

/// The materials some object's part draws with, each once.
fn used_materials(objects: &[Object], count: usize) -> Vec<usize> {
    let mut used = vec![false; count];
    for o in objects {
        for &m in &o.part_materials {
            if let Some(slot) = used.get_mut(m) {
                *slot = true;
            }
        }
    }
    (0..count).filter(|&m| used[m]).collect()
}
