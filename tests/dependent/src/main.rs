//! Renders a small scene with illum as a plain dependency, under the validation layer, and holds
//! it to illum's f64 reference: exit status 0 only if every pixel away from edges is within 1 LSB
//! and the layer said nothing.

use std::path::Path;
use std::process::ExitCode;

use illum::gpu::{Context, ContextOptions};
use illum::output::quantize_image;
use illum::reference::render_reference_as;
use illum::render::Renderer;
use illum::scene::{OutputFormat, Scene};

const SCENE: &str = r#"
[image]
width = 96
height = 64
[camera]
eye = [0, 1, 4]
[materials.red]
diffuse = [0.8, 0.1, 0.1]
specular = [0.5, 0.5, 0.5]
shininess = 32
[[objects]]
mesh = "sphere"
material = "red"
[[lights]]
type = "point"
position = [2, 3, 3]
attenuation = [1, 0.05, 0.01]
"#;

fn main() -> ExitCode {
    match run() {
        Ok(summary) => {
            println!("{summary}");
            ExitCode::SUCCESS
        }
        Err(error) => {
            eprintln!("illum-dependent: {error}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<String, String> {
    let scene = Scene::from_str(SCENE, Path::new("dependent.toml")).map_err(|e| e.to_string())?;
    let context = Context::new(&ContextOptions {
        validation: true,
        device: None,
    })
    .map_err(|e| e.to_string())?;
    let messages = context.validation_messages();
    let image = Renderer::new(&context)
        .and_then(|mut renderer| renderer.render(&scene, OutputFormat::Rgba8))
        .map_err(|e| e.to_string())?;
    drop(context);
    if messages.count() != 0 {
        return Err(format!("{} validation message(s)", messages.count()));
    }
    let actual = quantize_image(&image.rgba, OutputFormat::Rgba8);
    let reference = render_reference_as(&scene, OutputFormat::Rgba8);
    let expected = quantize_image(&reference.to_rgba32f(), OutputFormat::Rgba8);
    let edges = reference.edge_mask();
    let mut compared = 0;
    let mut lit = 0;
    for (i, edge) in edges.iter().enumerate() {
        if *edge {
            continue;
        }
        let pixel = &actual[i * 4..i * 4 + 4];
        let off = (0..4)
            .map(|c| pixel[c].abs_diff(expected[i * 4 + c]))
            .max()
            .unwrap_or(0);
        if off > 1 {
            return Err(format!(
                "pixel {i}: {pixel:?}, the reference has {:?}",
                &expected[i * 4..i * 4 + 4]
            ));
        }
        compared += 1;
        lit += usize::from(pixel[0] > 20);
    }
    if lit < 500 {
        return Err(format!("only {lit} lit pixels: the sphere is missing"));
    }
    Ok(format!(
        "ok: {compared} pixels within 1 LSB of the reference, {lit} lit"
    ))
}
