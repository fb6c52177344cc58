//! Planted differences against the comparison's figures.

use super::*;

fn image(
    name: &str,
    width: u32,
    height: u32,
    depth: Depth,
    f: impl Fn(u32, u32) -> [f32; 4],
) -> Image {
    let rgba = (0..height)
        .flat_map(|y| (0..width).map(move |x| (x, y)))
        .flat_map(|(x, y)| f(x, y))
        .collect();
    Image {
        name: name.to_string(),
        width,
        height,
        rgba,
        depth,
    }
}

fn grey(v: u8) -> [f32; 4] {
    let v = f32::from(v) / 255.0;
    [v, v, v, 1.0]
}

#[test]
fn one_lsb_of_noise_passes_at_one_lsb_and_fails_at_zero() {
    let expected = image("e", 16, 16, Depth::Eight, |_, _| grey(100));
    // A fixed pattern of -1, 0, +1 LSB in the red channel.
    let actual = image("a", 16, 16, Depth::Eight, |x, y| {
        let mut p = grey(100);
        p[0] = f32::from(100 + ((x * 7 + y * 3) % 3) as u8 - 1) / 255.0;
        p
    });
    let at_one = compare(&actual, &expected, &Tolerance::contract()).expect("same size");
    assert!(at_one.passed, "{at_one}");
    assert_eq!(at_one.compared_pixels, 256);
    assert!((at_one.max.lsb - 1.0).abs() < 1e-3, "{at_one}");
    let exact = compare(&actual, &expected, &Tolerance::default()).expect("same size");
    assert!(!exact.passed);
    // Two thirds of the pixels are one step off.
    assert_eq!(
        exact.over_tolerance,
        (0..256)
            .filter(|i| (i % 16 * 7 + i / 16 * 3) % 3 != 1)
            .count() as u64
    );
}

#[test]
fn a_border_and_a_mask_leave_pixels_out_and_nan_is_never_excused() {
    let expected = image("e", 8, 8, Depth::Float, |_, _| [0.5; 4]);
    let mut actual = expected.clone();
    actual.name = "a.exr".to_string();
    actual.rgba[0] = 0.9; // (0, 0): in the border
    actual.rgba[(9 * 4) + 1] = f32::NAN; // (1, 1): in the border too, but NaN
    let tolerance = Tolerance {
        border: 2,
        ..Tolerance::contract()
    };
    let report = compare(&actual, &expected, &tolerance).expect("same size");
    assert_eq!(report.compared_pixels, 16);
    assert_eq!(report.ignored_pixels.border, 47);
    assert_eq!(report.non_finite, 1);
    let at = report.first_non_finite.expect("a NaN");
    assert_eq!((at.x, at.y, at.channel), (1, 1, "G"));
    assert!(!report.passed);
    assert!(
        report.failures[0].starts_with("a.exr: 1 non-finite"),
        "{report}"
    );
}

#[test]
fn sizes_that_differ_are_bad_input_naming_both() {
    let a = image("a.png", 4, 3, Depth::Eight, |_, _| grey(0));
    let e = image("e.png", 3, 4, Depth::Eight, |_, _| grey(0));
    let error = compare(&a, &e, &Tolerance::default())
        .expect_err("a mismatch")
        .to_string();
    assert!(
        error.contains("a.png and e.png") && error.contains("4x3 against 3x4"),
        "{error}"
    );
}

#[test]
fn the_p99_is_the_nearest_rank() {
    let mut values: Vec<f64> = (1..=200).map(f64::from).collect();
    assert_eq!(percentile(&mut values, 0.99), 198.0);
    assert_eq!(percentile(&mut [], 0.99), 0.0);
}
