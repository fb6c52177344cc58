//! The extra outputs (AOVs) of a lit pass: which attachments a scene's outputs need
//! ([`AovTargets`], part of the pipeline key), and the values read back from them decoded into the
//! images a user asked for ([`decode`]).
//!
//! The lit fragment stage writes them beside the colour, in the same invocation of the same draw
//! (`shaders/include/aov.glsl`, built with `ILLUM_AOV`). Each attachment has a fixed location and
//! an integer format holding the values' bits: the render pass's MSAA resolve of an integer
//! attachment takes one sample (sample 0, `VK_RESOLVE_MODE_SAMPLE_ZERO_BIT`, which in Vulkan's
//! standard sample positions for 2, 4 and 8 samples is one of those nearest the pixel centre), so
//! under MSAA an ID, a depth and a normal come from one surface and are never averaged. Absent
//! outputs get `VK_ATTACHMENT_UNUSED` at their location.
//!
//! A scene with AOVs is drawn by the single lit pass (never culled, `super::plan`), instanced or
//! not: its draws number their instances by object (`gl_InstanceIndex` is the object's index in
//! the scene), which the IDs attachment carries. A scene with none gets none of this: its key,
//! modules, pipeline and draws are those it had before AOVs existed.
//!
//! `coverage` under MSAA is the one output a resolve cannot give: the render pass then stores the
//! multisampled IDs attachment, and a compute pass (`super::coverage`) counts per pixel the
//! samples whose object is sample 0's.

use ash::vk;
use glam::{DMat3, DMat4, DVec3};

use crate::output::aov::{AovChannel, AovImage, AovImages};
use crate::scene::{Aov, ObjectIds, Outputs, Scene, Space};

/// The first specialisation constant of aov.glsl (`AOV_DEPTH`); the others follow.
const FIRST_CONSTANT: u32 = 48;

/// One extra attachment, by its location in lit.frag (aov.glsl).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum AovSlot {
    /// Location 1: depth, R32_UINT.
    Depth,
    /// Location 2: the eye-space point, RGBA32_UINT.
    Position,
    /// Location 3: the eye-space normal, RGBA32_UINT.
    Normal,
    /// Location 4: UV set 0, RG32_UINT.
    Uv,
    /// Location 5: object and material, each plus 1, RG32_UINT.
    Ids,
}

impl AovSlot {
    const ALL: [AovSlot; 5] = [
        AovSlot::Depth,
        AovSlot::Position,
        AovSlot::Normal,
        AovSlot::Uv,
        AovSlot::Ids,
    ];

    /// Its fragment output location.
    pub(crate) fn location(self) -> usize {
        self as usize + 1
    }

    /// Its attachment format.
    pub(crate) fn format(self) -> vk::Format {
        match self {
            AovSlot::Depth => vk::Format::R32_UINT,
            AovSlot::Position | AovSlot::Normal => vk::Format::R32G32B32A32_UINT,
            AovSlot::Uv | AovSlot::Ids => vk::Format::R32G32_UINT,
        }
    }

    /// 32-bit words per pixel.
    pub(crate) fn words(self) -> usize {
        match self {
            AovSlot::Depth => 1,
            AovSlot::Position | AovSlot::Normal => 4,
            AovSlot::Uv | AovSlot::Ids => 2,
        }
    }

    /// Its clear value's bits, as the f32 clear colour carries them: `inf` depth, zeros else.
    pub(crate) fn clear(self) -> [f32; 4] {
        match self {
            AovSlot::Depth => [f32::INFINITY, 0.0, 0.0, 0.0],
            _ => [0.0; 4],
        }
    }

    /// A debug name.
    pub(crate) fn name(self) -> &'static str {
        match self {
            AovSlot::Depth => "aov depth",
            AovSlot::Position => "aov position",
            AovSlot::Normal => "aov normal",
            AovSlot::Uv => "aov uv",
            AovSlot::Ids => "aov ids",
        }
    }
}

/// Which extra attachments a lit pipeline writes: its `AOV_*` constants and its render pass's
/// attachments at locations 1 to 5, and the image size they are drawn at (so a key with outputs
/// is one size's).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub(crate) struct AovTargets {
    present: [bool; 5],
    /// The image's size (for sample 0's eye ray under MSAA); 0 without outputs.
    extent: (u32, u32),
    /// Coverage under MSAA: the IDs attachment's samples are stored for the coverage pass.
    coverage_samples: bool,
}

impl AovTargets {
    /// None: the colour alone.
    pub(crate) const NONE: AovTargets = AovTargets {
        present: [false; 5],
        extent: (0, 0),
        coverage_samples: false,
    };

    /// What `scene`'s outputs need: the point for position (depth then comes from it), else a
    /// depth of its own; the normal; UV set 0; the IDs for object, material, instance and
    /// coverage; under MSAA, coverage also keeps the IDs' samples for its own pass.
    pub(crate) fn for_scene(scene: &Scene) -> AovTargets {
        let aovs = scene.image.outputs.aovs;
        let has = |a: Aov| aovs.contains(a);
        let ids = has(Aov::ObjectId) || has(Aov::MaterialId) || has(Aov::InstanceId);
        let present = [
            has(Aov::Depth) && !has(Aov::Position),
            has(Aov::Position),
            has(Aov::Normal),
            has(Aov::Uv),
            ids || has(Aov::Coverage),
        ];
        AovTargets {
            present,
            extent: if present.contains(&true) {
                (scene.image.width, scene.image.height)
            } else {
                (0, 0)
            },
            coverage_samples: has(Aov::Coverage) && scene.image.samples > 1,
        }
    }

    /// Whether the IDs attachment's samples are stored for the coverage pass (`super::coverage`):
    /// coverage asked for under MSAA.
    pub(crate) fn coverage_samples(self) -> bool {
        self.coverage_samples
    }

    /// Whether any extra attachment is drawn.
    pub(crate) fn any(self) -> bool {
        self.present.contains(&true)
    }

    /// Whether `slot` is drawn.
    pub(crate) fn has(self, slot: AovSlot) -> bool {
        self.present[slot as usize]
    }

    /// The drawn slots, by location.
    pub(crate) fn slots(self) -> impl Iterator<Item = AovSlot> {
        AovSlot::ALL.into_iter().filter(move |s| self.has(*s))
    }

    /// Colour locations the render pass has: the colour's, then up to the last drawn slot.
    pub(crate) fn locations(self) -> usize {
        self.slots().last().map_or(1, |s| s.location() + 1)
    }

    /// `(constant_id, value)` of aov.glsl's `AOV_*` constants for `samples` samples per pixel:
    /// the flags, then sample 0's offset from the pixel centre (f32 bits).
    pub(crate) fn constants(self, samples: u32) -> [(u32, u32); 9] {
        let mut out = [(0, 0); 9];
        for (k, slot) in out.iter_mut().take(5).enumerate() {
            *slot = (FIRST_CONSTANT + k as u32, u32::from(self.present[k]));
        }
        let [x, y] = sample_0_offset(samples);
        let (width, height) = self.extent;
        let floats = [x, y, width as f32, height as f32];
        for (k, value) in floats.into_iter().enumerate() {
            out[5 + k] = (FIRST_CONSTANT + 5 + k as u32, value.to_bits());
        }
        out
    }
}

/// Sample 0 of Vulkan's standard sample locations for `samples` per pixel, as an offset from the
/// pixel centre in pixels (x right, y down): (0.75, 0.75) for 2, (0.375, 0.125) for 4, (0.5625,
/// 0.3125) for 8 (`standardSampleLocations`, which lavapipe has; on a device without it sample 0
/// is elsewhere, and the outputs still come from one sample, continued to this point).
pub(crate) fn sample_0_offset(samples: u32) -> [f32; 2] {
    match samples {
        2 => [0.25, 0.25],
        4 => [-0.125, -0.375],
        8 => [0.0625, -0.1875],
        _ => [0.0, 0.0],
    }
}

/// Refuses what a scene with extra outputs cannot be drawn as: another fragment stage than the
/// f32 lit pass's, another frame than the single pass.
pub(crate) fn check_frame(scene: &Scene, options: &super::FrameOptions) -> crate::Result<()> {
    let aovs = scene.image.outputs.aovs;
    if aovs.is_empty() {
        return Ok(());
    }
    let refuse = |message: &str| {
        Err(crate::Error::InvalidUse {
            what: "image.outputs".to_string(),
            message: message.to_string(),
        })
    };
    if options.precision != super::Precision::F32 || options.shape != super::FrameShape::Auto {
        return refuse("extra outputs are written by the f32 lit pass, in its own frame shape");
    }
    Ok(())
}

/// The words read back from one drawn slot, row-major, [`AovSlot::words`] per pixel.
pub(crate) struct SlotWords<'a> {
    pub(crate) slot: AovSlot,
    pub(crate) words: &'a [u32],
}

/// What turns a frame's words into the images its scene asked for, kept by the prepared scene:
/// the outputs, each object's IDs and the camera.
#[derive(Debug, Clone)]
pub(crate) struct AovDecoder {
    outputs: Outputs,
    objects: Vec<ObjectIds>,
    /// World from eye: the inverse view, in f64.
    eye_to_world: DMat4,
}

impl AovDecoder {
    /// The decoder of `scene`'s frames.
    pub(crate) fn new(scene: &Scene) -> AovDecoder {
        AovDecoder {
            outputs: scene.image.outputs.clone(),
            objects: scene.objects.iter().map(|o| o.ids).collect(),
            eye_to_world: scene.camera.view().inverse(),
        }
    }

    /// The images asked for, from the words a frame wrote: IDs mapped through the scene's
    /// objects, points and normals taken to the space asked for in f64, depth from the point
    /// where the point was drawn; `coverage`, under MSAA, the coverage pass's fractions.
    pub(crate) fn decode(
        &self,
        extent: (u32, u32),
        slots: &[SlotWords<'_>],
        coverage: Option<&[f32]>,
    ) -> AovImages {
        decode(self, extent, slots, coverage)
    }
}

fn decode(
    decoder: &AovDecoder,
    (width, height): (u32, u32),
    slots: &[SlotWords<'_>],
    counted: Option<&[f32]>,
) -> AovImages {
    let pixels = width as usize * height as usize;
    let words = |slot: AovSlot| slots.iter().find(|s| s.slot == slot).map(|s| s.words);
    let floats = |w: &[u32], k: usize, n: usize| -> Vec<f32> {
        (0..pixels).map(|p| f32::from_bits(w[p * n + k])).collect()
    };
    let outputs = &decoder.outputs;
    let eye_to_world = decoder.eye_to_world;
    // The view's rotation is orthonormal (a look-at), so normals go through the same 3x3.
    let rotation = DMat3::from_mat4(eye_to_world);
    let ids = words(AovSlot::Ids);
    let covered = |p: usize| ids.is_some_and(|w| w[p * 2] != 0);
    let mut images = Vec::new();
    for aov in outputs.aovs.iter() {
        let channels = match aov {
            Aov::Depth => {
                let depth = match (words(AovSlot::Depth), words(AovSlot::Position)) {
                    (Some(w), _) => floats(w, 0, 1),
                    // Depth from the point: background's point is (0, 0, 0), its depth inf.
                    (None, Some(w)) => (0..pixels)
                        .map(|p| {
                            let z = f32::from_bits(w[p * 4 + 2]);
                            if z == 0.0 {
                                f32::INFINITY
                            } else {
                                -z
                            }
                        })
                        .collect(),
                    (None, None) => vec![f32::INFINITY; pixels],
                };
                vec![("depth", AovChannel::F32(depth))]
            }
            Aov::Position | Aov::Normal => {
                let (slot, space, point) = if aov == Aov::Position {
                    (AovSlot::Position, outputs.position_space, true)
                } else {
                    (AovSlot::Normal, outputs.normal_space, false)
                };
                let w = words(slot).unwrap_or(&[]);
                let (mut x, mut y, mut z) = (
                    Vec::with_capacity(pixels),
                    Vec::with_capacity(pixels),
                    Vec::with_capacity(pixels),
                );
                for c in w.chunks_exact(4).take(pixels) {
                    let v = DVec3::new(
                        f64::from(f32::from_bits(c[0])),
                        f64::from(f32::from_bits(c[1])),
                        f64::from(f32::from_bits(c[2])),
                    );
                    // Background is zero in every space (no surface point is at the eye:
                    // -z >= near > 0).
                    let v = match (space, point) {
                        _ if v == DVec3::ZERO => v,
                        (Space::Eye, _) => v,
                        (Space::World, true) => eye_to_world.transform_point3(v),
                        (Space::World, false) => rotation * v,
                    };
                    x.push(v.x as f32);
                    y.push(v.y as f32);
                    z.push(v.z as f32);
                }
                let (nx, ny, nz) = if point {
                    ("position.X", "position.Y", "position.Z")
                } else {
                    ("normal.X", "normal.Y", "normal.Z")
                };
                vec![
                    (nx, AovChannel::F32(x)),
                    (ny, AovChannel::F32(y)),
                    (nz, AovChannel::F32(z)),
                ]
            }
            Aov::Uv => {
                let w = words(AovSlot::Uv).unwrap_or(&[]);
                vec![
                    ("uv.U", AovChannel::F32(floats(w, 0, 2))),
                    ("uv.V", AovChannel::F32(floats(w, 1, 2))),
                ]
            }
            Aov::ObjectId | Aov::InstanceId | Aov::MaterialId => {
                let w = ids.unwrap_or(&[]);
                let id = |p: usize| -> u32 {
                    let (object, material) = (w[p * 2], w[p * 2 + 1]);
                    let index = object.checked_sub(1).map(|o| o as usize);
                    let Some(o) = index.and_then(|o| decoder.objects.get(o)) else {
                        return 0;
                    };
                    match aov {
                        Aov::ObjectId => o.object,
                        Aov::InstanceId => o.instance,
                        _ => material,
                    }
                };
                vec![(aov.name(), AovChannel::U32((0..pixels).map(id).collect()))]
            }
            Aov::Coverage => {
                // Under MSAA the coverage pass's fractions; with one sample the pixel is its
                // object's, or background's.
                let coverage = match counted {
                    Some(fractions) => fractions.iter().copied().take(pixels).collect(),
                    None => (0..pixels)
                        .map(|p| if covered(p) { 1.0 } else { 0.0 })
                        .collect(),
                };
                vec![("coverage", AovChannel::F32(coverage))]
            }
        };
        images.push(AovImage { aov, channels });
    }
    AovImages {
        width,
        height,
        images,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn scene(image: &str) -> Scene {
        let toml = format!("[image]\n{image}\n[[objects]]\nmesh = \"sphere\"\n");
        Scene::from_str(&toml, Path::new("aov.toml")).expect("valid scene")
    }

    #[test]
    fn a_colour_only_scene_has_no_extra_attachment() {
        for image in ["", "outputs = [\"color\"]"] {
            let targets = AovTargets::for_scene(&scene(image));
            assert_eq!(targets, AovTargets::NONE);
            assert_eq!(targets.locations(), 1);
        }
    }

    #[test]
    fn outputs_share_attachments_where_they_can() {
        // Depth comes from the point when both are asked for; every ID from one attachment.
        let targets = AovTargets::for_scene(&scene(
            "outputs = [\"color\", \"depth\", \"position\", \"instance_id\", \"coverage\"]",
        ));
        let slots: Vec<AovSlot> = targets.slots().collect();
        assert_eq!(slots, [AovSlot::Position, AovSlot::Ids]);
        assert_eq!(targets.locations(), 6);
        let depth = AovTargets::for_scene(&scene("outputs = [\"color\", \"depth\"]"));
        assert_eq!(depth.slots().collect::<Vec<_>>(), [AovSlot::Depth]);
        assert_eq!(depth.locations(), 2);
        let constants = depth.constants(4);
        assert_eq!(constants[0], (48, 1));
        assert_eq!(constants[1], (49, 0));
        assert_eq!(constants[5], (53, (-0.125f32).to_bits()));
        assert_eq!(constants[6], (54, (-0.375f32).to_bits()));
    }

    /// Only coverage under MSAA keeps the IDs' samples (and changes the pass): the same outputs
    /// without coverage, or coverage with one sample, key the pass they keyed before.
    #[test]
    fn only_coverage_under_msaa_keeps_the_samples() {
        let keeps = |image: &str| AovTargets::for_scene(&scene(image)).coverage_samples();
        assert!(keeps("samples = 4\noutputs = [\"color\", \"coverage\"]"));
        assert!(!keeps(
            "samples = 4\noutputs = [\"color\", \"object_id\", \"depth\"]"
        ));
        assert!(!keeps("outputs = [\"color\", \"coverage\"]"));
        assert!(!keeps("samples = 4"));
        // Coverage alone draws the IDs attachment (without writing object_id).
        let alone =
            AovTargets::for_scene(&scene("samples = 4\noutputs = [\"color\", \"coverage\"]"));
        assert_eq!(alone.slots().collect::<Vec<_>>(), [AovSlot::Ids]);
    }

    #[test]
    fn ids_map_through_the_objects_and_background_is_zero() {
        let s = scene("width = 2\nheight = 1\noutputs = [\"color\", \"object_id\", \"material_id\", \"depth\"]");
        let decoder = AovDecoder::new(&s);
        // Pixel 0: object 0 (drawn as 1), material 0 (1); pixel 1: background.
        let ids = [1u32, 1, 0, 0];
        let depth = [2.5f32.to_bits(), f32::INFINITY.to_bits()];
        let images = decoder.decode(
            (2, 1),
            &[
                SlotWords {
                    slot: AovSlot::Ids,
                    words: &ids,
                },
                SlotWords {
                    slot: AovSlot::Depth,
                    words: &depth,
                },
            ],
            None,
        );
        let channel = |aov: Aov, name: &str| images.get(aov).and_then(|i| i.channel(name)).cloned();
        assert_eq!(
            channel(Aov::ObjectId, "object_id"),
            Some(AovChannel::U32(vec![1, 0]))
        );
        assert_eq!(
            channel(Aov::MaterialId, "material_id"),
            Some(AovChannel::U32(vec![1, 0]))
        );
        assert_eq!(
            channel(Aov::Depth, "depth"),
            Some(AovChannel::F32(vec![2.5, f32::INFINITY]))
        );
    }
}
