//! CPU ground truth: the same shading model as the WGSL shaders, written independently in Rust
//! (f64 where precision matters), for tests and for measuring how far a raster frame is from
//! correct.
//!
//! - [`brdf`]: the BRDF's terms and lobes, [`sky`]: the procedural sky;
//! - the reference renderer: a [`ReferenceScene`] (world-space triangles, materials with their
//!   textures, lights, camera, [`Environment`], settings; no GPU types) traced through a
//!   [`bvh::Bvh`] by [`Reference`], which accumulates Monte Carlo samples per pixel on all
//!   cores, deterministic for a seed, with a per-pixel variance ([`render`] has the estimator).
//!   [`crate::systems::reference_scene`] builds the scene the raster path would draw.

pub mod brdf;
pub mod bvh;
pub mod environment;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod sky;

pub use environment::Environment;
pub use render::{Reference, ReferenceImage, ReferenceOptions, supports};
pub use scene::{ReferenceScene, SceneBuilder, SceneCamera, SceneLight, SceneMaterial};
