//! The ray-cast reference renderer: for every pixel centre, the eye ray against every triangle in
//! f64 (Möller–Trumbore), nearest accepted hit wins, shaded with [`shade`](super::shade) as the lit
//! pass would.
//!
//! It rasterises in spirit: each triangle visits only the pixels of its projected bounding box
//! (after clipping it to the near plane), and the image is split into row bands rendered on scoped
//! threads. Shading is deferred until every triangle has been tested, so each pixel is shaded once.

use std::ops::Range;
use std::thread;

use glam::DVec3;

use super::shading::shade_traced;
use super::triangles::{setup_triangles, Triangle};
use super::{eye_lights, EyeLight, ReferenceImage, ReferencePixel, Surface};
use crate::scene::{OutputFormat, Scene};

/// [`render_reference_as`] with the scene's own format (rgba8 when it names none).
pub fn render_reference(scene: &Scene) -> ReferenceImage {
    render_reference_as(scene, scene.image.format.unwrap_or(OutputFormat::Rgba8))
}

/// Renders `scene` in f64 as it will be written in `format`. The format matters only for per-vertex
/// shading, whose vertex colours are clamped to [0, 1] for the 8-bit formats, as on the GPU.
pub fn render_reference_as(scene: &Scene, format: OutputFormat) -> ReferenceImage {
    render_reference_at(scene, format, (0.0, 0.0))
}

/// [`render_reference_as`] with each pixel's ray moved `offset` pixels (x right, y down) from its
/// centre: the reference at one sample position of a multisampled pixel (Vulkan's standard 4x
/// sample 0, for example, is at (0.375, 0.125) from the pixel's corner: offset (-0.125, -0.375)).
pub fn render_reference_at(
    scene: &Scene,
    format: OutputFormat,
    (dx, dy): (f64, f64),
) -> ReferenceImage {
    let (width, height) = (scene.image.width, scene.image.height);
    let background = ReferencePixel {
        color: scene.image.background,
        surface: None,
    };
    let mut pixels = vec![background; width as usize * height as usize];
    if pixels.is_empty() {
        return ReferenceImage {
            width,
            height,
            pixels,
        };
    }
    let lights = eye_lights(scene);
    let triangles = setup_triangles(scene, &lights, format);
    let rays: Vec<DVec3> = (0..height)
        .flat_map(|y| (0..width).map(move |x| (x, y)))
        .map(|(x, y)| {
            let camera = &scene.camera;
            camera.eye_ray(f64::from(x) + dx, f64::from(y) + dy, width, height)
        })
        .collect();
    let frame = Frame {
        scene,
        lights: &lights,
        triangles: &triangles,
        rays: &rays,
    };
    let mut hits = vec![None; pixels.len()];
    in_bands(&mut hits, width as usize, |rows, out| {
        frame.cast_band(rows, out)
    });
    // Shading looks at neighbouring hits (for creases), so it starts once all are known.
    in_bands(&mut pixels, width as usize, |rows, out| {
        frame.shade_band(&hits, rows, out)
    });
    ReferenceImage {
        width,
        height,
        pixels,
    }
}

/// Runs `work` on bands of whole rows of `data` (row-major, `width` per row), one scoped thread
/// each.
fn in_bands<T: Send>(data: &mut [T], width: usize, work: impl Fn(Range<usize>, &mut [T]) + Sync) {
    let rows = data.len() / width;
    let threads = thread::available_parallelism().map_or(1, |n| n.get());
    let band_rows = rows.div_ceil(threads);
    let work = &work;
    thread::scope(|s| {
        let workers: Vec<_> = data
            .chunks_mut(band_rows * width)
            .enumerate()
            .map(|(band, chunk)| {
                let first = band * band_rows;
                s.spawn(move || work(first..first + chunk.len() / width, chunk))
            })
            .collect();
        for worker in workers {
            if let Err(panic) = worker.join() {
                std::panic::resume_unwind(panic);
            }
        }
    });
}

/// Everything the band workers share.
struct Frame<'a> {
    scene: &'a Scene,
    lights: &'a [EyeLight],
    triangles: &'a [Triangle],
    rays: &'a [DVec3],
}

/// Neighbouring pixels whose normals differ by more than this across a triangle edge are on a
/// crease.
const CREASE_DEGREES: f64 = 2.0;

/// The nearest accepted hit at one pixel: triangle index, depth, barycentrics.
#[derive(Clone, Copy)]
struct Hit {
    triangle: usize,
    depth: f64,
    u: f64,
    v: f64,
}

impl Frame<'_> {
    /// Casts the rays of `rows` against every triangle whose bounds reach them, keeping the nearest
    /// hit within [near, far] in `out` (those rows of the image).
    fn cast_band(&self, rows: Range<usize>, out: &mut [Option<Hit>]) {
        let width = self.scene.image.width as usize;
        let (near, far) = (self.scene.camera.near, self.scene.camera.far);
        // A host's projection clips where its depth leaves 0..=1 (an oblique near plane too).
        let planes = self.scene.camera.depth_planes();
        let accepted = |depth: f64, ray: DVec3| match &planes {
            None => depth >= near && far.is_none_or(|far| depth <= far),
            Some(planes) => {
                let point = (ray * (depth / -ray.z)).extend(1.0);
                planes.iter().all(|plane| plane.dot(point) >= 0.0)
            }
        };
        for (index, triangle) in self.triangles.iter().enumerate() {
            let [x0, y0, x1, y1] = triangle.bounds;
            for y in y0.max(rows.start)..=y1.min(rows.end - 1) {
                for x in x0..=x1 {
                    let ray = self.rays[y * width + x];
                    let Some((depth, u, v)) = triangle.intersect(ray) else {
                        continue;
                    };
                    if !accepted(depth, ray) {
                        continue;
                    }
                    let slot = &mut out[(y - rows.start) * width + x];
                    if slot.is_none_or(|best| depth < best.depth) {
                        *slot = Some(Hit {
                            triangle: index,
                            depth,
                            u,
                            v,
                        });
                    }
                }
            }
        }
    }

    /// Shades the `hits` (of the whole image) of `rows` into `out`; background pixels keep their
    /// colour.
    fn shade_band(&self, hits: &[Option<Hit>], rows: Range<usize>, out: &mut [ReferencePixel]) {
        let width = self.scene.image.width as usize;
        for (offset, pixel) in out.iter_mut().enumerate() {
            let index = rows.start * width + offset;
            if let Some(hit) = hits[index] {
                *pixel = self.shade_hit(hits, &hit, index);
            }
        }
    }

    /// Interpolates the triangle's attributes at the hit and shades, as `lit.frag` does.
    fn shade_hit(&self, hits: &[Option<Hit>], hit: &Hit, index: usize) -> ReferencePixel {
        let t = &self.triangles[hit.triangle];
        let (u, v) = (hit.u, hit.v);
        let w = [1.0 - u - v, u, v];
        let lerp = |a: &[DVec3; 3]| w[0] * a[0] + w[1] * a[1] + w[2] * a[2];
        let position = lerp(&t.v);
        let normal = t.shading_normal(u, v);
        let mut lights = Vec::new();
        let color = match &t.colors {
            Some(colors) => lerp(colors),
            None => shade_traced(
                position,
                normal,
                &self.scene.materials[t.material],
                self.lights,
                &self.scene.shading,
                |state| lights.push(state),
            ),
        };
        ReferencePixel {
            color,
            surface: Some(Surface {
                object: t.object,
                material: t.material,
                triangle: t.index,
                front: t.front,
                normal,
                position,
                uv: w[0] * t.uv[0] + w[1] * t.uv[1] + w[2] * t.uv[2],
                lights,
                crease: self.next_to_crease(hits, hit, normal, index),
            }),
        }
    }

    /// True when a neighbour (3x3) on another triangle of the same object has a normal more than
    /// [`CREASE_DEGREES`] away from where this triangle's interpolation, continued across the edge,
    /// would put it, and the other way round. On a smooth mesh the continued interpolation differs
    /// from the neighbour's only to second order, so curvature alone does not count as a crease.
    fn next_to_crease(&self, hits: &[Option<Hit>], hit: &Hit, normal: DVec3, index: usize) -> bool {
        let cos_crease = CREASE_DEGREES.to_radians().cos();
        let apart = |a: DVec3, b: DVec3| {
            let (a_zero, b_zero) = (a == DVec3::ZERO, b == DVec3::ZERO);
            a_zero != b_zero || (!a_zero && a.dot(b) < cos_crease)
        };
        // This triangle's normal continued to a ray, or `None` if parallel to it.
        let continued =
            |t: &Triangle, ray: DVec3| t.barycentrics(ray).map(|(_, u, v)| t.shading_normal(u, v));
        let t = &self.triangles[hit.triangle];
        let (width, height) = (
            self.scene.image.width as usize,
            self.scene.image.height as usize,
        );
        let (x, y) = (index % width, index / width);
        for ny in y.saturating_sub(1)..(y + 2).min(height) {
            for nx in x.saturating_sub(1)..(x + 2).min(width) {
                let there = ny * width + nx;
                let Some(other) = hits[there] else {
                    continue;
                };
                let o = &self.triangles[other.triangle];
                if other.triangle == hit.triangle || o.object != t.object {
                    continue;
                }
                let other_normal = o.shading_normal(other.u, other.v);
                let mine_there = continued(t, self.rays[there]);
                let theirs_here = continued(o, self.rays[index]);
                // Both ways, so that one triangle's noisy interpolation gradient alone is no
                // crease.
                if mine_there.is_none_or(|n| apart(n, other_normal))
                    && theirs_here.is_none_or(|n| apart(n, normal))
                {
                    return true;
                }
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use glam::{DMat4, DVec3};

    use super::*;
    use crate::reference::shade;
    use crate::reference::test_scenes::{directional, item, material, quad, scene, shading, Item};
    use crate::scene::{Cull, ShadingModel, ShadingRate};

    /// A 65x65 image: the centre pixel's ray is the optical axis exactly.
    const SIZE: u32 = 65;

    fn lit_scene(items: Vec<Item>) -> Scene {
        let light = directional(DVec3::NEG_Z, 1.0);
        let shading = shading(ShadingModel::BlinnPhong, 0.2, true);
        scene(SIZE, SIZE, items, vec![light], shading)
    }

    fn facing_quad(transform: DMat4, cull: Cull) -> Item {
        item(quad(1.0), transform, cull, material(0.2, 0.8, 0.5, 8.0))
    }

    fn centre(image: &ReferenceImage) -> &ReferencePixel {
        let (w, h) = (image.width as usize, image.height as usize);
        &image.pixels[h / 2 * w + w / 2]
    }

    fn surface(pixel: &ReferencePixel) -> &Surface {
        pixel.surface.as_ref().expect("a surface at this pixel")
    }

    fn assert_near(actual: DVec3, expected: DVec3, tolerance: f64) {
        let error = (actual - expected).abs().max_element();
        assert!(
            error <= tolerance,
            "{actual} != {expected} (error {error:e})"
        );
    }

    #[test]
    fn camera_facing_quad_gives_the_analytic_colour() {
        let image = render_reference(&lit_scene(vec![facing_quad(DMat4::IDENTITY, Cull::Back)]));
        // n = L = e = +Z at the centre: k_a c_a + k_d + k_s.
        let pixel = centre(&image);
        assert_near(pixel.color, DVec3::splat(0.04 + 0.8 + 0.5), 1e-12);
        let s = surface(pixel);
        assert!(s.front);
        assert_eq!((s.object, s.material), (0, 0));
        assert_near(s.normal, DVec3::Z, 1e-15);
        assert_near(s.position, DVec3::new(0.0, 0.0, -5.0), 1e-12);
        assert_eq!(s.lights, [crate::reference::LightState::Lit]);
        assert_eq!(
            image.pixels[0].color,
            DVec3::new(0.1, 0.2, 0.3),
            "background"
        );
    }

    #[test]
    fn coverage_matches_the_analytic_square_and_the_picture_is_upright() {
        // A quarter-size quad up and to the left of the axis, at depth 5.
        let transform = DMat4::from_translation(DVec3::new(-0.7, 0.5, 0.0));
        let items = vec![item(
            quad(0.25),
            transform,
            Cull::Back,
            material(0.2, 0.8, 0.0, 0.0),
        )];
        let s = lit_scene(items);
        let image = render_reference(&s);
        let mut covered = 0;
        for y in 0..SIZE {
            for x in 0..SIZE {
                let d = s.camera.eye_ray(f64::from(x), f64::from(y), SIZE, SIZE);
                let hit = d * (5.0 / -d.z);
                let (dx, dy) = ((hit.x + 0.7).abs() - 0.25, (hit.y - 0.5).abs() - 0.25);
                if dx.abs() < 1e-9 || dy.abs() < 1e-9 {
                    continue; // on the border: either answer is right
                }
                let inside = dx < 0.0 && dy < 0.0;
                let pixel = &image.pixels[(y * SIZE + x) as usize];
                assert_eq!(pixel.surface.is_some(), inside, "pixel ({x}, {y})");
                if inside {
                    covered += 1;
                    assert!(x < SIZE / 2 && y < SIZE / 2, "up and left: ({x}, {y})");
                }
            }
        }
        assert!(covered > 20, "{covered} pixels covered");
    }

    #[test]
    fn back_culling_respects_facing() {
        let away = DMat4::from_rotation_y(PI);
        let culled = render_reference(&lit_scene(vec![facing_quad(away, Cull::Back)]));
        assert!(centre(&culled).surface.is_none());

        // Drawn back faces are lit with the normal flipped toward the viewer.
        let drawn = render_reference(&lit_scene(vec![facing_quad(away, Cull::None)]));
        let s = surface(centre(&drawn));
        assert!(!s.front);
        assert_near(s.normal, DVec3::Z, 1e-15);
        assert_near(centre(&drawn).color, DVec3::splat(0.04 + 0.8 + 0.5), 1e-12);
    }

    #[test]
    fn nearest_hit_wins_whatever_the_order() {
        let far = item(
            quad(1.0),
            DMat4::IDENTITY,
            Cull::Back,
            material(1.0, 0.0, 0.0, 0.0),
        );
        let near_transform = DMat4::from_translation(DVec3::new(0.0, 0.0, 1.0));
        let near = || {
            item(
                quad(1.0),
                near_transform,
                Cull::Back,
                material(0.0, 0.5, 0.0, 0.0),
            )
        };
        let far = || {
            item(
                far.mesh.clone(),
                far.transform,
                far.cull,
                far.material.clone(),
            )
        };
        for (items, nearest) in [(vec![far(), near()], 1), (vec![near(), far()], 0)] {
            let image = render_reference(&lit_scene(items));
            let s = surface(centre(&image));
            assert_eq!(s.object, nearest);
            assert_near(s.position, DVec3::new(0.0, 0.0, -4.0), 1e-12);
            assert_near(centre(&image).color, DVec3::splat(0.5), 1e-12);
        }
    }

    #[test]
    fn mirrored_transforms_flip_the_winding_rule() {
        // Mirrored in x: the quad winds clockwise on screen but still faces the camera.
        let mirror_x = DMat4::from_scale(DVec3::new(-1.0, 1.0, 1.0));
        let image = render_reference(&lit_scene(vec![facing_quad(mirror_x, Cull::Back)]));
        let s = surface(centre(&image));
        assert!(s.front);
        assert_near(s.normal, DVec3::Z, 1e-15);

        // Mirrored and turned away: culled.
        let away = DMat4::from_rotation_y(PI) * mirror_x;
        let image = render_reference(&lit_scene(vec![facing_quad(away, Cull::Back)]));
        assert!(centre(&image).surface.is_none());

        // Mirrored through its own plane: the vertices stay, the outside turns away.
        let mirror_z = DMat4::from_scale(DVec3::new(1.0, 1.0, -1.0));
        let image = render_reference(&lit_scene(vec![facing_quad(mirror_z, Cull::Back)]));
        assert!(centre(&image).surface.is_none());
        let image = render_reference(&lit_scene(vec![facing_quad(mirror_z, Cull::None)]));
        let s = surface(centre(&image));
        assert!(!s.front);
        assert_near(s.normal, DVec3::Z, 1e-15);
    }

    #[test]
    fn hits_outside_near_and_far_are_rejected() {
        // The quad is at depth 5.
        let depth_range = |near: f64, far: Option<f64>| {
            let mut s = lit_scene(vec![facing_quad(DMat4::IDENTITY, Cull::Back)]);
            (s.camera.near, s.camera.far) = (near, far);
            render_reference(&s).pixels[(SIZE * SIZE / 2) as usize]
                .surface
                .is_some()
        };
        assert!(depth_range(0.1, None));
        assert!(depth_range(0.1, Some(5.1)));
        assert!(!depth_range(0.1, Some(4.9)));
        assert!(depth_range(4.9, Some(5.1)));
        assert!(!depth_range(5.1, None));
    }

    #[test]
    fn geometry_crossing_the_near_plane_is_clipped_not_dropped() {
        // A floor at y = -1 reaching from far ahead to behind the camera.
        let floor = DMat4::from_translation(DVec3::NEG_Y) * DMat4::from_rotation_x(-PI / 2.0);
        let items = vec![item(
            quad(20.0),
            floor,
            Cull::Back,
            material(0.2, 0.8, 0.0, 0.0),
        )];
        let s = lit_scene(items);
        let image = render_reference(&s);
        for x in [0, SIZE / 2, SIZE - 1] {
            let bottom = &image.pixels[((SIZE - 1) * SIZE + x) as usize];
            let d = s
                .camera
                .eye_ray(f64::from(x), f64::from(SIZE - 1), SIZE, SIZE);
            let s = surface(bottom);
            assert!(s.front);
            assert_near(s.position, d * (-1.0 / d.y), 1e-12);
            assert!(
                image.pixels[x as usize].surface.is_none(),
                "the sky is empty"
            );
        }
    }

    #[test]
    fn gouraud_clamps_vertex_colours_for_8bit_formats_only() {
        let mut s = lit_scene(vec![facing_quad(DMat4::IDENTITY, Cull::Back)]);
        s.shading.rate = ShadingRate::Vertex;
        s.lights[0].color = DVec3::splat(2.0);
        // 0.04 + 2 * (0.8 + 0.5) at the vertices (n.h = 1 there only nearly, for a local viewer).
        let clamped = render_reference(&s);
        assert_eq!(centre(&clamped).color, DVec3::ONE);
        assert!(surface(centre(&clamped)).lights.is_empty());
        let raw = render_reference_as(&s, OutputFormat::Rgba32f);
        assert!(
            centre(&raw).color.min_element() > 2.0,
            "{}",
            centre(&raw).color
        );
    }

    #[test]
    fn gouraud_interpolates_the_vertex_colours() {
        let mut s = lit_scene(vec![facing_quad(DMat4::IDENTITY, Cull::None)]);
        s.shading.rate = ShadingRate::Vertex;
        s.lights = vec![crate::reference::test_scenes::spot(
            DVec3::new(-1.0, -1.0, 1.0),
            DVec3::NEG_Z,
            180.0,
            0.0,
        )];
        let lights = eye_lights(&s);
        let m = &s.materials[0];
        // The centre lies on the diagonal from vertex 0 to vertex 2: the mean of their colours.
        let at = |p: DVec3, n: DVec3| shade(p, n, m, &lights, &s.shading).min(DVec3::ONE);
        let (v0, v2) = (DVec3::new(-1.0, -1.0, -5.0), DVec3::new(1.0, 1.0, -5.0));
        let expected = 0.5 * (at(v0, DVec3::Z) + at(v2, DVec3::Z));
        assert_near(centre(&render_reference(&s)).color, expected, 1e-12);

        // Turned away (rotating about the diagonal's perpendicular keeps the centre): the back
        // colour.
        s.objects[0].transform = DMat4::from_rotation_y(PI);
        let back = 0.5
            * (at(DVec3::new(1.0, -1.0, -5.0), DVec3::Z)
                + at(DVec3::new(-1.0, 1.0, -5.0), DVec3::Z));
        let image = render_reference(&s);
        assert!(!surface(centre(&image)).front);
        assert_near(centre(&image).color, back, 1e-12);
    }

    #[test]
    fn sphere_of_4k_triangles_at_256_pixels_is_smooth() {
        let sphere = crate::scene::Mesh::sphere();
        assert!(sphere.indices.len() / 3 >= 3968);
        let items = vec![item(
            sphere,
            DMat4::IDENTITY,
            Cull::Back,
            material(0.2, 0.8, 0.0, 0.0),
        )];
        let mut s = lit_scene(items);
        (s.image.width, s.image.height) = (256, 256);
        let start = std::time::Instant::now();
        let image = render_reference(&s);
        eprintln!("256x256 sphere: {:?}", start.elapsed());
        // Near the axis the smooth normal faces the viewer and the light: k_a c_a + k_d.
        let pixel = centre(&image);
        assert!(surface(pixel).normal.dot(DVec3::Z) > 0.9999);
        assert_near(pixel.color, DVec3::splat(0.84), 1e-3);
        let hits = image.pixels.iter().filter(|p| p.surface.is_some()).count();
        // Radius on screen: 256 / 2 / tan(22.5°) / sqrt(24) pixels (tangent cone of a unit sphere
        // at 5).
        let radius = 128.0 / (PI / 8.0).tan() / 24f64.sqrt();
        let disc = PI * radius * radius;
        assert!(
            (hits as f64 - disc).abs() < 0.02 * disc,
            "{hits} pixels, disc {disc}"
        );
    }

    #[test]
    fn a_hosts_matrices_of_the_camera_cast_the_same_image_and_an_oblique_plane_clips() {
        let transform = DMat4::from_translation(DVec3::new(-0.7, 0.5, 0.0));
        let items = vec![item(
            quad(0.5),
            transform,
            Cull::Back,
            material(0.2, 0.8, 0.3, 8.0),
        )];
        let s = lit_scene(items);
        let look_at = render_reference(&s);
        let mut hosted = s.clone();
        let camera = &s.camera;
        let projection = camera.projection(s.aspect());
        hosted.camera =
            crate::scene::Camera::from_matrices(camera.view(), projection, camera.depth);
        let image = render_reference(&hosted);
        for (a, b) in look_at.pixels.iter().zip(&image.pixels) {
            assert_eq!(a.surface.is_some(), b.surface.is_some());
            assert!((a.color - b.color).abs().max_element() < 1e-9);
        }
        // A near plane tilted so that it cuts the quad (at depth 5): left of x = -0.7 is clipped.
        // Reversed-Z: the near plane is depth 1, w - z_clip = -z - near >= 0. Subtracting c·x from
        // z_clip tilts it to c·x - z - near >= 0, through (-0.7, 0, -5) for this c.
        assert_eq!(
            (camera.depth, camera.far),
            (crate::scene::DepthMode::Reversed, None)
        );
        let mut oblique = projection;
        let c = (5.0 - camera.near) / 0.7;
        oblique.x_axis.z = -c;
        hosted.camera = crate::scene::Camera::from_matrices(camera.view(), oblique, camera.depth);
        let clipped = render_reference(&hosted);
        let mut kept = (0, 0);
        for y in 0..SIZE {
            for x in 0..SIZE {
                let d = s.camera.eye_ray(f64::from(x), f64::from(y), SIZE, SIZE);
                let hit = d * (5.0 / -d.z);
                if (hit.x + 0.7).abs() < 1e-3 {
                    continue;
                }
                let i = (y * SIZE + x) as usize;
                let covered = look_at.pixels[i].surface.is_some();
                let drawn = clipped.pixels[i].surface.is_some();
                assert_eq!(drawn, covered && hit.x > -0.7, "pixel ({x}, {y})");
                kept.0 += usize::from(covered);
                kept.1 += usize::from(drawn);
            }
        }
        assert!(kept.1 > 0 && kept.1 < kept.0, "{kept:?}");
    }
}
