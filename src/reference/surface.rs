//! A textured material in f64 at one G-buffer pixel (`docs/scene-format.md`, "Textures" and the
//! glTF mapping): the material's maps sampled by `texture` at the pixel's UV channels, times its
//! factors and the vertex colour, turned into the plain material the equation takes
//! (`shading::shade`), and the normal perturbed by the normal map. The mirror of
//! `lighting.glsl`'s `surface_terms` and `surface_normal`, in f64.

use std::collections::HashMap;

use glam::{DVec2, DVec3, DVec4};

use super::texture::SampledTexture;
use crate::scene::texture::MapSlot;
use crate::scene::{Material, MaterialKind, Scene};

/// Every (image, colour space) a scene's maps read, decoded once.
pub struct SceneSamples {
    textures: HashMap<(usize, bool), SampledTexture>,
}

impl SceneSamples {
    /// Decodes what `scene`'s materials read; an image that cannot be decoded is an error naming it.
    pub fn new(scene: &Scene) -> Result<SceneSamples, String> {
        let mut textures = HashMap::new();
        for material in &scene.materials {
            for (slot, map) in material.surface.maps.iter() {
                let key = (map.image, slot.is_srgb());
                if textures.contains_key(&key) {
                    continue;
                }
                let image = scene
                    .images
                    .get(map.image)
                    .ok_or_else(|| format!("map of {:?} names no image", material.name))?;
                let sampled = SampledTexture::new(image, slot.is_srgb())
                    .map_err(|e| format!("{}: {e}", image.name))?;
                textures.insert(key, sampled);
            }
        }
        Ok(SceneSamples { textures })
    }
}

/// What a textured G-buffer holds at one pixel, besides the point.
#[derive(Debug, Clone, Copy)]
pub struct SurfacePixel {
    /// The interpolated normal, renormalised and flipped on a back face.
    pub normal: DVec3,
    /// Whether the face is a back face.
    pub back: bool,
    /// UV channels 0 and 1.
    pub uv: [DVec2; 2],
    /// Per channel, the UV's change per pixel along x and along y (for the level of detail).
    pub derivatives: [[DVec2; 2]; 2],
    /// The vertex colour.
    pub color: DVec4,
    /// The eye-space tangent (xyz) and the bitangent's sign (w).
    pub tangent: DVec4,
}

/// The footprint in base texels of a map of `size` whose UVs change by `d` per pixel.
fn rho(size: (u32, u32), d: [DVec2; 2]) -> f64 {
    let scale = DVec2::new(f64::from(size.0), f64::from(size.1));
    (d[0] * scale).length().max((d[1] * scale).length())
}

/// `material`'s plain equivalent at pixel `p`, and its shading normal.
pub fn at_pixel(
    material: &Material,
    samples: &SceneSamples,
    p: &SurfacePixel,
) -> (Material, DVec3) {
    let maps = &material.surface.maps;
    let channels = maps.uv_channels();
    let sample = |slot: MapSlot| -> DVec4 {
        let Some(map) = maps.get(slot) else {
            return DVec4::ONE;
        };
        let k = MapSlot::ALL.iter().position(|s| *s == slot).unwrap_or(0);
        let channel = usize::from(channels.reads_second[k]);
        match samples.textures.get(&(map.image, slot.is_srgb())) {
            Some(texture) => texture.sample(
                &map.sampler,
                p.uv[channel],
                rho(texture.size(), p.derivatives[channel]),
            ),
            None => DVec4::ONE,
        }
    };
    let base = sample(MapSlot::Diffuse);
    let tint = base.truncate() * p.color.truncate();
    let emission_texel = sample(MapSlot::Emission).truncate();
    let ao = match maps.occlusion {
        Some(_) => 1.0 + maps.occlusion_strength * (sample(MapSlot::Occlusion).x - 1.0),
        None => 1.0,
    };
    let plain = match material.surface.kind {
        MaterialKind::Phong => Material {
            ambient: material.ambient * tint * ao,
            diffuse: material.diffuse * tint,
            specular: material.specular * sample(MapSlot::Specular).truncate(),
            emission: material.emission * emission_texel,
            ..material.clone()
        },
        MaterialKind::MetallicRoughness(f) => {
            let color = f.base_color * tint;
            let mr = sample(MapSlot::MetallicRoughness);
            let metallic = f.metallic * mr.z;
            let roughness = f.roughness * mr.y;
            let diffuse = color * (1.0 - metallic);
            let specular = f.f0().lerp(color, metallic);
            let r2 = roughness * roughness;
            let shininess = (2.0 / (r2 * r2) - 2.0).clamp(1.0, 2048.0);
            Material {
                ambient: (diffuse + specular).min(DVec3::ONE) * ao,
                diffuse,
                specular,
                shininess,
                emission: f.emissive * f.emissive_strength * emission_texel,
                ..material.clone()
            }
        }
        MaterialKind::Unlit {
            base_color,
            emission,
        } => Material {
            ambient: DVec3::ZERO,
            diffuse: DVec3::ZERO,
            specular: DVec3::ZERO,
            shininess: 0.0,
            emission: emission * emission_texel + base_color * tint,
            ..material.clone()
        },
    };
    (plain, normal(material, p, &sample))
}

/// The shading normal: `normalize(T t.x s + B t.y s + N t.z)` with N the unflipped interpolated
/// normal and `B = w (N x T)`, flipped with the whole frame on a back face.
fn normal(material: &Material, p: &SurfacePixel, sample: &dyn Fn(MapSlot) -> DVec4) -> DVec3 {
    let maps = &material.surface.maps;
    if maps.normal.is_none() {
        return p.normal;
    }
    let front = if p.back { -p.normal } else { p.normal };
    let t = sample(MapSlot::Normal).truncate() * 2.0 - DVec3::ONE;
    let s = maps.normal_scale;
    let tangent = p.tangent.truncate();
    let bitangent = p.tangent.w * front.cross(tangent);
    let n = tangent * (t.x * s) + bitangent * (t.y * s) + front * t.z;
    let n = if n == DVec3::ZERO { n } else { n.normalize() };
    if p.back {
        -n
    } else {
        n
    }
}
