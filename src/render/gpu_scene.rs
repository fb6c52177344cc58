//! A scene's GPU data: one vertex and index buffer per mesh (shared through `Arc`, and cached by
//! content in [`MeshCache`] so a batch uploads a mesh once), the frame and material uniform blocks,
//! the light storage buffer (sized to the scene, sorted by type), and the descriptor set that binds
//! them. Written from the host before the submission that reads it; kept
//! alive by its owner until that submission's fence has signalled.

use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use ash::vk;
use glam::DMat4;

use super::instances::pack_instances;
use super::lit_pass::BINDINGS;
use super::lit_pass::{LitLayout, SurfaceVertex, Vertex};
use super::mesh_order::TriangleOrder;
use super::textures::{SceneTextures, TextureCache};
use super::uniforms::{pack_frame, pack_lights, pack_material, MaterialStd140, MAX_MATERIALS};
use crate::gpu::buffer::{Buffer, BufferDesc};
use crate::gpu::descriptors::{Descriptor, DescriptorSet};
use crate::gpu::device::Device;
use crate::gpu::staged::{StagedUploads, StaticMemory};
use crate::scene::{Mesh, Scene};
use crate::shading::eye_lights;
use crate::Result;

pub(crate) struct GpuMesh {
    pub(crate) vertices: Buffer,
    /// The second vertex stream of a textured scene's meshes (binding 1).
    pub(crate) surface: Option<Buffer>,
    pub(crate) indices: Buffer,
}

/// `mesh`'s surface attributes as binding 1's records, each attribute's neutral value where the
/// mesh has none (UV 0, white, a zero tangent).
fn surface_vertices(mesh: &Mesh) -> Vec<SurfaceVertex> {
    let a = &mesh.attributes;
    (0..mesh.positions.len())
        .map(|i| {
            let uv = |set: usize| a.uv[set].as_ref().and_then(|v| v.get(i)).copied();
            SurfaceVertex {
                uv0: uv(0).unwrap_or([0.0; 2]),
                uv1: uv(1).unwrap_or([0.0; 2]),
                color: a
                    .colors
                    .as_ref()
                    .and_then(|c| c.get(i))
                    .copied()
                    .unwrap_or([1.0; 4]),
                tangent: a
                    .tangents
                    .as_ref()
                    .and_then(|t| t.get(i))
                    .copied()
                    .unwrap_or([0.0; 4]),
            }
        })
        .collect()
}

impl GpuMesh {
    /// The mesh's buffers, in host-visible memory written in place, or with `staged` in
    /// device-local memory through a staging copy (waited for before this returns). Returns the
    /// bytes staged.
    pub(crate) fn new(
        device: &Arc<Device>,
        mesh: &Mesh,
        order: TriangleOrder,
        model_view: Option<&DMat4>,
        (textured, staged): (bool, bool),
    ) -> Result<(GpuMesh, u64)> {
        let vertices: Vec<Vertex> = mesh
            .positions
            .iter()
            .zip(&mesh.normals)
            .map(|(&position, &normal)| Vertex { position, normal })
            .collect();
        let records = textured.then(|| surface_vertices(mesh));
        let indices = super::mesh_order::ordered_indices(mesh, order, model_view);
        let streams: [(String, vk::BufferUsageFlags, Option<&[u8]>); 3] = [
            (
                format!("{} vertices", mesh.name),
                vk::BufferUsageFlags::VERTEX_BUFFER,
                Some(bytemuck::cast_slice(&vertices)),
            ),
            (
                format!("{} surface attributes", mesh.name),
                vk::BufferUsageFlags::VERTEX_BUFFER,
                records.as_deref().map(bytemuck::cast_slice),
            ),
            (
                format!("{} indices", mesh.name),
                vk::BufferUsageFlags::INDEX_BUFFER,
                Some(bytemuck::cast_slice(&indices)),
            ),
        ];
        let total = streams
            .iter()
            .flat_map(|s| s.2)
            .map(|b| b.len() as u64)
            .sum();
        let mut uploads = staged
            .then(|| StagedUploads::new(device, total))
            .transpose()?;
        let mut buffers = Vec::new();
        for (name, usage, bytes) in streams {
            let Some(bytes) = bytes else {
                buffers.push(None);
                continue;
            };
            let buffer = match &mut uploads {
                Some(uploads) => uploads.buffer(&name, usage, bytes)?,
                None => {
                    let size = bytes.len() as u64;
                    let mut buffer = Buffer::new(device, &BufferDesc::upload(&name, size, usage))?;
                    buffer.write(bytes)?;
                    buffer
                }
            };
            buffers.push(Some(buffer));
        }
        let staged_bytes = uploads.map(StagedUploads::finish).transpose()?.unwrap_or(0);
        let mut buffers = buffers.into_iter();
        let mut next = || buffers.next().flatten();
        let (vertices, surface, indices) = (next(), next(), next());
        Ok((
            GpuMesh {
                vertices: vertices.ok_or(crate::Error::Internal("a mesh has vertices"))?,
                surface,
                indices: indices.ok_or(crate::Error::Internal("a mesh has indices"))?,
            },
            staged_bytes,
        ))
    }
}

/// A cached mesh's identity: name, vertex and index counts, a hash of the data (the surface
/// attributes included), the triangle order, (for a view-dependent order) a hash of the
/// model-view, and whether it carries the surface stream.
type MeshKey = (
    String,
    usize,
    usize,
    u64,
    TriangleOrder,
    u64,
    bool,
    StaticMemory,
);

/// GPU meshes by content (name, sizes and a hash of the data) and triangle order, kept while some
/// frame may use them.
#[derive(Default)]
pub(crate) struct MeshCache {
    meshes: HashMap<MeshKey, Arc<GpuMesh>>,
    /// The order new uploads get (`Renderer::set_triangle_order`).
    pub(crate) order: TriangleOrder,
    /// Where new uploads go (`Renderer::set_static_memory`).
    pub(crate) placement: StaticMemory,
    /// Bytes uploaded to device-local memory through a staging copy so far.
    pub(crate) staged_bytes: u64,
}

/// The part of a mesh's cache key that a view-dependent order adds: the model-view's bits.
fn view_key(order: TriangleOrder, model_view: Option<&DMat4>) -> u64 {
    match (order, model_view) {
        (TriangleOrder::FrontToBack, Some(m)) => {
            let mut hasher = std::collections::hash_map::DefaultHasher::new();
            m.to_cols_array().map(f64::to_bits).hash(&mut hasher);
            hasher.finish()
        }
        _ => 0,
    }
}

/// Past this many cached meshes, those no frame holds any more are dropped, so a long batch of
/// different meshes does not grow memory.
const MESH_CACHE_LIMIT: usize = 32;

impl MeshCache {
    /// The GPU copy of `mesh` in the cache's order; `model_view` (the first object using the mesh)
    /// matters only for [`TriangleOrder::FrontToBack`].
    pub(crate) fn get(
        &mut self,
        device: &Arc<Device>,
        mesh: &Mesh,
        model_view: Option<&DMat4>,
        textured: bool,
    ) -> Result<Arc<GpuMesh>> {
        let mut hasher = std::collections::hash_map::DefaultHasher::new();
        bytemuck::cast_slice::<_, u8>(&mesh.positions).hash(&mut hasher);
        bytemuck::cast_slice::<_, u8>(&mesh.normals).hash(&mut hasher);
        mesh.indices.hash(&mut hasher);
        if textured {
            bytemuck::cast_slice::<_, u8>(&surface_vertices(mesh)).hash(&mut hasher);
        }
        let key = (
            mesh.name.clone(),
            mesh.positions.len(),
            mesh.indices.len(),
            hasher.finish(),
            self.order,
            view_key(self.order, model_view),
            textured,
            self.placement,
        );
        if let Some(cached) = self.meshes.get(&key) {
            return Ok(Arc::clone(cached));
        }
        if self.meshes.len() >= MESH_CACHE_LIMIT {
            self.meshes.retain(|_, m| Arc::strong_count(m) > 1);
        }
        let staged = match self.placement {
            StaticMemory::HostVisible => false,
            StaticMemory::DeviceLocal => true,
            StaticMemory::Auto => !device.info.unified_memory && device.queue().is_ok(),
        };
        let (mesh, bytes) = GpuMesh::new(device, mesh, self.order, model_view, (textured, staged))?;
        self.staged_bytes += bytes;
        let uploaded = Arc::new(mesh);
        self.meshes.insert(key, Arc::clone(&uploaded));
        Ok(uploaded)
    }
}

/// The light buffer is `LightBuffer` (a storage buffer) for every lit pipeline and, through an
/// `R32G32B32A32_SFLOAT` view, `light_texels` for the culled frame's lit pass (`super::tiled`).
const LIGHT_USAGE: vk::BufferUsageFlags = vk::BufferUsageFlags::from_raw(
    vk::BufferUsageFlags::STORAGE_BUFFER.as_raw()
        | vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER.as_raw(),
);

/// A light buffer as the objects that view it know it: its handle, and an identity that no
/// later buffer has. Handle values are not identities: a freed buffer's value can come back.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LightBuffer {
    pub(crate) raw: vk::Buffer,
    pub(crate) id: LightBufferId,
}

/// Unique within the process, for every light buffer ever made.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct LightBufferId(u64);

impl LightBufferId {
    fn next() -> LightBufferId {
        static NEXT: AtomicU64 = AtomicU64::new(0);
        LightBufferId(NEXT.fetch_add(1, Ordering::Relaxed))
    }
}

pub(crate) struct GpuScene {
    pub(crate) meshes: Vec<Arc<GpuMesh>>,
    /// A textured scene's material sets and what they bind, shared by a live scene's slots: held
    /// here so that they live as long as the sets are bound.
    _textures: Option<Arc<SceneTextures>>,
    /// Every material's set (empty for an untextured scene), by material index.
    material_sets: Vec<vk::DescriptorSet>,
    /// An instanced scene's per-object transforms (binding 2, `super::instances`).
    instances: Option<Buffer>,
    // The set (with its pool) goes before the buffers it points at.
    set: DescriptorSet,
    frame: Buffer,
    lights: Buffer,
    lights_id: LightBufferId,
    materials: Buffer,
}

impl GpuScene {
    /// `meshes` holds the GPU copy of each of `scene.meshes`, in order; `textures` a textured
    /// scene's material sets ([`GpuScene::textures`]).
    pub(crate) fn new(
        device: &Arc<Device>,
        layout: &LitLayout,
        scene: &Scene,
        meshes: Vec<Arc<GpuMesh>>,
        textures: Option<Arc<SceneTextures>>,
    ) -> Result<GpuScene> {
        let uniform = vk::BufferUsageFlags::UNIFORM_BUFFER;
        let frame_data = [pack_frame(scene)];
        let mut frame = Buffer::new(
            device,
            &BufferDesc::upload("frame block", size_of_val(&frame_data) as u64, uniform),
        )?;
        frame.write(&frame_data)?;

        let light_data = pack_lights(&eye_lights(scene));
        let mut lights = Buffer::new(
            device,
            &BufferDesc::upload(
                "light buffer",
                size_of_val(light_data.as_slice()) as u64,
                LIGHT_USAGE,
            ),
        )?;
        lights.write(&light_data)?;

        // Full-size array: the shader declares MAX_MATERIALS elements.
        let mut material_data = vec![MaterialStd140::default(); MAX_MATERIALS];
        for (slot, material) in material_data.iter_mut().zip(&scene.materials) {
            *slot = pack_material(material);
        }
        let mut materials = Buffer::new(
            device,
            &BufferDesc::upload(
                "material block",
                size_of_val(material_data.as_slice()) as u64,
                uniform,
            ),
        )?;
        materials.write(&material_data)?;

        let set = DescriptorSet::new(
            device,
            layout.set_layout.raw(),
            &BINDINGS,
            "lit descriptor set",
        )?;
        // SAFETY: the set is new, so no command buffer uses it; the buffers are live.
        unsafe { set.write(device, &set_contents(&frame, &lights, &materials)) };

        let material_sets = textures
            .as_deref()
            .map_or_else(Vec::new, SceneTextures::sets);
        let instances = if super::plan::instanced(scene) {
            let data = pack_instances(scene);
            let mut buffer = Buffer::new(
                device,
                &BufferDesc::upload(
                    "instance transforms",
                    size_of_val(data.as_slice()) as u64,
                    vk::BufferUsageFlags::VERTEX_BUFFER,
                ),
            )?;
            buffer.write(&data)?;
            Some(buffer)
        } else {
            None
        };
        Ok(GpuScene {
            meshes,
            _textures: textures,
            material_sets,
            instances,
            set,
            frame,
            lights,
            lights_id: LightBufferId::next(),
            materials,
        })
    }

    /// The light buffer: the scene's lights packed by [`pack_lights`].
    pub(crate) fn light_buffer(&self) -> LightBuffer {
        LightBuffer {
            raw: self.lights.raw(),
            id: self.lights_id,
        }
    }

    /// The set that binds the frame, light and material buffers (set 0 of every lit pipeline).
    pub(crate) fn set(&self) -> vk::DescriptorSet {
        self.set.raw()
    }

    /// The material sets of `scene` where it is drawn textured ([`SurfaceFeatures::of_scene`]),
    /// its maps uploaded through `cache`; `None` for an untextured scene.
    ///
    /// [`SurfaceFeatures::of_scene`]: super::surface::SurfaceFeatures::of_scene
    pub(crate) fn textures(
        device: &Arc<Device>,
        layout: &LitLayout,
        scene: &Scene,
        cache: &mut TextureCache,
    ) -> Result<Option<Arc<SceneTextures>>> {
        if !super::surface::SurfaceFeatures::of_scene(scene).textured {
            return Ok(None);
        }
        let textures = SceneTextures::new(device, layout.material_set_layout.raw(), scene, cache)?;
        Ok(Some(Arc::new(textures)))
    }

    /// An instanced scene's per-object transforms (binding 2).
    pub(crate) fn instance_buffer(&self) -> Option<vk::Buffer> {
        self.instances.as_ref().map(Buffer::raw)
    }

    /// A textured scene's material sets by material index; empty for an untextured one.
    pub(crate) fn material_sets(&self) -> &[vk::DescriptorSet] {
        &self.material_sets
    }

    /// Rewrites the uniform blocks from `scene` (same meshes; at most `MAX_LIGHTS` lights and
    /// `MAX_MATERIALS` materials, as validated). Only the used entries are written: the shader reads
    /// `light_count` lights and the materials the draws index. The caller makes sure no submission
    /// still reading these buffers is pending (the per-frame slot rule of `live`).
    pub(crate) fn update(&mut self, scene: &Scene) -> Result<()> {
        self.frame.write(&[pack_frame(scene)])?;
        if let Some(instances) = self.instances.as_mut() {
            // Camera-relative: they move with the camera, like the push constants.
            instances.write(&pack_instances(scene))?;
        }
        let lights = pack_lights(&eye_lights(scene));
        let bytes = size_of_val(lights.as_slice()) as u64;
        if bytes > self.lights.size() {
            self.grow_lights(bytes)?;
        }
        self.lights.write(&lights)?;
        let materials: Vec<MaterialStd140> = scene
            .materials
            .iter()
            .take(MAX_MATERIALS)
            .map(pack_material)
            .collect();
        self.materials.write(&materials)
    }

    /// A light buffer of `bytes` (the scene gained lights), bound in place of the old one. Safe for
    /// the same reason as `update`: no pending submission reads this slot's set or buffers.
    fn grow_lights(&mut self, bytes: u64) -> Result<()> {
        let device = Arc::clone(self.lights.device());
        let lights = Buffer::new(
            &device,
            &BufferDesc::upload("light buffer", bytes, LIGHT_USAGE),
        )?;
        // SAFETY: the set and the new buffer are live; no pending submission uses the set (the
        // caller's slot rule), so it may be updated, and the old buffer dropped.
        unsafe {
            self.set.write(
                &device,
                &set_contents(&self.frame, &lights, &self.materials),
            );
        }
        // Objects that viewed the old buffer know it by its id, which no buffer has again.
        self.lights_id = LightBufferId::next();
        self.lights = lights;
        Ok(())
    }
}

/// Set 0's contents, binding by binding (`BINDINGS`).
fn set_contents(frame: &Buffer, lights: &Buffer, materials: &Buffer) -> [Descriptor; 3] {
    let [frame_type, lights_type, materials_type] = BINDINGS;
    [
        Descriptor::Buffer(frame_type, frame.raw()),
        Descriptor::Buffer(lights_type, lights.raw()),
        Descriptor::Buffer(materials_type, materials.raw()),
    ]
}
