//! Scenes built in Rust for the reference's tests: simple meshes (quad, cube, UV sphere) and a
//! default camera at (0, 0, 5) looking at the origin, so that world z = 0 is eye z = -5.

use std::f64::consts::PI;
use std::path::PathBuf;

use glam::{DMat4, DVec3};

use crate::scene::{
    Camera, Cull, DepthMode, ImageSettings, Light, LightKind, Material, Mesh, MeshPart, Object,
    Scene, Shading, ShadingModel, ShadingRate,
};

/// A square in the z = 0 plane, x and y in [-half, half], normal +Z, counter-clockwise seen from
/// +Z.
pub fn quad(half: f32) -> Mesh {
    let h = half;
    mesh(
        "quad",
        vec![[-h, -h, 0.0], [h, -h, 0.0], [h, h, 0.0], [-h, h, 0.0]],
        vec![[0.0, 0.0, 1.0]; 4],
        vec![0, 1, 2, 0, 2, 3],
        false,
    )
}

/// The unit cube (edge 2, centre 0), flat face normals, counter-clockwise seen from outside.
pub fn cube() -> Mesh {
    let axes = [
        (DVec3::X, DVec3::Y, DVec3::Z),
        (DVec3::NEG_X, DVec3::Z, DVec3::Y),
        (DVec3::Y, DVec3::Z, DVec3::X),
        (DVec3::NEG_Y, DVec3::X, DVec3::Z),
        (DVec3::Z, DVec3::X, DVec3::Y),
        (DVec3::NEG_Z, DVec3::Y, DVec3::X),
    ];
    let (mut positions, mut normals, mut indices) = (Vec::new(), Vec::new(), Vec::new());
    for (n, u, v) in axes {
        debug_assert_eq!(u.cross(v), n);
        let base = positions.len() as u32;
        for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            positions.push((n + su * u + sv * v).as_vec3().to_array());
            normals.push(n.as_vec3().to_array());
        }
        indices.extend([0, 1, 2, 0, 2, 3].map(|i| base + i));
    }
    mesh("cube", positions, normals, indices, true)
}

/// A UV sphere of radius 1 with smooth normals: `stacks` rings from +Y to -Y, `slices` segments.
pub fn uv_sphere(stacks: u32, slices: u32) -> Mesh {
    let (mut positions, mut normals, mut indices) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..=stacks {
        let phi = PI * f64::from(i) / f64::from(stacks);
        for j in 0..=slices {
            let theta = 2.0 * PI * f64::from(j) / f64::from(slices);
            let p = DVec3::new(phi.sin() * theta.sin(), phi.cos(), phi.sin() * theta.cos());
            positions.push(p.as_vec3().to_array());
            normals.push(p.as_vec3().to_array());
        }
    }
    let at = |i: u32, j: u32| i * (slices + 1) + j;
    for i in 0..stacks {
        for j in 0..slices {
            let (tl, bl, br, tr) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            if i + 1 < stacks {
                indices.extend([tl, bl, br]);
            }
            if i > 0 {
                indices.extend([tl, br, tr]);
            }
        }
    }
    mesh("sphere", positions, normals, indices, true)
}

fn mesh(
    name: &str,
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    indices: Vec<u32>,
    closed: bool,
) -> Mesh {
    let index_count = indices.len() as u32;
    Mesh {
        name: name.to_string(),
        positions,
        normals,
        indices,
        parts: vec![MeshPart {
            first_index: 0,
            index_count,
        }],
        closed,
    }
}

pub fn material(ambient: f64, diffuse: f64, specular: f64, shininess: f64) -> Material {
    Material {
        name: "test".to_string(),
        ambient: DVec3::splat(ambient),
        diffuse: DVec3::splat(diffuse),
        specular: DVec3::splat(specular),
        shininess,
        emission: DVec3::ZERO,
    }
}

pub fn shading(model: ShadingModel, ambient: f64, local_viewer: bool) -> Shading {
    Shading {
        model,
        rate: ShadingRate::Fragment,
        ambient: DVec3::splat(ambient),
        local_viewer,
    }
}

pub fn directional(direction: DVec3, color: f64) -> Light {
    Light {
        kind: LightKind::Directional,
        color: DVec3::splat(color),
        direction: direction.normalize(),
        position: DVec3::ZERO,
        attenuation: DVec3::X,
        cutoff_deg: 180.0,
        exponent: 0.0,
    }
}

pub fn spot(position: DVec3, direction: DVec3, cutoff_deg: f64, exponent: f64) -> Light {
    Light {
        kind: LightKind::Spot,
        color: DVec3::ONE,
        direction: direction.normalize(),
        position,
        attenuation: DVec3::X,
        cutoff_deg,
        exponent,
    }
}

/// One object of the scene under construction: its mesh, model matrix, culling and material.
pub struct Item {
    pub mesh: Mesh,
    pub transform: DMat4,
    pub cull: Cull,
    pub material: Material,
}

pub fn item(mesh: Mesh, transform: DMat4, cull: Cull, material: Material) -> Item {
    Item {
        mesh,
        transform,
        cull,
        material,
    }
}

/// A `width` x `height` scene with the default camera, each item its own mesh and material.
pub fn scene(
    width: u32,
    height: u32,
    items: Vec<Item>,
    lights: Vec<Light>,
    shading: Shading,
) -> Scene {
    let mut scene = Scene {
        source: PathBuf::from("test.toml"),
        image: ImageSettings {
            width,
            height,
            format: None,
            samples: 1,
            background: DVec3::new(0.1, 0.2, 0.3),
        },
        camera: Camera {
            eye: DVec3::new(0.0, 0.0, 5.0),
            target: DVec3::ZERO,
            up: DVec3::Y,
            fov_y_deg: 45.0,
            near: 0.1,
            far: None,
            depth: DepthMode::Reversed,
        },
        shading,
        materials: Vec::new(),
        meshes: Vec::new(),
        objects: Vec::new(),
        lights,
    };
    for (index, item) in items.into_iter().enumerate() {
        scene.meshes.push(item.mesh);
        scene.materials.push(item.material);
        scene.objects.push(Object {
            mesh: index,
            transform: item.transform,
            cull: item.cull,
            part_materials: vec![index],
        });
    }
    scene
}
