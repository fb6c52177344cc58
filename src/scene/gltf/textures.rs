//! A glTF file's textures as illum's maps: the images its materials read (PNG and JPEG, from
//! files beside it, `data:` URIs or buffer views), the samplers (wrap modes and filters), texture
//! coordinates and KHR_texture_transform. An image file that is not there, or an image in a format
//! illum does not decode (KTX2, WebP), leaves the maps that read it out, with a warning naming it;
//! an image that is there but damaged is an error naming it. (The `gltf` feature brings
//! `images`: a glTF file's maps always decode.)

use std::path::Path;
use std::sync::Arc;

use base64::Engine as _;
use glam::DVec2;
use gltf::texture::{MagFilter, MinFilter, WrappingMode};

use super::container::{check_uri, percent_decode};
use super::Fail;
use crate::input::ReadPolicy;
use crate::scene::texture::load::{self, ImageFail};
use crate::scene::texture::{Filter, Sampler, TextureImage, TextureMap, UvTransform, Wrap};

/// UV sets illum carries (TEXCOORD_0 and TEXCOORD_1).
pub(super) const UV_SETS: u32 = 2;

/// Every image some material's texture reads, by image index (`None`: not read, or left out
/// with a warning).
pub(super) fn images(
    document: &gltf::Document,
    buffers: &[Vec<u8>],
    (base, policy): (&Path, &ReadPolicy),
    file_name: &str,
    warnings: &mut Vec<String>,
) -> Result<Vec<Option<TextureImage>>, Fail> {
    let mut used = vec![false; document.images().len()];
    for m in document.materials() {
        let pbr = m.pbr_metallic_roughness();
        let textures = [
            pbr.base_color_texture().map(|t| t.texture()),
            pbr.metallic_roughness_texture().map(|t| t.texture()),
            m.normal_texture().map(|t| t.texture()),
            m.occlusion_texture().map(|t| t.texture()),
            m.emissive_texture().map(|t| t.texture()),
        ];
        for texture in textures.into_iter().flatten() {
            if let Some(slot) = used.get_mut(texture.source().index()) {
                *slot = true;
            }
        }
    }
    let mut missing = Vec::new();
    let mut out = Vec::with_capacity(used.len());
    for (image, used) in document.images().zip(used) {
        if !used {
            out.push(None);
            continue;
        }
        match image_at(&image, buffers, (base, policy), file_name) {
            Ok(image) => out.push(Some(image)),
            Err(ImageFail::Missing(message)) => {
                missing.push(message);
                out.push(None);
            }
            Err(ImageFail::Bad(message)) => {
                return Err(Fail::at(format!("images[{}]", image.index()), message))
            }
        }
    }
    if let Some(first) = missing.first() {
        warnings.push(format!(
            "{} image(s) could not be had, the first: {first}; the maps that read them are left out",
            missing.len()
        ));
    }
    Ok(out)
}

/// Image `image`, from its URI or buffer view.
fn image_at(
    image: &gltf::Image,
    buffers: &[Vec<u8>],
    (base, policy): (&Path, &ReadPolicy),
    file_name: &str,
) -> Result<TextureImage, ImageFail> {
    let at = format!("images[{}]", image.index());
    let name = format!("{file_name}: {at}");
    let bad = |message: String| ImageFail::Bad(message);
    let not_decoded = |mime: &str| {
        ImageFail::Missing(format!(
            "{at} is {mime}, which illum does not decode (maps are PNG or JPEG)"
        ))
    };
    match image.source() {
        gltf::image::Source::View { view, mime_type } => {
            if !matches!(mime_type, "image/png" | "image/jpeg") {
                return Err(not_decoded(mime_type));
            }
            let buffer = buffers
                .get(view.buffer().index())
                .ok_or_else(|| bad(format!("{at}.bufferView: no such buffer")))?;
            let start = view.offset();
            let bytes = start
                .checked_add(view.length())
                .and_then(|end| buffer.get(start..end))
                .ok_or_else(|| {
                    bad(format!(
                        "bufferViews[{}] lies outside its buffer ({} bytes)",
                        view.index(),
                        buffer.len()
                    ))
                })?;
            load::from_encoded(name, Arc::from(bytes)).map_err(bad)
        }
        gltf::image::Source::Uri { uri, mime_type } => {
            if let Some(rest) = uri.strip_prefix("data:") {
                let (header, payload) = rest
                    .split_once(',')
                    .ok_or_else(|| bad(format!("{at}.uri: a data: URI without a comma")))?;
                let mime = header.split(';').next().unwrap_or("");
                if matches!(mime, "image/ktx2" | "image/webp") {
                    return Err(not_decoded(mime));
                }
                if !header.ends_with(";base64") {
                    return Err(bad(format!("{at}.uri: a data: URI that is not base64")));
                }
                let bytes = base64::engine::general_purpose::STANDARD
                    .decode(payload)
                    .map_err(|e| bad(format!("{at}.uri: bad base64: {e}")))?;
                return load::from_encoded(name, Arc::from(bytes)).map_err(bad);
            }
            check_uri(uri).map_err(|m| bad(format!("{at}.uri: {m}")))?;
            let decoded = percent_decode(uri).map_err(|m| bad(format!("{at}.uri: {m}")))?;
            let lower = decoded.to_ascii_lowercase();
            if mime_type.is_some_and(|m| m == "image/ktx2") || lower.ends_with(".ktx2") {
                return Err(not_decoded("image/ktx2"));
            }
            if mime_type.is_some_and(|m| m == "image/webp") || lower.ends_with(".webp") {
                return Err(not_decoded("image/webp"));
            }
            let path = base.join(&decoded);
            load::read_file(&path, policy).map_err(|fail| match fail {
                ImageFail::Missing(m) => ImageFail::Missing(format!("{at} ({decoded}): {m}")),
                ImageFail::Bad(m) => ImageFail::Bad(m),
            })
        }
    }
}

/// The sampler of `texture` (glTF's default when it has none: repeat, linear, trilinear mipmaps).
fn sampler(texture: &gltf::Texture) -> Sampler {
    let s = texture.sampler();
    let wrap = |w: WrappingMode| match w {
        WrappingMode::Repeat => Wrap::Repeat,
        WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        WrappingMode::ClampToEdge => Wrap::ClampToEdge,
    };
    let mag = match s.mag_filter() {
        Some(MagFilter::Nearest) => Filter::Nearest,
        _ => Filter::Linear,
    };
    let (min, mipmap) = match s.min_filter() {
        Some(MinFilter::Nearest) => (Filter::Nearest, None),
        Some(MinFilter::Linear) => (Filter::Linear, None),
        Some(MinFilter::NearestMipmapNearest) => (Filter::Nearest, Some(Filter::Nearest)),
        Some(MinFilter::LinearMipmapNearest) => (Filter::Linear, Some(Filter::Nearest)),
        Some(MinFilter::NearestMipmapLinear) => (Filter::Nearest, Some(Filter::Linear)),
        Some(MinFilter::LinearMipmapLinear) | None => (Filter::Linear, Some(Filter::Linear)),
    };
    Sampler {
        wrap_s: wrap(s.wrap_s()),
        wrap_t: wrap(s.wrap_t()),
        mag,
        min,
        mipmap,
    }
}

/// KHR_texture_transform as written in a textureInfo's extensions.
#[derive(serde::Deserialize)]
#[serde(default, rename_all = "camelCase")]
struct RawTransform {
    offset: [f64; 2],
    rotation: f64,
    scale: [f64; 2],
    tex_coord: Option<u32>,
}

impl Default for RawTransform {
    fn default() -> Self {
        RawTransform {
            offset: [0.0; 2],
            rotation: 0.0,
            scale: [1.0; 2],
            tex_coord: None,
        }
    }
}

/// The map a textureInfo at `at` describes (its texture, `texCoord` and KHR_texture_transform
/// extension), or `None` when its image was left out.
pub(super) fn map(
    at: &str,
    texture: &gltf::Texture,
    tex_coord: u32,
    transform: Option<&serde_json::Value>,
    images: &[Option<TextureImage>],
    warnings: &mut Vec<String>,
) -> Result<Option<TextureMap>, Fail> {
    let image = texture.source().index();
    if images.get(image).is_none_or(Option::is_none) {
        return Ok(None);
    }
    let raw: RawTransform = match transform {
        Some(value) => serde_json::from_value(value.clone()).map_err(|e| {
            Fail::at(
                format!("{at}.extensions.KHR_texture_transform"),
                e.to_string(),
            )
        })?,
        None => RawTransform::default(),
    };
    let finite =
        raw.offset.iter().chain(&raw.scale).all(|v| v.is_finite()) && raw.rotation.is_finite();
    if !finite {
        return Err(Fail::at(
            format!("{at}.extensions.KHR_texture_transform"),
            "offset, rotation and scale must be finite",
        ));
    }
    let mut uv_set = raw.tex_coord.unwrap_or(tex_coord);
    if uv_set >= UV_SETS {
        warnings.push(format!(
            "{at} reads TEXCOORD_{uv_set}: illum carries TEXCOORD_0 and TEXCOORD_1 only, so it reads \
             TEXCOORD_0"
        ));
        uv_set = 0;
    }
    Ok(Some(TextureMap {
        image,
        sampler: sampler(texture),
        uv_set,
        transform: UvTransform {
            offset: DVec2::from_array(raw.offset),
            rotation: raw.rotation,
            scale: DVec2::from_array(raw.scale),
        },
    }))
}
