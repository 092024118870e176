//! The renderer, in two halves as rend3 splits its renderer (data managers) from its routines:
//! the [`GpuScene`] the systems upload into (mesh, texture and material caches, the instance
//! table, lights, the environment) and the frame's passes that read it (`frame::FramePasses`:
//! targets, the shadow, PBR, scene-copy (transmission), tonemap and UI passes, the probe,
//! timing). What a frame does, in order, is [`graph::render_frame`]. [`Renderer`] is the small facade apps hold: it owns both halves and
//! the settings, and its methods forward to them.

pub mod bindings;
mod environment;

pub mod caches;
mod deform;
pub mod frame;
pub mod graph;
pub mod instances;
mod lights;
mod material_key;
pub mod materials;
pub mod passes;
pub mod probe;
pub mod scene;
pub mod shadows;
pub mod targets;
pub mod timing;
pub mod uniforms;

use crate::assets::{MeshData, TextureData};
use crate::ecs::{MeshHandle, PbrMaterial, TextureHandle};
use crate::error::{EngineError, Result};
use crate::gpu::{Gpu, readback};
use crate::image_io::RenderedImage;
use crate::settings::RenderSettings;
use frame::FramePasses;
use instances::InstanceChanges;
use passes::{PbrPass, UiPass};
pub use scene::GpuScene;
use targets::FrameTargets;

/// Colour format of offscreen (headless) output: 8-bit sRGB with alpha.
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// Counters describing the renderer's resources and the last frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderStats {
    /// Frames submitted since creation (carried over by [`Renderer::recover`]).
    pub frames: u64,
    /// Draw calls recorded in the last frame (one per batch of instances sharing a mesh, a
    /// material and a pipeline variant; one per blended entity).
    pub draws: u32,
    /// Instances drawn in the last frame.
    pub drawn: u32,
    /// Drawable entities outside the view in the last frame (culled: not drawn).
    pub culled: u32,
    /// Drawable entities (a mesh, a material and a world transform) the renderer holds.
    pub instances: usize,
    /// Instance slots (model and normal matrices) written since creation: only added or moved
    /// entities cost one.
    pub transform_writes: u64,
    /// Frames whose draw list was built (culling, sorting, the visible-index upload) since
    /// creation; a frame where neither the view nor any instance changed reuses the last one.
    pub draw_builds: u64,
    /// Meshes held (added and not removed).
    pub meshes: usize,
    /// Textures held (added and not removed; not counting the packed ones or the neutral defaults).
    pub textures: usize,
    /// Textures the renderer made itself: a metallic-roughness texture with an occlusion
    /// texture in its R channel, for each pair a material samples alike (so one sample reads
    /// both), kept while a material binds it or both its sources are there. Their bytes are in
    /// `buffer_bytes`.
    pub packed_textures: usize,
    /// Distinct materials in use (entities with equal materials share one).
    pub materials: usize,
    /// Material uniform writes since creation (only new material values cost one).
    pub material_writes: u64,
    /// Light buffer writes since creation (only frames where a light changed cost one).
    pub light_writes: u64,
    /// Posed copies of skinned or morphed meshes held (one per deformed entity).
    pub posed_meshes: usize,
    /// Poses written since creation (only a deformed entity whose pose changed costs one).
    pub pose_writes: u64,
    /// Bytes held in mesh buffers, textures, the material buffers and the instance buffers
    /// (transforms, visible list, drawn instances).
    pub buffer_bytes: u64,
    /// PBR pipeline variants built so far.
    pub pbr_pipelines: usize,
    /// Tonemap pipeline variants built so far (per output format, curve, display, background).
    pub tonemap_pipelines: usize,
    /// Bytes of the CPU copies of meshes, textures and the environment kept for
    /// [`Renderer::recover`].
    pub cpu_copy_bytes: u64,
    /// Times the renderer was rebuilt on a new device ([`Renderer::recover`]).
    pub recoveries: u32,
    /// Frames that copied their opaque scene for transmissive draws to see through (none
    /// without a transmissive material in view).
    pub scene_copies: u64,
}

/// A uniform buffer with the last value written, so unchanged values cost no upload.
#[derive(Debug)]
pub(crate) struct UniformSlot<T> {
    pub buffer: wgpu::Buffer,
    last: Option<T>,
}

impl<T: bytemuck::Pod + PartialEq> UniformSlot<T> {
    pub(crate) fn new(device: &wgpu::Device, label: &str) -> Self {
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: std::mem::size_of::<T>() as u64,
            // Bound twice: as storage for the values branches read, as uniform for the data
            // (`bindings::storage_entry`).
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self { buffer, last: None }
    }

    /// Forgets the last value, so the next update writes.
    pub fn invalidate(&mut self) {
        self.last = None;
    }

    /// Writes `value` if it differs from the last one; returns whether it wrote.
    pub fn update(&mut self, queue: &wgpu::Queue, value: T) -> bool {
        if self.last.as_ref() == Some(&value) {
            return false;
        }
        queue.write_buffer(&self.buffer, 0, bytemuck::bytes_of(&value));
        self.last = Some(value);
        true
    }
}

/// Headless output texture, recreated when the size changes.
#[derive(Debug)]
pub(crate) struct Offscreen {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
}

/// Owns everything on the GPU that frames need: the scene and the passes. Create one per
/// device and output size.
#[derive(Debug)]
pub struct Renderer {
    gpu: Gpu,
    /// Tone mapping, exposure, background, sky and BRDF switches; read every frame.
    pub settings: RenderSettings,
    /// What the systems upload into.
    scene: GpuScene,
    /// What draws it.
    passes: FramePasses,
    stats: RenderStats,
}

impl Renderer {
    /// A renderer drawing `width` x `height` frames on `gpu`.
    pub fn new(gpu: &Gpu, width: u32, height: u32) -> Result<Self> {
        gpu.scoped("creating the renderer", || -> Result<Self> {
            let scene = GpuScene::new(gpu)?;
            let passes = FramePasses::new(gpu, &scene, width, height)?;
            Ok(Self {
                gpu: gpu.clone(),
                settings: RenderSettings::default(),
                scene,
                passes,
                stats: RenderStats::default(),
            })
        })?
    }

    /// The device this renderer draws with.
    pub fn gpu(&self) -> &Gpu {
        &self.gpu
    }

    /// The GPU scene: the meshes, textures, materials, instances, lights and environment.
    pub fn scene(&self) -> &GpuScene {
        &self.scene
    }

    /// Current output size in pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.passes.targets.width, self.passes.targets.height)
    }

    /// MSAA samples per pixel of the scene passes (4, or 1 where the adapter lacks it).
    pub fn msaa_samples(&self) -> u32 {
        self.passes.targets.samples
    }

    /// Sets the MSAA samples per pixel of the scene passes: 1 (off) or 4; the adapter's limit
    /// wins (4 where it lacks 4x gives 1). Returns the count in use. Rebuilds the targets and the
    /// scene pipelines (a one-time cost, like the first frame's).
    pub fn set_msaa(&mut self, samples: u32) -> Result<u32> {
        if samples != 1 && samples != 4 {
            return Err(EngineError::InvalidHandle(format!("MSAA {samples}x: only 1 and 4 samples are offered")));
        }
        let samples = samples.min(targets::supported_samples(&self.gpu.adapter));
        if samples == self.passes.targets.samples {
            return Ok(samples);
        }
        let gpu = self.gpu.clone();
        let device = &gpu.device;
        let passes = &mut self.passes;
        gpu.scoped("changing the MSAA samples", || -> Result<()> {
            passes.targets = FrameTargets::new(&gpu, passes.targets.width, passes.targets.height, samples)?;
            passes.tonemap.resize(device, &passes.targets);
            passes.pbr = PbrPass::new(samples);
            // The probe's targets are made again with the new count.
            passes.probe = None;
            Ok(())
        })??;
        Ok(samples)
    }

    /// Changes the output size; a zero or over-limit size is an error and keeps the old targets.
    pub fn resize(&mut self, width: u32, height: u32) -> Result<()> {
        if (width, height) == self.size() {
            return Ok(());
        }
        let gpu = self.gpu.clone();
        let passes = &mut self.passes;
        gpu.scoped("resizing render targets", || -> Result<()> {
            passes.targets = FrameTargets::new(&gpu, width, height, passes.targets.samples)?;
            passes.tonemap.resize(&gpu.device, &passes.targets);
            Ok(())
        })?
    }

    /// Uploads a mesh; the handle goes into a [`crate::Mesh`] component.
    pub fn add_mesh(&mut self, data: &MeshData) -> Result<MeshHandle> {
        self.scene.add_mesh(data)
    }

    /// Frees a mesh's GPU buffers (and its deformation). Entities still naming it are skipped
    /// when drawing.
    pub fn remove_mesh(&mut self, handle: MeshHandle) -> Result<()> {
        self.scene.remove_mesh(handle)
    }

    /// Uploads the morph targets and skin influences of mesh `handle`: entities that draw it
    /// with a [`crate::Deform`] component are then posed each frame by the pose system, each
    /// into a copy of its own. An error where the deformation does not match the mesh's vertices
    /// or is larger than a storage buffer of the device may be.
    pub fn add_deformation(&mut self, handle: MeshHandle, deformation: crate::assets::Deformation) -> Result<()> {
        let scene = &mut self.scene;
        scene.deformer.add(&scene.gpu.device, &scene.meshes, handle, std::sync::Arc::new(deformation))
    }

    /// The deformation uploaded for mesh `handle` (what the CPU posing of picking and the
    /// reference renderer reads).
    pub fn deformation(&self, handle: MeshHandle) -> Option<&std::sync::Arc<crate::assets::Deformation>> {
        self.scene.deformer.deformation(handle)
    }

    /// Poses `entity`'s copy of the deformed mesh `source` by morph `weights` and joint matrices
    /// `joints` (in the mesh's space), and returns the copy's handle, for the entity's
    /// [`crate::Mesh`]; `None` when `source` has no deformation. The pose system
    /// (`systems::deform`) calls it for every deformed entity, then [`Renderer::finish_poses`].
    pub fn pose(
        &mut self,
        entity: hecs::Entity,
        source: MeshHandle,
        weights: &[f32],
        joints: &[glam::Mat4],
    ) -> Option<MeshHandle> {
        let scene = &mut self.scene;
        let gpu = &scene.gpu;
        scene.deformer.pose(
            &gpu.device,
            &mut scene.meshes,
            &mut scene.instances,
            deform::PoseRequest { entity, source, weights, joints },
        )
    }

    /// Ends a frame's posing: copies of entities not posed since the last call are freed, and
    /// the poses that changed are uploaded (one write per page of copies); the next frame's
    /// first pass computes them on the GPU.
    pub fn finish_poses(&mut self) {
        let scene = &mut self.scene;
        scene.deformer.finish(&scene.gpu.device, &scene.gpu.queue, &mut scene.meshes);
    }

    /// The vertices mesh `handle`'s GPU buffer holds, read back (waiting for the GPU): for a
    /// posed copy, its last pose as the deform pass computed it (the poses uploaded since the
    /// last frame are computed first).
    pub fn read_vertices(&mut self, handle: MeshHandle) -> Result<Vec<crate::assets::Vertex>> {
        let gpu = &self.gpu;
        let mesh =
            self.scene.meshes.get(handle).ok_or_else(|| EngineError::InvalidHandle(format!("no mesh {handle:?}")))?;
        let size = mesh.vertices.end - mesh.vertices.start;
        let readback = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("mesh::readback"),
            size,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        self.scene.deformer.record(&gpu.device, &mut encoder);
        let mesh =
            self.scene.meshes.get(handle).ok_or_else(|| EngineError::InvalidHandle(format!("no mesh {handle:?}")))?;
        encoder.copy_buffer_to_buffer(&mesh.vertex_buffer, mesh.vertices.start, &readback, 0, size);
        gpu.queue.submit([encoder.finish()]);
        Ok(bytemuck::pod_collect_to_vec(&crate::gpu::readback::map_buffer(gpu, &readback)?))
    }

    /// The posed copy `entity` draws, if it is deformed.
    pub fn posed_mesh(&self, entity: hecs::Entity) -> Option<MeshHandle> {
        self.scene.deformer.posed_mesh(entity)
    }

    /// Uploads a texture with its full mip chain; the handle goes into a material's
    /// [`crate::TextureSlot`]. A copy of the top level is kept for [`Renderer::recover`].
    pub fn add_texture(&mut self, data: &TextureData) -> Result<TextureHandle> {
        self.scene.add_texture(data)
    }

    /// [`Renderer::add_texture`] for data the caller gives away: its top level becomes the CPU
    /// copy the renderer keeps for [`Renderer::recover`] instead of being copied (the model
    /// loader's path: a 2048² texture is 16 MB not copied).
    pub fn add_texture_owned(&mut self, data: TextureData) -> Result<TextureHandle> {
        self.scene.add_texture_owned(data)
    }

    /// The CPU copy of a mesh (what picking tests rays against).
    pub fn mesh_data(&self, handle: MeshHandle) -> Option<&MeshData> {
        self.scene.mesh_data(handle)
    }

    /// The CPU copy of a texture's top level (what the reference renderer samples).
    pub fn texture_data(&self, handle: TextureHandle) -> Option<std::sync::Arc<TextureData>> {
        self.scene.texture_data(handle)
    }

    /// Times every following frame's passes on the GPU (timestamp queries), read with
    /// [`Renderer::gpu_timings`]. False, and nothing timed, where the device has no timestamps.
    pub fn enable_gpu_timing(&mut self) -> bool {
        if self.passes.timer.is_none() {
            self.passes.timer = timing::GpuTimer::new(&self.gpu);
        }
        self.passes.timer.is_some()
    }

    /// What each pass of the last frame took on the GPU (waits for that frame), or `None` when
    /// timing is off or no frame was drawn since the last read.
    pub fn gpu_timings(&mut self) -> Result<Option<timing::PassTimings>> {
        let gpu = self.gpu.clone();
        match self.passes.timer.as_mut() {
            Some(timer) => timer.read(&gpu),
            None => Ok(None),
        }
    }

    /// GPU bytes of a mesh's buffers, or `None` for a handle that names none.
    pub fn mesh_bytes(&self, handle: MeshHandle) -> Option<u64> {
        self.scene.mesh_bytes(handle)
    }

    /// GPU bytes of a texture with its mips, or `None` for a handle that names none.
    pub fn texture_bytes(&self, handle: TextureHandle) -> Option<u64> {
        self.scene.texture_bytes(handle)
    }

    /// Frees a texture. Materials still naming it read the slot's neutral default once rebuilt
    /// (a material that read it through a packed texture, `RenderStats::packed_textures`, keeps
    /// that copy until the material is released).
    pub fn remove_texture(&mut self, handle: TextureHandle) -> Result<()> {
        self.scene.remove_texture(handle)
    }

    /// Brings the instances up to date with this frame's drawable entities (entity, mesh,
    /// material, world matrix): new entities get an instance slot and a material (shared with
    /// every entity whose material is equal), changed transforms are rewritten, changed
    /// materials move the entity to another one, and entities missing from `drawables` give
    /// their slot back.
    ///
    /// No error scope of its own (pushing one allocates, and a steady frame allocates nothing
    /// here): the few GPU calls it makes (writes, a new material's bind group) report through
    /// the device's error sink, which the frame's scope reads ([`crate::gpu::Gpu::scoped`]).
    pub fn upload_instances<'a>(
        &mut self,
        drawables: impl Iterator<Item = (hecs::Entity, MeshHandle, &'a PbrMaterial, &'a glam::Mat4)>,
    ) -> Result<()> {
        self.scene.sync_instances(drawables, InstanceChanges::Any)
    }

    /// Writes the changed world matrices of `world`'s drawable entities where nothing else
    /// changed, and says what did: the pass [`crate::systems::upload_instances`] makes first (on
    /// two threads; [`instances::InstanceTable::sync_matrices`]).
    pub(crate) fn sync_instance_matrices(&mut self, world: &hecs::World) -> InstanceChanges {
        self.scene.sync_instance_matrices(world)
    }

    /// [`Renderer::upload_instances`] knowing what changed ([`Renderer::sync_instance_matrices`]).
    pub(crate) fn sync_instances<'a>(
        &mut self,
        drawables: impl Iterator<Item = (hecs::Entity, MeshHandle, &'a PbrMaterial, &'a glam::Mat4)>,
        changes: InstanceChanges,
    ) -> Result<()> {
        self.scene.sync_instances(drawables, changes)
    }

    /// The material the renderer last uploaded for `entity`.
    pub fn uploaded_material(&self, entity: hecs::Entity) -> Option<&PbrMaterial> {
        self.scene.uploaded_material(entity)
    }

    /// Resource counts and the last frame's figures.
    pub fn stats(&self) -> RenderStats {
        let scene = &self.scene;
        RenderStats {
            meshes: scene.meshes.len(),
            textures: scene.textures.len(),
            packed_textures: scene.textures.packed_len(),
            materials: scene.materials.len(),
            material_writes: scene.materials.stats.writes,
            posed_meshes: scene.deformer.posed_count(),
            pose_writes: scene.deformer.writes,
            light_writes: scene.light_writes,
            instances: scene.instances.len(),
            transform_writes: scene.instances.stats.transform_writes,
            draw_builds: scene.instances.stats.draw_builds,
            buffer_bytes: scene.buffer_bytes(),
            pbr_pipelines: self.passes.pbr.pipeline_count(),
            tonemap_pipelines: self.passes.tonemap.pipeline_count(),
            cpu_copy_bytes: scene.cpu_copy_bytes(),
            ..self.stats
        }
    }

    /// Rebuilds the renderer on `gpu`, a new device, after this one's was lost
    /// ([`EngineError::DeviceLost`]), from the CPU copies it keeps of everything it was given:
    /// every mesh and texture under its old handle (so the world needs no change), the
    /// environment, the settings and the size. Materials and lights are written again by the next
    /// frame's upload systems, from the world. The old device is not used; on an error the
    /// renderer is left as it was, so the call can be tried again with another device.
    pub fn recover(&mut self, gpu: &Gpu) -> Result<()> {
        let (width, height) = self.size();
        let mut fresh = Renderer::new(gpu, width, height)?;
        fresh.set_msaa(self.msaa_samples())?;
        let device = &gpu.device;
        gpu.scoped("restoring meshes and textures on a new device", || -> Result<()> {
            fresh.scene.meshes = self.scene.meshes.rebuild(device)?;
            fresh.scene.deformer = self.scene.deformer.rebuild(device, &mut fresh.scene.meshes)?;
            fresh.scene.textures = self.scene.textures.rebuild(device, &gpu.queue)?;
            Ok(())
        })??;
        if let Some(baked) = self.scene.environment_maps.cpu.clone() {
            let maps = gpu.scoped("restoring the environment on a new device", || {
                crate::ibl::IblMaps::upload(device, &gpu.queue, baked)
            })?;
            fresh.set_environment(maps);
        }
        fresh.settings = self.settings;
        fresh.stats =
            RenderStats { frames: self.stats.frames, recoveries: self.stats.recoveries + 1, ..Default::default() };
        *self = fresh;
        Ok(())
    }

    /// The offscreen target of headless frames (made, or remade at the current size, here):
    /// draw a frame into it (`FrameOutput { view, format: OFFSCREEN_FORMAT, ui: None }`), then
    /// read it with [`Renderer::read_offscreen`].
    pub fn offscreen_view(&mut self) -> wgpu::TextureView {
        let (width, height) = self.size();
        if let Some(o) = &self.passes.offscreen
            && (o.texture.width(), o.texture.height()) == (width, height)
        {
            return o.view.clone();
        }
        let texture = self.gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("offscreen::output"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: OFFSCREEN_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        self.passes.offscreen = Some(Offscreen { texture, view: view.clone() });
        view
    }

    /// Reads the last frame drawn into [`Renderer::offscreen_view`] back to the CPU: the linear
    /// HDR radiance (before exposure and tone mapping) and the tonemapped sRGB image.
    pub fn read_offscreen(&self) -> Result<RenderedImage> {
        let offscreen = self
            .passes
            .offscreen
            .as_ref()
            .filter(|o| (o.texture.width(), o.texture.height()) == self.size())
            .ok_or_else(|| EngineError::InvalidHandle("no offscreen frame at the current size".into()))?;
        let (width, height) = self.size();
        let ldr = readback::read_texture(&self.gpu, &offscreen.texture, 4)?;
        let hdr_bytes = readback::read_texture(&self.gpu, &self.passes.targets.hdr, 8)?;
        let hdr = hdr_bytes.chunks_exact(2).map(|h| half::f16::from_le_bytes([h[0], h[1]]).to_f32()).collect();
        Ok(RenderedImage { width, height, hdr, ldr })
    }
}

impl FramePasses {
    /// The UI pass for `format`, created on first use (and again if the format changes).
    pub(crate) fn ui_pass(&mut self, device: &wgpu::Device, format: wgpu::TextureFormat) -> &mut UiPass {
        if self.ui.as_ref().is_none_or(|ui| ui.format() != format) {
            self.ui = None;
        }
        self.ui.get_or_insert_with(|| UiPass::new(device, format))
    }
}
