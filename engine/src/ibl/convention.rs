//! The direction conventions of environments, written down once (mirrored in
//! `shaders/common/cubemap.wgsl`; the orientation test in `tests/tests/ibl.rs` pins both).
//!
//! World space is glTF's: right-handed, +Y up, the default camera on +Z looking towards -Z.
//!
//! **Cube maps** have six array layers in the order +X, -X, +Y, -Y, +Z, -Z (face names `px nx py
//! ny pz nz`). Each face is an image seen from the cube's centre with the Vulkan / Direct3D /
//! OpenGL face orientation (Vulkan spec, "Cube Map Face Selection"): texel row 0 is the top of
//! the face, and with face coordinates s (right) and t (down) in [-1, 1] the directions are
//!
//! | face | direction |
//! |---|---|
//! | +X | (1, -t, -s) |
//! | -X | (-1, -t, s) |
//! | +Y | (s, 1, t) |
//! | -Y | (s, -1, -t) |
//! | +Z | (s, -t, 1) |
//! | -Z | (-s, -t, -1) |
//!
//! **Equirectangular panoramas**: u = 0.5 + atan2(z, x) / 2π (left to right), v = acos(y) / π
//! (top to bottom), the mapping of the Khronos glTF Sample Viewer, three.js and model-viewer, so
//! a panorama looks the same here as there. The image's centre column looks along +X, u = 0.75
//! along +Z, u = 0.25 along -Z (what the default camera sees), the seam (u = 0 and 1) along -X;
//! the top row is +Y.
//!
//! **Rotation**: an environment yaw of θ degrees turns the environment about +Y, positive from
//! +Z towards +X: what the panorama has at direction e appears at R_y(θ) e.

use std::f32::consts::PI;

use glam::{Vec2, Vec3};

/// Direction for face coordinates `st` in [-1, 1]² (s right, t down) of `face` (0-5).
pub fn cube_direction_st(face: usize, st: Vec2) -> Vec3 {
    let (s, t) = (st.x, st.y);
    let d = match face {
        0 => Vec3::new(1.0, -t, -s),
        1 => Vec3::new(-1.0, -t, s),
        2 => Vec3::new(s, 1.0, t),
        3 => Vec3::new(s, -1.0, -t),
        4 => Vec3::new(s, -t, 1.0),
        _ => Vec3::new(-s, -t, -1.0),
    };
    d.normalize()
}

/// Direction through the centre of texel (x, y) of `face` on a cube with `size` texels per side.
pub fn cube_direction(face: usize, x: u32, y: u32, size: u32) -> Vec3 {
    let st = (Vec2::new(x as f32, y as f32) + 0.5) / size as f32 * 2.0 - 1.0;
    cube_direction_st(face, st)
}

/// The face and face coordinates (s, t in [-1, 1]) that direction `d` hits.
pub fn cube_face_st(d: Vec3) -> (usize, Vec2) {
    let a = d.abs();
    if a.x >= a.y && a.x >= a.z {
        if d.x > 0.0 { (0, Vec2::new(-d.z, -d.y) / a.x) } else { (1, Vec2::new(d.z, -d.y) / a.x) }
    } else if a.y >= a.z {
        if d.y > 0.0 { (2, Vec2::new(d.x, d.z) / a.y) } else { (3, Vec2::new(d.x, -d.z) / a.y) }
    } else if d.z > 0.0 {
        (4, Vec2::new(d.x, -d.y) / a.z)
    } else {
        (5, Vec2::new(-d.x, -d.y) / a.z)
    }
}

/// The face and texel of a `size`-texel cube that direction `d` hits.
pub fn cube_texel(d: Vec3, size: u32) -> (usize, u32, u32) {
    let (face, st) = cube_face_st(d);
    let texel = |c: f32| (((c + 1.0) * 0.5 * size as f32) as u32).min(size - 1);
    (face, texel(st.x), texel(st.y))
}

/// Panorama coordinates (u right, v down, in [0, 1]) of direction `d`.
pub fn equirect_uv(d: Vec3) -> Vec2 {
    let n = d.normalize();
    Vec2::new(0.5 + n.z.atan2(n.x) / (2.0 * PI), n.y.clamp(-1.0, 1.0).acos() / PI)
}

/// Direction of panorama coordinates (u, v).
pub fn equirect_direction(uv: Vec2) -> Vec3 {
    let phi = (uv.x - 0.5) * 2.0 * PI;
    let theta = uv.y * PI;
    Vec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin())
}

/// Exact solid angle of texel (x, y) on a face with `size` texels per side.
pub fn cube_texel_solid_angle(x: u32, y: u32, size: u32) -> f32 {
    let area = |x: f64, y: f64| (x * y).atan2((x * x + y * y + 1.0).sqrt());
    let inv = 2.0 / size as f64;
    let (x0, y0) = (x as f64 * inv - 1.0, y as f64 * inv - 1.0);
    let (x1, y1) = (x0 + inv, y0 + inv);
    (area(x0, y0) - area(x0, y1) - area(x1, y0) + area(x1, y1)) as f32
}

/// The world direction where the environment shows what it has at environment direction `e`,
/// for a yaw of `degrees`.
pub fn rotate_yaw(e: Vec3, degrees: f32) -> Vec3 {
    let (s, c) = degrees.to_radians().sin_cos();
    Vec3::new(c * e.x + s * e.z, e.y, -s * e.x + c * e.z)
}
