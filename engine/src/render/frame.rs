//! The frame's side of the renderer: the targets a frame draws into, the passes that draw
//! ([`super::passes`]), the camera's uniforms and the frame bind group, and what a frame borrows
//! for a while (the offscreen output, the probe's targets, GPU timing). The passes read the
//! [`GpuScene`]; what a frame runs, in order, is [`super::graph::render_frame`].

use super::bindings::frame;
use super::passes::{PbrPass, ShadowPass, TonemapPass, TransmissionPass, UiPass};
use super::probe::{PixelWindow, ProbeTargets};
use super::scene::GpuScene;
use super::targets::{self, FrameTargets};
use super::timing::GpuTimer;
use super::uniforms::FrameUniforms;
use super::{Offscreen, UniformSlot};
use crate::error::Result;
use crate::gpu::Gpu;

/// What every pass of a frame reads when it records: the frame's targets and bind group, and
/// the scene. Made by [`super::graph::render_frame`] once per frame and lent to each pass's
/// `record`.
pub struct PassContext<'a> {
    /// The frame's size-dependent targets (scene colour, depth, linear HDR).
    pub targets: &'a FrameTargets,
    /// Group 0: the camera and the lights.
    pub frame: &'a wgpu::BindGroup,
    /// The meshes, materials, instances and environment the passes draw.
    pub scene: &'a GpuScene,
}

/// The passes and targets of a renderer's frames.
#[derive(Debug)]
pub(crate) struct FramePasses {
    pub(crate) targets: FrameTargets,
    pub(crate) shadow: ShadowPass,
    /// The frame's shadow views (kept between frames for their allocation).
    pub(crate) shadow_views: Vec<super::uniforms::ShadowView>,
    pub(crate) pbr: PbrPass,
    pub(crate) tonemap: TonemapPass,
    /// The opaque scene's copy for transmissive draws (made by the first frame with one).
    pub(crate) transmission: TransmissionPass,
    pub(crate) ui: Option<UiPass>,
    pub(crate) frame_uniforms: UniformSlot<FrameUniforms>,
    /// Group 0: the frame uniforms and the scene's lights.
    pub(crate) frame_bind_group: wgpu::BindGroup,
    pub(crate) offscreen: Option<Offscreen>,
    /// The pixel probe's 1x1 targets, made by the first probe.
    pub(crate) probe: Option<ProbeTargets>,
    /// While a probe renders: the pixel of the view whose sub-frustum the frame draws.
    pub(crate) pixel_window: Option<PixelWindow>,
    /// The light whose visibility the `shadow` mode shows (0, the first, but while a probe
    /// reads each light's).
    pub(crate) shadow_light: u32,
    /// Timestamp queries around the passes, once enabled.
    pub(crate) timer: Option<GpuTimer>,
}

impl FramePasses {
    /// The passes of `width` x `height` frames of `scene` on `gpu`.
    pub(crate) fn new(gpu: &Gpu, scene: &GpuScene, width: u32, height: u32) -> Result<Self> {
        let device = &gpu.device;
        let samples = targets::supported_samples(&gpu.adapter);
        let targets = FrameTargets::new(gpu, width, height, samples)?;
        let frame_uniforms = UniformSlot::new(device, "frame::uniforms");
        let shadow = ShadowPass::new(device, &scene.layouts);
        let frame_bind_group = frame_bind_group(device, scene, &frame_uniforms, &shadow);
        let mut tonemap = TonemapPass::new(device, &scene.layouts);
        tonemap.resize(device, &targets);
        Ok(Self {
            shadow,
            shadow_views: Vec::new(),
            pbr: PbrPass::new(samples),
            tonemap,
            transmission: TransmissionPass::new(device),
            ui: None,
            frame_uniforms,
            frame_bind_group,
            offscreen: None,
            probe: None,
            pixel_window: None,
            shadow_light: 0,
            timer: None,
            targets,
        })
    }
}

/// Group 0 over the frame uniforms, the scene's lights and the shadow pass's maps (made again
/// when the maps are).
pub(crate) fn frame_bind_group(
    device: &wgpu::Device,
    scene: &GpuScene,
    frame_uniforms: &UniformSlot<FrameUniforms>,
    shadow: &ShadowPass,
) -> wgpu::BindGroup {
    let lights = &scene.lights.buffer;
    let frame = frame_uniforms.buffer.as_entire_binding();
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("frame::bind_group"),
        layout: &scene.layouts.frame,
        entries: &[
            wgpu::BindGroupEntry { binding: frame::FRAME, resource: frame.clone() },
            wgpu::BindGroupEntry { binding: frame::LIGHTS, resource: lights.as_entire_binding() },
            wgpu::BindGroupEntry { binding: frame::FRAME_DATA, resource: frame },
            wgpu::BindGroupEntry { binding: frame::LIGHTS_DATA, resource: lights.as_entire_binding() },
            wgpu::BindGroupEntry { binding: frame::SHADOWS_DATA, resource: shadow.uniforms.buffer.as_entire_binding() },
            wgpu::BindGroupEntry {
                binding: frame::SHADOW_MAPS,
                resource: wgpu::BindingResource::TextureView(shadow.maps()),
            },
            wgpu::BindGroupEntry {
                binding: frame::SHADOW_SAMPLER,
                resource: wgpu::BindingResource::Sampler(&shadow.sampler),
            },
        ],
    })
}
