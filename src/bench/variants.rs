//! The bench's variants: what each changes in the scene, and how it is drawn.

use crate::render::{
    BenchShaders, ColorTarget, Constants, PipelineChoice, Precision, TriangleOrder,
};
use crate::scene::texture::{Filter, MapSlot};
use crate::scene::{Cull, DepthMode, Scene, ShadingModel, ShadingRate};

/// A variant: a name, how it changes the scene, the fragment arithmetic and the pipeline.
pub(super) struct Variant {
    pub(super) name: &'static str,
    pub(super) apply: fn(&mut Scene),
    pub(super) precision: Precision,
    pub(super) choice: PipelineChoice,
    /// The colour target; `Unorm8` rows run only for rgba8 output.
    pub(super) color: ColorTarget,
    /// Drawn with a depth pre-pass and shaded with depth EQUAL ([`FrameShape::PrePass`]);
    /// such rows run only for per-fragment, single-sample scenes.
    pub(super) pre_pass: bool,
    /// The meshes' triangle order on the GPU.
    pub(super) triangle_order: TriangleOrder,
    /// The scene's lights and material baked into the pipeline (as `illum render` draws) or flat
    /// inputs (as a batch or a live scene draws).
    pub(super) constants: Constants,
    /// Shaders substituted for the lit pass's own (the walk: such rows run only where
    /// [`bench_shaders_apply`], on the single pass).
    pub(super) shaders: Option<BenchShaders>,
    /// A step of the walk from glmark2's shaders (docs/performance.md): run only when named, or
    /// all of them with `--variant walk`.
    pub(super) walk: bool,
    /// Changes how a textured scene's maps are sampled: runs only for textured scenes, with a
    /// G-buffer and a reference of its own.
    pub(super) textured: bool,
}

fn baseline(scene: &mut Scene) {
    scene.shading.model = ShadingModel::BlinnPhong;
    scene.shading.rate = ShadingRate::Fragment;
    scene.image.samples = 1;
    scene.camera.depth = DepthMode::Reversed;
}

/// The scene as given, on the specialised pipeline and the f32 target: what every variant changes.
const AS_GIVEN: Variant = Variant {
    name: "as given",
    precision: Precision::F32,
    choice: PipelineChoice::Specialized,
    color: ColorTarget::Float32,
    pre_pass: false,
    triangle_order: TriangleOrder::Optimized,
    constants: Constants::Baked,
    shaders: None,
    walk: false,
    textured: false,
    apply: |_| {},
};

/// A step of the walk, on the 8-bit target (as glmark2 draws, and `illum render` for rgba8).
const fn walk(name: &'static str, shaders: BenchShaders) -> Variant {
    Variant {
        name,
        color: ColorTarget::Unorm8,
        shaders: Some(shaders),
        walk: true,
        ..AS_GIVEN
    }
}

pub(super) const VARIANTS: &[Variant] = &[
    AS_GIVEN,
    Variant {
        name: "as given, generic pipeline",
        choice: PipelineChoice::Generic,
        ..AS_GIVEN
    },
    Variant {
        name: "as given, 8-bit target",
        color: ColorTarget::Unorm8,
        ..AS_GIVEN
    },
    // The pipeline of a batch or a live scene: one per scene shape, the constants flat inputs.
    Variant {
        name: "as given, 8-bit target, flat constants",
        color: ColorTarget::Unorm8,
        constants: Constants::Inputs,
        ..AS_GIVEN
    },
    // The walk from glmark2's shaders to the lit pass's, one difference a step (opt-in; the
    // pipeline, pass, target, frame loop and submission are illum's throughout). "as given, 8-bit
    // target" follows walk 5; the last three walk back to the interface before flat inputs.
    walk("walk 0: glmark2 shaders", BenchShaders::Glmark2),
    walk(
        "walk 1: glmark2 arithmetic on flat data",
        BenchShaders::Walk(1),
    ),
    walk("walk 2: + n.L gate", BenchShaders::Walk(2)),
    walk("walk 3: + 0^0 rule", BenchShaders::Walk(3)),
    walk("walk 4: + zero-normal guard", BenchShaders::Walk(4)),
    walk("walk 5: + two-sided flip", BenchShaders::Walk(5)),
    walk(
        "walk back 1: lights per fragment",
        BenchShaders::BufferLights,
    ),
    walk(
        "walk back 2: + material per fragment",
        BenchShaders::MaterialPerFragment,
    ),
    walk("walk back 3: + old varyings", BenchShaders::EveryVarying),
    // Fewer shaded fragments: every visible fragment once, whatever the overdraw.
    Variant {
        name: "depth pre-pass, EQUAL",
        pre_pass: true,
        ..AS_GIVEN
    },
    Variant {
        name: "depth pre-pass, EQUAL, 8-bit target",
        color: ColorTarget::Unorm8,
        pre_pass: true,
        ..AS_GIVEN
    },
    // What the default triangle order and back-face culling gain.
    Variant {
        name: "file triangle order",
        triangle_order: TriangleOrder::File,
        ..AS_GIVEN
    },
    Variant {
        name: "front-to-back triangle order",
        triangle_order: TriangleOrder::FrontToBack,
        ..AS_GIVEN
    },
    Variant {
        name: "no back-face culling",
        apply: |s| s.objects.iter_mut().for_each(|o| o.cull = Cull::None),
        ..AS_GIVEN
    },
    Variant {
        name: "blinn-phong per fragment (baseline)",
        apply: baseline,
        ..AS_GIVEN
    },
    Variant {
        name: "phong",
        apply: |s| {
            baseline(s);
            s.shading.model = ShadingModel::Phong;
        },
        ..AS_GIVEN
    },
    Variant {
        name: "per vertex (Gouraud)",
        apply: |s| {
            baseline(s);
            s.shading.rate = ShadingRate::Vertex;
        },
        ..AS_GIVEN
    },
    Variant {
        name: "msaa 4x",
        apply: |s| {
            baseline(s);
            s.image.samples = 4;
        },
        ..AS_GIVEN
    },
    Variant {
        name: "standard-z",
        apply: |s| {
            baseline(s);
            s.camera.depth = DepthMode::Standard;
        },
        ..AS_GIVEN
    },
    Variant {
        name: "reversed-z",
        apply: |s| {
            baseline(s);
            s.camera.depth = DepthMode::Reversed;
        },
        ..AS_GIVEN
    },
    Variant {
        name: "fp16",
        precision: Precision::F16,
        apply: baseline,
        ..AS_GIVEN
    },
    // Light culling (docs/culling.md): every light, then the per-tile budget epsilon. The truth
    // is always every light, so the error columns show what culling costs.
    Variant {
        name: "unculled",
        apply: |s| {
            baseline(s);
            s.culling.enabled = false;
        },
        ..AS_GIVEN
    },
    Variant {
        name: "culled epsilon 0",
        apply: |s| culled(s, 0.0),
        ..AS_GIVEN
    },
    Variant {
        name: "culled epsilon 0.5/255",
        apply: |s| culled(s, 0.5 / 255.0),
        ..AS_GIVEN
    },
    Variant {
        name: "culled epsilon 2/255",
        apply: |s| culled(s, 2.0 / 255.0),
        ..AS_GIVEN
    },
    // A textured scene's maps: their cost (the same scene without them), and their filters.
    Variant {
        name: "textures off",
        apply: untextured,
        textured: true,
        ..AS_GIVEN
    },
    Variant {
        name: "nearest filtering",
        apply: |s| sampled(s, Some(Filter::Nearest), None),
        textured: true,
        ..AS_GIVEN
    },
    Variant {
        name: "no mipmaps",
        apply: |s| sampled(s, None, None),
        textured: true,
        ..AS_GIVEN
    },
    Variant {
        name: "nearest mipmaps",
        apply: |s| sampled(s, None, Some(Filter::Nearest)),
        textured: true,
        ..AS_GIVEN
    },
];

/// `scene` without what varies over its surfaces: no maps, no vertex colours, no alpha test.
fn untextured(scene: &mut Scene) {
    for m in &mut scene.materials {
        m.surface.maps = Default::default();
        m.surface.alpha_cutoff = None;
    }
    for mesh in &mut scene.meshes {
        mesh.attributes.colors = None;
    }
}

/// Every map sampled with `filter` (magnified and minified; `None`: as it is) and the mipmap mode
/// `mipmap` (`None`: the base level only).
fn sampled(scene: &mut Scene, filter: Option<Filter>, mipmap: Option<Filter>) {
    for m in &mut scene.materials {
        for slot in MapSlot::ALL {
            if let Some(map) = m.surface.maps.get_mut(slot) {
                if let Some(filter) = filter {
                    map.sampler.mag = filter;
                    map.sampler.min = filter;
                }
                map.sampler.mipmap = mipmap;
            }
        }
    }
}

fn culled(scene: &mut Scene, epsilon: f64) {
    baseline(scene);
    scene.culling.enabled = true;
    scene.culling.epsilon = Some(epsilon);
    // Culled whatever the light count, so the variant shows the cost on small scenes too.
    scene.culling.min_lights = 1;
}
