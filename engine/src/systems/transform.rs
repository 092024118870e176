//! Transform propagation: [`GlobalTransform`] = parent's global × local, for every entity with a
//! [`Transform`]. Entities whose parent has no transform (or is gone) are roots; an entity's
//! parent chain that comes back to it (a cycle) stops there, with a warning.

use glam::Mat4;
use hecs::{Entity, World};

use crate::ecs::{GlobalTransform, Parent, Transform};

/// Parent chains longer than this are taken for cycles (glTF node trees are far shallower).
const MAX_DEPTH: usize = 1024;

/// Writes every [`GlobalTransform`]: roots in one pass over their locals, children by
/// multiplying the locals up their parent chain (read from the locals, not from globals, so the
/// order entities are visited in does not matter). Allocates nothing unless entities gained a
/// transform since the last call.
pub fn propagate_transforms(world: &mut World) {
    // Entities with a transform but no global transform yet get one.
    let missing: Vec<Entity> =
        world.query::<hecs::Without<(Entity, &Transform), &GlobalTransform>>().iter().map(|(e, _)| e).collect();
    for entity in missing {
        let _ = world.insert_one(entity, GlobalTransform::default());
    }

    // Roots, on two threads taking batches in turn (at 100,000 roots one core takes about 2 ms,
    // bound by the memory it reads). Written only when different: an unchanged world matrix's
    // memory is not dirtied.
    {
        let mut roots = world.query::<hecs::Without<(&Transform, &mut GlobalTransform), &Parent>>();
        let batches = std::sync::Mutex::new(roots.iter_batched(4096));
        let work = || loop {
            // The lock is held only to take the next batch.
            let next = batches.lock().unwrap_or_else(|e| e.into_inner()).next();
            let Some(batch) = next else { break };
            for (transform, global) in batch {
                let matrix = transform.matrix();
                if global.0 != matrix {
                    global.0 = matrix;
                }
            }
        };
        crate::parallel::join(work, work);
    }
    let world = &*world;
    for (entity, transform, parent, global) in
        world.query::<(Entity, &Transform, &Parent, &mut GlobalTransform)>().iter()
    {
        global.0 = chain_matrix(world, entity, transform.matrix(), parent.0);
    }
}

/// `local` of `entity` times its ancestors' locals, from `parent` up to the first entity with
/// no transform or no parent (a despawned parent leaves a root); a cycle stops where it closes.
fn chain_matrix(world: &World, entity: Entity, local: Mat4, parent: Entity) -> Mat4 {
    let mut matrix = local;
    let mut next = Some(parent);
    let mut depth = 0;
    while let Some(ancestor) = next {
        let Ok(transform) = world.get::<&Transform>(ancestor) else { break };
        if ancestor == entity || depth == MAX_DEPTH {
            log::warn!("transform parent cycle through {entity:?}; treating it as a root");
            break;
        }
        matrix = transform.matrix() * matrix;
        next = world.get::<&Parent>(ancestor).ok().map(|p| p.0);
        depth += 1;
    }
    matrix
}
