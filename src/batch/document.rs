//! Scene documents as values: a scene file read with serde into a `serde_json::Value` (TOML or JSON,
//! by extension, as `scene::schema` does), and key paths (`camera.eye`, `lights[1].position`,
//! `materials."brushed steel".shininess`) that address and override one value in such a document.
//!
//! A sweep edits its base scene here, before the scene module validates the result. A TOML document is
//! converted value by value rather than through serde, because `serde_json` cannot hold NaN or
//! infinity and would silently turn them into `null`; here they are an error naming the key.

use std::fmt;
use std::path::Path;

use serde_json::{Map, Number, Value};

use crate::input::ReadPolicy;
use crate::scene::{syntax, OutputFormat};
use crate::{Error, Result};

/// Reads a scene (or sweep) file under `policy` into a document value: JSON when the extension is
/// `.json` (any case), TOML otherwise.
pub(crate) fn read_document(path: &Path, policy: &ReadPolicy) -> Result<Value> {
    let text = crate::input::read_text(path, policy)?;
    parse_document(&text, path)
}

/// Parses document text, with the syntax picked by `path`'s extension as in [`read_document`].
pub(crate) fn parse_document(text: &str, path: &Path) -> Result<Value> {
    let syntax = |message: String| Error::SceneSyntax {
        path: path.to_path_buf(),
        message,
    };
    if is_json(path) {
        return serde_json::from_str(text).map_err(|e| syntax(syntax::json_error(text, &e)));
    }
    let table: toml::Table =
        toml::from_str(text).map_err(|e| syntax(syntax::toml_error(text, &e)))?;
    toml_to_json(toml::Value::Table(table), &mut String::new()).map_err(|(key, message)| {
        Error::SceneValue {
            path: path.to_path_buf(),
            key,
            message,
        }
    })
}

pub(crate) fn is_json(path: &Path) -> bool {
    path.extension()
        .is_some_and(|ext| ext.eq_ignore_ascii_case("json"))
}

/// Converts a TOML value, rejecting what a scene cannot hold. `key` is the path of `value` (extended
/// and restored while descending); an error is `(key, message)`.
pub(crate) fn toml_to_json(
    value: toml::Value,
    key: &mut String,
) -> Result<Value, (String, String)> {
    Ok(match value {
        toml::Value::String(s) => Value::String(s),
        toml::Value::Integer(i) => Value::from(i),
        toml::Value::Float(f) => Value::Number(finite(f).map_err(|m| (key.clone(), m))?),
        toml::Value::Boolean(b) => Value::Bool(b),
        toml::Value::Datetime(d) => {
            return Err((
                key.clone(),
                format!("{d} is a date-time, which no scene key takes"),
            ))
        }
        toml::Value::Array(items) => {
            let mut out = Vec::with_capacity(items.len());
            for (i, item) in items.into_iter().enumerate() {
                let len = key.len();
                key.push_str(&format!("[{i}]"));
                out.push(toml_to_json(item, key)?);
                key.truncate(len);
            }
            Value::Array(out)
        }
        toml::Value::Table(table) => {
            let mut out = Map::new();
            for (name, item) in table {
                let len = key.len();
                if !key.is_empty() {
                    key.push('.');
                }
                push_name(key, &name);
                let item = toml_to_json(item, key)?;
                key.truncate(len);
                out.insert(name, item);
            }
            Value::Object(out)
        }
    })
}

/// A finite number as JSON. Integral values become integers so that a generated value can also set an
/// integer key (`image.width`); float keys accept integers too.
pub(crate) fn number(x: f64) -> Result<Value, String> {
    const EXACT: f64 = 9_007_199_254_740_992.0; // 2^53: every integer below is exact
    if x.fract() == 0.0 && x.abs() < EXACT {
        return Ok(Value::from(x as i64));
    }
    finite(x).map(Value::Number)
}

fn finite(x: f64) -> Result<Number, String> {
    Number::from_f64(x).ok_or_else(|| format!("{x} is not finite: every number must be finite"))
}

/// The `image.format` a document asks for, if it names a known one (an unknown one is left to scene
/// validation to report).
pub(crate) fn format_of(doc: &Value) -> Option<OutputFormat> {
    format_named(doc.get("image")?.get("format")?.as_str()?)
}

/// The output format an `image.format` string names.
pub(crate) fn format_named(name: &str) -> Option<OutputFormat> {
    match name {
        "rgba8" => Some(OutputFormat::Rgba8),
        "srgb8" => Some(OutputFormat::Srgb8),
        "rgba32f" => Some(OutputFormat::Rgba32f),
        _ => None,
    }
}

/// One step of a key path.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Segment {
    Key(String),
    Index(usize),
}

/// What [`KeyPath::swap`] changed, to put back.
#[derive(Debug)]
pub(crate) enum Undo {
    /// The value at the path was replaced: this was there.
    Replaced(Value),
    /// The key of segment `.0` was added to the table its first `.0` segments lead to.
    Added(usize),
    /// What the first `.0` segments lead to was null and became a table.
    Tabled(usize),
}

/// A path to one value in a scene document: names separated by `.`, each optionally followed by
/// `[i]` array indices. A name is bare (`A-Z a-z 0-9 _ -`) or quoted (`"brushed steel"`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KeyPath {
    segments: Vec<Segment>,
}

impl KeyPath {
    /// Parses a key path; the error says what is wrong and where.
    pub fn parse(text: &str) -> Result<KeyPath, String> {
        let bad = |why: &str| format!("`{text}` is not a key path: {why}");
        let mut segments = Vec::new();
        let mut rest = text;
        loop {
            // A name.
            if let Some(quoted) = rest.strip_prefix('"') {
                let end = quoted
                    .find('"')
                    .ok_or_else(|| bad("a quote is not closed"))?;
                segments.push(Segment::Key(quoted[..end].to_string()));
                rest = &quoted[end + 1..];
            } else {
                let end = rest
                    .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '-'))
                    .unwrap_or(rest.len());
                if end == 0 {
                    return Err(bad(
                        "expected a name (write names with spaces or dots in quotes)",
                    ));
                }
                segments.push(Segment::Key(rest[..end].to_string()));
                rest = &rest[end..];
            }
            // Its indices.
            while let Some(inner) = rest.strip_prefix('[') {
                let end = inner.find(']').ok_or_else(|| bad("a `[` is not closed"))?;
                let index = inner[..end]
                    .parse::<usize>()
                    .map_err(|_| bad("an index must be a non-negative integer"))?;
                segments.push(Segment::Index(index));
                rest = &inner[end + 1..];
            }
            match rest.strip_prefix('.') {
                Some(next) => rest = next,
                None if rest.is_empty() => return Ok(KeyPath { segments }),
                None => return Err(bad("expected `.` or `[` after a name")),
            }
        }
    }

    /// The first name, which is the scene's top-level table (`camera`, `lights`, ...).
    pub fn table(&self) -> &str {
        match self.segments.first() {
            Some(Segment::Key(name)) => name,
            _ => "",
        }
    }

    /// Sets the value at this path. Missing tables and keys are created (a base scene may leave
    /// `camera.eye` out); array entries are not: an index must exist in the document.
    #[cfg(test)]
    pub fn set(&self, doc: &mut Value, value: Value) -> Result<(), String> {
        self.swap(doc, value).map(drop)
    }

    /// [`KeyPath::set`], returning how to put the document back ([`KeyPath::undo`]): a sweep
    /// frame edits its base in place and restores it, rather than cloning it.
    pub(crate) fn swap(&self, doc: &mut Value, value: Value) -> Result<Undo, String> {
        self.check_no_created_index(doc)?;
        // The first change that creates something; below it everything is new.
        let mut created: Option<Undo> = None;
        let mut node = doc;
        for (i, seg) in self.segments.iter().enumerate() {
            node = match seg {
                Segment::Key(name) => {
                    // Null: created by the previous step (or a JSON null, which means absent too).
                    if node.is_null() {
                        created.get_or_insert(Undo::Tabled(i));
                        *node = Value::Object(Map::new());
                    }
                    match node {
                        Value::Object(map) => {
                            if !map.contains_key(name.as_str()) {
                                created.get_or_insert(Undo::Added(i));
                            }
                            map.entry(name.clone()).or_insert(Value::Null)
                        }
                        other => {
                            return Err(format!(
                                "`{}` is {}, not a table",
                                self.prefix(i),
                                describe(other)
                            ))
                        }
                    }
                }
                Segment::Index(index) => match node {
                    Value::Array(items) => {
                        let len = items.len();
                        items.get_mut(*index).ok_or_else(|| {
                            format!(
                                "index {index} is out of range: `{}` has {len} entries",
                                self.prefix(i)
                            )
                        })?
                    }
                    other => {
                        return Err(format!(
                            "`{}` is {}, not an array",
                            self.prefix(i),
                            describe(other)
                        ))
                    }
                },
            };
        }
        let old = std::mem::replace(node, value);
        Ok(created.unwrap_or(Undo::Replaced(old)))
    }

    /// Puts back what [`KeyPath::swap`] changed; swaps are undone in the reverse order.
    pub(crate) fn undo(&self, doc: &mut Value, undo: Undo) {
        let depth = match &undo {
            Undo::Replaced(_) => self.segments.len(),
            Undo::Added(d) | Undo::Tabled(d) => *d,
        };
        let mut node = doc;
        for seg in &self.segments[..depth] {
            let next = match seg {
                Segment::Key(name) => node.get_mut(name.as_str()),
                Segment::Index(index) => node.get_mut(*index),
            };
            let Some(next) = next else { return };
            node = next;
        }
        match undo {
            Undo::Replaced(old) => *node = old,
            Undo::Added(d) => {
                if let (Value::Object(map), Some(Segment::Key(name))) = (node, self.segments.get(d))
                {
                    map.remove(name.as_str());
                }
            }
            Undo::Tabled(_) => *node = Value::Null,
        }
    }

    /// Past the first absent key everything is created, which works for names only: an index there
    /// is an error. Checking it before anything changes means a failing path leaves the document as
    /// it was (the other errors arise before the first key is created).
    fn check_no_created_index(&self, doc: &Value) -> Result<(), String> {
        let mut node = Some(doc);
        for (i, seg) in self.segments.iter().enumerate() {
            node = match (node.filter(|v| !v.is_null()), seg) {
                (Some(v), Segment::Key(name)) if v.is_object() => v.get(name.as_str()),
                (Some(v), Segment::Index(index)) if v.get(*index).is_some() => v.get(*index),
                // `set` reports these itself.
                (Some(_), _) => return Ok(()),
                (None, Segment::Key(_)) => None,
                (None, Segment::Index(index)) => {
                    return Err(format!(
                        "index {index} is out of range: the scene has no `{}`",
                        self.prefix(i)
                    ))
                }
            };
        }
        Ok(())
    }

    /// The path of the first `n` segments, as written.
    fn prefix(&self, n: usize) -> String {
        KeyPath {
            segments: self.segments[..n].to_vec(),
        }
        .to_string()
    }
}

impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        let mut out = String::new();
        for (i, seg) in self.segments.iter().enumerate() {
            match seg {
                Segment::Key(name) => {
                    if i > 0 {
                        out.push('.');
                    }
                    push_name(&mut out, name);
                }
                Segment::Index(index) => out.push_str(&format!("[{index}]")),
            }
        }
        f.write_str(&out)
    }
}

/// Appends a name to a key path, quoted unless it is bare.
fn push_name(out: &mut String, name: &str) {
    let bare = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if bare {
        out.push_str(name);
    } else {
        out.push('"');
        out.push_str(name);
        out.push('"');
    }
}

fn describe(value: &Value) -> &'static str {
    match value {
        Value::Null => "absent",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "a table",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn set(doc: &mut Value, key: &str, value: Value) -> Result<(), String> {
        KeyPath::parse(key)?.set(doc, value)
    }

    #[test]
    fn key_paths_parse_and_print_as_written() {
        for text in [
            "camera.eye",
            "lights[1].position",
            "materials.gold.shininess",
            "materials.\"brushed steel\".shininess",
            "objects[0].scale[2]",
        ] {
            assert_eq!(
                KeyPath::parse(text).map(|k| k.to_string()),
                Ok(text.to_string())
            );
        }
        assert_eq!(
            KeyPath::parse("lights[1]").map(|k| k.table().to_string()),
            Ok("lights".into())
        );
    }

    #[test]
    fn malformed_key_paths_are_rejected() {
        for (text, why) in [
            ("", "expected a name"),
            ("camera.", "expected a name"),
            (".eye", "expected a name"),
            ("[0]", "expected a name"),
            ("lights[x]", "non-negative integer"),
            ("lights[-1]", "non-negative integer"),
            ("lights[1", "not closed"),
            ("materials.\"gold", "not closed"),
            ("camera eye", "expected `.` or `[`"),
        ] {
            let err = KeyPath::parse(text).expect_err(text);
            assert!(
                err.contains(why) && err.contains(&format!("`{text}`")),
                "{text}: {err}"
            );
        }
    }

    #[test]
    fn set_replaces_nested_and_indexed_values() {
        let mut doc = json!({
            "camera": { "eye": [0, 0, 5], "fov_y": 45 },
            "lights": [{ "type": "point" }, { "type": "spot", "position": [1, 2, 3] }],
            "materials": { "brushed steel": { "shininess": 8 } },
        });
        set(&mut doc, "camera.eye", json!([1, 2, 3])).unwrap();
        set(&mut doc, "lights[1].position", json!([4, 5, 6])).unwrap();
        set(&mut doc, "materials.\"brushed steel\".shininess", json!(32)).unwrap();
        set(&mut doc, "lights[0].position[0]", json!(1)).expect_err("no position yet");
        assert_eq!(doc["camera"], json!({ "eye": [1, 2, 3], "fov_y": 45 }));
        assert_eq!(doc["lights"][1]["position"], json!([4, 5, 6]));
        assert_eq!(doc["lights"][0], json!({ "type": "point" }));
        assert_eq!(doc["materials"]["brushed steel"]["shininess"], json!(32));
    }

    #[test]
    fn swaps_undone_in_reverse_give_back_the_document() {
        let original = json!({
            "camera": {"eye": [0, 0, 5]},
            "lights": [{"type": "point"}, {"type": "spot"}],
            "shading": null
        });
        let mut doc = original.clone();
        let edits = [
            ("camera.eye", json!([1, 2, 3])),
            ("camera.fov_y", json!(30)),
            ("lights[1].position", json!([0, 1, 0])),
            ("shading.ambient", json!([0.1, 0.1, 0.1])),
            ("materials.gold.shininess", json!(64)),
            ("materials.gold.diffuse", json!([1, 0.8, 0])),
        ];
        let mut undos = Vec::new();
        for (key, value) in &edits {
            let path = KeyPath::parse(key).unwrap();
            let undo = path.swap(&mut doc, value.clone()).unwrap();
            undos.push((path, undo));
        }
        let mut expected = original.clone();
        for (key, value) in &edits {
            set(&mut expected, key, value.clone()).unwrap();
        }
        assert_eq!(doc, expected);
        for (path, undo) in undos.into_iter().rev() {
            path.undo(&mut doc, undo);
        }
        assert_eq!(doc, original);
    }

    #[test]
    fn set_creates_missing_tables_and_keys() {
        let mut doc = json!({ "objects": [{ "mesh": "sphere" }] });
        set(&mut doc, "camera.eye", json!([0, 1, 2])).unwrap();
        set(&mut doc, "materials.gold.shininess", json!(51.2)).unwrap();
        set(&mut doc, "objects[0].translate", json!([1, 0, 0])).unwrap();
        assert_eq!(
            doc,
            json!({
                "objects": [{ "mesh": "sphere", "translate": [1, 0, 0] }],
                "camera": { "eye": [0, 1, 2] },
                "materials": { "gold": { "shininess": 51.2 } },
            })
        );
    }

    #[test]
    fn set_reports_indices_out_of_range_and_wrong_shapes() {
        let mut doc = json!({ "lights": [{}, {}], "camera": { "eye": [0, 0, 5] } });
        let cases = [
            (
                "lights[2].position",
                "index 2 is out of range: `lights` has 2 entries",
            ),
            (
                "objects[0].mesh",
                "index 0 is out of range: the scene has no `objects`",
            ),
            ("camera.eye.x", "`camera.eye` is an array, not a table"),
            ("camera[0]", "`camera` is a table, not an array"),
        ];
        for (key, message) in cases {
            assert_eq!(
                set(&mut doc, key, json!(1)),
                Err(message.to_string()),
                "{key}"
            );
        }
    }

    #[test]
    fn toml_documents_reject_non_finite_numbers_and_dates_by_key() {
        let path = Path::new("s.toml");
        let doc = parse_document("[camera]\neye = [0, 1, 5]\nfov_y = 40.5\n", path).unwrap();
        assert_eq!(
            doc,
            json!({ "camera": { "eye": [0, 1, 5], "fov_y": 40.5 } })
        );
        for (text, key, message) in [
            (
                "[camera]\nfov_y = nan\n",
                "camera.fov_y",
                "NaN is not finite",
            ),
            (
                "[materials.\"a b\"]\ndiffuse = [1, inf, 0]\n",
                "materials.\"a b\".diffuse[1]",
                "inf is not finite",
            ),
            (
                "[[lights]]\ncolor = 1979-05-27\n",
                "lights[0].color",
                "is a date-time",
            ),
        ] {
            match parse_document(text, path) {
                Err(Error::SceneValue {
                    key: k, message: m, ..
                }) => {
                    assert_eq!(k, key);
                    assert!(m.contains(message), "{m}");
                }
                other => panic!("{text}: {other:?}"),
            }
        }
        let err = parse_document("[camera\n", path).unwrap_err().to_string();
        assert!(
            err.starts_with("s.toml: TOML parse error at line 1"),
            "{err}"
        );
        let json = parse_document(
            "{\"image\": {\"format\": \"rgba32f\"}}",
            Path::new("s.JSON"),
        );
        assert_eq!(
            json.as_ref().ok().and_then(format_of),
            Some(OutputFormat::Rgba32f)
        );
    }

    #[test]
    fn numbers_are_integers_when_integral() {
        assert_eq!(number(128.0), Ok(json!(128)));
        assert_eq!(number(-3.0), Ok(json!(-3)));
        assert_eq!(number(0.5), Ok(json!(0.5)));
        assert_eq!(number(1e300), Ok(json!(1e300)));
        assert!(number(f64::INFINITY).is_err());
        assert!(number(f64::NAN).is_err());
    }
}
