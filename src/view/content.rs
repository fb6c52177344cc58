//! The scene as the viewer shows it: the file's scene at the window's size, the orbit camera once
//! the user moves it, its live upload, and the watcher that reloads it when its files change.

use std::path::{Path, PathBuf};

use ash::vk;

use super::orbit::Orbit;
use super::target::TargetShape;
use super::watch::Watcher;
use crate::render::{DepthTest, LiveScene, Renderer};
use crate::scene::{is_model_path, Camera, ModelOptions, OutputFormat, Scene, SceneLoader};
use crate::{Error, Result};

/// Loads the scene file, or the model file with `model`, and shows its warnings.
pub(super) fn load(path: &Path, model: &ModelOptions) -> Result<Scene> {
    let scene = if is_model_path(path) {
        SceneLoader::new().load_model(path, model)?
    } else {
        Scene::load(path)?
    };
    for warning in &scene.warnings {
        eprintln!("warning: {warning}");
    }
    Ok(scene)
}

/// The scene as shown: the file's scene with the window's size and, once the user has moved it, the
/// orbit's camera.
pub(super) struct Content {
    pub(super) path: PathBuf,
    pub(super) model: ModelOptions,
    pub(super) scene: Scene,
    pub(super) file_camera: Camera,
    pub(super) orbit: Option<Orbit>,
    /// The scene on the GPU, uploaded on its first frame; its camera is `scene.camera`.
    pub(super) live: Option<LiveScene>,
    /// Whether the orbit changed since the live scene's camera was set.
    pub(super) camera_changed: bool,
    /// Live scenes uploaded in this session (carried over reloads).
    pub(super) uploads: u64,
    pub(super) watcher: Watcher,
    /// Whether the current scene's first frame was announced.
    pub(super) announced: bool,
}

impl Content {
    pub(super) fn new(path: &Path, model: &ModelOptions, scene: Scene) -> Content {
        Content {
            path: path.to_path_buf(),
            model: model.clone(),
            watcher: Watcher::new(path, Some(&scene)),
            file_camera: scene.camera.clone(),
            scene,
            orbit: None,
            live: None,
            camera_changed: false,
            uploads: 0,
            announced: false,
        }
    }

    /// The encoding the scene's PNG would have (`illum render SCENE -o OUT.png`).
    pub(super) fn output(&self) -> OutputFormat {
        self.scene.image.format.unwrap_or(OutputFormat::Rgba8)
    }

    /// What the lit pass's target must be at `extent` for this scene.
    pub(super) fn target_shape(&self, extent: vk::Extent2D) -> TargetShape {
        TargetShape {
            extent,
            samples: self.scene.image.samples,
            depth_test: DepthTest::of(self.file_camera.depth),
        }
    }

    /// The live scene with the current camera, uploaded on first use.
    pub(super) fn live(&mut self, renderer: &mut Renderer) -> Result<&mut LiveScene> {
        let camera = match &self.orbit {
            Some(orbit) => orbit.apply(&self.file_camera),
            None => self.file_camera.clone(),
        };
        if self.live.is_none() {
            self.scene.camera = camera;
            let mut live = renderer.prepare_live(&self.scene)?;
            // Clamped and culled for the swapchain's encoding, as `illum render` for the PNG.
            live.output = Some(self.output());
            self.live = Some(live);
            self.uploads += 1;
        } else if self.camera_changed {
            if let Some(live) = &mut self.live {
                live.set_camera(camera)?;
            }
        }
        self.camera_changed = false;
        let live = self
            .live
            .as_mut()
            .ok_or(Error::Internal("the viewer's live scene just made"))?;
        self.scene.camera.clone_from(&live.scene().camera);
        Ok(live)
    }

    /// Replaces the scene with the file's new contents if they load, fit the device at `extent`
    /// and upload; keeps the orbit unless the file's camera changed. The old live scene is
    /// retired: frames in flight may still read it.
    pub(super) fn reload(&mut self, renderer: &mut Renderer, extent: vk::Extent2D) -> Result<()> {
        let scene = load(&self.path, &self.model)?;
        let mut next = Content::new(&self.path, &self.model, scene);
        if next.file_camera == self.file_camera {
            next.orbit.clone_from(&self.orbit);
        }
        next.uploads = self.uploads;
        // Fails here, not at the next frame, for what only the device can check (limits).
        let mut sized = next.scene.clone();
        sized.image.width = extent.width;
        sized.image.height = extent.height;
        renderer.check_limits(&sized)?;
        next.live(renderer)?;
        if let Some(live) = self.live.take() {
            renderer.retire(live);
        }
        *self = next;
        Ok(())
    }

    /// The camera goes back to the file's.
    pub(super) fn reset_camera(&mut self) {
        self.orbit = None;
        self.camera_changed = true;
    }

    pub(super) fn camera_moved(&mut self) -> &mut Orbit {
        self.camera_changed = true;
        let camera = &self.file_camera;
        self.orbit.get_or_insert_with(|| Orbit::new(camera))
    }
}
