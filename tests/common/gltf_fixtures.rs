//! The glTF files the tests write, by name: every one valid glTF 2.0 (the Khronos validator checks
//! them all, tests/gltf_validator.rs), each exercising a part of the importer. Files that must be
//! invalid for a test are made from these by that test, and named in its `INVALID_ON_PURPOSE`.

#![allow(dead_code)] // each test binary uses a different part

use serde_json::json;

use super::gltf_writer::{cube, facing, ground, sphere, Gltf};

/// How a fixture is saved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Form {
    /// `.gltf` with the buffer as a `data:` URI.
    Embedded,
    /// `.gltf` with `NAME.bin` next to it.
    Bin,
    /// `.glb`.
    Glb,
}

impl Form {
    pub fn file_name(self, name: &str) -> String {
        match self {
            Form::Glb => format!("{name}.glb"),
            _ => format!("{name}.gltf"),
        }
    }

    /// Writes `gltf` as `name` in `dir` and returns its path.
    pub fn write(self, gltf: &Gltf, dir: &std::path::Path, name: &str) -> std::path::PathBuf {
        let path = dir.join(self.file_name(name));
        match self {
            Form::Embedded => gltf.write_embedded(&path),
            Form::Bin => gltf.write_with_bin(&path, &format!("{name}.bin")),
            Form::Glb => gltf.write_glb(&path),
        }
        path
    }
}

/// A dielectric material of `rgb`, roughness `roughness`, optionally double-sided.
pub fn dielectric(rgb: [f64; 3], roughness: f64, double_sided: bool) -> serde_json::Value {
    json!({
        "pbrMetallicRoughness": {
            "baseColorFactor": [rgb[0], rgb[1], rgb[2], 1.0],
            "metallicFactor": 0.0,
            "roughnessFactor": roughness,
        },
        "doubleSided": double_sided,
    })
}

/// A red cube without NORMAL (flat normals), turned and lifted by TRS.
pub fn cube_flat() -> Gltf {
    let mut g = Gltf::new();
    let red = g.material(dielectric([0.8, 0.1, 0.1], 0.5, false));
    let mesh = g.mesh(&cube(1.0), Some(red), false);
    let q = facing([1.0, -0.5, -1.0]);
    let node = g.node(json!({"mesh": mesh, "translation": [0.0, 1.0, 0.0], "rotation": q, "scale": [1.0, 0.5, 1.0]}));
    g.scene(&[node]);
    g
}

/// One mesh with a strip (u8 indices), a fan (u32 indices) and non-indexed triangles, each a unit
/// square in its own place, facing +Z.
pub fn strips_and_fans() -> Gltf {
    let mut g = Gltf::new();
    let square = |x: f32| -> Vec<[f32; 3]> {
        vec![
            [x, 0.0, 0.0],
            [x + 1.0, 0.0, 0.0],
            [x, 1.0, 0.0],
            [x + 1.0, 1.0, 0.0],
        ]
    };
    let strip_positions = g.vec3(&square(0.0));
    let strip_indices = g.indices(&[0, 1, 2, 3], 5121);
    let fan_positions = g.vec3(&square(2.0));
    let fan_indices = g.indices(&[0, 1, 3, 2], 5125);
    let s = square(4.0);
    let tri_positions = g.vec3(&[s[0], s[1], s[3], s[0], s[3], s[2]]);
    let mesh = g.add(
        "meshes",
        json!({"primitives": [
            {"attributes": {"POSITION": strip_positions}, "indices": strip_indices, "mode": 5},
            {"attributes": {"POSITION": fan_positions}, "indices": fan_indices, "mode": 6},
            {"attributes": {"POSITION": tri_positions}, "mode": 4},
        ]}),
    );
    let node = g.node(json!({"mesh": mesh}));
    g.scene(&[node]);
    g
}

/// Positions through sparse accessors: one substitutes a vertex of a buffer-backed accessor, one
/// starts from zeros (no bufferView). Both draw a triangle facing +Z.
pub fn sparse() -> Gltf {
    let mut g = Gltf::new();
    let base: Vec<u8> = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [9.0, 9.0, 9.0]]
        .iter()
        .flatten()
        .flat_map(|c| c.to_le_bytes())
        .collect();
    let base_view = g.view(&base, Some(34962));
    let index_view = g.view(&[2u8, 0, 0, 0], None);
    let value_view = g.view(
        &[0.0f32, 1.0, 0.0]
            .iter()
            .flat_map(|c| c.to_le_bytes())
            .collect::<Vec<_>>(),
        None,
    );
    let a = g.add(
        "accessors",
        json!({"bufferView": base_view, "componentType": 5126, "count": 3, "type": "VEC3",
               "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0],
               "sparse": {"count": 1, "indices": {"bufferView": index_view, "componentType": 5121},
                          "values": {"bufferView": value_view}}}),
    );
    let zero_index_view = g.view(
        &[1u16, 2]
            .iter()
            .flat_map(|i| i.to_le_bytes())
            .collect::<Vec<_>>(),
        None,
    );
    let zero_values: Vec<u8> = [[3.0f32, 0.0, 0.0], [2.0, 1.0, 0.0]]
        .iter()
        .flatten()
        .flat_map(|c| c.to_le_bytes())
        .collect();
    let zero_value_view = g.view(&zero_values, None);
    let b = g.add(
        "accessors",
        json!({"componentType": 5126, "count": 3, "type": "VEC3",
               "min": [0.0, 0.0, 0.0], "max": [3.0, 1.0, 0.0],
               "sparse": {"count": 2, "indices": {"bufferView": zero_index_view, "componentType": 5123},
                          "values": {"bufferView": zero_value_view}}}),
    );
    let mesh = g.add(
        "meshes",
        json!({"primitives": [{"attributes": {"POSITION": a}}, {"attributes": {"POSITION": b}}]}),
    );
    let node = g.node(json!({"mesh": mesh}));
    g.scene(&[node]);
    g
}

/// A parent with a matrix (translate x by 10, scale 2), two children sharing one cube mesh: one
/// with TRS, one mirrored (scale -1 in x); and a grandchild under the first.
pub fn hierarchy() -> Gltf {
    let mut g = Gltf::new();
    let mesh = g.mesh(&cube(0.5), None, true);
    let grandchild = g.node(json!({"mesh": mesh, "translation": [0.0, 0.0, 3.0]}));
    let first =
        g.node(json!({"mesh": mesh, "translation": [0.0, 1.0, 0.0], "children": [grandchild]}));
    let mirrored = g.node(json!({"mesh": mesh, "scale": [-1.0, 1.0, 1.0]}));
    let parent = g.node(json!({
        "matrix": [2.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 10.0, 0.0, 0.0, 1.0],
        "children": [first, mirrored]
    }));
    g.scene(&[parent]);
    g
}

/// A ground of 10 x 10 seen from a camera above it, with the given lights on their nodes
/// (each light with the rotation that points it along `direction`), for the render tests.
pub fn lit_ground(
    lights: &[(serde_json::Value, [f64; 3], [f64; 3])],
    material: serde_json::Value,
) -> Gltf {
    let mut g = Gltf::new();
    let m = g.material(material);
    let mesh = g.mesh(&ground(5.0, 8), Some(m), true);
    let mut roots = vec![g.node(json!({"mesh": mesh}))];
    for (light, position, direction) in lights {
        let index = g.light(light.clone());
        roots.push(g.node(json!({
            "translation": position,
            "rotation": facing(*direction),
            "extensions": {"KHR_lights_punctual": {"light": index}}
        })));
    }
    let camera = g.add(
        "cameras",
        json!({"name": "above", "type": "perspective",
               "perspective": {"yfov": 0.9, "znear": 0.1, "zfar": 100.0}}),
    );
    roots.push(g.node(json!({
        "camera": camera,
        "translation": [0.0, 6.0, 3.0],
        "rotation": facing([0.0, -6.0, -3.0]),
    })));
    g.scene(&roots);
    g
}

/// Three cameras: a named perspective one with zfar, one without (infinite), an orthographic one,
/// each on a node, and a cube to look at.
pub fn cameras() -> Gltf {
    let mut g = Gltf::new();
    let mesh = g.mesh(&cube(1.0), None, true);
    let mut roots = vec![g.node(json!({"mesh": mesh}))];
    let near = g.add(
        "cameras",
        json!({"name": "near", "type": "perspective",
        "perspective": {"yfov": 0.5, "znear": 0.25, "zfar": 50.0, "aspectRatio": 2.0}}),
    );
    let infinite = g.add(
        "cameras",
        json!({"type": "perspective",
        "perspective": {"yfov": 1.0, "znear": 0.5}}),
    );
    let ortho = g.add(
        "cameras",
        json!({"name": "flat", "type": "orthographic",
        "orthographic": {"xmag": 2.0, "ymag": 2.0, "znear": 0.1, "zfar": 20.0}}),
    );
    // Listed out of index order: the default is the lowest index, not the first node.
    roots.push(g.node(json!({"camera": infinite, "translation": [0.0, 0.0, 8.0], "name": "back"})));
    roots.push(g.node(json!({"camera": near, "translation": [0.0, 0.0, 5.0]})));
    roots.push(
        g.node(json!({"camera": ortho, "translation": [5.0, 0.0, 0.0],
        "rotation": facing([-1.0, 0.0, 0.0])})),
    );
    g.scene(&roots);
    g
}

/// Materials through the mapping: a rough metal, a specular-extension dielectric, an emissive one
/// with KHR_materials_emissive_strength, a textured and translucent one (a 1x1 PNG), and a
/// primitive without material.
pub fn materials() -> Gltf {
    let mut g = Gltf::new();
    g.uses("KHR_materials_specular");
    g.uses("KHR_materials_emissive_strength");
    let png = {
        let mut bytes = Vec::new();
        let image = image::RgbaImage::from_pixel(1, 1, image::Rgba([255, 255, 255, 255]));
        image::DynamicImage::ImageRgba8(image)
            .write_to(
                &mut std::io::Cursor::new(&mut bytes),
                image::ImageFormat::Png,
            )
            .expect("encode PNG");
        bytes
    };
    let image_view = g.view(&png, None);
    let image = g.add(
        "images",
        json!({"bufferView": image_view, "mimeType": "image/png"}),
    );
    let texture = g.add("textures", json!({"source": image}));
    let metal = g.material(json!({"name": "gold", "pbrMetallicRoughness": {
        "baseColorFactor": [1.0, 0.8, 0.3, 1.0], "metallicFactor": 1.0, "roughnessFactor": 0.25}}));
    let specular = g.material(json!({"pbrMetallicRoughness": {
            "baseColorFactor": [0.5, 0.5, 0.5, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0},
        "extensions": {"KHR_materials_specular": {"specularFactor": 0.5, "specularColorFactor": [10.0, 5.0, 0.0]}}}));
    let glowing = g.material(json!({"emissiveFactor": [1.0, 0.5, 0.25],
        "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4.0}}}));
    let textured = g.material(
        json!({"name": "decal", "alphaMode": "BLEND", "pbrMetallicRoughness": {
        "baseColorTexture": {"index": texture}}}),
    );
    let mut roots = Vec::new();
    for (k, material) in [
        Some(metal),
        Some(specular),
        Some(glowing),
        Some(textured),
        None,
    ]
    .into_iter()
    .enumerate()
    {
        let mesh = g.mesh(&cube(0.4), material, true);
        if material == Some(textured) {
            // The texture binding needs coordinates (illum ignores them).
            let uv = g.vec2(&[[0.0, 0.0]; 24]);
            g.doc["meshes"][mesh]["primitives"][0]["attributes"]["TEXCOORD_0"] = json!(uv);
        }
        roots.push(g.node(json!({"mesh": mesh, "translation": [k as f64, 0.0, 0.0]})));
    }
    g.scene(&roots);
    g
}

/// A cube under two scenes and no default: scenes[0] is drawn (the cube at x = 1), not scenes[1].
pub fn first_scene() -> Gltf {
    let mut g = Gltf::new();
    let mesh = g.mesh(&cube(1.0), None, true);
    let a = g.node(json!({"mesh": mesh, "translation": [1.0, 0.0, 0.0]}));
    let b = g.node(json!({"mesh": mesh, "translation": [-7.0, 0.0, 0.0]}));
    g.add("scenes", json!({"nodes": [a]}));
    g.add("scenes", json!({"nodes": [b]}));
    g
}

/// Points and lines only: valid glTF with nothing illum draws.
pub fn points_and_lines() -> Gltf {
    let mut g = Gltf::new();
    let positions = g.vec3(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    let mesh = g.add(
        "meshes",
        json!({"primitives": [
        {"attributes": {"POSITION": positions}, "mode": 0},
        {"attributes": {"POSITION": positions}, "mode": 3}]}),
    );
    let node = g.node(json!({"mesh": mesh}));
    g.scene(&[node]);
    g
}

/// The README's model: a ground, a gold sphere and a red box, lit only by their own lights (a warm
/// spot with a smooth cone, a blue point light with a range, a dim directional fill), seen by
/// the file's camera.
pub fn showcase() -> Gltf {
    let mut g = Gltf::new();
    let floor = g.material(dielectric([0.6, 0.6, 0.6], 0.7, false));
    let gold = g.material(json!({"name": "gold", "pbrMetallicRoughness": {
        "baseColorFactor": [1.0, 0.76, 0.33, 1.0], "metallicFactor": 0.55, "roughnessFactor": 0.45}}));
    let red = g.material(json!({"name": "red", "pbrMetallicRoughness": {
        "baseColorFactor": [0.75, 0.08, 0.06, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.45}}));
    let floor_mesh = g.mesh(&ground(4.0, 1), Some(floor), true);
    let ball = g.mesh(&sphere(0.8, 32, 16), Some(gold), true);
    let boxed = g.mesh(&cube(0.55), Some(red), false);
    let mut roots = vec![
        g.node(json!({"name": "floor", "mesh": floor_mesh})),
        g.node(json!({"name": "ball", "mesh": ball, "translation": [-0.7, 0.8, 0.0]})),
        g.node(
            json!({"name": "box", "mesh": boxed, "translation": [1.2, 0.55, 0.6],
                      "rotation": facing([0.5, 0.0, -1.0])}),
        ),
    ];
    let lights = [
        (
            json!({"name": "warm spot", "type": "spot", "color": [1.0, 0.85, 0.6], "intensity": 14.0,
                "spot": {"innerConeAngle": 0.3, "outerConeAngle": 0.6}}),
            [-2.0, 4.0, 2.2],
            [0.35, -1.0, -0.6],
        ),
        (
            json!({"name": "blue point", "type": "point", "color": [0.3, 0.5, 1.0], "intensity": 3.0,
                "range": 3.5}),
            [2.2, 1.4, -1.2],
            [0.0, 0.0, -1.0],
        ),
        (
            json!({"name": "fill", "type": "directional", "color": [1.0, 1.0, 1.0], "intensity": 0.15}),
            [0.0, 0.0, 0.0],
            [-0.3, -1.0, -0.6],
        ),
    ];
    for (light, position, direction) in lights {
        let index = g.light(light);
        roots.push(g.node(json!({"name": format!("light {index}"), "translation": position,
            "rotation": facing(direction), "extensions": {"KHR_lights_punctual": {"light": index}}})));
    }
    let camera = g.add(
        "cameras",
        json!({"name": "view", "type": "perspective",
        "perspective": {"yfov": 0.7, "znear": 0.1, "zfar": 50.0}}),
    );
    roots.push(g.node(
        json!({"name": "camera", "camera": camera, "translation": [0.6, 3.2, 6.4],
        "rotation": facing([-0.4, -2.4, -6.4])}),
    ));
    g.scene(&roots);
    g
}

/// Every fixture, by name, as the validator test checks them.
pub fn all() -> Vec<(&'static str, Gltf)> {
    vec![
        ("cube_flat", cube_flat()),
        ("strips_and_fans", strips_and_fans()),
        ("sparse", sparse()),
        ("hierarchy", hierarchy()),
        ("cameras", cameras()),
        ("materials", materials()),
        ("first_scene", first_scene()),
        ("points_and_lines", points_and_lines()),
        ("showcase", showcase()),
        (
            "lit_ground",
            lit_ground(
                &[(
                    json!({"type": "spot", "intensity": 5.0, "range": 9.0,
                          "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.5}}),
                    [0.0, 3.0, 0.0],
                    [0.0, -1.0, 0.0],
                )],
                dielectric([0.7, 0.7, 0.7], 0.5, true),
            ),
        ),
    ]
}
