//! PBR forward pass.
//!
//! - Inputs: group 0 (frame: camera, lights), group 1 (environment), group 2 (material uniforms
//!   and five texture/sampler pairs); vertex buffer 0, the mesh's [`crate::assets::Vertex`]es
//!   (u32 index buffer); vertex buffer 1, the drawn instances' matrices in draw order, one
//!   `InstanceData` an instance ([`super::super::instances`]). One instanced draw per batch.
//! - Output: the scene pass. Clears the scene's HDR colour (multisampled when MSAA is on) to
//!   transparent black and a `Depth32Float` depth buffer, draws the opaque and masked geometry
//!   (alpha 1), then the blended geometry over it. So the colour is premultiplied radiance with
//!   its coverage in alpha, and the tonemap pass resolves it and composites the background
//!   under it ([`super::TonemapPass`]): the sky is shaded once a pixel, only where uncovered.
//! - Pipelines are variants keyed by [`PipelineKey`] (blending, culling, winding, alpha test, the
//!   texture slots in use) and by [`FrameVariant`] (whether the environment lights the scene, the
//!   shading settings, the frame's lights), built on first use.
//!   What a variant leaves out is compiled out of its shader (WGSL `override` constants), since a
//!   software rasteriser pays for both sides of every branch.
//!   Opaque and masked draws come first in pipeline/material/mesh order, blended ones after, back
//!   to front.

use std::collections::HashMap;

use super::super::bindings::{ENVIRONMENT, FRAME, SCENE_COPY, SCENE_COPY_MODULE, SLOT_BITS, SceneLayouts};
use super::super::frame::PassContext;
#[cfg(doc)]
use super::super::instances::InstanceTable;
#[cfg(doc)]
use super::super::materials::texture_flags;
use super::super::targets::{DEPTH_FORMAT, HDR_FORMAT};
use super::super::uniforms::{instance_layout, vertex_layout};
use super::{DYNAMIC, DrawBinder};
use crate::ecs::MeshHandle;
use crate::gpu::shaders;
use crate::settings::RenderSettings;

/// What distinguishes one PBR pipeline from another.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct PipelineKey {
    /// Alpha blending, depth writes off.
    pub blend: bool,
    /// No back-face culling.
    pub double_sided: bool,
    /// Clockwise front faces: the world matrix mirrors (negative determinant).
    pub mirrored: bool,
    /// Alpha-tested (`AlphaMode::Mask`): the only variant whose shader can discard.
    pub masked: bool,
    /// `KHR_materials_unlit`: the base colour is the radiance. Like `blend` and `double_sided`,
    /// a constant of the shader (a storage read per pixel on llvmpipe otherwise).
    pub unlit: bool,
    /// The material's texture slots that hold a texture ([`texture_flags`]): the shader samples
    /// only these. Software rasterisers run both sides of a branch, so an empty slot skipped at
    /// run time still cost its sample on every pixel; here it is compiled out. With
    /// [`OCCLUSION_IN_METALLIC_ROUGHNESS`] set, occlusion has no sample of its own: it is the
    /// metallic-roughness texel's R ([`MaterialCache::variant`]).
    ///
    /// [`OCCLUSION_IN_METALLIC_ROUGHNESS`]: super::super::materials::OCCLUSION_IN_METALLIC_ROUGHNESS
    /// [`MaterialCache::variant`]: super::super::materials::MaterialCache::variant
    pub textures: u32,
    /// Of the sampled slots, those that read `TEXCOORD_1` (bit i for slot i) and those with a
    /// `KHR_texture_transform` other than the identity: the shader picks each slot's UV set and
    /// applies its transform only where these say (a per-pixel select and two dot products a
    /// slot were about 8 ms of the helmet's scene pass on lavapipe).
    pub uv1: u32,
    /// Of the sampled slots, those with a non-identity `KHR_texture_transform` (bit i for slot i).
    pub uv_transformed: u32,
    /// `KHR_materials_clearcoat` with a coat: the variant with the coat's lobe (`CLEARCOAT`);
    /// without it the coat's code, samples and lookups are compiled out.
    pub clearcoat: bool,
    /// `KHR_materials_anisotropy` with a strength: the variant with the anisotropic specular
    /// lobe (`ANISOTROPY`).
    pub anisotropy: bool,
    /// `KHR_materials_iridescence` with a factor: the variant whose Fresnel has the thin film's
    /// interference (`IRIDESCENCE`).
    pub iridescence: bool,
    /// `KHR_materials_sheen` with a colour: the variant with the sheen's Charlie lobe over the
    /// material, which it scales by what the sheen's albedo leaves (`SHEEN`).
    pub sheen: bool,
    /// `KHR_materials_transmission` with a factor: the variant that reads the opaque scene behind
    /// the surface from the frame's copy of it (`TRANSMISSION`, group 3: [`SCENE_COPY`]), drawn
    /// after that copy is taken.
    pub transmission: bool,
    /// `KHR_materials_diffuse_transmission` with a factor: the variant with the Lambertian BTDF,
    /// lit from behind by the lights and by the environment's irradiance about -N
    /// (`DIFFUSE_TRANSMISSION`).
    pub diffuse_transmission: bool,
}

/// What the PBR pipelines of a frame share: whether the environment lights the scene (when its
/// maps are black, [`crate::ibl::IblMaps::lights`], the three environment lookups are compiled
/// out), and the shading settings (visibility, mode, diffuse, multiscatter: the frame uniforms'
/// `shading`) as constants, or [`DYNAMIC`] each where a wipe shows two settings and
/// the shader reads them per pixel. As constants, the shader holds only the mode, the
/// visibility term and the diffuse lobe in use, where a software rasteriser ran them all. And the
/// frame's lights ([`LightSet`]), the same on both sides of a wipe.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FrameVariant {
    /// Whether the environment lights the scene (false: its lookups are compiled out).
    pub environment: bool,
    /// Shader ids of visibility, mode, diffuse, multiscatter; each [`DYNAMIC`] when read per pixel.
    pub shading: [u8; 4],
    /// The frame's lights.
    pub lights: LightSet,
    /// How the frame's shadows are read.
    pub shadows: ShadowVariant,
}

/// The frame's shadows as the PBR variants hold them: the filter (`ShadowFilter::shader_id`, 0
/// when no light casts: the shadow code is compiled out), which of the first
/// [`LightSet::CONSTANT_COUNT`] lights cast (bit i for light i; [`DYNAMIC`] where the light count
/// is read from the buffer, and then each light's `shadow_view` is), and a directional light's
/// cascade count. As constants, a light that casts nothing costs no lookup of its shadow view,
/// and the cascade loop has a fixed trip count (on llvmpipe a storage read is a load a lane).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct ShadowVariant {
    /// `SHADOW_FILTER`: 0 none, else the filter's shader id.
    pub filter: u8,
    /// `SHADOW_LIGHTS`: the casting lights' bits, or [`DYNAMIC`].
    pub lights: u8,
    /// `SHADOW_CASCADES`.
    pub cascades: u8,
}

impl ShadowVariant {
    /// The variant for `casters` (none: no shadows) of the frame's `lights`, with `settings`.
    pub fn new(
        settings: &crate::settings::ShadowSettings,
        lights: LightSet,
        casters: Option<&[super::super::shadows::ShadowCaster]>,
    ) -> Self {
        let Some(casters) = casters.filter(|c| settings.enabled && !c.is_empty()) else { return Self::default() };
        let mask = if lights.count == DYNAMIC {
            DYNAMIC
        } else {
            casters.iter().filter(|c| c.light < 8).fold(0u8, |m, c| m | 1 << c.light)
        };
        Self { filter: settings.filter.shader_id() as u8, lights: mask, cascades: settings.cascade_count() as u8 }
    }
}

/// The frame's lights as the PBR variants hold them: how many ([`DYNAMIC`] above
/// [`LightSet::CONSTANT_COUNT`]: then read from the light buffer) and which kinds occur (bit
/// `1 << kind`, the shader's `LIGHT_*`). As constants the light loop has a fixed trip count and
/// no code for a kind that is absent, where a software rasteriser ran the point and spot
/// attenuation for every sun, on every pixel (the helmet's scene pass: about a tenth).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct LightSet {
    /// Number of lights, or [`DYNAMIC`] above [`LightSet::CONSTANT_COUNT`].
    pub count: u8,
    /// The light kinds present, bit `1 << kind` per shader kind id.
    pub kinds: u8,
}

impl LightSet {
    /// Most lights whose count is a constant: each count up to it is a variant of its own (built
    /// on first use); more lights share one variant that reads the count.
    pub const CONSTANT_COUNT: usize = 4;

    /// The set of lights of these kinds (shader ids: 0 directional, 1 point, 2 spot), in order.
    pub fn of(kinds: impl IntoIterator<Item = u32>) -> Self {
        let (count, kinds) = kinds.into_iter().fold((0usize, 0u8), |(n, mask), kind| (n + 1, mask | 1 << kind));
        let count = if count > Self::CONSTANT_COUNT { DYNAMIC } else { count as u8 };
        Self { count, kinds }
    }
}

impl FrameVariant {
    /// The variant for `settings` under maps that do or do not light the scene, the frame's
    /// `lights` and those of them that cast (`None`: no shadow views this frame); `per_pixel` (a
    /// wipe, the probe) reads the shading settings per pixel.
    pub fn new(
        settings: &RenderSettings,
        environment: bool,
        lights: LightSet,
        casters: Option<&[super::super::shadows::ShadowCaster]>,
        per_pixel: bool,
    ) -> Self {
        let shading = if per_pixel {
            [DYNAMIC; 4]
        } else {
            [
                settings.visibility.shader_id() as u8,
                settings.mode.shader_id() as u8,
                settings.diffuse.shader_id() as u8,
                settings.environment.multiscatter as u8,
            ]
        };
        let shadows = ShadowVariant::new(&settings.shadows, lights, casters);
        Self { environment, shading, lights, shadows }
    }
}

type VariantKey = (PipelineKey, FrameVariant);

/// One instanced draw: a mesh with a material, for the instances at `instances` in the drawn
/// buffer (and the visible-index list it was gathered through).
#[derive(Clone, Debug, PartialEq)]
pub struct Draw {
    /// The pipeline variant it draws with.
    pub key: PipelineKey,
    /// The material's id in the [`MaterialCache`](super::super::materials::MaterialCache).
    pub material: u32,
    /// The mesh drawn.
    pub mesh: MeshHandle,
    /// The instance range in the drawn-instance buffer, passed to `draw_indexed` as is.
    pub instances: std::ops::Range<u32>,
}

/// The PBR forward pass: its shader, pipeline layout and pipeline variants, built on first use.
#[derive(Debug)]
pub struct PbrPass {
    /// The module and pipeline layout of each set of sampled texture slots
    /// (`bindings::material::wgsl`, `SceneLayouts::material`), with [`SCENE_COPY_MODULE`] for
    /// the transmissive variants' (which bind the scene copy as group 3), made on first use.
    modules: HashMap<u32, (wgpu::ShaderModule, wgpu::PipelineLayout)>,
    samples: u32,
    pipelines: HashMap<VariantKey, wgpu::RenderPipeline>,
}

impl PbrPass {
    /// A pass drawing into targets of `samples` samples per pixel (MSAA; 1 for none); no pipelines
    /// are built yet.
    pub fn new(samples: u32) -> Self {
        Self { modules: HashMap::new(), samples, pipelines: HashMap::new() }
    }

    /// Number of pipeline variants built so far.
    pub fn pipeline_count(&self) -> usize {
        self.pipelines.len()
    }

    /// Builds the pipelines for `keys` in the frame variant `frame`, where they do not exist yet.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        layouts: &SceneLayouts,
        keys: impl IntoIterator<Item = PipelineKey>,
        frame: FrameVariant,
    ) {
        for key in keys {
            if self.pipelines.contains_key(&(key, frame)) {
                continue;
            }
            let slots = key.textures & SLOT_BITS;
            let module_key = if key.transmission { slots | SCENE_COPY_MODULE } else { slots };
            let (module, layout) = self.modules.entry(module_key).or_insert_with(|| {
                let material = layouts.material(device, slots);
                let groups = [&layouts.frame, &layouts.environment, &material, &layouts.scene_copy];
                let count = if key.transmission { 4 } else { 3 };
                let bind_group_layouts: Vec<_> = groups[..count].iter().map(|g| Some(*g)).collect();
                let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                    label: Some("pbr::pipeline_layout"),
                    bind_group_layouts: &bind_group_layouts,
                    immediate_size: 0,
                });
                (shaders::PBR.create_for(device, module_key), layout)
            });
            let pipeline = Self::create_pipeline(device, (module, layout), self.samples, key, frame);
            self.pipelines.insert((key, frame), pipeline);
        }
    }

    /// The values of `pbr.wgsl`'s pipeline constants (its WGSL `override`s, by name) in the
    /// variant for `key` in frame variant `frame`; every override is set (`tests/tests/shaders.rs`).
    pub fn pipeline_constants(key: PipelineKey, frame: FrameVariant) -> [(&'static str, f64); 23] {
        let [visibility, mode, diffuse, multiscatter] = frame.shading.map(f64::from);
        let flag = |on: bool| if on { 1.0 } else { 0.0 };
        [
            ("ALPHA_TEST", flag(key.masked)),
            ("BLEND", flag(key.blend)),
            ("DOUBLE_SIDED", flag(key.double_sided)),
            ("UNLIT", flag(key.unlit)),
            ("CLEARCOAT", flag(key.clearcoat)),
            ("ANISOTROPY", flag(key.anisotropy)),
            ("IRIDESCENCE", flag(key.iridescence)),
            ("SHEEN", flag(key.sheen)),
            ("TRANSMISSION", flag(key.transmission)),
            ("DIFFUSE_TRANSMISSION", flag(key.diffuse_transmission)),
            ("TEXTURES", f64::from(key.textures)),
            ("UV1_SLOTS", f64::from(key.uv1)),
            ("UV_TRANSFORMS", f64::from(key.uv_transformed)),
            ("ENVIRONMENT", flag(frame.environment)),
            ("VISIBILITY", visibility),
            ("MODE", mode),
            ("DIFFUSE", diffuse),
            ("MULTISCATTER", multiscatter),
            ("LIGHT_COUNT", f64::from(frame.lights.count)),
            ("LIGHT_KINDS", f64::from(frame.lights.kinds)),
            ("SHADOW_FILTER", f64::from(frame.shadows.filter)),
            ("SHADOW_LIGHTS", f64::from(frame.shadows.lights)),
            ("SHADOW_CASCADES", f64::from(frame.shadows.cascades)),
        ]
    }

    fn create_pipeline(
        device: &wgpu::Device,
        (module, layout): (&wgpu::ShaderModule, &wgpu::PipelineLayout),
        samples: u32,
        key: PipelineKey,
        frame: FrameVariant,
    ) -> wgpu::RenderPipeline {
        let label = format!(
            "pbr::pipeline(blend={}, double_sided={}, mirrored={}, masked={}, unlit={}, clearcoat={}, anisotropy={}, iridescence={}, sheen={}, transmission={}, diffuse_transmission={}, textures={:020b}, uv1={:019b}, uv_transformed={:019b}, environment={}, shading={:?}, lights={:?}, shadows={:?})",
            key.blend,
            key.double_sided,
            key.mirrored,
            key.masked,
            key.unlit,
            key.clearcoat,
            key.anisotropy,
            key.iridescence,
            key.sheen,
            key.transmission,
            key.diffuse_transmission,
            key.textures,
            key.uv1,
            key.uv_transformed,
            frame.environment,
            frame.shading,
            frame.lights,
            frame.shadows
        );
        let constants = Self::pipeline_constants(key, frame);
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(&label),
            layout: Some(layout),
            vertex: wgpu::VertexState {
                module,
                entry_point: Some("vs_main"),
                // The vertex stage reads TRANSMISSION (the instance's scale for a volume).
                compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
                buffers: &[Some(vertex_layout()), Some(instance_layout())],
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                front_face: if key.mirrored { wgpu::FrontFace::Cw } else { wgpu::FrontFace::Ccw },
                cull_mode: if key.double_sided { None } else { Some(wgpu::Face::Back) },
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(!key.blend),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState { count: samples, ..Default::default() },
            fragment: Some(wgpu::FragmentState {
                module,
                entry_point: Some("fs_main"),
                compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
                targets: &[Some(wgpu::ColorTargetState {
                    format: HDR_FORMAT,
                    // Straight alpha: the shader outputs unpremultiplied radiance and coverage.
                    blend: key.blend.then_some(wgpu::BlendState::ALPHA_BLENDING),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
    }

    /// Draws the scene's visible instances ([`InstanceTable::prepare_draws`]'s draws) into
    /// the frame's scene target with the pipelines of `variant` (call [`Self::prepare`] first):
    /// `which` of them, [`Draws::All`] in one pass, or in two around the copy of the opaque
    /// scene that transmissive surfaces read ([`Draws::Opaque`], then [`Draws::Late`], which
    /// loads what the first left and binds `scene_copy` as group 3).
    pub fn record(
        &self,
        ctx: &PassContext<'_>,
        encoder: &mut wgpu::CommandEncoder,
        (variant, which): (FrameVariant, Draws<'_>),
        timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        let (targets, scene) = (ctx.targets, ctx.scene);
        let (meshes, materials, draws) = (&scene.meshes, &scene.materials, &scene.instances.draws);
        let split = scene.instances.opaque_draws.min(draws.len());
        let (draws, first, last) = match which {
            Draws::All => (&draws[..], true, true),
            Draws::Opaque => (&draws[..split], true, false),
            Draws::Late(_) => (&draws[split..], false, true),
        };
        let load = |clear| if first { wgpu::LoadOp::Clear(clear) } else { wgpu::LoadOp::Load };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("pbr::pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &targets.scene,
                depth_slice: None,
                // Only where the tonemap pass cannot resolve (targets::resolve_in_tonemap).
                resolve_target: targets.resolved.as_ref(),
                ops: wgpu::Operations { load: load(wgpu::Color::TRANSPARENT), store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &targets.depth,
                depth_ops: Some(wgpu::Operations {
                    load: if first { wgpu::LoadOp::Clear(1.0) } else { wgpu::LoadOp::Load },
                    // Kept only for the late draws' pass.
                    store: if last { wgpu::StoreOp::Discard } else { wgpu::StoreOp::Store },
                }),
                stencil_ops: None,
            }),
            timestamp_writes: timestamps,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(FRAME, ctx.frame, &[]);
        pass.set_bind_group(ENVIRONMENT, &scene.environment_bind_group, &[]);
        if let Draws::Late(Some(copy)) = which {
            pass.set_bind_group(SCENE_COPY, copy, &[]);
        }
        pass.set_vertex_buffer(1, scene.instances.drawn_buffer().slice(..));
        // Opaque and masked draws come first, blended and transmissive ones after
        // (InstanceTable::prepare_draws).
        let mut binder = DrawBinder::new();
        for draw in draws {
            let (Some(mesh), Some(material), Some(pipeline)) =
                (meshes.get(draw.mesh), materials.bind_group(draw.material), self.pipelines.get(&(draw.key, variant)))
            else {
                continue;
            };
            // A transmissive draw with no copy of the scene to read is not drawn.
            if draw.key.transmission && !matches!(which, Draws::Late(Some(_))) {
                continue;
            }
            let material = Some((draw.material, material));
            binder.draw(&mut pass, (draw.key, pipeline), material, (draw.mesh, mesh), draw.instances.clone());
        }
    }
}

/// Which of the frame's draws a PBR pass records ([`PbrPass::record`]).
#[derive(Clone, Copy, Debug)]
pub enum Draws<'a> {
    /// Every draw, in one pass (a frame with nothing transmissive).
    All,
    /// The opaque and masked draws that do not transmit, into cleared targets.
    Opaque,
    /// The blended and transmissive draws over what [`Draws::Opaque`] left, with the scene copy's
    /// bind group (group 3) the transmissive ones read.
    Late(Option<&'a wgpu::BindGroup>),
}
