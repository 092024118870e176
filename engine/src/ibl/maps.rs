//! The baked maps: on the GPU ([`IblMaps`], what the renderer binds as group 1) and on the CPU
//! ([`BakedIbl`], what the disk cache and `bake-ibl` hold), with the upload and the download
//! between them.

use std::sync::Arc;

use super::params::FaceParams;
use super::params::bindings as b;
use super::pipelines::{IblPipelines, StagedFaces, cube_groups, dispatch, map_texture, mip_view};
use super::settings::IblSettings;
use crate::error::Result;
use crate::gpu::{Gpu, readback};

/// Texel format of every baked cube and of the LUT.
pub const CUBE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// A baked environment on the GPU, ready for [`crate::Renderer::set_environment`].
#[derive(Clone, Debug)]
pub struct IblMaps {
    /// GGX-prefiltered radiance; mip 0 is the sharp environment.
    pub specular: wgpu::Texture,
    /// Charlie-prefiltered radiance (`KHR_materials_sheen`); mip m holds sheen roughness
    /// m / (mips − 1).
    pub sheen: wgpu::Texture,
    /// Irradiance / π.
    pub irradiance: wgpu::Texture,
    /// (A, B, A + B, E_sheen) at (n·v, roughness).
    pub lut: wgpu::Texture,
    /// The panorama the skybox shows, for panorama sources, and its CPU copy.
    pub sky_panorama: Option<(wgpu::Texture, Arc<SkyPanorama>)>,
    /// Irradiance / π as SH coefficients (l ≤ 2, R&H 2001 order), for export and inspection.
    pub sh: [[f32; 3]; 9],
    /// The settings the maps were baked with (sizes, mips, sample counts).
    pub settings: IblSettings,
    /// Baked from the procedural sky: the skybox keeps drawing the sky itself, sun included.
    pub procedural_sky: bool,
    /// Radiance = stored value × this. Cubes hold radiance scaled by a power of two that brings
    /// the source's brightest texel near 2^15, so suns far above f16's 65504 keep their energy
    /// and dim environments keep their precision.
    pub radiance_scale: f32,
    /// False when every map is black (the renderer's maps before any environment, or after a
    /// black one): the scene gets no image-based light, and the PBR pass uses its variant
    /// without the environment lookups, which gives the same image.
    pub lights: bool,
    /// The same maps on the CPU, once known (uploaded from them, or downloaded when the renderer
    /// is given the maps): what [`crate::Renderer::recover`] uploads on a new device.
    pub(crate) cpu: Option<Arc<BakedIbl>>,
}

/// What the skybox shows of a panorama source: the panorama itself at its own resolution (at
/// most [`SkyPanorama::MAX_WIDTH`] wide, box-filtered down by whole factors past it), RGBA f16
/// scaled like the cubes, with its mip chain. Sampled directly, it is resampled once on its way
/// to the screen, where the specular cube's mip 0 (a 256² cube made from the same panorama) was
/// a second, blurring resampling.
#[derive(Clone, Debug, PartialEq)]
pub struct SkyPanorama {
    /// Width of mip 0, in texels.
    pub width: u32,
    /// Height of mip 0, in texels.
    pub height: u32,
    /// Per mip (each half the size of the one before, down to one texel high), RGBA f16 rows
    /// top first.
    pub mips: Vec<Vec<u16>>,
}

impl SkyPanorama {
    /// Widest panorama kept as it is (64 MiB of f16 RGBA at 4096 x 2048).
    pub const MAX_WIDTH: u32 = 4096;

    /// The panorama `image` (one layer of linear RGBA) times `scale`, as the skybox shows it.
    pub fn from_image(image: &crate::assets::HdrImage, scale: f32) -> Self {
        let to_half = |level: &crate::assets::HdrImage| -> Vec<u16> {
            let texels = level.rgba.iter().take((level.width * level.height * 4) as usize).enumerate();
            texels
                .map(|(i, &v)| {
                    let v = if i % 4 == 3 { 1.0 } else { v * scale };
                    half::f16::from_f32(if v.is_finite() { v.clamp(0.0, 65504.0) } else { 0.0 }).to_bits()
                })
                .collect()
        };
        use std::borrow::Cow;
        let blank = crate::assets::HdrImage { width: 1, height: 1, layers: 1, rgba: vec![0.0; 4] };
        let usable = image.width > 0 && image.height > 0 && image.layers == 1;
        let usable = usable && image.rgba.len() >= (image.width * image.height * 4) as usize;
        let mut level = Cow::Borrowed(if usable { image } else { &blank });
        while level.width > Self::MAX_WIDTH && level.height > 1 {
            level = Cow::Owned(level.downscaled(2));
        }
        let (width, height) = (level.width, level.height);
        let mut mips = vec![to_half(&level)];
        while level.width > 1 && level.height > 1 {
            level = Cow::Owned(level.downscaled(2));
            mips.push(to_half(&level));
        }
        Self { width, height, mips }
    }

    /// Size of mip `mip`.
    pub fn mip_size(&self, mip: usize) -> (u32, u32) {
        ((self.width >> mip).max(1), (self.height >> mip).max(1))
    }

    /// Bytes of texel data held.
    pub fn byte_len(&self) -> u64 {
        2 * self.mips.iter().map(Vec::len).sum::<usize>() as u64
    }

    /// The texture the skybox samples: from the first mip the device can hold (a device whose
    /// largest 2D texture is narrower than the panorama gets it halved until it fits).
    pub(crate) fn upload(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> wgpu::Texture {
        let max = device.limits().max_texture_dimension_2d.max(1);
        let fits = |m: usize| self.mip_size(m).0 <= max && self.mip_size(m).1 <= max;
        let first = (0..self.mips.len()).find(|&m| fits(m)).unwrap_or(self.mips.len().max(1) - 1);
        let (width, height) = self.mip_size(first);
        let levels = self.mips.len().saturating_sub(first).max(1);
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("ibl::sky_panorama"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: levels as u32,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: CUBE_FORMAT,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        for (level, data) in self.mips.iter().skip(first).enumerate() {
            let (w, h) = self.mip_size(first + level);
            queue.write_texture(
                wgpu::TexelCopyTextureInfo { mip_level: level as u32, ..texture.as_image_copy() },
                bytemuck::cast_slice(data),
                wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(w * 8), rows_per_image: Some(h) },
                wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            );
        }
        texture
    }
}

/// A baked environment on the CPU (f16 texel bits), as the disk cache and `bake-ibl` hold it.
#[derive(Clone, Debug, PartialEq)]
pub struct BakedIbl {
    /// The settings the maps were baked with (sizes of every map below).
    pub settings: IblSettings,
    /// Per specular mip: 6 faces of RGBA f16, face after face, rows top first.
    pub specular: Vec<Vec<u16>>,
    /// Per sheen mip ([`IblSettings::sheen_mip_size`]): the Charlie-prefiltered cube, laid out
    /// as `specular`.
    pub sheen: Vec<Vec<u16>>,
    /// Irradiance / π: 6 faces of RGBA f16, face after face, rows top first (× `radiance_scale`).
    pub irradiance: Vec<u16>,
    /// The split-sum BRDF LUT: RGBA f16 (A, B, A + B, E_sheen) rows, x = n·v, y = roughness
    /// (the sheen's roughness for E_sheen, the Charlie lobe's directional albedo).
    pub lut: Vec<u16>,
    /// Irradiance / π as SH coefficients (see [`IblMaps::sh`]), in radiance units (not scaled).
    pub sh: [[f32; 3]; 9],
    /// Baked from the procedural sky (see [`IblMaps::procedural_sky`]).
    pub procedural_sky: bool,
    /// Radiance = stored value × this (see [`IblMaps::radiance_scale`]).
    pub radiance_scale: f32,
    /// What the skybox shows of a panorama source (none for the other sources).
    pub sky_panorama: Option<Arc<SkyPanorama>>,
}

impl BakedIbl {
    /// Whether every cube texel and the LUT are zero (f16 +0 or -0): then every environment
    /// term of the PBR shader is zero too (its split-sum views included). It stops at the first
    /// texel that is not, so a real environment answers at once.
    pub fn is_black(&self) -> bool {
        let zero = |v: &u16| v & 0x7fff == 0;
        self.lut.iter().all(zero)
            && self.irradiance.iter().all(zero)
            && self.specular.iter().flatten().all(zero)
            && self.sheen.iter().flatten().all(zero)
    }

    /// Bytes of texel data held.
    pub fn byte_len(&self) -> u64 {
        let cubes = self.specular.iter().chain(&self.sheen).map(Vec::len).sum::<usize>();
        2 * (cubes + self.irradiance.len() + self.lut.len()) as u64
            + self.sky_panorama.as_ref().map_or(0, |p| p.byte_len())
    }

    /// Radiance (RGB) and alpha of texel (x, y) of `face` in specular mip `mip`.
    pub fn specular_texel(&self, mip: u32, face: usize, x: u32, y: u32) -> [f32; 4] {
        let size = self.settings.specular_mip_size(mip);
        self.scaled(texel(&self.specular[mip as usize], size, face, x, y))
    }

    /// Charlie-prefiltered radiance (RGB) and alpha of texel (x, y) of `face` in sheen mip `mip`.
    pub fn sheen_texel(&self, mip: u32, face: usize, x: u32, y: u32) -> [f32; 4] {
        let size = self.settings.sheen_mip_size(mip);
        self.scaled(texel(&self.sheen[mip as usize], size, face, x, y))
    }

    /// Irradiance / π (RGB) and alpha of texel (x, y) of `face` of the irradiance cube.
    pub fn irradiance_texel(&self, face: usize, x: u32, y: u32) -> [f32; 4] {
        self.scaled(texel(&self.irradiance, self.settings.irradiance_size, face, x, y))
    }

    pub(super) fn scaled(&self, [r, g, b, a]: [f32; 4]) -> [f32; 4] {
        let k = self.radiance_scale;
        [r * k, g * k, b * k, a]
    }

    /// (A, B, A + B, E_sheen) of LUT texel (x = n·v index, y = roughness index).
    pub fn lut_texel(&self, x: u32, y: u32) -> [f32; 4] {
        texel(&self.lut, self.settings.lut_size, 0, x, y)
    }
}

pub(super) fn texel(data: &[u16], size: u32, face: usize, x: u32, y: u32) -> [f32; 4] {
    let i = (((face as u32 * size + y) * size + x) * 4) as usize;
    std::array::from_fn(|c| half::f16::from_bits(data[i + c]).to_f32())
}

/// The six faces of mip `mip` of a cube, RGBA f16 face after face. A shader copies them into a
/// 7-layer array first: GL backends cannot copy out of a cube map (copies read zeros).
pub(super) fn read_cube_mip(gpu: &Gpu, pipelines: &IblPipelines, cube: &wgpu::Texture, mip: u32) -> Result<Vec<u8>> {
    let size = (cube.width() >> mip).max(1);
    let staging = StagedFaces::new(&gpu.device, size);
    gpu.scoped("copying environment faces", || {
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        let source = mip_view(cube, mip, wgpu::TextureViewDimension::Cube);
        let resources = [
            (b::downsample::UPPER, wgpu::BindingResource::TextureView(&source)),
            (b::downsample::OUTPUT, staging.binding()),
            (b::downsample::NEAREST, wgpu::BindingResource::Sampler(&pipelines.nearest)),
        ];
        let params = FaceParams::new(size);
        dispatch(&mut encoder, &gpu.device, &pipelines.copy_faces, &params, &resources, cube_groups(size));
        gpu.queue.submit([encoder.finish()]);
    })?;
    let mut bytes = readback::read_texture_mip(gpu, &staging.texture, 0, 8)?;
    bytes.truncate((size * size * 8 * 6) as usize);
    Ok(bytes)
}

impl IblMaps {
    /// 1x1 black cubes and LUT: no image-based light (the renderer's state before any bake).
    pub(crate) fn black(device: &wgpu::Device, queue: &wgpu::Queue) -> Self {
        let settings = IblSettings {
            specular_size: 1,
            specular_mips: 1,
            irradiance_size: 1,
            irradiance_source_size: 1,
            lut_size: 1,
            ..IblSettings::default()
        };
        let baked = BakedIbl {
            settings,
            specular: vec![vec![0; 24]],
            sheen: vec![vec![0; 24]],
            irradiance: vec![0; 24],
            lut: vec![0; 4],
            sh: [[0.0; 3]; 9],
            procedural_sky: true,
            radiance_scale: 1.0,
            sky_panorama: None,
        };
        Self::upload(device, queue, Arc::new(baked))
    }

    /// Creates the maps from a CPU bake (a cache entry), checking nothing: [`super::cache::load`] did.
    pub fn upload(device: &wgpu::Device, queue: &wgpu::Queue, baked: Arc<BakedIbl>) -> Self {
        let s = baked.settings;
        let write = |texture: &wgpu::Texture, mip: u32, size: u32, layers: u32, data: &[u16]| {
            queue.write_texture(
                wgpu::TexelCopyTextureInfo { mip_level: mip, ..texture.as_image_copy() },
                bytemuck::cast_slice(data),
                wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(size * 8), rows_per_image: Some(size) },
                wgpu::Extent3d { width: size, height: size, depth_or_array_layers: layers },
            );
        };
        let specular = map_texture(device, "ibl::specular", s.specular_size, s.specular_mips, 6);
        for (mip, data) in baked.specular.iter().enumerate() {
            write(&specular, mip as u32, s.specular_mip_size(mip as u32), 6, data);
        }
        let sheen = map_texture(device, "ibl::sheen", s.sheen_size(), s.specular_mips, 6);
        for (mip, data) in baked.sheen.iter().enumerate() {
            write(&sheen, mip as u32, s.sheen_mip_size(mip as u32), 6, data);
        }
        let irradiance = map_texture(device, "ibl::irradiance", s.irradiance_size, 1, 6);
        write(&irradiance, 0, s.irradiance_size, 6, &baked.irradiance);
        let lut = map_texture(device, "ibl::brdf_lut", s.lut_size, 1, 1);
        write(&lut, 0, s.lut_size, 1, &baked.lut);
        let sky_panorama = baked.sky_panorama.as_ref().map(|p| (p.upload(device, queue), p.clone()));
        Self {
            specular,
            sheen,
            irradiance,
            lut,
            sky_panorama,
            sh: baked.sh,
            settings: s,
            procedural_sky: baked.procedural_sky,
            radiance_scale: baked.radiance_scale,
            lights: !baked.is_black(),
            cpu: Some(baked),
        }
    }

    /// Reads the maps back to the CPU ([`crate::Renderer::download_environment`]).
    pub(crate) fn download(&self, gpu: &Gpu, pipelines: &IblPipelines) -> Result<BakedIbl> {
        let halves = |bytes: Vec<u8>| -> Vec<u16> { bytemuck::pod_collect_to_vec(&bytes) };
        let mut specular = Vec::new();
        let mut sheen = Vec::new();
        for mip in 0..self.settings.specular_mips {
            specular.push(halves(read_cube_mip(gpu, pipelines, &self.specular, mip)?));
            sheen.push(halves(read_cube_mip(gpu, pipelines, &self.sheen, mip)?));
        }
        Ok(BakedIbl {
            settings: self.settings,
            specular,
            sheen,
            irradiance: halves(read_cube_mip(gpu, pipelines, &self.irradiance, 0)?),
            lut: halves(readback::read_texture_mip(gpu, &self.lut, 0, 8)?),
            sh: self.sh,
            procedural_sky: self.procedural_sky,
            radiance_scale: self.radiance_scale,
            sky_panorama: self.sky_panorama.as_ref().map(|(_, cpu)| cpu.clone()),
        })
    }

    /// Whether this LUT can be reused by a bake with `settings`.
    pub(crate) fn lut_matches(&self, settings: &IblSettings) -> bool {
        self.lut.width() == settings.lut_size
            && self.settings.lut_size == settings.lut_size
            && self.settings.lut_samples == settings.lut_samples
    }
}
