//! Scene files against the contract (`docs/scene-format.md`): the defaults, TOML and JSON agreeing, and
//! every kind of invalid file failing with a message that names the file, the key and what is allowed.
//! No GPU involved.

use std::path::Path;

use glam::{DMat4, DVec3, DVec4};
use illum::scene::{
    Cull, DepthMode, LightKind, Material, Mesh, OutputFormat, Scene, ShadingModel, ShadingRate,
};
use illum::Error;

const FILE: &str = "scenes/test.toml";

fn parse(text: &str) -> Result<Scene, Error> {
    Scene::from_str(text, Path::new(FILE))
}

fn scene(text: &str) -> Scene {
    match parse(text) {
        Ok(scene) => scene,
        Err(e) => panic!("expected a valid scene, got: {e}"),
    }
}

/// Asserts `text` fails with a value error at `key`, and that the printed message names the file, the
/// key, and contains every one of `parts`.
fn value_error(text: &str, key: &str, parts: &[&str]) {
    let error = match parse(text) {
        Ok(_) => panic!("expected an error at {key} for:\n{text}"),
        Err(e) => e,
    };
    let shown = error.to_string();
    match &error {
        Error::SceneValue { key: k, .. } => assert_eq!(k, key, "wrong key in: {shown}"),
        other => panic!("expected SceneValue at {key}, got {other:?}"),
    }
    assert!(shown.starts_with(&format!("{FILE}: {key}: ")), "{shown}");
    for part in parts {
        assert!(shown.contains(part), "{shown:?} lacks {part:?}");
    }
}

/// Asserts `text` (parsed as `file`) fails with a syntax error whose message contains every one of
/// `parts`.
fn syntax_error(text: &str, file: &str, parts: &[&str]) {
    let error = match Scene::from_str(text, Path::new(file)) {
        Ok(_) => panic!("expected a syntax error for:\n{text}"),
        Err(e) => e,
    };
    let shown = error.to_string();
    assert!(matches!(error, Error::SceneSyntax { .. }), "{error:?}");
    assert!(shown.starts_with(&format!("{file}: ")), "{shown}");
    for part in parts {
        assert!(shown.contains(part), "{shown:?} lacks {part:?}");
    }
}

const ONE_OBJECT: &str = "[[objects]]\nmesh = \"sphere\"\n";

#[test]
fn a_minimal_scene_takes_every_default() {
    let s = scene(ONE_OBJECT);
    assert_eq!(s.source, Path::new(FILE));
    assert_eq!((s.image.width, s.image.height), (640, 480));
    assert_eq!(s.image.format, None);
    assert_eq!(s.image.samples, 1);
    assert_eq!(s.image.background, DVec3::ZERO);

    assert_eq!(s.camera.eye, DVec3::new(0.0, 0.0, 5.0));
    assert_eq!(s.camera.target, DVec3::ZERO);
    assert_eq!(s.camera.up, DVec3::Y);
    assert_eq!(s.camera.fov_y_deg, 45.0);
    assert_eq!(s.camera.near, 0.1);
    assert_eq!(s.camera.far, None);
    assert_eq!(s.camera.depth, DepthMode::Reversed);

    assert_eq!(s.shading.model, ShadingModel::BlinnPhong);
    assert_eq!(s.shading.rate, ShadingRate::Fragment);
    assert_eq!(s.shading.ambient, DVec3::splat(0.2));
    assert!(s.shading.local_viewer);

    // The object has no material: the OpenGL default is added, and only it.
    assert_eq!(s.materials, vec![Material::opengl_default("default")]);
    assert_eq!(s.meshes, vec![Mesh::sphere()]);
    assert_eq!(s.objects.len(), 1);
    let o = &s.objects[0];
    assert_eq!(
        (o.mesh, o.transform, o.cull),
        (0, DMat4::IDENTITY, Cull::Back)
    );
    assert_eq!(o.part_materials, vec![0]);
    assert!(s.lights.is_empty());
    assert_eq!(s.aspect(), 640.0 / 480.0);
}

#[test]
fn a_light_and_a_material_with_only_required_keys_take_the_defaults() {
    let s = scene("[materials.m]\n[[objects]]\nmesh = \"cube\"\nmaterial = \"m\"\n[[lights]]\ntype = \"spot\"\n");
    assert_eq!(s.materials, vec![Material::opengl_default("m")]);
    assert_eq!(s.objects[0].part_materials, vec![0]);
    let l = &s.lights[0];
    assert_eq!(l.kind, LightKind::Spot);
    assert_eq!(l.color, DVec3::ONE);
    assert_eq!(l.direction, DVec3::NEG_Z);
    assert_eq!(l.position, DVec3::ZERO);
    assert_eq!(l.attenuation, DVec3::X);
    assert_eq!((l.cutoff_deg, l.exponent), (180.0, 0.0));
    assert_eq!(l.cos_cutoff(), None);
}

#[test]
fn an_empty_file_is_a_valid_empty_scene() {
    let s = scene("");
    assert!(s.objects.is_empty() && s.meshes.is_empty() && s.materials.is_empty());
}

const FULL_TOML: &str = r#"
[image]
width = 320
height = 200
format = "rgba32f"
samples = 4
background = [0.1, 0.2, 0.3]

[camera]
eye = [1, 2, 3]
target = [0, 0.5, 0]
up = [0, 2, 0]
fov_y = 60
near = 0.5
far = 40
depth = "standard"

[shading]
model = "phong"
rate = "vertex"
ambient = [0.1, 0, 0.05]
local_viewer = false

[materials.gold]
ambient = [0.25, 0.2, 0.07]
diffuse = [0.75, 0.6, 0.2]
specular = [0.6, 0.55, 0.37]
shininess = 51.2
emission = [0, 0, 0.1]

[materials.chalk]
diffuse = [0.9, 0.9, 0.9]

[[objects]]
mesh = "cube"
material = "gold"
translate = [1, 0, -2]
rotate = [10, 20, 30]
scale = [1, 2, 0.5]
cull = "none"

[[objects]]
mesh = "plane"
material = "chalk"
scale = 4

[[objects]]
mesh = "cube"
cull = "back"

[[lights]]
type = "directional"
direction = [0, -2, 0]
color = [2, 2, 2]

[[lights]]
type = "point"
position = [0, 3, 0]
attenuation = [1, 0.1, 0.01]

[[lights]]
type = "spot"
position = [0, 5, 0]
direction = [0, -1, 0]
cutoff = 90
exponent = 4
"#;

const FULL_JSON: &str = r#"{
  "image": { "width": 320, "height": 200, "format": "rgba32f", "samples": 4,
             "background": [0.1, 0.2, 0.3] },
  "camera": { "eye": [1, 2, 3], "target": [0, 0.5, 0], "up": [0, 2, 0], "fov_y": 60,
              "near": 0.5, "far": 40, "depth": "standard" },
  "shading": { "model": "phong", "rate": "vertex", "ambient": [0.1, 0, 0.05],
               "local_viewer": false },
  "materials": {
    "chalk": { "diffuse": [0.9, 0.9, 0.9] },
    "gold": { "ambient": [0.25, 0.2, 0.07], "diffuse": [0.75, 0.6, 0.2],
              "specular": [0.6, 0.55, 0.37], "shininess": 51.2, "emission": [0, 0, 0.1] }
  },
  "objects": [
    { "mesh": "cube", "material": "gold", "translate": [1, 0, -2], "rotate": [10, 20, 30],
      "scale": [1, 2, 0.5], "cull": "none" },
    { "mesh": "plane", "material": "chalk", "scale": 4 },
    { "mesh": "cube", "cull": "back" }
  ],
  "lights": [
    { "type": "directional", "direction": [0, -2, 0], "color": [2, 2, 2] },
    { "type": "point", "position": [0, 3, 0], "attenuation": [1, 0.1, 0.01] },
    { "type": "spot", "position": [0, 5, 0], "direction": [0, -1, 0], "cutoff": 90, "exponent": 4 }
  ]
}"#;

#[test]
fn toml_and_json_give_the_same_scene() {
    let t = scene(FULL_TOML);
    let j = match Scene::from_str(FULL_JSON, Path::new("scenes/test.json")) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    assert_eq!(t.image, j.image);
    assert_eq!(t.camera, j.camera);
    assert_eq!(t.shading, j.shading);
    assert_eq!(t.materials, j.materials);
    assert_eq!(t.meshes, j.meshes);
    assert_eq!(t.objects, j.objects);
    assert_eq!(t.lights, j.lights);

    // And the values are the ones written.
    assert_eq!(t.image.format, Some(OutputFormat::Rgba32f));
    assert_eq!(
        (t.image.width, t.image.height, t.image.samples),
        (320, 200, 4)
    );
    assert_eq!(t.camera.up, DVec3::Y, "up is stored normalised");
    assert_eq!(
        (t.camera.far, t.camera.depth),
        (Some(40.0), DepthMode::Standard)
    );
    assert_eq!(
        (t.shading.model, t.shading.rate),
        (ShadingModel::Phong, ShadingRate::Vertex)
    );
    assert!(!t.shading.local_viewer);
    // Materials in name order, then the default (the third object uses it).
    let names: Vec<&str> = t.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["chalk", "gold", "default"]);
    assert_eq!(t.materials[1].shininess, 51.2);
    assert_eq!(
        t.materials[0].ambient,
        DVec3::splat(0.2),
        "an omitted key takes its default"
    );
    // Two built-ins, each created once: cube (objects 0 and 2) and plane.
    assert_eq!(t.meshes.len(), 2);
    assert_eq!(
        [t.objects[0].mesh, t.objects[1].mesh, t.objects[2].mesh],
        [0, 1, 0]
    );
    assert_eq!(
        [t.objects[0].cull, t.objects[1].cull, t.objects[2].cull],
        [Cull::None, Cull::None, Cull::Back]
    );
    assert_eq!(
        [
            &t.objects[0].part_materials,
            &t.objects[1].part_materials,
            &t.objects[2].part_materials
        ],
        [&vec![1], &vec![0], &vec![2]]
    );
    assert_eq!(
        t.lights[0].direction,
        DVec3::NEG_Y,
        "directions are normalised"
    );
    assert_eq!(t.lights[2].cos_cutoff(), Some(0.0));
}

#[test]
fn cull_auto_follows_the_mesh_closedness() {
    let s = scene(
        "[[objects]]\nmesh = \"plane\"\n[[objects]]\nmesh = \"cube\"\n\
         [[objects]]\nmesh = \"sphere\"\ncull = \"none\"\n[[objects]]\nmesh = \"plane\"\ncull = \"back\"\n",
    );
    let culls: Vec<Cull> = s.objects.iter().map(|o| o.cull).collect();
    assert_eq!(culls, [Cull::None, Cull::Back, Cull::None, Cull::Back]);
    assert_eq!(s.meshes.len(), 3);
}

#[test]
fn the_transform_is_t_rz_ry_rx_s() {
    let s = scene(
        "[[objects]]\nmesh = \"cube\"\nscale = [2, 1, 1]\nrotate = [0, 0, 90]\ntranslate = [1, 1, 1]\n\
         [[objects]]\nmesh = \"cube\"\nrotate = [90, 90, 0]\n",
    );
    let apply = |i: usize, p: DVec3| (s.objects[i].transform * DVec4::from((p, 1.0))).truncate();
    // (1,0,0) -> scale (2,0,0) -> Rz 90 (0,2,0) -> translate (1,3,1).
    assert!(apply(0, DVec3::X).abs_diff_eq(DVec3::new(1.0, 3.0, 1.0), 1e-12));
    // Rx first: (0,1,0) -> (0,0,1), then Ry: -> (1,0,0). (Ry first would give (0,0,1).)
    assert!(apply(1, DVec3::Y).abs_diff_eq(DVec3::X, 1e-12));
}

#[test]
fn unknown_keys_are_named_with_their_line() {
    syntax_error(
        "[camera]\nfov = 45\n",
        FILE,
        &["unknown field `fov`", "line 2", "fov_y"],
    );
    syntax_error(
        "[image]\nwidth = 1\n\n[imgae]\n",
        FILE,
        &["unknown field `imgae`", "line 4"],
    );
    syntax_error(
        "[[objects]]\nmesh = \"cube\"\ncolour = [1, 0, 0]\n",
        FILE,
        &["unknown field `colour`", "line 3"],
    );
    syntax_error(
        "[[lights]]\ntype = \"point\"\nradius = 5\n",
        FILE,
        &["unknown field `radius`", "line 3"],
    );
    syntax_error(
        "[materials.m]\nshine = 5\n",
        FILE,
        &["unknown field `shine`", "line 2"],
    );
    syntax_error(
        "{\n  \"camera\": {\n    \"fovy\": 45\n  }\n}",
        "scenes/test.json",
        &["unknown field `fovy`", "line 3"],
    );
}

#[test]
fn malformed_syntax_names_line_and_column() {
    syntax_error(
        "[image]\nwidth = 640\nheight = = 3\n",
        FILE,
        &["line 3", "column"],
    );
    syntax_error("[image\n", FILE, &["line 1", "column"]);
    syntax_error(
        "{ \"image\": { \"width\": 640, } }",
        "scenes/test.json",
        &["line 1", "column"],
    );
}

#[test]
fn wrong_types_and_missing_required_keys_are_syntax_errors() {
    syntax_error(
        "[[objects]]\nscale = 2\n",
        FILE,
        &["missing field `mesh`", "line 1"],
    );
    syntax_error(
        "[[lights]]\ncolor = [1, 1, 1]\n",
        FILE,
        &["missing field `type`"],
    );
    syntax_error(
        "[[lights]]\ntype = \"area\"\n",
        FILE,
        &["unknown variant `area`", "point", "line 2"],
    );
    syntax_error(
        "[[objects]]\nmesh = \"cube\"\nscale = [1, 2]\n",
        FILE,
        &["a number or an array of three numbers", "line 3"],
    );
    syntax_error("[camera]\neye = [1, 2]\n", FILE, &["line 2", "3"]);
    syntax_error("[image]\nwidth = 640.5\n", FILE, &["line 2", "i64"]);
}

#[test]
fn non_finite_numbers_are_rejected() {
    value_error(
        "[camera]\nfov_y = nan\n",
        "camera.fov_y",
        &["NaN is not a finite number"],
    );
    value_error(
        "[camera]\nfar = inf\n",
        "camera.far",
        &["inf is not a finite number"],
    );
    value_error(
        "[camera]\neye = [0, -inf, 5]\n",
        "camera.eye",
        &["[0, -inf, 5]", "finite"],
    );
    value_error(
        "[[lights]]\ntype = \"point\"\ncolor = [1, nan, 1]\n",
        "lights[0].color",
        &["[1, NaN, 1] is not finite"],
    );
    value_error(
        "[[objects]]\nmesh = \"cube\"\nscale = nan\n",
        "objects[0].scale",
        &["NaN", "finite"],
    );
    value_error(
        "[[objects]]\nmesh = \"cube\"\nrotate = [0, inf, 0]\n",
        "objects[0].rotate",
        &["inf"],
    );
    value_error(
        "[materials.m]\nshininess = -nan\n",
        "materials.m.shininess",
        &["NaN"],
    );
}

#[test]
fn negative_values_are_rejected() {
    let ge0 = "every component must be >= 0";
    value_error(
        "[image]\nbackground = [0, -0.5, 0]\n",
        "image.background",
        &["[0, -0.5, 0]", ge0],
    );
    value_error(
        "[shading]\nambient = [-1, 0, 0]\n",
        "shading.ambient",
        &["[-1, 0, 0]", ge0],
    );
    value_error(
        "[materials.gold]\nshininess = -1\n",
        "materials.gold.shininess",
        &["-1", "must be >= 0"],
    );
    value_error(
        "[materials.gold]\ndiffuse = [0.5, -0.1, 0]\n",
        "materials.gold.diffuse",
        &[ge0],
    );
    value_error(
        "[materials.gold]\nemission = [0, 0, -2]\n",
        "materials.gold.emission",
        &[ge0],
    );
    value_error(
        "[materials.\"my gold\"]\nspecular = [-1, 0, 0]\n",
        "materials.\"my gold\".specular",
        &[ge0],
    );
    value_error(
        "[[lights]]\ntype = \"point\"\ncolor = [1, -1, 1]\n",
        "lights[0].color",
        &[ge0],
    );
    value_error(
        "[[lights]]\ntype = \"spot\"\nexponent = -2\n",
        "lights[0].exponent",
        &["-2", ">= 0"],
    );
    value_error(
        "[[lights]]\ntype = \"point\"\nattenuation = [1, -0.1, 0]\n",
        "lights[0].attenuation",
        &["[1, -0.1, 0]", ge0],
    );
}

#[test]
fn out_of_range_values_name_the_range() {
    value_error(
        "[image]\nwidth = 0\n",
        "image.width",
        &["0 is out of range", "1..=16384"],
    );
    value_error(
        "[image]\nheight = 16385\n",
        "image.height",
        &["16385", "1..=16384"],
    );
    value_error(
        "[image]\nwidth = -640\n",
        "image.width",
        &["-640", "1..=16384"],
    );
    value_error(
        "[image]\nsamples = 3\n",
        "image.samples",
        &["3", "1, 2, 4 or 8"],
    );
    value_error(
        "[camera]\nfov_y = 0\n",
        "camera.fov_y",
        &["0 is out of range", "0 < fov_y < 180"],
    );
    value_error(
        "[camera]\nfov_y = 180\n",
        "camera.fov_y",
        &["180", "0 < fov_y < 180"],
    );
    value_error(
        "[camera]\nnear = 0\n",
        "camera.near",
        &["0 is out of range", "> 0"],
    );
    value_error(
        "[camera]\nnear = 1\nfar = 0.5\n",
        "camera.far",
        &["0.5", "> camera.near (1)"],
    );
    value_error(
        "[[lights]]\ntype = \"spot\"\ncutoff = 120\n",
        "lights[0].cutoff",
        &["120 is out of range: must be in 0..=90 or exactly 180"],
    );
    value_error(
        "[[lights]]\ntype = \"spot\"\ncutoff = -1\n",
        "lights[0].cutoff",
        &["-1", "0..=90"],
    );
    value_error(
        "[[lights]]\ntype = \"point\"\nattenuation = [0, 0, 0]\n",
        "lights[0].attenuation",
        &["[0, 0, 0]", "k_c, k_l, k_q must be > 0"],
    );
    value_error(
        "[[lights]]\ntype = \"directional\"\n[[lights]]\ntype = \"spot\"\ndirection = [0, 0, 0]\n",
        "lights[1].direction",
        &["[0, 0, 0]", "non-zero"],
    );
    // The boundaries themselves are valid.
    let s = scene(
        "[image]\nwidth = 16384\nheight = 1\nsamples = 8\n[camera]\nfov_y = 179.9\n\
         [[lights]]\ntype = \"spot\"\ncutoff = 0\n[[lights]]\ntype = \"spot\"\ncutoff = 90\n",
    );
    assert_eq!((s.image.width, s.image.height), (16384, 1));
    assert_eq!(s.lights[1].cutoff_deg, 90.0);
}

#[test]
fn a_zero_or_unrepresentable_scale_is_an_error() {
    let singular = "a zero scale makes the transform singular";
    value_error(
        "[[objects]]\nmesh = \"cube\"\nscale = 0\n",
        "objects[0].scale",
        &["0 is out of range", singular],
    );
    value_error(
        "[[objects]]\nmesh = \"sphere\"\n[[objects]]\nmesh = \"cube\"\nscale = [1, 0, 1]\n",
        "objects[1].scale",
        &["[1, 0, 1]", singular],
    );
    value_error(
        "[[objects]]\nmesh = \"cube\"\nscale = 1e-120\n",
        "objects[0].scale",
        &["1e-120", "inverted"],
    );
    // A negative scale (a mirror) is invertible and fine.
    let s = scene("[[objects]]\nmesh = \"cube\"\nscale = [-1, 1, 1]\n");
    assert!(s.objects[0].transform.determinant() < 0.0);
}

#[test]
fn a_degenerate_camera_is_an_error() {
    value_error(
        "[camera]\neye = [1, 2, 3]\ntarget = [1, 2, 3]\n",
        "camera.target",
        &["[1, 2, 3]", "equals camera.eye"],
    );
    value_error(
        "[camera]\nup = [0, 0, 0]\n",
        "camera.up",
        &["[0, 0, 0]", "non-zero"],
    );
    value_error(
        "[camera]\neye = [0, 5, 0]\ntarget = [0, 0, 0]\n",
        "camera.up",
        &["[0, 1, 0] is parallel to the view direction (target - eye = [0, -5, 0])"],
    );
    value_error(
        "[camera]\neye = [0, 0, 5]\nup = [0, 0, -3]\n",
        "camera.up",
        &["parallel"],
    );
    // Nearly but not quite parallel is allowed.
    let s = scene("[camera]\neye = [0, 5, 0]\nup = [0, 1, 0.01]\n");
    assert!(s.camera.up.z > 0.0 && (s.camera.up.length() - 1.0).abs() < 1e-15);
}

#[test]
fn an_unknown_material_is_named_with_the_defined_ones() {
    value_error(
        "[materials.gold]\n[materials.silver]\n[[objects]]\nmesh = \"cube\"\nmaterial = \"copper\"\n",
        "objects[0].material",
        &["\"copper\" is not a material", "gold, silver"],
    );
    value_error(
        "[[objects]]\nmesh = \"cube\"\nmaterial = \"copper\"\n",
        "objects[0].material",
        &["\"copper\"", "no [materials]"],
    );
    // A long list is cut short.
    let many: String = (0..12).map(|i| format!("[materials.m{i:02}]\n")).collect();
    value_error(
        &(many + "[[objects]]\nmesh = \"cube\"\nmaterial = \"x\"\n"),
        "objects[0].material",
        &["m00, m01", "m09 and 2 more)"],
    );
}

#[test]
fn a_missing_mesh_file_names_the_path_and_the_os_error() {
    value_error(
        "[[objects]]\nmesh = \"sphere\"\n[[objects]]\nmesh = \"models/teapot.obj\"\n",
        "objects[1].mesh",
        &[
            "cannot read OBJ file",
            "scenes/models/teapot.obj",
            "No such file",
        ],
    );
    value_error(
        "[[objects]]\nmesh = \"\"\n",
        "objects[0].mesh",
        &["must not be empty"],
    );
}

#[test]
fn at_most_65536_lights() {
    let lights = |n: usize| "[[lights]]\ntype = \"point\"\n".repeat(n);
    assert_eq!(scene(&lights(65536)).lights.len(), 65536);
    value_error(
        &lights(65537),
        "lights",
        &["65537 lights exceed the limit", "at most 65536"],
    );
    assert_eq!(illum::scene::MAX_LIGHTS, 65536);
}

#[test]
fn at_most_256_materials() {
    let materials = |n: usize| {
        (0..n)
            .map(|i| format!("[materials.m{i}]\n"))
            .collect::<String>()
    };
    assert_eq!(scene(&materials(256)).materials.len(), 256);
    value_error(
        &materials(257),
        "materials",
        &["257 materials in total", "at most 256"],
    );
    // The default material counts too.
    let with_default = materials(256) + ONE_OBJECT;
    value_error(
        &with_default,
        "materials",
        &["257 materials", "1 default", "at most 256"],
    );
}

#[test]
fn unreadable_files_are_io_errors() {
    match Scene::load(Path::new("/nonexistent/illum/scene.toml")) {
        Err(e @ Error::Io { .. }) => {
            assert!(e.to_string().starts_with("/nonexistent/illum/scene.toml: "))
        }
        other => panic!("expected an Io error, got {other:?}"),
    }
}

#[test]
fn range_and_inner_cutoff_are_parsed_and_checked_by_light() {
    let s = scene(
        "[[lights]]\ntype = \"point\"\nrange = 4.5\n\
         [[lights]]\ntype = \"spot\"\ncutoff = 40\ninner_cutoff = 25\nrange = 9\n\
         [[lights]]\ntype = \"spot\"\ncutoff = 40\n",
    );
    assert_eq!(s.lights[0].range, Some(4.5));
    assert_eq!(s.lights[0].inner_cutoff_deg, None);
    assert_eq!(
        (s.lights[1].range, s.lights[1].inner_cutoff_deg),
        (Some(9.0), Some(25.0))
    );
    assert_eq!(
        s.lights[1].cos_inner_cutoff(),
        Some(25f64.to_radians().cos())
    );
    assert_eq!(
        (s.lights[2].range, s.lights[2].cos_inner_cutoff()),
        (None, None)
    );
    for (text, key, parts) in [
        (
            "[[lights]]\ntype = \"point\"\nrange = 0\n",
            "lights[0].range",
            &["0 is out of range", "> 0"][..],
        ),
        (
            "[[lights]]\ntype = \"point\"\n[[lights]]\ntype = \"spot\"\nrange = -2\n",
            "lights[1].range",
            &["-2"][..],
        ),
        // Checked whatever the type, as every key is.
        (
            "[[lights]]\ntype = \"directional\"\nrange = -1\n",
            "lights[0].range",
            &["> 0"][..],
        ),
        (
            "[[lights]]\ntype = \"spot\"\ncutoff = 30\ninner_cutoff = 30\n",
            "lights[0].inner_cutoff",
            &["30 is out of range", "inner_cutoff < cutoff (30)"][..],
        ),
        (
            "[[lights]]\ntype = \"spot\"\ncutoff = 30\ninner_cutoff = -1\n",
            "lights[0].inner_cutoff",
            &["-1"][..],
        ),
        (
            "[[lights]]\ntype = \"spot\"\ninner_cutoff = 180\n",
            "lights[0].inner_cutoff",
            &["180 is out of range", "inner_cutoff < cutoff (180)"][..],
        ),
    ] {
        value_error(text, key, parts);
    }
}
