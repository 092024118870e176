//! Material upload: each entity's [`PbrMaterial`] gets a slot in the renderer's material buffer.
//! Only added or changed materials are written; entities that lost theirs free the slot.

use crate::ecs::PbrMaterial;
use crate::error::Result;
use crate::render::Renderer;

pub fn upload_materials(world: &mut hecs::World, renderer: &mut Renderer) -> Result<()> {
    let gpu = renderer.gpu.clone();
    let frame = renderer.stats.frames;
    gpu.scoped("uploading materials", || {
        let mut query = world.query::<(hecs::Entity, &PbrMaterial)>();
        renderer.materials.sync(
            &gpu.device,
            &gpu.queue,
            &renderer.layouts,
            &mut renderer.textures,
            frame,
            query.iter().map(|(e, m)| (e, m)),
        );
    })
}
