//! glTF import without a GPU: geometry (flat normals, strips, fans, index types, sparse accessors),
//! node hierarchies composed in f64, scene choice, materials through the metallic-roughness mapping,
//! KHR_lights_punctual lights, cameras and `--camera`, `mesh = "x.gltf"` and `include` in scene
//! files, and every refusal the issue lists, each naming the file and the element.

#[path = "common/gltf_fixtures.rs"]
mod gltf_fixtures;
#[path = "common/gltf_writer.rs"]
mod gltf_writer;

use std::path::{Path, PathBuf};

use glam::{DMat4, DQuat, DVec3};
use gltf_fixtures::{self as fixtures, Form};
use gltf_writer::{facing, Gltf};
use illum::scene::{CameraChoice, Cull, LightKind, Material, ModelOptions, Scene, SceneLoader};
use illum::Error;
use serde_json::json;

/// Files made from valid fixtures that must be refused: written only by these tests, never passed
/// to the validator (tests/gltf_validator.rs checks the fixtures themselves).
const INVALID_ON_PURPOSE: &[&str] = &[
    "draco",
    "basisu",
    "spec_gloss",
    "index_range",
    "outside",
    "cycle",
    "two_parents",
    "percent",
    "absolute",
    "http",
    "file_scheme",
    "range_zero",
    "cone_inverted",
    "glb_length",
    "claim",
];

fn write(dir: &Path, name: &str, gltf: &Gltf, form: Form) -> PathBuf {
    assert!(
        !INVALID_ON_PURPOSE.contains(&name) || !fixtures::all().iter().any(|(n, _)| *n == name),
        "fixture names and invalid names are distinct"
    );
    form.write(gltf, dir, name)
}

fn load(path: &Path) -> Scene {
    Scene::load(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn load_with(path: &Path, camera: CameraChoice) -> Result<Scene, Error> {
    SceneLoader::new().load_model(
        path,
        &ModelOptions {
            camera,
            ..ModelOptions::default()
        },
    )
}

fn v(p: [f32; 3]) -> DVec3 {
    glam::Vec3::from_array(p).as_dvec3()
}

#[test]
fn every_form_loads_the_same_scene() {
    let dir = tempfile::tempdir().expect("temp dir");
    let g = fixtures::cube_flat();
    let scenes: Vec<Scene> = [Form::Embedded, Form::Bin, Form::Glb]
        .into_iter()
        .enumerate()
        .map(|(i, form)| load(&write(dir.path(), &format!("cube{i}"), &g, form)))
        .collect();
    for s in &scenes[1..] {
        assert_eq!(s.meshes[0].positions, scenes[0].meshes[0].positions);
        assert_eq!(s.objects, scenes[0].objects);
        assert_eq!(s.camera, scenes[0].camera);
    }
}

#[test]
fn missing_normals_are_flat_and_trs_is_composed_in_f64() {
    let dir = tempfile::tempdir().expect("temp dir");
    let s = load(&write(
        dir.path(),
        "cube",
        &fixtures::cube_flat(),
        Form::Glb,
    ));
    let mesh = &s.meshes[0];
    // Flat: every triangle has its own three vertices, all with its face normal.
    assert_eq!((mesh.triangle_count(), mesh.positions.len()), (12, 36));
    for t in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| v(mesh.positions[i as usize]));
        let face = (b - a).cross(c - a).normalize();
        for &i in t {
            assert!(v(mesh.normals[i as usize]).abs_diff_eq(face, 1e-6));
        }
    }
    assert!(mesh.closed, "welded positions close the flat cube");
    assert_eq!(s.objects[0].cull, Cull::Back);
    let [x, y, z, w] = facing([1.0, -0.5, -1.0]).map(|c| f64::from(c as f32));
    let expected = DMat4::from_scale_rotation_translation(
        DVec3::new(1.0, 0.5, 1.0),
        DQuat::from_xyzw(x, y, z, w).normalize(),
        DVec3::Y,
    );
    assert!(s.objects[0].transform.abs_diff_eq(expected, 1e-15));
    // No lights: the light kit (key, fill, two back, head); no camera: the auto camera.
    assert_eq!(s.lights.len(), 5);
    assert_eq!(s.lights[0].kind, LightKind::Directional);
    assert_eq!(s.camera.fov_y_deg, 45.0);
    assert_eq!(s.camera.target.y, 1.0, "framed at the cube's centre");
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

#[test]
fn strips_fans_and_index_types_make_front_facing_triangles() {
    let dir = tempfile::tempdir().expect("temp dir");
    let s = load(&write(
        dir.path(),
        "strips",
        &fixtures::strips_and_fans(),
        Form::Bin,
    ));
    let mesh = &s.meshes[0];
    assert_eq!(mesh.parts.len(), 3);
    assert_eq!(mesh.triangle_count(), 6);
    for t in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| v(mesh.positions[i as usize]));
        let n = (b - a).cross(c - a);
        assert!(
            n.z > 0.0 && n.x == 0.0 && n.y == 0.0,
            "triangle {t:?} faces {n}"
        );
    }
    // Each square covers its unit cell once: area 1 per primitive.
    for part in &mesh.parts {
        let range = part.first_index as usize..(part.first_index + part.index_count) as usize;
        let area: f64 = mesh.indices[range]
            .chunks_exact(3)
            .map(|t| {
                let [a, b, c] = [t[0], t[1], t[2]].map(|i| v(mesh.positions[i as usize]));
                (b - a).cross(c - a).length() / 2.0
            })
            .sum();
        assert!((area - 1.0).abs() < 1e-12, "{area}");
    }
}

#[test]
fn sparse_accessors_substitute_values() {
    let dir = tempfile::tempdir().expect("temp dir");
    let s = load(&write(
        dir.path(),
        "sparse",
        &fixtures::sparse(),
        Form::Embedded,
    ));
    let positions = &s.meshes[0].positions;
    // Flat, so three vertices per triangle in order.
    assert_eq!(
        positions[..],
        [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0],
            [3.0, 0.0, 0.0],
            [2.0, 1.0, 0.0]
        ]
    );
}

#[test]
fn node_hierarchies_compose_parents_first_and_share_meshes() {
    let dir = tempfile::tempdir().expect("temp dir");
    let s = load(&write(
        dir.path(),
        "tree",
        &fixtures::hierarchy(),
        Form::Glb,
    ));
    assert_eq!(s.meshes.len(), 1, "one mesh, shared");
    let parent =
        DMat4::from_translation(DVec3::new(10.0, 0.0, 0.0)) * DMat4::from_scale(DVec3::splat(2.0));
    let first = parent * DMat4::from_translation(DVec3::Y);
    let expected = [
        first,
        first * DMat4::from_translation(DVec3::new(0.0, 0.0, 3.0)),
        parent * DMat4::from_scale(DVec3::new(-1.0, 1.0, 1.0)),
    ];
    let transforms: Vec<DMat4> = s.objects.iter().map(|o| o.transform).collect();
    assert_eq!(transforms, expected);
    assert!(
        s.objects[2].transform.determinant() < 0.0,
        "the mirrored child"
    );
}

#[test]
fn without_a_default_scene_the_first_is_drawn_and_without_scenes_every_root() {
    let dir = tempfile::tempdir().expect("temp dir");
    let s = load(&write(
        dir.path(),
        "scenes",
        &fixtures::first_scene(),
        Form::Glb,
    ));
    assert_eq!(s.objects.len(), 1);
    assert_eq!(s.objects[0].transform.w_axis.x, 1.0);
    let mut roots = fixtures::first_scene();
    roots.doc.as_object_mut().expect("object").remove("scenes");
    let s = load(&write(dir.path(), "roots", &roots, Form::Glb));
    assert_eq!(s.objects.len(), 2);
}

#[test]
fn materials_follow_the_metallic_roughness_mapping() {
    let dir = tempfile::tempdir().expect("temp dir");
    let s = load(&write(
        dir.path(),
        "materials",
        &fixtures::materials(),
        Form::Glb,
    ));
    let by_name = |name: &str| -> &Material {
        s.materials
            .iter()
            .find(|m| m.name == name)
            .unwrap_or_else(|| panic!("no material {name}"))
    };
    let gold = by_name("materials.glb:gold");
    assert_eq!(gold.diffuse, DVec3::ZERO);
    assert_eq!(
        gold.specular,
        DVec3::new(1.0, 0.800000011920929, 0.30000001192092896)
    );
    // r = 0.25: 2 / r^4 - 2 = 510.
    assert_eq!(gold.shininess, 510.0);
    let specular = by_name("materials.glb:materials[1]");
    assert_eq!(specular.diffuse, DVec3::splat(0.5));
    // k_a = min(k_d + k_s, 1).
    assert_eq!(specular.ambient, DVec3::new(0.7, 0.6, 0.5));
    // min(0.04 * [10, 5, 0], 1) * 0.5; roughness 1: shininess clamped to 1.
    assert_eq!(specular.specular, DVec3::new(0.2, 0.1, 0.0));
    assert_eq!(specular.shininess, 1.0);
    let glowing = by_name("materials.glb:materials[2]");
    assert_eq!(glowing.emission, DVec3::new(4.0, 2.0, 1.0));
    // glTF's defaults: base colour 1, metallic 1, roughness 1.
    assert_eq!(glowing.diffuse, DVec3::ZERO);
    // The primitive without material gets the contract's default material, not glTF's metal.
    let last = &s.objects[4];
    assert_eq!(
        s.materials[last.part_materials[0]],
        Material::opengl_default("default")
    );
    let messages: Vec<&str> = s.warnings.iter().map(|w| w.message.as_str()).collect();
    // The texture is read (the decal's base colour map); BLEND is drawn opaque, with a warning.
    assert_eq!(messages.len(), 1, "{messages:?}");
    assert!(
        messages[0].contains("alphaMode BLEND") && messages[0].contains("materials[3]"),
        "{messages:?}"
    );
    let decal = by_name("materials.glb:decal");
    assert!(decal.surface.maps.diffuse.is_some());
    assert!(s.warnings.iter().all(|w| w.path.ends_with("materials.glb")));
}

#[test]
fn lights_are_converted_with_intensity_range_and_cones() {
    let dir = tempfile::tempdir().expect("temp dir");
    let g = fixtures::lit_ground(
        &[
            (
                json!({"type": "spot", "color": [1.0, 0.5, 0.25], "intensity": 4.0, "range": 9.0,
                    "spot": {"innerConeAngle": 0.25, "outerConeAngle": 0.5}}),
                [1.0, 3.0, -2.0],
                [0.0, -1.0, 0.0],
            ),
            (
                json!({"type": "point", "intensity": 2.0}),
                [0.0, 1.0, 0.0],
                [0.0, 0.0, -1.0],
            ),
            (
                json!({"type": "directional", "intensity": 0.5}),
                [5.0, 5.0, 5.0],
                [1.0, -1.0, 0.0],
            ),
        ],
        fixtures::dielectric([0.5, 0.5, 0.5], 0.5, false),
    );
    let s = load(&write(dir.path(), "lights", &g, Form::Glb));
    assert_eq!(s.lights.len(), 3, "the file's lights, no default rig");
    let spot = &s.lights[0];
    assert_eq!(spot.kind, LightKind::Spot);
    assert_eq!(spot.color, DVec3::new(4.0, 2.0, 1.0));
    assert_eq!(spot.attenuation, DVec3::Z);
    assert_eq!(spot.range, Some(9.0));
    assert_eq!(spot.exponent, 0.0);
    assert_eq!(spot.cutoff_deg, f64::from(0.5f32).to_degrees());
    assert_eq!(spot.inner_cutoff_deg, Some(f64::from(0.25f32).to_degrees()));
    assert!(spot.position.abs_diff_eq(DVec3::new(1.0, 3.0, -2.0), 1e-12));
    assert!(
        spot.direction.abs_diff_eq(DVec3::NEG_Y, 1e-7),
        "{}",
        spot.direction
    );
    let point = &s.lights[1];
    assert_eq!(
        (point.kind, point.color, point.range),
        (LightKind::Point, DVec3::splat(2.0), None)
    );
    assert_eq!(point.inner_cutoff_deg, None);
    let sun = &s.lights[2];
    assert_eq!(
        (sun.kind, sun.color),
        (LightKind::Directional, DVec3::splat(0.5))
    );
    assert!(sun
        .direction
        .abs_diff_eq(DVec3::new(1.0, -1.0, 0.0).normalize(), 1e-7));
    // The file's camera, looking down at the ground.
    assert!(s.camera.eye.abs_diff_eq(DVec3::new(0.0, 6.0, 3.0), 1e-12));
    assert_eq!(s.camera.fov_y_deg, f64::from(0.9f32).to_degrees());
    assert_eq!(
        (s.camera.near, s.camera.far),
        (f64::from(0.1f32), Some(100.0))
    );
}

#[test]
fn cameras_are_chosen_by_default_index_name_or_auto() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = write(dir.path(), "cameras", &fixtures::cameras(), Form::Glb);
    // The lowest index, though its node comes second.
    let s = load(&path);
    assert!(s.camera.eye.abs_diff_eq(DVec3::new(0.0, 0.0, 5.0), 1e-12));
    assert_eq!(s.camera.fov_y_deg, f64::from(0.5f32).to_degrees());
    assert_eq!((s.camera.near, s.camera.far), (0.25, Some(50.0)));
    let by_index = load_with(&path, CameraChoice::Index(1)).expect("camera 1");
    assert_eq!((by_index.camera.eye.z, by_index.camera.far), (8.0, None));
    let by_node_name = load_with(&path, CameraChoice::Name("back".into())).expect("node name");
    assert_eq!(by_node_name.camera, by_index.camera);
    let by_name = load_with(&path, CameraChoice::Name("near".into())).expect("name");
    assert_eq!(by_name.camera, s.camera);
    let auto = load_with(&path, CameraChoice::Auto).expect("auto");
    assert_eq!(auto.camera.fov_y_deg, 45.0);
    for (choice, needles) in [
        (
            CameraChoice::Index(2),
            &["cameras[2]", "orthographic", "--camera auto"][..],
        ),
        (
            CameraChoice::Index(7),
            &["--camera 7", "cameras[7]", "0 (\"near\")", "1 (\"back\")"][..],
        ),
        (
            CameraChoice::Name("side".into()),
            &["--camera side", "no camera is named \"side\""][..],
        ),
    ] {
        let error = load_with(&path, choice).expect_err("refused").to_string();
        assert!(error.starts_with(&path.display().to_string()), "{error}");
        for needle in needles {
            assert!(error.contains(needle), "{error} lacks {needle}");
        }
    }
    // An orthographic default is refused unless auto is asked for.
    let mut ortho = fixtures::cameras();
    ortho.doc["cameras"][0] = ortho.doc["cameras"][2].clone();
    let ortho_path = write(dir.path(), "ortho", &ortho, Form::Glb);
    assert!(Scene::load(&ortho_path).is_err());
    assert!(load_with(&ortho_path, CameraChoice::Auto).is_ok());
}

#[test]
fn points_and_lines_alone_are_nothing_to_draw() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = write(
        dir.path(),
        "points",
        &fixtures::points_and_lines(),
        Form::Glb,
    );
    let error = Scene::load(&path).expect_err("refused").to_string();
    assert!(
        error.contains("nothing to draw") && error.contains("2 point or line primitive(s)"),
        "{error}"
    );
}

#[test]
fn a_scene_file_places_gltf_meshes_under_objects_and_includes_scenes() {
    let dir = tempfile::tempdir().expect("temp dir");
    write(dir.path(), "tree", &fixtures::hierarchy(), Form::Glb);
    let lit = fixtures::lit_ground(
        &[(
            json!({"type": "point", "intensity": 2.0}),
            [0.0, 1.0, 0.0],
            [0.0, 0.0, -1.0],
        )],
        fixtures::dielectric([0.5, 0.5, 0.5], 0.5, true),
    );
    write(dir.path(), "lit", &lit, Form::Embedded);
    let scene = dir.path().join("scene.toml");
    let text = "[materials.steel]\nspecular = [1, 1, 1]\n\
                [[objects]]\nmesh = \"tree.glb\"\ntranslate = [0, 0, -5]\nmaterial = \"steel\"\ncull = \"none\"\n\
                [[objects]]\nmesh = \"tree.glb\"\nscale = 3\n";
    std::fs::write(&scene, text).expect("write");
    let s = load(&scene);
    assert_eq!(s.objects.len(), 6);
    assert_eq!(s.meshes.len(), 1, "the file is loaded once");
    let tree = load(&dir.path().join("tree.glb"));
    for (k, o) in s.objects[..3].iter().enumerate() {
        let expected =
            DMat4::from_translation(DVec3::new(0.0, 0.0, -5.0)) * tree.objects[k].transform;
        assert_eq!(o.transform, expected);
        assert_eq!((o.cull, &o.part_materials[..]), (Cull::None, &[0][..]));
    }
    for (k, o) in s.objects[3..].iter().enumerate() {
        assert_eq!(
            o.transform,
            DMat4::from_scale(DVec3::splat(3.0)) * tree.objects[k].transform
        );
        assert_eq!(o.cull, Cull::Back);
        assert_eq!(
            s.materials[o.part_materials[0]],
            Material::opengl_default("default")
        );
    }
    assert_eq!(s.lights.len(), 0, "mesh = takes no lights");

    let include = dir.path().join("include.toml");
    std::fs::write(
        &include,
        "include = \"lit.gltf\"\n[[lights]]\ntype = \"directional\"\n\
                              [[objects]]\nmesh = \"cube\"\n",
    )
    .expect("write");
    let s = load(&include);
    assert_eq!(s.objects.len(), 2);
    assert_eq!(s.objects[0].cull, Cull::None, "doubleSided");
    assert_eq!(
        s.lights.iter().map(|l| l.kind).collect::<Vec<_>>(),
        [LightKind::Point, LightKind::Directional]
    );
    assert!(
        s.camera.eye.abs_diff_eq(DVec3::new(0.0, 6.0, 3.0), 1e-12),
        "the included camera"
    );
    std::fs::write(
        &include,
        "include = \"lit.gltf\"\n[camera]\neye = [1, 2, 3]\n",
    )
    .expect("write");
    assert_eq!(
        load(&include).camera.eye,
        DVec3::new(1.0, 2.0, 3.0),
        "the file's camera wins"
    );
    std::fs::write(&include, "include = \"tree.toml\"\n").expect("write");
    let error = Scene::load(&include).expect_err("refused").to_string();
    assert!(
        error.contains("include: \"tree.toml\" is not a glTF file"),
        "{error}"
    );
}

/// Loads `gltf` written as `name` and returns the error, asserting it names the file, `at`, and
/// each of `needles`, and that it is an `Error::Model`.
fn refused(dir: &Path, name: &str, gltf: &Gltf, at: &str, needles: &[&str]) {
    assert!(
        INVALID_ON_PURPOSE.contains(&name),
        "{name} must be listed as invalid on purpose"
    );
    let path = write(dir, name, gltf, Form::Embedded);
    let error = Scene::load(&path).expect_err(name);
    assert!(matches!(error, Error::Model { .. }), "{name}: {error:?}");
    let shown = error.to_string();
    assert!(
        shown.starts_with(&format!("{}: {at}", path.display())),
        "{name}: {shown}"
    );
    for needle in needles {
        assert!(shown.contains(needle), "{name}: {shown} lacks {needle}");
    }
}

#[test]
fn unsupported_required_extensions_are_refused_by_name() {
    let dir = tempfile::tempdir().expect("temp dir");
    for (name, extension) in [
        ("draco", "KHR_draco_mesh_compression"),
        ("basisu", "KHR_texture_basisu"),
        ("spec_gloss", "KHR_materials_pbrSpecularGlossiness"),
    ] {
        let mut g = fixtures::cube_flat();
        g.doc["extensionsUsed"] = json!([extension]);
        g.doc["extensionsRequired"] = json!([extension]);
        refused(
            dir.path(),
            name,
            &g,
            "extensionsRequired[0]",
            &[extension, "does not support"],
        );
    }
    // KHR_materials_specular may be required (the crate's own list lacks it), and so may what
    // illum draws: texture transforms, unlit materials, quantized, compressed and instanced meshes.
    for extension in [
        "KHR_materials_specular",
        "KHR_texture_transform",
        "KHR_materials_unlit",
        "KHR_mesh_quantization",
        "EXT_meshopt_compression",
        "EXT_mesh_gpu_instancing",
    ] {
        let mut g = fixtures::materials();
        g.doc["extensionsRequired"] = json!([extension]);
        let name = format!("{extension}_required");
        let loaded = Scene::load(&write(dir.path(), &name, &g, Form::Glb));
        assert!(loaded.is_ok(), "{extension}: {loaded:?}");
    }
}

#[test]
fn bad_indices_accessors_and_hierarchies_are_refused_by_element() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut g = fixtures::cube_flat();
    // The index accessor is accessors[1] (positions are [0]); its view is bufferViews[1].
    let view = g.doc["accessors"][1]["bufferView"].as_u64().expect("view") as usize;
    let offset = g.doc["bufferViews"][view]["byteOffset"]
        .as_u64()
        .expect("offset") as usize;
    g.bin[offset..offset + 2].copy_from_slice(&77u16.to_le_bytes());
    refused(
        dir.path(),
        "index_range",
        &g,
        "meshes[0].primitives[0].indices",
        &[
            "index 77 (entry 0 of accessors[1]) is out of range",
            "24 vertices",
        ],
    );

    let mut g = fixtures::cube_flat();
    g.doc["accessors"][0]["byteOffset"] = json!(4096);
    refused(
        dir.path(),
        "outside",
        &g,
        "accessors[0]",
        &["lie outside bufferViews[0]"],
    );

    // A view-less accessor claiming 2^27 zeros in a file of a few hundred bytes (2^30 would be
    // refused sooner, by the drawn-triangles budget: tests/fuzz_import.rs).
    let mut g = fixtures::sparse();
    g.doc["accessors"][1]["count"] = json!(1 << 27);
    refused(
        dir.path(),
        "claim",
        &g,
        "accessors[1]",
        &[
            "134217728 elements without a bufferView",
            "exceed what this file's size allows",
        ],
    );

    let mut g = fixtures::hierarchy();
    g.doc["nodes"][0]["children"] = json!([3]);
    refused(dir.path(), "cycle", &g, "nodes[", &["cycle"]);

    let mut g = fixtures::hierarchy();
    g.doc["nodes"][2]["children"] = json!([0]);
    refused(
        dir.path(),
        "two_parents",
        &g,
        "nodes[2].children[0]",
        &["already has a parent, nodes[1]"],
    );
}

#[test]
fn buffer_uris_are_checked_before_loading() {
    let dir = tempfile::tempdir().expect("temp dir");
    for (name, uri, needle) in [
        ("percent", "cube%FF.bin", "does not decode to UTF-8"),
        ("absolute", "/etc/passwd", "absolute path"),
        (
            "http",
            "http://example.com/cube.bin",
            "URI scheme \"http\" is not supported",
        ),
        ("file_scheme", "file:///etc/passwd", "URI scheme \"file\""),
    ] {
        let mut g = fixtures::cube_flat();
        let mut doc = serde_json::from_str::<serde_json::Value>(&g.embedded()).expect("json");
        doc["buffers"][0]["uri"] = json!(uri);
        g.doc = doc;
        g.bin.clear(); // keep the edited buffer list
        refused(dir.path(), name, &g, "buffers[0].uri", &[needle]);
    }
}

#[test]
fn bad_light_values_name_the_light() {
    let dir = tempfile::tempdir().expect("temp dir");
    let light = |l: serde_json::Value| {
        fixtures::lit_ground(
            &[(l, [0.0, 2.0, 0.0], [0.0, -1.0, 0.0])],
            fixtures::dielectric([0.5, 0.5, 0.5], 0.5, false),
        )
    };
    refused(
        dir.path(),
        "range_zero",
        &light(json!({"type": "point", "range": 0.0})),
        "extensions.KHR_lights_punctual.lights[0].range",
        &["must be > 0"],
    );
    refused(
        dir.path(),
        "cone_inverted",
        &light(json!({"type": "spot", "spot": {"innerConeAngle": 0.6, "outerConeAngle": 0.5}})),
        "extensions.KHR_lights_punctual.lights[0].spot.innerConeAngle",
        &["innerConeAngle < outerConeAngle"],
    );
}

#[test]
fn a_glb_whose_header_lies_is_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut bytes = fixtures::cube_flat().glb();
    bytes[8..12].copy_from_slice(&5u32.to_le_bytes());
    let path = dir.path().join("glb_length.glb");
    assert!(INVALID_ON_PURPOSE.contains(&"glb_length"));
    std::fs::write(&path, &bytes).expect("write");
    let error = Scene::load(&path).expect_err("refused").to_string();
    assert!(
        error.contains("not a valid GLB file") && error.contains("length of 5"),
        "{error}"
    );
}
