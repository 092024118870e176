//! Shadow pass: the casters' depth into the shadow maps, one render pass a shadow view.
//!
//! - Inputs: the frame's shadow views ([`super::super::shadows::plan`]); group 0, the view's
//!   `CasterView` (a dynamic offset into one buffer of them); group 2, the material (masked and
//!   blended casters only, for their alpha); vertex buffers as the PBR pass's: the mesh's
//!   vertices, and the drawn buffer, whose caster range the instance gather fills after the
//!   visible instances ([`super::super::instances::InstanceTable::shadow_draws`]).
//! - Output: the shadow maps, a `Depth32Float` 2D array with a layer per view (at least two, and
//!   never a multiple of six: `map_layers`), each cleared to 1 and drawn with every
//!   caster, both faces (open meshes cast too; the receiver's biases handle acne), read by the
//!   PBR pass through group 0's `shadows_data`, `shadow_maps` and `shadow_sampler`.
//! - Opaque casters draw with no fragment stage; masked ones discard below the cutoff, blended
//!   ones by a hashed alpha test (`shaders/shadow.wgsl`). A frame whose views and casters are the
//!   last frame's draws nothing: the maps hold.
//! - The same pipelines draw the opaque scene's depth from the camera, a sample a pixel, for
//!   the transmissive draws to march refracted rays against ([`ShadowPass::record_camera`]), and
//!   a pipeline of its own the volumes' far sides from the camera, their normals and depth
//!   ([`ShadowPass::record_volumes`]: `vs_volume`, `fs_volume`); in frames with something
//!   transmissive only (`passes/transmission.rs`).

use std::collections::HashMap;

use glam::Mat4;

use super::super::bindings::{SceneLayouts, buffer_entry};
use super::super::scene::GpuScene;
use super::super::shadows::ShadowCaster;
use super::super::targets::DEPTH_FORMAT;
use super::super::uniforms::{
    CASTER_VIEW_STRIDE, CasterView, MAX_SHADOW_VIEWS, ShadowUniforms, ShadowView, instance_layout, vertex_layout,
};
use super::super::{UniformSlot, passes::pbr::PipelineKey};
use super::{Draw, DrawBinder};
use crate::gpu::shaders;
use crate::settings::ShadowSettings;

/// What distinguishes one shadow pipeline from another: how the caster's alpha is tested, and
/// how its base colour texture is read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ShadowKey {
    /// 0 opaque (depth only), 1 masked, 2 blended (`CASTER_ALPHA` in `shadow.wgsl`).
    pub alpha: u8,
    /// The `TEXTURES`, `UV1_SLOTS` and `UV_TRANSFORMS` bits of the base colour slot (0 when opaque).
    pub textures: u32,
    /// Slot 0 reads `TEXCOORD_1`.
    pub uv1: u32,
    /// Slot 0 has a texture transform.
    pub uv_transformed: u32,
}

impl ShadowKey {
    /// The shadow variant of a PBR draw's pipeline.
    pub fn of(key: PipelineKey) -> Self {
        let alpha = if key.blend {
            2
        } else if key.masked {
            1
        } else {
            return Self { alpha: 0, textures: 0, uv1: 0, uv_transformed: 0 };
        };
        Self {
            alpha,
            // Bit 0: the base colour slot (`TEXTURE_BASE_COLOR` in `common/material.wgsl`).
            textures: key.textures & 1,
            uv1: key.uv1 & 1,
            uv_transformed: key.uv_transformed & 1,
        }
    }
}

/// The caster-views slot of the camera, past the shadow views': the view
/// [`ShadowPass::record_camera`] draws from.
const CAMERA_SLOT: u64 = MAX_SHADOW_VIEWS as u64;

/// The format of the volumes' far sides' normals ([`ShadowPass::record_volumes`]; renderable
/// on every backend, as a 32-bit float colour format is not on GL).
pub const VOLUME_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// The shadow maps: one depth layer a view.
#[derive(Debug)]
struct Maps {
    texture: wgpu::Texture,
    /// The whole array, as the PBR pass samples it.
    array: wgpu::TextureView,
    /// One view a layer, as the shadow pass draws into it.
    layers: Vec<wgpu::TextureView>,
}

/// The shadow pass: its maps, their sampler and uniforms, the caster views and the pipelines.
#[derive(Debug)]
pub struct ShadowPass {
    /// By `ShadowKey::textures`: the module without and with the base colour's texture.
    modules: [wgpu::ShaderModule; 2],
    opaque_layout: wgpu::PipelineLayout,
    /// By `ShadowKey::textures`, for masked and blended casters: group 2 is the material's
    /// shadow bind group (`MaterialCache::shadow_bind_group`).
    alpha_layouts: [wgpu::PipelineLayout; 2],
    views_buffer: wgpu::Buffer,
    views_bind_group: wgpu::BindGroup,
    pipelines: HashMap<ShadowKey, wgpu::RenderPipeline>,
    /// The transmissive volumes' far sides from the camera (`vs_volume`, `fs_volume`), made by
    /// the first frame with something transmissive.
    volume_pipeline: Option<wgpu::RenderPipeline>,
    maps: Maps,
    /// The comparison sampler the PBR pass reads the maps with.
    pub(crate) sampler: wgpu::Sampler,
    /// `ShadowUniforms`, group 0's `shadows_data`.
    pub(crate) uniforms: UniformSlot<ShadowUniforms>,
    /// The views last drawn and the draws they were drawn with (instance draw builds): equal
    /// this frame, nothing is drawn.
    drawn: Option<(Vec<Mat4>, u64)>,
    /// The views this frame draws (0 when no light casts).
    views: u32,
    /// The caster views' bytes as they are written (kept for its allocation).
    scratch: Vec<u8>,
}

impl ShadowPass {
    /// The pass on `device`, with two 1x1 layers until a light casts.
    pub fn new(device: &wgpu::Device, layouts: &SceneLayouts) -> Self {
        let modules = [0, 1].map(|slots| shaders::SHADOW.create_for(device, slots));
        let view_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow::view_layout"),
            entries: &[buffer_entry::<CasterView>(
                0,
                wgpu::ShaderStages::VERTEX,
                wgpu::BufferBindingType::Uniform,
                true,
            )],
        });
        let opaque_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow::opaque_layout"),
            bind_group_layouts: &[Some(&view_layout)],
            immediate_size: 0,
        });
        let alpha_layouts = [0, 1].map(|slots| {
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("shadow::alpha_layout"),
                bind_group_layouts: &[Some(&view_layout), None, Some(&layouts.material(device, slots))],
                immediate_size: 0,
            })
        });
        let views_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("shadow::views"),
            size: CASTER_VIEW_STRIDE * (CAMERA_SLOT + 1),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let views_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow::views_bind_group"),
            layout: &view_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &views_buffer,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<CasterView>() as u64),
                }),
            }],
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow::sampler"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        Self {
            modules,
            opaque_layout,
            alpha_layouts,
            views_buffer,
            views_bind_group,
            pipelines: HashMap::new(),
            volume_pipeline: None,
            maps: Maps::new(device, 1, 2),
            sampler,
            uniforms: UniformSlot::new(device, "shadow::uniforms"),
            drawn: None,
            views: 0,
            scratch: Vec::new(),
        }
    }

    /// The maps as the PBR pass samples them.
    pub fn maps(&self) -> &wgpu::TextureView {
        &self.maps.array
    }

    /// Bytes of the shadow maps.
    pub fn bytes(&self) -> u64 {
        let t = &self.maps.texture;
        u64::from(t.width()) * u64::from(t.height()) * u64::from(t.depth_or_array_layers()) * 4
    }

    /// Number of pipeline variants built so far.
    pub fn pipeline_count(&self) -> usize {
        self.pipelines.len()
    }

    /// Gets the frame's `views` of `casters` ready to draw: the maps (re)made where their size or
    /// layer count fall short (true: the frame bind group must be made again), the uniforms
    /// (views, each light's cascade splits) and caster views written, the pipelines of `draws`
    /// built.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        settings: &ShadowSettings,
        (casters, views): (&[ShadowCaster], &[ShadowView]),
        draws: &[Draw],
    ) -> bool {
        let size = settings.size();
        let layers = map_layers(views.len() as u32);
        let t = &self.maps.texture;
        let remade = !views.is_empty() && (t.width() != size || t.depth_or_array_layers() < layers);
        if remade {
            self.maps = Maps::new(device, size, layers);
            self.drawn = None;
        }
        self.views = views.len() as u32;
        let mut uniforms: ShadowUniforms = bytemuck::Zeroable::zeroed();
        uniforms.depth_bias = ShadowSettings::bias(settings.depth_bias);
        uniforms.normal_bias = ShadowSettings::bias(settings.normal_bias);
        uniforms.texel_uv = 1.0 / self.maps.texture.width() as f32;
        uniforms.views[..views.len()].copy_from_slice(views);
        for caster in casters {
            let mut splits = [f32::MAX; 4];
            let first = caster.first_view as usize;
            for (c, split) in splits.iter_mut().enumerate().take(caster.views.min(4) as usize) {
                *split = views.get(first + c).map_or(f32::MAX, |v| v.split);
            }
            if let Some(slot) = uniforms.splits.get_mut(caster.light as usize) {
                *slot = glam::Vec4::from_array(splits);
            }
        }
        self.uniforms.update(queue, uniforms);
        if !self.holds(views) {
            let bytes = &mut self.scratch;
            bytes.clear();
            bytes.resize(CASTER_VIEW_STRIDE as usize * views.len(), 0);
            for (i, v) in views.iter().enumerate() {
                let at = i * CASTER_VIEW_STRIDE as usize;
                bytes[at..at + 64].copy_from_slice(bytemuck::bytes_of(&CasterView { view_proj: v.view_proj }));
            }
            if !bytes.is_empty() {
                queue.write_buffer(&self.views_buffer, 0, bytes);
            }
        }
        self.build_pipelines(device, draws);
        remade
    }

    /// Builds the pipelines of `draws` that are not built yet.
    fn build_pipelines(&mut self, device: &wgpu::Device, draws: &[Draw]) {
        for draw in draws {
            let key = ShadowKey::of(draw.key);
            if !self.pipelines.contains_key(&key) {
                let pipeline = self.create_pipeline(device, key);
                self.pipelines.insert(key, pipeline);
            }
        }
    }

    fn create_pipeline(&self, device: &wgpu::Device, key: ShadowKey) -> wgpu::RenderPipeline {
        let label = format!(
            "shadow::pipeline(alpha={}, textures={}, uv1={}, uv_transformed={})",
            key.alpha, key.textures, key.uv1, key.uv_transformed
        );
        let constants = [
            ("CASTER_ALPHA", f64::from(key.alpha)),
            ("TEXTURES", f64::from(key.textures)),
            ("UV1_SLOTS", f64::from(key.uv1)),
            ("UV_TRANSFORMS", f64::from(key.uv_transformed)),
        ];
        let alpha = key.alpha != 0;
        let textured = (key.textures & 1) as usize;
        let module = &self.modules[textured];
        let layout = if alpha { &self.alpha_layouts[textured] } else { &self.opaque_layout };
        let fragment = alpha.then(|| wgpu::FragmentState {
            module,
            entry_point: Some("fs_main"),
            compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
            targets: &[],
        });
        depth_pipeline(device, (&label, layout), (module, "vs_main"), wgpu::CompareFunction::Less, fragment)
    }

    /// Draws every caster into each view's layer, unless the views and the draws are the ones
    /// the maps already hold.
    pub fn record(&mut self, scene: &GpuScene, encoder: &mut wgpu::CommandEncoder, views: &[ShadowView]) {
        let builds = scene.instances.stats.draw_builds;
        if views.is_empty() || (self.holds(views) && self.drawn.as_ref().is_some_and(|(_, b)| *b == builds)) {
            return;
        }
        for (i, layer) in self.maps.layers.iter().take(views.len()).enumerate() {
            self.draw_depth(scene, encoder, (layer, i as u64), &scene.instances.shadow_draws);
        }
        let (matrices, drawn_builds) = self.drawn.get_or_insert_with(|| (Vec::new(), 0));
        matrices.clear();
        matrices.extend(views.iter().map(|v| v.view_proj));
        *drawn_builds = builds;
    }

    /// Gets the camera's depth passes ready to draw ([`Self::record_camera`],
    /// [`Self::record_volumes`]): the camera's view (`view_proj`) written, the pipelines of the
    /// opaque `draws` and the volumes' pipeline built.
    pub fn prepare_camera(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, view_proj: Mat4, draws: &[Draw]) {
        let offset = CAMERA_SLOT * CASTER_VIEW_STRIDE;
        queue.write_buffer(&self.views_buffer, offset, bytemuck::bytes_of(&CasterView { view_proj }));
        self.build_pipelines(device, draws);
        if self.volume_pipeline.is_none() {
            self.volume_pipeline = Some(self.create_volume_pipeline(device));
        }
    }

    /// Draws the depth of `draws` from the camera ([`Self::prepare_camera`]) into `target`,
    /// cleared to 1 (the background) first: the opaque scene's depth the transmissive draws
    /// march their refracted rays against (both faces, as a caster's).
    pub fn record_camera(
        &self,
        scene: &GpuScene,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        draws: &[Draw],
    ) {
        self.draw_depth(scene, encoder, (target, CAMERA_SLOT), draws);
    }

    /// Draws the far side of the volumes among `draws` (transmissive, with a thickness: not thin
    /// walls) from the camera into `target` and `depth` (each pixel's farthest such surface: its
    /// outward world normal, [`VOLUME_FORMAT`], and its depth; both cleared to 0, none): where
    /// the refracted rays leave the volumes.
    pub fn record_volumes(
        &self,
        scene: &GpuScene,
        encoder: &mut wgpu::CommandEncoder,
        (target, depth): (&wgpu::TextureView, &wgpu::TextureView),
        draws: &[Draw],
    ) {
        let Some(pipeline) = &self.volume_pipeline else { return };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("shadow::volumes"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                resolve_target: None,
                depth_slice: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: depth,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0.0), store: wgpu::StoreOp::Store }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &self.views_bind_group, &[(CAMERA_SLOT * CASTER_VIEW_STRIDE) as u32]);
        pass.set_vertex_buffer(1, scene.instances.drawn_buffer().slice(..));
        let mut binder = DrawBinder::new();
        let volume =
            |d: &&Draw| d.key.transmission && scene.materials.material(d.material).is_some_and(|m| m.thickness > 0.0);
        for draw in draws.iter().filter(volume) {
            let Some(mesh) = scene.meshes.get(draw.mesh) else { continue };
            binder.draw(&mut pass, ((), pipeline), None, (draw.mesh, mesh), draw.instances.clone());
        }
    }

    /// The far sides' pipeline: both faces, the farthest kept (depth test Greater).
    fn create_volume_pipeline(&self, device: &wgpu::Device) -> wgpu::RenderPipeline {
        let module = &self.modules[0];
        let fragment = wgpu::FragmentState {
            module,
            entry_point: Some("fs_volume"),
            compilation_options: Default::default(),
            targets: &[Some(VOLUME_FORMAT.into())],
        };
        let label = ("shadow::volume_pipeline", &self.opaque_layout);
        depth_pipeline(device, label, (module, "vs_volume"), wgpu::CompareFunction::Greater, Some(fragment))
    }

    /// One render pass: `draws` from the caster view in `slot` into `target`, cleared to 1.
    fn draw_depth(
        &self,
        scene: &GpuScene,
        encoder: &mut wgpu::CommandEncoder,
        (target, slot): (&wgpu::TextureView, u64),
        draws: &[Draw],
    ) {
        let (meshes, materials) = (&scene.meshes, &scene.materials);
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("shadow::pass"),
            color_attachments: &[],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: target,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &self.views_bind_group, &[(slot * CASTER_VIEW_STRIDE) as u32]);
        pass.set_vertex_buffer(1, scene.instances.drawn_buffer().slice(..));
        let mut binder = DrawBinder::new();
        for draw in draws {
            let key = ShadowKey::of(draw.key);
            let (Some(mesh), Some(pipeline)) = (meshes.get(draw.mesh), self.pipelines.get(&key)) else { continue };
            // Only masked and blended casters read their material (for the alpha).
            let material = match key.alpha {
                0 => None,
                _ => match materials.shadow_bind_group(draw.material) {
                    Some(group) => Some((draw.material, group)),
                    None => continue,
                },
            };
            binder.draw(&mut pass, (key, pipeline), material, (draw.mesh, mesh), draw.instances.clone());
        }
    }

    /// Whether the maps were last drawn from `views` (their matrices, in order).
    fn holds(&self, views: &[ShadowView]) -> bool {
        self.drawn
            .as_ref()
            .is_some_and(|(m, _)| m.len() == views.len() && m.iter().zip(views).all(|(a, v)| *a == v.view_proj))
    }

    /// Forgets what the maps hold (after a frame that failed): the next frame draws them.
    pub fn invalidate(&mut self) {
        self.drawn = None;
    }

    /// The views this frame draws.
    pub fn view_count(&self) -> u32 {
        self.views
    }
}

/// A pipeline that draws depth ([`DEPTH_FORMAT`], written, tested by `compare`) over the PBR
/// pass's vertex buffers, both faces of every triangle, with the vertex entry point `vertex` of
/// `module` and `fragment` if any: the casters' (`vs_main`) and the volumes' far sides'
/// (`vs_volume`).
fn depth_pipeline(
    device: &wgpu::Device,
    (label, layout): (&str, &wgpu::PipelineLayout),
    (module, vertex): (&wgpu::ShaderModule, &str),
    compare: wgpu::CompareFunction,
    fragment: Option<wgpu::FragmentState<'_>>,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some(vertex),
            compilation_options: Default::default(),
            buffers: &[Some(vertex_layout()), Some(instance_layout())],
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            cull_mode: None,
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(compare),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment,
        multiview_mask: None,
        cache: None,
    })
}

/// The layers of a shadow-map array for `views` views. OpenGL (wgpu's GLES backend) makes a
/// square one-layer texture a plain 2D texture and one with a multiple of six layers a cube map
/// (a cube array), neither of which a 2D-array view can read: so at least two, and never a
/// multiple of six (one point light alone has six views). Pinned by the point-light test of
/// `tests/tests/shadows.rs`, run on GL in CI.
fn map_layers(views: u32) -> u32 {
    let layers = views.max(2);
    if layers.is_multiple_of(6) { layers + 1 } else { layers }
}

impl Maps {
    fn new(device: &wgpu::Device, size: u32, layers: u32) -> Self {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow::maps"),
            size: wgpu::Extent3d { width: size, height: size, depth_or_array_layers: layers },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: DEPTH_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let array = texture.create_view(&wgpu::TextureViewDescriptor {
            label: Some("shadow::maps_array"),
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        let layers = (0..layers)
            .map(|layer| {
                texture.create_view(&wgpu::TextureViewDescriptor {
                    label: Some("shadow::map_layer"),
                    dimension: Some(wgpu::TextureViewDimension::D2),
                    base_array_layer: layer,
                    array_layer_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
        Self { texture, array, layers }
    }
}
