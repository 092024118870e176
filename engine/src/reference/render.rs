//! The reference renderer: unbiased Monte Carlo estimates of what each pixel shows, for the same
//! scene and settings the raster path draws, accumulated progressively on all cores.
//!
//! Per pixel sample: a primary ray through a uniformly jittered point of the pixel (a box
//! filter, as the MSAA resolve), then the path [`super::integrator`] follows from there, by
//! the [`Transport`] the options ask for. Every pass adds one sample to every pixel; the
//! random numbers of a sample depend only on the seed, the pixel and the pass, so the image
//! is the same for a seed whatever the threads and however the passes are batched.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use glam::DVec3;
use rayon::prelude::*;

pub use super::integrator::{ALL_BOUNCES, PathCounts, Transport};
use super::sampling::{self, Rng};
use super::scene::ReferenceScene;
use crate::error::{EngineError, Result};
use crate::image_io::RenderedImage;
use crate::modes::ShadingMode;

/// Largest image [`Reference`] accumulates (40 bytes a pixel, twice while samples are added: 1.3 GB).
pub const MAX_PIXELS: usize = 4096 * 4096;

/// What light the reference follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct ReferenceOptions {
    /// Every bounce by default; one bounce with occlusion, or the raster path's own unoccluded
    /// model, on request.
    pub transport: Transport,
}

impl ReferenceOptions {
    /// Paths of up to `bounces` scattering events.
    pub fn bounces(bounces: u32) -> Self {
        Self { transport: Transport::Paths { bounces } }
    }

    /// The raster path's model ([`Transport::Unoccluded`]).
    pub fn unoccluded() -> Self {
        Self { transport: Transport::Unoccluded }
    }
}

/// The shading modes the reference computes: the lit image and its parts, the first light's
/// factors, the specular albedo the split sum approximates, and the material inputs. The
/// prefiltered sample, the energy compensation and the specular occlusion are factors of the
/// raster path's approximation and have no counterpart here; nor has the volume's thickness
/// (the raster path's estimate of what the reference has as geometry).
pub fn supports(mode: ShadingMode) -> bool {
    !matches!(
        mode,
        ShadingMode::Prefiltered
            | ShadingMode::EnergyCompensation
            | ShadingMode::SpecularOcclusion
            | ShadingMode::Thickness
    )
}

/// Samples accumulated so far, per pixel, and what makes more.
pub struct Reference {
    scene: Arc<ReferenceScene>,
    options: ReferenceOptions,
    seed: u64,
    spp: u32,
    /// Per pixel: the sum of the samples' premultiplied RGB and coverage.
    sum: Vec<[f64; 4]>,
    /// Per pixel: the sum of the samples' squared luminance.
    sum_sq: Vec<f64>,
    /// Rays and surfaces of the samples so far.
    counts: PathCounts,
}

/// The estimate after some samples per pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Samples per pixel in the estimate.
    pub spp: u32,
    /// Mean linear RGB (premultiplied by coverage) and coverage, row-major.
    pub rgba: Vec<f32>,
    /// Per pixel, the variance of the mean's luminance (the sample variance over spp).
    pub variance: Vec<f32>,
}

impl Reference {
    /// A reference of `scene` with no samples yet. Modes without a counterpart
    /// ([`supports`]) are an error.
    pub fn new(scene: Arc<ReferenceScene>, options: ReferenceOptions, seed: u64) -> Result<Self> {
        let mode = scene.settings.mode;
        if !supports(mode) {
            return Err(EngineError::InvalidSettings(format!(
                "the reference renderer has no counterpart of mode '{}': it is a factor of the raster path's split-sum approximation",
                mode.name()
            )));
        }
        let pixels = scene.width as usize * scene.height as usize;
        if pixels > MAX_PIXELS {
            return Err(EngineError::InvalidSettings(format!(
                "a reference of {}x{} pixels is over the {MAX_PIXELS} its accumulation buffers are sized for (4096 x 4096)",
                scene.width, scene.height
            )));
        }
        if scene.settings.environment.multiscatter {
            // Built once per process, here rather than inside the first pass.
            super::multiscatter::AlbedoTable::of(scene.settings.visibility);
        }
        Ok(Self {
            scene,
            options,
            seed,
            spp: 0,
            sum: vec![[0.0; 4]; pixels],
            sum_sq: vec![0.0; pixels],
            counts: PathCounts::default(),
        })
    }

    /// The scene being rendered.
    pub fn scene(&self) -> &Arc<ReferenceScene> {
        &self.scene
    }

    /// Samples per pixel so far.
    pub fn spp(&self) -> u32 {
        self.spp
    }

    /// Rays traced and surfaces met by the samples so far.
    pub fn counts(&self) -> PathCounts {
        self.counts
    }

    /// Adds `spp` samples to every pixel on all cores, each row's `spp` passes together.
    /// `progress` counts finished rows times passes; when `cancel` is set the call stops early,
    /// returns false and leaves the image as it was before the call.
    pub fn add_samples(&mut self, spp: u32, cancel: &AtomicBool, progress: &AtomicU64) -> bool {
        let width = self.scene.width as usize;
        let first_pass = self.spp as u64;
        let scene = &self.scene;
        let (transport, seed) = (self.options.transport, self.seed);
        let mut next_sum = self.sum.clone();
        let mut next_sq = self.sum_sq.clone();
        let counts = std::sync::Mutex::new(PathCounts::default());
        next_sum.par_chunks_mut(width).zip(next_sq.par_chunks_mut(width)).enumerate().for_each(|(y, (row, sq))| {
            if cancel.load(Ordering::Relaxed) {
                return;
            }
            let mut row_counts = PathCounts::default();
            for (x, (acc, acc_sq)) in row.iter_mut().zip(sq.iter_mut()).enumerate() {
                let pixel = (y * width + x) as u64;
                for pass in first_pass..first_pass + spp as u64 {
                    let mut rng = Rng::for_sample(seed, pixel, pass);
                    let (jx, jy) = rng.next_2d();
                    let point = (x as f64 + jx, y as f64 + jy);
                    let v = super::integrator::sample_pixel(scene, transport, point, &mut rng, &mut row_counts);
                    for c in 0..4 {
                        acc[c] += v[c];
                    }
                    *acc_sq += sampling::luminance(DVec3::new(v[0], v[1], v[2])).powi(2);
                }
            }
            *counts.lock().unwrap_or_else(|e| e.into_inner()) += row_counts;
            progress.fetch_add(spp as u64, Ordering::Relaxed);
        });
        if cancel.load(Ordering::Relaxed) {
            return false;
        }
        self.sum = next_sum;
        self.sum_sq = next_sq;
        self.spp += spp;
        self.counts += counts.into_inner().unwrap_or_else(|e| e.into_inner());
        true
    }

    /// The mean and its variance after the samples so far.
    pub fn image(&self) -> ReferenceImage {
        let n = self.spp.max(1) as f64;
        let rgba = self.sum.iter().flat_map(|s| s.map(|v| (v / n) as f32)).collect();
        let variance = self
            .sum
            .iter()
            .zip(&self.sum_sq)
            .map(|(s, sq)| {
                if self.spp < 2 {
                    return f32::INFINITY;
                }
                let mean = sampling::luminance(DVec3::new(s[0], s[1], s[2])) / n;
                (((sq / n - mean * mean) * n / (n - 1.0)).max(0.0) / n) as f32
            })
            .collect();
        ReferenceImage { width: self.scene.width, height: self.scene.height, spp: self.spp, rgba, variance }
    }
}

impl ReferenceImage {
    /// The image as the renderer's frames are: linear HDR and its display colours through the
    /// same tone curve, exposure and display transform as the tonemap pass.
    pub fn to_rendered(&self, settings: &crate::settings::RenderSettings) -> RenderedImage {
        let display = settings.mode.display();
        let ldr = self
            .rgba
            .chunks_exact(4)
            .flat_map(|p| {
                crate::tonemap::display_pixel([p[0], p[1], p[2], p[3]], display, settings.tonemap, settings.exposure_ev)
            })
            .collect();
        RenderedImage { width: self.width, height: self.height, hdr: self.rgba.clone(), ldr }
    }

    /// Linear RGBA at pixel (x, y).
    pub fn pixel(&self, x: u32, y: u32) -> [f32; 4] {
        let i = ((y * self.width + x) * 4) as usize;
        [self.rgba[i], self.rgba[i + 1], self.rgba[i + 2], self.rgba[i + 3]]
    }

    /// The standard error of the mean luminance at pixel (x, y).
    pub fn standard_error(&self, x: u32, y: u32) -> f32 {
        self.variance[(y * self.width + x) as usize].sqrt()
    }
}
