//! Sweep files (`docs/batch.md`): one base scene and a list of keys, each with a generator that gives
//! its value at every frame. A frame's scene is the base document with each key set to its generator's
//! value, in order, then validated as a scene.
//!
//! Loading a sweep reads the base scene once and checks the sweep itself (generators, lengths,
//! finiteness, and the key paths by building frame 0's document), in time linear in the file; the
//! frames' scenes are validated only when asked for, so a 10,000-frame sweep costs one frame's work
//! up front. A frame's scene is read from the base document itself, its keys set in place and put
//! back afterwards, so a frame never copies a large base; a frame's output format needs only the
//! `[image]` keys.

use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;
use serde_json::Value;

use super::document::{self, KeyPath, Undo};
use crate::input::ReadPolicy;
use crate::scene::{syntax, OutputFormat, Scene, SceneLoader};
use crate::{Error, Result};

/// The most frames a sweep may have: frame numbers then fit the five digits of `<stem>_<frame:05>`,
/// so the file names sort in frame order.
pub const MAX_FRAMES: usize = 100_000;

/// The whole sweep file: nothing but `[sweep]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    sweep: RawSweep,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    base: String,
    /// `i64` so that `frames = 0` or `-1` reports the range, not a type mismatch.
    frames: i64,
    /// Kept as tables and read one by one, so an error names `sweep.vary[i]` (and its line).
    #[serde(default)]
    vary: Vec<toml::Spanned<toml::Table>>,
}

/// One `[[sweep.vary]]`: a key and exactly one generator.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVary {
    key: String,
    orbit: Option<Orbit>,
    range: Option<Vec<Point>>,
    path: Option<Vec<Point>>,
    values: Option<Vec<toml::Value>>,
}

/// A circle around the +Y axis through `center`: frame f of F is at angle
/// `start + 360 * turns * f / F` degrees, turning from +Z towards +X.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct Orbit {
    #[serde(default)]
    center: [f64; 3],
    radius: f64,
    /// Above `center`, along +Y.
    #[serde(default)]
    height: f64,
    #[serde(default = "one_turn")]
    turns: f64,
    /// Degrees; 0 puts frame 0 at `center + [0, height, radius]`.
    #[serde(default)]
    start: f64,
}

fn one_turn() -> f64 {
    1.0
}

/// A point of a `range` or `path`: a number or a vector of numbers.
#[derive(Debug, Clone, PartialEq)]
enum Point {
    Scalar(f64),
    Vector(Vec<f64>),
}

impl Point {
    fn components(&self) -> &[f64] {
        match self {
            Point::Scalar(x) => std::slice::from_ref(x),
            Point::Vector(v) => v,
        }
    }

    fn shape(&self) -> String {
        match self {
            Point::Scalar(_) => "is a number".to_string(),
            Point::Vector(v) => format!("has {} numbers", v.len()),
        }
    }
}

impl<'de> Deserialize<'de> for Point {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct PointVisitor;
        impl<'de> Visitor<'de> for PointVisitor {
            type Value = Point;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an array of numbers")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Point, E> {
                Ok(Point::Scalar(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Point, E> {
                Ok(Point::Scalar(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Point, E> {
                Ok(Point::Scalar(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Point, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
                Ok(Point::Vector(v))
            }
        }
        deserializer.deserialize_any(PointVisitor)
    }
}

/// What gives a key its value at each frame.
#[derive(Debug, Clone, PartialEq)]
enum Generator {
    Orbit(Orbit),
    /// Piecewise linear through the points, each segment an equal share of the frames; a `range` is
    /// the two-point path.
    Path(Vec<Point>),
    /// Frame f takes `values[f % len]`.
    Values(Vec<Value>),
}

impl Generator {
    fn value(&self, frame: usize, frames: usize) -> Result<Value, String> {
        match self {
            Generator::Orbit(o) => {
                let angle = (o.start + 360.0 * o.turns * frame as f64 / frames as f64).to_radians();
                let (sin, cos) = angle.sin_cos();
                let p = [
                    o.center[0] + o.radius * sin,
                    o.center[1] + o.height,
                    o.center[2] + o.radius * cos,
                ];
                p.iter().map(|&x| document::number(x)).collect()
            }
            Generator::Path(points) => {
                let segments = points.len() - 1;
                // Computed as (f * segments) / (F - 1) so that frames landing on a point give its
                // index exactly, and `1 - u` and `u` below are exactly 1 and 0 there.
                let s = if frames > 1 {
                    (frame * segments) as f64 / (frames - 1) as f64
                } else {
                    0.0
                };
                let seg = (s.floor() as usize).min(segments - 1);
                let u = s - seg as f64;
                let (a, b) = (points[seg].components(), points[seg + 1].components());
                let mixed: Vec<f64> = a
                    .iter()
                    .zip(b)
                    .map(|(a, b)| (1.0 - u) * a + u * b)
                    .collect();
                match points[0] {
                    Point::Scalar(_) => document::number(mixed[0]),
                    Point::Vector(_) => mixed.iter().map(|&x| document::number(x)).collect(),
                }
            }
            Generator::Values(values) => Ok(values[frame % values.len()].clone()),
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
struct Vary {
    key: KeyPath,
    generator: Generator,
}

/// A base scene document, shared by the sweeps over it.
pub(crate) type SharedBase = Arc<Mutex<Value>>;

/// The document, locked. A panic while the lock was held cannot leave a frame's edits behind:
/// they are put back before any code that could panic runs on the document.
fn lock(base: &SharedBase) -> MutexGuard<'_, Value> {
    base.lock().unwrap_or_else(|p| p.into_inner())
}

/// A loaded sweep: its base scene document and its overrides, checked.
#[derive(Debug)]
pub struct Sweep {
    path: PathBuf,
    base_path: PathBuf,
    /// Edited in place while a frame's scene is read from it, and put back (hence the lock);
    /// shared by the sweeps of a batch over one base.
    base: SharedBase,
    frames: usize,
    vary: Vec<Vary>,
    /// Whether some key lies in `[image]`, so that the format may change from frame to frame.
    varies_image: bool,
}

impl Sweep {
    /// Reads a sweep file and its base scene.
    pub fn load(path: &Path) -> Result<Sweep> {
        Sweep::load_with(path, &ReadPolicy::default())
    }

    /// Reads a sweep file and its base scene under `policy`.
    pub fn load_with(path: &Path, policy: &ReadPolicy) -> Result<Sweep> {
        let text = crate::input::read_text(path, policy)?;
        Sweep::from_str_with(&text, path, policy)
    }

    /// Parses sweep text; `path` names it in messages and is the base for the `base` path.
    pub fn from_str(text: &str, path: &Path) -> Result<Sweep> {
        Sweep::from_str_with(text, path, &ReadPolicy::default())
    }

    /// [`Sweep::from_str`], reading the base scene under `policy`.
    pub fn from_str_with(text: &str, path: &Path, policy: &ReadPolicy) -> Result<Sweep> {
        Sweep::parse(text, path, |base_path| {
            Sweep::read_base(path, base_path, policy)
        })
    }

    /// Reads the base scene `base_path` of the sweep `path` under `policy`; an unreadable one is
    /// an error at `sweep.base`.
    pub(crate) fn read_base(path: &Path, base_path: &Path, policy: &ReadPolicy) -> Result<Value> {
        document::read_document(base_path, policy).map_err(|e| match e {
            Error::Io { path: p, source } => value_err(
                path,
                "sweep.base".into(),
                format!("cannot read {}: {source}", p.display()),
            ),
            other => other,
        })
    }

    /// Parses sweep text with the base document from `read_base` (given the base's path).
    pub(crate) fn parse(
        text: &str,
        path: &Path,
        read_base: impl FnOnce(&Path) -> Result<Value>,
    ) -> Result<Sweep> {
        Sweep::parse_shared(text, path, |base_path| {
            read_base(base_path).map(|base| Arc::new(Mutex::new(base)))
        })
    }

    /// [`Sweep::parse`] over a base document that other sweeps may share: each frame's edits to
    /// it are put back before its lock is released.
    pub(crate) fn parse_shared(
        text: &str,
        path: &Path,
        read_base: impl FnOnce(&Path) -> Result<SharedBase>,
    ) -> Result<Sweep> {
        let raw: RawFile = toml::from_str(text).map_err(|e| Error::SceneSyntax {
            path: path.to_path_buf(),
            message: syntax::toml_error(text, &e),
        })?;
        let raw = raw.sweep;
        let frames = usize::try_from(raw.frames)
            .ok()
            .filter(|f| (1..=MAX_FRAMES).contains(f))
            .ok_or_else(|| {
                value_err(
                    path,
                    "sweep.frames".into(),
                    format!("{} is out of range: must be 1..={MAX_FRAMES}", raw.frames),
                )
            })?;
        let mut vary: Vec<Vary> = Vec::with_capacity(raw.vary.len());
        // Linear in the file: lines are counted from the previous table on, keys looked up.
        let mut varied: HashMap<String, usize> = HashMap::with_capacity(raw.vary.len());
        let (mut counted_to, mut line) = (0usize, 1usize);
        for (i, table) in raw.vary.into_iter().enumerate() {
            let start = table.span().start.min(text.len()).max(counted_to);
            line += text.as_bytes()[counted_to..start]
                .iter()
                .filter(|&&b| b == b'\n')
                .count();
            counted_to = start;
            let name = format!("sweep.vary[{i}]");
            let entry = parse_vary(table.into_inner(), &name, frames, path, line)?;
            if let Some(j) = varied.insert(entry.key.to_string(), i) {
                return Err(value_err(
                    path,
                    format!("sweep.vary[{i}]"),
                    format!("key `{}` is already varied by sweep.vary[{j}]", entry.key),
                ));
            }
            vary.push(entry);
        }

        let dir = path.parent().unwrap_or(Path::new(""));
        let base_path = dir.join(&raw.base);
        let base = read_base(&base_path)?;
        let is_sweep = lock(&base).get("sweep").is_some();
        if is_sweep {
            return Err(value_err(
                path,
                "sweep.base".into(),
                format!(
                    "{} is a sweep file; the base must be a scene",
                    base_path.display()
                ),
            ));
        }
        let varies_image = vary.iter().any(|v| v.key.table() == "image");
        let sweep = Sweep {
            path: path.to_path_buf(),
            base_path,
            base,
            frames,
            vary,
            varies_image,
        };
        // Checks every key path now rather than at the first frame rendered.
        sweep.document(0)?;
        Ok(sweep)
    }

    /// The sweep file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The base scene file (relative mesh paths resolve from its folder).
    pub fn base_path(&self) -> &Path {
        &self.base_path
    }

    /// How many frames: they are numbered 0 to `frames() - 1`.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// The base document, locked (a frame's keys are set in it only while the lock is held).
    fn base(&self) -> MutexGuard<'_, Value> {
        lock(&self.base)
    }

    /// Whether some key lies in `[image]`, so that the output format may change by frame.
    pub(crate) fn varies_image(&self) -> bool {
        self.varies_image
    }

    fn check_frame(&self, frame: usize) -> Result<()> {
        if frame >= self.frames {
            return Err(value_err(
                &self.path,
                format!("frame {frame}"),
                format!("out of range: the sweep has {} frames", self.frames),
            ));
        }
        Ok(())
    }

    /// The scene document of one frame: the base with every key set to its value at `frame` (a
    /// copy of the base; [`Sweep::scene`] needs none).
    pub fn document(&self, frame: usize) -> Result<Value> {
        self.check_frame(frame)?;
        let mut doc = self.base().clone();
        self.apply(&mut doc, frame, |_| true)?;
        Ok(doc)
    }

    /// Sets, in `doc`, every key that `keep` selects to its value at `frame`, returning how to
    /// undo each (in order); on an error nothing is left changed.
    fn apply(
        &self,
        doc: &mut Value,
        frame: usize,
        keep: impl Fn(&Vary) -> bool,
    ) -> Result<Vec<(usize, Undo)>> {
        let mut undos = Vec::new();
        for (i, v) in self.vary.iter().enumerate().filter(|(_, v)| keep(v)) {
            let key = || format!("sweep.vary[{i}]");
            let swapped = v
                .generator
                .value(frame, self.frames)
                .map_err(|m| value_err(&self.path, key(), format!("frame {frame}: {m}")))
                .and_then(|value| {
                    v.key
                        .swap(doc, value)
                        .map_err(|m| value_err(&self.path, key(), m))
                });
            match swapped {
                Ok(undo) => undos.push((i, undo)),
                Err(e) => {
                    self.undo(doc, undos);
                    return Err(e);
                }
            }
        }
        Ok(undos)
    }

    fn undo(&self, doc: &mut Value, undos: Vec<(usize, Undo)>) {
        for (i, undo) in undos.into_iter().rev() {
            self.vary[i].key.undo(doc, undo);
        }
    }

    /// The validated scene of one frame. An invalid one is an error naming the sweep file and the
    /// frame, followed by the scene's own message. The base is not copied: the frame's keys are
    /// set in it while the scene is read from it, then put back.
    pub fn scene(&self, frame: usize, loader: &mut SceneLoader) -> Result<Scene> {
        self.check_frame(frame)?;
        let mut base = self.base();
        let undos = self.apply(&mut base, frame, |_| true)?;
        let scene = loader.from_value_ref(&base, &self.base_path);
        self.undo(&mut base, undos);
        drop(base);
        scene.map_err(|e| value_err(&self.path, format!("frame {frame}"), e.to_string()))
    }

    /// The `image.format` of one frame, found without validating the scene and from the
    /// `[image]` keys alone (`None`: omitted, or a frame whose keys fail, which then fails when its
    /// scene is asked for).
    pub fn format(&self, frame: usize) -> Option<OutputFormat> {
        let base = self.base();
        if !self.varies_image {
            return document::format_of(&base);
        }
        let mut image = serde_json::json!({ "image": base.get("image").cloned() });
        drop(base);
        self.apply(&mut image, frame, |v| v.key.table() == "image")
            .ok()
            .and_then(|_| document::format_of(&image))
    }
}

fn value_err(path: &Path, key: String, message: String) -> Error {
    Error::SceneValue {
        path: path.to_path_buf(),
        key,
        message,
    }
}

/// Reads one `[[sweep.vary]]` table (`name` is `sweep.vary[i]`, at `line` of the file) of a sweep
/// of `frames` frames.
fn parse_vary(
    table: toml::Table,
    name: &str,
    frames: usize,
    path: &Path,
    line: usize,
) -> Result<Vary> {
    let err = |key: String, message: String| value_err(path, key, message);
    let raw: RawVary = table
        .try_into()
        .map_err(|e: toml::de::Error| err(name.into(), format!("line {line}: {}", e.message())))?;
    let key = KeyPath::parse(&raw.key).map_err(|m| err(format!("{name}.key"), m))?;

    let given: Vec<&str> = [
        ("orbit", raw.orbit.is_some()),
        ("range", raw.range.is_some()),
        ("path", raw.path.is_some()),
        ("values", raw.values.is_some()),
    ]
    .iter()
    .filter_map(|&(g, present)| present.then_some(g))
    .collect();
    if given.len() != 1 {
        let found = match given.as_slice() {
            [] => "none".to_string(),
            _ => format!("`{}`", given.join("` and `")),
        };
        return Err(err(
            name.into(),
            format!(
                "line {line}: needs exactly one generator (`orbit`, `range`, `path` or `values`), found {found}"
            ),
        ));
    }

    let generator = if let Some(orbit) = raw.orbit {
        let fields = [
            ("center[0]", orbit.center[0]),
            ("center[1]", orbit.center[1]),
            ("center[2]", orbit.center[2]),
            ("radius", orbit.radius),
            ("height", orbit.height),
            ("turns", orbit.turns),
            ("start", orbit.start),
        ];
        for (field, x) in fields {
            if !x.is_finite() {
                return Err(err(format!("{name}.orbit.{field}"), not_finite(x)));
            }
        }
        Generator::Orbit(orbit)
    } else if let Some(points) = raw.range {
        if points.len() != 2 {
            return Err(err(
                format!("{name}.range"),
                format!(
                    "needs exactly two endpoints, [from, to], found {}",
                    points.len()
                ),
            ));
        }
        Generator::Path(check_points(points, &format!("{name}.range"), path)?)
    } else if let Some(points) = raw.path {
        if points.len() < 2 {
            return Err(err(
                format!("{name}.path"),
                format!("needs at least two points, found {}", points.len()),
            ));
        }
        Generator::Path(check_points(points, &format!("{name}.path"), path)?)
    } else {
        let values = raw.values.unwrap_or_default();
        if values.is_empty() || values.len() > frames {
            return Err(err(
                format!("{name}.values"),
                format!(
                    "has {} values: needs 1 to {frames}, one per frame or a cycle of fewer",
                    values.len()
                ),
            ));
        }
        let mut out = Vec::with_capacity(values.len());
        for (j, v) in values.into_iter().enumerate() {
            let mut key = format!("{name}.values[{j}]");
            out.push(document::toml_to_json(v, &mut key).map_err(|(k, m)| err(k, m))?);
        }
        Generator::Values(out)
    };
    Ok(Vary { key, generator })
}

/// Every point finite and of the first point's shape (all numbers, or vectors of one length).
fn check_points(points: Vec<Point>, name: &str, path: &Path) -> Result<Vec<Point>> {
    for (j, p) in points.iter().enumerate() {
        let err = |message: String| value_err(path, format!("{name}[{j}]"), message);
        if p.components().is_empty() {
            return Err(err(
                "is empty: a point is a number or an array of numbers".into()
            ));
        }
        let same = match (p, &points[0]) {
            (Point::Scalar(_), Point::Scalar(_)) => true,
            (Point::Vector(a), Point::Vector(b)) => a.len() == b.len(),
            _ => false,
        };
        if !same {
            return Err(err(format!(
                "{} but {name}[0] {}: every point needs the same shape",
                p.shape(),
                points[0].shape()
            )));
        }
        if let Some(x) = p.components().iter().find(|x| !x.is_finite()) {
            return Err(err(not_finite(*x)));
        }
    }
    Ok(points)
}

fn not_finite(x: f64) -> String {
    format!("{x} is not finite: every number must be finite")
}

#[cfg(test)]
mod tests;
