//! UI pass (viewer only).
//!
//! - Inputs: egui's tessellated shapes and texture updates for this frame ([`UiFrame`]).
//! - Output: drawn over the tonemapped image in the swapchain texture (load, no clear). egui-wgpu
//!   picks its gamma- or linear-framebuffer shader from the output format.

/// What egui produced for one frame.
pub struct UiFrame<'a> {
    /// The frame's tessellated shapes, in paint order.
    pub primitives: &'a [egui::ClippedPrimitive],
    /// egui textures to create or update before drawing, and to free after.
    pub textures_delta: &'a egui::TexturesDelta,
    /// Output size in physical pixels and the pixels-per-point scale.
    pub screen: egui_wgpu::ScreenDescriptor,
}

/// Draws egui's output over the tonemapped image, with an egui-wgpu renderer for one output format.
pub struct UiPass {
    renderer: egui_wgpu::Renderer,
    format: wgpu::TextureFormat,
}

impl std::fmt::Debug for UiPass {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("UiPass").field("format", &self.format).finish()
    }
}

impl UiPass {
    /// A UI pass drawing into targets of `format`.
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let renderer = egui_wgpu::Renderer::new(device, format, egui_wgpu::RendererOptions::default());
        Self { renderer, format }
    }

    /// The output format this pass was made for.
    pub fn format(&self) -> wgpu::TextureFormat {
        self.format
    }

    /// Uploads `ui`'s texture and buffer updates, records the draw over `output` (loaded, not
    /// cleared) into `encoder`, then frees the textures egui released.
    pub fn record(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        output: &wgpu::TextureView,
        ui: &UiFrame<'_>,
    ) {
        for (id, deltas) in &ui.textures_delta.set {
            for delta in deltas {
                self.renderer.update_texture(device, queue, *id, delta);
            }
        }
        let extra = self.renderer.update_buffers(device, queue, encoder, ui.primitives, &ui.screen);
        if !extra.is_empty() {
            queue.submit(extra);
        }
        {
            let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("ui::pass"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: output,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            let mut pass = pass.forget_lifetime();
            self.renderer.render(&mut pass, ui.primitives, &ui.screen);
        }
        for id in &ui.textures_delta.free {
            self.renderer.free_texture(id);
        }
    }
}
