//! The pose system: every entity with a [`Deform`] component is drawn with a posed copy of its
//! mesh, morphed by its [`MorphWeights`] and skinned by its [`Skin`]'s joints, computed on the
//! GPU (`crate::render` keeps the copies). Runs after the transform system, which places the
//! joints; the CPU posing beside it ([`posed_mesh_data`]) is what picking and the reference
//! renderer read, the same arithmetic as the GPU's.

use std::cell::RefCell;

use glam::Mat4;

use crate::assets::MeshData;
use crate::assets::deform::pose_vertices;
use crate::ecs::{Deform, GlobalTransform, Mesh, MorphWeights, Skin};
use crate::render::Renderer;

thread_local! {
    /// The joint matrices of the entity being posed (reused: posing allocates nothing).
    static JOINTS: RefCell<Vec<Mat4>> = const { RefCell::new(Vec::new()) };
}

/// `skin`'s joint matrices for a mesh entity whose world matrix is `mesh_world`: each joint's
/// world matrix times its inverse bind matrix, brought into the mesh's space (so the entity's own
/// world matrix places the result, as for any mesh: glTF §3.7.3.1's world-space joint matrices,
/// with the mesh node's transform cancelled out). A joint without a transform counts as placed
/// where the mesh is.
pub fn joint_matrices(world: &hecs::World, mesh_world: &Mat4, skin: &Skin, out: &mut Vec<Mat4>) {
    out.clear();
    let inverse =
        if mesh_world.determinant().abs() > f32::MIN_POSITIVE { mesh_world.inverse() } else { Mat4::IDENTITY };
    for (joint, inverse_bind) in skin.joints.iter().zip(skin.inverse_bind.iter()) {
        let joint_world = world.get::<&GlobalTransform>(*joint).map_or(*mesh_world, |g| g.0);
        out.push(inverse * joint_world * *inverse_bind);
    }
}

/// Poses every deformed entity's copy of its mesh for this frame and points its [`Mesh`] at
/// the copy; copies of entities that are gone are freed, and the poses that changed are computed
/// on the GPU. An entity whose mesh has no deformation draws its source mesh. Allocates nothing
/// once every copy exists.
pub fn pose_meshes(world: &mut hecs::World, renderer: &mut Renderer) {
    let world = &*world;
    JOINTS.with_borrow_mut(|joints| {
        let mut query =
            world.query::<(hecs::Entity, &Deform, &mut Mesh, Option<&MorphWeights>, Option<&Skin>, &GlobalTransform)>();
        for (entity, deform, mesh, weights, skin, global) in query.iter() {
            joints.clear();
            if let Some(skin) = skin {
                joint_matrices(world, &global.0, skin, joints);
            }
            let weights = weights.map_or(&[][..], |w| &w.0[..]);
            let drawn = renderer.pose(entity, deform.source, weights, joints).unwrap_or(deform.source);
            if mesh.0 != drawn {
                mesh.0 = drawn;
            }
        }
    });
    renderer.finish_poses();
}

/// The posed vertices of a deformed `entity`, computed on the CPU from its components as the GPU
/// computes them (`None` for an entity that is not deformed or whose mesh has no deformation).
pub fn posed_mesh_data(world: &hecs::World, renderer: &Renderer, entity: hecs::Entity) -> Option<MeshData> {
    let deform = *world.get::<&Deform>(entity).ok()?;
    let source = renderer.mesh_data(deform.source)?;
    let deformation = renderer.deformation(deform.source)?;
    let weights = world.get::<&MorphWeights>(entity).map(|w| w.0.clone()).unwrap_or_default();
    let mut joints = Vec::new();
    if let Ok(skin) = world.get::<&Skin>(entity) {
        let global = world.get::<&GlobalTransform>(entity).map_or(Mat4::IDENTITY, |g| g.0);
        joint_matrices(world, &global, &skin, &mut joints);
    }
    let vertices = pose_vertices(source, deformation, &weights, &joints);
    Some(MeshData { vertices, indices: source.indices.clone() })
}
