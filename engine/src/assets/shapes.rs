//! Procedural meshes.

use glam::Vec3;

use super::mesh::{MeshData, Vertex};

/// A UV sphere of `radius` centred at the origin with `segments` around the equator and `rings`
/// from pole to pole. Normals point outwards; tangents follow +U (eastwards) with bitangent sign +1,
/// so `cross(normal, tangent)` points north, matching glTF's +Y-up normal maps. U wraps once around
/// (0 and 1 at +Z, increasing towards +X) and V runs from 0 at the north pole to 1 at the south.
pub fn uv_sphere(radius: f32, segments: u32, rings: u32) -> MeshData {
    let segments = segments.max(3);
    let rings = rings.max(2);
    let mut vertices = Vec::with_capacity(((segments + 1) * (rings + 1)) as usize);
    for i in 0..=rings {
        let v = i as f32 / rings as f32;
        let polar = v * std::f32::consts::PI;
        for j in 0..=segments {
            let u = j as f32 / segments as f32;
            let azimuth = u * std::f32::consts::TAU;
            let normal = Vec3::new(polar.sin() * azimuth.sin(), polar.cos(), polar.sin() * azimuth.cos());
            let tangent = Vec3::new(azimuth.cos(), 0.0, -azimuth.sin());
            let mut vertex = Vertex::new(normal * radius, normal, [u, v]);
            vertex.tangent = [tangent.x, tangent.y, tangent.z, 1.0];
            vertices.push(vertex);
        }
    }
    let stride = segments + 1;
    let mut indices = Vec::with_capacity((segments * rings * 6) as usize);
    for i in 0..rings {
        for j in 0..segments {
            let a = i * stride + j;
            let b = (i + 1) * stride + j;
            let c = b + 1;
            let d = a + 1;
            // The triangles touching a pole collapse to one.
            if i != rings - 1 {
                indices.extend_from_slice(&[a, b, c]);
            }
            if i != 0 {
                indices.extend_from_slice(&[a, c, d]);
            }
        }
    }
    MeshData { vertices, indices }
}
