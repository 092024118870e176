//! The bake shaders' uniform block: the Rust mirror of `IblParams` in `shaders/ibl/params.wgsl`
//! (size checked against naga's layout in `tests/tests/shaders.rs`, like `render/uniforms.rs`).

use bytemuck::{Pod, Zeroable};

/// WGSL `IblParams` (every environment-bake shader, group 0, binding 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq, Default)]
pub struct IblParams {
    pub source: [u32; 4],
    pub sizes: [u32; 4],
    pub shape: [f32; 4],
    pub color: [f32; 4],
    pub zenith: [f32; 4],
    pub horizon: [f32; 4],
    pub ground: [f32; 4],
}
