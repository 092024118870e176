//! World boxes: an instance's bounds placed by its matrix, and the box around several.

use glam::{Mat3, Mat4, Vec3};

use super::super::caches::MeshCache;
use crate::ecs::MeshHandle;

/// The world box (centre, half-extents) around `mesh`'s bounds placed by `model`.
pub(crate) fn world_bounds(meshes: &MeshCache, mesh: MeshHandle, model: &Mat4) -> Option<(Vec3, Vec3)> {
    let (lo, hi) = meshes.get(mesh)?.bounds;
    let centre = model.transform_point3((lo + hi) * 0.5);
    let half = (hi - lo) * 0.5;
    // |M| times the half-extents.
    let m = Mat3::from_mat4(*model);
    let extent = m.x_axis.abs() * half.x + m.y_axis.abs() * half.y + m.z_axis.abs() * half.z;
    Some((centre, extent))
}

/// `bounds` grown to hold the box (centre, half-extents) `b`, where `b` is finite (a NaN or
/// infinite box, which culling keeps in view, bounds nothing).
pub(crate) fn enclose(bounds: Option<(Vec3, Vec3)>, (centre, extent): (Vec3, Vec3)) -> Option<(Vec3, Vec3)> {
    if !(centre.is_finite() && extent.is_finite()) {
        return bounds;
    }
    let (lo, hi) = (centre - extent, centre + extent);
    Some(bounds.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))))
}
