//! The f64 truth: the contract's lighting equation (`shared/scene-format.md`) evaluated in f64
//! ([`shade`]), and a ray-cast renderer that applies it at every pixel centre
//! ([`render_reference`]). Tests hold the GPU's f32 images to these, away from the pixels where a
//! tiny f32/f64 difference may legitimately flip the outcome ([`ReferenceImage::edge_mask`]), with
//! [`compare()`].
//!
//! Everything happens in eye space, as on the GPU: lights go through the camera's view matrix once
//! ([`eye_lights`], from [`crate::shading`], which the GPU upload uses too), geometry through each
//! object's f64 model-view. The oracle imports only those shared definitions from the shipped
//! path; the shipped path never imports the oracle.
//!
//! **Lifetime.** Nothing here holds state or a device: every function reads a validated `Scene`
//! and returns owned images and statistics.

#[cfg(feature = "images")]
mod artifacts;
mod compare;
pub mod culling;
mod gbuffer;
mod raycast;
mod shading;
mod surface;
#[cfg(test)]
mod test_scenes;
pub mod texture;
mod triangles;

use glam::DVec3;

#[cfg(feature = "images")]
pub use artifacts::{save_failure_artifacts, write_error_heatmap};
pub use compare::{compare, ErrorStats, WorstPixel};
pub use gbuffer::{shade_gbuffer, shade_textured_gbuffer, SurfaceBuffers};
pub use raycast::{render_reference, render_reference_as, render_reference_at};
pub use shading::{range_window, shade, smooth_cone, LightState};

/// The eye-space lights, shared with the GPU path (`crate::shading`); re-exported for the oracle's
/// users.
pub use crate::shading::{eye_lights, EyeLight};

/// A reference rendering: a colour per pixel, plus what each pixel saw, so that pixels next to an
/// edge can be told apart from those where f32 and f64 must agree.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major, row 0 at the top.
    pub pixels: Vec<ReferencePixel>,
}

/// One pixel of a [`ReferenceImage`].
#[derive(Debug, Clone, PartialEq)]
pub struct ReferencePixel {
    /// Linear RGB as the shader would output it (alpha is 1), before any clamping or quantisation
    /// (Gouraud colours are clamped at the vertices for 8-bit formats, as on the GPU).
    pub color: DVec3,
    /// The surface seen through the pixel centre, `None` for the background.
    pub surface: Option<Surface>,
}

/// The nearest accepted hit at a pixel centre.
#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    /// Index into [`Scene::objects`](crate::scene::Scene::objects).
    pub object: usize,
    /// Index into [`Scene::materials`](crate::scene::Scene::materials).
    pub material: usize,
    /// The triangle of the object's mesh (its first index / 3).
    pub triangle: usize,
    /// The hit triangle faces the viewer (with the mirroring rule of `camera::mirrors`).
    pub front: bool,
    /// The eye-space shading normal: interpolated, renormalised, flipped on back faces; unit or
    /// zero.
    pub normal: DVec3,
    /// The eye-space point.
    pub position: DVec3,
    /// The mesh's UV set 0 at the point, interpolated in f64 from its f32 vertex UVs; zero where
    /// the mesh has none.
    pub uv: glam::DVec2,
    /// Per light, the state the equation reached (empty for per-vertex shading, whose colour is
    /// interpolated and so has no per-pixel discontinuities).
    pub lights: Vec<LightState>,
    /// A neighbouring pixel (3x3) lies across a crease: a triangle edge of this object where the
    /// interpolated normal jumps by more than 2 degrees.
    pub crease: bool,
}

impl ReferenceImage {
    /// The pixels to leave out of an f32/f64 comparison, row-major like [`Self::pixels`].
    ///
    /// A pixel is *away from a geometric edge or a cone edge* (false here) when every pixel of its
    /// 3x3 neighbourhood (clipped at the image border) has, compared with it:
    /// - the same coverage: surface or background;
    /// - the same object, material and facing;
    /// - for every light the same [`LightState`] (inside or outside the spot cone, n.L > 0 or not,
    ///   L = -e or not, light at the point or not, normal zero or not), so that no branch of the
    ///   equation flips between them;
    /// - no crease between them ([`Surface::crease`]): if it lies on another triangle of the same
    ///   object, the neighbour's normal is within 2 degrees of the normal this pixel's triangle
    ///   would interpolate there (continued past its edges), or the other way round. This excludes
    ///   creases such as a cube's edges but not smooth curvature, however coarse the mesh or strong
    ///   the curvature per pixel (a zero and a non-zero normal count as a crease).
    ///
    /// Otherwise it is an edge (true): the rasteriser's coverage rules, f32 depth testing or an f32
    /// rounding across a branch may decide it differently from the f64 ray cast. Not detected:
    /// surfaces within f32 depth precision of each other (z-fighting) and self-intersections of one
    /// mesh.
    pub fn edge_mask(&self) -> Vec<bool> {
        let (w, h) = (self.width as usize, self.height as usize);
        let mut mask = vec![false; w * h];
        for y in 0..h {
            for x in 0..w {
                let here = &self.pixels[y * w + x];
                let mut edge = false;
                for ny in y.saturating_sub(1)..(y + 2).min(h) {
                    for nx in x.saturating_sub(1)..(x + 2).min(w) {
                        let there = &self.pixels[ny * w + nx];
                        edge |= differs(&here.surface, &there.surface);
                    }
                }
                mask[y * w + x] = edge;
            }
        }
        mask
    }

    /// The colours as RGBA f32 (alpha 1), the layout the renderer reads back and `output` writes.
    pub fn to_rgba32f(&self) -> Vec<f32> {
        self.pixels
            .iter()
            .flat_map(|p| [p.color.x as f32, p.color.y as f32, p.color.z as f32, 1.0])
            .collect()
    }
}

fn differs(a: &Option<Surface>, b: &Option<Surface>) -> bool {
    match (a, b) {
        (None, None) => false,
        (Some(a), Some(b)) => {
            a.crease
                || b.crease
                || a.object != b.object
                || a.material != b.material
                || a.front != b.front
                || a.lights != b.lights
        }
        _ => true,
    }
}

#[cfg(test)]
mod tests {
    use glam::{DMat4, DVec3};

    use super::test_scenes::{directional, item, material, quad, scene, shading, spot};
    use super::*;
    use crate::scene::{Cull, MeshPart, ShadingModel};

    fn render(items: Vec<test_scenes::Item>, lights: Vec<crate::scene::Light>) -> ReferenceImage {
        let shading = shading(ShadingModel::BlinnPhong, 0.2, true);
        render_reference(&scene(64, 64, items, lights, shading))
    }

    /// Asserts that both pixels of every 8-connected pair for which `changes` holds are marked, and
    /// returns how many pixels are marked.
    fn assert_marked(
        image: &ReferenceImage,
        mask: &[bool],
        changes: impl Fn(&ReferencePixel, &ReferencePixel) -> bool,
    ) -> usize {
        let (w, h) = (image.width as usize, image.height as usize);
        for y in 0..h {
            for x in 0..w {
                for (dx, dy) in [(1, 0), (0, 1), (1, 1), (-1, 1)] {
                    let (nx, ny) = (x as isize + dx, y + dy as usize);
                    if nx < 0 || nx as usize >= w || ny >= h {
                        continue;
                    }
                    let (a, b) = (y * w + x, ny * w + nx as usize);
                    if changes(&image.pixels[a], &image.pixels[b]) {
                        assert!(
                            mask[a] && mask[b],
                            "pixels {a} and {b} differ but are not marked"
                        );
                    }
                }
            }
        }
        mask.iter().filter(|&&m| m).count()
    }

    fn centre_index(image: &ReferenceImage) -> usize {
        (image.height / 2 * image.width + image.width / 2) as usize
    }

    #[test]
    fn silhouettes_are_edges_and_interiors_are_not() {
        let sphere = item(
            crate::scene::Mesh::sphere(),
            DMat4::IDENTITY,
            Cull::Back,
            material(0.2, 0.8, 0.0, 0.0),
        );
        let image = render(vec![sphere], vec![directional(DVec3::NEG_Z, 1.0)]);
        let mask = image.edge_mask();
        let marked = assert_marked(&image, &mask, |a, b| {
            a.surface.is_some() != b.surface.is_some()
        });
        assert!(marked > 0);
        assert!(
            !mask[centre_index(&image)],
            "the middle of the sphere is smooth"
        );
        // Curvature is not a crease: at 64 pixels the normal turns by some 4 degrees per pixel.
        let on_sphere = image.pixels.iter().filter(|p| p.surface.is_some()).count();
        let unmarked = (0..mask.len()).filter(|&i| image.pixels[i].surface.is_some() && !mask[i]);
        assert!(unmarked.count() * 2 > on_sphere);
        assert!(!mask[0], "the background is uniform");
    }

    #[test]
    fn creases_are_edges_and_faces_are_not() {
        let turned = DMat4::from_rotation_x(0.45) * DMat4::from_rotation_y(0.6);
        let cube = item(
            crate::scene::Mesh::cube(),
            turned,
            Cull::Back,
            material(0.2, 0.8, 0.0, 0.0),
        );
        let image = render(
            vec![cube],
            vec![directional(DVec3::new(-1.0, -2.0, -3.0), 1.0)],
        );
        let mask = image.edge_mask();
        let crease = |a: &ReferencePixel, b: &ReferencePixel| match (&a.surface, &b.surface) {
            (Some(a), Some(b)) => a.normal.dot(b.normal) < 0.99,
            _ => false,
        };
        assert_marked(&image, &mask, crease);
        let on_cube: Vec<bool> = image.pixels.iter().map(|p| p.surface.is_some()).collect();
        let faces = (0..mask.len()).filter(|&i| on_cube[i] && !mask[i]).count();
        let cube_pixels = on_cube.iter().filter(|&&c| c).count();
        assert!(
            faces * 2 > cube_pixels,
            "{faces} of {cube_pixels} cube pixels are unmarked"
        );
        assert!(
            !mask[centre_index(&image)],
            "the centre is inside the front face"
        );
    }

    #[test]
    fn cone_boundaries_are_edges() {
        // A spot from the camera onto a wall at depth 5: a lit disc some 13 pixels across.
        let wall = item(
            quad(3.0),
            DMat4::IDENTITY,
            Cull::Back,
            material(0.2, 0.8, 0.3, 1.0),
        );
        let light = spot(DVec3::new(0.0, 0.0, 5.0), DVec3::NEG_Z, 10.0, 0.0);
        let image = render(vec![wall], vec![light]);
        let mask = image.edge_mask();
        let state = |p: &ReferencePixel| p.surface.as_ref().map(|s| s.lights[0]);
        let marked = assert_marked(&image, &mask, |a, b| state(a) != state(b));
        let count = |wanted| {
            image
                .pixels
                .iter()
                .filter(|p| state(p) == Some(wanted))
                .count()
        };
        assert!(count(LightState::Lit) > 100 && count(LightState::OutsideCone) > 100);
        assert!(marked < 64 * 64 / 4, "only a ring is marked: {marked}");
        assert!(!mask[centre_index(&image)]);
    }

    #[test]
    fn material_boundaries_are_edges() {
        // One quad, its two triangles in two parts with two materials: the diagonal is an edge.
        let mut two_part = quad(1.0);
        two_part.parts = vec![
            MeshPart {
                first_index: 0,
                index_count: 3,
            },
            MeshPart {
                first_index: 3,
                index_count: 3,
            },
        ];
        let light = directional(DVec3::NEG_Z, 1.0);
        let mut s = scene(
            64,
            64,
            Vec::new(),
            vec![light],
            shading(ShadingModel::Lambert, 0.2, true),
        );
        s.meshes.push(two_part);
        s.materials = vec![material(0.2, 0.8, 0.0, 0.0), material(0.2, 0.4, 0.0, 0.0)];
        s.objects.push(crate::scene::Object {
            mesh: 0,
            transform: DMat4::IDENTITY,
            cull: Cull::Back,
            part_materials: vec![0, 1],
            ids: crate::scene::ObjectIds::single(0),
        });
        let image = render_reference(&s);
        let mask = image.edge_mask();
        let material = |p: &ReferencePixel| p.surface.as_ref().map(|s| s.material);
        assert_marked(&image, &mask, |a, b| material(a) != material(b));
        // Triangle 0 (vertices 0, 1, 2) is the lower right half.
        let lower_right = &image.pixels[40 * 64 + 40];
        assert_eq!(material(lower_right), Some(0));
        assert_eq!(lower_right.surface.as_ref().map(|s| s.triangle), Some(0));
        assert_eq!(material(&image.pixels[24 * 64 + 24]), Some(1));
        assert!(mask[centre_index(&image)], "the centre is on the diagonal");
    }

    #[test]
    fn reference_images_convert_to_rgba32f() {
        let image = render(Vec::new(), Vec::new());
        let rgba = image.to_rgba32f();
        assert_eq!(rgba.len(), 64 * 64 * 4);
        assert_eq!(rgba[..4], [0.1, 0.2, 0.3, 1.0]);
        assert!(image.edge_mask().iter().all(|&m| !m));
    }
}
