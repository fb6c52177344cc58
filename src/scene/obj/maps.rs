//! An MTL file's map statements as the materials' maps (`docs/scene-format.md`, "Textures"):
//! `map_Kd` is the diffuse map, `map_Ks` the specular map, `map_Ke` the emission map, `bump`,
//! `map_Bump` and `norm` the normal map (with `-bm` as its scale), and `map_d` the coverage when it
//! names the diffuse map's own file (its alpha, cut at 0.5; another file is left out with a
//! warning, since a map's alpha is the only coverage illum reads). `-o` and `-s` become the UV
//! transform, in illum's flipped v (`v' = 1 - v`): scale `(s_u, s_v)`, offset `(o_u, 1 - s_v - o_v)`;
//! `-clamp on` clamps. A map whose image file is missing is left out with a warning.

use std::path::PathBuf;

use glam::DVec2;

use super::mtl::MtlMap;
use crate::scene::texture::load::{ImageFail, ImageFiles};
use crate::scene::texture::{MapSlot, Sampler, TextureImage, TextureMap, UvTransform, Wrap};
use crate::scene::Material;

/// Gives `materials` (named `"<file_name>:<mtl name>"`) the maps of `maps` (each with the folder
/// its file is relative to), reading their images through `files`; returns the images the maps
/// index.
pub(super) fn attach(
    materials: &mut [Material],
    file_name: &str,
    maps: &[(PathBuf, MtlMap)],
    files: &mut ImageFiles,
    warnings: &mut Vec<String>,
) -> Result<Vec<TextureImage>, String> {
    let mut images: Vec<TextureImage> = Vec::new();
    for (dir, map) in maps {
        let name = format!("{file_name}:{}", map.material);
        let Some(material) = materials.iter_mut().find(|m| m.name == name) else {
            continue;
        };
        let path = dir.join(&map.file);
        let slot = match map.keyword {
            "map_Kd" => MapSlot::Diffuse,
            "map_Ks" => MapSlot::Specular,
            "map_Ke" => MapSlot::Emission,
            "bump" | "norm" => MapSlot::Normal,
            _ => {
                // map_d: the diffuse map's alpha, when it is that map's file.
                let same = maps.iter().any(|(d, m)| {
                    m.material == map.material && m.keyword == "map_Kd" && d.join(&m.file) == path
                });
                if same {
                    material.surface.alpha_cutoff = Some(0.5);
                } else {
                    warnings.push(format!(
                        "material {:?}: map_d {} (line {}) is not its map_Kd's file: left out \
                         (illum reads coverage from the diffuse map's alpha)",
                        map.material, map.file, map.line
                    ));
                }
                continue;
            }
        };
        let image = match files.get(&path) {
            Ok(image) => image,
            Err(ImageFail::Missing(message)) => {
                warnings.push(format!(
                    "material {:?}: {} (line {}): {message}; the map is left out",
                    map.material, map.keyword, map.line
                ));
                continue;
            }
            Err(ImageFail::Bad(message)) => {
                return Err(format!(
                    "material {}: {} (line {}): {message}",
                    map.material, map.keyword, map.line
                ))
            }
        };
        let index = match images.iter().position(|i| i.name == image.name) {
            Some(index) => index,
            None => {
                images.push(image);
                images.len() - 1
            }
        };
        let wrap = if map.clamp {
            Wrap::ClampToEdge
        } else {
            Wrap::Repeat
        };
        let [su, sv] = map.scale;
        let [ou, ov] = map.offset;
        *material.surface.maps.get_mut(slot) = Some(TextureMap {
            image: index,
            sampler: Sampler {
                wrap_s: wrap,
                wrap_t: wrap,
                ..Sampler::default()
            },
            uv_set: 0,
            transform: UvTransform {
                offset: DVec2::new(ou, 1.0 - sv - ov),
                rotation: 0.0,
                scale: DVec2::new(su, sv),
            },
        });
        if slot == MapSlot::Normal {
            material.surface.maps.normal_scale = map.bump;
        }
    }
    Ok(images)
}
