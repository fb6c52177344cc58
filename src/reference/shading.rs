//! The contract's lighting equation in f64, statement for statement the same as
//! `shaders/include/lighting.glsl` (`illuminate`): the same early exits in the same order, the same
//! `power_gl`, the same zero-vector rules. A change to one is a change to both.

use glam::DVec3;

use super::EyeLight;
use crate::scene::{LightKind, Material, Shading, ShadingModel};
use crate::shading::safe_normalize;

/// Why one light did or did not contribute at a surface point: the first exit `illuminate` takes
/// for it. The colour is continuous while every light's state stays the same, so a change of state
/// between neighbouring pixels marks a shading discontinuity (see
/// [`super::ReferenceImage::edge_mask`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LightState {
    /// The normal is zero: only emission and ambient remain.
    NoNormal,
    /// The light sits on the surface point (d = 0): no direction.
    AtSurface,
    /// Outside the spot cone (t < cos cutoff).
    OutsideCone,
    /// L = -e: no halfway vector.
    NoHalfway,
    /// n.L <= 0: no diffuse and no specular.
    FacingAway,
    /// Diffuse and (model permitting) specular terms were added.
    Lit,
}

/// Evaluates the contract's equation at eye-space point `p` with normal `n` (unit, or zero: then
/// only emission + k_a * c_a remain). `lights` come from [`super::eye_lights`].
pub fn shade(
    p: DVec3,
    n: DVec3,
    material: &Material,
    lights: &[EyeLight],
    shading: &Shading,
) -> DVec3 {
    shade_traced(p, n, material, lights, shading, |_| {})
}

/// [`shade`], reporting each light's [`LightState`] to `record`, in light order, exactly once per
/// light.
pub(crate) fn shade_traced(
    p: DVec3,
    n: DVec3,
    m: &Material,
    lights: &[EyeLight],
    shading: &Shading,
    mut record: impl FnMut(LightState),
) -> DVec3 {
    let mut color = m.emission + m.ambient * shading.ambient;
    if n.dot(n) == 0.0 {
        lights.iter().for_each(|_| record(LightState::NoNormal));
        return color;
    }
    let e = if shading.local_viewer {
        safe_normalize(-p)
    } else {
        DVec3::Z
    };
    for light in lights {
        let to_light;
        let mut factor = 1.0;
        if light.kind == LightKind::Directional {
            to_light = -light.direction;
        } else {
            let v = light.position - p;
            let d = v.length();
            if d == 0.0 {
                record(LightState::AtSurface);
                continue;
            }
            to_light = v / d;
            let k = light.attenuation;
            factor = 1.0 / (k.x + k.y * d + k.z * d * d);
            if let Some(range) = light.range {
                factor *= range_window(d, range);
            }
            // A spot without a cone is a point light (eye_lights already uploads it as one).
            if let (LightKind::Spot, Some(cos_cutoff)) = (light.kind, light.cos_cutoff) {
                let t = (-to_light).dot(light.direction);
                if t < cos_cutoff {
                    record(LightState::OutsideCone);
                    continue;
                }
                factor *= power_gl(t, light.exponent);
                if let Some(cos_inner) = light.cos_inner {
                    factor *= smooth_cone(t, cos_cutoff, cos_inner);
                }
            }
        }
        let halfway = to_light + e;
        if halfway.dot(halfway) == 0.0 {
            record(LightState::NoHalfway);
            continue;
        }
        let n_dot_l = n.dot(to_light);
        if n_dot_l <= 0.0 {
            record(LightState::FacingAway);
            continue;
        }
        let mut term = m.diffuse * n_dot_l;
        match shading.model {
            ShadingModel::BlinnPhong => {
                let n_dot_h = n.dot(halfway.normalize()).max(0.0);
                term += m.specular * power_gl(n_dot_h, m.shininess);
            }
            ShadingModel::Phong => {
                let r = 2.0 * n_dot_l * n - to_light;
                term += m.specular * power_gl(r.dot(e).max(0.0), m.shininess);
            }
            ShadingModel::Lambert => {}
        }
        record(LightState::Lit);
        color += factor * light.color * term;
    }
    color
}

/// x^s with OpenGL's 0^0 = 1, and 0 for x <= 0 < s (the GLSL `power_gl`).
pub(crate) fn power_gl(x: f64, s: f64) -> f64 {
    if s == 0.0 {
        1.0
    } else if x > 0.0 {
        x.powf(s)
    } else {
        0.0
    }
}

/// KHR_lights_punctual's range window `clamp(1 - (d/R)^4, 0, 1)` (the GLSL `range_window`): 1 at
/// the light, exactly 0 from `d = R` on.
pub fn range_window(d: f64, range: f64) -> f64 {
    let q = d / range;
    let q2 = q * q;
    (1.0 - q2 * q2).clamp(0.0, 1.0)
}

/// The smooth cone's `a^2` with `a = clamp((t - cos_outer) / max(1e-3, cos_inner - cos_outer), 0, 1)`
/// (the GLSL `smooth_cone`): 0 at the outer cone, 1 from the inner cone inwards.
pub fn smooth_cone(t: f64, cos_outer: f64, cos_inner: f64) -> f64 {
    let a = ((t - cos_outer) / (cos_inner - cos_outer).max(1e-3)).clamp(0.0, 1.0);
    a * a
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;
    use crate::reference::eye_lights;
    use crate::reference::test_scenes::{material, scene, shading, spot};

    /// 0.2 * 0.2 from k_a * c_a in every test that keeps the defaults.
    const AMBIENT: f64 = 0.04;

    fn directional(direction: DVec3) -> EyeLight {
        EyeLight {
            kind: LightKind::Directional,
            color: DVec3::ONE,
            position: DVec3::ZERO,
            direction,
            attenuation: DVec3::X,
            cos_cutoff: None,
            exponent: 0.0,
            range: None,
            cos_inner: None,
        }
    }

    fn point(position: DVec3, attenuation: DVec3) -> EyeLight {
        EyeLight {
            kind: LightKind::Point,
            position,
            attenuation,
            ..directional(DVec3::NEG_Z)
        }
    }

    fn eye_spot(
        position: DVec3,
        direction: DVec3,
        cos_cutoff: Option<f64>,
        exponent: f64,
    ) -> EyeLight {
        EyeLight {
            kind: LightKind::Spot,
            position,
            direction,
            cos_cutoff,
            exponent,
            ..directional(DVec3::NEG_Z)
        }
    }

    fn blinn(local_viewer: bool) -> Shading {
        shading(ShadingModel::BlinnPhong, 0.2, local_viewer)
    }

    fn states(
        p: DVec3,
        n: DVec3,
        m: &Material,
        lights: &[EyeLight],
        s: &Shading,
    ) -> (DVec3, Vec<LightState>) {
        let mut states = Vec::new();
        let c = shade_traced(p, n, m, lights, s, |state| states.push(state));
        assert_eq!(c, shade(p, n, m, lights, s), "shade and shade_traced agree");
        (c, states)
    }

    fn assert_close(actual: DVec3, expected: f64) {
        assert!(
            (actual - DVec3::splat(expected)).abs().max_element() < 1e-12,
            "{actual} != {expected}"
        );
    }

    #[test]
    fn power_follows_opengl() {
        assert_eq!(power_gl(0.0, 0.0), 1.0);
        assert_eq!(power_gl(-0.5, 0.0), 1.0);
        assert_eq!(power_gl(0.0, 2.0), 0.0);
        assert_eq!(power_gl(-0.5, 3.0), 0.0);
        assert_eq!(power_gl(0.5, 2.0), 0.25);
    }

    #[test]
    fn zero_power_specular_counts_where_n_dot_h_is_zero_or_negative() {
        // L = (0.6, 0, 0.8); the viewer sits so that L + e is perpendicular to n (n.h = 0) or
        // leans away from it (n.h < 0), while n.L = 0.8 > 0.
        let light = [directional(DVec3::new(-0.6, 0.0, -0.8))];
        let m = material(0.2, 0.5, 0.25, 0.0);
        for p in [DVec3::new(-3.0, 0.0, 4.0), DVec3::new(-5.0, 0.0, 12.0)] {
            let (c, s) = states(p, DVec3::Z, &m, &light, &blinn(true));
            assert_eq!(s, [LightState::Lit]);
            assert_close(c, AMBIENT + 0.5 * 0.8 + 0.25);
        }
        // Phong with s = 0: max(R.e, 0)^0 = 1 too, R.e < 0 here.
        let c = shade(
            DVec3::new(-5.0, 0.0, 12.0),
            DVec3::Z,
            &m,
            &light,
            &shading(ShadingModel::Phong, 0.2, true),
        );
        assert_close(c, AMBIENT + 0.5 * 0.8 + 0.25);
        // A positive exponent removes it.
        let shiny = material(0.2, 0.5, 0.25, 10.0);
        let c = shade(
            DVec3::new(-3.0, 0.0, 4.0),
            DVec3::Z,
            &shiny,
            &light,
            &blinn(true),
        );
        assert_close(c, AMBIENT + 0.5 * 0.8);
    }

    #[test]
    fn grazing_light_gives_no_specular() {
        // n.L = 0 exactly: [n.L > 0] removes the 0^0 = 1 specular term.
        let light = [directional(DVec3::NEG_X)];
        let (c, s) = states(
            DVec3::NEG_Z,
            DVec3::Z,
            &material(0.2, 0.8, 1.0, 0.0),
            &light,
            &blinn(false),
        );
        assert_eq!(s, [LightState::FacingAway]);
        assert_close(c, AMBIENT);
    }

    #[test]
    fn light_behind_the_surface_gives_nothing_even_when_n_dot_h_is_positive() {
        // L = (0.6, 0, -0.8), e = (0, 0, 1): n.L < 0 but h = (0.6, 0, 0.2) leans toward n.
        let light = [directional(DVec3::new(-0.6, 0.0, 0.8))];
        let (c, s) = states(
            DVec3::NEG_Z,
            DVec3::Z,
            &material(0.2, 0.8, 1.0, 1.0),
            &light,
            &blinn(false),
        );
        assert_eq!(s, [LightState::FacingAway]);
        assert_close(c, AMBIENT);
    }

    #[test]
    fn light_opposite_the_viewer_gives_nothing() {
        // L = -e (no halfway vector); n.L = 1 would otherwise light it fully.
        let light = [directional(DVec3::Z)];
        let (c, s) = states(
            DVec3::new(0.0, 0.0, -2.0),
            DVec3::NEG_Z,
            &material(0.2, 0.8, 1.0, 0.0),
            &light,
            &blinn(true),
        );
        assert_eq!(s, [LightState::NoHalfway]);
        assert!(c.is_finite());
        assert_close(c, AMBIENT);
    }

    #[test]
    fn light_at_the_surface_point_gives_nothing() {
        let p = DVec3::new(1.0, 2.0, -3.0);
        let light = [point(p, DVec3::X)];
        let (c, s) = states(
            p,
            DVec3::Z,
            &material(0.2, 0.8, 1.0, 0.0),
            &light,
            &blinn(true),
        );
        assert_eq!(s, [LightState::AtSurface]);
        assert!(c.is_finite());
        assert_close(c, AMBIENT);
    }

    #[test]
    fn zero_normal_gives_emission_and_ambient() {
        let mut m = material(0.5, 0.8, 1.0, 0.0);
        m.emission = DVec3::new(0.1, 0.2, 0.3);
        let lights = [directional(DVec3::NEG_Z), point(DVec3::ZERO, DVec3::X)];
        let (c, s) = states(DVec3::NEG_Z, DVec3::ZERO, &m, &lights, &blinn(true));
        assert_eq!(s, [LightState::NoNormal; 2]);
        assert_eq!(c, DVec3::new(0.1, 0.2, 0.3) + 0.5 * 0.2);
    }

    #[test]
    fn spot_without_cone_is_a_point_light_whatever_the_exponent() {
        // World: camera at z = 5, light at the origin shining away from the camera, the surface
        // point between them, i.e. behind the light (t = -1). With cutoff 180 the spot factor is
        // still 1.
        let world = spot(DVec3::ZERO, DVec3::NEG_Z, 180.0, 128.0);
        let lights = eye_lights(&scene(1, 1, Vec::new(), vec![world], blinn(true)));
        assert_eq!(lights[0].kind, LightKind::Point);
        assert_eq!(lights[0].cos_cutoff, None);
        assert_eq!(lights[0].position, DVec3::new(0.0, 0.0, -5.0));
        let m = material(0.2, 0.8, 0.0, 0.0);
        let p = DVec3::new(0.0, 1.0, -3.0);
        let n = (lights[0].position - p).normalize();
        assert!(
            (p - lights[0].position)
                .normalize()
                .dot(lights[0].direction)
                < 0.0
        );
        assert_close(shade(p, n, &m, &lights, &blinn(true)), AMBIENT + 0.8);
        // A spot that reaches shade without a cone behaves the same.
        let raw = [eye_spot(
            lights[0].position,
            lights[0].direction,
            None,
            128.0,
        )];
        assert_close(shade(p, n, &m, &raw, &blinn(true)), AMBIENT + 0.8);
    }

    #[test]
    fn cone_of_90_degrees_includes_its_boundary() {
        let world = spot(DVec3::ZERO, DVec3::X, 90.0, 0.0);
        let lights = eye_lights(&scene(1, 1, Vec::new(), vec![world], blinn(true)));
        assert_eq!(lights[0].cos_cutoff, Some(0.0));
        // The point is straight below the light along -Z, the light shines along +X: t = 0 exactly.
        let p = DVec3::new(0.0, 0.0, -2.0);
        let m = material(0.2, 0.8, 0.0, 0.0);
        let at = |exponent| {
            let light = [eye_spot(DVec3::ZERO, DVec3::X, Some(0.0), exponent)];
            states(p, DVec3::Z, &m, &light, &blinn(true))
        };
        let (c, s) = at(0.0);
        assert_eq!(s, [LightState::Lit]);
        assert_close(c, AMBIENT + 0.8);
        let (c, s) = at(2.0);
        assert_eq!(s, [LightState::Lit]);
        assert_close(c, AMBIENT);
        // Just past the boundary the point is outside.
        let light = [eye_spot(
            DVec3::ZERO,
            DVec3::new(1.0, 0.0, 1e-9).normalize(),
            Some(0.0),
            0.0,
        )];
        let (c, s) = states(p, DVec3::Z, &m, &light, &blinn(true));
        assert_eq!(s, [LightState::OutsideCone]);
        assert_close(c, AMBIENT);
    }

    #[test]
    fn the_range_window_multiplies_the_attenuation_and_cuts_off_at_the_range() {
        // Inverse-square point light 2 away, range 4: window 1 - (1/2)^4 = 15/16.
        let mut light = point(DVec3::ZERO, DVec3::Z);
        light.range = Some(4.0);
        let m = material(0.2, 1.0, 0.0, 0.0);
        let at = |light: &EyeLight, z: f64| {
            shade(
                DVec3::new(0.0, 0.0, z),
                DVec3::Z,
                &m,
                std::slice::from_ref(light),
                &blinn(true),
            )
        };
        assert_close(at(&light, -2.0), AMBIENT + 0.25 * 15.0 / 16.0);
        // At and beyond the range: exactly nothing.
        let ambient_only = DVec3::splat(0.2 * 0.2);
        assert_eq!(at(&light, -4.0), ambient_only);
        assert_eq!(at(&light, -7.5), ambient_only);
        assert_eq!(range_window(4.0, 4.0), 0.0);
        assert_eq!(range_window(0.0, 4.0), 1.0);
        // Unbounded: the factor alone.
        light.range = None;
        assert_close(at(&light, -2.0), AMBIENT + 0.25);
    }

    #[test]
    fn the_smooth_cone_ramps_as_a_squared_from_outer_to_inner() {
        // A spot at the origin shining down -Z; the point sits at angle theta off its axis, lit
        // head-on (n = L) so that n.L = 1.
        let (outer, inner) = (30f64.to_radians().cos(), 20f64.to_radians().cos());
        let m = material(0.0, 1.0, 0.0, 0.0);
        let at = |theta_deg: f64, exponent: f64, cos_inner: Option<f64>| {
            let theta = theta_deg.to_radians();
            let p = DVec3::new(theta.sin(), 0.0, -theta.cos());
            let mut light = eye_spot(DVec3::ZERO, DVec3::NEG_Z, Some(outer), exponent);
            light.cos_inner = cos_inner;
            shade(p, -p, &m, &[light], &blinn(true)).x
        };
        // Inside the inner cone: 1; between: a^2; at the outer edge: 0.
        assert!((at(10.0, 0.0, Some(inner)) - 1.0).abs() < 1e-12);
        let t = 25f64.to_radians().cos();
        let a = (t - outer) / (inner - outer);
        assert!((at(25.0, 0.0, Some(inner)) - a * a).abs() < 1e-12);
        assert!(at(29.999, 0.0, Some(inner)) < 1e-6);
        // It combines multiplicatively with the exponent.
        assert!((at(25.0, 3.0, Some(inner)) - a * a * t.powi(3)).abs() < 1e-12);
        // Without an inner cutoff the edge is hard.
        assert!((at(29.9, 0.0, None) - 1.0).abs() < 1e-12);
        // A cone of (almost) no width: the 1e-3 floor keeps the ramp finite.
        assert!((smooth_cone(outer + 1e-4, outer, outer) - 0.01).abs() < 1e-9);
        assert_eq!(smooth_cone(outer + 1.0, outer, outer), 1.0);
    }

    #[test]
    fn quadratic_attenuation_at_distance_two_is_a_quarter() {
        let light = [point(DVec3::ZERO, DVec3::Z)];
        let c = shade(
            DVec3::new(0.0, 0.0, -2.0),
            DVec3::Z,
            &material(0.2, 1.0, 0.0, 0.0),
            &light,
            &blinn(true),
        );
        assert_close(c, AMBIENT + 0.25);
    }

    #[test]
    fn phong_and_blinn_phong_differ_as_computed_by_hand() {
        // Infinite viewer e = (0,0,1), L = (0.6, 0, 0.8), n = Z, s = 10.
        // Blinn-Phong: n.h = 1.8 / sqrt(3.6), squared 0.9, so (n.h)^10 = 0.9^5 = 0.59049.
        // Phong: R = (-0.6, 0, 0.8), R.e = 0.8, 0.8^10 = 0.1073741824.
        let light = [directional(DVec3::new(-0.6, 0.0, -0.8))];
        let m = material(0.0, 0.0, 1.0, 10.0);
        let at = |model| {
            shade(
                DVec3::NEG_Z,
                DVec3::Z,
                &m,
                &light,
                &shading(model, 0.2, false),
            )
        };
        assert_close(at(ShadingModel::BlinnPhong), 0.59049);
        assert_close(at(ShadingModel::Phong), 0.1073741824);
        assert_close(at(ShadingModel::Lambert), 0.0);
    }

    #[test]
    fn local_and_infinite_viewers_differ_as_computed_by_hand() {
        // At p = (3, 0, -4) a local viewer sees e = (-0.6, 0, 0.8): h = (0, 0, 1.6), n.h = 1.
        let light = [directional(DVec3::new(-0.6, 0.0, -0.8))];
        let m = material(0.0, 0.0, 1.0, 10.0);
        let p = DVec3::new(3.0, 0.0, -4.0);
        assert_close(shade(p, DVec3::Z, &m, &light, &blinn(true)), 1.0);
        assert_close(shade(p, DVec3::Z, &m, &light, &blinn(false)), 0.59049);
    }

    #[test]
    fn lights_add_up_with_colour_and_attenuation() {
        let mut red = point(DVec3::ZERO, DVec3::new(1.0, 1.0, 0.0));
        red.color = DVec3::new(1.0, 0.0, 0.0);
        let mut blue = directional(DVec3::NEG_Z);
        blue.color = DVec3::new(0.0, 0.0, 2.0);
        let c = shade(
            DVec3::new(0.0, 0.0, -3.0),
            DVec3::Z,
            &material(0.0, 0.5, 0.0, 0.0),
            &[red, blue],
            &blinn(true),
        );
        assert!(
            (c - DVec3::new(0.5 / 4.0, 0.0, 1.0)).abs().max_element() < 1e-12,
            "{c}"
        );
    }

    #[test]
    fn eye_lights_follow_the_camera() {
        let mut s = scene(1, 1, Vec::new(), Vec::new(), blinn(true));
        s.camera.eye = DVec3::new(5.0, 0.0, 0.0);
        s.lights = vec![spot(DVec3::new(1.0, 2.0, 0.0), DVec3::NEG_X, 30.0, 2.0)];
        let light = &eye_lights(&s)[0];
        assert_eq!(light.kind, LightKind::Spot);
        assert!((light.position - DVec3::new(0.0, 2.0, -4.0)).length() < 1e-12);
        assert!((light.direction - DVec3::NEG_Z).length() < 1e-12);
        assert_eq!(light.cos_cutoff, Some(30f64.to_radians().cos()));
    }
}
