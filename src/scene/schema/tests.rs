//! The scene file's schema: what parses, and what a typo or a wrong type reports.

use super::*;

fn toml(text: &str) -> Result<RawScene> {
    parse(text, Path::new("t.toml"))
}

#[test]
fn empty_file_is_all_defaults() {
    assert_eq!(toml("").ok(), Some(RawScene::default()));
    assert_eq!(
        parse("{}", Path::new("t.JSON")).ok(),
        Some(RawScene::default())
    );
}

#[test]
fn scale_takes_a_number_or_three() {
    let scale = |s: &str| {
        toml(&format!("[[objects]]\nmesh = \"cube\"\nscale = {s}\n")).map(|r| r.objects[0].scale)
    };
    assert_eq!(scale("2").ok(), Some(RawScale::Uniform(2.0)));
    assert_eq!(scale("0.5").ok(), Some(RawScale::Uniform(0.5)));
    assert_eq!(
        scale("[1, 2.5, 3]").ok(),
        Some(RawScale::PerAxis([1.0, 2.5, 3.0]))
    );
    for bad in ["[1, 2]", "[1, 2, 3, 4]", "\"big\""] {
        let message = scale(bad).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(
            message.contains("a number or an array of three numbers"),
            "{bad}: {message}"
        );
        assert!(message.contains("line 3"), "{bad}: {message}");
    }
}

#[test]
fn enums_are_lowercase_strings() {
    let raw = toml(
        "[image]\nformat = \"srgb8\"\n[camera]\ndepth = \"standard\"\n\
         [shading]\nmodel = \"blinn-phong\"\nrate = \"vertex\"\n\
         [[objects]]\nmesh = \"plane\"\ncull = \"none\"\n[[lights]]\ntype = \"spot\"\n",
    );
    let raw = raw.ok().unwrap_or_default();
    assert_eq!(raw.image.format, Some(RawFormat::Srgb8));
    assert_eq!(raw.camera.and_then(|c| c.depth), Some(RawDepth::Standard));
    assert_eq!(
        (raw.shading.model, raw.shading.rate),
        (RawModel::BlinnPhong, RawRate::Vertex)
    );
    assert_eq!(raw.objects.first().map(|o| o.cull), Some(RawCull::None));
    assert_eq!(raw.lights.first().map(|l| l.kind), Some(RawLightKind::Spot));
    assert!(toml("[shading]\nmodel = \"BlinnPhong\"\n").is_err());
}

#[test]
fn required_keys_are_required() {
    let missing_mesh = toml("[[objects]]\nscale = 2\n")
        .err()
        .map(|e| e.to_string());
    assert!(missing_mesh.is_some_and(|m| m.contains("missing field `mesh`")));
    let missing_type = toml("[[lights]]\ncolor = [1, 1, 1]\n")
        .err()
        .map(|e| e.to_string());
    assert!(missing_type.is_some_and(|m| m.contains("missing field `type`")));
}
