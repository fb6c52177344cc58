//! Real-world OBJ files: Debian's `assimp-testmodels` (installed by scripts/setup.sh; the test fails
//! without it) collects the OBJ files assimp's users reported — UTF-16 text, missing and misnamed
//! MTL files, empty materials, `strtod` number forms, vertex colours, concave polygons, long lines,
//! a last line without a line ending. Of those that have faces, at least 95% must render as model
//! files (auto camera, light kit) under validation, each to an image that shows the model.
//! The folder `invalid/` holds files broken on purpose; they must be refused or rendered without a
//! panic, and do not count.

use std::path::{Path, PathBuf};

use illum::gpu::{Context, ContextOptions};
use illum::render::Renderer;
use illum::scene::{ModelOptions, OutputFormat, SceneLoader};

const MODELS: &str = "/usr/share/assimp/models";

fn obj_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| {
            panic!(
                "{}: {e} (install assimp-testmodels: scripts/setup.sh)",
                dir.display()
            )
        })
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            obj_files(&path, out);
        } else if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("obj"))
        {
            out.push(path);
        }
    }
}

/// Whether the file has a face statement, read independently of illum's loader: UTF-16 by its
/// byte-order mark, anything else as (lossy) UTF-8.
fn has_faces(path: &Path) -> bool {
    let bytes = std::fs::read(path).expect("read");
    let text = match bytes.as_slice() {
        [0xFE, 0xFF, rest @ ..] => String::from_utf16_lossy(
            &rest
                .chunks_exact(2)
                .map(|c| u16::from_be_bytes([c[0], c[1]]))
                .collect::<Vec<_>>(),
        ),
        [0xFF, 0xFE, rest @ ..] => String::from_utf16_lossy(
            &rest
                .chunks_exact(2)
                .map(|c| u16::from_le_bytes([c[0], c[1]]))
                .collect::<Vec<_>>(),
        ),
        _ => String::from_utf8_lossy(&bytes).into_owned(),
    };
    text.lines().any(|l| {
        let l = l.trim_start();
        l.starts_with("f ") || l.starts_with("f\t")
    })
}

/// The total area of the scene's triangles in object space.
fn area(scene: &illum::scene::Scene) -> f64 {
    let v = |p: [f32; 3]| glam::Vec3::from_array(p).as_dvec3();
    scene
        .meshes
        .iter()
        .flat_map(|m| {
            m.indices.chunks_exact(3).map(move |t| {
                let [a, b, c] = [t[0], t[1], t[2]].map(|i| v(m.positions[i as usize]));
                (b - a).cross(c - a).length() / 2.0
            })
        })
        .sum()
}

#[test]
fn at_least_95_percent_of_real_world_obj_files_with_faces_render() {
    let mut files = Vec::new();
    obj_files(Path::new(MODELS), &mut files);
    let (invalid, real): (Vec<PathBuf>, Vec<PathBuf>) = files
        .into_iter()
        .partition(|p| p.components().any(|c| c.as_os_str() == "invalid"));
    let with_faces: Vec<PathBuf> = real.into_iter().filter(|p| has_faces(p)).collect();
    assert!(
        with_faces.len() >= 15,
        "only {} OBJ files with faces found",
        with_faces.len()
    );

    let context = Context::new(&ContextOptions {
        validation: true,
        device: None,
    })
    .expect("a Vulkan device with the validation layer");
    let messages = context.validation_messages();
    let options = ModelOptions {
        size: Some((64, 48)),
        ..ModelOptions::default()
    };
    let mut failures = Vec::new();
    {
        let mut renderer = Renderer::new(&context).expect("renderer");
        for path in &with_faces {
            let outcome = SceneLoader::new()
                .load_model(path, &options)
                .map_err(|e| e.to_string())
                .and_then(|mut scene| {
                    // A background no shading gives (an unlit face is black), so that covered
                    // pixels can be told apart.
                    scene.image.background = glam::DVec3::new(0.25, 0.5, 0.75);
                    let image = renderer
                        .render(&scene, OutputFormat::Rgba8)
                        .map_err(|e| e.to_string())?;
                    let background = scene.image.background.as_vec3().to_array();
                    let covered = image
                        .rgba
                        .chunks_exact(4)
                        .filter(|p| p[..3] != background[..])
                        .count();
                    // The model covers some pixels, unless every triangle is degenerate (a file
                    // whose one face is a line, as number_formats.obj's is, draws nothing).
                    if covered < 16 && area(&scene) > 0.0 {
                        return Err(format!("only {covered} pixels show the model"));
                    }
                    Ok(scene.warnings.len())
                });
            match outcome {
                Ok(warnings) => println!("rendered {} ({warnings} warnings)", path.display()),
                Err(e) => {
                    println!("FAILED {}: {e}", path.display());
                    failures.push(format!("{}: {e}", path.display()));
                }
            }
        }
        // Files broken on purpose: an error or an image, never a panic (a panic fails the test).
        for path in &invalid {
            match SceneLoader::new().load_model(path, &options) {
                Ok(scene) => drop(renderer.render(&scene, OutputFormat::Rgba8)),
                Err(e) => println!("refused {}: {e}", path.display()),
            }
        }
    }
    drop(context);
    assert!(
        messages.instance_destroyed(),
        "a GPU object outlived its context"
    );
    assert_eq!(messages.count(), 0, "validation: {:#?}", messages.texts());
    let rendered = with_faces.len() - failures.len();
    println!(
        "{rendered} of {} OBJ files with faces rendered",
        with_faces.len()
    );
    assert!(
        rendered * 100 >= with_faces.len() * 95,
        "{rendered} of {} rendered; failures: {failures:#?}",
        with_faces.len()
    );
}
