//! glTF metallic-roughness materials as OpenGL materials (the mapping `docs/scene-format.md`
//! states), with their maps (base colour, metallic-roughness, normal, occlusion, emissive), alpha
//! (MASK discards; BLEND is drawn opaque, with a warning) and KHR_materials_unlit. The constant
//! mapping below is the whole material where nothing varies over the surface; where a map or a
//! vertex colour does, the lit pass evaluates the same mapping per fragment.
//!
//! - `k_d = baseColor.rgb (1 - metallic)`
//! - `F0 = min(0.04 specularColorFactor, 1) specularFactor` (KHR_materials_specular; without it
//!   F0 = 0.04)
//! - `k_s = mix(F0, baseColor.rgb, metallic)`
//! - `s = clamp(2 / r^4 - 2, 1, 2048)`, `r = roughnessFactor` (the Blinn-Phong exponent whose
//!   lobe matches a GGX lobe of roughness r)
//! - `emission = emissiveFactor * emissiveStrength` (KHR_materials_emissive_strength)
//! - `k_a = min(k_d + k_s, 1)`: under a uniform ambient light a surface reflects its albedo, so a
//!   metal's ambient is its base colour (with `k_a = k_d` a full metal is black outside its
//!   highlight)

use glam::DVec3;

#[cfg(feature = "gltf")]
use super::Fail;
use crate::scene::Material;

/// The factors of a metallic-roughness material that the mapping reads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PbrFactors {
    /// `pbrMetallicRoughness.baseColorFactor` (rgb; alpha is ignored).
    pub base_color: DVec3,
    /// `pbrMetallicRoughness.metallicFactor`.
    pub metallic: f64,
    /// `pbrMetallicRoughness.roughnessFactor`.
    pub roughness: f64,
    /// KHR_materials_specular `specularFactor` (1 without the extension).
    pub specular: f64,
    /// KHR_materials_specular `specularColorFactor` ([1, 1, 1] without the extension).
    pub specular_color: DVec3,
    /// `emissiveFactor`.
    pub emissive: DVec3,
    /// KHR_materials_emissive_strength `emissiveStrength` (1 without the extension).
    pub emissive_strength: f64,
}

/// Shininess limits of the roughness mapping: r = 1 gives 0, raised to 1; r -> 0 gives infinity.
const MIN_SHININESS: f64 = 1.0;
const MAX_SHININESS: f64 = 2048.0;

impl PbrFactors {
    /// The dielectric reflectance `F0 = min(0.04 specularColorFactor, 1) specularFactor`.
    pub fn f0(&self) -> DVec3 {
        (0.04 * self.specular_color).min(DVec3::ONE) * self.specular
    }
}

/// The Blinn-Phong material of `factors` (the module doc's mapping), named `name`.
pub fn blinn_phong(name: &str, f: &PbrFactors) -> Material {
    let diffuse = f.base_color * (1.0 - f.metallic);
    let f0 = f.f0();
    let specular = f0.lerp(f.base_color, f.metallic);
    let r2 = f.roughness * f.roughness;
    let shininess = (2.0 / (r2 * r2) - 2.0).clamp(MIN_SHININESS, MAX_SHININESS);
    Material {
        name: name.to_string(),
        ambient: (diffuse + specular).min(DVec3::ONE),
        diffuse,
        specular,
        shininess,
        emission: f.emissive * f.emissive_strength,
        surface: crate::scene::SurfaceMaterial::default(),
    }
}

/// Every material of the document, mapped, with its maps (reading `images`, the file's images by
/// index), and the warnings about what was left out.
#[cfg(feature = "gltf")]
pub(super) fn convert(
    document: &gltf::Document,
    file_name: &str,
    images: &[Option<crate::scene::texture::TextureImage>],
    warnings: &mut Vec<String>,
) -> Result<Vec<Material>, Fail> {
    use super::textures::map;
    use crate::scene::{MaterialKind, SurfaceMaterial};

    let mut first_blend: Option<String> = None;
    let mut first_specular_texture: Option<String> = None;
    let mut out = Vec::new();
    for m in document.materials() {
        let i = m.index().unwrap_or(out.len());
        let at = format!("materials[{i}]");
        let pbr = m.pbr_metallic_roughness();
        let specular = m.specular();
        let [r, g, b, alpha] = pbr.base_color_factor().map(f64::from);
        let factors = PbrFactors {
            base_color: DVec3::new(r, g, b),
            metallic: f64::from(pbr.metallic_factor()),
            roughness: f64::from(pbr.roughness_factor()),
            specular: specular
                .as_ref()
                .map_or(1.0, |s| f64::from(s.specular_factor())),
            specular_color: specular.as_ref().map_or(DVec3::ONE, |s| {
                DVec3::from_array(s.specular_color_factor().map(f64::from))
            }),
            emissive: DVec3::from_array(m.emissive_factor().map(f64::from)),
            emissive_strength: m.emissive_strength().map_or(1.0, f64::from),
        };
        check(&at, &factors)?;
        if !(0.0..=1.0).contains(&alpha) {
            return Err(Fail::at(
                format!("{at}.pbrMetallicRoughness.baseColorFactor[3]"),
                format!("{alpha} is out of range: must be in 0..=1"),
            ));
        }

        let mut surface = SurfaceMaterial {
            alpha,
            ..SurfaceMaterial::default()
        };
        let maps = &mut surface.maps;
        const TRANSFORM: &str = "KHR_texture_transform";
        if let Some(t) = pbr.base_color_texture() {
            let key = format!("{at}.pbrMetallicRoughness.baseColorTexture");
            let value = t.extension_value(TRANSFORM);
            maps.diffuse = map(&key, &t.texture(), t.tex_coord(), value, images, warnings)?;
        }
        if let Some(t) = pbr.metallic_roughness_texture() {
            let key = format!("{at}.pbrMetallicRoughness.metallicRoughnessTexture");
            let value = t.extension_value(TRANSFORM);
            maps.metallic_roughness =
                map(&key, &t.texture(), t.tex_coord(), value, images, warnings)?;
        }
        if let Some(t) = m.normal_texture() {
            let key = format!("{at}.normalTexture");
            let value = t.extension_value(TRANSFORM);
            maps.normal = map(&key, &t.texture(), t.tex_coord(), value, images, warnings)?;
            maps.normal_scale = f64::from(t.scale());
            if !maps.normal_scale.is_finite() {
                return Err(Fail::at(format!("{key}.scale"), "must be finite"));
            }
        }
        if let Some(t) = m.occlusion_texture() {
            let key = format!("{at}.occlusionTexture");
            let value = t.extension_value(TRANSFORM);
            maps.occlusion = map(&key, &t.texture(), t.tex_coord(), value, images, warnings)?;
            maps.occlusion_strength = f64::from(t.strength());
            if !(0.0..=1.0).contains(&maps.occlusion_strength) {
                return Err(Fail::at(
                    format!("{key}.strength"),
                    format!(
                        "{} is out of range: must be in 0..=1",
                        maps.occlusion_strength
                    ),
                ));
            }
        }
        if let Some(t) = m.emissive_texture() {
            let key = format!("{at}.emissiveTexture");
            let value = t.extension_value(TRANSFORM);
            maps.emission = map(&key, &t.texture(), t.tex_coord(), value, images, warnings)?;
        }
        if let Some(s) = &specular {
            if first_specular_texture.is_none()
                && (s.specular_texture().is_some() || s.specular_color_texture().is_some())
            {
                first_specular_texture = Some(at.clone());
            }
        }
        match m.alpha_mode() {
            gltf::material::AlphaMode::Opaque => {}
            gltf::material::AlphaMode::Mask => {
                let cutoff = f64::from(m.alpha_cutoff().unwrap_or(0.5));
                if !(cutoff >= 0.0 && cutoff.is_finite()) {
                    return Err(Fail::at(
                        format!("{at}.alphaCutoff"),
                        format!("{cutoff} is out of range: must be >= 0"),
                    ));
                }
                surface.alpha_cutoff = Some(cutoff);
            }
            gltf::material::AlphaMode::Blend => {
                first_blend.get_or_insert_with(|| match m.name() {
                    Some(name) => format!("{at} ({name:?})"),
                    None => at.clone(),
                });
            }
        }
        let name = match m.name() {
            Some(name) => format!("{file_name}:{name}"),
            None => format!("{file_name}:{at}"),
        };
        let unlit = m.extension_value("KHR_materials_unlit").is_some();
        let mut material = blinn_phong(&name, &factors);
        if unlit {
            // c = base + emission: exactly the emission term of a material with no other term.
            let own_emission = material.emission;
            let emission = factors.base_color + own_emission;
            material = Material {
                ambient: DVec3::ZERO,
                diffuse: DVec3::ZERO,
                specular: DVec3::ZERO,
                shininess: 0.0,
                emission,
                ..material
            };
            surface.kind = MaterialKind::Unlit {
                base_color: factors.base_color,
                emission: own_emission,
            };
        } else {
            surface.kind = MaterialKind::MetallicRoughness(factors);
        }
        material.surface = surface;
        out.push(material);
    }
    if let Some(first) = first_blend {
        warnings.push(format!(
            "alphaMode BLEND is drawn opaque (the first such material: {first}): illum has no \
             sorted transparent pass"
        ));
    }
    if let Some(first) = first_specular_texture {
        warnings.push(format!(
            "KHR_materials_specular textures are ignored (the first in {first}): its factors alone \
             are drawn"
        ));
    }
    Ok(out)
}

/// The factors' ranges from the glTF specification and its extensions.
#[cfg(feature = "gltf")]
fn check(at: &str, f: &PbrFactors) -> Result<(), Fail> {
    let unit = |key: &str, v: f64| {
        if (0.0..=1.0).contains(&v) {
            Ok(())
        } else {
            Err(Fail::at(
                format!("{at}.{key}"),
                format!("{v} is out of range: must be in 0..=1"),
            ))
        }
    };
    for (k, c) in f.base_color.to_array().into_iter().enumerate() {
        unit(&format!("pbrMetallicRoughness.baseColorFactor[{k}]"), c)?;
    }
    unit("pbrMetallicRoughness.metallicFactor", f.metallic)?;
    unit("pbrMetallicRoughness.roughnessFactor", f.roughness)?;
    unit(
        "extensions.KHR_materials_specular.specularFactor",
        f.specular,
    )?;
    for (k, c) in f.emissive.to_array().into_iter().enumerate() {
        unit(&format!("emissiveFactor[{k}]"), c)?;
    }
    let non_negative = |key: &str, v: f64| {
        if v >= 0.0 && v.is_finite() {
            Ok(())
        } else {
            Err(Fail::at(
                format!("{at}.{key}"),
                format!("{v} is out of range: must be a finite number >= 0"),
            ))
        }
    };
    for (k, c) in f.specular_color.to_array().into_iter().enumerate() {
        non_negative(
            &format!("extensions.KHR_materials_specular.specularColorFactor[{k}]"),
            c,
        )?;
    }
    non_negative(
        "extensions.KHR_materials_emissive_strength.emissiveStrength",
        f.emissive_strength,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn factors() -> PbrFactors {
        PbrFactors {
            base_color: DVec3::new(0.8, 0.4, 0.2),
            metallic: 0.0,
            roughness: 0.5,
            specular: 1.0,
            specular_color: DVec3::ONE,
            emissive: DVec3::ZERO,
            emissive_strength: 1.0,
        }
    }

    #[test]
    fn a_dielectric_keeps_its_colour_as_diffuse_and_gets_f0_specular() {
        let m = blinn_phong("m", &factors());
        assert_eq!(m.diffuse, DVec3::new(0.8, 0.4, 0.2));
        // k_a = min(k_d + k_s, 1).
        assert_eq!(m.ambient, DVec3::new(0.8 + 0.04, 0.4 + 0.04, 0.2 + 0.04));
        assert_eq!(m.specular, DVec3::splat(0.04));
        // r = 0.5: 2 / 0.0625 - 2 = 30.
        assert_eq!(m.shininess, 30.0);
        assert_eq!(m.emission, DVec3::ZERO);
    }

    #[test]
    fn a_metal_has_no_diffuse_and_its_colour_as_specular() {
        let m = blinn_phong(
            "m",
            &PbrFactors {
                metallic: 1.0,
                ..factors()
            },
        );
        assert_eq!(m.diffuse, DVec3::ZERO);
        assert_eq!(m.specular, DVec3::new(0.8, 0.4, 0.2));
        // A metal's ambient is its base colour, not black.
        assert_eq!(m.ambient, DVec3::new(0.8, 0.4, 0.2));
        let white = blinn_phong(
            "m",
            &PbrFactors {
                base_color: DVec3::ONE,
                ..factors()
            },
        );
        // Clamped at 1: a white dielectric's k_d + F0 is 1.04.
        assert_eq!(white.ambient, DVec3::ONE);
        let half = blinn_phong(
            "m",
            &PbrFactors {
                metallic: 0.5,
                ..factors()
            },
        );
        assert_eq!(half.diffuse, DVec3::new(0.4, 0.2, 0.1));
        assert!(
            (half.specular - DVec3::new(0.42, 0.22, 0.12))
                .abs()
                .max_element()
                < 1e-15
        );
    }

    #[test]
    fn specular_extension_emission_and_shininess_limits() {
        let m = blinn_phong(
            "m",
            &PbrFactors {
                specular: 0.5,
                specular_color: DVec3::new(50.0, 10.0, 0.0),
                emissive: DVec3::new(1.0, 0.5, 0.0),
                emissive_strength: 4.0,
                roughness: 0.0,
                ..factors()
            },
        );
        // min(0.04 * [50, 10, 0], 1) * 0.5
        assert_eq!(m.specular, DVec3::new(0.5, 0.2, 0.0));
        assert_eq!(m.emission, DVec3::new(4.0, 2.0, 0.0));
        assert_eq!(m.shininess, 2048.0);
        assert_eq!(
            blinn_phong(
                "m",
                &PbrFactors {
                    roughness: 1.0,
                    ..factors()
                }
            )
            .shininess,
            1.0
        );
    }

    #[test]
    fn factors_out_of_range_are_refused_by_key() {
        let bad = PbrFactors {
            metallic: 1.5,
            ..factors()
        };
        let fail = check("materials[2]", &bad).unwrap_err();
        assert_eq!(fail.at, "materials[2].pbrMetallicRoughness.metallicFactor");
        let bad = PbrFactors {
            emissive_strength: -1.0,
            ..factors()
        };
        assert!(check("materials[0]", &bad).is_err());
    }
}
