//! Textured glTF files for the texture oracle (tests/textures.rs) and the glTF-Validator
//! (tests/gltf_validator.rs): a quad facing +Z with UVs, with images made here (PNG or JPEG) and
//! stored as files beside the .gltf, as `data:` URIs or as GLB buffer views. Each fixture exercises
//! one rule of the contract's "Textures" section or the glTF mapping.

#![allow(dead_code)] // each test binary uses a different part

use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use super::gltf_writer::{base64, Gltf};

/// Where a fixture keeps its images.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Images {
    /// PNG files beside the .gltf.
    Files,
    /// `data:` URIs.
    DataUris,
    /// Buffer views of the GLB's binary chunk.
    Glb,
}

/// An RGBA8 image as PNG bytes.
pub fn png(width: u32, height: u32, texel: impl Fn(u32, u32) -> [u8; 4]) -> Vec<u8> {
    let image = image::RgbaImage::from_fn(width, height, |x, y| image::Rgba(texel(x, y)));
    let mut bytes = std::io::Cursor::new(Vec::new());
    image
        .write_to(&mut bytes, image::ImageFormat::Png)
        .expect("PNG encoding");
    bytes.into_inner()
}

/// An RGB image as JPEG bytes (quality 100: the decoder's output, not the source, is what both
/// sides sample).
pub fn jpeg(width: u32, height: u32, texel: impl Fn(u32, u32) -> [u8; 3]) -> Vec<u8> {
    let image = image::RgbImage::from_fn(width, height, |x, y| image::Rgb(texel(x, y)));
    let mut bytes = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, 100)
        .encode_image(&image)
        .expect("JPEG encoding");
    bytes
}

/// A 4x4 image of 16 distinct colours (alpha 255), for magnified sampling.
pub fn palette() -> Vec<u8> {
    png(4, 4, |x, y| {
        [
            (x * 60 + 20) as u8,
            (y * 60 + 30) as u8,
            ((x + y) * 25 + 40) as u8,
            255,
        ]
    })
}

/// A glTF document with a textured quad and the images its material reads.
pub struct Textured {
    pub gltf: Gltf,
    /// (URI or name, bytes) of each image, in `images[]` order.
    pub images: Vec<(String, Vec<u8>, &'static str)>,
}

/// The quad x, y in [-1, 1] at z = 0 facing +Z, UV (0, 0) at the top left (-1, 1) and (1, 1) at
/// the bottom right, scaled by `uv_scale` about the origin of UV space, with the second UV set
/// `uv1` (a function of the first), per-vertex colours and tangents where given.
pub struct Quad {
    pub uv_scale: f32,
    pub uv1: Option<fn([f32; 2]) -> [f32; 2]>,
    /// COLOR_0 as (accessor component type, normalized, values as RGBA in [0, 1]).
    pub colors: Option<(u32, [[f32; 4]; 4])>,
    /// TANGENT for every vertex.
    pub tangent: Option<[f32; 4]>,
}

impl Default for Quad {
    fn default() -> Self {
        Quad {
            uv_scale: 1.0,
            uv1: None,
            colors: None,
            tangent: None,
        }
    }
}

impl Textured {
    /// A document whose one node draws `quad` with `material` (which refers to textures by
    /// index into the images added with [`Textured::texture`]).
    pub fn new() -> Textured {
        Textured {
            gltf: Gltf::new(),
            images: Vec::new(),
        }
    }

    /// Adds an image (`mime` image/png or image/jpeg) and a texture of it with `sampler` (a glTF
    /// sampler object; `None`: no sampler, glTF's default); returns the texture index.
    pub fn texture(&mut self, bytes: Vec<u8>, mime: &'static str, sampler: Option<Value>) -> usize {
        let index = self.images.len();
        let ext = if mime == "image/png" { "png" } else { "jpg" };
        self.images
            .push((format!("image{index}.{ext}"), bytes, mime));
        let mut texture = json!({"source": index});
        if let Some(sampler) = sampler {
            texture["sampler"] = json!(self.gltf.add("samplers", sampler));
        }
        self.gltf.add("textures", texture)
    }

    /// Adds the quad with `material` and a node drawing it.
    pub fn quad(&mut self, quad: &Quad, material: Value) {
        let g = &mut self.gltf;
        let positions = [
            [-1.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
            [1.0, -1.0, 0.0],
            [-1.0, -1.0, 0.0],
        ];
        let s = quad.uv_scale;
        let uv0 = [[0.0, 0.0], [s, 0.0], [s, s], [0.0, s]];
        let mut attributes = json!({
            "POSITION": g.vec3(&positions),
            "NORMAL": g.vec3(&[[0.0, 0.0, 1.0]; 4]),
            "TEXCOORD_0": g.vec2(&uv0),
        });
        if let Some(uv1) = quad.uv1 {
            attributes["TEXCOORD_1"] = json!(g.vec2(&uv0.map(uv1)));
        }
        if let Some((component, colors)) = quad.colors {
            let bytes: Vec<u8> = match component {
                5121 => colors
                    .iter()
                    .flatten()
                    .map(|c| (c * 255.0).round() as u8)
                    .collect(),
                5123 => colors
                    .iter()
                    .flatten()
                    .flat_map(|c| ((c * 65535.0).round() as u16).to_le_bytes())
                    .collect(),
                _ => colors
                    .iter()
                    .flatten()
                    .flat_map(|c| c.to_le_bytes())
                    .collect(),
            };
            let view = g.view(&bytes, Some(34962));
            let mut accessor = json!({"bufferView": view, "componentType": component,
                                      "count": 4, "type": "VEC4"});
            if component != 5126 {
                accessor["normalized"] = json!(true);
            }
            attributes["COLOR_0"] = json!(g.add("accessors", accessor));
        }
        if let Some(t) = quad.tangent {
            let bytes: Vec<u8> = [t; 4]
                .iter()
                .flatten()
                .flat_map(|c| c.to_le_bytes())
                .collect();
            let view = g.view(&bytes, Some(34962));
            attributes["TANGENT"] = json!(g.add(
                "accessors",
                json!({"bufferView": view, "componentType": 5126, "count": 4, "type": "VEC4"})
            ));
        }
        // Counter-clockwise seen from +Z.
        let indices = g.indices(&[0, 3, 2, 0, 2, 1], 5123);
        let m = g.material(material);
        let mesh = g.add(
            "meshes",
            json!({"primitives": [{"attributes": attributes, "indices": indices, "material": m}]}),
        );
        let node = g.node(json!({"mesh": mesh}));
        g.scene(&[node]);
    }

    /// Writes the document as `dir/name.gltf` (or `.glb`) with its images stored as `images`
    /// says; returns the path.
    pub fn write(&self, dir: &Path, name: &str, images: Images) -> PathBuf {
        let mut gltf = self.gltf.clone();
        let mut list = Vec::new();
        for (file, bytes, mime) in &self.images {
            let image = match images {
                Images::Files => {
                    std::fs::write(dir.join(format!("{name}-{file}")), bytes).expect("write image");
                    json!({"uri": format!("{name}-{file}")})
                }
                Images::DataUris => {
                    json!({"uri": format!("data:{mime};base64,{}", base64(bytes))})
                }
                Images::Glb => {
                    let view = gltf.view(bytes, None);
                    json!({"bufferView": view, "mimeType": mime})
                }
            };
            list.push(image);
        }
        if !list.is_empty() {
            gltf.doc["images"] = json!(list);
        }
        match images {
            Images::Glb => {
                let path = dir.join(format!("{name}.glb"));
                gltf.write_glb(&path);
                path
            }
            _ => {
                let path = dir.join(format!("{name}.gltf"));
                gltf.write_embedded(&path);
                path
            }
        }
    }
}

/// A glTF textureInfo of texture `index`, with `extra` keys merged in.
pub fn info(index: usize, extra: Value) -> Value {
    let mut value = json!({"index": index});
    if let (Some(object), Some(extra)) = (value.as_object_mut(), extra.as_object()) {
        object.extend(extra.clone());
    }
    value
}

/// Nearest filtering and `wrap` (glTF codes: 10497 repeat, 33648 mirrored, 33071 clamp).
pub fn nearest(wrap_s: u32, wrap_t: u32) -> Value {
    json!({"magFilter": 9728, "minFilter": 9728, "wrapS": wrap_s, "wrapT": wrap_t})
}

/// Linear magnification, no mipmaps.
pub fn linear() -> Value {
    json!({"magFilter": 9729, "minFilter": 9729})
}

/// Every textured fixture: (name, document, image storage), one per rule the oracle checks.
pub fn all() -> Vec<(&'static str, Textured, Images)> {
    let mut out = Vec::new();

    let mut t = Textured::new();
    let base = t.texture(palette(), "image/png", Some(nearest(33071, 33071)));
    t.quad(
        &Quad::default(),
        json!({"pbrMetallicRoughness": {"baseColorTexture": info(base, json!({})),
               "metallicFactor": 0.0, "roughnessFactor": 0.6}}),
    );
    out.push(("base_nearest", t, Images::Files));

    let mut t = Textured::new();
    let base = t.texture(palette(), "image/png", Some(linear()));
    t.quad(
        &Quad::default(),
        json!({"pbrMetallicRoughness": {"baseColorTexture": info(base, json!({})),
               "baseColorFactor": [1.0, 0.8, 0.9, 1.0], "metallicFactor": 0.0}}),
    );
    out.push(("base_linear_magnified", t, Images::DataUris));

    let mut t = Textured::new();
    let glow = t.texture(
        png(4, 4, |x, y| [(x * 80) as u8, 40, (y * 80) as u8, 255]),
        "image/png",
        Some(nearest(10497, 10497)),
    );
    t.quad(
        &Quad::default(),
        json!({"pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.2, 0.2, 1.0]},
               "emissiveTexture": info(glow, json!({})), "emissiveFactor": [1.0, 0.5, 1.0]}),
    );
    out.push(("emissive", t, Images::Glb));

    let mut t = Textured::new();
    let mr = t.texture(
        png(4, 4, |x, y| [0, (y * 70 + 20) as u8, (x * 85) as u8, 255]),
        "image/png",
        Some(nearest(10497, 10497)),
    );
    t.quad(
        &Quad::default(),
        json!({"pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.6, 0.3, 1.0],
               "metallicRoughnessTexture": info(mr, json!({})), "metallicFactor": 1.0,
               "roughnessFactor": 1.0}}),
    );
    out.push(("metallic_roughness", t, Images::Files));

    let mut t = Textured::new();
    let ao = t.texture(
        png(4, 4, |x, y| [((x + y * 4) * 16) as u8, 0, 0, 255]),
        "image/png",
        Some(nearest(10497, 10497)),
    );
    t.quad(
        &Quad::default(),
        json!({"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.8, 1.0],
               "metallicFactor": 0.0},
               "occlusionTexture": info(ao, json!({"strength": 0.7}))}),
    );
    out.push(("occlusion", t, Images::DataUris));

    // A normal map that tilts every texel a different way, with TANGENT given, and without (then
    // MikkTSpace's).
    let normals = || {
        png(4, 4, |x, y| {
            [(64 + x * 40) as u8, (200 - y * 40) as u8, 230, 255]
        })
    };
    for (name, tangent) in [
        ("normal_map_tangents", Some([1.0, 0.0, 0.0, 1.0])),
        ("normal_map_mikktspace", None),
    ] {
        let mut t = Textured::new();
        let n = t.texture(normals(), "image/png", Some(nearest(10497, 10497)));
        t.quad(
            &Quad {
                tangent,
                ..Quad::default()
            },
            json!({"pbrMetallicRoughness": {"baseColorFactor": [0.7, 0.7, 0.7, 1.0],
                   "metallicFactor": 0.0, "roughnessFactor": 0.4},
                   "normalTexture": info(n, json!({"scale": 0.8}))}),
        );
        out.push((name, t, Images::Files));
    }

    for (name, component) in [
        ("vertex_colors_float", 5126),
        ("vertex_colors_unorm8", 5121),
    ] {
        let mut t = Textured::new();
        t.quad(
            &Quad {
                colors: Some((
                    component,
                    [
                        [1.0, 0.2, 0.2, 1.0],
                        [0.2, 1.0, 0.2, 1.0],
                        [0.2, 0.2, 1.0, 1.0],
                        [1.0, 1.0, 0.2, 1.0],
                    ],
                )),
                ..Quad::default()
            },
            json!({"pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.9, 0.9, 1.0],
                   "metallicFactor": 0.0}}),
        );
        out.push((name, t, Images::Files));
    }

    // UVs -1..2 on every wrap mode.
    for (name, wrap) in [
        ("wrap_repeat", 10497),
        ("wrap_mirrored", 33648),
        ("wrap_clamp", 33071),
    ] {
        let mut t = Textured::new();
        let base = t.texture(palette(), "image/png", Some(nearest(wrap, wrap)));
        t.quad(
            &Quad {
                uv_scale: 3.0,
                ..Quad::default()
            },
            json!({"pbrMetallicRoughness": {"baseColorTexture": info(base,
                   json!({"extensions": {"KHR_texture_transform": {"offset": [-1.0, -1.0]}}})),
                   "metallicFactor": 0.0}}),
        );
        t.gltf.uses("KHR_texture_transform");
        out.push((name, t, Images::Files));
    }

    let mut t = Textured::new();
    let base = t.texture(palette(), "image/png", Some(nearest(10497, 10497)));
    t.quad(
        &Quad::default(),
        json!({"pbrMetallicRoughness": {"baseColorTexture": info(base,
               json!({"extensions": {"KHR_texture_transform":
                   {"offset": [0.25, -0.5], "rotation": 0.4, "scale": [1.5, 0.75]}}})),
               "metallicFactor": 0.0}}),
    );
    t.gltf.uses("KHR_texture_transform");
    out.push(("texture_transform", t, Images::Glb));

    // Base colour on set 0, occlusion on set 1 (a mirrored, shifted copy of set 0).
    let mut t = Textured::new();
    let base = t.texture(palette(), "image/png", Some(nearest(10497, 10497)));
    let ao = t.texture(
        png(2, 2, |x, y| {
            [if (x + y) % 2 == 0 { 255 } else { 60 }, 0, 0, 255]
        }),
        "image/png",
        Some(nearest(10497, 10497)),
    );
    t.quad(
        &Quad {
            uv1: Some(|[u, v]| [1.0 - u, v * 0.5 + 0.25]),
            ..Quad::default()
        },
        json!({"pbrMetallicRoughness": {"baseColorTexture": info(base, json!({})),
               "metallicFactor": 0.0},
               "occlusionTexture": info(ao, json!({"texCoord": 1}))}),
    );
    out.push(("two_uv_sets", t, Images::DataUris));

    // A JPEG base colour in a GLB, alpha MASK on a PNG with holes.
    let mut t = Textured::new();
    let base = t.texture(
        jpeg(8, 8, |x, y| [(x * 30) as u8, (y * 30) as u8, 128]),
        "image/jpeg",
        Some(nearest(10497, 10497)),
    );
    let _ = base;
    let holes = t.texture(
        png(4, 4, |x, y| {
            let alpha = if (x + y) % 2 == 0 { 255 } else { 40 };
            [200, 180, 60, alpha]
        }),
        "image/png",
        Some(nearest(10497, 10497)),
    );
    t.quad(
        &Quad::default(),
        json!({"pbrMetallicRoughness": {"baseColorTexture": info(holes, json!({})),
               "metallicFactor": 0.0},
               "emissiveTexture": info(base, json!({})), "emissiveFactor": [0.3, 0.3, 0.3],
               "alphaMode": "MASK", "alphaCutoff": 0.5, "doubleSided": true}),
    );
    out.push(("jpeg_and_alpha_mask", t, Images::Glb));

    // KHR_materials_unlit over a texture.
    let mut t = Textured::new();
    let base = t.texture(palette(), "image/png", Some(nearest(10497, 10497)));
    t.quad(
        &Quad::default(),
        json!({"pbrMetallicRoughness": {"baseColorTexture": info(base, json!({})),
               "baseColorFactor": [0.9, 1.0, 0.8, 1.0]},
               "extensions": {"KHR_materials_unlit": {}}}),
    );
    t.gltf.uses("KHR_materials_unlit");
    out.push(("unlit", t, Images::Files));

    out
}
