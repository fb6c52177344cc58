//! The lit pass: the headless renderer, and recording into an engine's command buffer.
//!
//! `Renderer::prepare` checks the scene against the device's limits (`limits`), uploads it
//! (`gpu_scene`), and builds its render target (`target`), pipeline (`lit_pass`, specialised for what
//! the scene uses: `specialization`) and draw list (`frame`). `Renderer::draw` is then one frame: record the render pass (and optionally the
//! copies of the resolved colour into host-visible buffers plus a transfer-to-host barrier) into
//! the renderer's one-slot `FrameRing`, submit with its fence, wait for that fence. `Renderer::render` does both and reads the linear RGBA32F
//! pixels back. `Renderer::gbuffer` runs the same geometry through `gbuffer.frag` to read back what
//! was shaded at each pixel. Nothing is freed before the fence of the work that used it.
//!
//! **Embedding** (`embed`, `live`, `target_desc`). `Renderer::prepare_live` uploads a scene with a
//! set of uniform buffers per frame in flight ([`LiveScene`]); `Renderer::record` records the lit
//! pass into the caller's command buffer and views, described by a [`TargetDesc`] (formats,
//! samples, load/store ops, initial and final layouts), and writes the frame's uniform slot. The
//! caller numbers its frames and promises that frame `F − N` is complete when frame `F` is recorded;
//! that rule, not a wait, makes slot writes and deferred destruction safe (see `embed`).

// The `testing` feature makes the std140 mirrors, the specialisation and the culling pass public
// for the integration tests (SPIR-V reflection of the mirrors, the culling pass against its f64
// rule). They are not part of the API: without the feature they are private.
mod aov;
mod attachments;
mod baked;
mod color_target;
#[cfg(feature = "testing")]
pub mod coverage;
#[cfg(not(feature = "testing"))]
mod coverage;
#[cfg(feature = "testing")]
pub mod cull_pass;
#[cfg(not(feature = "testing"))]
mod cull_pass;
mod draws;
mod embed;
mod frame;
mod gpu_scene;
mod headless;
mod instances;
mod limits;
mod lit_pass;
mod live;
mod mesh_order;
mod options;
mod pass;
mod plan;
mod queue;
mod rendering;
#[cfg(feature = "testing")]
pub mod specialization;
#[cfg(not(feature = "testing"))]
mod specialization;
pub(crate) mod surface;
mod target;
mod target_desc;
mod textures;
mod tiled;
#[cfg(feature = "testing")]
pub mod uniforms;
#[cfg(not(feature = "testing"))]
mod uniforms;
mod views;

use std::collections::HashMap;
use std::sync::Arc;

use ash::vk;

pub use crate::gpu::staged::StaticMemory;
pub use attachments::{ColorAttachments, MAX_COLOR_ATTACHMENTS};
pub use embed::RendererStats;
pub use frame::{FramePixels, PreparedScene};
pub use lit_pass::{BenchShaders, ColorTarget};
pub use live::LiveScene;
pub use mesh_order::TriangleOrder;
pub use options::{Constants, FrameOptions, FrameShape, Precision};
pub use queue::FrameQueue;
pub use rendering::{RenderingDesc, SecondaryInheritance};
pub use specialization::PipelineChoice;
pub use target_desc::{AttachmentDesc, DepthTest, TargetDesc, TargetViews};
pub use views::{PreparedView, View, ViewCamera};

use crate::gpu::device::Device;
use crate::gpu::frame_ring::FrameRing;
use crate::gpu::pipeline_cache::PipelineCache;
use crate::gpu::Context;
use crate::scene::{OutputFormat, Scene, ShadingRate};
use crate::Result;
use frame::Drawing;
use gpu_scene::{GpuScene, MeshCache};
use limits::{check_image_memory, check_limits};
use lit_pass::{FragmentStage, LitLayout, PipelineKey};
use pass::Pass;

/// Past this many cached passes (pipeline + target per key and size), those no frame holds are
/// dropped, so a batch of many sizes does not grow memory.
const PASS_CACHE_LIMIT: usize = 16;

/// A rendered frame: linear RGBA, f32, row 0 at the top, unclamped.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderedImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 4` values.
    pub rgba: Vec<f32>,
}

/// Renders scenes on a [`Context`]'s device: headless into its own targets ([`Renderer::render`],
/// [`Renderer::draw`]), or into an engine's command buffer and images ([`Renderer::record`]).
/// Pipelines (with their targets) and GPU meshes are cached across scenes: a pipeline is rebuilt
/// only for a new specialisation or image size.
///
/// Drop it only after the GPU has finished every command buffer it recorded into.
pub struct Renderer {
    // Drop order: command state, caches, then layouts, then the device reference.
    // The one-slot ring of `draw` and `read_rows`, made by the first headless draw: an engine's
    // context without a queue never has one.
    headless: Option<FrameRing<()>>,
    passes: HashMap<(PipelineKey, u32, u32), Arc<Pass>>,
    // The headless culled and pre-pass frames' passes and pipelines, shared like `passes`.
    tiled_headless: HashMap<tiled::TiledKey, Arc<tiled::HeadlessLit>>,
    // An engine's culled frames' pre-pass and culling pipelines, shared like `passes`.
    tiled: HashMap<tiled::TiledKey, Arc<tiled::TiledPipelines>>,
    // Render passes, pipelines and framebuffers for the caller's targets (`record`).
    embedded: embed::EmbedState,
    meshes: MeshCache,
    // The textured scenes' textures and samplers, by content.
    textures: textures::TextureCache,
    // Whether culled scenes prepared from now on copy their tile lists to the host.
    tile_readback: bool,
    layout: LitLayout,
    device: Arc<Device>,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer")
            .field("device", &self.device.info.name)
            .finish_non_exhaustive()
    }
}

impl Renderer {
    /// The triangle order of meshes uploaded from now on (meshes already cached in another order
    /// are uploaded again). [`TriangleOrder::Optimized`] by default.
    pub fn set_triangle_order(&mut self, order: TriangleOrder) {
        self.meshes.order = order;
    }

    /// Where the meshes uploaded from now on live ([`StaticMemory::Auto`] by default: device-local
    /// through a staging copy on a discrete GPU, host-visible on unified memory). Meshes already
    /// cached elsewhere are uploaded again when a scene uses them.
    pub fn set_static_memory(&mut self, placement: StaticMemory) {
        self.meshes.placement = placement;
    }

    /// Whether culled scenes prepared from now on also copy their tile lists and statistics to
    /// the host in each frame drawn with readback, for [`PreparedScene::tile_bins`]. Off by
    /// default: those copies (up to 64 MiB at the largest sizes) serve only inspection (tests, the
    /// culling bench).
    pub fn set_tile_readback(&mut self, on: bool) {
        self.tile_readback = on;
    }

    /// A renderer on `context`'s device.
    pub fn new(context: &Context) -> Result<Renderer> {
        let device = Arc::clone(&context.device);
        let layout = LitLayout::new(&device)?;
        Ok(Renderer {
            headless: None,
            passes: HashMap::new(),
            tiled_headless: HashMap::new(),
            tiled: HashMap::new(),
            embedded: embed::EmbedState::new(embed::DEFAULT_FRAMES_IN_FLIGHT),
            meshes: MeshCache::default(),
            textures: textures::TextureCache::default(),
            tile_readback: false,
            layout,
            device,
        })
    }

    /// Renders `scene` for output in `format`: the 8-bit formats clamp Gouraud colours at the
    /// vertices (as OpenGL does); rgba32f keeps them unclamped. The pixels are not quantised here.
    pub fn render(&mut self, scene: &Scene, format: OutputFormat) -> Result<RenderedImage> {
        let prepared = self.prepare(scene, format)?;
        self.draw(&prepared, true)?;
        self.read(&prepared)
    }

    /// Uploads `scene` and builds its target and pipeline for output in `format`, so that
    /// [`Renderer::draw`] is only record, submit and wait: [`Renderer::prepare_as`] with
    /// [`FrameOptions::default`].
    pub fn prepare(&mut self, scene: &Scene, format: OutputFormat) -> Result<PreparedScene> {
        self.prepare_as(scene, format, &FrameOptions::default())
    }

    /// [`Renderer::render`] drawn as `options` says (see [`Renderer::prepare_as`]).
    pub fn render_as(
        &mut self,
        scene: &Scene,
        format: OutputFormat,
        options: &FrameOptions,
    ) -> Result<RenderedImage> {
        let prepared = self.prepare_as(scene, format, options)?;
        self.draw(&prepared, true)?;
        self.read(&prepared)
    }

    /// [`Renderer::prepare`] drawn as `options` says: the fragment arithmetic, the specialised or
    /// generic pipeline, the colour target and the frame's passes. Combinations the renderer does
    /// not draw (fp16 or the generic pipeline with a pre-pass or the bench's shaders, an 8-bit
    /// target for float output, a pre-pass for a per-vertex or multisampled scene, fp16 on a
    /// device without `shaderFloat16`) are errors that name them.
    pub fn prepare_as(
        &mut self,
        scene: &Scene,
        format: OutputFormat,
        options: &FrameOptions,
    ) -> Result<PreparedScene> {
        self.prepare_unnamed(scene, format, options)
            .map_err(|e| limits::name_allocation(e, scene))
    }

    fn prepare_unnamed(
        &mut self,
        scene: &Scene,
        format: OutputFormat,
        options: &FrameOptions,
    ) -> Result<PreparedScene> {
        let refuse = |what: String, message: &str| crate::Error::InvalidUse {
            what,
            message: message.to_string(),
        };
        let plain =
            options.precision == Precision::F32 && options.pipeline == PipelineChoice::Specialized;
        match options.shape {
            FrameShape::Auto => {}
            FrameShape::PrePass if !plain => {
                return Err(refuse(
                    "FrameShape::PrePass".to_string(),
                    "the depth pre-pass frame is f32 on the specialised pipeline only",
                ))
            }
            FrameShape::PrePass
                if scene.shading.rate != ShadingRate::Fragment || scene.image.samples != 1 =>
            {
                return Err(refuse(
                    "FrameShape::PrePass".to_string(),
                    "the depth pre-pass frame is per-fragment and single-sample only",
                ))
            }
            FrameShape::PrePass if surface::SurfaceFeatures::of_scene(scene).textured => {
                return Err(refuse(
                    "FrameShape::PrePass".to_string(),
                    "the depth pre-pass frame draws untextured scenes only",
                ))
            }
            FrameShape::PrePass => {}
            FrameShape::BenchShaders(shaders) if !plain || !bench_shaders_apply(scene, shaders) => {
                return Err(refuse(
                    format!("bench shaders {shaders:?}"),
                    "they shade one directional light for an infinite viewer, Blinn-Phong \
                     per fragment, single-sampled, unculled, f32 on the specialised pipeline",
                ))
            }
            FrameShape::BenchShaders(_) => {}
        }
        check_color_target(format, options.color)?;
        aov::check_frame(scene, options)?;
        check_limits(&self.device, scene)?;
        coverage::check_device(&self.device, scene)?;
        check_image_memory(&self.device, scene, options.color)?;
        let fragment = match (options.shape, options.precision) {
            (FrameShape::BenchShaders(shaders), _) => FragmentStage::Bench(shaders),
            (_, Precision::F32) => FragmentStage::Lit,
            (_, Precision::F16) if surface::SurfaceFeatures::of_scene(scene).textured => {
                return Err(refuse(
                    "Precision::F16".to_string(),
                    "the fp16 variant draws untextured scenes only",
                ))
            }
            (_, Precision::F16) if self.device.info.shader_float16 => FragmentStage::LitFp16,
            (_, Precision::F16) => {
                return Err(crate::Error::DeviceLimit {
                    path: scene.source.clone(),
                    key: "fp16 variant".to_string(),
                    message: format!("{} does not offer shaderFloat16", self.device.info.name),
                })
            }
        };
        let mut key = PipelineKey::for_scene(scene, fragment, format.is_8bit());
        key.color = options.color;
        // The pre-pass frame and the bench's substitute shaders draw object by object.
        key.instanced &= options.shape == FrameShape::Auto;
        let mut key = match options.pipeline {
            PipelineChoice::Specialized => key,
            PipelineChoice::Generic => key.generic(),
        };
        let single_pass = options.shape == FrameShape::Auto && !tiled::applies(scene);
        // An AOV build reads its lights and material as the plain pass does (no baked build).
        if options.constants == Constants::Baked
            && fragment == FragmentStage::Lit
            && single_pass
            && !key.aov.any()
        {
            key.baked = baked::BakedConstants::for_scene(scene, &key.specialization);
        }
        let clear = background_clear(scene);
        match options.shape {
            FrameShape::PrePass => {
                self.prepare_tiled(scene, &key, tiled::TiledMode::PrePass, clear)
            }
            // The fp16 variant keeps its own fragment stage, unculled.
            FrameShape::Auto if fragment == FragmentStage::Lit && tiled::applies(scene) => {
                let epsilon = scene.culling.epsilon_for(format);
                self.prepare_tiled(scene, &key, tiled::TiledMode::Culled { epsilon }, clear)
            }
            FrameShape::Auto | FrameShape::BenchShaders(_) => {
                self.prepare_pass(scene, &key, &[("lit colour", clear)])
            }
        }
    }

    /// A prepared scene drawn by a tiled frame in `mode` (no pass of its own).
    fn prepare_tiled(
        &mut self,
        scene: &Scene,
        key: &PipelineKey,
        mode: tiled::TiledMode,
        clear: [f32; 4],
    ) -> Result<PreparedScene> {
        let gpu_scene = self.gpu_scene(scene)?;
        let frame = self.tiled_frame(scene, key, mode, gpu_scene.light_buffer())?;
        PreparedScene::new(
            &self.device,
            scene,
            key,
            gpu_scene,
            Drawing::Tiled(Box::new(frame)),
            vec![clear],
        )
    }

    /// A tiled frame for `scene` on the cached pipelines for its key, size, mode and light count.
    fn tiled_frame(
        &mut self,
        scene: &Scene,
        key: &PipelineKey,
        mode: tiled::TiledMode,
        lights: gpu_scene::LightBuffer,
    ) -> Result<tiled::TiledFrame> {
        let tiled_key = tiled::TiledKey::new(scene, key, mode);
        let (device, layout) = (&self.device, &self.layout);
        let stats = &mut self.embedded.stats;
        let lit = cached(&mut self.tiled_headless, &tiled_key, || {
            let lit = tiled::HeadlessLit::new(device, layout, &tiled_key)?;
            stats.pipelines_created += lit.graphics_pipelines();
            Ok(lit)
        })?;
        let readback = self.tile_readback;
        tiled::TiledFrame::new(&self.device, lit, scene, key, mode, lights, readback)
    }

    /// The cached pipelines of an engine's tiled frame for `tiled_key`, built on first use.
    fn tiled_pipelines(
        &mut self,
        tiled_key: &tiled::TiledKey,
    ) -> Result<Arc<tiled::TiledPipelines>> {
        let (device, layout) = (&self.device, &self.layout);
        let stats = &mut self.embedded.stats;
        cached(&mut self.tiled, tiled_key, || {
            let pipelines = tiled::TiledPipelines::embedded(device, layout, tiled_key)?;
            stats.pipelines_created += pipelines.graphics_pipelines();
            Ok(pipelines)
        })
    }

    /// A prepared scene on the cached pass for `key` and the scene's size, with cached meshes.
    fn prepare_pass(
        &mut self,
        scene: &Scene,
        key: &PipelineKey,
        attachments: &[(&str, [f32; 4])],
    ) -> Result<PreparedScene> {
        let extent = vk::Extent2D {
            width: scene.image.width,
            height: scene.image.height,
        };
        let pass_key = (*key, extent.width, extent.height);
        let pass = match self.passes.get(&pass_key) {
            Some(pass) => Arc::clone(pass),
            None => {
                if self.passes.len() >= PASS_CACHE_LIMIT {
                    self.passes.retain(|_, p| Arc::strong_count(p) > 1);
                }
                let names: Vec<&str> = attachments.iter().map(|(name, _)| *name).collect();
                let pass = Arc::new(Pass::new(&self.device, &self.layout, key, extent, &names)?);
                self.embedded.stats.pipelines_created += 1;
                self.passes.insert(pass_key, Arc::clone(&pass));
                pass
            }
        };
        let gpu_scene = self.gpu_scene(scene)?;
        let clears = attachments.iter().map(|(_, c)| *c).collect();
        PreparedScene::new(
            &self.device,
            scene,
            key,
            gpu_scene,
            Drawing::Pass(pass),
            clears,
        )
    }

    /// `scene`'s uniforms and descriptor set over its cached meshes (and a textured scene's maps).
    fn gpu_scene(&mut self, scene: &Scene) -> Result<GpuScene> {
        let textures = GpuScene::textures(&self.device, &self.layout, scene, &mut self.textures)?;
        let textured = textures.is_some();
        let meshes = scene
            .meshes
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let first_user = scene.objects.iter().position(|o| o.mesh == i);
                let model_view = first_user.map(|o| scene.model_view(o));
                self.meshes
                    .get(&self.device, m, model_view.as_ref(), textured)
            })
            .collect::<Result<Vec<_>>>()?;
        GpuScene::new(&self.device, &self.layout, scene, meshes, textures)
    }

    /// The cache pipelines are created through (persisted on disk, see
    /// [`crate::gpu::pipeline_cache`]).
    pub fn pipeline_cache(&self) -> &PipelineCache {
        &self.layout.cache
    }

    /// Renders the G-buffer of `scene` (single-sampled): what the lit pass shades at each pixel.
    pub fn gbuffer(&mut self, scene: &Scene) -> Result<GBuffer> {
        check_limits(&self.device, scene)?;
        let mut key = PipelineKey::for_scene(scene, FragmentStage::GBuffer, false);
        key.samples = 1;
        let textured = key.specialization.surface.textured;
        let mut attachments = vec![
            ("g-buffer position", [0.0; 4]),
            ("g-buffer normal", [0.0; 4]),
        ];
        if textured {
            attachments.extend([
                ("g-buffer uv", [0.0; 4]),
                ("g-buffer colour", [0.0; 4]),
                ("g-buffer tangent", [0.0; 4]),
            ]);
        }
        let prepared = self.prepare_pass(scene, &key, &attachments)?;
        self.draw(&prepared, true)?;
        let (width, height) = prepared.extent();
        let surface = if textured {
            Some(GBufferSurface {
                uv: prepared.read(2)?,
                color: prepared.read(3)?,
                tangent: prepared.read(4)?,
            })
        } else {
            None
        };
        Ok(GBuffer {
            width,
            height,
            position: prepared.read(0)?,
            normal_material: prepared.read(1)?,
            surface,
        })
    }
}

/// What the lit pass rasterised at each pixel, in f32, read back from the G-buffer pass.
#[derive(Debug, Clone, PartialEq)]
pub struct GBuffer {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Per pixel: eye-space position xyz, and w = 1 where a surface covers the pixel centre, else 0.
    pub position: Vec<f32>,
    /// Per pixel: the shading normal xyz (renormalised, flipped on back faces) and the material
    /// index. For a textured scene it is the normal before the normal map.
    pub normal_material: Vec<f32>,
    /// What a textured scene's materials read at each pixel; `None` for an untextured scene.
    pub surface: Option<GBufferSurface>,
}

/// The surface varyings of a textured scene's G-buffer, per pixel (RGBA f32 each), as the lit
/// pass interpolates them.
#[derive(Debug, Clone, PartialEq)]
pub struct GBufferSurface {
    /// UV channel 0 (xy) and 1 (zw), transformed.
    pub uv: Vec<f32>,
    /// The vertex colour (white where the mesh has none).
    pub color: Vec<f32>,
    /// The eye-space tangent (xyz) and the bitangent's sign (w), as interpolated.
    pub tangent: Vec<f32>,
}

/// Whether [`Renderer::prepare_as`] with [`FrameShape::BenchShaders`] draws `scene` with `shaders`: every substitute
/// needs the single per-fragment pass; glmark2's shaders and the walk also exactly one light, a
/// directional one, an infinite viewer and Blinn-Phong.
pub fn bench_shaders_apply(scene: &Scene, shaders: BenchShaders) -> bool {
    let single_pass = scene.shading.rate == ShadingRate::Fragment
        && scene.image.samples == 1
        && !tiled::applies(scene);
    let one_directional = || {
        let lights = crate::shading::eye_lights(scene);
        lights.len() == 1
            && lights[0].kind == crate::scene::LightKind::Directional
            && !scene.shading.local_viewer
            && scene.shading.model == crate::scene::ShadingModel::BlinnPhong
    };
    match shaders {
        BenchShaders::Glmark2 | BenchShaders::Walk(_) => single_pass && one_directional(),
        _ => single_pass,
    }
}

/// Whether `scene` is drawn textured: some draw's material varies over its surface (maps, vertex
/// colours, a varying alpha test), so its pipelines sample and its G-buffer carries the UVs.
pub fn is_textured(scene: &Scene) -> bool {
    surface::SurfaceFeatures::of_scene(scene).textured
}

/// The lit pass's clear colour: the scene's background, opaque.
fn background_clear(scene: &Scene) -> [f32; 4] {
    let background = scene.image.background.as_vec3();
    [background.x, background.y, background.z, 1.0]
}

/// An 8-bit UNORM target holds only `rgba8` output.
fn check_color_target(format: OutputFormat, color: ColorTarget) -> Result<()> {
    if color == ColorTarget::Unorm8 && format != OutputFormat::Rgba8 {
        return Err(crate::Error::InvalidUse {
            what: "ColorTarget::Unorm8".to_string(),
            message: format!("an 8-bit UNORM target holds only rgba8 output, not {format:?}"),
        });
    }
    Ok(())
}

/// The value cached for `key`, or, on first use, the one `build` makes, cached; a full cache first
/// drops the values no frame holds.
fn cached<K: Copy + Eq + std::hash::Hash, V>(
    cache: &mut HashMap<K, Arc<V>>,
    key: &K,
    build: impl FnOnce() -> Result<V>,
) -> Result<Arc<V>> {
    if let Some(value) = cache.get(key) {
        return Ok(Arc::clone(value));
    }
    if cache.len() >= PASS_CACHE_LIMIT {
        cache.retain(|_, value| Arc::strong_count(value) > 1);
    }
    let value = Arc::new(build()?);
    cache.insert(*key, Arc::clone(&value));
    Ok(value)
}
