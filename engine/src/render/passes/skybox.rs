//! Skybox pass.
//!
//! - Inputs: group 0 (frame: camera), group 1 (environment: sky parameters, background mode).
//! - Output: clears the scene's HDR colour target (multisampled when MSAA is on) to the background
//!   colour, then, when the background is the environment, draws the sky's radiance along each
//!   pixel's view ray with a fullscreen triangle. No depth.

use super::super::bindings::{ENVIRONMENT, FRAME, SceneLayouts};
use super::super::targets::{FrameTargets, HDR_FORMAT};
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
            depth_stencil: None,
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

    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &FrameTargets,
        background: Background,
        frame: &wgpu::BindGroup,
        environment: &wgpu::BindGroup,
        timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        let clear = match background {
            Background::Color([r, g, b]) => wgpu::Color { r: r as f64, g: g as f64, b: b as f64, a: 1.0 },
            Background::Environment | Background::Transparent => wgpu::Color::TRANSPARENT,
        };
        let (view, _) = targets.scene_color();
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("skybox::pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(clear), store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: timestamps,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        if background == Background::Environment {
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(FRAME, frame, &[]);
            pass.set_bind_group(ENVIRONMENT, environment, &[]);
            pass.draw(0..3, 0..1);
        }
    }
}
