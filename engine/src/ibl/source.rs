//! Reading an environment source on the CPU: the cache entry when one is valid for its content
//! and the settings, else the decoded source ready to bake (safe on a worker thread).

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::cache;
use super::maps::BakedIbl;
use super::settings::{IblSettings, invalid};
use crate::assets::environment::{self, EnvironmentSource, HdrImage};
use crate::error::Result;
use crate::settings::ProceduralSky;

/// A source decoded on the CPU and ready to bake.
#[derive(Clone, Debug)]
pub struct PreparedSource {
    pub(super) kind: SourceKind,
    /// Power of two the source is multiplied by in the cubes (1 / [`IblMaps::radiance_scale`]).
    pub(super) store_scale: f32,
    /// Cache key: the source's content and the settings.
    pub key: u64,
    /// Human-readable name of the source (its path or face pattern, "procedural sky", ...).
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

    pub(super) fn from_image(kind: fn(HdrImage) -> SourceKind, image: &mut HdrImage, description: &str) -> Self {
        let zeroed = image.sanitize();
        if zeroed > 0 {
            log::warn!("{description}: {zeroed} non-finite or negative channel values set to 0");
        }
        let mut key = cache::Hasher::new();
        key.write(&[image.width, image.height, image.layers].map(u32::to_le_bytes).concat());
        key.write(bytemuck::cast_slice(&image.rgba));
        Self::new(kind(std::mem::take(image)), key.finish(), description.to_string())
    }

    pub(super) fn new(kind: SourceKind, key: u64, description: String) -> Self {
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
pub(super) enum SourceKind {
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
    /// Whether the environment came from a valid cache entry instead of a bake.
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
