//! Tonemap pass.
//!
//! - Inputs: group 0 = the resolved linear HDR texture (`Rgba16Float`, read with `textureLoad`,
//!   same size as the output) and `TonemapUniforms` (exposure as 2^EV, operator, encode flag, and
//!   the mode's [`Display`]: radiance goes through exposure and the curve, data views do not).
//! - Output: display-referred colour in any 8-bit or float colour format. For `*Srgb` formats the
//!   hardware encodes; for linear formats the shader applies the sRGB transfer function itself, so
//!   the image is gamma-correct either way. The HDR input is premultiplied by coverage; the curve
//!   acts on the straight colour and the output is straight (unassociated) alpha, as PNG expects.

use std::collections::HashMap;

use super::super::bindings::{TONEMAP_INPUT, storage_entry};
use super::super::uniforms::TonemapUniforms;
use crate::gpu::shaders;
use crate::settings::{Display, Tonemap};

#[derive(Debug)]
pub struct TonemapPass {
    module: wgpu::ShaderModule,
    bind_group_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    pipelines: HashMap<wgpu::TextureFormat, wgpu::RenderPipeline>,
    uniforms: wgpu::Buffer,
    last_uniforms: Option<TonemapUniforms>,
    bind_group: Option<wgpu::BindGroup>,
}

impl TonemapPass {
    pub fn new(device: &wgpu::Device) -> Self {
        let module = shaders::TONEMAP.create(device);
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("tonemap::layout"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                storage_entry::<TonemapUniforms>(1, wgpu::ShaderStages::FRAGMENT, false),
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("tonemap::pipeline_layout"),
            bind_group_layouts: &[Some(&bind_group_layout)],
            immediate_size: 0,
        });
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("tonemap::uniforms"),
            size: std::mem::size_of::<TonemapUniforms>() as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            module,
            bind_group_layout,
            layout,
            pipelines: HashMap::new(),
            uniforms,
            last_uniforms: None,
            bind_group: None,
        }
    }

    /// Points the pass at a new HDR input (after the targets were resized).
    pub fn resize(&mut self, device: &wgpu::Device, hdr: &wgpu::TextureView) {
        self.bind_group = Some(device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("tonemap::bind_group"),
            layout: &self.bind_group_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(hdr) },
                wgpu::BindGroupEntry { binding: 1, resource: self.uniforms.as_entire_binding() },
            ],
        }));
    }

    /// Builds the pipeline for `format` if needed and uploads the settings if they changed;
    /// `wipe` is the curve and display right of a split at that many pixels from the left.
    #[allow(clippy::too_many_arguments)]
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        format: wgpu::TextureFormat,
        tonemap: Tonemap,
        exposure_ev: f32,
        display: Display,
        wipe: Option<(Tonemap, Display, f32)>,
    ) {
        if !self.pipelines.contains_key(&format) {
            let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("tonemap::pipeline"),
                layout: Some(&self.layout),
                vertex: wgpu::VertexState {
                    module: &self.module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: None,
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &self.module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(format.into())],
                }),
                multiview_mask: None,
                cache: None,
            });
            self.pipelines.insert(format, pipeline);
        }
        let exposure = if exposure_ev.is_finite() { exposure_ev.clamp(-64.0, 64.0).exp2() } else { 1.0 };
        let uniforms = TonemapUniforms {
            exposure,
            curve: tonemap.shader_id(),
            encode_srgb: (!format.is_srgb()) as u32,
            display: display.shader_id(),
            curve_b: wipe.map_or(tonemap, |w| w.0).shader_id(),
            display_b: wipe.map_or(display, |w| w.1).shader_id(),
            split: wipe.map_or(f32::MAX, |w| w.2),
            _pad: 0,
        };
        if self.last_uniforms != Some(uniforms) {
            queue.write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&uniforms));
            self.last_uniforms = Some(uniforms);
        }
    }

    /// Draws the tonemapped image into `output` (call [`Self::resize`] and [`Self::prepare`] first).
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        output: &wgpu::TextureView,
        format: wgpu::TextureFormat,
        timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        let (Some(pipeline), Some(bind_group)) = (self.pipelines.get(&format), &self.bind_group) else {
            log::error!("tonemap pass recorded before prepare/resize; frame skipped");
            return;
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("tonemap::pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: output,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: timestamps,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(pipeline);
        pass.set_bind_group(TONEMAP_INPUT, bind_group, &[]);
        pass.draw(0..3, 0..1);
    }
}
