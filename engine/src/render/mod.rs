//! The renderer: GPU caches, per-frame uniform buffers, render targets and passes. What a frame
//! does, in order, is [`graph::render_frame`]. The [`Renderer`]'s fields are private to this
//! module: the systems reach it through its methods only (uploads of meshes, textures, materials
//! and lights; the offscreen target; environments).

pub mod bindings;
mod environment;

use environment::environment_bind_group;
pub mod caches;
pub mod graph;
pub mod instances;
mod lights;
pub mod materials;
pub mod passes;
pub mod probe;
pub mod targets;
pub mod timing;
pub mod uniforms;

use glam::Vec3;

use crate::assets::{MeshData, TextureData};
use crate::ecs::{MeshHandle, PbrMaterial, TextureHandle};
use crate::error::{EngineError, Result};
use crate::gpu::{Gpu, readback};
use crate::ibl::{IblMaps, IblPipelines};
use crate::image_io::RenderedImage;
use crate::settings::RenderSettings;
use bindings::SceneLayouts;
use caches::{MeshCache, TextureCache};
use instances::{InstanceChanges, InstanceTable};
use materials::MaterialCache;
use passes::pbr::LightSet;
use passes::{PbrPass, TonemapPass, UiPass};
use targets::FrameTargets;
use uniforms::{EnvironmentUniforms, FrameUniforms, LightsUniform};

/// Colour format of offscreen (headless) output: 8-bit sRGB with alpha.
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// Counters describing the renderer's resources and the last frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderStats {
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
    pub meshes: usize,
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
}

/// A uniform buffer with the last value written, so unchanged values cost no upload.
#[derive(Debug)]
pub(crate) struct UniformSlot<T> {
    pub buffer: wgpu::Buffer,
    last: Option<T>,
}

impl<T: bytemuck::Pod + PartialEq> UniformSlot<T> {
    fn new(device: &wgpu::Device, label: &str) -> Self {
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

/// Owns everything on the GPU that frames need. Create one per device and output size.
#[derive(Debug)]
pub struct Renderer {
    gpu: Gpu,
    /// Tone mapping, exposure, background, sky and BRDF switches; read every frame.
    pub settings: RenderSettings,
    layouts: SceneLayouts,
    targets: FrameTargets,
    pbr: PbrPass,
    tonemap: TonemapPass,
    ui: Option<UiPass>,
    meshes: MeshCache,
    textures: TextureCache,
    materials: MaterialCache,
    frame_uniforms: UniformSlot<FrameUniforms>,
    lights: UniformSlot<LightsUniform>,
    environment: UniformSlot<EnvironmentUniforms>,
    frame_bind_group: wgpu::BindGroup,
    environment_bind_group: wgpu::BindGroup,
    /// The baked environment group 1 binds (1x1 black until [`Renderer::set_environment`]).
    environment_maps: IblMaps,
    environment_sampler: wgpu::Sampler,
    /// The bake's compute pipelines, built on the first bake.
    ibl_pipelines: Option<IblPipelines>,
    /// Drawable entities: their matrices, materials and batches, and the frame's draws.
    instances: InstanceTable,
    offscreen: Option<Offscreen>,
    /// Direction towards the sun disc (opposite the first directional light), set by the light system.
    sun_direction: Option<Vec3>,
    /// The count and kinds of the lights last uploaded (a PBR variant constant).
    light_set: LightSet,
    stats: RenderStats,
    /// The pixel probe's 1x1 targets, made by the first probe.
    probe: Option<probe::ProbeTargets>,
    /// While a probe renders: the pixel of the view whose sub-frustum the frame draws.
    pixel_window: Option<probe::PixelWindow>,
    /// Timestamp queries around the scene passes, once enabled.
    timer: Option<timing::GpuTimer>,
}

impl Renderer {
    /// A renderer drawing `width` x `height` frames on `gpu`.
    pub fn new(gpu: &Gpu, width: u32, height: u32) -> Result<Self> {
        let gpu = gpu.clone();
        let device = &gpu.device;
        gpu.scoped("creating the renderer", || -> Result<Self> {
            let samples = targets::supported_samples(&gpu.adapter);
            let layouts = SceneLayouts::new(device);
            let targets = FrameTargets::new(&gpu, width, height, samples)?;
            let frame_uniforms = UniformSlot::new(device, "frame::uniforms");
            let lights = UniformSlot::new(device, "frame::lights");
            let environment = UniformSlot::new(device, "environment::uniforms");
            let frame_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("frame::bind_group"),
                layout: &layouts.frame,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: frame_uniforms.buffer.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: lights.buffer.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 2, resource: frame_uniforms.buffer.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 3, resource: lights.buffer.as_entire_binding() },
                ],
            });
            let environment_maps = IblMaps::black(device, &gpu.queue);
            let environment_sampler = crate::ibl::environment_sampler(device);
            let environment_bind_group =
                environment_bind_group(device, &layouts, &environment.buffer, &environment_maps, &environment_sampler);
            let mut tonemap = TonemapPass::new(device, &layouts);
            tonemap.resize(device, &targets);
            Ok(Self {
                pbr: PbrPass::new(device, &layouts, samples),
                tonemap,
                ui: None,
                meshes: MeshCache::default(),
                textures: TextureCache::new(device, &gpu.queue)?,
                materials: MaterialCache::new(device),
                instances: InstanceTable::new(device),
                frame_uniforms,
                lights,
                environment,
                frame_bind_group,
                environment_bind_group,
                environment_maps,
                environment_sampler,
                ibl_pipelines: None,
                offscreen: None,
                sun_direction: None,
                light_set: LightSet::default(),
                probe: None,
                pixel_window: None,
                timer: None,
                stats: RenderStats::default(),
                settings: RenderSettings::default(),
                layouts,
                targets,
                gpu: gpu.clone(),
            })
        })?
    }

    /// The device this renderer draws with.
    pub fn gpu(&self) -> &Gpu {
        &self.gpu
    }

    /// Current output size in pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.targets.width, self.targets.height)
    }

    /// MSAA samples per pixel of the scene passes (4, or 1 where the adapter lacks it).
    pub fn msaa_samples(&self) -> u32 {
        self.targets.samples
    }

    /// Sets the MSAA samples per pixel of the scene passes: 1 (off) or 4; the adapter's limit
    /// wins (4 where it lacks 4x gives 1). Returns the count in use. Rebuilds the targets and the
    /// scene pipelines (a one-time cost, like the first frame's).
    pub fn set_msaa(&mut self, samples: u32) -> Result<u32> {
        if samples != 1 && samples != 4 {
            return Err(EngineError::InvalidHandle(format!("MSAA {samples}x: only 1 and 4 samples are offered")));
        }
        let samples = samples.min(targets::supported_samples(&self.gpu.adapter));
        if samples == self.targets.samples {
            return Ok(samples);
        }
        let gpu = self.gpu.clone();
        let device = &gpu.device;
        gpu.scoped("changing the MSAA samples", || -> Result<()> {
            self.targets = FrameTargets::new(&gpu, self.targets.width, self.targets.height, samples)?;
            self.tonemap.resize(device, &self.targets);
            self.pbr = PbrPass::new(device, &self.layouts, samples);
            // The probe's targets are made again with the new count.
            self.probe = None;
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
        gpu.scoped("resizing render targets", || -> Result<()> {
            self.targets = FrameTargets::new(&gpu, width, height, self.targets.samples)?;
            self.tonemap.resize(&gpu.device, &self.targets);
            Ok(())
        })?
    }

    /// Uploads a mesh; the handle goes into a [`crate::Mesh`] component.
    pub fn add_mesh(&mut self, data: &MeshData) -> Result<MeshHandle> {
        let gpu = self.gpu.clone();
        gpu.scoped("uploading a mesh", || self.meshes.add(&gpu.device, data))?
    }

    /// Frees a mesh's GPU buffers. Entities still naming it are skipped when drawing.
    pub fn remove_mesh(&mut self, handle: MeshHandle) -> Result<()> {
        if self.meshes.remove(handle) { Ok(()) } else { Err(EngineError::InvalidHandle(format!("no mesh {handle:?}"))) }
    }

    /// Uploads a texture with its full mip chain; the handle goes into a material's
    /// [`crate::TextureSlot`]. A copy of the top level is kept for [`Renderer::recover`].
    pub fn add_texture(&mut self, data: &TextureData) -> Result<TextureHandle> {
        let gpu = self.gpu.clone();
        gpu.scoped("uploading a texture", || self.textures.add(&gpu.device, &gpu.queue, data))?
    }

    /// [`Renderer::add_texture`] for data the caller gives away: its top level becomes the CPU
    /// copy the renderer keeps for [`Renderer::recover`] instead of being copied (the model
    /// loader's path: a 2048² texture is 16 MB not copied).
    pub fn add_texture_owned(&mut self, data: TextureData) -> Result<TextureHandle> {
        let gpu = self.gpu.clone();
        gpu.scoped("uploading a texture", || self.textures.add_owned(&gpu.device, &gpu.queue, data))?
    }

    /// The CPU copy of a mesh (what picking tests rays against).
    pub fn mesh_data(&self, handle: MeshHandle) -> Option<&MeshData> {
        self.meshes.get(handle).map(|m| m.source.as_ref())
    }

    /// The CPU copy of a texture's top level (what the reference renderer samples).
    pub fn texture_data(&self, handle: TextureHandle) -> Option<std::sync::Arc<TextureData>> {
        self.textures.get(handle).map(|t| t.source.clone())
    }

    /// Times every following frame's passes on the GPU (timestamp queries), read with
    /// [`Renderer::gpu_timings`]. False, and nothing timed, where the device has no timestamps.
    pub fn enable_gpu_timing(&mut self) -> bool {
        if self.timer.is_none() {
            self.timer = timing::GpuTimer::new(&self.gpu);
        }
        self.timer.is_some()
    }

    /// What each pass of the last frame took on the GPU (waits for that frame), or `None` when
    /// timing is off or no frame was drawn since the last read.
    pub fn gpu_timings(&mut self) -> Result<Option<timing::PassTimings>> {
        let gpu = self.gpu.clone();
        match self.timer.as_mut() {
            Some(timer) => timer.read(&gpu),
            None => Ok(None),
        }
    }

    /// GPU bytes of a mesh's buffers, or `None` for a handle that names none.
    pub fn mesh_bytes(&self, handle: MeshHandle) -> Option<u64> {
        self.meshes.get(handle).map(|m| m.bytes)
    }

    /// GPU bytes of a texture with its mips, or `None` for a handle that names none.
    pub fn texture_bytes(&self, handle: TextureHandle) -> Option<u64> {
        self.textures.get(handle).map(|t| t.bytes)
    }

    /// Frees a texture. Materials still naming it read the slot's neutral default once rebuilt
    /// (a material that read it through a packed texture, `RenderStats::packed_textures`, keeps
    /// that copy until the material is released).
    pub fn remove_texture(&mut self, handle: TextureHandle) -> Result<()> {
        if self.textures.remove(handle) {
            Ok(())
        } else {
            Err(EngineError::InvalidHandle(format!("no texture {handle:?}")))
        }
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
        self.sync_instances(drawables, InstanceChanges::Any)
    }

    /// Writes the changed world matrices of `world`'s drawable entities where nothing else
    /// changed, and says what did: the pass [`crate::systems::upload_instances`] makes first (on
    /// two threads; [`InstanceTable::sync_matrices`]).
    pub(crate) fn sync_instance_matrices(&mut self, world: &hecs::World) -> InstanceChanges {
        self.instances.sync_matrices(world, &self.materials, &self.meshes)
    }

    /// [`Renderer::upload_instances`] knowing what changed ([`Renderer::sync_instance_matrices`]).
    pub(crate) fn sync_instances<'a>(
        &mut self,
        drawables: impl Iterator<Item = (hecs::Entity, MeshHandle, &'a PbrMaterial, &'a glam::Mat4)>,
        changes: InstanceChanges,
    ) -> Result<()> {
        self.gpu.check_lost()?;
        self.instances.sync(
            &self.gpu.device,
            &self.gpu.queue,
            &self.layouts,
            &self.meshes,
            &mut self.textures,
            &mut self.materials,
            drawables,
            changes,
        );
        Ok(())
    }

    /// The material the renderer last uploaded for `entity`.
    pub fn uploaded_material(&self, entity: hecs::Entity) -> Option<&PbrMaterial> {
        self.materials.material(self.instances.material_of(entity)?)
    }

    /// Resource counts and the last frame's figures.
    pub fn stats(&self) -> RenderStats {
        RenderStats {
            meshes: self.meshes.len(),
            textures: self.textures.len(),
            packed_textures: self.textures.packed_len(),
            materials: self.materials.len(),
            material_writes: self.materials.stats.writes,
            instances: self.instances.len(),
            transform_writes: self.instances.stats.transform_writes,
            draw_builds: self.instances.stats.draw_builds,
            buffer_bytes: self.meshes.bytes()
                + self.textures.bytes()
                + self.materials.buffer_bytes()
                + self.instances.buffer_bytes(),
            pbr_pipelines: self.pbr.pipeline_count(),
            tonemap_pipelines: self.tonemap.pipeline_count(),
            cpu_copy_bytes: self.meshes.source_bytes()
                + self.textures.source_bytes()
                + self.environment_maps.cpu.as_ref().map_or(0, |baked| baked.byte_len()),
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
            fresh.meshes = self.meshes.rebuild(device)?;
            fresh.textures = self.textures.rebuild(device, &gpu.queue)?;
            Ok(())
        })??;
        if let Some(baked) = self.environment_maps.cpu.clone() {
            let maps =
                gpu.scoped("restoring the environment on a new device", || IblMaps::upload(device, &gpu.queue, baked))?;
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
        if let Some(o) = &self.offscreen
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
        self.offscreen = Some(Offscreen { texture, view: view.clone() });
        view
    }

    /// Reads the last frame drawn into [`Renderer::offscreen_view`] back to the CPU: the linear
    /// HDR radiance (before exposure and tone mapping) and the tonemapped sRGB image.
    pub fn read_offscreen(&self) -> Result<RenderedImage> {
        let offscreen = self
            .offscreen
            .as_ref()
            .filter(|o| (o.texture.width(), o.texture.height()) == self.size())
            .ok_or_else(|| EngineError::InvalidHandle("no offscreen frame at the current size".into()))?;
        let (width, height) = self.size();
        let ldr = readback::read_texture(&self.gpu, &offscreen.texture, 4)?;
        let hdr_bytes = readback::read_texture(&self.gpu, &self.targets.hdr, 8)?;
        let hdr = hdr_bytes.chunks_exact(2).map(|h| half::f16::from_le_bytes([h[0], h[1]]).to_f32()).collect();
        Ok(RenderedImage { width, height, hdr, ldr })
    }

    /// The UI pass for `format`, created on first use (and again if the format changes).
    pub(crate) fn ui_pass(&mut self, format: wgpu::TextureFormat) -> &mut UiPass {
        if self.ui.as_ref().is_none_or(|ui| ui.format() != format) {
            self.ui = None;
        }
        self.ui.get_or_insert_with(|| UiPass::new(&self.gpu.device, format))
    }
}
