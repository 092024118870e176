//! The GPU scene: what the systems upload into and the passes read. The GPU copies of the world's
//! meshes, textures and distinct materials, its drawable entities (the instance table), the
//! frame's lights and the environment that lights the scene (the baked maps, their bind group
//! and uniforms). It knows nothing of the frame's targets or passes ([`super::frame`]).
//!
//! Its methods are the scene half of [`Renderer`](super::Renderer)'s API, which forwards to
//! them; [`Renderer::scene`](super::Renderer::scene) lends it for reading.

use glam::Vec3;

use super::UniformSlot;
use super::bindings::SceneLayouts;
use super::caches::{MeshCache, TextureCache};
use super::environment::environment_bind_group;
use super::instances::{InstanceChanges, InstanceTable};
use super::materials::MaterialCache;
use super::passes::pbr::LightSet;
use super::uniforms::{EnvironmentUniforms, LightsUniform};
use crate::assets::{MeshData, TextureData};
use crate::ecs::{MeshHandle, PbrMaterial, TextureHandle};
use crate::error::{EngineError, Result};
use crate::gpu::Gpu;
use crate::ibl::{IblMaps, IblPipelines};

/// What an instance sync writes through: the device, and the caches its meshes and materials
/// live in (the scene lends its own to each sync).
pub struct SceneUpload<'a> {
    /// The device new materials' bind groups are made on.
    pub device: &'a wgpu::Device,
    /// The queue slot and material writes go through.
    pub queue: &'a wgpu::Queue,
    /// The material group's layout.
    pub layouts: &'a SceneLayouts,
    /// The meshes (their bounds, for culling).
    pub meshes: &'a MeshCache,
    /// The textures materials bind.
    pub textures: &'a mut TextureCache,
    /// The distinct materials, shared by the instances.
    pub materials: &'a mut MaterialCache,
}

/// The world as the GPU holds it: caches, instances, lights and environment.
#[derive(Debug)]
pub struct GpuScene {
    pub(crate) gpu: Gpu,
    /// The bind-group layouts every scene pass shares.
    pub(crate) layouts: SceneLayouts,
    pub(crate) meshes: MeshCache,
    /// Skinned and morphed meshes: their deformations and each entity's posed copy.
    pub(crate) deformer: super::deform::Deformer,
    pub(crate) textures: TextureCache,
    pub(crate) materials: MaterialCache,
    /// Drawable entities: their matrices, materials and batches, and the frame's draws.
    pub(crate) instances: InstanceTable,
    pub(crate) lights: UniformSlot<LightsUniform>,
    /// The count and kinds of the lights last uploaded (a PBR variant constant).
    pub(crate) light_set: LightSet,
    /// Direction towards the sun disc (opposite the first directional light), set by the light system.
    pub(crate) sun_direction: Option<Vec3>,
    pub(crate) environment: UniformSlot<EnvironmentUniforms>,
    pub(crate) environment_bind_group: wgpu::BindGroup,
    /// The baked environment group 1 binds (1x1 black until [`GpuScene::set_environment`]).
    pub(crate) environment_maps: IblMaps,
    pub(crate) environment_sampler: wgpu::Sampler,
    /// The bake's compute pipelines, built on the first bake.
    pub(crate) ibl_pipelines: Option<IblPipelines>,
    /// Light buffer writes since creation.
    pub(crate) light_writes: u64,
    /// The lights uploaded (at most `MAX_LIGHTS`).
    pub(crate) light_count: usize,
    /// The lights that cast shadows, with their views (set by the light upload).
    pub(crate) shadow_casters: Vec<super::shadows::ShadowCaster>,
    /// The last light upload left a light without shadows (warned once until that changes).
    pub(crate) shadow_budget_warned: bool,
}

impl GpuScene {
    /// An empty scene on `gpu`: no meshes, textures, materials or lights, black environment maps.
    pub(crate) fn new(gpu: &Gpu) -> Result<Self> {
        let device = &gpu.device;
        let layouts = SceneLayouts::new(device);
        let lights = UniformSlot::new(device, "frame::lights");
        let environment = UniformSlot::new(device, "environment::uniforms");
        let environment_maps = IblMaps::black(device, &gpu.queue);
        let environment_sampler = crate::ibl::environment_sampler(device);
        let environment_bind_group =
            environment_bind_group(device, &layouts, &environment.buffer, &environment_maps, &environment_sampler);
        Ok(Self {
            meshes: MeshCache::default(),
            deformer: Default::default(),
            textures: TextureCache::new(device, &gpu.queue)?,
            materials: MaterialCache::new(device),
            instances: InstanceTable::new(device),
            lights,
            light_set: LightSet::default(),
            sun_direction: None,
            environment,
            environment_bind_group,
            environment_maps,
            environment_sampler,
            ibl_pipelines: None,
            light_writes: 0,
            light_count: 0,
            shadow_casters: Vec::new(),
            shadow_budget_warned: false,
            layouts,
            gpu: gpu.clone(),
        })
    }

    /// Uploads a mesh; the handle goes into a [`crate::Mesh`] component.
    pub fn add_mesh(&mut self, data: &MeshData) -> Result<MeshHandle> {
        let gpu = self.gpu.clone();
        gpu.scoped("uploading a mesh", || self.meshes.add(&gpu.device, data))?
    }

    /// Frees a mesh's GPU buffers. Entities still naming it are skipped when drawing.
    pub fn remove_mesh(&mut self, handle: MeshHandle) -> Result<()> {
        self.deformer.remove_source(handle);
        if self.meshes.remove(handle) { Ok(()) } else { Err(EngineError::InvalidHandle(format!("no mesh {handle:?}"))) }
    }

    /// Uploads a texture with its full mip chain, keeping a copy of its top level.
    pub fn add_texture(&mut self, data: &TextureData) -> Result<TextureHandle> {
        let gpu = self.gpu.clone();
        gpu.scoped("uploading a texture", || self.textures.add(&gpu.device, &gpu.queue, data))?
    }

    /// [`GpuScene::add_texture`] for data the caller gives away (its top level is the copy kept).
    pub fn add_texture_owned(&mut self, data: TextureData) -> Result<TextureHandle> {
        let gpu = self.gpu.clone();
        gpu.scoped("uploading a texture", || self.textures.add_owned(&gpu.device, &gpu.queue, data))?
    }

    /// Frees a texture (see [`super::Renderer::remove_texture`]).
    pub fn remove_texture(&mut self, handle: TextureHandle) -> Result<()> {
        if self.textures.remove(handle) {
            Ok(())
        } else {
            Err(EngineError::InvalidHandle(format!("no texture {handle:?}")))
        }
    }

    /// The CPU copy of a mesh (what picking tests rays against).
    pub fn mesh_data(&self, handle: MeshHandle) -> Option<&MeshData> {
        self.meshes.get(handle).map(|m| m.source.as_ref())
    }

    /// The CPU copy of a texture's top level (what the reference renderer samples).
    pub fn texture_data(&self, handle: TextureHandle) -> Option<std::sync::Arc<TextureData>> {
        self.textures.get(handle).map(|t| t.source.clone())
    }

    /// GPU bytes of a mesh's buffers, or `None` for a handle that names none.
    pub fn mesh_bytes(&self, handle: MeshHandle) -> Option<u64> {
        self.meshes.get(handle).map(|m| m.bytes)
    }

    /// GPU bytes of a texture with its mips, or `None` for a handle that names none.
    pub fn texture_bytes(&self, handle: TextureHandle) -> Option<u64> {
        self.textures.get(handle).map(|t| t.bytes)
    }

    /// Writes the changed world matrices of `world`'s drawable entities where nothing else
    /// changed, and says what did ([`InstanceTable::sync_matrices`]).
    pub(crate) fn sync_instance_matrices(&mut self, world: &hecs::World) -> InstanceChanges {
        self.instances.sync_matrices(world, &self.materials, &self.meshes)
    }

    /// Brings the instances up to date with `drawables` (see [`super::Renderer::upload_instances`]),
    /// knowing what changed.
    pub(crate) fn sync_instances<'a>(
        &mut self,
        drawables: impl Iterator<Item = (hecs::Entity, MeshHandle, &'a PbrMaterial, &'a glam::Mat4)>,
        changes: InstanceChanges,
    ) -> Result<()> {
        self.gpu.check_lost()?;
        let upload = SceneUpload {
            device: &self.gpu.device,
            queue: &self.gpu.queue,
            layouts: &self.layouts,
            meshes: &self.meshes,
            textures: &mut self.textures,
            materials: &mut self.materials,
        };
        self.instances.sync(upload, drawables, changes);
        Ok(())
    }

    /// The material the scene last uploaded for `entity`.
    pub fn uploaded_material(&self, entity: hecs::Entity) -> Option<&PbrMaterial> {
        self.materials.material(self.instances.material_of(entity)?)
    }

    /// The environment in use.
    pub fn environment(&self) -> &IblMaps {
        &self.environment_maps
    }

    /// Bytes held in mesh buffers, textures, the material buffers and the instance buffers.
    pub fn buffer_bytes(&self) -> u64 {
        self.meshes.bytes() + self.textures.bytes() + self.materials.buffer_bytes() + self.instances.buffer_bytes()
    }

    /// Bytes of the CPU copies of meshes, textures and the environment kept for recovery.
    pub fn cpu_copy_bytes(&self) -> u64 {
        self.meshes.source_bytes()
            + self.textures.source_bytes()
            + self.environment_maps.cpu.as_ref().map_or(0, |baked| baked.byte_len())
    }
}
