//! The renderer's environment: baked maps made the one that lights the scene and fills the sky
//! (group 1), bakes run at once or step by step, loads through the disk cache.

use super::Renderer;
use super::bindings::SceneLayouts;
use super::bindings::environment as b;
use super::scene::GpuScene;
use crate::assets::EnvironmentSource;
use crate::error::{EngineError, Result};
use crate::ibl::{BakedIbl, IblJob, IblMaps, IblPipelines, IblSettings, IblTimings, LoadedSource, PreparedSource};

/// Group 1: the environment uniforms and maps.
pub(super) fn environment_bind_group(
    device: &wgpu::Device,
    layouts: &SceneLayouts,
    uniforms: &wgpu::Buffer,
    maps: &IblMaps,
    sampler: &wgpu::Sampler,
) -> wgpu::BindGroup {
    let cube = |texture: &wgpu::Texture| {
        texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::Cube),
            ..Default::default()
        })
    };
    let (specular, irradiance, sheen) = (cube(&maps.specular), cube(&maps.irradiance), cube(&maps.sheen));
    let lut = maps.lut.create_view(&Default::default());
    // The skybox's panorama, or a 1x1 stand-in the shader does not read (mode.w = 0).
    let stand_in;
    let panorama = match &maps.sky_panorama {
        Some((texture, _)) => texture,
        None => {
            stand_in = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("environment::no_sky_panorama"),
                size: wgpu::Extent3d { width: 1, height: 1, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: crate::ibl::CUBE_FORMAT,
                usage: wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            });
            &stand_in
        }
    };
    let panorama = panorama.create_view(&Default::default());
    // The panorama wraps around in u and is clamped at the poles.
    let panorama_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("environment::panorama_sampler"),
        address_mode_u: wgpu::AddressMode::Repeat,
        address_mode_v: wgpu::AddressMode::ClampToEdge,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: wgpu::MipmapFilterMode::Linear,
        ..Default::default()
    });
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("environment::bind_group"),
        layout: &layouts.environment,
        entries: &[
            wgpu::BindGroupEntry { binding: b::ENVIRONMENT, resource: uniforms.as_entire_binding() },
            wgpu::BindGroupEntry { binding: b::SPECULAR_CUBE, resource: wgpu::BindingResource::TextureView(&specular) },
            wgpu::BindGroupEntry {
                binding: b::IRRADIANCE_CUBE,
                resource: wgpu::BindingResource::TextureView(&irradiance),
            },
            wgpu::BindGroupEntry { binding: b::BRDF_LUT, resource: wgpu::BindingResource::TextureView(&lut) },
            wgpu::BindGroupEntry { binding: b::ENVIRONMENT_SAMPLER, resource: wgpu::BindingResource::Sampler(sampler) },
            wgpu::BindGroupEntry { binding: b::SKY_PANORAMA, resource: wgpu::BindingResource::TextureView(&panorama) },
            wgpu::BindGroupEntry {
                binding: b::PANORAMA_SAMPLER,
                resource: wgpu::BindingResource::Sampler(&panorama_sampler),
            },
            wgpu::BindGroupEntry { binding: b::ENVIRONMENT_DATA, resource: uniforms.as_entire_binding() },
            wgpu::BindGroupEntry { binding: b::SHEEN_CUBE, resource: wgpu::BindingResource::TextureView(&sheen) },
        ],
    })
}

impl Renderer {
    /// Makes `maps` the environment that lights the scene and fills the skybox
    /// ([`GpuScene::set_environment`]).
    pub fn set_environment(&mut self, maps: IblMaps) {
        self.scene.set_environment(maps);
    }

    /// The environment in use.
    pub fn environment(&self) -> &IblMaps {
        self.scene.environment()
    }

    /// Starts baking `source` ([`GpuScene::begin_environment`]).
    pub fn begin_environment(&mut self, source: PreparedSource, settings: IblSettings) -> Result<IblJob> {
        self.scene.begin_environment(source, settings)
    }

    /// Submits the job's next step; returns whether every step is submitted.
    pub fn step_environment(&mut self, job: &mut IblJob) -> Result<bool> {
        self.scene.step_environment(job)
    }

    /// Reads baked maps back to the CPU from the GPU (for the cache, `bake-ibl` and tests).
    pub fn download_environment(&mut self, maps: &IblMaps) -> Result<BakedIbl> {
        self.scene.download_environment(maps)
    }

    /// Waits for a fully submitted job and returns its maps (not yet in use).
    pub fn finish_environment(&mut self, job: IblJob) -> Result<IblMaps> {
        self.scene.finish_environment(job)
    }

    /// Bakes `source` to completion (blocking).
    pub fn bake_environment(&mut self, source: PreparedSource, settings: IblSettings) -> Result<IblMaps> {
        self.scene.bake_environment(source, settings)
    }

    /// Loads `source` as the environment ([`GpuScene::load_environment`]). Returns the timings.
    pub fn load_environment(
        &mut self,
        source: &EnvironmentSource,
        settings: &IblSettings,
        cache_dir: Option<&std::path::Path>,
    ) -> Result<IblTimings> {
        self.scene.load_environment(source, settings, cache_dir)
    }

    /// The maps of a source [`crate::ibl::read_source`] read ([`GpuScene::environment_from`]).
    pub fn environment_from(
        &mut self,
        loaded: LoadedSource,
        settings: &IblSettings,
        cache_dir: Option<&std::path::Path>,
        timings: &mut IblTimings,
    ) -> Result<IblMaps> {
        self.scene.environment_from(loaded, settings, cache_dir, timings)
    }

    /// Stores baked maps in the cache folder `dir` under `key` ([`GpuScene::cache_environment`]).
    pub fn cache_environment(&mut self, maps: &IblMaps, key: u64, dir: &std::path::Path) {
        self.scene.cache_environment(maps, key, dir)
    }
}

impl GpuScene {
    /// Makes `maps` the environment that lights the scene and fills the skybox. Maps that came
    /// from a bake are read back once here, so that [`Renderer::recover`] can restore them (the
    /// cache's and `environment_from`'s maps already have their CPU copy).
    pub fn set_environment(&mut self, mut maps: IblMaps) {
        self.keep_cpu_copy(&mut maps);
        let device = &self.gpu.device;
        self.environment_bind_group =
            environment_bind_group(device, &self.layouts, &self.environment.buffer, &maps, &self.environment_sampler);
        self.environment_maps = maps;
        // The light system rewrites the environment uniforms (mip count, skybox mode) next frame.
        self.environment.invalidate();
    }

    /// Starts baking `source`; call [`GpuScene::step_environment`] until it returns true, then
    /// [`GpuScene::finish_environment`]. The LUT of the current environment is reused when its
    /// settings match.
    pub fn begin_environment(&mut self, source: PreparedSource, settings: IblSettings) -> Result<IblJob> {
        let lut = self.environment_maps.lut_matches(&settings).then(|| self.environment_maps.lut.clone());
        let gpu = self.gpu.clone();
        gpu.scoped("creating environment maps", || IblJob::new(&gpu.device, source, settings, lut))?
    }

    /// Submits the job's next step (one GPU submission); returns whether every step is submitted.
    pub fn step_environment(&mut self, job: &mut IblJob) -> Result<bool> {
        let gpu = self.gpu.clone();
        job.step(&gpu, self.ibl_pipelines()?)
    }

    /// Gives `maps` their CPU copy (a download) if they have none; a failure is logged, and only
    /// costs the environment's restoration after a device loss.
    fn keep_cpu_copy(&mut self, maps: &mut IblMaps) {
        if maps.cpu.is_none() {
            match self.download_environment(maps) {
                Ok(baked) => maps.cpu = Some(std::sync::Arc::new(baked)),
                Err(e) => log::warn!("environment maps not kept for device recovery: {e}"),
            }
        }
    }

    /// Reads baked maps back to the CPU from the GPU (for the cache, `bake-ibl` and tests).
    pub fn download_environment(&mut self, maps: &IblMaps) -> Result<BakedIbl> {
        let gpu = self.gpu.clone();
        maps.download(&gpu, self.ibl_pipelines()?)
    }

    /// The bake's compute pipelines, built on first use.
    fn ibl_pipelines(&mut self) -> Result<&IblPipelines> {
        if self.ibl_pipelines.is_none() {
            let gpu = self.gpu.clone();
            let pipelines = gpu.scoped("building the environment bake pipelines", || IblPipelines::new(&gpu.device))?;
            self.ibl_pipelines = Some(pipelines);
        }
        self.ibl_pipelines.as_ref().ok_or_else(|| EngineError::InvalidHandle("no bake pipelines".into()))
    }

    /// Waits for a fully submitted job and returns its maps (not yet in use: see [`GpuScene::set_environment`]).
    pub fn finish_environment(&mut self, job: IblJob) -> Result<IblMaps> {
        job.finish(&self.gpu)
    }

    /// Bakes `source` to completion (blocking).
    pub fn bake_environment(&mut self, source: PreparedSource, settings: IblSettings) -> Result<IblMaps> {
        let mut job = self.begin_environment(source, settings)?;
        while !self.step_environment(&mut job)? {}
        self.finish_environment(job)
    }

    /// Loads `source` as the environment: from the cache in `cache_dir` when it holds this source
    /// with these settings, else baked on the GPU (and stored in the cache). Returns the timings.
    pub fn load_environment(
        &mut self,
        source: &EnvironmentSource,
        settings: &IblSettings,
        cache_dir: Option<&std::path::Path>,
    ) -> Result<IblTimings> {
        let mut timings = IblTimings::default();
        let loaded = crate::ibl::read_source(source, settings, cache_dir, &mut timings)?;
        let maps = self.environment_from(loaded, settings, cache_dir, &mut timings)?;
        self.set_environment(maps);
        Ok(timings)
    }

    /// The maps of a source [`crate::ibl::read_source`] read: uploaded from the cache, or baked
    /// (and then stored in `cache_dir`; a failed cache write is logged, not fatal).
    pub fn environment_from(
        &mut self,
        loaded: LoadedSource,
        settings: &IblSettings,
        cache_dir: Option<&std::path::Path>,
        timings: &mut IblTimings,
    ) -> Result<IblMaps> {
        let start = std::time::Instant::now();
        match loaded {
            LoadedSource::Cached(baked) => {
                let gpu = self.gpu.clone();
                let baked = std::sync::Arc::new(baked);
                let maps = gpu
                    .scoped("uploading cached environment maps", || IblMaps::upload(&gpu.device, &gpu.queue, baked))?;
                timings.upload = start.elapsed().as_secs_f64();
                Ok(maps)
            }
            LoadedSource::Bake(prepared) => {
                let key = prepared.key;
                let mut maps = self.bake_environment(prepared, *settings)?;
                timings.bake = start.elapsed().as_secs_f64();
                if let Some(dir) = cache_dir {
                    // The download the cache needs is the copy recovery keeps.
                    let start = std::time::Instant::now();
                    self.keep_cpu_copy(&mut maps);
                    self.cache_environment(&maps, key, dir);
                    timings.cache_write = start.elapsed().as_secs_f64();
                }
                Ok(maps)
            }
        }
    }

    /// Stores baked maps in the cache folder `dir` under `key` (a [`PreparedSource::key`]); a
    /// failure is logged, not returned: the maps are in use either way. Maps with a CPU copy
    /// (all that [`GpuScene::set_environment`] was given) are not read back again.
    pub fn cache_environment(&mut self, maps: &IblMaps, key: u64, dir: &std::path::Path) {
        let baked = match &maps.cpu {
            Some(baked) => Ok(baked.clone()),
            None => self.download_environment(maps).map(std::sync::Arc::new),
        };
        let stored =
            baked.and_then(|baked| crate::ibl::cache::store(&crate::ibl::cache::entry_path(dir, key), key, &baked));
        if let Err(e) = stored {
            log::warn!("IBL cache not written: {e}");
        }
    }
}
