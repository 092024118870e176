//! One pass per file, one struct per pass with `new` / `resize` (where it owns size-dependent
//! state) / `record`. The order they run in is written once, in [`super::graph`].

pub mod pbr;
pub mod shadow;
pub mod tonemap;
pub mod transmission;
pub mod ui;

pub use pbr::{Draw, Draws, PbrPass};
pub use shadow::ShadowPass;
pub use tonemap::TonemapPass;
pub use transmission::TransmissionPass;
pub use ui::{UiFrame, UiPass};

/// The value of a pipeline variant's constant that means "read it from the uniforms, per pixel"
/// (`DYNAMIC` in `common/bindings.wgsl`): the variant of a wipe, whose sides differ, and of the
/// probe, which renders its pixel in every mode.
pub const DYNAMIC: u8 = 255;

/// What a pass last bound while it records a run of draws, so that each draw binds only what
/// changed since the one before it: the pipeline, the material's group, the mesh's buffers (the
/// PBR and shadow passes draw the same sorted batches this way).
pub(crate) struct DrawBinder<K> {
    key: Option<K>,
    material: Option<u32>,
    mesh: Option<crate::ecs::MeshHandle>,
}

impl<K: PartialEq + Copy> DrawBinder<K> {
    /// Nothing bound yet.
    pub(crate) fn new() -> Self {
        Self { key: None, material: None, mesh: None }
    }

    /// Binds `pipeline` (the variant `key`), the material group `material` (id and bind group,
    /// where the pipeline reads one) and the mesh's buffers where they differ from the last
    /// draw's, then draws `instances` of the mesh.
    pub(crate) fn draw(
        &mut self,
        pass: &mut wgpu::RenderPass<'_>,
        (key, pipeline): (K, &wgpu::RenderPipeline),
        material: Option<(u32, &wgpu::BindGroup)>,
        (handle, mesh): (crate::ecs::MeshHandle, &super::caches::GpuMesh),
        instances: std::ops::Range<u32>,
    ) {
        if self.key != Some(key) {
            pass.set_pipeline(pipeline);
            self.key = Some(key);
        }
        if let Some((id, group)) = material
            && self.material != Some(id)
        {
            pass.set_bind_group(super::bindings::MATERIAL, group, &[]);
            self.material = Some(id);
        }
        if self.mesh != Some(handle) {
            pass.set_vertex_buffer(0, mesh.vertex_buffer.slice(mesh.vertices.clone()));
            pass.set_index_buffer(mesh.index_buffer.slice(..), wgpu::IndexFormat::Uint32);
            self.mesh = Some(handle);
        }
        pass.draw_indexed(0..mesh.index_count, 0, instances);
    }
}

/// A fullscreen triangle's pipeline (no vertex buffer, no depth: `common/fullscreen.wgsl`) of
/// `module`'s `vs_main` and its fragment entry point `entry` into `targets`, with `constants`.
pub(crate) fn fullscreen_pipeline(
    device: &wgpu::Device,
    (label, layout, module): (&str, &wgpu::PipelineLayout, &wgpu::ShaderModule),
    (entry, targets): (&str, &[Option<wgpu::ColorTargetState>]),
    constants: &[(&str, f64)],
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions { constants, ..Default::default() },
            targets,
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// Draws the fullscreen triangle with `pipeline` and `groups` (groups 0, 1, ... in order) into
/// `targets`, each cleared to `clear` first.
pub(crate) fn fullscreen_pass(
    encoder: &mut wgpu::CommandEncoder,
    (label, targets, clear): (&str, &[&wgpu::TextureView], wgpu::Color),
    (pipeline, groups): (&wgpu::RenderPipeline, &[&wgpu::BindGroup]),
    timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
) {
    let attachments: Vec<_> = targets
        .iter()
        .map(|&view| {
            Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(clear), store: wgpu::StoreOp::Store },
            })
        })
        .collect();
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &attachments,
        depth_stencil_attachment: None,
        timestamp_writes: timestamps,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    pass.set_pipeline(pipeline);
    for (i, group) in groups.iter().enumerate() {
        pass.set_bind_group(i as u32, *group, &[]);
    }
    pass.draw(0..3, 0..1);
}
