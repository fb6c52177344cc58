//! MTL text as people write it, rewritten into the strict form `tobj` parses, with the texture
//! maps read here (tobj keeps only a map's file name, and not every keyword illum maps).
//!
//! - `Ka`/`Kd`/`Ks`/`Ke` with one value mean grey (`Ks 0` is `Ks 0 0 0`), as the MTL format
//!   defines; `spectral` and `xyz` colours, `illum` and the other statements illum does not use are
//!   dropped; a material with an empty name is dropped (its `usemtl` gets the default material).
//! - Maps: `map_Kd`, `map_Ks`, `map_Ke`, `map_d`, `bump`/`map_Bump` and `norm`, each with its
//!   options (`-o`, `-s`, `-bm`, `-clamp`; the others are read and ignored) and its file name,
//!   which may hold spaces. Lines and numbers follow `super::clean`'s rules.

use super::clean::{logical_lines, number, numbers, split, EMPTY_MATERIAL};

/// A map statement of an MTL material.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct MtlMap {
    /// The material it belongs to.
    pub material: String,
    /// `map_Kd`, `map_Ks`, `map_Ke`, `map_d`, `bump` (also for `map_Bump`) or `norm`.
    pub keyword: &'static str,
    /// The image file, relative to the MTL file.
    pub file: String,
    /// `-o u v`: added to the texture coordinates (in the OBJ's v-up space).
    pub offset: [f64; 2],
    /// `-s u v`: multiplies them.
    pub scale: [f64; 2],
    /// `-bm`: the bump multiplier (a normal map's scale).
    pub bump: f64,
    /// `-clamp on`.
    pub clamp: bool,
    /// Its line in the MTL file.
    pub line: usize,
}

/// An MTL file rewritten for tobj, with its maps and what was dropped.
#[derive(Debug, Default)]
pub(super) struct CleanMtl {
    pub text: String,
    pub maps: Vec<MtlMap>,
    pub warnings: Vec<String>,
}

/// Options of a map statement and the number of arguments each takes (`-o`, `-s` and `-t` take
/// one to three numbers).
const OPTIONS: &[(&str, usize)] = &[
    ("-blendu", 1),
    ("-blendv", 1),
    ("-boost", 1),
    ("-bm", 1),
    ("-cc", 1),
    ("-clamp", 1),
    ("-imfchan", 1),
    ("-texres", 1),
    ("-mm", 2),
    ("-type", 1),
];

/// A map statement's arguments: its options and file name.
fn map_statement(
    line: usize,
    keyword: &'static str,
    material: &str,
    args: &[&str],
) -> Result<Option<MtlMap>, String> {
    let mut map = MtlMap {
        material: material.to_string(),
        keyword,
        file: String::new(),
        offset: [0.0; 2],
        scale: [1.0; 2],
        bump: 1.0,
        clamp: false,
        line,
    };
    let mut i = 0;
    while i < args.len() && args[i].starts_with('-') && args[i].len() > 1 {
        let option = args[i];
        i += 1;
        let value = |k: usize| -> Result<f64, String> {
            let text = args
                .get(k)
                .ok_or_else(|| format!("line {line}: {keyword} {option} needs a value"))?;
            number(text)
                .and_then(|n| n.parse::<f64>().ok())
                .ok_or_else(|| format!("line {line}: {keyword} {option}: {text:?} is not a number"))
        };
        match option {
            "-o" | "-s" | "-t" => {
                let mut values = Vec::new();
                while values.len() < 3 && args.get(i).and_then(|a| number(a)).is_some() {
                    values.push(value(i)?);
                    i += 1;
                }
                if values.is_empty() {
                    return Err(format!("line {line}: {keyword} {option} needs a value"));
                }
                let uv = [values[0], values.get(1).copied().unwrap_or(values[0])];
                match option {
                    "-o" => map.offset = [values[0], values.get(1).copied().unwrap_or(0.0)],
                    "-s" => map.scale = uv,
                    _ => {}
                }
            }
            "-bm" => {
                map.bump = value(i)?;
                i += 1;
            }
            "-clamp" => {
                map.clamp = args.get(i).is_some_and(|a| a.eq_ignore_ascii_case("on"));
                i += 1;
            }
            other => {
                let count = OPTIONS.iter().find(|(o, _)| *o == other).map_or(0, |o| o.1);
                i += count;
            }
        }
    }
    let file = args.get(i..).unwrap_or(&[]).join(" ");
    if file.is_empty() {
        return Ok(None);
    }
    if !map.offset.iter().chain(&map.scale).all(|v| v.is_finite()) || !map.bump.is_finite() {
        return Err(format!(
            "line {line}: {keyword}: its options must be finite"
        ));
    }
    map.file = file;
    Ok(Some(map))
}

/// Rewrites MTL text (see the module doc).
pub(super) fn clean_mtl(text: &str) -> Result<CleanMtl, String> {
    let mut out = CleanMtl::default();
    let mut skipping = false;
    let mut material = String::new();
    for (line, content) in logical_lines(text) {
        let Some((keyword, args)) = split(&content) else {
            continue;
        };
        if keyword == "newmtl" {
            let name = content.trim_start()[keyword.len()..].trim();
            skipping = name.is_empty() || name == EMPTY_MATERIAL;
            if name == EMPTY_MATERIAL {
                out.warnings
                    .push(format!("line {line}: material {name:?} ignored (reserved)"));
            }
            if !skipping {
                out.text += &format!("newmtl {name}\n");
                material = name.to_string();
            }
            continue;
        }
        if skipping {
            continue;
        }
        let map_keyword = match keyword {
            "map_Kd" => Some("map_Kd"),
            "map_Ks" => Some("map_Ks"),
            "map_Ke" => Some("map_Ke"),
            "map_d" => Some("map_d"),
            "bump" | "map_Bump" | "map_bump" => Some("bump"),
            "norm" => Some("norm"),
            _ => None,
        };
        if let Some(map_keyword) = map_keyword {
            // The arguments as written: file names keep their spaces and case.
            let rest: Vec<&str> = content.trim_start()[keyword.len()..]
                .split_whitespace()
                .collect();
            out.maps
                .extend(map_statement(line, map_keyword, &material, &rest)?);
            continue;
        }
        match keyword {
            "Ka" | "Kd" | "Ks" | "Ke" => {
                if args
                    .first()
                    .is_some_and(|a| *a == "spectral" || *a == "xyz")
                {
                    continue;
                }
                let values = numbers(line, keyword, &args)?;
                let rgb = match values.as_slice() {
                    [] => continue,
                    [grey] => [grey.clone(), grey.clone(), grey.clone()],
                    [r, g] => [r.clone(), g.clone(), r.clone()],
                    [r, g, b, ..] => [r.clone(), g.clone(), b.clone()],
                };
                out.text += &format!("{keyword} {}\n", rgb.join(" "));
            }
            "Ns" | "Ni" | "d" => {
                // `d -halo 0.5`: the value is the last argument.
                let Some(last) = args.last() else { continue };
                let value = number(last)
                    .ok_or_else(|| format!("line {line}: {keyword}: {last:?} is not a number"))?;
                out.text += &format!("{keyword} {value}\n");
            }
            _ => {}
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mtl_greys_and_empty_materials() {
        let mtl = clean_mtl(
            "newmtl \nKd 1 0 0\nnewmtl m\nKs 0\nKa 0.1 0.2\nKd spectral x.rfl\nd -halo 0.5\n\
             illum 2\nmap_Kd \nNs 10\n",
        )
        .expect("clean");
        assert_eq!(
            mtl.text,
            "newmtl m\nKs 0 0 0\nKa 0.1 0.2 0.1\nd 0.5\nNs 10\n"
        );
        assert!(mtl.warnings.is_empty() && mtl.maps.is_empty());
        assert!(clean_mtl("newmtl m\nKd red\n")
            .err()
            .is_some_and(|e| e.contains("line 2")));
    }

    #[test]
    fn map_statements_keep_their_options_and_spaced_names() {
        let mtl = clean_mtl(
            "newmtl a\nmap_Kd -o 0.5 0.25 -s 2 -clamp on My Albedo.png\n\
             map_Bump -bm 0.3 -imfchan r n.png\nnorm n2.png\nmap_Ke glow.jpg\n",
        )
        .expect("clean");
        let kd = &mtl.maps[0];
        assert_eq!(
            (kd.keyword, kd.file.as_str(), kd.offset, kd.scale, kd.clamp),
            ("map_Kd", "My Albedo.png", [0.5, 0.25], [2.0, 2.0], true)
        );
        assert_eq!(
            (
                mtl.maps[1].keyword,
                mtl.maps[1].bump,
                mtl.maps[1].file.as_str()
            ),
            ("bump", 0.3, "n.png")
        );
        assert_eq!(mtl.maps[2].keyword, "norm");
        assert_eq!(
            (mtl.maps[3].keyword, mtl.maps[3].material.as_str()),
            ("map_Ke", "a")
        );
        assert!(clean_mtl("newmtl a\nmap_Kd -bm\n").is_err());
    }
}
