//! The floor: an optional ground under the figure that catches its shadows. One entity with a
//! [`Floor`], a disc [`Mesh`] and a matte [`PbrMaterial`], placed each frame by [`fit_floor`]
//! under the bounds of everything else drawn: at their lowest point, centred under them, its
//! radius [`Floor::SCALE`] times their footprint's. The disc is opaque over its inner part and
//! fades to transparent at its rim (vertex alpha, a blended material), so it melts into the
//! skybox. It is ordinary geometry: lit like the figure in every mode, shadowed by the shadow
//! maps, and traced by the reference renderer as it traces the figure, so both draw the same
//! ground.

use glam::Vec3;

use crate::assets::disc;
use crate::ecs::{AlphaMode, GlobalTransform, Mesh, Name, PbrMaterial, Transform};
use crate::error::Result;
use crate::render::Renderer;
use crate::render::instances::{enclose, world_bounds};

/// Marks the floor entity ([`spawn_floor`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Floor;

impl Floor {
    /// The floor's radius over the radius of the figure's footprint (its bounds' half-diagonal
    /// in XZ).
    pub const SCALE: f32 = 2.5;
    /// The part of the radius that is opaque; the rest fades out.
    pub const SOLID: f32 = 0.6;
}

/// The floor's material: a matte mid grey (base colour 0.4, roughness 0.9: dark enough that a
/// panorama's light does not wash its shadows out), blended so that its rim's vertex alpha
/// fades it out.
pub fn floor_material() -> PbrMaterial {
    PbrMaterial { alpha_mode: AlphaMode::Blend, ..PbrMaterial::with_factors([0.4; 3], 0.0, 0.9) }
}

/// Spawns the floor (a unit disc [`fit_floor`] places and scales) and returns its entity.
pub fn spawn_floor(world: &mut hecs::World, renderer: &mut Renderer) -> Result<hecs::Entity> {
    let mesh = renderer.add_mesh(&disc(1.0, 96, Floor::SOLID))?;
    Ok(world.spawn((Floor, Mesh(mesh), floor_material(), Transform::IDENTITY, Name("floor".into()))))
}

/// Despawns the floor and frees its mesh; false when there was none.
pub fn despawn_floor(world: &mut hecs::World, renderer: &mut Renderer) -> bool {
    let floors: Vec<(hecs::Entity, Mesh)> =
        world.query::<(hecs::Entity, &Floor, &Mesh)>().iter().map(|(e, _, m)| (e, *m)).collect();
    for &(entity, mesh) in &floors {
        let _ = world.despawn(entity);
        let _ = renderer.remove_mesh(mesh.0);
    }
    !floors.is_empty()
}

/// Whether the world has a floor.
pub fn has_floor(world: &hecs::World) -> bool {
    world.query::<&Floor>().iter().next().is_some()
}

/// The world box around every drawn entity but the floor (after the transforms are propagated).
pub fn figure_bounds(world: &hecs::World, renderer: &Renderer) -> Option<(Vec3, Vec3)> {
    let meshes = &renderer.scene().meshes;
    let mut bounds = None;
    let mut query = world.query::<(&Mesh, &GlobalTransform)>().without::<&Floor>();
    for (mesh, global) in query.iter() {
        if let Some(b) = world_bounds(meshes, mesh.0, &global.0) {
            bounds = enclose(bounds, b);
        }
    }
    bounds
}

/// Places the floor under [`figure_bounds`] (a unit disc at the origin while nothing else is
/// drawn), writing its transform only when it moves; true when it did (its world transform is
/// then out of date). Run after the transforms are propagated.
pub fn fit_floor(world: &mut hecs::World, renderer: &Renderer) -> bool {
    if !has_floor(world) {
        return false;
    }
    let placed = match figure_bounds(world, renderer) {
        Some((lo, hi)) => {
            let footprint = Vec3::new(hi.x - lo.x, 0.0, hi.z - lo.z).length() * 0.5;
            let radius = (footprint * Floor::SCALE).max(1e-3);
            let centre = Vec3::new((lo.x + hi.x) * 0.5, lo.y, (lo.z + hi.z) * 0.5);
            Transform { translation: centre, scale: Vec3::new(radius, 1.0, radius), ..Transform::IDENTITY }
        }
        None => Transform::IDENTITY,
    };
    let mut moved = false;
    for (_, transform) in world.query_mut::<(&Floor, &mut Transform)>() {
        if *transform != placed {
            *transform = placed;
            moved = true;
        }
    }
    moved
}
