//! Bind-group numbers, named once. Ordered by how often they change (Bevy's view / environment /
//! material ordering): a pass binds group 0 once per frame and group 2 once per material. The
//! instances' matrices are not a group: they reach the PBR pass as a per-instance vertex buffer
//! (`instances/gather.rs`).

/// Camera and lights: `FrameUniforms` at binding 0, `LightsUniform` at binding 1, and the same
/// two buffers as uniforms at 2 and 3 (what no branch reads comes from those: [`storage_entry`]).
pub const FRAME: u32 = 0;
/// Environment: `EnvironmentUniforms` at binding 0, the specular cube (1), the irradiance cube (2),
/// the BRDF LUT (3) and their sampler (4), the panorama (5) and its sampler (6), and
/// `EnvironmentUniforms` again as a uniform (7).
pub const ENVIRONMENT: u32 = 1;
/// Material: `MaterialUniforms` at binding 0, texture/sampler pairs at 1-10.
pub const MATERIAL: u32 = 2;

/// Tonemap pass inputs (after the frame and environment groups, which it reads for the
/// background): the scene colour at binding 0, `TonemapUniforms` at binding 1 and, as a
/// uniform, at binding 2.
pub const TONEMAP_INPUT: u32 = 2;

use std::num::NonZeroU64;

use super::uniforms::{EnvironmentUniforms, FrameUniforms, LightsUniform, MaterialUniforms};

/// Number of texture/sampler pairs in the material group (base colour, metallic-roughness,
/// normal, occlusion, emissive).
pub const MATERIAL_TEXTURE_SLOTS: u32 = 5;

/// The bind-group layouts of the scene passes, created once per renderer.
#[derive(Debug)]
pub struct SceneLayouts {
    pub frame: wgpu::BindGroupLayout,
    pub environment: wgpu::BindGroupLayout,
    pub material: wgpu::BindGroupLayout,
}

/// A layout entry for a read-only storage buffer holding one `T`: how every value that steers a
/// fragment shader's control flow and is not a pipeline constant (modes, light counts and kinds,
/// the wipe) is bound.
///
/// Not a uniform buffer, because Mesa's lavapipe (22.3, the software Vulkan driver here and a
/// common fallback) specialises shaders on the uniform values their branches read and, for each
/// render pass, leaks the specialised copy: about 0.3 MB per pass per frame, so a viewer left
/// open would grow without bound. Storage buffers are not specialised on. Pinned by
/// `game/tests/soak.rs`, which measures the process's memory over many frames.
///
/// Storage is only for those values, though: llvmpipe (Mesa 22.3) loads a storage value lane by
/// lane, bounds-checked, where a uniform is one load for all lanes. So the frame, light,
/// environment and tonemap buffers are bound twice, as storage and as a uniform (`frame_data`,
/// `lights_data`, `environment_data`, `params_data` in the shaders), and what no branch's
/// condition depends on alone (colours, matrices, intensities, a sun direction compared with
/// the pixel's) is read from the uniform. On an AMD EPYC (Zen 2) host the procedural sky's
/// seven storage reads cost the tonemap pass 55 of its 77 ms.
pub(crate) fn storage_entry<T>(
    binding: u32,
    visibility: wgpu::ShaderStages,
    dynamic: bool,
) -> wgpu::BindGroupLayoutEntry {
    buffer_entry::<T>(binding, visibility, wgpu::BufferBindingType::Storage { read_only: true }, dynamic)
}

/// A layout entry for a uniform buffer holding one `T` (data no branch reads: matrices, factors).
pub(crate) fn uniform_entry<T>(
    binding: u32,
    visibility: wgpu::ShaderStages,
    dynamic: bool,
) -> wgpu::BindGroupLayoutEntry {
    buffer_entry::<T>(binding, visibility, wgpu::BufferBindingType::Uniform, dynamic)
}

/// A layout entry for a buffer of `ty` holding at least one `T`.
pub(crate) fn buffer_entry<T>(
    binding: u32,
    visibility: wgpu::ShaderStages,
    ty: wgpu::BufferBindingType,
    dynamic: bool,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: dynamic,
            min_binding_size: NonZeroU64::new(std::mem::size_of::<T>() as u64),
        },
        count: None,
    }
}

impl SceneLayouts {
    pub fn new(device: &wgpu::Device) -> Self {
        let all = wgpu::ShaderStages::VERTEX_FRAGMENT;
        let frame = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene::frame_layout"),
            entries: &[
                storage_entry::<FrameUniforms>(0, all, false),
                storage_entry::<LightsUniform>(1, all, false),
                uniform_entry::<FrameUniforms>(2, all, false),
                uniform_entry::<LightsUniform>(3, all, false),
            ],
        });
        let texture = |binding, view_dimension| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                view_dimension,
                multisampled: false,
            },
            count: None,
        };
        let environment = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene::environment_layout"),
            entries: &[
                storage_entry::<EnvironmentUniforms>(0, wgpu::ShaderStages::FRAGMENT, false),
                texture(1, wgpu::TextureViewDimension::Cube),
                texture(2, wgpu::TextureViewDimension::Cube),
                texture(3, wgpu::TextureViewDimension::D2),
                wgpu::BindGroupLayoutEntry {
                    binding: 4,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
                texture(5, wgpu::TextureViewDimension::D2),
                wgpu::BindGroupLayoutEntry {
                    binding: 6,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
                uniform_entry::<EnvironmentUniforms>(7, wgpu::ShaderStages::FRAGMENT, false),
            ],
        });
        let mut material_entries = vec![uniform_entry::<MaterialUniforms>(0, wgpu::ShaderStages::FRAGMENT, false)];
        for slot in 0..MATERIAL_TEXTURE_SLOTS {
            material_entries.push(wgpu::BindGroupLayoutEntry {
                binding: 1 + slot * 2,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: true },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            });
            material_entries.push(wgpu::BindGroupLayoutEntry {
                binding: 2 + slot * 2,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            });
        }
        let material = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene::material_layout"),
            entries: &material_entries,
        });
        Self { frame, environment, material }
    }
}
