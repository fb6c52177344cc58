//! The hard cases bundled into `illum check`: the equation's special cases from
//! `tests/hard_cases.rs` (0^0, n.L = 0, n.L < 0, L = -e, zero normals, cutoff 180, attenuation,
//! clamping per fragment and per vertex, colours far above 1) and two general scenes (highlights
//! with creases and a cone edge; Phong on a squashed sphere), plus `docs/scenes/hard.toml` (1e6
//! from the origin, shininess 2000, grazing angles). Each is a scene file in `cases/`, compiled
//! into the binary with the OBJ squares it names; [`bundled`] writes those into a temporary folder
//! and loads the scenes from there.

use std::path::PathBuf;

use crate::scene::Scene;
use crate::{Error, Result};

/// One bundled case: its name and its scene file's text.
struct Bundled {
    name: &'static str,
    toml: &'static str,
}

macro_rules! case {
    ($name:literal) => {
        Bundled {
            name: $name,
            toml: include_str!(concat!("cases/", $name, ".toml")),
        }
    };
}

const BUNDLED: &[Bundled] = &[
    case!("shininess-zero-n-dot-h-zero"),
    case!("shininess-zero-phong"),
    case!("n-dot-l-zero"),
    case!("light-behind"),
    case!("zero-halfway"),
    case!("zero-normal"),
    case!("spot-cutoff-180"),
    case!("quadratic-attenuation"),
    case!("hdr-clamped-rgba8"),
    case!("hdr-exr"),
    case!("per-vertex-clamp"),
    case!("highlights"),
    case!("phong-sphere"),
    Bundled {
        name: "far-from-origin",
        toml: include_str!("../../docs/scenes/hard.toml"),
    },
];

/// The OBJ files the cases name, by stem; every one is written for every case.
const MESHES: &[(&str, &str)] = &[
    ("flat", include_str!("cases/flat.obj")),
    ("small", include_str!("cases/small.obj")),
    ("leaning", include_str!("cases/leaning.obj")),
    ("steep", include_str!("cases/steep.obj")),
    ("zero-normals", include_str!("cases/zero-normals.obj")),
];

/// A scene to check and the name its row shows.
#[derive(Debug, Clone)]
pub struct Case {
    /// The bundled case's name, or the scene file's path.
    pub name: String,
    /// The loaded scene.
    pub scene: Scene,
}

/// The names of the bundled cases, in the order [`bundled`] returns them.
pub fn bundled_names() -> Vec<&'static str> {
    BUNDLED.iter().map(|b| b.name).collect()
}

/// The bundled cases, loaded (their meshes are read from a temporary folder that is gone when this
/// returns; a loaded scene holds its meshes).
pub fn bundled() -> Result<Vec<Case>> {
    let dir = tempfile::tempdir().map_err(|source| Error::Io {
        path: std::env::temp_dir(),
        source,
    })?;
    for (stem, text) in MESHES {
        let path = dir.path().join(format!("{stem}.obj"));
        std::fs::write(&path, text).map_err(|source| Error::Io { path, source })?;
    }
    BUNDLED
        .iter()
        .map(|b| {
            let path = dir.path().join(format!("{}.toml", b.name));
            let mut scene = Scene::from_str(b.toml, &path)?;
            scene.source = PathBuf::from(format!("bundled:{}", b.name));
            Ok(Case {
                name: b.name.to_string(),
                scene,
            })
        })
        .collect()
}
