//! CPU ground truth: the same shading model as the WGSL shaders, written independently in Rust
//! (f64 where precision matters), for tests and for comparing renders.

pub mod brdf;
pub mod sky;
