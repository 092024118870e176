//! The opaque scene behind transmissive surfaces (`KHR_materials_transmission`), as the Khronos
//! Sample Viewer renders it, with its depth and the volumes' far sides: after the opaque draws,
//! the scene is resolved over its background into a copy
//! ([`super::TonemapPass::record_scene_copy`]), its mip chain is built (each mip the 2x2 mean of
//! the one above: `shaders/scene_mips.wgsl`), the opaque draws' depth from the camera is drawn
//! again a sample a pixel ([`super::ShadowPass::record_camera`]: the multisampled depth buffer
//! cannot be read on every backend), and so are the volumes' far sides, their normals and depth
//! ([`super::ShadowPass::record_volumes`]). The transmissive draws that follow read all of it
//! through group 3 ([`SCENE_COPY`]): they march their refracted ray to the volume's far side,
//! refract it out there, march it against the opaque depth to what it reaches, and read the copy
//! there, at a mip as wide as their roughness spreads the ray over the distance it went
//! (`shaders/transmission.wgsl`).
//!
//! - Inputs: the scene colour the opaque draws left (through the tonemap pass's bind group), the
//!   opaque draws, the transmissive ones.
//! - Output: [`TransmissionPass::bind_group`], group 3 of the transmissive PBR variants.
//! - Costs nothing in a frame with nothing transmissive: the copy is made on the first frame that
//!   needs one, and only such frames record it.

#[cfg(doc)]
use super::super::bindings::SCENE_COPY;
use super::super::bindings::{SceneLayouts, sampler_entry, scene_copy, texture_entry};
use super::super::frame::PassContext;
use super::super::targets::{DEPTH_FORMAT, HDR_FORMAT};
use super::shadow::VOLUME_FORMAT;
use super::{ShadowPass, TonemapPass, fullscreen_pass, fullscreen_pipeline};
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
    /// The opaque scene's depth from the camera ([`DEPTH_FORMAT`], one sample a pixel).
    depth: wgpu::TextureView,
    /// The transmissive volumes' far sides from the camera: their normals ([`VOLUME_FORMAT`])
    /// and depth ([`DEPTH_FORMAT`]).
    volumes: wgpu::TextureView,
    volume_depth: wgpu::TextureView,
    /// Group 3 of the transmissive variants: every mip, the trilinear sampler, the opaque depth
    /// and the volumes' far sides.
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

/// A sampled target of `width` x `height` ([`HDR_FORMAT`], one mip, one sample).
fn texture_descriptor(width: u32, height: u32) -> wgpu::TextureDescriptor<'static> {
    wgpu::TextureDescriptor {
        label: None,
        size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: HDR_FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    }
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
            mip_level_count,
            ..texture_descriptor(width, height)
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
        let target = |label, format| {
            let descriptor =
                wgpu::TextureDescriptor { label: Some(label), format, ..texture_descriptor(width, height) };
            device.create_texture(&descriptor).create_view(&Default::default())
        };
        let depth = target("transmission::scene_depth", DEPTH_FORMAT);
        let volumes = target("transmission::volumes", VOLUME_FORMAT);
        let volume_depth = target("transmission::volume_depth", DEPTH_FORMAT);
        let view_entry =
            |binding, view| wgpu::BindGroupEntry { binding, resource: wgpu::BindingResource::TextureView(view) };
        let sampler_bind =
            |binding| wgpu::BindGroupEntry { binding, resource: wgpu::BindingResource::Sampler(&self.sampler) };
        let sources = mips
            .iter()
            .map(|view| {
                device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("transmission::mip_bind_group"),
                    layout: &self.mips_layout,
                    entries: &[view_entry(0, view), sampler_bind(1)],
                })
            })
            .collect();
        let whole = texture.create_view(&Default::default());
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("transmission::bind_group"),
            layout: &layouts.scene_copy,
            entries: &[
                view_entry(scene_copy::SCENE_COPY, &whole),
                sampler_bind(scene_copy::SCENE_COPY_SAMPLER),
                view_entry(scene_copy::SCENE_DEPTH, &depth),
                view_entry(scene_copy::SCENE_VOLUMES, &volumes),
                view_entry(scene_copy::SCENE_VOLUME_DEPTH, &volume_depth),
            ],
        });
        self.copy = Some(SceneCopy { width, height, mips, sources, depth, volumes, volume_depth, group });
    }

    /// Group 3 ([`SCENE_COPY`]) of the transmissive variants, once [`Self::prepare`] made a copy.
    pub fn bind_group(&self) -> Option<&wgpu::BindGroup> {
        self.copy.as_ref().map(|c| &c.group)
    }

    /// Copies what the opaque draws left over its background into the copy's mip 0 (through
    /// `tonemap`, prepared with [`TonemapPass::prepare_scene_copy`]), builds its mips and draws
    /// the opaque draws' depth and the volumes' far sides (through `shadow`, prepared with
    /// [`ShadowPass::prepare_camera`]).
    pub fn record(
        &self,
        ctx: &PassContext<'_>,
        encoder: &mut wgpu::CommandEncoder,
        (tonemap, shadow): (&TonemapPass, &ShadowPass),
    ) {
        let Some(copy) = &self.copy else { return };
        let instances = &ctx.scene.instances;
        let (opaque, late) = instances.draws.split_at(instances.opaque_draws);
        shadow.record_camera(ctx.scene, encoder, &copy.depth, opaque);
        shadow.record_volumes(ctx.scene, encoder, (&copy.volumes, &copy.volume_depth), late);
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
