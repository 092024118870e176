//! CPU-side meshes: the vertex format every loader produces and the renderer uploads as it is.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

/// One interleaved vertex, as meshes are stored and uploaded (the renderer reads these fields at
/// locations 0-5 of `pbr.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct Vertex {
    /// Model-space position.
    pub position: [f32; 3],
    /// Model-space normal.
    pub normal: [f32; 3],
    /// xyz = tangent, w = bitangent sign (glTF convention).
    pub tangent: [f32; 4],
    /// First texture coordinate set (`TEXCOORD_0`).
    pub uv0: [f32; 2],
    /// Second texture coordinate set (`TEXCOORD_1`).
    pub uv1: [f32; 2],
    /// Linear RGBA vertex colour (`COLOR_0`), multiplying the base colour; white when absent.
    pub color: [f32; 4],
}

impl Vertex {
    /// A vertex with white colour, no tangent and the same UV in both sets.
    pub fn new(position: Vec3, normal: Vec3, uv: [f32; 2]) -> Self {
        Self {
            position: position.to_array(),
            normal: normal.to_array(),
            tangent: [0.0; 4],
            uv0: uv,
            uv1: uv,
            color: [1.0; 4],
        }
    }
}

/// CPU-side triangle mesh: interleaved vertices and a u32 index list (counter-clockwise front faces).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshData {
    /// The vertices.
    pub vertices: Vec<Vertex>,
    /// Three indices into `vertices` per triangle.
    pub indices: Vec<u32>,
}

impl MeshData {
    /// Axis-aligned bounds of the vertex positions, or `None` for an empty mesh.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let mut it = self.vertices.iter().map(|v| Vec3::from(v.position));
        let first = it.next()?;
        Some(it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
    }
}
