//! Image-based lighting: any environment source becomes a GGX-prefiltered specular cube, an
//! irradiance cube (plus 9 SH coefficients for export) and the split-sum BRDF LUT, all computed
//! with wgpu compute shaders (`shaders/ibl/`), cached on disk by content and settings.
//!
//! ```text
//!  EnvironmentSource ──read_source──▶ LoadedSource::Cached(BakedIbl) ──upload─────────────┐
//!  (file, faces, sky, colour)        LoadedSource::Bake(PreparedSource)                    │
//!                                     │ IblJob steps, one GPU submission each:             ▼
//!                                     ├ 1. source → cube mip 0 (to_cube.wgsl), copied  IblMaps ─▶ Renderer
//!                                     │    to specular mip 0; the brightest texels split     (group 1)
//!                                     │    off into an exact list (bright.wgsl); box-filter
//!                                     │    mip chain of the rest (downsample.wgsl)
//!                                     ├ 2. specular mip m, roughness m/(mips−1) (prefilter.wgsl)
//!                                     ├ 3. irradiance cube + SH (irradiance.wgsl)
//!                                     └ 4. BRDF LUT (brdf_lut.wgsl; reused while its settings match)
//! ```
//!
//! The specular cube's mip 0 is the sharp environment, which the skybox shows; mip m holds
//! roughness m / (mips − 1), so shading reads lod = roughness × (mips − 1). Three things keep the
//! bake accurate against brute-force integrals (`tests/tests/ibl.rs`) at a few hundred samples:
//! filtered importance sampling; the brightest texels (a sun 10⁵ times the sky) taken out of the
//! sampled cube and added back exactly per texel; and wide lobes, which are smooth, evaluated on
//! a coarser grid and resampled. Cubes store radiance scaled by a power of two so that suns
//! above f16's 65504 keep their energy ([`IblMaps::radiance_scale`]).
//!
//! Irradiance is a small cube rather than 9 SH coefficients because a 9-term fit rings by up to
//! ~9% of the peak around a small bright source (Ramamoorthi & Hanrahan 2001); the cube is an
//! exact cosine-weighted quadrature over a small mip of the source plus the bright list.

pub mod cache;
pub mod convention;
pub mod export;
pub mod params;

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::time::Instant;

use wgpu::util::DeviceExt;

use crate::assets::environment::{self, EnvironmentSource, HdrImage};
use crate::error::{EngineError, Result};
use crate::gpu::Gpu;
use crate::gpu::readback;
use crate::gpu::shaders::{self, ShaderModuleSource};
use crate::settings::ProceduralSky;
use params::IblParams;

/// Texel format of every baked cube and of the LUT.
pub const CUBE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// Sizes and sample counts of a bake. Sizes are powers of two.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IblSettings {
    /// Face size of the specular cube's mip 0 (and of the source cube).
    pub specular_size: u32,
    /// Mips of the specular cube; mip m holds roughness m / (mips − 1).
    pub specular_mips: u32,
    /// GGX samples per texel of specular mip 1 (filtered importance sampling keeps low counts
    /// smooth); coarser mips, which have fewer texels to evaluate, take up to twice as many.
    pub specular_samples: u32,
    /// Face size of the irradiance cube.
    pub irradiance_size: u32,
    /// Face size of the source mip the irradiance quadrature integrates over.
    pub irradiance_source_size: u32,
    /// Side of the BRDF LUT.
    pub lut_size: u32,
    /// GGX samples per LUT texel.
    pub lut_samples: u32,
    /// Largest channel value kept from the source (suppresses fireflies from tiny, very bright
    /// suns); 0 keeps everything.
    pub clamp: f32,
}

impl Default for IblSettings {
    fn default() -> Self {
        Self {
            specular_size: 256,
            specular_mips: 5,
            specular_samples: 640,
            irradiance_size: 16,
            irradiance_source_size: 16,
            lut_size: 128,
            lut_samples: 1024,
            clamp: 0.0,
        }
    }
}

fn invalid(message: String) -> EngineError {
    EngineError::InvalidSettings(message)
}

impl IblSettings {
    /// Checks that sizes are powers of two in range and counts are usable.
    pub fn validate(&self) -> Result<()> {
        let pow2 = |name: &str, v: u32, max: u32| {
            if v.is_power_of_two() && v <= max {
                Ok(())
            } else {
                Err(invalid(format!("{name} {v} must be a power of two in 1..={max}")))
            }
        };
        pow2("specular size", self.specular_size, 4096)?;
        pow2("irradiance size", self.irradiance_size, 256)?;
        pow2("irradiance source size", self.irradiance_source_size, 64)?;
        pow2("LUT size", self.lut_size, 1024)?;
        if self.irradiance_source_size > self.specular_size {
            return Err(invalid(format!(
                "irradiance source size {} is larger than the specular size {}",
                self.irradiance_source_size, self.specular_size
            )));
        }
        let max_mips = self.specular_size.ilog2() + 1;
        if !(2..=max_mips).contains(&self.specular_mips) {
            return Err(invalid(format!(
                "specular mips {} must be in 2..={max_mips} for size {}",
                self.specular_mips, self.specular_size
            )));
        }
        for (name, v) in [("specular samples", self.specular_samples), ("LUT samples", self.lut_samples)] {
            if !(1..=65536).contains(&v) {
                return Err(invalid(format!("{name} {v} must be in 1..=65536")));
            }
        }
        if !(self.clamp.is_finite() && self.clamp >= 0.0) {
            return Err(invalid(format!("clamp {} must be finite and non-negative", self.clamp)));
        }
        Ok(())
    }

    /// Perceptual roughness that specular mip `mip` holds.
    pub fn roughness(&self, mip: u32) -> f32 {
        mip as f32 / (self.specular_mips - 1) as f32
    }

    /// Face size of specular mip `mip`.
    pub fn specular_mip_size(&self, mip: u32) -> u32 {
        (self.specular_size >> mip).max(1)
    }

    /// Face size the GGX lobe of specular mip `mip` is evaluated at before it is resampled to
    /// the mip's own size: about twelve texels across the lobe (whose width in l is about
    /// 4 atan(alpha)), rounded to a power of two, never below 16 or above the mip's size.
    pub fn prefilter_eval_size(&self, mip: u32) -> u32 {
        let alpha = self.roughness(mip).powi(2).max(1e-4);
        let texel_degrees = (4.0 * alpha.atan()).to_degrees() / 12.0;
        let wanted = (90.0 / texel_degrees).log2().round().clamp(4.0, 12.0) as u32;
        (1u32 << wanted).min(self.specular_mip_size(mip))
    }

    /// GGX samples drawn per texel of specular mip `mip`.
    pub fn prefilter_sample_count(&self, mip: u32) -> u32 {
        let texels = |m: u32| (self.prefilter_eval_size(m) as u64).pow(2);
        let boost = (texels(1) / texels(mip).max(1)).clamp(1, 2) as u32;
        self.specular_samples.saturating_mul(boost).min(65536)
    }

    /// The sample table of specular mip `mip`, shared by all its texels: for each GGX-sampled
    /// half vector whose reflection l lies above the horizon, l in the texel's frame (z = n)
    /// and the source mip to read it at (filtered importance sampling: the mip whose texel
    /// solid angle is the sample's 1 / (N pdf)); plus the sum of n·l over the table.
    pub fn prefilter_samples(&self, mip: u32) -> (Vec<[f32; 4]>, f32) {
        use std::f32::consts::PI;
        let count = self.prefilter_sample_count(mip);
        let alpha = self.roughness(mip).powi(2).max(1e-4);
        let a2 = alpha * alpha;
        let texel_solid_angle = 4.0 * PI / (6.0 * (self.specular_size as f32).powi(2));
        let max_lod = (self.source_mips() - 1) as f32;
        let mut table = Vec::with_capacity(count as usize);
        let mut weight = 0.0;
        for i in 0..count {
            // Hammersley point i (Dammertz), then GGX half vector (Walter et al. 2007, eq. 35-36).
            let (u, v) = (i as f32 / count as f32, i.reverse_bits() as f32 * 2.328_306_4e-10);
            let cos_h = ((1.0 - v) / (1.0 + (a2 - 1.0) * v)).sqrt();
            let sin_h = (1.0 - cos_h * cos_h).max(0.0).sqrt();
            let phi = 2.0 * PI * u;
            let h = glam::Vec3::new(sin_h * phi.cos(), sin_h * phi.sin(), cos_h);
            let l = 2.0 * cos_h * h - glam::Vec3::Z;
            if l.z <= 0.0 {
                continue;
            }
            // pdf(l) = D(h) n.h / (4 v.h) = D(h) / 4 with v = n.
            let d = a2 / (PI * ((cos_h * cos_h) * (a2 - 1.0) + 1.0).powi(2));
            let sample_solid_angle = 4.0 / (count as f32 * d);
            let lod = (0.5 * (sample_solid_angle / texel_solid_angle).log2()).clamp(0.0, max_lod).round();
            table.push([l.x, l.y, l.z, lod]);
            weight += l.z;
        }
        (table, weight)
    }

    /// Mips of the source cube: a full chain down to 1x1.
    pub fn source_mips(&self) -> u32 {
        self.specular_size.ilog2() + 1
    }

    /// The settings as bytes, part of the cache key.
    pub(crate) fn key_bytes(&self) -> Vec<u8> {
        let fields = [
            self.specular_size,
            self.specular_mips,
            self.specular_samples,
            self.irradiance_size,
            self.irradiance_source_size,
            self.lut_size,
            self.lut_samples,
            self.clamp.to_bits(),
        ];
        fields.iter().flat_map(|v| v.to_le_bytes()).collect()
    }
}

/// A baked environment on the GPU, ready for [`crate::Renderer::set_environment`].
#[derive(Clone, Debug)]
pub struct IblMaps {
    /// GGX-prefiltered radiance; mip 0 is the sharp environment.
    pub specular: wgpu::Texture,
    /// Irradiance / π.
    pub irradiance: wgpu::Texture,
    /// (A, B, A + B) at (n·v, roughness).
    pub lut: wgpu::Texture,
    /// Irradiance / π as SH coefficients (l ≤ 2, R&H 2001 order), for export and inspection.
    pub sh: [[f32; 3]; 9],
    pub settings: IblSettings,
    /// Baked from the procedural sky: the skybox keeps drawing the sky itself, sun included.
    pub procedural_sky: bool,
    /// Radiance = stored value × this. Cubes hold radiance scaled by a power of two that brings
    /// the source's brightest texel near 2^15, so suns far above f16's 65504 keep their energy
    /// and dim environments keep their precision.
    pub radiance_scale: f32,
}

/// A baked environment on the CPU (f16 texel bits), as the disk cache and `bake-ibl` hold it.
#[derive(Clone, Debug, PartialEq)]
pub struct BakedIbl {
    pub settings: IblSettings,
    /// Per specular mip: 6 faces of RGBA f16, face after face, rows top first.
    pub specular: Vec<Vec<u16>>,
    pub irradiance: Vec<u16>,
    pub lut: Vec<u16>,
    pub sh: [[f32; 3]; 9],
    pub procedural_sky: bool,
    /// Radiance = stored value × this (see [`IblMaps::radiance_scale`]).
    pub radiance_scale: f32,
}

impl BakedIbl {
    /// Radiance (RGB) and alpha of texel (x, y) of `face` in specular mip `mip`.
    pub fn specular_texel(&self, mip: u32, face: usize, x: u32, y: u32) -> [f32; 4] {
        let size = self.settings.specular_mip_size(mip);
        self.scaled(texel(&self.specular[mip as usize], size, face, x, y))
    }

    /// Irradiance / π (RGB) and alpha of texel (x, y) of `face` of the irradiance cube.
    pub fn irradiance_texel(&self, face: usize, x: u32, y: u32) -> [f32; 4] {
        self.scaled(texel(&self.irradiance, self.settings.irradiance_size, face, x, y))
    }

    fn scaled(&self, [r, g, b, a]: [f32; 4]) -> [f32; 4] {
        let k = self.radiance_scale;
        [r * k, g * k, b * k, a]
    }

    /// (A, B, A + B) of LUT texel (x = n·v index, y = roughness index).
    pub fn lut_texel(&self, x: u32, y: u32) -> [f32; 4] {
        texel(&self.lut, self.settings.lut_size, 0, x, y)
    }
}

fn texel(data: &[u16], size: u32, face: usize, x: u32, y: u32) -> [f32; 4] {
    let i = (((face as u32 * size + y) * size + x) * 4) as usize;
    std::array::from_fn(|c| half::f16::from_bits(data[i + c]).to_f32())
}

/// A source decoded on the CPU and ready to bake.
#[derive(Clone, Debug)]
pub struct PreparedSource {
    kind: SourceKind,
    /// Power of two the source is multiplied by in the cubes (1 / [`IblMaps::radiance_scale`]).
    store_scale: f32,
    /// Cache key: the source's content and the settings.
    pub key: u64,
    pub description: String,
}

impl PreparedSource {
    /// An equirectangular panorama already in memory (generated, or decoded by the app).
    pub fn panorama(mut image: HdrImage, description: &str) -> Self {
        Self::from_image(SourceKind::Equirect, &mut image, description)
    }

    /// Six faces already in memory: one 6-layer square image, layers +X -X +Y -Y +Z -Z.
    pub fn faces(mut image: HdrImage, description: &str) -> Self {
        Self::from_image(SourceKind::Faces, &mut image, description)
    }

    fn from_image(kind: fn(HdrImage) -> SourceKind, image: &mut HdrImage, description: &str) -> Self {
        let zeroed = image.sanitize();
        if zeroed > 0 {
            log::warn!("{description}: {zeroed} non-finite or negative channel values set to 0");
        }
        let mut key = cache::Hasher::new();
        key.write(&[image.width, image.height, image.layers].map(u32::to_le_bytes).concat());
        key.write(bytemuck::cast_slice(&image.rgba));
        Self::new(kind(std::mem::take(image)), key.finish(), description.to_string())
    }

    fn new(kind: SourceKind, key: u64, description: String) -> Self {
        let brightest = match &kind {
            SourceKind::Equirect(image) | SourceKind::Faces(image) => image.max_value(),
            SourceKind::Sky(sky) => {
                [sky.zenith, sky.horizon, sky.ground].iter().flatten().fold(0.0f32, |a, &b| a.max(b))
            }
            SourceKind::Uniform(rgb) => rgb.iter().fold(0.0f32, |a, &b| a.max(b)),
        };
        // 2^k with brightest × 2^k in (2^14, 2^15]; black sources keep 1.
        let exponent = if brightest > 0.0 && brightest.is_finite() { 15 - brightest.log2().ceil() as i32 } else { 0 };
        let store_scale = 2f32.powi(exponent.clamp(-60, 60));
        Self { kind, store_scale, key, description }
    }
}

#[derive(Clone, Debug)]
enum SourceKind {
    Equirect(HdrImage),
    Faces(HdrImage),
    Sky(ProceduralSky),
    Uniform([f32; 3]),
}

/// What [`read_source`] found.
#[derive(Debug)]
pub enum LoadedSource {
    /// A valid cache entry for this source and these settings.
    Cached(BakedIbl),
    /// A source to bake (no cache, or its entry was missing, stale or corrupt).
    Bake(PreparedSource),
}

/// Seconds spent in each part of loading an environment.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IblTimings {
    /// Reading and hashing the source, and reading the cache.
    pub read: f64,
    /// Decoding the panorama or faces.
    pub decode: f64,
    /// The GPU bake, submission to completion.
    pub bake: f64,
    /// Reading the bake back and writing the cache entry.
    pub cache_write: f64,
    /// Uploading a cached bake.
    pub upload: f64,
    pub cached: bool,
}

/// Reads `source` on the CPU: the cache entry when `cache_dir` has a valid one for this content
/// and `settings`, else the decoded source. Safe to call on a worker thread.
pub fn read_source(
    source: &EnvironmentSource,
    settings: &IblSettings,
    cache_dir: Option<&Path>,
    timings: &mut IblTimings,
) -> Result<LoadedSource> {
    settings.validate()?;
    let start = Instant::now();
    let mut key = cache::Hasher::new();
    key.write(&cache::FORMAT_VERSION.to_le_bytes());
    key.write(&settings.key_bytes());
    enum Raw {
        Panorama(PathBuf, Vec<u8>),
        Faces(String, Vec<(PathBuf, Vec<u8>)>),
    }
    let raw = match source {
        EnvironmentSource::Sky(sky) => {
            key.write(b"sky");
            for v in [sky.zenith, sky.horizon, sky.ground] {
                key.write(bytemuck::cast_slice(&v));
            }
            None
        }
        EnvironmentSource::Uniform(rgb) => {
            key.write(b"uniform");
            key.write(bytemuck::cast_slice(rgb));
            None
        }
        EnvironmentSource::Panorama(path) => {
            let bytes = environment::read_file(path)?;
            key.write(b"panorama");
            key.write(&bytes);
            Some(Raw::Panorama(path.clone(), bytes))
        }
        EnvironmentSource::Faces(pattern) => {
            let paths = environment::face_paths(pattern)?;
            key.write(b"faces");
            let mut files = Vec::new();
            for path in paths {
                let bytes = environment::read_file(&path)?;
                key.write(&bytes);
                files.push((path, bytes));
            }
            Some(Raw::Faces(pattern.clone(), files))
        }
    };
    let key = key.finish();
    if let Some(dir) = cache_dir
        && let Some(baked) = cache::load(&cache::entry_path(dir, key), key, settings)
    {
        timings.read = start.elapsed().as_secs_f64();
        timings.cached = true;
        return Ok(LoadedSource::Cached(baked));
    }
    timings.read = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let kind = match (source, raw) {
        (EnvironmentSource::Sky(sky), _) => SourceKind::Sky(*sky),
        (EnvironmentSource::Uniform(rgb), _) => SourceKind::Uniform(*rgb),
        (_, Some(Raw::Panorama(path, bytes))) => SourceKind::Equirect(environment::decode_hdr_image(&path, &bytes)?),
        (_, Some(Raw::Faces(pattern, files))) => {
            let mut faces = Vec::new();
            for (path, bytes) in files {
                faces.push(environment::decode_hdr_image(&path, &bytes)?);
            }
            SourceKind::Faces(environment::stack_faces(&pattern, faces)?)
        }
        _ => return Err(invalid("environment source without data".into())),
    };
    timings.decode = start.elapsed().as_secs_f64();
    Ok(LoadedSource::Bake(PreparedSource::new(kind, key, source.describe())))
}

/// The bake's compute pipelines, built once per renderer on the first bake.
#[derive(Debug)]
pub(crate) struct IblPipelines {
    to_cube: wgpu::ComputePipeline,
    histogram: wgpu::ComputePipeline,
    threshold: wgpu::ComputePipeline,
    extract: wgpu::ComputePipeline,
    downsample: wgpu::ComputePipeline,
    copy_faces: wgpu::ComputePipeline,
    prefilter: wgpu::ComputePipeline,
    upsample: wgpu::ComputePipeline,
    irradiance: wgpu::ComputePipeline,
    project_sh: wgpu::ComputePipeline,
    lut: wgpu::ComputePipeline,
    sampler: wgpu::Sampler,
    /// Exact texel reads of cubes (`cube_texel` in cubemap.wgsl).
    nearest: wgpu::Sampler,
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

const MAP_USAGE: wgpu::TextureUsages = wgpu::TextureUsages::TEXTURE_BINDING
    .union(wgpu::TextureUsages::STORAGE_BINDING)
    .union(wgpu::TextureUsages::COPY_SRC)
    .union(wgpu::TextureUsages::COPY_DST);

fn map_texture(device: &wgpu::Device, label: &str, size: u32, mips: u32, layers: u32) -> wgpu::Texture {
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
struct StagedFaces {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
}

impl StagedFaces {
    fn new(device: &wgpu::Device, size: u32) -> Self {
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

    fn binding(&self) -> wgpu::BindingResource<'_> {
        wgpu::BindingResource::TextureView(&self.view)
    }

    /// Records the copy of the six faces into mip `mip` of `cube`.
    fn copy_to(&self, encoder: &mut wgpu::CommandEncoder, cube: &wgpu::Texture, mip: u32) {
        let size = self.texture.width();
        encoder.copy_texture_to_texture(
            self.texture.as_image_copy(),
            wgpu::TexelCopyTextureInfo { mip_level: mip, ..cube.as_image_copy() },
            wgpu::Extent3d { width: size, height: size, depth_or_array_layers: 6 },
        );
    }
}

fn mip_view(texture: &wgpu::Texture, mip: u32, dimension: wgpu::TextureViewDimension) -> wgpu::TextureView {
    texture.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(dimension),
        base_mip_level: mip,
        mip_level_count: Some(1),
        ..Default::default()
    })
}

fn dispatch(
    encoder: &mut wgpu::CommandEncoder,
    device: &wgpu::Device,
    pipeline: &wgpu::ComputePipeline,
    params: &IblParams,
    resources: &[(u32, wgpu::BindingResource<'_>)],
    workgroups: (u32, u32, u32),
) {
    let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("ibl::params"),
        contents: bytemuck::bytes_of(params),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let mut entries = vec![wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() }];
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

/// `BRIGHT_CAPACITY`, `HISTOGRAM_BINS` and `BRIGHT_BLOCK` of `shaders/ibl/params.wgsl`.
const BRIGHT_CAPACITY: u64 = 1024;
const HISTOGRAM_BINS: u64 = 64;
const BRIGHT_BLOCK: u32 = 4;

fn storage_buffer(device: &wgpu::Device, label: &str, size: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    })
}

fn cube_groups(size: u32) -> (u32, u32, u32) {
    (size.div_ceil(8), size.div_ceil(8), 6)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Step {
    SourceCube,
    Prefilter(u32),
    Irradiance,
    Lut,
}

/// A bake in progress: each [`crate::Renderer::step_environment`] call submits one step, so a
/// viewer can keep drawing frames (and show [`IblJob::progress`]) while it runs.
#[derive(Debug)]
pub struct IblJob {
    steps: VecDeque<Step>,
    total: usize,
    source: Option<PreparedSource>,
    settings: IblSettings,
    source_cube: wgpu::Texture,
    specular: wgpu::Texture,
    irradiance: wgpu::Texture,
    lut: wgpu::Texture,
    sh_buffer: wgpu::Buffer,
    sh_readback: wgpu::Buffer,
    /// `BrightStats` of bright.wgsl (count, threshold, histogram) and the bright-texel list.
    bright_stats: wgpu::Buffer,
    bright_list: wgpu::Buffer,
    procedural_sky: bool,
    radiance_scale: f32,
    started: Instant,
}

impl IblJob {
    /// Creates the bake's textures; `lut` is an earlier bake's LUT when its settings match.
    pub(crate) fn new(
        device: &wgpu::Device,
        source: PreparedSource,
        settings: IblSettings,
        lut: Option<wgpu::Texture>,
    ) -> Result<Self> {
        settings.validate()?;
        let mut steps = VecDeque::from([Step::SourceCube]);
        steps.extend((1..settings.specular_mips).map(Step::Prefilter));
        steps.push_back(Step::Irradiance);
        if lut.is_none() {
            steps.push_back(Step::Lut);
        }
        let sh_size = 9 * 16;
        let procedural_sky = matches!(source.kind, SourceKind::Sky(_));
        let radiance_scale = 1.0 / source.store_scale;
        Ok(Self {
            radiance_scale,
            total: steps.len(),
            steps,
            source_cube: map_texture(device, "ibl::source_cube", settings.specular_size, settings.source_mips(), 6),
            specular: map_texture(device, "ibl::specular", settings.specular_size, settings.specular_mips, 6),
            irradiance: map_texture(device, "ibl::irradiance", settings.irradiance_size, 1, 6),
            lut: lut.unwrap_or_else(|| map_texture(device, "ibl::brdf_lut", settings.lut_size, 1, 1)),
            sh_buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("ibl::sh"),
                size: sh_size,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            sh_readback: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("ibl::sh_readback"),
                size: sh_size,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            bright_stats: storage_buffer(device, "ibl::bright_stats", 16 + 4 * HISTOGRAM_BINS),
            bright_list: storage_buffer(device, "ibl::bright_list", 32 * BRIGHT_CAPACITY),
            source: Some(source),
            settings,
            procedural_sky,
            started: Instant::now(),
        })
    }

    /// Fraction of steps submitted, in [0, 1].
    pub fn progress(&self) -> f32 {
        1.0 - self.steps.len() as f32 / self.total as f32
    }

    /// Whether every step has been submitted.
    pub fn is_done(&self) -> bool {
        self.steps.is_empty()
    }

    /// Seconds since the job was created.
    pub fn elapsed(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// Records and submits the next step; returns whether the job is done.
    pub(crate) fn step(&mut self, gpu: &Gpu, pipelines: &IblPipelines) -> Result<bool> {
        let Some(step) = self.steps.pop_front() else { return Ok(true) };
        let device = &gpu.device;
        gpu.scoped("baking the environment", || -> Result<()> {
            let mut encoder =
                device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("ibl::encoder") });
            match step {
                Step::SourceCube => self.record_source_cube(gpu, pipelines, &mut encoder)?,
                Step::Prefilter(mip) => self.record_prefilter(device, pipelines, &mut encoder, mip),
                Step::Irradiance => self.record_irradiance(device, pipelines, &mut encoder),
                Step::Lut => self.record_lut(device, pipelines, &mut encoder),
            }
            gpu.queue.submit([encoder.finish()]);
            Ok(())
        })??;
        Ok(self.steps.is_empty())
    }

    fn record_source_cube(
        &mut self,
        gpu: &Gpu,
        pipelines: &IblPipelines,
        encoder: &mut wgpu::CommandEncoder,
    ) -> Result<()> {
        let device = &gpu.device;
        let s = self.settings;
        let source = self.source.take().ok_or_else(|| invalid("environment source already used".into()))?;
        let mut params =
            IblParams { sizes: [s.specular_size, 0, s.specular_size, s.source_mips()], ..Default::default() };
        params.shape[1] = s.clamp;
        params.shape[2] = source.store_scale;
        let placeholder = HdrImage { width: 1, height: 1, layers: 1, rgba: vec![0.0; 4] };
        let image = match &source.kind {
            SourceKind::Equirect(image) => {
                let taps = image.width.div_ceil(4 * s.specular_size).clamp(1, 8);
                params.source = [0, taps, image.width, image.height];
                image
            }
            SourceKind::Faces(image) => {
                let taps = image.width.div_ceil(s.specular_size).clamp(1, 8);
                params.source = [1, taps, image.width, image.height];
                image
            }
            SourceKind::Sky(sky) => {
                params.source = [2, 1, 1, 1];
                params.zenith = [sky.zenith[0], sky.zenith[1], sky.zenith[2], 0.0];
                params.horizon = [sky.horizon[0], sky.horizon[1], sky.horizon[2], 0.0];
                params.ground = [sky.ground[0], sky.ground[1], sky.ground[2], 0.0];
                &placeholder
            }
            SourceKind::Uniform(rgb) => {
                params.source = [3, 1, 1, 1];
                params.color = [rgb[0], rgb[1], rgb[2], 1.0];
                &placeholder
            }
        };
        let max = device.limits().max_texture_dimension_2d;
        if image.width > max || image.height > max {
            return Err(EngineError::Environment {
                path: PathBuf::from(&source.description),
                message: format!("{}x{} is over this GPU's {max}-texel limit", image.width, image.height),
            });
        }
        let upload = |width: u32, height: u32, layers: u32, rgba: &[f32], dimension| {
            let texture = device.create_texture_with_data(
                &gpu.queue,
                &wgpu::TextureDescriptor {
                    label: Some("ibl::source_image"),
                    size: wgpu::Extent3d { width, height, depth_or_array_layers: layers },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: wgpu::TextureFormat::Rgba32Float,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING,
                    view_formats: &[],
                },
                wgpu::util::TextureDataOrder::LayerMajor,
                bytemuck::cast_slice(rgba),
            );
            texture.create_view(&wgpu::TextureViewDescriptor { dimension: Some(dimension), ..Default::default() })
        };
        let (d2, d2_array) = (wgpu::TextureViewDimension::D2, wgpu::TextureViewDimension::D2Array);
        let (panorama, faces) = if image.layers == 6 {
            // A seventh, blank layer keeps GL backends from making the array a cube map.
            let mut rgba = image.rgba.clone();
            rgba.resize(rgba.len() / 6 * 7, 0.0);
            (upload(1, 1, 1, &[0.0; 4], d2), upload(image.width, image.height, 7, &rgba, d2_array))
        } else {
            (upload(image.width, image.height, 1, &image.rgba, d2), upload(1, 1, 2, &[0.0; 8], d2_array))
        };
        // Roughness 0 is a mirror: specular mip 0 is the source itself, sun and all.
        let out = StagedFaces::new(device, s.specular_size);
        let resources = [
            (1, wgpu::BindingResource::TextureView(&panorama)),
            (3, wgpu::BindingResource::TextureView(&faces)),
            (2, out.binding()),
        ];
        dispatch(encoder, device, &pipelines.to_cube, &params, &resources, cube_groups(s.specular_size));
        out.copy_to(encoder, &self.specular, 0);
        // The brightest texels leave the filtered source for the exact list.
        let cube = wgpu::TextureViewDimension::Cube;
        let nearest = wgpu::BindingResource::Sampler(&pipelines.nearest);
        let full = mip_view(&self.specular, 0, cube);
        let stats = self.bright_stats.as_entire_binding();
        let mip0 = IblParams { sizes: [s.specular_size, 0, 0, 0], ..Default::default() };
        let texture = |view| wgpu::BindingResource::TextureView(view);
        let size0 = cube_groups(s.specular_size);
        let histogram = [(1, texture(&full)), (3, stats.clone()), (5, nearest.clone())];
        dispatch(encoder, device, &pipelines.histogram, &mip0, &histogram, size0);
        dispatch(encoder, device, &pipelines.threshold, &mip0, &[(3, stats.clone())], (1, 1, 1));
        let smooth = StagedFaces::new(device, s.specular_size);
        let list = self.bright_list.as_entire_binding();
        let resources = [(1, texture(&full)), (2, smooth.binding()), (3, stats), (4, list), (5, nearest.clone())];
        let blocks = (s.specular_size / BRIGHT_BLOCK).max(1);
        dispatch(encoder, device, &pipelines.extract, &mip0, &resources, cube_groups(blocks));
        smooth.copy_to(encoder, &self.source_cube, 0);
        for mip in 1..s.source_mips() {
            let size = (s.specular_size >> mip).max(1);
            let upper = mip_view(&self.source_cube, mip - 1, cube);
            let out = StagedFaces::new(device, size);
            let params = IblParams { sizes: [size, 0, 0, 0], ..Default::default() };
            let resources = [(1, wgpu::BindingResource::TextureView(&upper)), (2, out.binding()), (3, nearest.clone())];
            dispatch(encoder, device, &pipelines.downsample, &params, &resources, cube_groups(size));
            out.copy_to(encoder, &self.source_cube, mip);
        }
        Ok(())
    }

    fn record_prefilter(
        &self,
        device: &wgpu::Device,
        pipelines: &IblPipelines,
        encoder: &mut wgpu::CommandEncoder,
        mip: u32,
    ) {
        let s = self.settings;
        let size = s.specular_mip_size(mip);
        let eval = s.prefilter_eval_size(mip);
        let cube_view = |texture: &wgpu::Texture| {
            texture.create_view(&wgpu::TextureViewDescriptor {
                dimension: Some(wgpu::TextureViewDimension::Cube),
                ..Default::default()
            })
        };
        let cube = cube_view(&self.source_cube);
        // The lobe is evaluated into `first`: the mip itself, or a coarse cube the upsample reads.
        let first = StagedFaces::new(device, eval);
        let coarse = (eval < size).then(|| map_texture(device, "ibl::prefilter_coarse", eval, 1, 6));
        let (table, weight) = s.prefilter_samples(mip);
        let drawn = s.prefilter_sample_count(mip) as f32;
        let table_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("ibl::prefilter_samples"),
            contents: bytemuck::cast_slice(if table.is_empty() { &[[0.0f32; 4]][..] } else { &table[..] }),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let params = IblParams {
            source: [coarse.is_none() as u32, 0, 0, 0],
            sizes: [eval, table.len() as u32, s.specular_size, s.source_mips()],
            shape: [s.roughness(mip), 0.0, drawn, weight.max(1e-6)],
            ..Default::default()
        };
        dispatch(
            encoder,
            device,
            &pipelines.prefilter,
            &params,
            &[
                (1, wgpu::BindingResource::TextureView(&cube)),
                (2, wgpu::BindingResource::Sampler(&pipelines.sampler)),
                (3, first.binding()),
                (4, self.bright_stats.as_entire_binding()),
                (5, self.bright_list.as_entire_binding()),
                (6, table_buffer.as_entire_binding()),
            ],
            cube_groups(eval),
        );
        first.copy_to(encoder, coarse.as_ref().unwrap_or(&self.specular), if coarse.is_some() { 0 } else { mip });
        if let Some(coarse) = &coarse {
            let out = StagedFaces::new(device, size);
            let coarse_cube = cube_view(coarse);
            let params = IblParams { source: [0; 4], sizes: [size, eval, 0, 0], ..params };
            dispatch(
                encoder,
                device,
                &pipelines.upsample,
                &params,
                &[
                    (1, wgpu::BindingResource::TextureView(&coarse_cube)),
                    (2, wgpu::BindingResource::Sampler(&pipelines.nearest)),
                    (3, out.binding()),
                    (4, self.bright_stats.as_entire_binding()),
                    (5, self.bright_list.as_entire_binding()),
                ],
                cube_groups(size),
            );
            out.copy_to(encoder, &self.specular, mip);
        }
    }

    fn record_irradiance(&self, device: &wgpu::Device, pipelines: &IblPipelines, encoder: &mut wgpu::CommandEncoder) {
        let s = self.settings;
        let level = (s.specular_size / s.irradiance_source_size).ilog2();
        let source = mip_view(&self.source_cube, level, wgpu::TextureViewDimension::Cube);
        let out = StagedFaces::new(device, s.irradiance_size);
        let nearest = wgpu::BindingResource::Sampler(&pipelines.nearest);
        let params = IblParams { sizes: [s.irradiance_size, 0, s.irradiance_source_size, 0], ..Default::default() };
        dispatch(
            encoder,
            device,
            &pipelines.irradiance,
            &params,
            &[
                (1, wgpu::BindingResource::TextureView(&source)),
                (2, out.binding()),
                (4, self.bright_stats.as_entire_binding()),
                (5, self.bright_list.as_entire_binding()),
                (6, nearest.clone()),
            ],
            cube_groups(s.irradiance_size),
        );
        out.copy_to(encoder, &self.irradiance, 0);
        dispatch(
            encoder,
            device,
            &pipelines.project_sh,
            &params,
            &[
                (1, wgpu::BindingResource::TextureView(&source)),
                (3, self.sh_buffer.as_entire_binding()),
                (4, self.bright_stats.as_entire_binding()),
                (5, self.bright_list.as_entire_binding()),
                (6, nearest),
            ],
            (1, 1, 1),
        );
        encoder.copy_buffer_to_buffer(&self.sh_buffer, 0, &self.sh_readback, 0, self.sh_buffer.size());
    }

    fn record_lut(&self, device: &wgpu::Device, pipelines: &IblPipelines, encoder: &mut wgpu::CommandEncoder) {
        let s = self.settings;
        let out = mip_view(&self.lut, 0, wgpu::TextureViewDimension::D2);
        let params = IblParams { sizes: [s.lut_size, s.lut_samples, 0, 0], ..Default::default() };
        let groups = (s.lut_size.div_ceil(8), s.lut_size.div_ceil(8), 1);
        dispatch(encoder, device, &pipelines.lut, &params, &[(1, wgpu::BindingResource::TextureView(&out))], groups);
    }

    /// Waits for the GPU and returns the maps (every step must have been submitted).
    pub(crate) fn finish(self, gpu: &Gpu) -> Result<IblMaps> {
        if !self.steps.is_empty() {
            return Err(invalid("environment bake finished before its last step".into()));
        }
        let bytes = readback::map_buffer(gpu, &self.sh_readback)?;
        let floats: Vec<f32> = bytemuck::pod_collect_to_vec(&bytes);
        let k = self.radiance_scale;
        let sh = std::array::from_fn(|i| [floats[i * 4] * k, floats[i * 4 + 1] * k, floats[i * 4 + 2] * k]);
        Ok(IblMaps {
            radiance_scale: self.radiance_scale,
            specular: self.specular,
            irradiance: self.irradiance,
            lut: self.lut,
            sh,
            settings: self.settings,
            procedural_sky: self.procedural_sky,
        })
    }
}

/// The six faces of mip `mip` of a cube, RGBA f16 face after face. A shader copies them into a
/// 7-layer array first: GL backends cannot copy out of a cube map (copies read zeros).
fn read_cube_mip(gpu: &Gpu, pipelines: &IblPipelines, cube: &wgpu::Texture, mip: u32) -> Result<Vec<u8>> {
    let size = (cube.width() >> mip).max(1);
    let staging = StagedFaces::new(&gpu.device, size);
    gpu.scoped("copying environment faces", || {
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        let source = mip_view(cube, mip, wgpu::TextureViewDimension::Cube);
        let resources = [
            (1, wgpu::BindingResource::TextureView(&source)),
            (2, staging.binding()),
            (3, wgpu::BindingResource::Sampler(&pipelines.nearest)),
        ];
        let params = IblParams { sizes: [size, 0, 0, 0], ..Default::default() };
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
            irradiance: vec![0; 24],
            lut: vec![0; 4],
            sh: [[0.0; 3]; 9],
            procedural_sky: true,
            radiance_scale: 1.0,
        };
        Self::upload(device, queue, &baked)
    }

    /// Creates the maps from a CPU bake (a cache entry), checking nothing: [`cache::load`] did.
    pub fn upload(device: &wgpu::Device, queue: &wgpu::Queue, baked: &BakedIbl) -> Self {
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
        let irradiance = map_texture(device, "ibl::irradiance", s.irradiance_size, 1, 6);
        write(&irradiance, 0, s.irradiance_size, 6, &baked.irradiance);
        let lut = map_texture(device, "ibl::brdf_lut", s.lut_size, 1, 1);
        write(&lut, 0, s.lut_size, 1, &baked.lut);
        Self {
            specular,
            irradiance,
            lut,
            sh: baked.sh,
            settings: s,
            procedural_sky: baked.procedural_sky,
            radiance_scale: baked.radiance_scale,
        }
    }

    /// Reads the maps back to the CPU ([`crate::Renderer::download_environment`]).
    pub(crate) fn download(&self, gpu: &Gpu, pipelines: &IblPipelines) -> Result<BakedIbl> {
        let halves = |bytes: Vec<u8>| -> Vec<u16> { bytemuck::pod_collect_to_vec(&bytes) };
        let mut specular = Vec::new();
        for mip in 0..self.settings.specular_mips {
            specular.push(halves(read_cube_mip(gpu, pipelines, &self.specular, mip)?));
        }
        Ok(BakedIbl {
            settings: self.settings,
            specular,
            irradiance: halves(read_cube_mip(gpu, pipelines, &self.irradiance, 0)?),
            lut: halves(readback::read_texture_mip(gpu, &self.lut, 0, 8)?),
            sh: self.sh,
            procedural_sky: self.procedural_sky,
            radiance_scale: self.radiance_scale,
        })
    }

    /// Whether this LUT can be reused by a bake with `settings`.
    pub(crate) fn lut_matches(&self, settings: &IblSettings) -> bool {
        self.lut.width() == settings.lut_size
            && self.settings.lut_size == settings.lut_size
            && self.settings.lut_samples == settings.lut_samples
    }
}
