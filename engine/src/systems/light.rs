//! Light upload: hands every [`Light`] with its world transform to the renderer, which packs
//! them for the GPU (written only when something changed) and points the sky's sun at the first
//! directional light.

use crate::ecs::{GlobalTransform, Light};
use crate::render::Renderer;

/// Hands every [`Light`] with its world transform to the renderer (lights are written only when
/// something changed; the sky's sun follows the first directional light).
pub fn upload_lights(world: &mut hecs::World, renderer: &mut Renderer) {
    let mut query = world.query::<(&Light, &GlobalTransform)>();
    renderer.upload_lights(query.iter());
}
