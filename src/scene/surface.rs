//! A scene file's material maps (`[materials.NAME]`'s `*_map` keys, `sampler`, `uv_set`,
//! `uv_transform`, `normal_scale`, `occlusion_strength`, `alpha_cutoff`), checked and resolved to
//! the scene's images. A map whose file is missing is left out with a warning naming the key and
//! the file, as a missing MTL file is; a file that is there but is not a usable PNG or JPEG is an
//! error naming the key.

use std::path::Path;

use glam::DVec2;

use super::check::{num, Check};
use super::schema::{RawFilter, RawMaterial, RawWrapMode};
use super::texture::load::{ImageFail, ImageFiles, SceneImages};
use super::texture::{Filter, MapSlot, MaterialMaps, Sampler, TextureMap, UvTransform, Wrap};
use super::{SurfaceMaterial, Warning};
use crate::Result;

/// Where a material's maps come from and go to: the loader's image files, the scene's image list,
/// and the scene's warnings.
pub(super) struct MapSource<'a> {
    pub files: &'a mut ImageFiles,
    pub images: &'a mut SceneImages,
    pub warnings: &'a mut Vec<Warning>,
}

impl MapSource<'_> {
    /// The scene's index of the image file `path`, or `None` (with a warning) when it is missing.
    /// `key` names the map in messages.
    pub fn image(&mut self, check: &Check, key: &str, path: &Path) -> Result<Option<usize>> {
        match self.files.get(path) {
            Ok(image) => Ok(Some(self.images.add(image))),
            Err(ImageFail::Missing(message)) => {
                self.warnings.push(Warning {
                    path: check.path.to_path_buf(),
                    message: format!("{key}: {message}; the map is left out"),
                });
                Ok(None)
            }
            Err(ImageFail::Bad(message)) => Err(check.error(key, message)),
        }
    }
}

/// The sampler `raw` describes.
pub(super) fn sampler(raw: &super::schema::RawSampler) -> Sampler {
    let wrap = |m: RawWrapMode| match m {
        RawWrapMode::Repeat => Wrap::Repeat,
        RawWrapMode::MirroredRepeat => Wrap::MirroredRepeat,
        RawWrapMode::Clamp => Wrap::ClampToEdge,
    };
    let filter = match raw.filter {
        RawFilter::Linear => Filter::Linear,
        RawFilter::Nearest => Filter::Nearest,
    };
    Sampler {
        wrap_s: wrap(raw.wrap.0[0]),
        wrap_t: wrap(raw.wrap.0[1]),
        mag: filter,
        min: filter,
        mipmap: raw.mipmaps.then_some(filter),
    }
}

/// The surface of scene material `raw` (keys under `key(...)`).
pub(super) fn material_surface(
    check: &Check,
    key: &dyn Fn(&str) -> String,
    raw: &RawMaterial,
    source: &mut MapSource,
) -> Result<SurfaceMaterial> {
    let uv_set = match raw.uv_set {
        s @ (0 | 1) => s as u32,
        s => {
            return Err(check.error(
                key("uv_set"),
                format!("{s} is not a UV set: must be 0 or 1"),
            ))
        }
    };
    let t = &raw.uv_transform;
    let finite2 = |field: &str, v: [f64; 2]| -> Result<DVec2> {
        if v.iter().all(|c| c.is_finite()) {
            Ok(DVec2::from_array(v))
        } else {
            Err(check.error(
                key(field),
                format!("[{}, {}] is not finite", num(v[0]), num(v[1])),
            ))
        }
    };
    let transform = UvTransform {
        offset: finite2("uv_transform.offset", t.offset)?,
        rotation: check.finite(&key("uv_transform.rotation"), t.rotation)?,
        scale: finite2("uv_transform.scale", t.scale)?,
    };
    let sampler = sampler(&raw.sampler);
    let base = check.path.parent().unwrap_or(Path::new(""));
    let mut maps = MaterialMaps {
        normal_scale: check.finite(&key("normal_scale"), raw.normal_scale)?,
        occlusion_strength: check.finite(&key("occlusion_strength"), raw.occlusion_strength)?,
        ..MaterialMaps::default()
    };
    if !(0.0..=1.0).contains(&maps.occlusion_strength) {
        return Err(check.error(
            key("occlusion_strength"),
            format!(
                "{} is out of range: must be in 0..=1",
                num(maps.occlusion_strength)
            ),
        ));
    }
    let named = [
        (MapSlot::Diffuse, &raw.diffuse_map),
        (MapSlot::Specular, &raw.specular_map),
        (MapSlot::Emission, &raw.emission_map),
        (MapSlot::Normal, &raw.normal_map),
        (MapSlot::Occlusion, &raw.occlusion_map),
    ];
    for (slot, file) in named {
        let Some(file) = file else { continue };
        let map_key = key(slot.key());
        if file.is_empty() {
            return Err(check.error(map_key, "must not be empty: give the path of a PNG or JPEG"));
        }
        if let Some(image) = source.image(check, &map_key, &base.join(file))? {
            *maps.get_mut(slot) = Some(TextureMap {
                image,
                sampler,
                uv_set,
                transform,
            });
        }
    }
    let alpha_cutoff = match raw.alpha_cutoff {
        Some(c) => Some(check.non_negative(&key("alpha_cutoff"), c)?),
        None => None,
    };
    Ok(SurfaceMaterial {
        maps,
        alpha_cutoff,
        ..SurfaceMaterial::default()
    })
}
