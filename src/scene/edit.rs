//! Checks for scene values changed after loading (an engine's per-frame updates): the same ranges
//! as the scene file's (`validate`), on the typed values, with keys named as in the file
//! (`lights[1].color`). Pure functions.

use std::path::Path;

use glam::{DMat3, DMat4, DVec3};

use super::{Camera, Light, Material, Shading};
use crate::{Error, Result};

struct Check<'a> {
    path: &'a Path,
}

impl Check<'_> {
    fn error(&self, key: &str, message: String) -> Error {
        Error::SceneValue {
            path: self.path.to_path_buf(),
            key: key.to_string(),
            message,
        }
    }

    fn finite(&self, key: &str, v: f64) -> Result<()> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(self.error(key, format!("{v} is not a finite number")))
        }
    }

    fn non_negative(&self, key: &str, v: f64) -> Result<()> {
        self.finite(key, v)?;
        if v >= 0.0 {
            Ok(())
        } else {
            Err(self.error(key, format!("{v} is out of range: must be >= 0")))
        }
    }

    fn finite3(&self, key: &str, v: DVec3) -> Result<()> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(self.error(
                key,
                format!("{v} has a component that is not a finite number"),
            ))
        }
    }

    fn non_negative3(&self, key: &str, v: DVec3) -> Result<()> {
        self.finite3(key, v)?;
        if v.min_element() >= 0.0 {
            Ok(())
        } else {
            Err(self.error(
                key,
                format!("{v} is out of range: every component must be >= 0"),
            ))
        }
    }

    /// A finite non-zero vector, returned normalised.
    fn direction(&self, key: &str, v: DVec3) -> Result<DVec3> {
        self.finite3(key, v)?;
        v.try_normalize().ok_or_else(|| {
            self.error(
                key,
                format!("{v} is out of range: must be a non-zero vector"),
            )
        })
    }
}

/// Light `index` as the scene file would accept it; its direction is returned normalised.
pub(crate) fn light(path: &Path, index: usize, light: &Light) -> Result<Light> {
    let check = Check { path };
    let key = |field: &str| format!("lights[{index}].{field}");
    check.non_negative3(&key("color"), light.color)?;
    check.finite3(&key("position"), light.position)?;
    // Checked whatever the type, as in the file.
    let direction = check.direction(&key("direction"), light.direction)?;
    check.non_negative3(&key("attenuation"), light.attenuation)?;
    if light.attenuation == DVec3::ZERO {
        return Err(check.error(
            &key("attenuation"),
            "[0, 0, 0] is out of range: at least one of k_c, k_l, k_q must be > 0".to_string(),
        ));
    }
    let cutoff = light.cutoff_deg;
    if !(cutoff == 180.0 || (0.0..=90.0).contains(&cutoff)) {
        return Err(check.error(
            &key("cutoff"),
            format!("{cutoff} is out of range: must be in 0..=90 or exactly 180"),
        ));
    }
    check.non_negative(&key("exponent"), light.exponent)?;
    if let Some(range) = light.range {
        if !(range.is_finite() && range > 0.0) {
            return Err(check.error(
                &key("range"),
                format!("{range} is out of range: must be a finite number > 0"),
            ));
        }
    }
    if let Some(inner) = light.inner_cutoff_deg {
        if !(inner.is_finite() && inner >= 0.0 && inner < cutoff) {
            return Err(check.error(
                &key("inner_cutoff"),
                format!(
                    "{inner} is out of range: must be in 0 <= inner_cutoff < cutoff ({cutoff})"
                ),
            ));
        }
    }
    Ok(Light {
        direction,
        ..light.clone()
    })
}

/// Material `index` (into `Scene::materials`).
pub(crate) fn material(path: &Path, index: usize, material: &Material) -> Result<()> {
    let check = Check { path };
    let key = |field: &str| format!("materials[{index}].{field}");
    check.non_negative3(&key("ambient"), material.ambient)?;
    check.non_negative3(&key("diffuse"), material.diffuse)?;
    check.non_negative3(&key("specular"), material.specular)?;
    check.non_negative(&key("shininess"), material.shininess)?;
    check.non_negative3(&key("emission"), material.emission)
}

/// The model matrix of object `index`: finite and invertible in f64.
pub(crate) fn transform(path: &Path, index: usize, transform: &DMat4) -> Result<()> {
    let check = Check { path };
    let key = format!("objects[{index}].transform");
    if !transform.is_finite() {
        return Err(check.error(
            &key,
            "has an element that is not a finite number".to_string(),
        ));
    }
    let determinant = DMat3::from_mat4(*transform).determinant();
    if determinant == 0.0 || !DMat3::from_mat4(*transform).inverse().is_finite() {
        return Err(check.error(
            &key,
            format!("is singular (determinant {determinant}): the normal matrix needs its inverse"),
        ));
    }
    Ok(())
}

/// The camera, as `[camera]` would accept it; `up` is returned normalised.
pub(crate) fn camera(path: &Path, camera: &Camera) -> Result<Camera> {
    let check = Check { path };
    check.finite3("camera.eye", camera.eye)?;
    check.finite3("camera.target", camera.target)?;
    let forward = check.direction("camera.target", camera.target - camera.eye)?;
    let up = check.direction("camera.up", camera.up)?;
    if forward.cross(up).length() < 1e-9 {
        return Err(check.error(
            "camera.up",
            format!("{up} is out of range: must not be parallel to the view direction"),
        ));
    }
    let fov = camera.fov_y_deg;
    if !(fov.is_finite() && fov > 0.0 && fov < 180.0) {
        return Err(check.error(
            "camera.fov_y",
            format!("{fov} is out of range: must be in 0 < fov_y < 180 (degrees)"),
        ));
    }
    let near = camera.near;
    if !(near.is_finite() && near > 0.0) {
        return Err(check.error(
            "camera.near",
            format!("{near} is out of range: must be > 0"),
        ));
    }
    if let Some(far) = camera.far {
        if !(far.is_finite() && far > near) {
            return Err(check.error(
                "camera.far",
                format!("{far} is out of range: must be > camera.near ({near})"),
            ));
        }
    }
    if let Some(matrices) = &camera.matrices {
        matrices_in_range(&check, matrices)?;
    }
    Ok(Camera {
        up,
        ..camera.clone()
    })
}

/// A host's matrices: finite, a rigid view (lighting is in eye space, which must keep the world's
/// lengths and angles), and a perspective projection centred on the eye (clip w = -s·z, s > 0)
/// that is invertible.
fn matrices_in_range(check: &Check, matrices: &super::CameraMatrices) -> Result<()> {
    let (view, projection) = (&matrices.view, &matrices.projection);
    if !view.is_finite() {
        return Err(check.error("camera.matrices.view", "is not finite".to_string()));
    }
    if !projection.is_finite() {
        return Err(check.error("camera.matrices.projection", "is not finite".to_string()));
    }
    let rotation = DMat3::from_mat4(*view);
    let drift = (rotation.transpose() * rotation - DMat3::IDENTITY)
        .to_cols_array()
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let last_row = view.row(3);
    if drift > 1e-6 || rotation.determinant() < 0.0 || last_row != glam::DVec4::W {
        return Err(check.error(
            "camera.matrices.view",
            format!(
                "is not rigid (rotation drift {drift:.1e}, allowed 1e-6; determinant {:.6}; last \
                 row {last_row}): lighting is evaluated in eye space, so the view may only rotate \
                 and translate",
                rotation.determinant()
            ),
        ));
    }
    let w_row = projection.row(3);
    let determinant = projection.determinant();
    if w_row.x != 0.0 || w_row.y != 0.0 || w_row.w != 0.0 || w_row.z >= 0.0 {
        return Err(check.error(
            "camera.matrices.projection",
            format!(
                "has clip w row {w_row}: it must be (0, 0, -s, 0) with s > 0, a perspective \
                 projection centred on the eye"
            ),
        ));
    }
    if !(determinant.is_finite() && determinant.abs() > 1e-300) {
        return Err(check.error(
            "camera.matrices.projection",
            format!("is not invertible (determinant {determinant:e})"),
        ));
    }
    Ok(())
}

/// The `[shading]` settings.
pub(crate) fn shading(path: &Path, shading: &Shading) -> Result<()> {
    Check { path }.non_negative3("shading.ambient", shading.ambient)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sun(direction: DVec3) -> Light {
        Light::directional(direction, DVec3::ONE)
    }

    #[test]
    fn a_light_with_a_nan_colour_is_refused_by_key() {
        let mut nan = sun(DVec3::NEG_Z);
        nan.color.x = f64::NAN;
        let error = light(Path::new("s.toml"), 2, &nan).unwrap_err().to_string();
        assert!(error.contains("lights[2].color"), "{error}");
    }

    #[test]
    fn a_light_direction_is_normalised_and_zero_is_refused() {
        let mut long = sun(DVec3::new(0.0, 0.0, -3.0));
        let checked = light(Path::new("s.toml"), 0, &long).unwrap();
        assert_eq!(checked.direction, DVec3::NEG_Z);
        long.direction = DVec3::ZERO;
        let error = light(Path::new("s.toml"), 0, &long)
            .unwrap_err()
            .to_string();
        assert!(error.contains("lights[0].direction"), "{error}");
    }

    #[test]
    fn a_singular_transform_and_a_negative_shininess_are_refused() {
        let flat = DMat4::from_scale(DVec3::new(1.0, 0.0, 1.0));
        assert!(transform(Path::new("s.toml"), 1, &flat).is_err());
        assert!(transform(Path::new("s.toml"), 1, &DMat4::IDENTITY).is_ok());
        let mut shiny = Material::opengl_default("shiny");
        shiny.shininess = -1.0;
        let error = material(Path::new("s.toml"), 3, &shiny)
            .unwrap_err()
            .to_string();
        assert!(error.contains("materials[3].shininess"), "{error}");
    }
}
