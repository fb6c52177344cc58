//! `illum compare` on planted differences: a 1-LSB noise field, a shifted edge, a changed object, a
//! NaN in an EXR, a size mismatch. Exit status, the printed figures, `report.json` and the artifact
//! images are all read back and checked.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use illum::compare::{MASK_IGNORED, MASK_NON_FINITE, MASK_OVER, MASK_WITHIN};
use illum::scene::OutputFormat;

const W: u32 = 40;
const H: u32 = 30;

fn illum(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_illum"))
        .args(args)
        .output()
        .expect("run illum")
}

fn text(output: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
}

/// Writes an 8-bit RGBA PNG whose pixel (x, y) is `f(x, y)`.
fn png(path: &Path, f: impl Fn(u32, u32) -> [u8; 4]) {
    let image = image::RgbaImage::from_fn(W, H, |x, y| image::Rgba(f(x, y)));
    image.save(path).expect("write a test PNG");
}

/// Writes an RGBA32F EXR whose pixel (x, y) is `f(x, y)`.
fn exr(path: &Path, f: impl Fn(u32, u32) -> [f32; 4]) {
    let rgba: Vec<f32> = (0..H)
        .flat_map(|y| (0..W).map(move |x| (x, y)))
        .flat_map(|(x, y)| f(x, y))
        .collect();
    illum::output::write_image(path, &rgba, W, H, OutputFormat::Rgba32f).expect("write an EXR");
}

fn rgba8(path: &Path) -> image::RgbaImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .into_rgba8()
}

fn report(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("report.json")).expect("report.json");
    serde_json::from_str(&text).expect("report.json is JSON")
}

fn grey(v: u8) -> [u8; 4] {
    [v, v, v, 255]
}

fn path_str(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 temporary path")
}

struct Files {
    dir: tempfile::TempDir,
}

impl Files {
    fn new() -> Files {
        Files {
            dir: tempfile::tempdir().expect("a temporary folder"),
        }
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }
}

#[test]
fn a_one_lsb_noise_field_passes_at_one_lsb_and_fails_exactly() {
    let f = Files::new();
    let (actual, expected) = (f.path("noise.png"), f.path("golden.png"));
    png(&expected, |_, _| grey(120));
    // Every channel off by -1, 0 or +1 in a pattern that hits all three.
    png(&actual, |x, y| {
        let d = |k: u32| (120 + (x * 5 + y * 3 + k) % 3 - 1) as u8;
        [d(0), d(1), d(2), 255]
    });
    let out = illum(&[
        "compare",
        path_str(&actual),
        path_str(&expected),
        "--tolerance",
        "1lsb",
    ]);
    let printed = text(&out);
    assert_eq!(out.status.code(), Some(0), "{printed}");
    assert!(printed.starts_with("PASS"), "{printed}");
    assert!(printed.contains("max 0.003922 (1.00 LSB)"), "{printed}");
    assert!(
        printed.contains("over 1lsb per channel: 0 pixels"),
        "{printed}"
    );
    assert!(printed.contains("FLIP: mean"), "{printed}");
    // Passing without --out writes nothing.
    assert!(!f.path("noise-compare").exists());

    // At 0 LSB it fails, and the artifacts go beside the actual image.
    let out = illum(&[
        "compare",
        path_str(&actual),
        path_str(&expected),
        "--tolerance",
        "0lsb",
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let json = report(&f.path("noise-compare"));
    assert_eq!(json["passed"], false);
    assert_eq!(json["compared_pixels"], W * H);
    // A pixel is within 0 LSB only where all three channels hit the middle value: never, since
    // the channels' offsets differ by k.
    assert_eq!(json["over_tolerance"], W * H);
    assert_eq!(json["max"]["lsb"].as_f64().map(f64::round), Some(1.0));
}

#[test]
fn a_shifted_edge_passes_with_the_edge_mask_and_fails_without() {
    let f = Files::new();
    let (actual, expected) = (f.path("shifted.png"), f.path("golden.png"));
    // A vertical edge from dark to light at x = 20, in the actual image at x = 21.
    png(&expected, |x, _| grey(if x < 20 { 30 } else { 220 }));
    png(&actual, |x, _| grey(if x < 21 { 30 } else { 220 }));
    let out_dir = f.path("without");
    let out = illum(&[
        "compare",
        path_str(&actual),
        path_str(&expected),
        "--out",
        path_str(&out_dir),
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let json = report(&out_dir);
    assert_eq!(json["over_tolerance"], H, "one column of pixels differs");
    assert_eq!(json["worst"]["x"], 20);
    assert_eq!(json["max"]["lsb"].as_f64().map(f64::round), Some(190.0));
    let mask = rgba8(&out_dir.join("mask.png"));
    assert_eq!(mask.get_pixel(20, 7).0, MASK_OVER);
    assert_eq!(mask.get_pixel(19, 7).0, MASK_WITHIN);
    assert_eq!(mask.get_pixel(21, 7).0, MASK_WITHIN);

    // A step above the edge's (190 LSB = 0.745) masks nothing.
    let out = illum(&[
        "compare",
        path_str(&actual),
        path_str(&expected),
        "--edge-mask=0.8",
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));

    let out_dir = f.path("with");
    let out = illum(&[
        "compare",
        "--edge-mask",
        path_str(&actual),
        path_str(&expected),
        "--out",
        path_str(&out_dir),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let json = report(&out_dir);
    assert_eq!(json["passed"], true);
    // Columns 19 and 20 touch the step of the expected image.
    assert_eq!(json["ignored_pixels"]["edges"], 2 * H);
    assert_eq!(json["compared_pixels"], (W - 2) * H);
    let mask = rgba8(&out_dir.join("mask.png"));
    assert_eq!(mask.get_pixel(20, 7).0, MASK_IGNORED);
    assert_eq!(mask.get_pixel(19, 7).0, MASK_IGNORED);
    assert_eq!(mask.get_pixel(21, 7).0, MASK_WITHIN);
}

#[test]
fn a_changed_object_fails_and_its_mask_marks_it() {
    let f = Files::new();
    let (actual, expected) = (f.path("actual.png"), f.path("golden.png"));
    let in_box = |x: u32, y: u32| (10..18).contains(&x) && (8..20).contains(&y);
    // The golden image: a grey box on blue; the actual one's box is red.
    png(&expected, |x, y| {
        if in_box(x, y) {
            grey(128)
        } else {
            [20, 40, 160, 255]
        }
    });
    png(&actual, |x, y| {
        if in_box(x, y) {
            [200, 40, 40, 255]
        } else {
            [20, 40, 160, 255]
        }
    });
    let out_dir = f.path("artifacts");
    let out = illum(&[
        "compare",
        path_str(&actual),
        path_str(&expected),
        "--tolerance",
        "2lsb",
        "--max-failing",
        "5%",
        "--edge-mask",
        "--out",
        path_str(&out_dir),
    ]);
    let printed = text(&out);
    assert_eq!(out.status.code(), Some(1), "{printed}");
    assert!(printed.starts_with("FAIL"), "{printed}");
    // The box is 8 x 12 = 96 pixels; the edge mask takes its outer ring of the golden's step
    // (6 x 10 = 60 inside stay compared) and the ring outside it.
    let json = report(&out_dir);
    assert_eq!(json["over_tolerance"], 60, "{printed}");
    assert_eq!(json["tolerance"]["channel"]["lsb"], 2.0);
    assert_eq!(json["tolerance"]["max_failing"]["fraction"], 0.05);
    let worst = &json["worst"];
    assert!(in_box(
        worst["x"].as_u64().unwrap_or(0) as u32,
        worst["y"].as_u64().unwrap_or(0) as u32
    ));
    assert_eq!(
        worst["difference"]["lsb"].as_f64().map(f64::round),
        Some(88.0)
    );
    assert!(
        json["failures"][0].as_str().unwrap_or("").contains("60 of"),
        "{json}"
    );
    let mask = rgba8(&out_dir.join("mask.png"));
    for y in 0..H {
        for x in 0..W {
            let inner = (11..17).contains(&x) && (9..19).contains(&y);
            let pixel = mask.get_pixel(x, y).0;
            if inner {
                assert_eq!(pixel, MASK_OVER, "({x}, {y}) is inside the changed box");
            } else {
                assert!(
                    pixel == MASK_WITHIN || pixel == MASK_IGNORED,
                    "({x}, {y}): {pixel:?}"
                );
            }
        }
    }
    // actual.png and expected.png are the inputs; FLIP's magma map is bright only at the box.
    assert_eq!(rgba8(&out_dir.join("actual.png")), rgba8(&actual));
    assert_eq!(rgba8(&out_dir.join("expected.png")), rgba8(&expected));
    let difference = rgba8(&out_dir.join("difference.png"));
    let brightness = |x, y| {
        let p = difference.get_pixel(x, y).0;
        u32::from(p[0]) + u32::from(p[1]) + u32::from(p[2])
    };
    assert!(
        brightness(14, 14) > 200,
        "the box: {:?}",
        difference.get_pixel(14, 14)
    );
    assert!(
        brightness(2, 2) < 30,
        "away from it: {:?}",
        difference.get_pixel(2, 2)
    );
}

#[test]
fn a_nan_in_an_exr_fails_by_name_against_a_png() {
    let f = Files::new();
    let (actual, expected) = (f.path("frame.exr"), f.path("golden.png"));
    png(&expected, |x, _| grey((x * 6) as u8));
    exr(&actual, |x, y| {
        let v = (x * 6) as f32 / 255.0;
        if (x, y) == (7, 3) {
            [v, f32::NAN, v, 1.0]
        } else {
            [v, v, v, 1.0]
        }
    });
    let out_dir = f.path("artifacts");
    let out = illum(&[
        "compare",
        path_str(&actual),
        path_str(&expected),
        "--max-failing",
        "100%",
        "--out",
        path_str(&out_dir),
    ]);
    let printed = text(&out);
    assert_eq!(out.status.code(), Some(1), "{printed}");
    let named = format!(
        "{}: 1 non-finite value(s) (NaN or infinity), the first at (7, 3) in channel G",
        actual.display()
    );
    assert!(printed.contains(&named), "{printed}");
    let json = report(&out_dir);
    assert_eq!(json["non_finite"], 1);
    assert_eq!(json["first_non_finite"]["x"], 7);
    assert_eq!(json["first_non_finite"]["channel"], "G");
    // Every other pixel matches: an EXR of k/255 against the PNG's bytes.
    assert_eq!(json["over_tolerance"], 0);
    let mask = rgba8(&out_dir.join("mask.png"));
    assert_eq!(mask.get_pixel(7, 3).0, MASK_NON_FINITE);
    assert_eq!(mask.get_pixel(8, 3).0, MASK_WITHIN);

    // A NaN in the expected image is bad input.
    let out = illum(&["compare", path_str(&expected), path_str(&actual)]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(
        text(&out).contains("an expected image must be finite"),
        "{}",
        text(&out)
    );
}

#[test]
fn a_size_mismatch_and_an_unreadable_file_exit_2() {
    let f = Files::new();
    let (actual, expected) = (f.path("small.png"), f.path("golden.png"));
    png(&expected, |_, _| grey(0));
    image::RgbaImage::from_pixel(W - 1, H + 2, image::Rgba(grey(0)))
        .save(&actual)
        .expect("write a PNG");
    let out = illum(&["compare", path_str(&actual), path_str(&expected)]);
    let printed = text(&out);
    assert_eq!(out.status.code(), Some(2), "{printed}");
    assert!(
        printed.contains(&format!(
            "the sizes differ: {}x{} against {W}x{H}",
            W - 1,
            H + 2
        )),
        "{printed}"
    );
    assert!(
        printed.contains("small.png") && printed.contains("golden.png"),
        "{printed}"
    );
    assert!(
        !f.path("small-compare").exists(),
        "bad input writes no artifacts"
    );

    let junk = f.path("junk.png");
    std::fs::write(&junk, b"not an image").expect("write");
    let out = illum(&["compare", path_str(&junk), path_str(&expected)]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(text(&out).contains("junk.png"), "{}", text(&out));
    let out = illum(&[
        "compare",
        path_str(&actual),
        path_str(&expected),
        "--tolerance",
        "lots",
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
}
