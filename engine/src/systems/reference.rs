//! The reference renderer's scene for a world: what the raster path would draw this frame, with
//! the CPU copies of the meshes and textures the renderer keeps.

use std::sync::Arc;

use crate::ecs::{GlobalTransform, Light, Mesh, PbrMaterial};
use crate::reference::{Environment, ReferenceScene, SceneBuilder, SceneCamera, SceneLight, SceneMaterial};
use crate::render::Renderer;
use crate::render::uniforms::MAX_LIGHTS;

/// The scene the renderer would draw from `world` at `width` x `height`, lit by `environment`
/// (the source the renderer's maps were baked from) with the renderer's settings. Applies the
/// animations and propagates the transforms first, as a frame does, and poses skinned and
/// morphed meshes on the CPU (the arithmetic of the GPU's deform pass).
pub fn reference_scene(
    world: &mut hecs::World,
    renderer: &Renderer,
    environment: &Environment,
    width: u32,
    height: u32,
) -> ReferenceScene {
    crate::animation::apply_animations(world);
    super::propagate_transforms(world);
    if super::fit_floor(world, renderer) {
        super::propagate_transforms(world);
    }
    let settings = renderer.settings;
    let (camera, world_from_camera) = crate::camera::active_camera(world);
    let camera = SceneCamera::new(&camera, world_from_camera, width, height);
    let environment = Arc::new(environment.with_look(&settings.environment));
    let mut builder = SceneBuilder::new(width, height, camera, environment, settings);
    let mut drawn = world.query::<(hecs::Entity, &Mesh, &PbrMaterial, &GlobalTransform)>();
    for (entity, mesh, material, global) in drawn.iter() {
        let posed = super::posed_mesh_data(world, renderer, entity);
        let Some(data) = posed.as_ref().or_else(|| renderer.mesh_data(mesh.0)) else { continue };
        let textures = material.texture_slots().map(|slot| slot.texture.and_then(|t| renderer.texture_data(t)));
        builder.add_mesh(data, global.0, SceneMaterial { material: *material, textures });
    }
    let mut lights = world.query::<(&Light, &GlobalTransform)>();
    for (light, global) in lights.iter().take(MAX_LIGHTS) {
        builder.add_light(SceneLight::new(light, global.translation(), global.forward()));
    }
    builder.build()
}
