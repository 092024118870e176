//! Picking: which drawn entity a ray (or a pixel) meets first, tested against the renderer's
//! CPU copies of the meshes, triangle by triangle (Möller and Trumbore 1997, as the reference
//! renderer).

use glam::{Mat4, Vec3, Vec4};

use crate::ecs::{GlobalTransform, Mesh, PbrMaterial};
use crate::render::Renderer;

/// Where a ray meets a drawn entity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// The entity hit.
    pub entity: hecs::Entity,
    /// Distance along the (unit) ray, world units.
    pub distance: f32,
    /// The world-space point hit.
    pub point: Vec3,
}

/// The world-space ray through the centre of pixel (`x`, `y`) of a `width` x `height` image, seen
/// by the camera the renderer uses ([`crate::camera::active_camera`]).
/// Call after the transforms were propagated (a frame was run).
pub fn pixel_ray(world: &hecs::World, width: u32, height: u32, x: f32, y: f32) -> (Vec3, Vec3) {
    let (camera, world_from_camera) = crate::camera::active_camera(world);
    let (w, h) = (width.max(1) as f32, height.max(1) as f32);
    let inverse = (camera.projection(w / h) * world_from_camera.inverse()).inverse();
    let ndc = Vec3::new((x + 0.5) / w * 2.0 - 1.0, 1.0 - (y + 0.5) / h * 2.0, 0.5);
    let p = inverse * ndc.extend(1.0);
    let eye = world_from_camera.w_axis.truncate();
    (eye, (p.truncate() / p.w - eye).normalize_or(Vec3::NEG_Z))
}

/// The nearest drawn entity (with a [`Mesh`], a [`PbrMaterial`] and a world transform) the ray
/// from `origin` along `direction` meets, both faces counted; skinned and morphed meshes in their
/// current pose.
pub fn pick(world: &hecs::World, renderer: &Renderer, origin: Vec3, direction: Vec3) -> Option<Hit> {
    let direction = direction.normalize_or_zero();
    if direction == Vec3::ZERO {
        return None;
    }
    let mut best: Option<Hit> = None;
    let mut query = world.query::<(hecs::Entity, &Mesh, &PbrMaterial, &GlobalTransform)>();
    for (entity, mesh, _, global) in query.iter() {
        // A skinned or morphed mesh is hit where it is drawn: posed on the CPU.
        let posed = super::posed_mesh_data(world, renderer, entity);
        let Some(data) = posed.as_ref().or_else(|| renderer.mesh_data(mesh.0)) else { continue };
        let Some(t) = nearest_triangle(&data.vertices, &data.indices, global.0, origin, direction) else { continue };
        if best.is_none_or(|b| t < b.distance) {
            best = Some(Hit { entity, distance: t, point: origin + direction * t });
        }
    }
    best
}

/// The distance along the world ray to the nearest triangle of a mesh placed by `model`.
fn nearest_triangle(
    vertices: &[crate::assets::Vertex],
    indices: &[u32],
    model: Mat4,
    origin: Vec3,
    direction: Vec3,
) -> Option<f32> {
    let det = model.determinant();
    if !det.is_finite() || det.abs() < f32::MIN_POSITIVE {
        return None;
    }
    // The ray in the mesh's space; distances are measured back in world space.
    let inverse = model.inverse();
    let o = inverse.transform_point3(origin);
    let d = inverse.transform_vector3(direction);
    let position = |i: u32| vertices.get(i as usize).map(|v| Vec3::from(v.position));
    let mut nearest: Option<f32> = None;
    for tri in indices.chunks_exact(3) {
        let (Some(a), Some(b), Some(c)) = (position(tri[0]), position(tri[1]), position(tri[2])) else { continue };
        let Some(s) = intersect(o, d, a, b, c) else { continue };
        let world_t = (model * Vec4::from((o + d * s, 1.0))).truncate().distance(origin);
        if nearest.is_none_or(|n| world_t < n) {
            nearest = Some(world_t);
        }
    }
    nearest
}

/// The ray parameter where `o + t d` meets triangle (a, b, c), if t > 0.
fn intersect(o: Vec3, d: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Option<f32> {
    crate::reference::bvh::ray_triangle(o, d, [a, b, c], 0.0, f32::INFINITY).map(|hit| hit.t)
}
