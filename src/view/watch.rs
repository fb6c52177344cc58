//! Reload on change: polls the modification time and length of the scene file and of every file
//! the scene reads (OBJ meshes and the MTL files they name). Polling a handful of files a few times
//! a second costs nothing measurable and needs no platform watcher (`notify` would add a dependency
//! and its own thread for the same result).

use std::path::{Path, PathBuf};
use std::time::SystemTime;

use crate::scene::Scene;

/// What a file looked like at the last poll; `None` when it could not be read (missing, or being
/// replaced).
type Fingerprint = Option<(SystemTime, u64)>;

fn fingerprint(path: &Path) -> Fingerprint {
    let metadata = std::fs::metadata(path).ok()?;
    Some((metadata.modified().ok()?, metadata.len()))
}

/// The files a scene was built from, with their fingerprints.
#[derive(Debug)]
pub(crate) struct Watcher {
    files: Vec<(PathBuf, Fingerprint)>,
}

impl Watcher {
    /// Watches `scene_path` and the files `scene` (loaded from it) read. Call
    /// [`Watcher::changed`] to poll.
    pub(crate) fn new(scene_path: &Path, scene: Option<&Scene>) -> Watcher {
        let mut paths = vec![scene_path.to_path_buf()];
        if let Some(scene) = scene {
            paths.extend(dependencies(scene));
        }
        Watcher {
            files: paths
                .into_iter()
                .map(|path| {
                    let print = fingerprint(&path);
                    (path, print)
                })
                .collect(),
        }
    }

    /// True when any watched file changed since the last call (or since [`Watcher::new`]).
    pub(crate) fn changed(&mut self) -> bool {
        let mut changed = false;
        for (path, last) in &mut self.files {
            let now = fingerprint(path);
            if now != *last {
                *last = now;
                changed = true;
            }
        }
        changed
    }

    /// The watched files, the scene file first.
    #[cfg(test)]
    pub(crate) fn files(&self) -> impl Iterator<Item = &Path> {
        self.files.iter().map(|(path, _)| path.as_path())
    }
}

/// The OBJ files of `scene` (a mesh's name is its path unless it is built in) and the MTL files
/// they name with `mtllib`, relative to the OBJ's folder.
fn dependencies(scene: &Scene) -> Vec<PathBuf> {
    let mut paths = Vec::new();
    for mesh in &scene.meshes {
        let obj = Path::new(&mesh.name);
        if !obj.is_file() {
            // A built-in mesh ("sphere", "cube", "plane").
            continue;
        }
        let folder = obj.parent().unwrap_or(Path::new(""));
        if let Ok(text) = crate::input::read_text(obj, &crate::input::ReadPolicy::default()) {
            paths.extend(mtl_libraries(&text).map(|name| folder.join(name)));
        }
        paths.push(obj.to_path_buf());
    }
    paths.sort();
    paths.dedup();
    paths
}

/// The file names after `mtllib` statements (one or more per line, space separated).
fn mtl_libraries(obj_text: &str) -> impl Iterator<Item = &str> {
    obj_text.lines().flat_map(|line| {
        let mut words = line.split_whitespace();
        let names = match words.next() {
            Some("mtllib") => Some(words),
            _ => None,
        };
        names.into_iter().flatten()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Writes `text` and moves the modification time forward, so that the change is seen even on a
    /// file system with coarse timestamps.
    fn write(path: &Path, text: &str, seconds: u64) {
        std::fs::write(path, text).unwrap();
        let time = SystemTime::UNIX_EPOCH + std::time::Duration::from_secs(1_700_000_000 + seconds);
        std::fs::File::options()
            .write(true)
            .open(path)
            .unwrap()
            .set_modified(time)
            .unwrap();
    }

    #[test]
    fn sees_edits_to_the_scene_and_its_meshes() {
        let dir = tempfile::tempdir().unwrap();
        let mesh_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/meshes");
        for name in ["torus.obj", "torus.mtl"] {
            std::fs::copy(mesh_dir.join(name), dir.path().join(name)).unwrap();
        }
        let scene_path = dir.path().join("scene.toml");
        let text = "[[objects]]\nmesh = \"torus.obj\"\n[[objects]]\nmesh = \"sphere\"\n";
        write(&scene_path, text, 0);
        let scene = Scene::load(&scene_path).unwrap();
        let mut watcher = Watcher::new(&scene_path, Some(&scene));
        let names: Vec<String> = watcher
            .files()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["scene.toml", "torus.mtl", "torus.obj"]);
        assert!(!watcher.changed(), "nothing changed yet");

        write(&scene_path, &format!("{text}\n"), 1);
        assert!(watcher.changed());
        assert!(!watcher.changed(), "a change is reported once");

        let mtl = dir.path().join("torus.mtl");
        let mtl_text = std::fs::read_to_string(&mtl).unwrap();
        write(&mtl, &format!("{mtl_text}\n"), 2);
        assert!(watcher.changed());

        // Removing a file is a change too (an editor replacing it), and so is its return.
        let obj = dir.path().join("torus.obj");
        let obj_text = std::fs::read_to_string(&obj).unwrap();
        std::fs::remove_file(&obj).unwrap();
        assert!(watcher.changed());
        write(&obj, &obj_text, 3);
        assert!(watcher.changed());
        assert!(!watcher.changed());
    }

    #[test]
    fn a_scene_that_failed_to_load_is_still_watched() {
        let dir = tempfile::tempdir().unwrap();
        let scene_path = dir.path().join("scene.toml");
        write(&scene_path, "[[objects]]\nmesh = 3\n", 0);
        assert!(Scene::load(&scene_path).is_err());
        let mut watcher = Watcher::new(&scene_path, None);
        assert!(!watcher.changed());
        write(&scene_path, "[[objects]]\nmesh = \"cube\"\n", 1);
        assert!(watcher.changed());
    }

    #[test]
    fn mtllib_lines() {
        let text = "# a\nmtllib a.mtl b.mtl\nv 0 0 0\n  mtllib  c.mtl\nusemtl x\nmtllibx no\n";
        assert_eq!(
            mtl_libraries(text).collect::<Vec<_>>(),
            ["a.mtl", "b.mtl", "c.mtl"]
        );
    }
}
