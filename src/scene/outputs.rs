//! `image.outputs`: the images a frame writes beside its colour (AOVs, "arbitrary output values"
//! as renderers call them), the space positions and normals are given in, and the files they go
//! to (`docs/outputs.md`). Pure data, its checks and its file names; the GPU side is
//! `render::aov`, the files `output::aov`.

use std::path::{Path, PathBuf};

// The `[image]` keys that set them, read from a scene file: feature `scene-files`.
#[cfg(feature = "scene-files")]
mod keys;
#[cfg(feature = "scene-files")]
pub(super) use keys::validate;

/// One output beside the colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Aov {
    /// Linear eye-space distance along −Z (f32; `inf` for background).
    Depth,
    /// The surface point, world or eye space ([`Outputs::position_space`]).
    Position,
    /// The shading normal after interpolation and renormalisation (before any normal map),
    /// flipped on a back face; world or eye space ([`Outputs::normal_space`]).
    Normal,
    /// The mesh's UV set 0 (TEXCOORD_0, OBJ `vt`), untransformed; 0 where the mesh has none.
    Uv,
    /// The object: 1 + its `objects[]` index in the scene file, or for an object of an included
    /// glTF file or a model file, 1 + the scene file's object count + its glTF node; 0 for
    /// background.
    ObjectId,
    /// 1 + the material's index in the scene's material table; 0 for background.
    MaterialId,
    /// 1 + the placement's index among its object's instances (`objects[].instances`,
    /// EXT_mesh_gpu_instancing); 1 for an object placed once; 0 for background.
    InstanceId,
    /// The fraction of the pixel's samples on the pixel's object (1 or 0 with one sample).
    Coverage,
}

impl Aov {
    /// Every output, in file and channel order.
    pub const ALL: [Aov; 8] = [
        Aov::Depth,
        Aov::Position,
        Aov::Normal,
        Aov::Uv,
        Aov::ObjectId,
        Aov::MaterialId,
        Aov::InstanceId,
        Aov::Coverage,
    ];

    /// Its name in `image.outputs`, `--aov` and file names.
    pub fn name(self) -> &'static str {
        match self {
            Aov::Depth => "depth",
            Aov::Position => "position",
            Aov::Normal => "normal",
            Aov::Uv => "uv",
            Aov::ObjectId => "object_id",
            Aov::MaterialId => "material_id",
            Aov::InstanceId => "instance_id",
            Aov::Coverage => "coverage",
        }
    }

    /// The output `name` names (`id` is short for `object_id`).
    pub fn from_name(name: &str) -> Option<Aov> {
        if name == "id" {
            return Some(Aov::ObjectId);
        }
        Aov::ALL.into_iter().find(|a| a.name() == name)
    }

    /// Whether it is an integer ID (PNG16 as a file of its own) rather than floats (EXR).
    pub fn is_id(self) -> bool {
        matches!(self, Aov::ObjectId | Aov::MaterialId | Aov::InstanceId)
    }

    fn bit(self) -> u8 {
        1 << (self as u8)
    }
}

/// A set of outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct AovSet(u8);

impl AovSet {
    /// No output beside the colour.
    pub const NONE: AovSet = AovSet(0);

    /// Whether `aov` is in the set.
    pub fn contains(self, aov: Aov) -> bool {
        self.0 & aov.bit() != 0
    }

    /// The set with `aov` added.
    pub fn with(self, aov: Aov) -> AovSet {
        AovSet(self.0 | aov.bit())
    }

    /// Whether the set is empty (colour only).
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// Its members, in [`Aov::ALL`]'s order.
    pub fn iter(self) -> impl Iterator<Item = Aov> {
        Aov::ALL.into_iter().filter(move |a| self.contains(*a))
    }
}

impl FromIterator<Aov> for AovSet {
    fn from_iter<I: IntoIterator<Item = Aov>>(iter: I) -> AovSet {
        iter.into_iter().fold(AovSet::NONE, AovSet::with)
    }
}

/// The space of positions or normals.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Space {
    /// World space (the scene file's).
    #[default]
    World,
    /// Eye space: the camera at the origin looking down −Z, +Y up.
    Eye,
}

/// How the outputs are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum AovFiles {
    /// One OpenEXR file with a named channel per value (`depth`, `normal.X`, `object_id`, ...).
    #[default]
    Layers,
    /// One file per output: OpenEXR for floats, 16-bit grey PNG for IDs.
    Separate,
}

/// `image.outputs` and the keys that go with it.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Outputs {
    /// The outputs beside the colour; empty: colour only.
    pub aovs: AovSet,
    /// `image.position_space`.
    pub position_space: Space,
    /// `image.normal_space`.
    pub normal_space: Space,
    /// `image.aov_files`.
    pub files: AovFiles,
    /// `image.aov_name`: the file name template without extension; `None`: [`Outputs::template`]'s
    /// default.
    pub name: Option<String>,
}

/// Placeholders an `image.aov_name` template may use.
pub const PLACEHOLDERS: [&str; 4] = ["{stem}", "{scene}", "{frame}", "{aov}"];

/// What names a frame's files: its colour output and, in a batch, its input and sweep frame.
#[derive(Debug, Clone, Copy)]
pub struct FrameName<'a> {
    /// The colour image's path; the outputs go in its folder.
    pub color: &'a Path,
    /// The scene or sweep file's stem (`{scene}`); the colour file's stem for `illum render`.
    pub scene: &'a str,
    /// The sweep frame (`{frame}`, five digits); 0 for a scene.
    pub frame: usize,
}

impl Outputs {
    /// The file name template: `image.aov_name`, else `{stem}_aovs` for [`AovFiles::Layers`] and
    /// `{stem}_{aov}` for [`AovFiles::Separate`].
    pub fn template(&self) -> &str {
        match (&self.name, self.files) {
            (Some(name), _) => name,
            (None, AovFiles::Layers) => "{stem}_aovs",
            (None, AovFiles::Separate) => "{stem}_{aov}",
        }
    }

    /// The files a frame named `name` writes besides its colour, with the output each holds
    /// (`None`: every output, as layers): empty for colour only.
    pub fn files(&self, name: &FrameName<'_>) -> Vec<(Option<Aov>, PathBuf)> {
        if self.aovs.is_empty() {
            return Vec::new();
        }
        let dir = name.color.parent().unwrap_or(Path::new(""));
        let stem = name
            .color
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let fill = |aov: &str| {
            self.template()
                .replace("{stem}", &stem)
                .replace("{scene}", name.scene)
                .replace("{frame}", &format!("{:05}", name.frame))
                .replace("{aov}", aov)
        };
        match self.files {
            AovFiles::Layers => vec![(None, dir.join(format!("{}.exr", fill("aovs"))))],
            AovFiles::Separate => self
                .aovs
                .iter()
                .map(|aov| {
                    let ext = if aov.is_id() { "png" } else { "exr" };
                    (Some(aov), dir.join(format!("{}.{ext}", fill(aov.name()))))
                })
                .collect(),
        }
    }
}

/// Why an `image.aov_name` template cannot name files, or `None` if it can.
pub fn template_problem(template: &str, files: AovFiles) -> Option<String> {
    if template.is_empty() {
        return Some("must not be empty".to_string());
    }
    if template.contains(['/', '\\']) || template == "." || template == ".." {
        return Some("names a file in the colour image's folder: no folder separators".to_string());
    }
    let mut rest = template.to_string();
    for placeholder in PLACEHOLDERS {
        rest = rest.replace(placeholder, "");
    }
    if rest.contains(['{', '}']) {
        return Some(format!(
            "{template:?} has an unknown placeholder: the placeholders are {}",
            PLACEHOLDERS.join(", ")
        ));
    }
    if files == AovFiles::Separate && !template.contains("{aov}") {
        return Some(
            "must contain {aov} with aov_files = \"separate\" (one file per output)".to_string(),
        );
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outputs(aovs: &[Aov], files: AovFiles, name: Option<&str>) -> Outputs {
        Outputs {
            aovs: aovs.iter().copied().collect(),
            files,
            name: name.map(str::to_string),
            ..Outputs::default()
        }
    }

    #[test]
    fn names_round_trip_and_id_is_object_id() {
        for aov in Aov::ALL {
            assert_eq!(Aov::from_name(aov.name()), Some(aov));
        }
        assert_eq!(Aov::from_name("id"), Some(Aov::ObjectId));
        assert_eq!(Aov::from_name("ids"), None);
    }

    #[test]
    fn files_follow_the_template() {
        let name = FrameName {
            color: Path::new("out/orbit_00042.png"),
            scene: "orbit",
            frame: 42,
        };
        let layers = outputs(&[Aov::Depth, Aov::ObjectId], AovFiles::Layers, None);
        assert_eq!(
            layers.files(&name),
            vec![(None, PathBuf::from("out/orbit_00042_aovs.exr"))]
        );
        let separate = outputs(
            &[Aov::ObjectId, Aov::Depth],
            AovFiles::Separate,
            Some("{scene}_{frame}_{aov}"),
        );
        assert_eq!(
            separate.files(&name),
            vec![
                (Some(Aov::Depth), PathBuf::from("out/orbit_00042_depth.exr")),
                (
                    Some(Aov::ObjectId),
                    PathBuf::from("out/orbit_00042_object_id.png")
                ),
            ]
        );
        assert!(outputs(&[], AovFiles::Layers, None).files(&name).is_empty());
    }

    #[test]
    fn bad_templates_are_refused() {
        assert!(template_problem("{stem}_{aov}", AovFiles::Separate).is_none());
        assert!(template_problem("{stem}", AovFiles::Layers).is_none());
        assert!(template_problem("{stem}", AovFiles::Separate).is_some());
        assert!(template_problem("../{stem}_{aov}", AovFiles::Separate).is_some());
        assert!(template_problem("{stem}_{aovs}", AovFiles::Layers).is_some());
        assert!(template_problem("", AovFiles::Layers).is_some());
    }
}
