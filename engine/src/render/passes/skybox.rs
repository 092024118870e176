//! The skybox: the environment's radiance along each pixel's view ray, drawn inside the scene pass
//! ([`super::PbrPass::record`]) after the opaque geometry, as a fullscreen triangle at the far
//! plane with the depth test on and depth writes off, so only pixels (samples) nothing covers are
//! shaded; blended geometry comes after it, over it.
//!
//! - Inputs: group 0 (frame: camera), group 1 (environment: sky parameters, background mode).
//! - Output: the scene's HDR colour target (multisampled when MSAA is on); reads its depth.

use super::super::bindings::{ENVIRONMENT, FRAME, SceneLayouts};
use super::super::targets::{DEPTH_FORMAT, HDR_FORMAT};
use crate::gpu::shaders;
use crate::settings::Background;

#[derive(Debug)]
pub struct SkyboxPass {
    pipeline: wgpu::RenderPipeline,
}

impl SkyboxPass {
    pub fn new(device: &wgpu::Device, layouts: &SceneLayouts, samples: u32) -> Self {
        let module = shaders::SKYBOX.create(device);
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("skybox::pipeline_layout"),
            bind_group_layouts: &[Some(&layouts.frame), Some(&layouts.environment)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("skybox::pipeline"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            // At the far plane (depth 1, what the depth buffer is cleared to): drawn where nothing is.
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(false),
                depth_compare: Some(wgpu::CompareFunction::LessEqual),
                stencil: wgpu::StencilState::default(),
                bias: wgpu::DepthBiasState::default(),
            }),
            multisample: wgpu::MultisampleState { count: samples, ..Default::default() },
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(HDR_FORMAT.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        Self { pipeline }
    }

    /// The colour the scene pass clears to: the background colour, or transparent (for the
    /// environment, which [`SkyboxPass::draw`] then fills in).
    pub fn clear_color(background: Background) -> wgpu::Color {
        match background {
            Background::Color([r, g, b]) => wgpu::Color { r: r as f64, g: g as f64, b: b as f64, a: 1.0 },
            Background::Environment | Background::Transparent => wgpu::Color::TRANSPARENT,
        }
    }

    /// Draws the sky into `pass` where the depth buffer is still clear.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, frame: &wgpu::BindGroup, environment: &wgpu::BindGroup) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(FRAME, frame, &[]);
        pass.set_bind_group(ENVIRONMENT, environment, &[]);
        pass.draw(0..3, 0..1);
    }
}
