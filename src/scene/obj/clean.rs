//! OBJ and MTL text as people write it, rewritten into the strict form `tobj` parses. Pure functions
//! on text; the loader (`super`) reads the files and resolves `mtllib` names.
//!
//! - **Decoding.** UTF-8 (a byte-order mark is dropped), UTF-16 with a byte-order mark, and anything
//!   else decoded lossily (invalid bytes become U+FFFD, with a warning).
//! - **Lines.** `\n`, `\r\n` and lone `\r` end lines; a line ending in `\` continues on the next;
//!   a word starting with `#` starts a comment on the statements that carry numbers or indices.
//! - **Numbers** take every form C's `strtod` accepts: a token Rust's float parser rejects is read
//!   for its longest `strtod` prefix (`3.1+e2` is 3.1, `1.#INF` is 1, `0x1p3` is 8); a token with no
//!   number at all is an error naming the line.
//! - **OBJ statements.** `v` keeps x, y, z (divided by a fourth value w when there is one and it is
//!   not 0), and a colour `x y z r g b` (every vertex gets one when any has one: white for the
//!   rest); `vn` keeps three values, `vt` two; faces become `v`, `v/vt`, `v//vn` or `v/vt/vn`
//!   references with absolute indices (when any face vertex has a `vt`, an added first `vt 0 0`
//!   serves those without). A face vertex outside the
//!   vertices read so far is an error naming the line; a normal reference outside the normals is
//!   dropped (the face's model then gets generated normals). Faces with fewer than three vertices,
//!   `l` and `p` are counted and dropped. `mtllib` names are collected for the loader, which lists
//!   them first so that a late `mtllib` still serves every `usemtl`. An empty `usemtl` selects the
//!   default material. Other statements (`s`, curves, surfaces) are dropped.
//!
//! MTL text is rewritten by `super::mtl` with the same line and number rules.

/// The material name an empty `usemtl` becomes: no MTL file can define it (an MTL material of this
/// name is dropped), so the range gets the default material.
pub(super) const EMPTY_MATERIAL: &str = "illum:empty-material";

/// Decodes a file's bytes: UTF-8 (BOM dropped), UTF-16 with a BOM, else lossy UTF-8. The flag says
/// whether bytes had to be replaced.
pub(super) fn decode(bytes: &[u8]) -> (String, bool) {
    if let Some(rest) = bytes.strip_prefix(&[0xEF, 0xBB, 0xBF]) {
        return lossy(rest);
    }
    let utf16 = |big_endian: bool, rest: &[u8]| {
        let units = rest.chunks(2).map(|pair| match (pair, big_endian) {
            ([a, b], true) => u16::from_be_bytes([*a, *b]),
            ([a, b], false) => u16::from_le_bytes([*a, *b]),
            _ => 0xFFFD,
        });
        let mut replaced = !rest.len().is_multiple_of(2);
        let text = char::decode_utf16(units)
            .map(|c| {
                c.unwrap_or_else(|_| {
                    replaced = true;
                    char::REPLACEMENT_CHARACTER
                })
            })
            .collect();
        (text, replaced)
    };
    match bytes {
        [0xFE, 0xFF, rest @ ..] => utf16(true, rest),
        [0xFF, 0xFE, rest @ ..] => utf16(false, rest),
        _ => lossy(bytes),
    }
}

fn lossy(bytes: &[u8]) -> (String, bool) {
    match String::from_utf8_lossy(bytes) {
        std::borrow::Cow::Borrowed(text) => (text.to_string(), false),
        std::borrow::Cow::Owned(text) => (text, true),
    }
}

/// Logical lines with their 1-based first physical line: `\n`, `\r\n` or `\r` end a line, and a
/// trailing `\` joins the next one.
pub(super) fn logical_lines(text: &str) -> Vec<(usize, String)> {
    let unified = text.replace("\r\n", "\n").replace('\r', "\n");
    let mut out: Vec<(usize, String)> = Vec::new();
    let mut pending: Option<(usize, String)> = None;
    for (index, line) in unified.split('\n').enumerate() {
        let (first, mut joined) = pending.take().unwrap_or((index + 1, String::new()));
        match line.trim_end().strip_suffix('\\') {
            Some(body) => {
                joined.push_str(body);
                joined.push(' ');
                pending = Some((first, joined));
            }
            None => {
                joined.push_str(line);
                out.push((first, joined));
            }
        }
    }
    out.extend(pending);
    out
}

/// The longest prefix of `token` that C's `strtod` reads, as (its length, whether it is a plain
/// decimal Rust parses as written, its value), or `None` when it reads nothing.
fn strtod_prefix(token: &str) -> Option<(usize, bool, f64)> {
    let bytes = token.as_bytes();
    let mut at = 0;
    let negative = match bytes.first() {
        Some(b'+') => {
            at = 1;
            false
        }
        Some(b'-') => {
            at = 1;
            true
        }
        _ => false,
    };
    let sign = if negative { -1.0 } else { 1.0 };
    let rest = &token[at..];
    let lower = rest.to_ascii_lowercase();
    for word in ["infinity", "inf"] {
        if lower.starts_with(word) {
            return Some((at + word.len(), false, sign * f64::INFINITY));
        }
    }
    if lower.starts_with("nan") {
        let mut end = at + 3;
        if let Some(close) = rest[3..].strip_prefix('(').and_then(|r| r.find(')')) {
            let inside = &rest[4..4 + close];
            if inside
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'_')
            {
                end += close + 2;
            }
        }
        return Some((end, false, f64::NAN));
    }
    if let Some(hex) = lower.strip_prefix("0x") {
        if let Some((len, value)) = hex_prefix(hex) {
            return Some((at + 2 + len, false, sign * value));
        }
        // "0x" with no hex digits: strtod reads the "0".
        return Some((at + 1, true, 0.0));
    }
    let digits = |from: usize| {
        bytes[from..]
            .iter()
            .take_while(|b| b.is_ascii_digit())
            .count()
    };
    let whole = digits(at);
    let mut end = at + whole;
    let mut fraction = 0;
    if bytes.get(end) == Some(&b'.') {
        fraction = digits(end + 1);
        end += 1 + fraction;
    }
    if whole + fraction == 0 {
        return None;
    }
    if matches!(bytes.get(end), Some(b'e' | b'E')) {
        let mut exp = end + 1;
        if matches!(bytes.get(exp), Some(b'+' | b'-')) {
            exp += 1;
        }
        let exp_digits = digits(exp);
        if exp_digits > 0 {
            end = exp + exp_digits;
        }
    }
    let value = token[..end].parse::<f64>().ok()?;
    Some((end, true, value))
}

/// A hexadecimal significand (after "0x") with an optional binary exponent: (length, value).
fn hex_prefix(text: &str) -> Option<(usize, f64)> {
    let bytes = text.as_bytes();
    let mut at = 0;
    let mut mantissa = 0.0f64;
    let mut scale = 0i32;
    let mut any = false;
    let mut seen_point = false;
    while let Some(&b) = bytes.get(at) {
        if b == b'.' && !seen_point {
            seen_point = true;
        } else if let Some(d) = (b as char).to_digit(16) {
            mantissa = mantissa * 16.0 + f64::from(d);
            any = true;
            if seen_point {
                scale -= 4;
            }
        } else {
            break;
        }
        at += 1;
    }
    if !any {
        return None;
    }
    if bytes.get(at) == Some(&b'p') {
        let mut exp = at + 1;
        let negative = bytes.get(exp) == Some(&b'-');
        if matches!(bytes.get(exp), Some(b'+' | b'-')) {
            exp += 1;
        }
        let count = bytes[exp..]
            .iter()
            .take_while(|b| b.is_ascii_digit())
            .count();
        if count > 0 {
            let value: i32 = text[exp..exp + count].parse().unwrap_or(i32::MAX).min(4096);
            scale = scale.saturating_add(if negative { -value } else { value });
            at = exp + count;
        }
    }
    Some((at, mantissa * 2f64.powi(scale)))
}

/// A number token as `tobj` can parse it: the token itself when Rust reads it, else its `strtod`
/// reading. `None` when it holds no number.
pub(super) fn number(token: &str) -> Option<String> {
    if token.parse::<f32>().is_ok() {
        return Some(token.to_string());
    }
    let (len, decimal, value) = strtod_prefix(token)?;
    Some(if decimal {
        token[..len].to_string()
    } else {
        format!("{value}")
    })
}

/// The numbers of a statement's arguments, or an error naming the line.
pub(super) fn numbers(line: usize, keyword: &str, args: &[&str]) -> Result<Vec<String>, String> {
    args.iter()
        .map(|t| number(t).ok_or_else(|| format!("line {line}: {keyword}: {t:?} is not a number")))
        .collect()
}

/// Statement keyword and arguments, with a comment cut off for statements that carry numbers.
pub(super) fn split(line: &str) -> Option<(&str, Vec<&str>)> {
    let mut words = line.split_whitespace();
    let keyword = words.next()?;
    let mut args = Vec::new();
    for word in words {
        // A word starting with '#' starts a comment; within a number ("3#", "1.#INF") the number
        // ends there anyway (`strtod`).
        if word.starts_with('#') {
            break;
        }
        args.push(word);
    }
    Some((keyword, args))
}

/// An OBJ file's text rewritten for `tobj`, with what the loader needs to know about it.
#[derive(Debug, Default)]
pub(super) struct CleanObj {
    /// The statements, without `mtllib` lines.
    pub body: String,
    /// Each `mtllib` statement's argument text, in file order.
    pub mtllibs: Vec<String>,
    /// Each non-empty `usemtl` name with its line.
    pub usemtl: Vec<(usize, String)>,
    /// Faces with at least three vertices.
    pub faces: usize,
    /// `p` and `l` statements and faces of fewer than three vertices.
    pub points_and_lines: usize,
    /// What was changed or dropped, for the user.
    pub warnings: Vec<String>,
}

/// One output line of [`clean_obj`], kept apart until the whole file is read: `v` lines gain
/// colours, and face vertices a texture coordinate, only once it is known whether any has one.
enum Line {
    Text(String),
    Vertex([String; 3], Option<[String; 3]>),
    /// Face vertices as (v, vt, vn), absolute indices.
    Face(Vec<(u64, Option<u64>, Option<u64>)>),
}

/// Rewrites OBJ text (see the module doc).
pub(super) fn clean_obj(text: &str) -> Result<CleanObj, String> {
    let mut out = CleanObj::default();
    let (mut positions, mut normals, mut texcoords) = (0u64, 0u64, 0u64);
    let mut dropped_normals = 0usize;
    let mut zero_w = 0usize;
    let mut lines: Vec<Line> = Vec::new();
    for (line, content) in logical_lines(text) {
        let Some((keyword, args)) = split(&content) else {
            continue;
        };
        match keyword {
            "v" => {
                let mut values = numbers(line, keyword, &args)?;
                if values.len() < 3 {
                    return Err(format!(
                        "line {line}: v needs 3 coordinates, found {}",
                        values.len()
                    ));
                }
                // x y z r g b: a vertex colour (the common extension); x y z w: a weight.
                let color = (values.len() >= 6)
                    .then(|| [values[3].clone(), values[4].clone(), values[5].clone()]);
                if values.len() == 4 {
                    // A weight: x/w, y/w, z/w in f32, as tobj would compute it.
                    let parsed: Vec<f32> = values
                        .iter()
                        .map(|v| v.parse::<f32>().unwrap_or(f32::NAN))
                        .collect();
                    if parsed[3] == 0.0 {
                        zero_w += 1;
                    } else {
                        values = parsed[..3]
                            .iter()
                            .map(|c| format!("{}", c / parsed[3]))
                            .collect();
                    }
                }
                values.truncate(3);
                let [x, y, z] = [values[0].clone(), values[1].clone(), values[2].clone()];
                lines.push(Line::Vertex([x, y, z], color));
                positions += 1;
            }
            "vn" => {
                let values = numbers(line, keyword, &args)?;
                if values.len() < 3 {
                    return Err(format!(
                        "line {line}: vn needs 3 components, found {}",
                        values.len()
                    ));
                }
                lines.push(Line::Text(format!("vn {}", values[..3].join(" "))));
                normals += 1;
            }
            "vt" => {
                let mut values = numbers(line, keyword, &args)?;
                if values.is_empty() {
                    return Err(format!("line {line}: vt needs a coordinate"));
                }
                values.resize(2, "0".to_string());
                lines.push(Line::Text(format!("vt {} {}", values[0], values[1])));
                texcoords += 1;
            }
            "f" | "fo" => {
                let mut refs = Vec::with_capacity(args.len());
                let mut all_normals = true;
                for arg in &args {
                    let (v, t, n) = face_ref(line, arg, positions, texcoords, normals)?;
                    all_normals &= n.is_some();
                    refs.push((v, t, n));
                }
                if refs.len() < 3 {
                    out.points_and_lines += 1;
                    continue;
                }
                if !all_normals && refs.iter().any(|(_, _, n)| n.is_some()) {
                    dropped_normals += 1;
                }
                if !all_normals {
                    refs.iter_mut().for_each(|r| r.2 = None);
                }
                lines.push(Line::Face(refs));
                out.faces += 1;
            }
            "l" | "p" => out.points_and_lines += 1,
            "o" | "g" => lines.push(Line::Text(content.trim().to_string())),
            "mtllib" => {
                let rest = content.trim_start()[keyword.len()..].trim();
                if !rest.is_empty() {
                    out.mtllibs.push(rest.to_string());
                }
            }
            "usemtl" => {
                let name = content.trim_start()[keyword.len()..].trim();
                if name.is_empty() {
                    lines.push(Line::Text(format!("usemtl {EMPTY_MATERIAL}")));
                } else {
                    out.usemtl.push((line, name.to_string()));
                    lines.push(Line::Text(format!("usemtl {name}")));
                }
            }
            _ => {}
        }
    }
    // tobj reads colours only when every `v` has one, and texture coordinates per face vertex:
    // vertices without a colour get white (it multiplies), face vertices without a `vt` get the
    // added first `vt 0 0`, so that every vertex carries one.
    let colors = lines
        .iter()
        .filter(|l| matches!(l, Line::Vertex(_, Some(_))))
        .count();
    let uncoloured = positions as usize - colors;
    if colors > 0 && uncoloured > 0 {
        out.warnings.push(format!(
            "{uncoloured} vertex/vertices without a colour beside {colors} with one: they get white"
        ));
    }
    let textured = lines.iter().any(|l| match l {
        Line::Face(refs) => refs.iter().any(|r| r.1.is_some()),
        _ => false,
    });
    if textured {
        out.body += "vt 0 0\n";
    }
    let white = || ["1".to_string(), "1".to_string(), "1".to_string()];
    for line in lines {
        match line {
            Line::Text(text) => out.body += &text,
            Line::Vertex(xyz, color) => {
                out.body += &format!("v {}", xyz.join(" "));
                if colors > 0 {
                    out.body += &format!(" {}", color.unwrap_or_else(white).join(" "));
                }
            }
            Line::Face(refs) => {
                let vertices: Vec<String> = refs
                    .iter()
                    .map(|&(v, t, n)| {
                        let t = textured.then(|| t.map_or(1, |t| t + 1));
                        match (t, n) {
                            (Some(t), Some(n)) => format!("{v}/{t}/{n}"),
                            (Some(t), None) => format!("{v}/{t}"),
                            (None, Some(n)) => format!("{v}//{n}"),
                            (None, None) => v.to_string(),
                        }
                    })
                    .collect();
                out.body += &format!("f {}", vertices.join(" "));
            }
        }
        out.body.push('\n');
    }
    if dropped_normals > 0 {
        out.warnings.push(format!(
            "{dropped_normals} face(s) refer to normals that do not exist: their normals are generated"
        ));
    }
    if zero_w > 0 {
        out.warnings.push(format!(
            "{zero_w} vertex weight(s) w = 0 ignored (x, y, z taken as written)"
        ));
    }
    Ok(out)
}

/// One face vertex `v`, `v/vt`, `v//vn` or `v/vt/vn` as absolute indices: the vertex (an error when
/// it is outside the `positions` read so far), and the texture coordinate and normal, if they
/// refer to one of the `texcoords` and `normals` read so far.
fn face_ref(
    line: usize,
    arg: &str,
    positions: u64,
    texcoords: u64,
    normals: u64,
) -> Result<(u64, Option<u64>, Option<u64>), String> {
    let mut parts = arg.split('/');
    let resolve = |text: &str, count: u64| -> Option<u64> {
        let i: i64 = text.parse().ok()?;
        let index = if i < 0 {
            i64::try_from(count).ok()? + 1 + i
        } else {
            i
        };
        (1..=count as i64).contains(&index).then_some(index as u64)
    };
    let vertex = parts.next().unwrap_or("");
    let v = resolve(vertex, positions).ok_or_else(|| {
        format!(
            "line {line}: face vertex {arg:?} is out of bounds: {positions} vertices (v) precede it"
        )
    })?;
    let t = parts.next().and_then(|t| resolve(t, texcoords));
    let n = parts.next().and_then(|n| resolve(n, normals));
    Ok((v, t, n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_take_every_strtod_form() {
        for (token, expected) in [
            ("1", "1"),
            ("+1.0", "+1.0"),
            ("1e-3", "1e-3"),
            ("2.", "2."),
            (".5", ".5"),
            ("3.1+e2", "3.1"),
            ("3.1-e2", "3.1"),
            ("1e", "1"),
            ("5e+", "5"),
            ("1.#INF", "1."),
            ("0x1p3", "8"),
            ("-0x1.8p1", "-3"),
            ("0x", "0"),
            ("1,5", "1"),
            ("inf", "inf"),
            ("-Infinity", "-Infinity"),
            ("nan(123)", "NaN"),
        ] {
            assert_eq!(number(token).as_deref(), Some(expected), "{token}");
        }
        for bad in ["abc", "-", ".", "e5", "#"] {
            assert_eq!(number(bad), None, "{bad}");
        }
    }

    #[test]
    fn decoding_handles_boms_and_latin1() {
        assert_eq!(
            decode(b"\xEF\xBB\xBFv 1 2 3"),
            ("v 1 2 3".to_string(), false)
        );
        let utf16be: Vec<u8> = [0xFE, 0xFF]
            .into_iter()
            .chain("v 1".encode_utf16().flat_map(|u| u.to_be_bytes()))
            .collect();
        assert_eq!(decode(&utf16be), ("v 1".to_string(), false));
        let utf16le: Vec<u8> = [0xFF, 0xFE]
            .into_iter()
            .chain("f 1".encode_utf16().flat_map(|u| u.to_le_bytes()))
            .collect();
        assert_eq!(decode(&utf16le), ("f 1".to_string(), false));
        let (text, replaced) = decode(b"# caf\xE9\nv 0 0 0");
        assert!(replaced && text.ends_with("v 0 0 0") && text.contains('\u{FFFD}'));
    }

    #[test]
    fn lines_end_three_ways_and_continue_with_a_backslash() {
        let lines = logical_lines("a\r\nb\rc\nf 1 \\\n 2 3\nlast");
        let got: Vec<(usize, &str)> = lines.iter().map(|(n, l)| (*n, l.as_str())).collect();
        assert_eq!(
            got,
            [(1, "a"), (2, "b"), (3, "c"), (4, "f 1   2 3"), (6, "last")]
        );
    }

    #[test]
    fn obj_statements_are_rewritten_for_tobj() {
        let text = "mtllib a.mtl\nv 0 0 0 # origin\nv 2 0 0 2\nv 0 1 0\nvt 0.5\nvn 0 0 1\n\
                    usemtl \nf 1/1/1 2/1/1 3/1/1\nusemtl red\nf -3 -2 -1 1\nl 1 2\np 1\nf 1 2\n\
                    s off\nf 1//7 2//1 3//1\n";
        let clean = clean_obj(text).expect("clean");
        // The `vt` is kept (v = 0 filled in), behind the added first `vt 0 0`, which the face
        // vertices without one read.
        assert_eq!(
            clean.body,
            format!(
                "vt 0 0\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.5 0\nvn 0 0 1\nusemtl {EMPTY_MATERIAL}\n\
                 f 1/2/1 2/2/1 3/2/1\nusemtl red\nf 1/1 2/1 3/1 1/1\nf 1/1 2/1 3/1\n"
            )
        );
        assert_eq!(clean.mtllibs, ["a.mtl"]);
        assert_eq!(clean.usemtl, [(9, "red".to_string())]);
        assert_eq!((clean.faces, clean.points_and_lines), (3, 3));
        assert_eq!(clean.warnings.len(), 1, "{:?}", clean.warnings);
    }

    #[test]
    fn obj_errors_name_the_line() {
        let error = clean_obj("v 0 0 0\nv 1 0 0\nf 1 2 9\n").unwrap_err();
        assert!(
            error.starts_with("line 3:") && error.contains("out of bounds"),
            "{error}"
        );
        let error = clean_obj("v 0 zero 0\n").unwrap_err();
        assert!(
            error.contains("line 1") && error.contains("\"zero\""),
            "{error}"
        );
        let error = clean_obj("\n\nv 0 0\n").unwrap_err();
        assert!(
            error.contains("line 3") && error.contains("3 coordinates"),
            "{error}"
        );
    }
}
