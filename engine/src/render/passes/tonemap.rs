//! Tonemap pass, fused with the MSAA resolve and the background (one fullscreen pass: on a
//! software rasteriser each is a full read and write of the frame).
//!
//! - Inputs: groups 0 and 1 (frame and environment: the view ray and the sky, for the background),
//!   group 2 = the scene colour (`Rgba16Float`, multisampled when MSAA is on, read unresolved with
//!   `textureLoad`) and `TonemapUniforms` (exposure as 2^EV, operator, encode flag, and the mode's
//!   [`Display`]: radiance goes through exposure and the curve, data views do not).
//! - Per pixel: the mean of the scene's samples, the background (`skybox.wgsl`: sky,
//!   colour or transparent) composited under what they leave uncovered, then the curve.
//! - Outputs: display-referred colour in any 8-bit or float colour format, and the resolved linear
//!   HDR into [`FrameTargets::hdr`]. For `*Srgb` formats the hardware encodes; for linear formats
//!   the shader applies the sRGB transfer function itself, so the image is gamma-correct either
//!   way. The HDR is premultiplied by coverage; the curve acts on the straight colour and the
//!   output is straight (unassociated) alpha, as PNG expects.

use std::collections::HashMap;

use super::super::bindings::tonemap as bindings;
use super::super::bindings::{ENVIRONMENT, FRAME, SceneLayouts, TONEMAP_INPUT, storage_entry, uniform_entry};
use super::super::frame::PassContext;
use super::super::targets::{FrameTargets, HDR_FORMAT};
use super::super::uniforms::{EnvironmentUniforms, TonemapUniforms};
use super::{DYNAMIC, fullscreen_pass, fullscreen_pipeline};

// `fullscreen_pass` binds its groups in order: the frame's, the environment's, the inputs'.
const _: () = assert!(FRAME == 0 && ENVIRONMENT == 1 && TONEMAP_INPUT == 2);
use crate::gpu::shaders;
use crate::settings::{Display, Tonemap};

/// The fullscreen pass that resolves the HDR scene, composites the background under it and
/// applies exposure and the tone curve into the output (and the resolved HDR target).
#[derive(Debug)]
pub struct TonemapPass {
    /// The shader, bind-group layout and pipeline layout for a multisampled scene (true) or a
    /// single-sample one (false).
    variants: [Variant; 2],
    /// Per output format, multisampled scene or not, and variant.
    pipelines: HashMap<(wgpu::TextureFormat, bool, TonemapKey), wgpu::RenderPipeline>,
    /// The scene copy's pipelines (`fs_scene_copy`, into [`HDR_FORMAT`]), by multisampled scene
    /// or not and background ([`Self::record_scene_copy`]).
    copy_pipelines: HashMap<(bool, BackgroundKind), wgpu::RenderPipeline>,
    /// The background [`Self::prepare_scene_copy`] chose for the next copy.
    copy_background: BackgroundKind,
    /// The variant [`Self::prepare`] chose for the next frame.
    key: TonemapKey,
    uniforms: wgpu::Buffer,
    last_uniforms: Option<TonemapUniforms>,
    /// The inputs' bind group and whether its scene is multisampled.
    bind_group: Option<(wgpu::BindGroup, bool)>,
}

/// How the frame's radiance becomes colours: the tone curve, the exposure and the mode's
/// [`Display`], and right of a wipe's split (at that many pixels from the left) its curve and
/// display.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToneLook {
    /// The tone curve.
    pub tonemap: Tonemap,
    /// Exposure in EV stops (2^EV scales radiance before the curve).
    pub exposure_ev: f32,
    /// How the mode's values are shown.
    pub display: Display,
    /// Right of the split: the curve, the display and the split in pixels.
    pub wipe: Option<(Tonemap, Display, f32)>,
}

/// What a pixel's background is: `skybox.wgsl`'s `BACKGROUND_KIND_*`, in that order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BackgroundKind {
    /// No background: transparent black (alpha 0) behind the figure.
    Transparent = 0,
    /// A side of the image that shows values, not radiance, has black behind the figure.
    Black = 1,
    /// The solid background colour (linear, opaque).
    Color = 2,
    /// A panorama source itself ([`crate::ibl::IblMaps::sky_panorama`]).
    Panorama = 3,
    /// The baked specular cube (faces, a blurred skybox).
    Cube = 4,
    /// The procedural sky's gradient (and its sun disc).
    Sky = 5,
}

impl BackgroundKind {
    /// Every kind, in shader-id order.
    pub const ALL: [Self; 6] = [Self::Transparent, Self::Black, Self::Color, Self::Panorama, Self::Cube, Self::Sky];

    /// The kind the shader's `background_kind` picks from the environment uniforms (background
    /// mode, skybox source, panorama) on a side that shows `values` or radiance.
    pub fn of(environment: &EnvironmentUniforms, values: bool) -> Self {
        match environment.background_mode {
            BACKGROUND_TRANSPARENT => Self::Transparent,
            _ if values => Self::Black,
            BACKGROUND_COLOR => Self::Color,
            _ if environment.skybox_panorama == 1 => Self::Panorama,
            _ if environment.skybox_source == SKYBOX_CUBE => Self::Cube,
            _ => Self::Sky,
        }
    }
}

/// `EnvironmentUniforms::background_mode` for the procedural sky or the environment
/// (`BACKGROUND_SKY` in `common/bindings.wgsl`).
pub const BACKGROUND_SKY: u32 = 0;
/// `EnvironmentUniforms::background_mode` for a solid colour (`BACKGROUND_COLOR`).
pub const BACKGROUND_COLOR: u32 = 1;
/// `EnvironmentUniforms::background_mode` for no background (`BACKGROUND_TRANSPARENT`).
pub const BACKGROUND_TRANSPARENT: u32 = 2;
/// `EnvironmentUniforms::skybox_source` for the procedural sky (`SKYBOX_PROCEDURAL`).
pub const SKYBOX_PROCEDURAL: u32 = 0;
/// `EnvironmentUniforms::skybox_source` for the baked cube (`SKYBOX_CUBE`).
pub const SKYBOX_CUBE: u32 = 1;

/// A tonemap pipeline variant. Without a wipe, the curve, the display and the background are
/// the same over the whole image, and they are the shader's constants: its switches keep only
/// the case in use, which on a software rasteriser (which runs every case) halves the pass.
/// With a wipe they differ between the sides, and the probe renders its pixel in every mode: then
/// the shader reads them per pixel (`DYNAMIC`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct TonemapKey {
    curve: u8,
    display: u8,
    background: u8,
}

impl TonemapKey {
    const DYNAMIC: Self = Self { curve: DYNAMIC, display: DYNAMIC, background: DYNAMIC };
}

/// The values of the tonemap shader's pipeline constants (its WGSL `override`s, by name) in the
/// variant for `key` drawing into `format`.
fn pipeline_constants(key: TonemapKey, format: wgpu::TextureFormat) -> [(&'static str, f64); 4] {
    [
        ("CURVE", f64::from(key.curve)),
        ("DISPLAY", f64::from(key.display)),
        ("BACKGROUND", f64::from(key.background)),
        ("ENCODE_SRGB", if format.is_srgb() { 0.0 } else { 1.0 }),
    ]
}

/// The names of the tonemap shader's pipeline constants every tonemap pipeline sets (for the
/// test that ties them to the shader's `override`s).
pub fn pipeline_constant_names() -> [&'static str; 4] {
    pipeline_constants(TonemapKey::DYNAMIC, wgpu::TextureFormat::Rgba8UnormSrgb).map(|(name, _)| name)
}

#[derive(Debug)]
struct Variant {
    module: wgpu::ShaderModule,
    bind_group_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
}

impl Variant {
    fn new(device: &wgpu::Device, layouts: &SceneLayouts, multisampled: bool) -> Self {
        let source = if multisampled { shaders::TONEMAP_MULTISAMPLED } else { shaders::TONEMAP_SINGLE };
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("tonemap::layout"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: bindings::SCENE,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled,
                    },
                    count: None,
                },
                storage_entry::<TonemapUniforms>(bindings::PARAMS, wgpu::ShaderStages::FRAGMENT, false),
                uniform_entry::<TonemapUniforms>(bindings::PARAMS_DATA, wgpu::ShaderStages::FRAGMENT, false),
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("tonemap::pipeline_layout"),
            bind_group_layouts: &[Some(&layouts.frame), Some(&layouts.environment), Some(&bind_group_layout)],
            immediate_size: 0,
        });
        Self { module: source.create(device), bind_group_layout, layout }
    }
}

impl Variant {
    /// The pipeline of fragment entry point `entry` into `targets`, with `constants`.
    fn pipeline(
        &self,
        device: &wgpu::Device,
        (entry, targets): (&str, &[Option<wgpu::ColorTargetState>]),
        constants: [(&str, f64); 4],
    ) -> wgpu::RenderPipeline {
        let label = format!("tonemap::pipeline({entry})");
        fullscreen_pipeline(device, (&label, &self.layout, &self.module), (entry, targets), &constants)
    }
}

impl TonemapPass {
    /// Creates the shaders, layouts and uniform buffer; pipelines are built on demand by
    /// [`Self::prepare`], and the scene is bound by [`Self::resize`].
    pub fn new(device: &wgpu::Device, layouts: &SceneLayouts) -> Self {
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("tonemap::uniforms"),
            size: std::mem::size_of::<TonemapUniforms>() as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            variants: [Variant::new(device, layouts, false), Variant::new(device, layouts, true)],
            pipelines: HashMap::new(),
            copy_pipelines: HashMap::new(),
            copy_background: BackgroundKind::Transparent,
            key: TonemapKey::DYNAMIC,
            uniforms,
            last_uniforms: None,
            bind_group: None,
        }
    }

    /// Number of pipeline variants built so far.
    pub fn pipeline_count(&self) -> usize {
        self.pipelines.len()
    }

    /// Points the pass at the scene colour of new targets (after a resize or an MSAA change).
    pub fn resize(&mut self, device: &wgpu::Device, targets: &FrameTargets) {
        let (scene, multisampled) = targets.tonemap_input();
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("tonemap::bind_group"),
            layout: &self.variants[multisampled as usize].bind_group_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: bindings::SCENE, resource: wgpu::BindingResource::TextureView(scene) },
                wgpu::BindGroupEntry { binding: bindings::PARAMS, resource: self.uniforms.as_entire_binding() },
                wgpu::BindGroupEntry { binding: bindings::PARAMS_DATA, resource: self.uniforms.as_entire_binding() },
            ],
        });
        self.bind_group = Some((bind_group, multisampled));
    }

    /// Builds the pipeline for `format` (and the scene of the last [`Self::resize`]) if needed
    /// and uploads the settings if they changed; `wipe` is the curve and display right of a
    /// split at that many pixels from the left; `background` is what is behind the figure, the
    /// same over the whole frame, or `None` to read the curve, display and background per pixel
    /// (the variant a wipe needs, and the probe uses).
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        format: wgpu::TextureFormat,
        look: ToneLook,
        background: Option<BackgroundKind>,
    ) {
        let ToneLook { tonemap, exposure_ev, display, wipe } = look;
        let multisampled = self.bind_group.as_ref().is_some_and(|(_, m)| *m);
        self.key = match background {
            None => TonemapKey::DYNAMIC,
            Some(background) => TonemapKey {
                curve: tonemap.shader_id() as u8,
                display: display.shader_id() as u8,
                background: background as u8,
            },
        };
        let key = self.key;
        if !self.pipelines.contains_key(&(format, multisampled, key)) {
            let variant = &self.variants[multisampled as usize];
            let targets = [Some(format.into()), Some(HDR_FORMAT.into())];
            let pipeline = variant.pipeline(device, ("fs_main", &targets), pipeline_constants(key, format));
            self.pipelines.insert((format, multisampled, key), pipeline);
        }
        let exposure = if exposure_ev.is_finite() { exposure_ev.clamp(-64.0, 64.0).exp2() } else { 1.0 };
        let uniforms = TonemapUniforms {
            exposure,
            curve: tonemap.shader_id(),
            _pad0: 0,
            display: display.shader_id(),
            curve_b: wipe.map_or(tonemap, |w| w.0).shader_id(),
            display_b: wipe.map_or(display, |w| w.1).shader_id(),
            split: wipe.map_or(f32::MAX, |w| w.2),
            _pad1: 0,
        };
        if self.last_uniforms != Some(uniforms) {
            queue.write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&uniforms));
            self.last_uniforms = Some(uniforms);
        }
    }

    /// Draws the tonemapped image into `output` and the resolved linear HDR into `targets.hdr`
    /// (call [`Self::resize`] and [`Self::prepare`] first).
    pub fn record(
        &self,
        ctx: &PassContext<'_>,
        encoder: &mut wgpu::CommandEncoder,
        (output, format): (&wgpu::TextureView, wgpu::TextureFormat),
        timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        let targets = ctx.targets;
        let Some((bind_group, multisampled)) = &self.bind_group else {
            log::error!("tonemap pass recorded before resize; frame skipped");
            return;
        };
        let Some(pipeline) = self.pipelines.get(&(format, *multisampled, self.key)) else {
            log::error!("tonemap pass recorded before prepare; frame skipped");
            return;
        };
        let groups = [ctx.frame, &ctx.scene.environment_bind_group, bind_group];
        let outputs = [output, &targets.hdr_view];
        fullscreen_pass(
            encoder,
            ("tonemap::pass", &outputs, wgpu::Color::TRANSPARENT),
            (pipeline, &groups),
            timestamps,
        );
    }

    /// Builds the scene copy's pipeline for the radiance background `background` (the one
    /// behind the figure in the full mode, whatever the frame's mode shows) if needed.
    pub fn prepare_scene_copy(&mut self, device: &wgpu::Device, background: BackgroundKind) {
        let multisampled = self.bind_group.as_ref().is_some_and(|(_, m)| *m);
        let key = (multisampled, background);
        self.copy_background = background;
        if !self.copy_pipelines.contains_key(&key) {
            let variant = &self.variants[multisampled as usize];
            let targets = [Some(HDR_FORMAT.into())];
            // The copy holds radiance: no curve, and the format stores linear values.
            let radiance = Display::Radiance.shader_id() as u8;
            let copy =
                TonemapKey { curve: Tonemap::None.shader_id() as u8, display: radiance, background: background as u8 };
            let constants = pipeline_constants(copy, HDR_FORMAT);
            let pipeline = variant.pipeline(device, ("fs_scene_copy", &targets), constants);
            self.copy_pipelines.insert(key, pipeline);
        }
    }

    /// Draws the resolved scene over its background in linear HDR into `target` (the scene copy
    /// transmissive surfaces read; call [`Self::prepare_scene_copy`] first).
    pub fn record_scene_copy(
        &self,
        ctx: &PassContext<'_>,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
    ) {
        let Some((bind_group, multisampled)) = &self.bind_group else { return };
        let Some(pipeline) = self.copy_pipelines.get(&(*multisampled, self.copy_background)) else {
            log::error!("scene copy recorded before prepare_scene_copy; skipped");
            return;
        };
        let groups = [ctx.frame, &ctx.scene.environment_bind_group, bind_group];
        fullscreen_pass(encoder, ("tonemap::scene_copy", &[target], wgpu::Color::BLACK), (pipeline, &groups), None);
    }
}
