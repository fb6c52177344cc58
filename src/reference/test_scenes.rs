//! Scenes built in Rust for the reference's tests: a quad (the sphere and cube are the built-in
//! `Mesh`es) and a default camera at (0, 0, 5) looking at the origin, so that world z = 0 is eye
//! z = -5.

use std::path::PathBuf;

use glam::{DMat4, DVec3};

use crate::scene::{
    Camera, Cull, DepthMode, ImageSettings, Light, LightKind, Material, Mesh, Object, Scene,
    Shading, ShadingModel, ShadingRate,
};

/// A square in the z = 0 plane, x and y in [-half, half], normal +Z, counter-clockwise seen from
/// +Z.
pub fn quad(half: f32) -> Mesh {
    let h = half;
    Mesh::builtin(
        "quad",
        vec![[-h, -h, 0.0], [h, -h, 0.0], [h, h, 0.0], [-h, h, 0.0]],
        vec![[0.0, 0.0, 1.0]; 4],
        vec![0, 1, 2, 0, 2, 3],
        false,
    )
}

pub fn material(ambient: f64, diffuse: f64, specular: f64, shininess: f64) -> Material {
    Material {
        name: "test".to_string(),
        ambient: DVec3::splat(ambient),
        diffuse: DVec3::splat(diffuse),
        specular: DVec3::splat(specular),
        shininess,
        emission: DVec3::ZERO,
        surface: crate::scene::SurfaceMaterial::default(),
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
    Light::directional(direction.normalize(), DVec3::splat(color))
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
        range: None,
        inner_cutoff_deg: None,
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
            outputs: crate::scene::Outputs::default(),
        },
        camera: Camera {
            eye: DVec3::new(0.0, 0.0, 5.0),
            target: DVec3::ZERO,
            up: DVec3::Y,
            fov_y_deg: 45.0,
            near: 0.1,
            far: None,
            depth: DepthMode::Reversed,
            depth_explicit: false,
            matrices: None,
        },
        shading,
        culling: crate::scene::Culling::default(),
        materials: Vec::new(),
        meshes: Vec::new(),
        images: Vec::new(),
        objects: Vec::new(),
        lights,
        warnings: Vec::new(),
    };
    for (index, item) in items.into_iter().enumerate() {
        scene.meshes.push(item.mesh);
        scene.materials.push(item.material);
        scene.objects.push(Object {
            mesh: index,
            transform: item.transform,
            cull: item.cull,
            part_materials: vec![index],
            ids: crate::scene::ObjectIds::single(index),
        });
    }
    scene
}
