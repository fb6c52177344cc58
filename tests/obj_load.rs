//! OBJ/MTL meshes through scene files: MTL parameters, triangulation, generated normals, watertightness
//! and `cull = "auto"`, degenerate input, load errors, and the bundled example. No GPU involved.

use std::fs;
use std::path::{Path, PathBuf};

use glam::DVec3;
use illum::scene::{Cull, Material, Scene, Warning};
use illum::Error;
use tempfile::TempDir;

/// A temporary folder holding `files`, and a scene file `scene.toml` in it with `scene` as its text.
struct Fixture {
    dir: TempDir,
}

impl Fixture {
    fn new(files: &[(&str, &str)]) -> Fixture {
        let dir = tempfile::tempdir().expect("temporary directory");
        for (name, text) in files {
            let path = dir.path().join(name);
            if let Some(parent) = path.parent() {
                fs::create_dir_all(parent).expect("create folder");
            }
            fs::write(path, text).expect("write fixture file");
        }
        Fixture { dir }
    }

    fn scene_path(&self) -> PathBuf {
        self.dir.path().join("scene.toml")
    }

    fn load(&self, scene: &str) -> Result<Scene, Error> {
        fs::write(self.scene_path(), scene).expect("write scene");
        Scene::load(&self.scene_path())
    }

    fn scene(&self, scene: &str) -> Scene {
        self.load(scene)
            .unwrap_or_else(|e| panic!("expected a valid scene, got: {e}"))
    }
}

fn object(mesh: &str) -> String {
    format!("[[objects]]\nmesh = \"{mesh}\"\n")
}

/// A cube of edge 2 as 8 shared vertices and 6 quads, wound counter-clockwise from outside, in two
/// materials; `faces` picks how many of the 6 faces to keep (6: closed).
fn cube_obj(faces: usize) -> String {
    let quads = [
        "1 2 3 4", // -z: (-1,-1,-1) (-1,1,-1) (1,1,-1) (1,-1,-1)
        "5 8 7 6", // +z
        "1 5 6 2", // -x
        "4 3 7 8", // +x
        "2 6 7 3", // +y
        "1 4 8 5", // -y
    ];
    let mut obj = String::from("mtllib cube.mtl\n");
    for v in [
        "-1 -1 -1", "-1 1 -1", "1 1 -1", "1 -1 -1", "-1 -1 1", "-1 1 1", "1 1 1", "1 -1 1",
    ] {
        obj += &format!("v {v}\n");
    }
    for (i, quad) in quads.iter().take(faces).enumerate() {
        if i == 0 {
            obj += "usemtl red\n";
        } else if i == 3 {
            obj += "usemtl plain\n";
        }
        obj += &format!("f {quad}\n");
    }
    obj
}

const CUBE_MTL: &str = "\
newmtl red
Ka 0.1 0.0 0.0
Kd 0.7 0.1 0.1
Ks 0.5 0.5 0.5
Ns 32
Ke 0.0 0.05 0.0

newmtl plain
Kd 0.3 0.4 0.5
";

#[test]
fn mtl_parameters_become_materials_with_opengl_defaults_for_missing_ones() {
    let f = Fixture::new(&[("cube.obj", &cube_obj(6)), ("cube.mtl", CUBE_MTL)]);
    let s = f.scene(&object("cube.obj"));
    let red = Material {
        name: "cube.obj:red".into(),
        ambient: DVec3::new(0.1, 0.0, 0.0),
        diffuse: DVec3::new(0.7, 0.1, 0.1),
        specular: DVec3::splat(0.5),
        shininess: 32.0,
        emission: DVec3::new(0.0, 0.05, 0.0),
        surface: illum::scene::SurfaceMaterial::default(),
    };
    let plain = Material {
        name: "cube.obj:plain".into(),
        diffuse: DVec3::new(0.3, 0.4, 0.5),
        ..Material::opengl_default("")
    };
    // MTL values are exact decimals in f64, as in a scene file (not f32 values widened).
    // Every part has an MTL material, so the default material is not added.
    assert_eq!(s.materials.len(), 2);
    assert_eq!(s.materials[0].name, red.name);
    assert_eq!(s.materials[0], red);
    assert_eq!(s.materials[1], plain);
    assert_eq!(s.objects[0].part_materials, vec![0, 1]);
}

#[test]
fn quads_are_triangulated_into_one_mesh_with_a_part_per_material() {
    let f = Fixture::new(&[("cube.obj", &cube_obj(6)), ("cube.mtl", CUBE_MTL)]);
    let s = f.scene(&object("cube.obj"));
    assert_eq!(s.meshes.len(), 1);
    let mesh = &s.meshes[0];
    assert_eq!(mesh.triangle_count(), 12);
    assert_eq!(mesh.parts.len(), 2);
    assert_eq!(
        (mesh.parts[0].first_index, mesh.parts[0].index_count),
        (0, 18)
    );
    assert_eq!(
        (mesh.parts[1].first_index, mesh.parts[1].index_count),
        (18, 18)
    );
    assert_eq!(mesh.normals.len(), mesh.positions.len());
    assert!(mesh
        .indices
        .iter()
        .all(|&i| (i as usize) < mesh.positions.len()));
    assert!(mesh.name.ends_with("cube.obj"));
}

#[test]
fn a_watertight_obj_is_culled_under_auto_and_an_open_one_is_not() {
    let f = Fixture::new(&[
        ("cube.obj", &cube_obj(6)),
        ("open.obj", &cube_obj(5)),
        ("cube.mtl", CUBE_MTL),
    ]);
    let s = f.scene(
        &(object("cube.obj") + &object("open.obj") + &object("open.obj") + "cull = \"back\"\n"),
    );
    assert!(s.meshes[0].closed);
    assert!(!s.meshes[1].closed);
    let culls: Vec<Cull> = s.objects.iter().map(|o| o.cull).collect();
    assert_eq!(culls, [Cull::Back, Cull::None, Cull::Back]);
    // open.obj is used twice and loaded once; its materials appear once.
    assert_eq!(s.meshes.len(), 2);
    assert_eq!(s.objects[2].mesh, 1);
    let names: Vec<&str> = s.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "cube.obj:red",
            "cube.obj:plain",
            "open.obj:red",
            "open.obj:plain"
        ]
    );
}

#[test]
fn a_flipped_face_makes_the_mesh_open() {
    let flipped = cube_obj(6).replace("f 1 2 3 4", "f 4 3 2 1");
    let f = Fixture::new(&[("cube.obj", &flipped), ("cube.mtl", CUBE_MTL)]);
    let s = f.scene(&object("cube.obj"));
    assert!(!s.meshes[0].closed);
    assert_eq!(s.objects[0].cull, Cull::None);
}

/// Two triangles sharing the edge v1-v2: A = (v1, v2, v3) in z = 0 with cross product (0,0,1) (area
/// 1/2), B = (v2, v1, v4) in y = 0 with cross product (0,2,0) (area 1). Area weighting gives the shared
/// vertices (0,2,1)/sqrt(5); an unweighted average would give (0,1,1)/sqrt(2).
const TENT_OBJ: &str = "\
v 0 0 0
v 1 0 0
v 0 1 0
v 0 0 2
f 1 2 3
f 2 1 4
";

fn normal_at(s: &Scene, position: [f32; 3]) -> Vec<DVec3> {
    let mesh = &s.meshes[0];
    mesh.positions
        .iter()
        .zip(&mesh.normals)
        .filter(|(p, _)| **p == position)
        .map(|(_, n)| glam::Vec3::from_array(*n).as_dvec3())
        .collect()
}

#[test]
fn missing_normals_are_area_weighted() {
    let f = Fixture::new(&[("tent.obj", TENT_OBJ)]);
    let s = f.scene(&object("tent.obj"));
    let shared = DVec3::new(0.0, 2.0, 1.0) / 5f64.sqrt();
    for p in [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]] {
        let normals = normal_at(&s, p);
        assert!(!normals.is_empty());
        for n in normals {
            assert!(n.abs_diff_eq(shared, 1e-6), "{n} at {p:?}");
        }
    }
    assert_eq!(normal_at(&s, [0.0, 1.0, 0.0]), [DVec3::Z]);
    assert_eq!(normal_at(&s, [0.0, 0.0, 2.0]), [DVec3::Y]);
    // An open mesh, no MTL: drawn two-sided with the default material.
    assert!(!s.meshes[0].closed);
    assert_eq!(s.objects[0].cull, Cull::None);
    assert_eq!(s.materials, vec![Material::opengl_default("default")]);
    assert_eq!(s.objects[0].part_materials, vec![0]);
}

#[test]
fn normals_in_the_file_are_kept() {
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0.6 0.8\nf 1//1 2//1 3//1\n";
    let f = Fixture::new(&[("tri.obj", obj)]);
    let s = f.scene(&object("tri.obj"));
    assert_eq!(s.meshes[0].normals, vec![[0.0, 0.6, 0.8]; 3]);

    // `vn` on only some faces cannot be lined up with the vertices: the model's normals are generated.
    let partial = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0.6 0.8\nf 1//1 2//1 3//1\nf 2 4 3\n";
    let f = Fixture::new(&[("partial.obj", partial)]);
    let s = f.scene(&object("partial.obj"));
    assert_eq!(
        s.meshes[0].normals,
        vec![[0.0, 0.0, 1.0]; s.meshes[0].positions.len()]
    );
}

#[test]
fn degenerate_triangles_give_finite_normals() {
    // A collinear triangle, one collapsed to a point, and a proper one sharing no vertex with them.
    let obj = "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 5 5 5\nv 0 3 0\nv 1 3 0\nv 0 4 0\nf 1 2 3\nf 4 4 4\nf 5 6 7\n";
    let f = Fixture::new(&[("bad.obj", obj)]);
    let s = f.scene(&object("bad.obj"));
    let mesh = &s.meshes[0];
    assert!(mesh.normals.iter().flatten().all(|c| c.is_finite()));
    assert_eq!(normal_at(&s, [0.0, 0.0, 0.0]), [DVec3::ZERO]);
    assert_eq!(normal_at(&s, [5.0, 5.0, 5.0]), [DVec3::ZERO]);
    assert_eq!(normal_at(&s, [0.0, 3.0, 0.0]), [DVec3::Z]);
}

#[test]
fn a_scene_material_overrides_every_part() {
    let f = Fixture::new(&[("cube.obj", &cube_obj(6)), ("cube.mtl", CUBE_MTL)]);
    let s = f.scene(&format!(
        "[materials.steel]\n{}material = \"steel\"\n",
        object("cube.obj")
    ));
    assert_eq!(s.objects[0].part_materials, vec![0, 0]);
    assert_eq!(s.materials[0].name, "steel");
    assert_eq!(
        s.materials.len(),
        3,
        "the MTL materials are still listed, after the scene's"
    );
}

#[test]
fn an_unknown_usemtl_falls_back_to_the_default_material() {
    let obj = "mtllib cube.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl nowhere\nf 1 2 3\n";
    let f = Fixture::new(&[("tri.obj", obj), ("cube.mtl", CUBE_MTL)]);
    let s = f.scene(&object("tri.obj"));
    assert_eq!(s.materials.len(), 3);
    assert_eq!(s.materials[2], Material::opengl_default("default"));
    assert_eq!(s.objects[0].part_materials, vec![2]);
}

#[test]
fn relative_paths_resolve_against_the_scene_folder_and_load_once() {
    let f = Fixture::new(&[("models/tent.obj", TENT_OBJ)]);
    let s = f.scene(&(object("models/tent.obj") + &object("./models/../models/tent.obj")));
    assert_eq!(s.meshes.len(), 1);
    assert_eq!([s.objects[0].mesh, s.objects[1].mesh], [0, 0]);
    // An absolute path works too.
    let absolute = f.dir.path().join("models/tent.obj");
    let s = f.scene(&object(&absolute.display().to_string()));
    assert_eq!(s.meshes[0].triangle_count(), 2);
}

/// Asserts loading `scene` in `f` fails at `objects[0].mesh` with a message holding every `part`.
fn mesh_error(f: &Fixture, scene: &str, parts: &[&str]) {
    let error = match f.load(scene) {
        Ok(_) => panic!("expected an error for {scene}"),
        Err(e) => e,
    };
    let shown = error.to_string();
    assert!(
        matches!(&error, Error::SceneValue { key, .. } if key == "objects[0].mesh"),
        "{error:?}"
    );
    assert!(
        shown.starts_with(&format!("{}: objects[0].mesh: ", f.scene_path().display())),
        "{shown}"
    );
    for part in parts {
        assert!(shown.contains(part), "{shown:?} lacks {part:?}");
    }
}

#[test]
fn load_errors_name_the_file_and_the_reason() {
    let f = Fixture::new(&[
        ("nomtl.obj", &cube_obj(6)),
        ("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n"),
        ("empty.obj", "# nothing here\nv 0 0 0\n"),
        ("broken.obj", "v 0 0 0\nv 1 0 0\nf 1 2 9\n"),
        (
            "badmtl.obj",
            "mtllib bad.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n",
        ),
        ("bad.mtl", "newmtl m\nKd 0.5 -0.5 0.5\n"),
        ("word.obj", "v 0 0 0\nv one 0 0\n"),
        ("lines.obj", "v 0 0 0\nv 1 0 0\nl 1 2\np 1\n"),
        ("folder/readme.txt", "not a mesh"),
    ]);
    mesh_error(
        &f,
        &object("missing.obj"),
        &["cannot read OBJ file", "missing.obj", "No such file"],
    );
    mesh_error(
        &f,
        &object("folder"),
        &[
            "cannot read OBJ file",
            "folder",
            "is a folder, not a regular file",
        ],
    );
    mesh_error(&f, &object("nan.obj"), &["nan.obj", "non-finite position"]);
    mesh_error(&f, &object("empty.obj"), &["empty.obj", "no faces"]);
    mesh_error(
        &f,
        &object("broken.obj"),
        &[
            "broken.obj",
            "line 3",
            "\"9\" is out of bounds",
            "2 vertices",
        ],
    );
    mesh_error(
        &f,
        &object("word.obj"),
        &["word.obj", "line 2", "\"one\" is not a number"],
    );
    mesh_error(
        &f,
        &object("lines.obj"),
        &["lines.obj", "no faces", "only points and lines (2 of them)"],
    );
    mesh_error(
        &f,
        &object("badmtl.obj"),
        &["badmtl.obj", "material m", "Kd", ">= 0"],
    );
}

#[test]
fn a_missing_mtllib_is_a_warning_and_the_default_material() {
    let f = Fixture::new(&[("nomtl.obj", &cube_obj(6))]);
    let s = f.scene(&object("nomtl.obj"));
    assert_eq!(s.materials, vec![Material::opengl_default("default")]);
    // Both ranges lost their material, so they are one part.
    assert_eq!(s.objects[0].part_materials, vec![0]);
    let messages: Vec<String> = s.warnings.iter().map(|w| w.to_string()).collect();
    assert_eq!(messages.len(), 2, "{messages:?}");
    assert!(messages[0].contains("nomtl.obj") && messages[0].contains("cube.mtl"));
    assert!(messages[0].contains("No such file") && messages[0].contains("default material"));
    // Its usemtl names (red, plain) then name no material: one warning for them all.
    assert!(
        messages[1].contains("usemtl \"red\" (and 1 more)"),
        "{}",
        messages[1]
    );
}

#[test]
fn an_unknown_usemtl_is_a_warning() {
    let obj = "mtllib cube.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl nowhere\nf 1 2 3\n";
    let f = Fixture::new(&[("tri.obj", obj), ("cube.mtl", CUBE_MTL)]);
    let s = f.scene(&object("tri.obj"));
    assert_eq!(s.warnings.len(), 1);
    assert!(s.warnings[0].message.contains("line 5: usemtl \"nowhere\""));
    assert!(s.warnings[0].path.ends_with("tri.obj"));
}

#[test]
fn latin1_bytes_and_utf16_files_load() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let latin1: &[u8] =
        b"# mod\xe8le caf\xe9\nmtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl r\xf6t\nf 1 2 3\n";
    fs::write(dir.path().join("latin1.obj"), latin1).expect("write");
    fs::write(dir.path().join("m.mtl"), b"newmtl r\xf6t\nKd 1 0 0\n").expect("write");
    let utf16: Vec<u8> = [0xFF, 0xFE]
        .into_iter()
        .chain(
            "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3\r\n"
                .encode_utf16()
                .flat_map(|u| u.to_le_bytes()),
        )
        .collect();
    fs::write(dir.path().join("utf16.obj"), utf16).expect("write");
    let scene = dir.path().join("scene.toml");
    fs::write(&scene, object("latin1.obj") + &object("utf16.obj")).expect("write");
    let s = Scene::load(&scene).unwrap_or_else(|e| panic!("{e}"));
    // The lossily decoded name still matches its (equally decoded) MTL material.
    assert_eq!(s.materials[0].diffuse, DVec3::X);
    assert_eq!(s.materials[0].name, "latin1.obj:r\u{FFFD}t");
    assert_eq!(s.objects[0].part_materials, vec![0]);
    assert_eq!(s.meshes[1].triangle_count(), 1);
    let lossy: Vec<&Warning> = s
        .warnings
        .iter()
        .filter(|w| w.message.contains("U+FFFD"))
        .collect();
    assert_eq!(lossy.len(), 2, "{:?}", s.warnings);
}

#[test]
fn numbers_take_the_forms_strtod_reads() {
    let obj = "v +1e-3 .5 -2.\nv 0x1p1 3.1+e2 1E1\nv 1.#INF 0 0x.8p1\nf 1 2 3\n";
    let f = Fixture::new(&[("numbers.obj", obj)]);
    let s = f.scene(&object("numbers.obj"));
    assert_eq!(
        s.meshes[0].positions,
        vec![[0.001, 0.5, -2.0], [2.0, 3.1, 10.0], [1.0, 0.0, 1.0]]
    );
}

#[test]
fn an_empty_material_is_the_default_material() {
    // Blender writes a material without a name as `newmtl ` and `usemtl `.
    let obj = "mtllib e.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl \nf 1 2 3\n";
    let mtl = "newmtl \nKd 0.1 0.2 0.3\nKs 0\n";
    let f = Fixture::new(&[("empty.obj", obj), ("e.mtl", mtl)]);
    let s = f.scene(&object("empty.obj"));
    assert_eq!(s.materials, vec![Material::opengl_default("default")]);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

#[test]
fn mtl_greys_several_libraries_and_a_late_mtllib() {
    let obj =
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl b\nf 1 2 3\nusemtl a\nf 3 2 1\nmtllib a.mtl b.mtl\n";
    let f = Fixture::new(&[
        ("late.obj", obj),
        ("a.mtl", "newmtl a\nKs 0.5\nNs 10 # shiny\n"),
        ("b.mtl", "newmtl b\nKd 0.25 0.5\nillum 2\nmap_Kd \n"),
    ]);
    let s = f.scene(&object("late.obj"));
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let names: Vec<&str> = s.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["late.obj:a", "late.obj:b"]);
    assert_eq!(s.materials[0].specular, DVec3::splat(0.5));
    assert_eq!(s.materials[0].shininess, 10.0);
    assert_eq!(s.materials[1].diffuse, DVec3::new(0.25, 0.5, 0.25));
    assert_eq!(s.objects[0].part_materials, vec![1, 0]);
}

#[test]
fn the_bundled_example_loads() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/obj-mtl.toml");
    let s = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let torus = &s.meshes[s.objects[0].mesh];
    assert!(torus.closed, "the example torus is watertight");
    assert_eq!(s.objects[0].cull, Cull::Back);
    assert_eq!(torus.triangle_count(), 24 * 12 * 2);
    assert_eq!(torus.parts.len(), 2);
    assert!(torus
        .normals
        .iter()
        .all(|n| (glam::Vec3::from_array(*n).length() - 1.0).abs() < 1e-5));
    let names: Vec<&str> = s.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["floor", "torus.obj:gold", "torus.obj:jade"]);
    assert_eq!(s.objects[0].part_materials, vec![1, 2]);
    assert_eq!(s.lights.len(), 3);
}
