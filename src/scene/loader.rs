//! Reading scenes (feature `scene-files`): [`SceneLoader`], and [`Scene::load`] and
//! [`Scene::from_str`] with a loader of their own.

use std::path::Path;

use super::model::{self, is_model_path, ModelOptions};
use super::{resolve, schema, validate, Budgets, Scene};
use crate::input::ReadPolicy;
use crate::Result;

impl Scene {
    /// Reads, parses and validates a scene file (`.toml` or `.json`), or loads a model file
    /// (`.gltf`, `.glb`, `.obj`) in its place with the default [`ModelOptions`].
    pub fn load(path: &Path) -> Result<Scene> {
        SceneLoader::new().load(path)
    }

    /// Parses and validates scene text. `path` names the file in messages, picks the syntax by its
    /// extension (`.json` is JSON, anything else TOML), and is the base for relative mesh paths.
    pub fn from_str(text: &str, path: &Path) -> Result<Scene> {
        SceneLoader::new().from_str(text, path)
    }
}

/// Loads many scenes, reading each OBJ and glTF file once (a batch, a sweep). Holds the loaded
/// meshes; a changed mesh file is not reread.
#[derive(Debug, Default)]
pub struct SceneLoader {
    files: resolve::MeshFiles,
}

impl SceneLoader {
    /// A loader with an empty mesh cache, reading files under the default [`ReadPolicy`].
    pub fn new() -> SceneLoader {
        SceneLoader::default()
    }

    /// A loader that reads every file (scene files, model files and everything they reference)
    /// under `policy`: confinement and the per-file byte budget.
    pub fn with_policy(policy: ReadPolicy) -> SceneLoader {
        let mut loader = SceneLoader::default();
        loader.files.images.policy = policy.clone();
        loader.files.policy = policy;
        loader
    }

    /// This loader, holding its scenes to `budgets`.
    pub fn with_budgets(mut self, budgets: Budgets) -> SceneLoader {
        self.files.budgets = budgets;
        self
    }

    /// How this loader reads files.
    pub fn policy(&self) -> &ReadPolicy {
        &self.files.policy
    }

    /// The budgets this loader holds its scenes to.
    pub fn budgets(&self) -> Budgets {
        self.files.budgets
    }

    /// Reads, parses and validates a scene file, or loads a model file in its place, like
    /// [`Scene::load`].
    pub fn load(&mut self, path: &Path) -> Result<Scene> {
        if is_model_path(path) {
            return self.load_model(path, &ModelOptions::default());
        }
        let text = crate::input::read_text(path, &self.files.policy)?;
        self.from_str(&text, path)
    }

    /// Loads a model file (`.gltf`, `.glb`, `.obj`) as a scene: its geometry and materials, and
    /// for glTF its lights and the camera `options` pick; without a camera the auto camera, without
    /// lights the light kit (`model`).
    pub fn load_model(&mut self, path: &Path, options: &ModelOptions) -> Result<Scene> {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut raw = schema::RawScene::default();
        raw.image.background = model::MODEL_BACKGROUND;
        if let Some((width, height)) = options.size {
            raw.image.width = i64::from(width);
            raw.image.height = i64::from(height);
        }
        if let Some(samples) = options.samples {
            raw.image.samples = i64::from(samples);
        }
        if model::is_gltf_path(path) {
            raw.include = Some(name);
        } else {
            raw.objects.push(schema::RawObject::drawing(name));
        }
        validate::validate(raw, path, &mut self.files, validate::Source::Model(options))
    }

    /// Parses and validates scene text, like [`Scene::from_str`].
    pub fn from_str(&mut self, text: &str, path: &Path) -> Result<Scene> {
        let raw = schema::parse(text, path)?;
        validate::validate(raw, path, &mut self.files, validate::Source::SceneFile)
    }

    /// Validates a scene document given as a value with the file schema (for example a TOML or
    /// JSON file read with serde and then edited). `path` names it in messages and is the base for
    /// relative mesh paths.
    pub fn from_value(&mut self, value: serde_json::Value, path: &Path) -> Result<Scene> {
        self.from_value_ref(&value, path)
    }

    /// [`SceneLoader::from_value`] for a document the caller keeps (a sweep's base, edited in
    /// place for each frame).
    pub fn from_value_ref(&mut self, value: &serde_json::Value, path: &Path) -> Result<Scene> {
        let raw = schema::from_value(value, path)?;
        validate::validate(raw, path, &mut self.files, validate::Source::SceneFile)
    }
}
