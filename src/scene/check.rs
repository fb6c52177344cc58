//! The checks every part of a scene shares: [`Check`] (the error context, the scene file, and the
//! value checks that name the key and the allowed range), the number formatting of those messages,
//! and the object transform (composed in f64 and checked to be invertible). Used by `validate`
//! (every section) and `resolve` (objects and their meshes).

use std::path::Path;

use glam::{DMat4, DVec3};

use super::limits::MAX_IMAGE_SIZE;
use super::schema::{RawObject, RawScale};
use crate::{Error, Result};

/// The error context: the scene file, and the checks that every section shares.
pub(super) struct Check<'a> {
    pub path: &'a Path,
    /// A model file in place of a scene file: errors of the model file itself are not wrapped.
    pub model: bool,
}

impl Check<'_> {
    pub fn error(&self, key: impl Into<String>, message: impl Into<String>) -> Error {
        Error::SceneValue {
            path: self.path.to_path_buf(),
            key: key.into(),
            message: message.into(),
        }
    }

    /// An error loading a file the scene names at `key`: under the scene's key for a scene file,
    /// as it is for a model file in place of a scene.
    pub fn file_error(&self, key: &str, error: Error) -> Error {
        if self.model {
            error
        } else {
            self.error(key, error.to_string())
        }
    }

    pub(super) fn finite(&self, key: &str, v: f64) -> Result<f64> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.error(key, format!("{} is not a finite number", num(v))))
        }
    }

    pub(super) fn finite3(&self, key: &str, v: [f64; 3]) -> Result<DVec3> {
        let v = DVec3::from_array(v);
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.error(
                key,
                format!(
                    "{} is not finite: every component must be a finite number",
                    vec3(v)
                ),
            ))
        }
    }

    pub(super) fn non_negative(&self, key: &str, v: f64) -> Result<f64> {
        if self.finite(key, v)? >= 0.0 {
            Ok(v)
        } else {
            Err(self.error(key, format!("{} is out of range: must be >= 0", num(v))))
        }
    }

    /// Colours and attenuation factors: finite, every component >= 0.
    pub(super) fn non_negative3(&self, key: &str, v: [f64; 3]) -> Result<DVec3> {
        let v = self.finite3(key, v)?;
        if v.min_element() >= 0.0 {
            Ok(v)
        } else {
            Err(self.error(
                key,
                format!("{} is out of range: every component must be >= 0", vec3(v)),
            ))
        }
    }

    /// A direction: finite and non-zero, returned as a unit vector.
    pub(super) fn direction(&self, key: &str, v: [f64; 3]) -> Result<DVec3> {
        let v = self.finite3(key, v)?;
        unit(v).ok_or_else(|| {
            self.error(
                key,
                format!("{} is out of range: must be a non-zero vector", vec3(v)),
            )
        })
    }

    /// An integer in `1..=MAX_IMAGE_SIZE`.
    pub(super) fn image_size(&self, key: &str, v: i64) -> Result<u32> {
        u32::try_from(v)
            .ok()
            .filter(|s| (1..=MAX_IMAGE_SIZE).contains(s))
            .ok_or_else(|| {
                self.error(
                    key,
                    format!("{v} is out of range: must be in 1..={MAX_IMAGE_SIZE}"),
                )
            })
    }
}

/// The unit vector along a finite `v`, normalised in f64 after dividing by the largest component so that
/// neither huge nor tiny (subnormal) vectors overflow or underflow; `None` for the zero vector.
pub(super) fn unit(v: DVec3) -> Option<DVec3> {
    let largest = v.abs().max_element();
    (largest > 0.0).then(|| (v / largest).normalize())
}

/// A number as a user would write it: `120`, `0.1`, `1e300`, `NaN`.
pub(super) fn num(v: f64) -> String {
    if v.is_finite() && v != 0.0 && !(1e-5..1e16).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

pub(super) fn vec3(v: DVec3) -> String {
    format!("[{}, {}, {}]", num(v.x), num(v.y), num(v.z))
}

/// M = T * Rz * Ry * Rx * S (angles in degrees), composed in f64, and checked to be invertible.
pub(super) fn transform(check: &Check, i: usize, raw: &RawObject) -> Result<DMat4> {
    let placement = (raw.translate, raw.rotate, raw.scale);
    placed(check, &format!("objects[{i}]"), placement)
}

/// The transform `T * Rz * Ry * Rx * S` of a placement (translate, rotate in degrees, scale) whose
/// keys are under `at` (an object, or one of its instances), checked to be invertible in f64.
pub(super) fn placed(
    check: &Check,
    at: &str,
    (translate, rotate, scale): ([f64; 3], [f64; 3], RawScale),
) -> Result<DMat4> {
    let translate = check.finite3(&format!("{at}.translate"), translate)?;
    let rotate = check.finite3(&format!("{at}.rotate"), rotate)?;
    let scale_key = format!("{at}.scale");
    let raw_scale = scale;
    let written = match raw_scale {
        RawScale::Uniform(s) => num(s),
        RawScale::PerAxis(xyz) => vec3(DVec3::from_array(xyz)),
    };
    let scale = DVec3::from_array(raw_scale.per_axis());
    if !scale.is_finite() {
        return Err(check.error(
            &scale_key,
            format!("{written} is not finite: the scale must be finite"),
        ));
    }
    if scale.cmpeq(DVec3::ZERO).any() {
        return Err(check.error(
            &scale_key,
            format!("{written} is out of range: a zero scale makes the transform singular (not invertible)"),
        ));
    }
    let r = rotate * (std::f64::consts::PI / 180.0);
    let m = DMat4::from_translation(translate)
        * DMat4::from_rotation_z(r.z)
        * DMat4::from_rotation_y(r.y)
        * DMat4::from_rotation_x(r.x)
        * DMat4::from_scale(scale);
    // Non-zero scales can still be too small or large for the matrix (or its inverse, the normal
    // matrix) to be represented: 1e-120 cubed is subnormal, 1e120 cubed overflows.
    let det = m.determinant();
    if !det.is_normal() || !m.inverse().is_finite() {
        return Err(check.error(
            &scale_key,
            format!(
                "{written} is out of range: the transform's determinant {} cannot be inverted in f64",
                num(det)
            ),
        ));
    }
    Ok(m)
}
