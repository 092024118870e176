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

/// An axis-aligned cube with edges `size` long centred at the origin: 24 vertices (4 per face,
/// each face with its own normal, tangent along the face's U and UV 0..1) and 36 indices,
/// counter-clockwise from outside.
pub fn cube(size: f32) -> MeshData {
    let h = size * 0.5;
    // Per face: the outward normal and the U and V directions (V runs down the face).
    let faces = [
        (Vec3::X, Vec3::NEG_Z, Vec3::NEG_Y),
        (Vec3::NEG_X, Vec3::Z, Vec3::NEG_Y),
        (Vec3::Y, Vec3::X, Vec3::Z),
        (Vec3::NEG_Y, Vec3::X, Vec3::NEG_Z),
        (Vec3::Z, Vec3::X, Vec3::NEG_Y),
        (Vec3::NEG_Z, Vec3::NEG_X, Vec3::NEG_Y),
    ];
    let mut vertices = Vec::with_capacity(24);
    let mut indices = Vec::with_capacity(36);
    for (normal, u, v) in faces {
        let base = vertices.len() as u32;
        for (su, sv) in [(0.0, 0.0), (0.0, 1.0), (1.0, 1.0), (1.0, 0.0)] {
            let p = (normal + u * (su * 2.0 - 1.0) + v * (sv * 2.0 - 1.0)) * h;
            let mut vertex = Vertex::new(p, normal, [su, sv]);
            vertex.tangent = [u.x, u.y, u.z, 1.0];
            vertices.push(vertex);
        }
        indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    MeshData { vertices, indices }
}

/// A flat disc of `radius` in the XZ plane facing +Y, with `segments` around: opaque (vertex
/// alpha 1) out to `solid` × `radius`, then fading linearly to alpha 0 at the rim, so that a
/// blended material with it melts into what lies behind. Tangent +X; UV (x, z) / (2 radius) + 0.5.
pub fn disc(radius: f32, segments: u32, solid: f32) -> MeshData {
    let segments = segments.max(3);
    let solid = solid.clamp(0.0, 1.0);
    let vertex = |p: Vec3, alpha: f32| {
        let mut v = Vertex::new(p, Vec3::Y, [p.x / (2.0 * radius) + 0.5, p.z / (2.0 * radius) + 0.5]);
        v.tangent = [1.0, 0.0, 0.0, 1.0];
        v.color = [1.0, 1.0, 1.0, alpha];
        v
    };
    let mut vertices = vec![vertex(Vec3::ZERO, 1.0)];
    for j in 0..segments {
        let a = j as f32 / segments as f32 * std::f32::consts::TAU;
        let d = Vec3::new(a.sin(), 0.0, a.cos());
        vertices.push(vertex(d * (radius * solid), 1.0));
        vertices.push(vertex(d * radius, 0.0));
    }
    let mut indices = Vec::with_capacity(segments as usize * 9);
    for j in 0..segments {
        let (inner, outer) = (1 + 2 * j, 2 + 2 * j);
        let (next_inner, next_outer) = (1 + 2 * ((j + 1) % segments), 2 + 2 * ((j + 1) % segments));
        // Counter-clockwise seen from above (+Y), as +Z turns towards +X.
        indices.extend_from_slice(&[0, inner, next_inner]);
        indices.extend_from_slice(&[inner, outer, next_outer, inner, next_outer, next_inner]);
    }
    MeshData { vertices, indices }
}

/// A square `size` wide in the XY plane facing +Z, centred at the origin, of `tiles` x `tiles`
/// squares alternately of vertex colours `light` and `dark` (linear; a white material shows
/// them): a pattern to see refraction and blur against. Tangent +X; UV 0..1 over the square.
pub fn checkerboard(size: f32, tiles: u32, light: [f32; 3], dark: [f32; 3]) -> MeshData {
    let tiles = tiles.max(1);
    let step = size / tiles as f32;
    let mut vertices = Vec::with_capacity((tiles * tiles * 4) as usize);
    let mut indices = Vec::with_capacity((tiles * tiles * 6) as usize);
    for j in 0..tiles {
        for i in 0..tiles {
            let [r, g, b] = if (i + j) % 2 == 0 { light } else { dark };
            let base = vertices.len() as u32;
            for (di, dj) in [(0, 0), (1, 0), (1, 1), (0, 1)] {
                let (x, y) = ((i + di) as f32, (j + dj) as f32);
                let p = Vec3::new(x * step - size * 0.5, y * step - size * 0.5, 0.0);
                let mut v = Vertex::new(p, Vec3::Z, [x / tiles as f32, 1.0 - y / tiles as f32]);
                v.tangent = [1.0, 0.0, 0.0, 1.0];
                v.color = [r, g, b, 1.0];
                vertices.push(v);
            }
            // Counter-clockwise seen from +Z.
            indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    MeshData { vertices, indices }
}
