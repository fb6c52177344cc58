//! What a scene's materials vary over their surfaces, as a textured pipeline is specialised on it
//! ([`SurfaceFeatures`], `constant_id`s from `SURFACE_FIRST_ID` in blocks.glsl), and which draws
//! need that pipeline at all. Pure functions of the scene.
//!
//! A scene is drawn textured when some draw's material has a map, or reads an alpha that varies
//! (a cutoff with a diffuse map or vertex colours), or its mesh has vertex colours. Then every draw
//! of the scene goes through the textured pipeline, each binding its own material's maps (the 1x1
//! white texture where it lacks one, which multiplies by exactly 1). Everything else is drawn as
//! before: the untextured pipelines declare no sampler and no UV (`tests/specialization.rs`).
//! Per-vertex shading samples nothing (the maps are left out, with a warning at load).

use crate::scene::texture::MapSlot;
use crate::scene::{Material, MaterialKind, Mesh, Scene, ShadingRate};
use crate::shading::constants::SURFACE_FIRST_ID;

/// The surface features a textured pipeline is built for; [`SurfaceFeatures::NONE`] for an
/// untextured one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct SurfaceFeatures {
    /// The scene is drawn textured.
    pub textured: bool,
    /// Per [`MapSlot`] (binding order): some material has that map.
    pub maps: [bool; 6],
    /// Some material discards fragments below its alpha cutoff.
    pub alpha_cutoff: bool,
    /// Some material is OpenGL's (scene files, MTL).
    pub phong: bool,
    /// Some material is glTF metallic-roughness.
    pub pbr: bool,
    /// Some material is KHR_materials_unlit.
    pub unlit: bool,
    /// Some mesh has vertex colours (the interface carries them).
    pub vertex_color: bool,
}

impl SurfaceFeatures {
    /// An untextured pipeline.
    pub const NONE: SurfaceFeatures = SurfaceFeatures {
        textured: false,
        maps: [false; 6],
        alpha_cutoff: false,
        phong: false,
        pbr: false,
        unlit: false,
        vertex_color: false,
    };

    /// What `scene`'s draws vary (module doc).
    pub fn of_scene(scene: &Scene) -> SurfaceFeatures {
        if scene.shading.rate == ShadingRate::Vertex {
            return SurfaceFeatures::NONE;
        }
        let mut f = SurfaceFeatures::NONE;
        for (object, material) in drawn(scene) {
            let mesh = &scene.meshes[object];
            f.textured |= varies(material, mesh);
            for (k, slot) in MapSlot::ALL.into_iter().enumerate() {
                f.maps[k] |= material.surface.maps.get(slot).is_some();
            }
            f.alpha_cutoff |= alpha_varies(material, mesh);
            f.vertex_color |= mesh.attributes.colors.is_some();
            match material.surface.kind {
                MaterialKind::Phong => f.phong = true,
                MaterialKind::MetallicRoughness(_) => f.pbr = true,
                MaterialKind::Unlit { .. } => f.unlit = true,
            }
        }
        // The `uv` output reads the mesh's UVs, which only the textured pass has.
        f.textured |= scene.image.outputs.aovs.contains(crate::scene::Aov::Uv);
        if f.textured {
            f
        } else {
            SurfaceFeatures::NONE
        }
    }

    /// Whether the interface carries the tangent: some material has a normal map.
    pub fn tangent(&self) -> bool {
        self.maps[3]
    }

    /// `(constant_id, value)` of the surface constants (blocks.glsl, from `SURFACE_FIRST_ID`).
    pub fn constants(&self) -> [(u32, u32); 10] {
        let flags = [
            self.maps[0],
            self.maps[1],
            self.maps[2],
            self.maps[3],
            self.maps[4],
            self.maps[5],
            self.alpha_cutoff,
            self.phong,
            self.pbr,
            self.unlit,
        ];
        let mut out = [(0, 0); 10];
        for (k, (slot, flag)) in out.iter_mut().zip(flags).enumerate() {
            *slot = (SURFACE_FIRST_ID + k as u32, u32::from(flag));
        }
        out
    }
}

/// Every (mesh, material) a draw of `scene` uses.
fn drawn(scene: &Scene) -> impl Iterator<Item = (usize, &Material)> {
    scene.objects.iter().flat_map(move |o| {
        o.part_materials
            .iter()
            .filter_map(move |&m| scene.materials.get(m).map(|material| (o.mesh, material)))
    })
}

/// Whether `material` on `mesh` varies over the surface.
fn varies(material: &Material, mesh: &Mesh) -> bool {
    !material.surface.maps.is_empty()
        || alpha_varies(material, mesh)
        || mesh.attributes.colors.is_some()
}

/// Whether `material`'s alpha test on `mesh` depends on the fragment (a diffuse map or vertex
/// colours); a constant alpha is tested once, on the host ([`masked_out`]).
fn alpha_varies(material: &Material, mesh: &Mesh) -> bool {
    material.surface.alpha_cutoff.is_some()
        && (material.surface.maps.diffuse.is_some() || mesh.attributes.colors.is_some())
}

/// Whether every fragment of `material` on `mesh` is discarded: its alpha is constant and below
/// its cutoff. Such a draw is left out.
pub(crate) fn masked_out(material: &Material, mesh: &Mesh) -> bool {
    match material.surface.alpha_cutoff {
        Some(cutoff) if !alpha_varies(material, mesh) => material.surface.alpha < cutoff,
        _ => false,
    }
}
