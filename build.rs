//! Compiles every GLSL shader in `shaders/` to SPIR-V in `OUT_DIR` with glslang (through shaderc).
//!
//! Stages are picked by extension (`.vert`, `.frag`, `.comp`); `#include "x.glsl"` resolves against the
//! including file's folder and then `shaders/include/`. A GLSL error fails the build with glslang's
//! `file:line: error` text. Every shader and include is a `rerun-if-changed` input.

use std::path::{Path, PathBuf};

// Linked for its build script only: it adds the glslang and SPIRV-Tools libraries that Debian's
// libshaderc_combined.a lacks (see crates/glslang-link).
use illum_glslang_link as _;

/// Preprocessor definitions: (name, value).
type Macros = Vec<(&'static str, String)>;

/// Lights a lit fragment stage takes as flat inputs at most (`ILLUM_FLAT_LIGHTS`); more are read
/// from LightBuffer. Mirrored into Rust as `MAX_FLAT_LIGHTS` (`OUT_DIR/lit_modules.rs`).
const MAX_FLAT_LIGHTS: u32 = 4;

/// Steps of shaders/bench/walk.frag (`WALK_STEP` 1 to this), each built as `walk_<n>.frag.spv`.
/// Mirrored into Rust as `WALK_STEPS`.
const WALK_STEPS: u32 = 5;

/// The stage interfaces lit.vert and lit.frag are built for (shaders/include/varyings.glsl), each
/// a pair of modules `lit_<name>.vert.spv` and `lit_<name>.frag.spv`, and per fragment also
/// `lit_<name>_fp16.frag.spv` (the bench's fp16 variant: the equation in float16_t arithmetic).
fn lit_interfaces() -> Vec<(String, Macros)> {
    let flag = |name: &'static str| (name, "1".to_string());
    let mut interfaces = vec![("gouraud".to_string(), vec![flag("ILLUM_GOURAUD")])];
    for position in [false, true] {
        let p = u32::from(position);
        let mut base = vec![];
        if position {
            base.push(flag("ILLUM_POSITION"));
        }
        for lights in 0..=MAX_FLAT_LIGHTS {
            let mut macros = base.clone();
            macros.push(flag("ILLUM_FLAT_MATERIAL"));
            macros.push(("ILLUM_FLAT_LIGHTS", lights.to_string()));
            interfaces.push((format!("p{p}_l{lights}"), macros));
        }
        // The bench's walk back to the interface before flat inputs: the material read per
        // fragment, then also every varying written and declared.
        interfaces.push((format!("p{p}_l0_ubo"), base));
    }
    interfaces.push(("every".to_string(), vec![flag("ILLUM_EVERY_VARYING")]));
    interfaces
}

fn stage_of(path: &Path) -> Option<shaderc::ShaderKind> {
    match path.extension()?.to_str()? {
        "vert" => Some(shaderc::ShaderKind::Vertex),
        "frag" => Some(shaderc::ShaderKind::Fragment),
        "comp" => Some(shaderc::ShaderKind::Compute),
        _ => None,
    }
}

fn files_under(dir: &Path, found: &mut Vec<PathBuf>) {
    let entries =
        std::fs::read_dir(dir).unwrap_or_else(|e| fail(&format!("{}: {e}", dir.display())));
    for entry in entries {
        let path = entry
            .unwrap_or_else(|e| fail(&format!("{}: {e}", dir.display())))
            .path();
        if path.is_dir() {
            files_under(&path, found);
        } else {
            found.push(path);
        }
    }
}

fn fail(message: &str) -> ! {
    eprintln!("{message}");
    std::process::exit(1);
}

fn main() {
    let root =
        PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let shader_dir = root.join("shaders");
    let include_dir = shader_dir.join("include");

    let mut files = Vec::new();
    files_under(&shader_dir, &mut files);
    files.sort();
    // New files in a folder change its listing, which cargo sees through the folder's own entry.
    println!("cargo:rerun-if-changed={}", shader_dir.display());
    println!("cargo:rerun-if-changed={}", include_dir.display());
    for file in &files {
        println!("cargo:rerun-if-changed={}", file.display());
    }

    let compiler =
        shaderc::Compiler::new().unwrap_or_else(|| fail("shaderc: cannot create a compiler"));
    let mut builds: Vec<(&PathBuf, String, Macros)> = Vec::new();
    let mut lit_modules = Vec::new();
    for file in files.iter().filter(|f| stage_of(f).is_some()) {
        let file_name = file
            .file_name()
            .expect("a file has a name")
            .to_string_lossy()
            .into_owned();
        let (stem, extension) = file_name
            .rsplit_once('.')
            .expect("a shader has an extension");
        if file.parent() == Some(shader_dir.as_path()) && stem == "lit" {
            for (name, macros) in lit_interfaces() {
                let output = format!("lit_{name}.{extension}");
                lit_modules.push(output.clone());
                builds.push((file, output, macros.clone()));
                if extension == "frag" && name != "gouraud" {
                    let output = format!("lit_{name}_fp16.frag");
                    let mut macros = macros;
                    macros.push(("ILLUM_FP16", "1".to_string()));
                    lit_modules.push(output.clone());
                    builds.push((file, output, macros));
                }
            }
        } else if stem == "walk" {
            for step in 1..=WALK_STEPS {
                let output = format!("walk_{step}.{extension}");
                lit_modules.push(output.clone());
                builds.push((file, output, vec![("WALK_STEP", step.to_string())]));
            }
        } else {
            builds.push((file, file_name, Vec::new()));
        }
    }
    write_lit_modules(&out_dir, &lit_modules);
    for (file, output, macros) in builds {
        let kind = stage_of(file).expect("filtered above");
        let source = std::fs::read_to_string(file)
            .unwrap_or_else(|e| fail(&format!("{}: {e}", file.display())));
        let mut options = shaderc::CompileOptions::new()
            .unwrap_or_else(|| fail("shaderc: cannot create options"));
        for (name, value) in &macros {
            options.add_macro_definition(name, Some(value));
        }
        options.set_target_env(
            shaderc::TargetEnv::Vulkan,
            shaderc::EnvVersion::Vulkan1_3 as u32,
        );
        // In SPIR-V 1.6 glslang writes a compute shader's workgroup size as LocalSizeId, which
        // needs maintenance4 enabled, and an engine's device (`ExternalContext`) may not have it;
        // SPIR-V 1.5 keeps LocalSize. The graphics stages stay at 1.6.
        if kind == shaderc::ShaderKind::Compute {
            options.set_target_spirv(shaderc::SpirvVersion::V1_5);
        }
        options.set_source_language(shaderc::SourceLanguage::GLSL);
        options.set_optimization_level(shaderc::OptimizationLevel::Performance);
        options.set_warnings_as_errors();
        // Keeps OpName/OpMemberName, so reflection (tests/std140_layout.rs) checks names too and
        // validation messages can name shader variables.
        options.set_generate_debug_info();
        let include_dir = include_dir.clone();
        options.set_include_callback(move |requested, _kind, requester, _depth| {
            let beside = Path::new(requester).parent().map(|p| p.join(requested));
            let candidates = beside.into_iter().chain([include_dir.join(requested)]);
            for candidate in candidates {
                if let Ok(content) = std::fs::read_to_string(&candidate) {
                    return Ok(shaderc::ResolvedInclude {
                        resolved_name: candidate.display().to_string(),
                        content,
                    });
                }
            }
            Err(format!(
                "cannot find include \"{requested}\" (from {requester})"
            ))
        });
        let name = file.display().to_string();
        let artifact = compiler
            .compile_into_spirv(&source, kind, &name, "main", Some(&options))
            .unwrap_or_else(|e| fail(&format!("shader compilation failed:\n{e}")));
        if artifact.get_num_warnings() > 0 {
            println!("cargo:warning={}", artifact.get_warning_messages());
        }
        let target = out_dir.join(format!("{output}.spv"));
        std::fs::write(&target, artifact.as_binary_u8())
            .unwrap_or_else(|e| fail(&format!("{}: {e}", target.display())));
    }
}

/// `OUT_DIR/lit_modules.rs`, included by src/gpu/shader.rs: `MAX_FLAT_LIGHTS`, `WALK_STEPS` and the
/// lit and walk modules by output name.
fn write_lit_modules(out_dir: &Path, modules: &[String]) {
    let mut text = format!(
        "/// Lights a lit fragment stage takes as flat inputs at most (build.rs).\n\
         pub const MAX_FLAT_LIGHTS: u32 = {MAX_FLAT_LIGHTS};\n\
         /// Steps of shaders/bench/walk.frag (build.rs).\n\
         pub const WALK_STEPS: u32 = {WALK_STEPS};\n\
         /// The builds of lit.vert and lit.frag by output name (build.rs, `lit_interfaces`).\n\
         const LIT_MODULES: &[(&str, &[u8])] = &[\n"
    );
    for module in modules {
        let path = out_dir.join(format!("{module}.spv"));
        text.push_str(&format!(
            "    ({module:?}, include_bytes!({:?})),\n",
            path.display().to_string()
        ));
    }
    text.push_str("];\n");
    let target = out_dir.join("lit_modules.rs");
    std::fs::write(&target, text).unwrap_or_else(|e| fail(&format!("{}: {e}", target.display())));
}
