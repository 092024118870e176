//! Instance upload (the material uniform upload and the transform upload, in one pass over the
//! drawable entities): hands each entity's [`Mesh`], [`PbrMaterial`] and world matrix to the
//! renderer. Entities with equal materials share one material slot; only new materials and
//! changed transforms are written; entities that lost a component free their slot.

use crate::ecs::{GlobalTransform, Mesh, PbrMaterial};
use crate::error::Result;
use crate::render::Renderer;

/// Hands every drawable entity's mesh, material and world matrix to the renderer: new materials
/// and changed matrices are written, entities that are no longer drawable free their slots.
pub fn upload_instances(world: &mut hecs::World, renderer: &mut Renderer) -> Result<()> {
    // Most frames change nothing drawable, or only transforms: a pass on two threads finds that
    // out (and writes the changed matrices) in about half the time of one, and the sync then has
    // nothing to do, or only the written matrices to upload.
    let changes = renderer.sync_instance_matrices(world);
    let mut query = world.query::<(hecs::Entity, &Mesh, &PbrMaterial, &GlobalTransform)>();
    renderer.sync_instances(
        query.iter().map(|(entity, mesh, material, global)| (entity, mesh.0, material, &global.0)),
        changes,
    )
}
