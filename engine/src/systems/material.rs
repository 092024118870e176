//! Material upload: hands each entity's [`PbrMaterial`] to the renderer, which gives it a slot in
//! its material buffer. Only added or changed materials are written; entities that lost theirs
//! free the slot.

use crate::ecs::PbrMaterial;
use crate::error::Result;
use crate::render::Renderer;

pub fn upload_materials(world: &mut hecs::World, renderer: &mut Renderer) -> Result<()> {
    let mut query = world.query::<(hecs::Entity, &PbrMaterial)>();
    renderer.upload_materials(query.iter())
}
