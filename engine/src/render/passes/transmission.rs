//! The opaque scene behind transmissive surfaces (`KHR_materials_transmission`), as the Khronos
//! Sample Viewer renders it: after the opaque draws, the scene is resolved over its background
//! into a copy ([`super::TonemapPass::record_scene_copy`]), its mip chain is built (each mip the
//! 2x2 mean of the one above: `shaders/scene_mips.wgsl`), and the transmissive draws that follow
//! read it through group 3 ([`SCENE_COPY`]): at the point their refracted ray leaves the volume,
//! at a mip as blurred as their roughness (`shaders/transmission.wgsl`).
//!
//! - Inputs: the scene colour the opaque draws left (through the tonemap pass's bind group).
//! - Output: [`TransmissionPass::bind_group`], group 3 of the transmissive PBR variants.
//! - Costs nothing in a frame with nothing transmissive: the copy is made on the first frame that
//!   needs one, and only such frames record it.

#[cfg(doc)]
use super::super::bindings::SCENE_COPY;
use super::super::bindings::{SceneLayouts, sampler_entry, scene_copy, texture_entry};
use super::super::frame::PassContext;
use super::super::targets::HDR_FORMAT;
use super::{TonemapPass, fullscreen_pass, fullscreen_pipeline};
use crate::gpu::shaders;

/// The copy of one frame size: the texture's mips and what reads them.
#[derive(Debug)]
struct SceneCopy {
    width: u32,
    height: u32,
    /// Each mip's view (the copy is drawn into mip 0, the chain from it).
    mips: Vec<wgpu::TextureView>,
    /// Mip i's bind group, read to draw mip i + 1.
    sources: Vec<wgpu::BindGroup>,
    /// Group 3 of the transmissive variants: every mip and the trilinear sampler.
    group: wgpu::BindGroup,
}

/// Copies the opaque scene for the transmissive draws and builds its mips.
#[derive(Debug)]
pub struct TransmissionPass {
    mips_layout: wgpu::BindGroupLayout,
    mips_pipeline: wgpu::RenderPipeline,
    sampler: wgpu::Sampler,
    copy: Option<SceneCopy>,
}

/// Mips of a `width` x `height` copy: down to 1x1.
fn mip_count(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

impl TransmissionPass {
    /// The mip chain's pipeline and the copy's sampler; no copy is made yet.
    pub fn new(device: &wgpu::Device) -> Self {
        let mips_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("transmission::mips_layout"),
            entries: &[texture_entry(0, wgpu::TextureViewDimension::D2), sampler_entry(1)],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("transmission::mips_pipeline_layout"),
            bind_group_layouts: &[Some(&mips_layout)],
            immediate_size: 0,
        });
        let module = shaders::SCENE_MIPS.create(device);
        let targets = [Some(HDR_FORMAT.into())];
        let mips_pipeline =
            fullscreen_pipeline(device, ("transmission::mips_pipeline", &layout, &module), ("fs_main", &targets), &[]);
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("transmission::sampler"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        Self { mips_layout, mips_pipeline, sampler, copy: None }
    }

    /// Makes the copy for `width` x `height` frames if it is missing or of another size, and the
    /// tonemap pass's copy pipeline for this frame's variant.
    pub fn prepare(&mut self, device: &wgpu::Device, layouts: &SceneLayouts, (width, height): (u32, u32)) {
        if self.copy.as_ref().is_some_and(|c| (c.width, c.height) == (width, height)) {
            return;
        }
        let mip_level_count = mip_count(width, height);
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("transmission::scene_copy"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: HDR_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let mips: Vec<_> = (0..mip_level_count)
            .map(|mip| {
                texture.create_view(&wgpu::TextureViewDescriptor {
                    label: Some("transmission::scene_copy_mip"),
                    base_mip_level: mip,
                    mip_level_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
        let pair = |layout, view: &wgpu::TextureView, first: u32, second: u32| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("transmission::bind_group"),
                layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: first, resource: wgpu::BindingResource::TextureView(view) },
                    wgpu::BindGroupEntry { binding: second, resource: wgpu::BindingResource::Sampler(&self.sampler) },
                ],
            })
        };
        let sources = mips.iter().map(|view| pair(&self.mips_layout, view, 0, 1)).collect();
        let whole = texture.create_view(&Default::default());
        let group = pair(&layouts.scene_copy, &whole, scene_copy::SCENE_COPY, scene_copy::SCENE_COPY_SAMPLER);
        self.copy = Some(SceneCopy { width, height, mips, sources, group });
    }

    /// Group 3 ([`SCENE_COPY`]) of the transmissive variants, once [`Self::prepare`] made a copy.
    pub fn bind_group(&self) -> Option<&wgpu::BindGroup> {
        self.copy.as_ref().map(|c| &c.group)
    }

    /// Copies what the opaque draws left over its background into the copy's mip 0 (through
    /// `tonemap`, prepared with [`TonemapPass::prepare_scene_copy`]) and builds its mips.
    pub fn record(&self, ctx: &PassContext<'_>, encoder: &mut wgpu::CommandEncoder, tonemap: &TonemapPass) {
        let Some(copy) = &self.copy else { return };
        tonemap.record_scene_copy(ctx, encoder, &copy.mips[0]);
        for (target, source) in copy.mips.iter().skip(1).zip(&copy.sources) {
            let pass = ("transmission::mip", &[target][..], wgpu::Color::BLACK);
            fullscreen_pass(encoder, pass, (&self.mips_pipeline, &[source]), None);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::mip_count;

    #[test]
    fn the_chain_ends_at_one_texel() {
        assert_eq!(mip_count(1, 1), 1);
        assert_eq!(mip_count(2, 1), 2);
        assert_eq!(mip_count(512, 512), 10);
        assert_eq!(mip_count(1920, 1080), 11);
    }
}
