//! Transform propagation: [`GlobalTransform`] = parent's global × local, for every entity with a
//! [`Transform`]. Entities whose parent has no transform (or is gone) are roots; a parent cycle is
//! broken by treating the entity where it was found as a root, with a warning.

use std::collections::HashMap;

use glam::Mat4;
use hecs::{Entity, World};

use crate::ecs::{GlobalTransform, Parent, Transform};

pub fn propagate_transforms(world: &mut World) {
    // Entities with a transform but no global transform yet get one.
    let missing: Vec<Entity> =
        world.query::<hecs::Without<(Entity, &Transform), &GlobalTransform>>().iter().map(|(e, _)| e).collect();
    for entity in missing {
        let _ = world.insert_one(entity, GlobalTransform::default());
    }

    let mut locals: HashMap<Entity, (Mat4, Option<Entity>)> = HashMap::new();
    for (entity, transform, parent) in world.query::<(Entity, &Transform, Option<&Parent>)>().iter() {
        locals.insert(entity, (transform.matrix(), parent.map(|p| p.0)));
    }

    let mut resolved: HashMap<Entity, Mat4> = HashMap::with_capacity(locals.len());
    let mut chain = Vec::new();
    for &start in locals.keys() {
        if resolved.contains_key(&start) {
            continue;
        }
        // Walk up to the first resolved ancestor or a root, then resolve back down.
        chain.clear();
        let mut current = Some(start);
        let mut base = Mat4::IDENTITY;
        while let Some(entity) = current {
            if let Some(m) = resolved.get(&entity) {
                base = *m;
                break;
            }
            if chain.contains(&entity) {
                log::warn!("transform parent cycle through {entity:?}; treating it as a root");
                break;
            }
            chain.push(entity);
            current = locals.get(&entity).and_then(|(_, p)| *p).filter(|p| locals.contains_key(p));
        }
        for entity in chain.iter().rev() {
            base *= locals[entity].0;
            resolved.insert(*entity, base);
        }
    }

    for (entity, global) in world.query_mut::<(Entity, &mut GlobalTransform)>() {
        if let Some(m) = resolved.get(&entity) {
            global.0 = *m;
        }
    }
}
