//! Which frame draws a scene, decided from the scene alone: culled (a depth pre-pass, the culling
//! pass and the tiled lit pass, `super::tiled`) or by the single lit pass, and whether that single
//! pass draws instanced (`super::instances`). Pure functions, below the passes that follow them.

use super::instances;
use super::surface::SurfaceFeatures;
use crate::scene::{LightKind, Scene, ShadingRate};

/// Whether `scene` is drawn culled: culling enabled, per-fragment shading, one sample, and at least
/// `culling.min_lights` point or spot lights (and at least one; lights of infinite range count,
/// they are bound like the others but never dropped).
pub(crate) fn culled(scene: &Scene) -> bool {
    scene.culling.enabled
        && scene.shading.rate == ShadingRate::Fragment
        && scene.image.samples == 1
        && positional_lights(scene) >= scene.culling.min_lights.max(1)
        // The culled lit pass has no textured build yet: a textured scene shades every light.
        && !SurfaceFeatures::of_scene(scene).textured
        // Nor an AOV build (src/render/aov.rs): a scene with extra outputs shades every light.
        && scene.image.outputs.aovs.is_empty()
}

/// The scene's point and spot lights: the culling pass's lights (`shading::culling::CullLights`).
pub(crate) fn positional_lights(scene: &Scene) -> usize {
    scene
        .lights
        .iter()
        .filter(|l| l.kind != LightKind::Directional)
        .count()
}

/// Whether the single lit pass draws `scene` with instanced draws: it is not culled, and some
/// objects repeat one draw ([`instances::worth_it`]).
pub(crate) fn instanced(scene: &Scene) -> bool {
    !culled(scene) && instances::worth_it(scene)
}
