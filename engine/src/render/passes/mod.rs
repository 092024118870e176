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
