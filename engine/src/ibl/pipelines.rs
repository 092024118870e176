//! The bake's GPU side that every step shares: the compute pipelines (built once per renderer),
//! the sampler the maps are read with, the textures and buffers steps write, and the dispatch
//! helper that binds a step's resources and submits its workgroups.

use wgpu::util::DeviceExt;

use super::maps::CUBE_FORMAT;
use crate::gpu::layout::GpuStruct;
use crate::gpu::shaders::{self, ShaderModuleSource};

/// The bake's compute pipelines, built once per renderer on the first bake.
#[derive(Debug)]
pub(crate) struct IblPipelines {
    pub(super) to_cube: wgpu::ComputePipeline,
    pub(super) histogram: wgpu::ComputePipeline,
    pub(super) threshold: wgpu::ComputePipeline,
    pub(super) extract: wgpu::ComputePipeline,
    pub(super) downsample: wgpu::ComputePipeline,
    pub(super) copy_faces: wgpu::ComputePipeline,
    pub(super) prefilter: wgpu::ComputePipeline,
    /// The prefilter's `main` with the Charlie lobe's bright texels (`CHARLIE`): the sheen cube.
    pub(super) sheen: wgpu::ComputePipeline,
    pub(super) upsample: wgpu::ComputePipeline,
    pub(super) irradiance: wgpu::ComputePipeline,
    pub(super) project_sh: wgpu::ComputePipeline,
    pub(super) lut: wgpu::ComputePipeline,
    pub(super) sampler: wgpu::Sampler,
    /// Exact texel reads of cubes (`cube_texel` in cubemap.wgsl).
    pub(super) nearest: wgpu::Sampler,
}

impl IblPipelines {
    pub fn new(device: &wgpu::Device) -> Self {
        let pipeline = |source: &ShaderModuleSource, module: &wgpu::ShaderModule, entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(source.name),
                layout: None,
                module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let single = |source: &ShaderModuleSource| pipeline(source, &source.create(device), "main");
        let irradiance_module = shaders::IBL_IRRADIANCE.create(device);
        let bright_module = shaders::IBL_BRIGHT.create(device);
        let prefilter_module = shaders::IBL_PREFILTER.create(device);
        let downsample_module = shaders::IBL_DOWNSAMPLE.create(device);
        Self {
            to_cube: single(&shaders::IBL_TO_CUBE),
            histogram: pipeline(&shaders::IBL_BRIGHT, &bright_module, "histogram"),
            threshold: pipeline(&shaders::IBL_BRIGHT, &bright_module, "threshold"),
            extract: pipeline(&shaders::IBL_BRIGHT, &bright_module, "extract"),
            downsample: pipeline(&shaders::IBL_DOWNSAMPLE, &downsample_module, "main"),
            copy_faces: pipeline(&shaders::IBL_DOWNSAMPLE, &downsample_module, "copy_faces"),
            prefilter: pipeline(&shaders::IBL_PREFILTER, &prefilter_module, "main"),
            sheen: device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("ibl::prefilter(charlie)"),
                layout: None,
                module: &prefilter_module,
                entry_point: Some("main"),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &[("CHARLIE", 1.0)],
                    ..Default::default()
                },
                cache: None,
            }),
            upsample: pipeline(&shaders::IBL_PREFILTER, &prefilter_module, "upsample"),
            irradiance: pipeline(&shaders::IBL_IRRADIANCE, &irradiance_module, "main"),
            project_sh: pipeline(&shaders::IBL_IRRADIANCE, &irradiance_module, "project_sh"),
            lut: single(&shaders::IBL_BRDF_LUT),
            sampler: environment_sampler(device),
            nearest: device
                .create_sampler(&wgpu::SamplerDescriptor { label: Some("ibl::nearest"), ..Default::default() }),
        }
    }
}

/// Trilinear, clamped: how every cube and the LUT are read.
pub(crate) fn environment_sampler(device: &wgpu::Device) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("ibl::sampler"),
        address_mode_u: wgpu::AddressMode::ClampToEdge,
        address_mode_v: wgpu::AddressMode::ClampToEdge,
        address_mode_w: wgpu::AddressMode::ClampToEdge,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: wgpu::MipmapFilterMode::Linear,
        ..Default::default()
    })
}

pub(super) const MAP_USAGE: wgpu::TextureUsages = wgpu::TextureUsages::TEXTURE_BINDING
    .union(wgpu::TextureUsages::STORAGE_BINDING)
    .union(wgpu::TextureUsages::COPY_SRC)
    .union(wgpu::TextureUsages::COPY_DST);

pub(super) fn map_texture(device: &wgpu::Device, label: &str, size: u32, mips: u32, layers: u32) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: size, height: size, depth_or_array_layers: layers },
        mip_level_count: mips,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: CUBE_FORMAT,
        usage: MAP_USAGE,
        view_formats: &[],
    })
}

/// Where a bake shader writes the six faces of one cube mip: a 7-layer 2D array (not "cube
/// compatible", so GL backends, which make every square 6-layer texture a cube map that 2D-array
/// storage images cannot bind, keep it a plain array), then copied into the cube's mip.
pub(super) struct StagedFaces {
    pub(super) texture: wgpu::Texture,
    pub(super) view: wgpu::TextureView,
}

impl StagedFaces {
    pub(super) fn new(device: &wgpu::Device, size: u32) -> Self {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("ibl::staged_faces"),
            size: wgpu::Extent3d { width: size, height: size, depth_or_array_layers: 7 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: CUBE_FORMAT,
            usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        Self { texture, view }
    }

    pub(super) fn binding(&self) -> wgpu::BindingResource<'_> {
        wgpu::BindingResource::TextureView(&self.view)
    }

    /// Records the copy of the six faces into mip `mip` of `cube`.
    pub(super) fn copy_to(&self, encoder: &mut wgpu::CommandEncoder, cube: &wgpu::Texture, mip: u32) {
        let size = self.texture.width();
        encoder.copy_texture_to_texture(
            self.texture.as_image_copy(),
            wgpu::TexelCopyTextureInfo { mip_level: mip, ..cube.as_image_copy() },
            wgpu::Extent3d { width: size, height: size, depth_or_array_layers: 6 },
        );
    }
}

pub(super) fn mip_view(texture: &wgpu::Texture, mip: u32, dimension: wgpu::TextureViewDimension) -> wgpu::TextureView {
    texture.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(dimension),
        base_mip_level: mip,
        mip_level_count: Some(1),
        ..Default::default()
    })
}

pub(super) fn dispatch(
    encoder: &mut wgpu::CommandEncoder,
    device: &wgpu::Device,
    pipeline: &wgpu::ComputePipeline,
    params: &impl GpuStruct,
    resources: &[(u32, wgpu::BindingResource<'_>)],
    workgroups: (u32, u32, u32),
) {
    let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("ibl::params"),
        contents: bytemuck::bytes_of(params),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let mut entries =
        vec![wgpu::BindGroupEntry { binding: super::params::bindings::PARAMS, resource: buffer.as_entire_binding() }];
    entries.extend(
        resources
            .iter()
            .map(|(binding, resource)| wgpu::BindGroupEntry { binding: *binding, resource: resource.clone() }),
    );
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("ibl::bind_group"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &entries,
    });
    let mut pass =
        encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("ibl::pass"), timestamp_writes: None });
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, &bind_group, &[]);
    pass.dispatch_workgroups(workgroups.0, workgroups.1, workgroups.2);
}

pub(super) use super::params::{BRIGHT_BLOCK, BRIGHT_CAPACITY, HISTOGRAM_BINS};

pub(super) fn storage_buffer(device: &wgpu::Device, label: &str, size: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    })
}

pub(super) fn cube_groups(size: u32) -> (u32, u32, u32) {
    (size.div_ceil(8), size.div_ceil(8), 6)
}
