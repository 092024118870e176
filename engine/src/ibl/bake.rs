//! The bake job: source → cube mip 0 with its bright-texel list and box mip chain, then each
//! prefiltered specular mip, the irradiance cube with its SH, and the BRDF LUT, one GPU
//! submission per step so a viewer keeps drawing while it runs.

use std::collections::VecDeque;
use std::path::PathBuf;
use std::time::Instant;

use wgpu::util::DeviceExt;

use super::maps::IblMaps;
use super::params::bindings as b;
use super::params::{
    FaceParams, IrradianceParams, LutParams, PrefilterParams, SOURCE_EQUIRECT, SOURCE_FACES, SOURCE_SKY,
    SOURCE_UNIFORM, ToCubeParams,
};
use super::pipelines::{
    BRIGHT_BLOCK, BRIGHT_CAPACITY, HISTOGRAM_BINS, IblPipelines, StagedFaces, cube_groups, dispatch, map_texture,
    mip_view, storage_buffer,
};
use super::settings::{IblSettings, SHEEN_MIN_PREFILTER_ROUGHNESS, SHEEN_SAMPLES, invalid};
use super::source::{PreparedSource, SourceKind};
use crate::assets::HdrImage;
use crate::error::{EngineError, Result};
use crate::gpu::{Gpu, readback};

/// What one prefilter dispatch evaluates: its pipeline (the GGX or the Charlie lobe's), the
/// sampler it reads the source with, its parameters and its sample table.
struct Lobe<'a> {
    pipeline: &'a wgpu::ComputePipeline,
    sampler: &'a wgpu::Sampler,
    params: PrefilterParams,
    table: &'a [[f32; 4]],
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Step {
    SourceCube,
    Prefilter(u32),
    Sheen(u32),
    Irradiance,
    Lut,
}

/// A bake in progress: each [`crate::Renderer::step_environment`] call submits one step, so a
/// viewer can keep drawing frames (and show [`IblJob::progress`]) while it runs.
#[derive(Debug)]
pub struct IblJob {
    pub(super) steps: VecDeque<Step>,
    pub(super) total: usize,
    pub(super) source: Option<PreparedSource>,
    pub(super) settings: IblSettings,
    pub(super) source_cube: wgpu::Texture,
    pub(super) specular: wgpu::Texture,
    /// The Charlie-prefiltered sheen cube (`KHR_materials_sheen`).
    pub(super) sheen: wgpu::Texture,
    pub(super) irradiance: wgpu::Texture,
    pub(super) lut: wgpu::Texture,
    pub(super) sh_buffer: wgpu::Buffer,
    pub(super) sh_readback: wgpu::Buffer,
    /// `BrightStats` of bright.wgsl (count, threshold, histogram) and the bright-texel list.
    pub(super) bright_stats: wgpu::Buffer,
    pub(super) bright_list: wgpu::Buffer,
    pub(super) procedural_sky: bool,
    pub(super) radiance_scale: f32,
    /// What the skybox shows of a panorama source, made on the CPU at the start.
    pub(super) sky_panorama: Option<std::sync::Arc<super::SkyPanorama>>,
    pub(super) started: Instant,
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
        steps.extend((0..settings.specular_mips).map(Step::Sheen));
        steps.push_back(Step::Irradiance);
        if lut.is_none() {
            steps.push_back(Step::Lut);
        }
        let sh_size = 9 * 16;
        let procedural_sky = matches!(source.kind, SourceKind::Sky(_));
        let radiance_scale = 1.0 / source.store_scale;
        let sky_panorama = match &source.kind {
            SourceKind::Equirect(image) => {
                Some(std::sync::Arc::new(super::SkyPanorama::from_image(image, source.store_scale)))
            }
            _ => None,
        };
        Ok(Self {
            radiance_scale,
            sky_panorama,
            total: steps.len(),
            steps,
            source_cube: map_texture(device, "ibl::source_cube", settings.specular_size, settings.source_mips(), 6),
            specular: map_texture(device, "ibl::specular", settings.specular_size, settings.specular_mips, 6),
            sheen: map_texture(device, "ibl::sheen", settings.sheen_size(), settings.specular_mips, 6),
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
                Step::Sheen(mip) => self.record_sheen(device, pipelines, &mut encoder, mip),
                Step::Irradiance => self.record_irradiance(device, pipelines, &mut encoder),
                Step::Lut => self.record_lut(device, pipelines, &mut encoder),
            }
            gpu.queue.submit([encoder.finish()]);
            Ok(())
        })??;
        Ok(self.steps.is_empty())
    }

    pub(super) fn record_source_cube(
        &mut self,
        gpu: &Gpu,
        pipelines: &IblPipelines,
        encoder: &mut wgpu::CommandEncoder,
    ) -> Result<()> {
        let device = &gpu.device;
        let s = self.settings;
        let source = self.source.take().ok_or_else(|| invalid("environment source already used".into()))?;
        let mut params = ToCubeParams {
            face_size: s.specular_size,
            clamp_max: s.clamp,
            store_scale: source.store_scale,
            ..bytemuck::Zeroable::zeroed()
        };
        let placeholder = HdrImage { width: 1, height: 1, layers: 1, rgba: vec![0.0; 4] };
        let image = match &source.kind {
            SourceKind::Equirect(image) => {
                let taps = image.width.div_ceil(4 * s.specular_size).clamp(1, 8);
                (params.source_kind, params.taps) = (SOURCE_EQUIRECT, taps);
                (params.source_width, params.source_height) = (image.width, image.height);
                image
            }
            SourceKind::Faces(image) => {
                let taps = image.width.div_ceil(s.specular_size).clamp(1, 8);
                (params.source_kind, params.taps) = (SOURCE_FACES, taps);
                (params.source_width, params.source_height) = (image.width, image.height);
                image
            }
            SourceKind::Sky(sky) => {
                (params.source_kind, params.taps, params.source_width, params.source_height) = (SOURCE_SKY, 1, 1, 1);
                (params.zenith, params.horizon, params.ground) = (sky.zenith, sky.horizon, sky.ground);
                &placeholder
            }
            SourceKind::Uniform(rgb) => {
                (params.source_kind, params.taps, params.source_width, params.source_height) =
                    (SOURCE_UNIFORM, 1, 1, 1);
                params.color = *rgb;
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
            (b::to_cube::PANORAMA, wgpu::BindingResource::TextureView(&panorama)),
            (b::to_cube::FACES, wgpu::BindingResource::TextureView(&faces)),
            (b::to_cube::OUTPUT, out.binding()),
        ];
        dispatch(encoder, device, &pipelines.to_cube, &params, &resources, cube_groups(s.specular_size));
        out.copy_to(encoder, &self.specular, 0);
        // The brightest texels leave the filtered source for the exact list.
        let cube = wgpu::TextureViewDimension::Cube;
        let nearest = wgpu::BindingResource::Sampler(&pipelines.nearest);
        let full = mip_view(&self.specular, 0, cube);
        let stats = self.bright_stats.as_entire_binding();
        let mip0 = FaceParams::new(s.specular_size);
        let texture = |view| wgpu::BindingResource::TextureView(view);
        let size0 = cube_groups(s.specular_size);
        let histogram = [
            (b::bright::FULL, texture(&full)),
            (b::bright::STATS, stats.clone()),
            (b::bright::NEAREST, nearest.clone()),
        ];
        dispatch(encoder, device, &pipelines.histogram, &mip0, &histogram, size0);
        dispatch(
            encoder,
            device,
            &pipelines.threshold,
            &mip0,
            &[(b::bright::STATS, stats.clone())],
            (b::bright::FULL, 1, 1),
        );
        let smooth = StagedFaces::new(device, s.specular_size);
        let list = self.bright_list.as_entire_binding();
        let resources = [
            (b::bright::FULL, texture(&full)),
            (b::bright::SMOOTH_OUT, smooth.binding()),
            (b::bright::STATS, stats),
            (b::bright::BRIGHT, list),
            (b::bright::NEAREST, nearest.clone()),
        ];
        let blocks = (s.specular_size / BRIGHT_BLOCK).max(1);
        dispatch(encoder, device, &pipelines.extract, &mip0, &resources, cube_groups(blocks));
        smooth.copy_to(encoder, &self.source_cube, 0);
        for mip in 1..s.source_mips() {
            let size = (s.specular_size >> mip).max(1);
            let upper = mip_view(&self.source_cube, mip - 1, cube);
            let out = StagedFaces::new(device, size);
            let params = FaceParams::new(size);
            let resources = [
                (b::downsample::UPPER, wgpu::BindingResource::TextureView(&upper)),
                (b::downsample::OUTPUT, out.binding()),
                (b::downsample::NEAREST, nearest.clone()),
            ];
            dispatch(encoder, device, &pipelines.downsample, &params, &resources, cube_groups(size));
            out.copy_to(encoder, &self.source_cube, mip);
        }
        Ok(())
    }

    pub(super) fn record_prefilter(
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
        // The lobe is evaluated into `first`: the mip itself, or a coarse cube the upsample reads.
        let first = StagedFaces::new(device, eval);
        let coarse = (eval < size).then(|| map_texture(device, "ibl::prefilter_coarse", eval, 1, 6));
        let (table, weight) = s.prefilter_samples(mip);
        let drawn = s.prefilter_sample_count(mip) as f32;
        let params = PrefilterParams {
            face_size: eval,
            count: table.len() as u32,
            add_bright: coarse.is_none() as u32,
            _pad0: 0,
            roughness: s.roughness(mip),
            samples_drawn: drawn,
            weight_sum: weight.max(1e-6),
            bright_scale: 0.25,
        };
        let lobe = Lobe { pipeline: &pipelines.prefilter, sampler: &pipelines.sampler, params, table: &table };
        self.dispatch_lobe(device, encoder, lobe, &first);
        first.copy_to(encoder, coarse.as_ref().unwrap_or(&self.specular), if coarse.is_some() { 0 } else { mip });
        if let Some(coarse) = &coarse {
            let out = StagedFaces::new(device, size);
            let coarse_cube = cube_view(coarse);
            let params = PrefilterParams { face_size: size, count: eval, add_bright: 0, ..params };
            dispatch(
                encoder,
                device,
                &pipelines.upsample,
                &params,
                &[
                    (b::prefilter::SOURCE_CUBE, wgpu::BindingResource::TextureView(&coarse_cube)),
                    (b::prefilter::SOURCE_SAMPLER, wgpu::BindingResource::Sampler(&pipelines.nearest)),
                    (b::prefilter::OUTPUT, out.binding()),
                    (b::prefilter::BRIGHT_COUNT, self.bright_stats.as_entire_binding()),
                    (b::prefilter::BRIGHT, self.bright_list.as_entire_binding()),
                ],
                cube_groups(size),
            );
            out.copy_to(encoder, &self.specular, mip);
        }
    }

    /// Sheen mip `mip`: the Charlie lobe of its roughness over the source cube, at the mip's own
    /// size (its lobes are wide), the bright texels added exactly.
    pub(super) fn record_sheen(
        &self,
        device: &wgpu::Device,
        pipelines: &IblPipelines,
        encoder: &mut wgpu::CommandEncoder,
        mip: u32,
    ) {
        let s = self.settings;
        let size = s.sheen_mip_size(mip);
        let (table, weight) = s.sheen_samples(mip);
        let params = PrefilterParams {
            face_size: size,
            count: table.len() as u32,
            add_bright: 1,
            _pad0: 0,
            roughness: s.roughness(mip).max(SHEEN_MIN_PREFILTER_ROUGHNESS),
            samples_drawn: SHEEN_SAMPLES as f32,
            weight_sum: weight.max(1e-30),
            bright_scale: 1.0 / (2.0 * std::f32::consts::PI),
        };
        let out = StagedFaces::new(device, size);
        let lobe = Lobe { pipeline: &pipelines.sheen, sampler: &pipelines.sampler, params, table: &table };
        self.dispatch_lobe(device, encoder, lobe, &out);
        out.copy_to(encoder, &self.sheen, mip);
    }

    /// One dispatch of prefilter.wgsl's `main`: `lobe` over the whole source cube (every mip,
    /// each sample reading the one its share of the lobe covers) into `out`, `params.face_size`
    /// square, the bright texels added where `params.add_bright` says.
    fn dispatch_lobe(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        lobe: Lobe<'_>,
        out: &StagedFaces,
    ) {
        let cube = self.source_cube.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::Cube),
            ..Default::default()
        });
        let table = if lobe.table.is_empty() { &[[0.0f32; 4]][..] } else { lobe.table };
        let table_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("ibl::prefilter_samples"),
            contents: bytemuck::cast_slice(table),
            usage: wgpu::BufferUsages::STORAGE,
        });
        dispatch(
            encoder,
            device,
            lobe.pipeline,
            &lobe.params,
            &[
                (b::prefilter::SOURCE_CUBE, wgpu::BindingResource::TextureView(&cube)),
                (b::prefilter::SOURCE_SAMPLER, wgpu::BindingResource::Sampler(lobe.sampler)),
                (b::prefilter::OUTPUT, out.binding()),
                (b::prefilter::BRIGHT_COUNT, self.bright_stats.as_entire_binding()),
                (b::prefilter::BRIGHT, self.bright_list.as_entire_binding()),
                (b::prefilter::SAMPLES, table_buffer.as_entire_binding()),
            ],
            cube_groups(lobe.params.face_size),
        );
    }

    pub(super) fn record_irradiance(
        &self,
        device: &wgpu::Device,
        pipelines: &IblPipelines,
        encoder: &mut wgpu::CommandEncoder,
    ) {
        let s = self.settings;
        let level = (s.specular_size / s.irradiance_source_size).ilog2();
        let source = mip_view(&self.source_cube, level, wgpu::TextureViewDimension::Cube);
        let out = StagedFaces::new(device, s.irradiance_size);
        let nearest = wgpu::BindingResource::Sampler(&pipelines.nearest);
        let params = IrradianceParams {
            face_size: s.irradiance_size,
            source_size: s.irradiance_source_size,
            _pad0: 0,
            _pad1: 0,
        };
        dispatch(
            encoder,
            device,
            &pipelines.irradiance,
            &params,
            &[
                (b::irradiance::SOURCE_MIP, wgpu::BindingResource::TextureView(&source)),
                (b::irradiance::OUTPUT, out.binding()),
                (b::irradiance::BRIGHT_COUNT, self.bright_stats.as_entire_binding()),
                (b::irradiance::BRIGHT, self.bright_list.as_entire_binding()),
                (b::irradiance::NEAREST, nearest.clone()),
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
                (b::irradiance::SOURCE_MIP, wgpu::BindingResource::TextureView(&source)),
                (b::irradiance::SH_OUT, self.sh_buffer.as_entire_binding()),
                (b::irradiance::BRIGHT_COUNT, self.bright_stats.as_entire_binding()),
                (b::irradiance::BRIGHT, self.bright_list.as_entire_binding()),
                (b::irradiance::NEAREST, nearest),
            ],
            (1, 1, 1),
        );
        encoder.copy_buffer_to_buffer(&self.sh_buffer, 0, &self.sh_readback, 0, self.sh_buffer.size());
    }

    pub(super) fn record_lut(
        &self,
        device: &wgpu::Device,
        pipelines: &IblPipelines,
        encoder: &mut wgpu::CommandEncoder,
    ) {
        let s = self.settings;
        let out = mip_view(&self.lut, 0, wgpu::TextureViewDimension::D2);
        let params = LutParams { size: s.lut_size, samples: s.lut_samples, _pad0: 0, _pad1: 0 };
        let groups = (s.lut_size.div_ceil(8), s.lut_size.div_ceil(8), 1);
        dispatch(
            encoder,
            device,
            &pipelines.lut,
            &params,
            &[(b::lut::OUTPUT, wgpu::BindingResource::TextureView(&out))],
            groups,
        );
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
        let sky_panorama = self.sky_panorama.map(|p| (p.upload(&gpu.device, &gpu.queue), p));
        Ok(IblMaps {
            radiance_scale: self.radiance_scale,
            sky_panorama,
            specular: self.specular,
            sheen: self.sheen,
            irradiance: self.irradiance,
            lut: self.lut,
            sh,
            settings: self.settings,
            procedural_sky: self.procedural_sky,
            // A baked LUT is never black, and the split-sum views read it.
            lights: true,
            cpu: None,
        })
    }
}
