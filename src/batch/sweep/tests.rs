//! Sweep parsing, each generator's values, and every error, with the base document given in memory
//! (and, where a scene must load, on disk).

use super::*;
use serde_json::json;

const PATH: &str = "sweeps/s.toml";

fn base() -> Value {
    json!({
        "camera": { "target": [0, 0.6, 0] },
        "materials": { "gold": { "shininess": 51.2 } },
        "objects": [{ "mesh": "sphere", "material": "gold" }],
        "lights": [
            { "type": "directional" },
            { "type": "point", "position": [3, 2.5, 3] },
        ],
    })
}

/// A sweep of `frames` frames over [`base`], with `vary` appended as written.
fn sweep(frames: i64, vary: &str) -> Result<Sweep> {
    let text = format!("[sweep]\nbase = \"base.toml\"\nframes = {frames}\n{vary}");
    Sweep::parse(&text, Path::new(PATH), |_| Ok(base()))
}

/// The value at `key` (a JSON pointer) in every frame.
fn values(sweep: &Sweep, pointer: &str) -> Vec<Value> {
    (0..sweep.frames())
        .map(|f| {
            sweep
                .document(f)
                .unwrap()
                .pointer(pointer)
                .cloned()
                .unwrap()
        })
        .collect()
}

fn vec3(v: &Value) -> [f64; 3] {
    let n = |i: usize| v[i].as_f64().unwrap();
    [n(0), n(1), n(2)]
}

/// The error's message, which must name the sweep file and `key`.
fn error(result: Result<Sweep>, key: &str) -> String {
    match result {
        Err(Error::SceneValue {
            path,
            key: k,
            message,
        }) => {
            assert_eq!(
                (path.as_path(), k.as_str()),
                (Path::new(PATH), key),
                "{message}"
            );
            message
        }
        other => panic!("expected an error at {key}, got {other:?}"),
    }
}

#[test]
fn a_sweep_without_keys_repeats_its_base() {
    let s = sweep(3, "").unwrap();
    assert_eq!((s.frames(), s.path()), (3, Path::new(PATH)));
    assert_eq!(
        s.base_path(),
        Path::new("sweeps/base.toml"),
        "relative to the sweep file"
    );
    assert_eq!(s.document(2).unwrap(), base());
    assert_eq!(s.format(0), None);
}

#[test]
fn orbit_frames_lie_on_the_circle_and_start_at_angle_zero() {
    let vary = "[[sweep.vary]]\nkey = \"camera.eye\"\n\
                orbit = { center = [0, 0.6, 0], radius = 7.5, height = 1.6, turns = 1 }\n";
    let s = sweep(24, vary).unwrap();
    let eyes: Vec<[f64; 3]> = values(&s, "/camera/eye").iter().map(vec3).collect();
    let close = |a: [f64; 3], b: [f64; 3]| (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12);
    assert_eq!(eyes[0], [0.0, 2.2, 7.5], "frame 0 exactly at +Z");
    assert!(
        close(eyes[6], [7.5, 2.2, 0.0]),
        "a quarter turn goes to +X: {:?}",
        eyes[6]
    );
    assert!(
        close(eyes[12], [0.0, 2.2, -7.5]),
        "the middle frame is opposite: {:?}",
        eyes[12]
    );
    let last = (345f64).to_radians();
    assert!(
        close(eyes[23], [7.5 * last.sin(), 2.2, 7.5 * last.cos()]),
        "one step short of the start"
    );
    for e in &eyes {
        assert!(
            (e[0].hypot(e[2]) - 7.5).abs() < 1e-12 && e[1] == 2.2,
            "{e:?} is off the circle"
        );
    }
    let other = "[[sweep.vary]]\nkey = \"lights[1].position\"\n\
                 orbit = { radius = 2, turns = -0.5, start = 90 }\n";
    let s = sweep(2, other).unwrap();
    let p: Vec<[f64; 3]> = values(&s, "/lights/1/position").iter().map(vec3).collect();
    assert!(
        close(p[0], [2.0, 0.0, 0.0]) && close(p[1], [0.0, 0.0, 2.0]),
        "{p:?}"
    );
}

#[test]
fn ranges_hit_both_endpoints_exactly() {
    let vary = "[[sweep.vary]]\nkey = \"materials.gold.shininess\"\nrange = [1, 128]\n\
                [[sweep.vary]]\nkey = \"shading.ambient\"\nrange = [[0.1, 0.2, 0.3], [0.7, 0.9, 1e-3]]\n";
    let s = sweep(5, vary).unwrap();
    let shininess = values(&s, "/materials/gold/shininess");
    assert_eq!(
        shininess,
        [
            json!(1),
            json!(32.75),
            json!(64.5),
            json!(96.25),
            json!(128)
        ]
    );
    let ambient = values(&s, "/shading/ambient");
    assert_eq!(vec3(&ambient[0]), [0.1, 0.2, 0.3]);
    assert_eq!(vec3(&ambient[4]), [0.7, 0.9, 1e-3]);
    let one = sweep(
        1,
        "[[sweep.vary]]\nkey = \"camera.fov_y\"\nrange = [30, 60]\n",
    )
    .unwrap();
    assert_eq!(
        values(&one, "/camera/fov_y"),
        [json!(30)],
        "one frame is the start"
    );
    // Ranges that are not exact in binary still end on the endpoint.
    let s = sweep(
        7,
        "[[sweep.vary]]\nkey = \"camera.near\"\nrange = [0.1, 0.3]\n",
    )
    .unwrap();
    let near = values(&s, "/camera/near");
    assert_eq!((near[0].as_f64(), near[6].as_f64()), (Some(0.1), Some(0.3)));
}

#[test]
fn paths_pass_through_each_point_with_equal_shares_of_the_frames() {
    let vary = "[[sweep.vary]]\nkey = \"lights[1].position\"\n\
                path = [[3, 2.5, 3], [-3, 2.5, 3], [0, 4, -2]]\n";
    let s = sweep(5, vary).unwrap();
    let p: Vec<[f64; 3]> = values(&s, "/lights/1/position").iter().map(vec3).collect();
    assert_eq!(
        p,
        [
            [3.0, 2.5, 3.0],
            [0.0, 2.5, 3.0],
            [-3.0, 2.5, 3.0],
            [-1.5, 3.25, 0.5],
            [0.0, 4.0, -2.0]
        ]
    );
    // 7 frames over 2 segments: the middle point lands on frame 3.
    let s = sweep(7, vary).unwrap();
    assert_eq!(vec3(&values(&s, "/lights/1/position")[3]), [-3.0, 2.5, 3.0]);
    let scalar = sweep(
        3,
        "[[sweep.vary]]\nkey = \"camera.fov_y\"\npath = [40, 60, 30]\n",
    )
    .unwrap();
    assert_eq!(
        values(&scalar, "/camera/fov_y"),
        [json!(40), json!(60), json!(30)]
    );
}

#[test]
fn values_cycle_over_the_frames() {
    let vary = "[[sweep.vary]]\nkey = \"shading.model\"\nvalues = [\"blinn-phong\", \"phong\"]\n\
                [[sweep.vary]]\nkey = \"lights[0]\"\nvalues = [{ type = \"spot\", cutoff = 30 }]\n";
    let s = sweep(5, vary).unwrap();
    let models = values(&s, "/shading/model");
    assert_eq!(
        models,
        [
            "blinn-phong",
            "phong",
            "blinn-phong",
            "phong",
            "blinn-phong"
        ]
    );
    assert_eq!(
        s.document(4).unwrap()["lights"][0],
        json!({ "type": "spot", "cutoff": 30 })
    );
}

#[test]
fn keys_the_base_leaves_out_are_created() {
    let vary = "[[sweep.vary]]\nkey = \"camera.eye\"\nrange = [[0, 0, 4], [0, 0, 8]]\n\
                [[sweep.vary]]\nkey = \"image.format\"\nvalues = [\"rgba32f\", \"srgb8\"]\n\
                [[sweep.vary]]\nkey = \"materials.\\\"brushed steel\\\".diffuse\"\nvalues = [[0.5, 0.5, 0.5]]\n";
    let s = sweep(3, vary).unwrap();
    let doc = s.document(1).unwrap();
    assert_eq!(
        doc["camera"],
        json!({ "target": [0, 0.6, 0], "eye": [0, 0, 6] })
    );
    assert_eq!(
        doc["materials"]["brushed steel"],
        json!({ "diffuse": [0.5, 0.5, 0.5] })
    );
    let formats: Vec<_> = (0..3).map(|f| s.format(f)).collect();
    assert_eq!(
        formats,
        [
            Some(OutputFormat::Rgba32f),
            Some(OutputFormat::Srgb8),
            Some(OutputFormat::Rgba32f)
        ]
    );
}

#[test]
fn frame_counts_out_of_range_are_errors() {
    for frames in [0, -1, MAX_FRAMES as i64 + 1] {
        let message = error(sweep(frames, ""), "sweep.frames");
        assert_eq!(
            message,
            format!("{frames} is out of range: must be 1..={MAX_FRAMES}")
        );
    }
    assert!(sweep(MAX_FRAMES as i64, "").is_ok());
    let err = sweep(0, "").unwrap_err().to_string();
    assert_eq!(
        err,
        format!("{PATH}: sweep.frames: 0 is out of range: must be 1..=100000")
    );
}

#[test]
fn generators_are_exactly_one_of_four() {
    let message = error(
        sweep(2, "[[sweep.vary]]\nkey = \"camera.eye\"\nspiral = 3\n"),
        "sweep.vary[0]",
    );
    assert!(
        message.starts_with("line 4: unknown field `spiral`, expected one of"),
        "{message}"
    );
    let both = "[[sweep.vary]]\nkey = \"camera.fov_y\"\nrange = [1, 2]\n\
                [[sweep.vary]]\nkey = \"camera.near\"\nrange = [1, 2]\npath = [1, 2]\n";
    let message = error(sweep(2, both), "sweep.vary[1]");
    assert_eq!(
        message,
        "line 7: needs exactly one generator (`orbit`, `range`, `path` or `values`), found `range` and `path`"
    );
    let message = error(
        sweep(2, "[[sweep.vary]]\nkey = \"camera.near\"\n"),
        "sweep.vary[0]",
    );
    assert!(message.ends_with("found none"), "{message}");
    let message = error(
        sweep(2, "[[sweep.vary]]\nrange = [1, 2]\n"),
        "sweep.vary[0]",
    );
    assert!(message.contains("missing field `key`"), "{message}");
    let message = error(
        sweep(
            2,
            "[[sweep.vary]]\nkey = \"camera.eye\"\norbit = { radious = 2 }\n",
        ),
        "sweep.vary[0]",
    );
    assert!(message.contains("unknown field `radious`"), "{message}");
}

#[test]
fn bad_key_paths_and_indices_are_errors_naming_the_entry() {
    let message = error(
        sweep(2, "[[sweep.vary]]\nkey = \"lights[x]\"\nrange = [1, 2]\n"),
        "sweep.vary[0].key",
    );
    assert_eq!(
        message,
        "`lights[x]` is not a key path: an index must be a non-negative integer"
    );
    let vary = "[[sweep.vary]]\nkey = \"camera.fov_y\"\nrange = [1, 2]\n\
                [[sweep.vary]]\nkey = \"lights[5].position\"\nrange = [[0, 0, 0], [1, 1, 1]]\n";
    let message = error(sweep(2, vary), "sweep.vary[1]");
    assert_eq!(message, "index 5 is out of range: `lights` has 2 entries");
    let message = error(
        sweep(
            2,
            "[[sweep.vary]]\nkey = \"camera.target.x\"\nrange = [1, 2]\n",
        ),
        "sweep.vary[0]",
    );
    assert_eq!(message, "`camera.target` is an array, not a table");
    let twice = "[[sweep.vary]]\nkey = \"camera.fov_y\"\nrange = [1, 2]\n\
                 [[sweep.vary]]\nkey = \"camera.fov_y\"\nvalues = [3]\n";
    let message = error(sweep(2, twice), "sweep.vary[1]");
    assert_eq!(
        message,
        "key `camera.fov_y` is already varied by sweep.vary[0]"
    );
}

#[test]
fn lengths_must_fit_the_generator() {
    let cases = [
        (
            "range = [1, 2, 3]",
            "sweep.vary[0].range",
            "needs exactly two endpoints, [from, to], found 3",
        ),
        (
            "range = [[1, 2], 3]",
            "sweep.vary[0].range[1]",
            "is a number but sweep.vary[0].range[0] has 2 numbers",
        ),
        (
            "path = [[1, 2, 3]]",
            "sweep.vary[0].path",
            "needs at least two points, found 1",
        ),
        (
            "path = [[1, 2, 3], [1, 2]]",
            "sweep.vary[0].path[1]",
            "has 2 numbers but sweep.vary[0].path[0] has 3 numbers: every point needs the same shape",
        ),
        ("path = [[], []]", "sweep.vary[0].path[0]", "is empty: a point is a number or an array of numbers"),
        (
            "values = []",
            "sweep.vary[0].values",
            "has 0 values: needs 1 to 3, one per frame or a cycle of fewer",
        ),
        ("values = [1, 2, 3, 4]", "sweep.vary[0].values", "has 4 values: needs 1 to 3"),
    ];
    for (generator, key, message) in cases {
        let vary = format!("[[sweep.vary]]\nkey = \"camera.eye\"\n{generator}\n");
        let got = error(sweep(3, &vary), key);
        assert!(got.starts_with(message), "{generator}: {got}");
    }
}

#[test]
fn non_finite_numbers_are_errors() {
    let cases = [
        (
            "orbit = { radius = inf }",
            "sweep.vary[0].orbit.radius",
            "inf is not finite",
        ),
        (
            "orbit = { radius = 1, center = [0, nan, 0] }",
            "sweep.vary[0].orbit.center[1]",
            "NaN is not finite",
        ),
        (
            "range = [0, -inf]",
            "sweep.vary[0].range[1]",
            "-inf is not finite",
        ),
        (
            "path = [[0, 0, 0], [0, nan, 1]]",
            "sweep.vary[0].path[1]",
            "NaN is not finite",
        ),
        (
            "values = [[1, 2, nan]]",
            "sweep.vary[0].values[0][2]",
            "NaN is not finite",
        ),
    ];
    for (generator, key, message) in cases {
        let vary = format!("[[sweep.vary]]\nkey = \"camera.fov_y\"\n{generator}\n");
        let got = error(sweep(3, &vary), key);
        assert!(got.starts_with(message), "{generator}: {got}");
    }
    // Finite inputs can still overflow (ranges and paths cannot: each value is a convex combination).
    let vary = "[[sweep.vary]]\nkey = \"camera.eye\"\norbit = { center = [0, 1.7e308, 0], radius = 1, height = 1.7e308 }\n";
    let got = error(sweep(2, vary), "sweep.vary[0]");
    assert_eq!(
        got,
        "frame 0: inf is not finite: every number must be finite"
    );
}

#[test]
fn the_sweep_file_itself_rejects_unknown_and_missing_keys() {
    let text = "[sweep]\nbase = \"b.toml\"\nframes = 2\nfps = 24\n";
    let err = Sweep::parse(text, Path::new(PATH), |_| Ok(base()))
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with(&format!("{PATH}: TOML parse error at line 4")),
        "{err}"
    );
    assert!(err.contains("unknown field `fps`"), "{err}");
    let text = "[sweep]\nbase = \"b.toml\"\nframes = 2\n[camera]\nfov_y = 3\n";
    let err = Sweep::parse(text, Path::new(PATH), |_| Ok(base()))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("unknown field `camera`, expected `sweep`"),
        "{err}"
    );
    let text = "[sweep]\nframes = 2\n";
    let err = Sweep::parse(text, Path::new(PATH), |_| Ok(base()))
        .unwrap_err()
        .to_string();
    assert!(err.contains("missing field `base`"), "{err}");
}

#[test]
fn the_base_must_be_a_readable_scene() {
    let err = Sweep::from_str(
        "[sweep]\nbase = \"nope.toml\"\nframes = 2\n",
        Path::new(PATH),
    )
    .unwrap_err();
    let text = err.to_string();
    assert!(
        text.starts_with(&format!(
            "{PATH}: sweep.base: cannot read sweeps/nope.toml: "
        )),
        "{text}"
    );
    let text = "[sweep]\nbase = \"other.toml\"\nframes = 2\n";
    let nested = Sweep::parse(text, Path::new(PATH), |_| Ok(json!({ "sweep": {} })));
    assert_eq!(
        error(nested, "sweep.base"),
        "sweeps/other.toml is a sweep file; the base must be a scene"
    );
}

#[test]
fn frames_build_validated_scenes_with_meshes_relative_to_the_base() {
    let dir = tempfile::tempdir().unwrap();
    let write = |rel: &str, text: &str| {
        let path = dir.path().join(rel);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    };
    write("scenes/tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    write(
        "scenes/base.toml",
        "[[objects]]\nmesh = \"tri.obj\"\n[[lights]]\ntype = \"point\"\n",
    );
    let text = "[sweep]\nbase = \"../scenes/base.toml\"\nframes = 3\n\
                [[sweep.vary]]\nkey = \"camera.fov_y\"\nrange = [40, 200]\n\
                [[sweep.vary]]\nkey = \"lights[0].position\"\norbit = { radius = 2 }\n";
    write("sweeps/s.toml", text);
    let path = dir.path().join("sweeps/s.toml");
    let s = Sweep::load(&path).unwrap();
    let mut loader = SceneLoader::new();
    let scene = s.scene(0, &mut loader).unwrap();
    assert_eq!((scene.camera.fov_y_deg, scene.meshes.len()), (40.0, 1));
    assert_eq!(scene.lights[0].position.z, 2.0);
    assert_eq!(s.scene(1, &mut loader).unwrap().camera.fov_y_deg, 120.0);
    // Frame 2 asks for fov_y = 200: the error names the sweep, the frame, then the scene's message.
    let err = s.scene(2, &mut loader).unwrap_err().to_string();
    let prefix = format!(
        "{}: frame 2: {}: camera.fov_y: 200",
        path.display(),
        s.base_path().display()
    );
    assert!(err.starts_with(&prefix), "{err}");
    let err = s.scene(3, &mut loader).unwrap_err().to_string();
    assert_eq!(
        err,
        format!(
            "{}: frame 3: out of range: the sweep has 3 frames",
            path.display()
        )
    );
}

#[test]
fn the_bundled_example_sweeps_load_and_every_frame_validates() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/sweeps");
    let mut loader = SceneLoader::new();
    for (file, frames) in [("orbit.toml", 24), ("tour.toml", 48)] {
        let s = Sweep::load(&dir.join(file)).unwrap();
        assert_eq!(s.frames(), frames, "{file}");
        for frame in 0..frames {
            let scene = s.scene(frame, &mut loader).unwrap();
            let eye = scene.camera.eye;
            assert!(
                ((eye - glam::DVec3::new(0.0, 0.6, 0.0)).length() - 7.5f64.hypot(1.6)).abs() < 1e-9
            );
            if frame == 0 {
                assert_eq!(
                    eye,
                    glam::DVec3::new(0.0, 2.2, 7.5),
                    "{file}: the showcase's own eye"
                );
            }
        }
    }
}
