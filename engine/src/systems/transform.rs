//! Transform propagation: [`GlobalTransform`] = parent's global × local, for every entity with a
//! [`Transform`]. Entities whose parent has no transform (or is gone) are roots; an entity's
//! parent chain that comes back to it (a cycle) stops there, with a warning.

use glam::Mat4;
use hecs::{Entity, World};

use crate::ecs::{GlobalTransform, Parent, Transform};

/// Parent chains longer than this are taken for cycles (glTF node trees are far shallower).
const MAX_DEPTH: usize = 1024;

/// Writes every [`GlobalTransform`]: roots in one pass over their locals, then each child once,
/// as its parent's global times its local, placing the parent first where this pass has not yet
/// (so the order entities are visited in does not matter, and a chain of joints costs one matrix
/// product a joint). Allocates nothing unless entities gained a transform, or the world grew,
/// since the last call.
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
    PROPAGATION.with_borrow_mut(|p| p.children(world));
}

thread_local! {
    /// The child pass's scratch (reused: a steady frame allocates nothing).
    static PROPAGATION: std::cell::RefCell<Propagation> = std::cell::RefCell::new(Propagation::default());
}

/// Which entities this pass has placed, by `entity.id()`: `epoch` when done, `epoch + 1` while
/// its ancestors are being placed (meeting that again is a cycle).
#[derive(Default)]
struct Propagation {
    epoch: u32,
    stamps: Vec<u32>,
    children: Vec<Entity>,
    chain: Vec<(Entity, Mat4)>,
}

impl Propagation {
    /// Every child's global matrix, each computed once from its parent's (placed first when it
    /// is not yet): linear in the entities, however deep the hierarchy (a chain of joints).
    fn children(&mut self, world: &World) {
        self.epoch = self.epoch.wrapping_add(2);
        if self.epoch == 0 {
            // Stamps of 2^31 passes ago could read as this one's.
            self.stamps.iter_mut().for_each(|s| *s = u32::MAX);
            self.epoch = 2;
        }
        self.children.clear();
        self.children
            .extend(world.query::<(Entity, &Parent)>().with::<(&Transform, &GlobalTransform)>().iter().map(|(e, _)| e));
        let top = self.children.iter().map(|e| e.id() as usize + 1).max().unwrap_or(0);
        if self.stamps.len() < top {
            self.stamps.resize(top, u32::MAX);
        }
        for i in 0..self.children.len() {
            let entity = self.children[i];
            if self.stamp(entity) != self.epoch {
                self.place(world, entity);
            }
        }
    }

    fn stamp(&self, entity: Entity) -> u32 {
        self.stamps.get(entity.id() as usize).copied().unwrap_or(u32::MAX)
    }

    fn set_stamp(&mut self, entity: Entity, stamp: u32) {
        let id = entity.id() as usize;
        if self.stamps.len() <= id {
            self.stamps.resize(id + 1, u32::MAX);
        }
        self.stamps[id] = stamp;
    }

    /// Places `entity` and every ancestor not yet placed: up the chain to the first placed one
    /// (or a root, whose matrix the roots' pass wrote, or an entity without a transform, where
    /// the chain stops), then down it, parent times local.
    fn place(&mut self, world: &World, entity: Entity) {
        self.chain.clear();
        let (done, busy) = (self.epoch, self.epoch + 1);
        let mut base = Mat4::IDENTITY;
        let mut at = entity;
        while let Ok(node) = world.entity(at) {
            // A parent placed in this pass: its global is this pass's.
            if at != entity && self.stamp(at) == done {
                base = node.get::<&GlobalTransform>().map_or(Mat4::IDENTITY, |g| g.0);
                break;
            }
            let Some(local) = node.get::<&Transform>().map(|t| t.matrix()) else { break };
            let Some(parent) = node.get::<&Parent>().map(|p| p.0) else {
                // A root: the roots' pass wrote its global.
                base = node.get::<&GlobalTransform>().map_or(local, |g| g.0);
                break;
            };
            if self.stamp(at) == busy || self.chain.len() == MAX_DEPTH {
                log::warn!("transform parent cycle through {entity:?}; treating it as a root");
                break;
            }
            self.set_stamp(at, busy);
            self.chain.push((at, local));
            at = parent;
        }
        let mut matrix = base;
        while let Some((at, local)) = self.chain.pop() {
            matrix *= local;
            if let Ok(mut global) = world.get::<&mut GlobalTransform>(at)
                && global.0 != matrix
            {
                global.0 = matrix;
            }
            self.set_stamp(at, done);
        }
    }
}
