//! `image.outputs`, `position_space`, `normal_space`, `aov_files` and `aov_name` read from a
//! scene file's `[image]` table (feature `scene-files`).

use super::{template_problem, Aov, AovFiles, AovSet, Outputs, Space};
use crate::scene::check::Check;
use crate::scene::schema::{RawAovFiles, RawImage, RawSpace};
use crate::Result;

/// `image.outputs` and its keys from the raw `[image]` table: every name known, `"color"` among
/// them, no name twice, the template usable.
pub(in crate::scene) fn validate(check: &Check, raw: &RawImage) -> Result<Outputs> {
    let space = |s: Option<RawSpace>| match s {
        None | Some(RawSpace::World) => Space::World,
        Some(RawSpace::Eye) => Space::Eye,
    };
    let files = match raw.aov_files {
        None | Some(RawAovFiles::Layers) => AovFiles::Layers,
        Some(RawAovFiles::Separate) => AovFiles::Separate,
    };
    let mut aovs = AovSet::NONE;
    if let Some(list) = &raw.outputs {
        let mut color = false;
        for (i, name) in list.iter().enumerate() {
            let key = format!("image.outputs[{i}]");
            if name == "color" {
                if color {
                    return Err(check.error(key, "\"color\" is listed twice"));
                }
                color = true;
                continue;
            }
            let aov = match Aov::ALL.into_iter().find(|a| a.name() == name) {
                Some(aov) => aov,
                None => {
                    let names: Vec<&str> = Aov::ALL.iter().map(|a| a.name()).collect();
                    return Err(check.error(
                        key,
                        format!(
                            "{name:?} is not an output: use \"color\", {}",
                            names.join(", ")
                        ),
                    ));
                }
            };
            if aovs.contains(aov) {
                return Err(check.error(key, format!("{name:?} is listed twice")));
            }
            aovs = aovs.with(aov);
        }
        if !color {
            return Err(check.error(
                "image.outputs",
                "must include \"color\": every frame draws and writes its colour image, and                  the other outputs come from the same draw",
            ));
        }
    }
    let outputs = Outputs {
        aovs,
        position_space: space(raw.position_space),
        normal_space: space(raw.normal_space),
        files,
        name: raw.aov_name.clone(),
    };
    if let Some(problem) = template_problem(outputs.template(), files) {
        return Err(check.error("image.aov_name", problem));
    }
    Ok(outputs)
}

#[cfg(test)]
mod validation {
    use std::path::Path;

    use crate::scene::{Aov, AovFiles, Scene, Space};

    fn load(image: &str) -> crate::Result<Scene> {
        let toml = format!("[image]\n{image}\n[[objects]]\nmesh = \"sphere\"\n");
        Scene::from_str(&toml, Path::new("outputs.toml"))
    }

    fn error(image: &str) -> String {
        load(image).expect_err("refused").to_string()
    }

    #[test]
    fn outputs_and_their_keys_are_read() {
        let scene = load(
            "outputs = [\"color\", \"normal\", \"object_id\"]\nnormal_space = \"eye\"\n\
             aov_files = \"separate\"\naov_name = \"{scene}_{frame}_{aov}\"",
        )
        .expect("valid");
        let o = &scene.image.outputs;
        assert_eq!(
            o.aovs.iter().collect::<Vec<_>>(),
            [Aov::Normal, Aov::ObjectId]
        );
        assert_eq!(
            (o.position_space, o.normal_space),
            (Space::World, Space::Eye)
        );
        assert_eq!(o.files, AovFiles::Separate);
        assert!(load("").expect("valid").image.outputs.aovs.is_empty());
    }

    #[test]
    fn bad_outputs_name_the_key() {
        let e = error("outputs = [\"color\", \"depht\"]");
        assert!(e.contains("image.outputs[1]") && e.contains("depht"), "{e}");
        let e = error("outputs = [\"depth\"]");
        assert!(
            e.contains("image.outputs") && e.contains("\"color\""),
            "{e}"
        );
        let e = error("outputs = [\"color\", \"depth\", \"depth\"]");
        assert!(e.contains("image.outputs[2]") && e.contains("twice"), "{e}");
        let e =
            error("outputs = [\"color\", \"depth\"]\naov_files = \"separate\"\naov_name = \"x\"");
        assert!(e.contains("image.aov_name") && e.contains("{aov}"), "{e}");
        let e = error("normal_space = \"object\"");
        assert!(e.contains("normal_space"), "{e}");
        let toml = "[image]\noutputs = [\"color\", \"uv\"]\n[shading]\nrate = \"vertex\"\n";
        let e = Scene::from_str(toml, Path::new("outputs.toml"))
            .expect_err("refused")
            .to_string();
        assert!(e.contains("image.outputs") && e.contains("fragment"), "{e}");
    }
}
