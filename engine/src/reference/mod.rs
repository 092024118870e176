//! CPU ground truth: the same shading model as the WGSL shaders, written independently in Rust
//! (f64 where precision matters), for tests and for measuring how far a raster frame is from
//! correct, and a path tracer for the light the raster path approximates or leaves out.
//!
//! - [`brdf`]: the core BRDF's terms and lobes; [`anisotropic`]: its specular lobe's
//!   anisotropic GGX; [`thin_film`]: its Fresnel under an iridescent film; [`sheen`]: the sheen layer over it; [`multiscatter`]: the energy single scattering loses; [`dielectric`]: a refracting interface; [`bsdf`]: all of them as one layered
//!   material at a hit (evaluate, sample, pdf); [`sky`]: the procedural sky;
//! - the reference renderer: a [`ReferenceScene`] (world-space triangles, materials with their
//!   textures, lights, camera, [`Environment`], settings; no GPU types) traced through a
//!   [`bvh::Bvh`] by [`Reference`], which accumulates Monte Carlo samples per pixel on all
//!   cores, deterministic for a seed, with a per-pixel variance; [`integrator`] is what one
//!   sample computes (a path of any length, or the raster path's own one-bounce model).
//!   [`crate::systems::reference_scene`] builds the scene the raster path would draw.

pub mod anisotropic;
pub mod brdf;
pub mod bsdf;
pub mod bvh;
pub mod clearcoat;
pub mod dielectric;
pub mod diffuse_transmission;
pub mod environment;
pub mod integrator;
pub mod multiscatter;
mod parts;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod sheen;
pub mod sky;
pub mod texture;
pub mod thin_film;
pub mod thin_wall;

pub use environment::Environment;
pub use render::{ALL_BOUNCES, PathCounts, Reference, ReferenceImage, ReferenceOptions, Transport, supports};
pub use scene::{ReferenceScene, SceneBuilder, SceneCamera, SceneLight, SceneMaterial};
