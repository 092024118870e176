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
//!
//! One file per stage:
//!
//! | what | file |
//! |---|---|
//! | sizes, sample counts, roughness per mip, sample tables | `settings.rs` |
//! | reading a source (cache lookup, hashing, decoding) | `source.rs` |
//! | the compute pipelines, the bake's textures and the dispatch helper | `pipelines.rs` |
//! | the bake job, one GPU submission per step (cube, prefilter, irradiance, LUT) | `bake.rs` |
//! | the baked maps on the GPU and CPU: upload, download | `maps.rs` |
//! | the disk cache | `cache.rs` |
//! | the directions of texels (cube faces, panorama mapping, yaw) | `convention.rs` |
//! | `bake-ibl`'s files | `export.rs` |
//! | the bake shaders' uniform block | `params.rs` |

mod bake;
pub mod cache;
pub mod convention;
pub mod export;
mod maps;
pub mod params;
mod pipelines;
mod settings;
mod source;

pub use bake::IblJob;
pub use maps::{BakedIbl, CUBE_FORMAT, IblMaps, SkyPanorama};
pub(crate) use pipelines::{IblPipelines, environment_sampler};
pub use settings::IblSettings;
pub use source::{IblTimings, LoadedSource, PreparedSource, read_source};
