//! Which scenes are drawn tiled, and what identifies the objects their frames share
//! ([`TiledKey`]): frames that agree on it share render passes, layouts and pipelines.

use crate::render::lit_pass::PipelineKey;
use crate::scene::Scene;

pub(crate) use crate::render::plan::culled as applies;
use crate::render::plan::positional_lights;

/// What a tiled frame does between its depth pre-pass and its lit pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum TiledMode {
    /// Error-bounded culling with this budget, then `lit_tiled.frag` over each tile's list.
    Culled { epsilon: f64 },
    /// Nothing: the scene's own lit pipeline with depth compare EQUAL.
    PrePass,
}

impl TiledMode {
    /// The culling budget: the culled frame's, 0 for the pre-pass frame (which culls nothing).
    pub(crate) fn epsilon(self) -> f64 {
        match self {
            TiledMode::Culled { epsilon } => epsilon,
            TiledMode::PrePass => 0.0,
        }
    }
}

/// What identifies a [`super::TiledPipelines`] (an engine's frame) or a [`super::HeadlessLit`]
/// (a headless one; the renderer caches the two apart): frames that agree on it share render
/// passes, layouts and pipelines.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) struct TiledKey {
    pub(super) key: PipelineKey,
    // No image size: the tile grid is the lit pass's TileGridBlock and the culling pass's push
    // constants, so a resize builds no pipeline.
    pub(super) culled: bool,
    /// Point and spot lights: the culling pass's specialisation depends on their number.
    pub(super) cullable: usize,
}

impl TiledKey {
    pub(crate) fn new(scene: &Scene, key: &PipelineKey, mode: TiledMode) -> TiledKey {
        TiledKey {
            key: *key,
            culled: matches!(mode, TiledMode::Culled { .. }),
            cullable: positional_lights(scene),
        }
    }

    /// The key of a culled frame whose lit pass is the caller's (`Renderer::record`), whose
    /// pipeline [`super::TiledPipelines::lit_pipeline_for`] builds.
    pub(crate) fn embedded(scene: &Scene, key: &PipelineKey) -> TiledKey {
        TiledKey::new(scene, key, TiledMode::Culled { epsilon: 0.0 })
    }
}
