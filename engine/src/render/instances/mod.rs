//! Drawable entities on the GPU, and the frame's draws.
//!
//! Each entity with a [`Mesh`], a [`PbrMaterial`] and a [`GlobalTransform`] is one instance: a
//! slot in the instance buffer (its model and normal matrices, written only when its transform
//! changed), a shared material ([`MaterialCache`]: one per distinct value, however many entities
//! use it), and a batch (pipeline variant, mesh, material). When the draws change, the
//! instances in view are grouped by batch into the visible-index buffer, and a compute pass
//! copies their matrices in that order into the drawn buffer (`gather.rs`), which each batch's
//! instanced draw reads as per-instance vertex attributes. So a frame costs a draw call per
//! batch, not per entity, and a static scene uploads nothing.
//!
//! Blended instances are drawn one at a time, back to front, after the opaque batches.
//!
//! This file keeps the table in step with the world (the change check and the sync); `cull.rs`
//! builds the frame's draws from it (culling, batching, the depth order); `gather.rs` fills the
//! drawn buffer from them.

use std::collections::HashMap;
use std::ops::Range;

use glam::{Mat4, Vec3};

use super::caches::{MeshCache, TextureCache};
use super::materials::{MaterialCache, drawn_late};
use super::passes::pbr::{Draw, PipelineKey};
use super::scene::SceneUpload;
use super::uniforms::InstanceData;
use crate::ecs::{AlphaMode, GlobalTransform, Mesh, MeshHandle, PbrMaterial};

mod bounds;
mod buffer;
mod cull;
mod gather;

pub(crate) use bounds::{enclose, world_bounds};

use buffer::GrowingBuffer;

pub use gather::GROUP_SIZE as GATHER_GROUP_SIZE;
pub(crate) use gather::grid;

/// What one frame's instance sync saw, for the renderer's stats.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct InstanceStats {
    /// Instance slots written to the GPU since the renderer was created.
    pub transform_writes: u64,
    /// Frames whose draws were built (culled, sorted, uploaded) rather than reused.
    pub draw_builds: u64,
}

/// What changed among the drawable entities since the last sync ([`InstanceTable::sync_matrices`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InstanceChanges {
    /// No drawable entity came, went, or changed its mesh, material or matrix: nothing to sync.
    Nothing,
    /// Only world matrices: no entity came, went, or changed its mesh or material; the new
    /// matrices are written already, and the sync has only to flush them.
    Transforms,
    /// Anything (or not known).
    Any,
}

/// What one thread of [`InstanceTable::sync_matrices`] found.
struct HalfSync {
    /// Entities that matched their slot (mesh and material unchanged).
    matched: usize,
    /// The slots whose matrices it wrote.
    dirty: Option<Range<usize>>,
    /// Something other than a matrix changed: stopped there.
    other: bool,
}

/// One drawable entity: what the per-frame comparison with the world reads (kept small: at
/// 100,000 entities the sync is bound by the bytes it reads; of these it writes only a changed
/// `matrix`).
#[derive(Debug)]
struct Instance {
    entity: hecs::Entity,
    mesh: MeshHandle,
    /// The shared material's id in the [`MaterialCache`].
    material: u32,
    /// The world matrix last written to this slot.
    matrix: Mat4,
}

/// The rest of an instance, beside it at the same index: what culling and batching need.
#[derive(Debug)]
struct Placement {
    batch: u32,
    /// The world box around the mesh's bounds (centre, half-extents); `None` when the mesh
    /// handle names no mesh (never drawn).
    bounds: Option<(Vec3, Vec3)>,
    blend: bool,
    /// Drawn after the opaque instances, back to front: blended, or transmissive (it sees the
    /// opaque scene drawn before it: [`super::passes::pbr`]).
    late: bool,
    /// Its bounds met the frustum when the draws were last built.
    in_view: bool,
}

/// Instances that share a pipeline variant, a mesh and a material: one draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct BatchKey {
    pipeline: PipelineKey,
    mesh: MeshHandle,
    material: u32,
}

#[derive(Debug)]
struct Batch {
    key: BatchKey,
    /// Instances in this batch (it is freed at zero).
    refs: u32,
    /// This frame: visible instances, then the running offset while the visible list is filled.
    count: u32,
    first: u32,
    /// This frame's shadow casters (every instance with bounds), and their running offset.
    casters: u32,
    caster_first: u32,
}

/// The drawable entities, their GPU slots and the frame's draws.
#[derive(Debug)]
pub struct InstanceTable {
    instances: Vec<Instance>,
    placements: Vec<Placement>,
    /// One bit per instance: seen in this sync (cleared at its start).
    seen: Vec<u64>,
    /// `entity.id()` → its instance's index + 1 (0: none).
    index_of: Vec<u32>,
    /// CPU copy of the instance buffer, slot for slot.
    data: Vec<InstanceData>,
    /// Slots written since the last flush.
    dirty: Option<Range<usize>>,
    /// The instance buffer: every slot's [`InstanceData`], written where it changed.
    transforms: GrowingBuffer,
    /// The frame's visible slots grouped by draw (a copy of `visible`).
    visible_buffer: GrowingBuffer,
    /// The visible instances' [`InstanceData`] in draw order, filled by the gather on the GPU:
    /// the PBR pass's per-instance vertex buffer.
    drawn_buffer: GrowingBuffer,
    gather: gather::Gather,
    batches: Vec<Batch>,
    batch_of: HashMap<BatchKey, u32>,
    free_batches: Vec<u32>,
    /// This frame's visible slots grouped by batch (what the visible-index buffer holds).
    visible: Vec<u32>,
    /// Blended instances in view: (squared distance to the eye, instance index).
    blended: Vec<(f32, u32)>,
    /// Batches with instances in view, in draw order (kept to reuse its allocation).
    order: Vec<u32>,
    /// Opaque instances in view: (depth key, instance index), sorted near to far.
    by_depth: Vec<(u16, u32)>,
    sort_scratch: Vec<(u16, u32)>,
    /// This frame's draws.
    pub draws: Vec<Draw>,
    /// How many of [`Self::draws`] are opaque or masked and not transmissive (the rest, the
    /// blended and transmissive ones, are drawn after the opaque scene's copy).
    pub opaque_draws: usize,
    /// Whether a draw after [`Self::opaque_draws`] transmits (the frame copies its opaque scene).
    pub transmits: bool,
    /// This frame's shadow casters, a draw per batch (empty when no light casts).
    pub shadow_draws: Vec<Draw>,
    /// The world box around every instance's bounds when the draws were last built.
    pub bounds: Option<(Vec3, Vec3)>,
    /// The world box around the bounds of the instances in view then.
    pub visible_bounds: Option<(Vec3, Vec3)>,
    /// Whether the last draws gathered the casters.
    last_casters: bool,
    /// Something drawable changed since the draws were built (or the view did).
    changed: bool,
    last_view: Option<Mat4>,
    /// Instances with bounds that were outside the view when the draws were last built.
    pub culled: u32,
    /// Instances in view (opaque and blended) when the draws were last built.
    pub drawn: u32,
    /// Running counters of slot writes and draw builds.
    pub stats: InstanceStats,
}

impl InstanceTable {
    const INITIAL_CAPACITY: u64 = 64;

    /// An empty table, its instance, visible-index and drawn buffers at a small initial capacity.
    pub fn new(device: &wgpu::Device) -> Self {
        use wgpu::BufferUsages as U;
        let instance = std::mem::size_of::<InstanceData>() as u64;
        let capacity = Self::INITIAL_CAPACITY;
        let transforms =
            GrowingBuffer::new(device, "instances::transforms", instance, capacity, U::STORAGE | U::COPY_DST);
        let visible_buffer = GrowingBuffer::new(device, "instances::visible", 4, capacity, U::STORAGE | U::COPY_DST);
        let drawn_buffer = GrowingBuffer::new(device, "instances::drawn", instance, capacity, U::STORAGE | U::VERTEX);
        let gather = gather::Gather::new(device, &transforms.buffer, &visible_buffer.buffer, &drawn_buffer.buffer);
        Self {
            instances: Vec::new(),
            placements: Vec::new(),
            seen: Vec::new(),
            index_of: Vec::new(),
            data: Vec::new(),
            dirty: None,
            transforms,
            visible_buffer,
            drawn_buffer,
            gather,
            batches: Vec::new(),
            batch_of: HashMap::new(),
            free_batches: Vec::new(),
            visible: Vec::new(),
            blended: Vec::new(),
            order: Vec::new(),
            by_depth: Vec::new(),
            sort_scratch: Vec::new(),
            draws: Vec::new(),
            opaque_draws: 0,
            transmits: false,
            shadow_draws: Vec::new(),
            bounds: None,
            visible_bounds: None,
            last_casters: false,
            changed: true,
            last_view: None,
            culled: 0,
            drawn: 0,
            stats: InstanceStats::default(),
        }
    }

    /// Forgets that the draws are up to date: the next [`Self::prepare_draws`] builds them again
    /// and gathers the drawn buffer anew (after a frame that failed, whose gather may not have run).
    pub fn invalidate(&mut self) {
        self.changed = true;
    }

    /// Binds the gather to the current buffers (after one of them grew).
    fn rebind(&mut self, device: &wgpu::Device) {
        self.gather.rebind(device, &self.transforms.buffer, &self.visible_buffer.buffer, &self.drawn_buffer.buffer);
    }

    /// The PBR pass's per-instance vertex buffer: draw `d`'s instances are its elements
    /// `d.instances` (filled by [`Self::record_gather`]).
    pub fn drawn_buffer(&self) -> &wgpu::Buffer {
        &self.drawn_buffer.buffer
    }

    /// Records the gather of the visible instances into the drawn buffer, where the draws were
    /// rebuilt since the last call (before the PBR pass that reads them).
    pub fn record_gather(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        self.gather.record(encoder, timestamps);
    }

    /// Number of drawable entities held.
    pub fn len(&self) -> usize {
        self.instances.len()
    }

    /// Whether no drawable entities are held.
    pub fn is_empty(&self) -> bool {
        self.instances.is_empty()
    }

    /// Bytes of the instance, visible-index and drawn buffers (their capacity, not their use).
    pub fn buffer_bytes(&self) -> u64 {
        self.transforms.buffer.size() + self.visible_buffer.buffer.size() + self.drawn_buffer.buffer.size()
    }

    /// The index of `entity`'s instance, if the table holds one for it.
    fn slot_of(&self, entity: hecs::Entity) -> Option<usize> {
        let index = self.index_of.get(entity.id() as usize)?.checked_sub(1)? as usize;
        (self.instances.get(index)?.entity == entity).then_some(index)
    }

    /// `entity`'s mesh took a new pose: its world box is recomputed from the mesh's bounds (a
    /// posed mesh's change while its matrix may not), so that culling and the shadow fit see
    /// the pose, and the draws are rebuilt (so the shadow maps are drawn again too).
    pub(crate) fn moved_pose(&mut self, entity: hecs::Entity, meshes: &MeshCache) {
        let Some(index) = self.slot_of(entity) else { return };
        self.placements[index].bounds = world_bounds(meshes, self.instances[index].mesh, &self.instances[index].matrix);
        self.changed = true;
    }

    /// The material id of `entity`'s instance.
    pub fn material_of(&self, entity: hecs::Entity) -> Option<u32> {
        self.slot_of(entity).map(|i| self.instances[i].material)
    }

    fn mark_dirty(&mut self, slot: usize) {
        self.dirty = Some(match self.dirty.take() {
            Some(r) => r.start.min(slot)..r.end.max(slot + 1),
            None => slot..slot + 1,
        });
    }

    /// Brings the table up to date with this frame's drawable entities: new ones get a slot,
    /// changed transforms are rewritten, changed meshes or materials move the entity to another
    /// batch, and entities not present any more give their slot back. Then the changed slots
    /// reach the GPU in one write. `changes` is what [`Self::sync_matrices`] found, or
    /// [`InstanceChanges::Any`]: with [`InstanceChanges::Transforms`] the changed matrices are
    /// written already and only the dirty range is uploaded; with [`InstanceChanges::Nothing`]
    /// nothing is done.
    pub fn sync<'a>(
        &mut self,
        mut up: SceneUpload<'_>,
        drawables: impl Iterator<Item = (hecs::Entity, MeshHandle, &'a PbrMaterial, &'a Mat4)>,
        changes: InstanceChanges,
    ) {
        match changes {
            InstanceChanges::Nothing => return,
            InstanceChanges::Transforms => return self.flush(up.device, up.queue),
            InstanceChanges::Any => {}
        }
        let before = self.instances.len();
        self.seen.clear();
        self.seen.resize(before.div_ceil(64), 0);
        let mut seen = 0usize;
        for (entity, mesh, material, matrix) in drawables {
            seen += 1;
            let Some(index) = self.slot_of(entity) else {
                self.insert(&mut up, entity, mesh, material, matrix);
                continue;
            };
            if let Some(word) = self.seen.get_mut(index / 64) {
                *word |= 1 << (index % 64);
            }
            let instance = &mut self.instances[index];
            let mut rebatch = false;
            if instance.mesh != mesh {
                instance.mesh = mesh;
                self.placements[index].bounds = world_bounds(up.meshes, mesh, matrix);
                rebatch = true;
            }
            if !up.materials.holds(instance.material, material) {
                let id = up.materials.acquire(up.device, up.queue, up.layouts, up.textures, material);
                up.materials.release(instance.material, up.textures);
                self.instances[index].material = id;
                self.placements[index].blend = material.alpha_mode == AlphaMode::Blend;
                self.placements[index].late = drawn_late(material);
                rebatch = true;
            }
            let instance = &mut self.instances[index];
            if !same_matrix(&instance.matrix, matrix) {
                instance.matrix = *matrix;
                self.placements[index].bounds = world_bounds(up.meshes, instance.mesh, matrix);
                let data = InstanceData::from_world(*matrix);
                rebatch |= data.mirrored() != self.data[index].mirrored();
                self.data[index] = data;
                self.mark_dirty(index);
                self.changed = true;
            }
            if rebatch {
                self.rebatch(index, up.materials);
            }
        }
        if seen != self.instances.len() {
            self.remove_unseen(before, up.materials, up.textures);
        }
        self.flush(up.device, up.queue);
    }

    /// Brings the slots' world matrices up to date with `world` where nothing else changed, and
    /// says what did: [`InstanceChanges::Nothing`], every drawable entity is the one its slot was
    /// made for, with the same mesh, world matrix and material (bit for bit), and no slot lost its
    /// entity; [`InstanceChanges::Transforms`], the same but for some world matrices, which are
    /// now written (their slots, bounds and dirty range: a sync has only to flush them);
    /// [`InstanceChanges::Any`], something else changed, for the full sync (the matrices of some
    /// entities may be written already, which it then finds equal).
    ///
    /// Most frames are one of the first two, and finding out means reading every drawable
    /// entity's matrix and 280-byte material, which is bound by memory bandwidth: so it runs on
    /// two threads (two cores read about twice as fast here), each owning half of the slots (it
    /// writes only those), and stops at the first entity whose slot, mesh or material differs.
    /// Allocates nothing.
    pub fn sync_matrices(
        &mut self,
        world: &hecs::World,
        materials: &MaterialCache,
        meshes: &MeshCache,
    ) -> InstanceChanges {
        let len = self.instances.len();
        let mid = len / 2;
        let index_of = &self.index_of;
        let (instances_a, instances_b) = self.instances.split_at_mut(mid);
        let (data_a, data_b) = self.data.split_at_mut(mid);
        let (placements_a, placements_b) = self.placements.split_at_mut(mid);
        // One thread's pass over the world, for the slots from `first` on that it owns.
        let half = |first: usize,
                    instances: &mut [Instance],
                    data: &mut [InstanceData],
                    placements: &mut [Placement]| {
            let mut pass = HalfSync { matched: 0, dirty: None, other: false };
            let mut query = world.query::<(hecs::Entity, &Mesh, &PbrMaterial, &GlobalTransform)>();
            for (entity, mesh, material, global) in query.iter() {
                // An entity without a slot is new (or its id was reused): a full sync adds it.
                let Some(slot) = index_of.get(entity.id() as usize).and_then(|i| i.checked_sub(1)).map(|i| i as usize)
                else {
                    pass.other = true;
                    break;
                };
                if slot >= len {
                    pass.other = true;
                    break;
                }
                let Some(local) = slot.checked_sub(first).filter(|&i| i < instances.len()) else { continue };
                let instance = &mut instances[local];
                if instance.entity != entity || instance.mesh != mesh.0 || !materials.holds(instance.material, material)
                {
                    pass.other = true;
                    break;
                }
                pass.matched += 1;
                if same_matrix(&instance.matrix, &global.0) {
                    continue;
                }
                let new = InstanceData::from_world(global.0);
                // A matrix that starts or stops mirroring moves the entity to another batch.
                if new.mirrored() != data[local].mirrored() {
                    pass.other = true;
                    break;
                }
                instance.matrix = global.0;
                data[local] = new;
                placements[local].bounds = world_bounds(meshes, instance.mesh, &global.0);
                pass.dirty =
                    Some(pass.dirty.map_or(slot..slot + 1, |r: Range<usize>| r.start.min(slot)..r.end.max(slot + 1)));
            }
            pass
        };
        let (a, b) = crate::parallel::join(
            || half(0, instances_a, data_a, placements_a),
            || half(mid, instances_b, data_b, placements_b),
        );
        let mut moved = false;
        for range in [a.dirty, b.dirty].into_iter().flatten() {
            self.mark_dirty(range.start);
            self.mark_dirty(range.end - 1);
            moved = true;
        }
        self.changed |= moved;
        // Each entity matched a distinct slot, so as many matches as slots means none is left over.
        if a.other || b.other || a.matched + b.matched != len {
            InstanceChanges::Any
        } else if moved {
            InstanceChanges::Transforms
        } else {
            InstanceChanges::Nothing
        }
    }

    fn insert(
        &mut self,
        up: &mut SceneUpload<'_>,
        entity: hecs::Entity,
        mesh: MeshHandle,
        material: &PbrMaterial,
        matrix: &Mat4,
    ) {
        let material_id = up.materials.acquire(up.device, up.queue, up.layouts, up.textures, material);
        let index = self.instances.len();
        self.instances.push(Instance { entity, mesh, material: material_id, matrix: *matrix });
        self.placements.push(Placement {
            batch: u32::MAX,
            bounds: world_bounds(up.meshes, mesh, matrix),
            blend: material.alpha_mode == AlphaMode::Blend,
            late: drawn_late(material),
            in_view: false,
        });
        self.data.push(InstanceData::from_world(*matrix));
        let id = entity.id() as usize;
        if self.index_of.len() <= id {
            self.index_of.resize(id + 1, 0);
        }
        self.index_of[id] = index as u32 + 1;
        self.mark_dirty(index);
        self.rebatch(index, up.materials);
    }

    /// Moves instance `index` to the batch its pipeline key, mesh and material name.
    fn rebatch(&mut self, index: usize, materials: &MaterialCache) {
        self.changed = true;
        let instance = &self.instances[index];
        let material = materials.material(instance.material);
        let variant = materials.variant(instance.material);
        let key = BatchKey {
            pipeline: PipelineKey {
                blend: self.placements[index].blend,
                double_sided: material.is_some_and(|m| m.double_sided),
                masked: material.is_some_and(|m| matches!(m.alpha_mode, AlphaMode::Mask { .. })),
                unlit: material.is_some_and(|m| m.unlit),
                mirrored: self.data[index].mirrored(),
                textures: variant.textures,
                uv1: variant.uv1,
                uv_transformed: variant.uv_transformed,
                clearcoat: variant.clearcoat,
                anisotropy: variant.anisotropy,
                iridescence: variant.iridescence,
                sheen: variant.sheen,
                transmission: variant.transmission,
                diffuse_transmission: variant.diffuse_transmission,
            },
            mesh: instance.mesh,
            material: instance.material,
        };
        let old = self.placements[index].batch;
        if old != u32::MAX && self.batches[old as usize].key == key {
            return;
        }
        let batch = match self.batch_of.get(&key) {
            Some(&b) => b,
            None => {
                let new = Batch { key, refs: 0, count: 0, first: 0, casters: 0, caster_first: 0 };
                let b = match self.free_batches.pop() {
                    Some(b) => {
                        self.batches[b as usize] = new;
                        b
                    }
                    None => {
                        self.batches.push(new);
                        self.batches.len() as u32 - 1
                    }
                };
                self.batch_of.insert(key, b);
                b
            }
        };
        self.batches[batch as usize].refs += 1;
        self.placements[index].batch = batch;
        if old != u32::MAX {
            self.release_batch(old);
        }
    }

    fn release_batch(&mut self, batch: u32) {
        let b = &mut self.batches[batch as usize];
        b.refs -= 1;
        if b.refs == 0 {
            self.batch_of.remove(&b.key);
            self.free_batches.push(batch);
        }
    }

    /// Removes the first `before` instances that the sync did not see (those after them are
    /// new: seen); the last instance moves into each freed slot.
    fn remove_unseen(&mut self, before: usize, materials: &mut MaterialCache, textures: &mut TextureCache) {
        let mut i = before;
        // From the back, so that the instance moved into a freed slot was already looked at.
        while i > 0 {
            i -= 1;
            if self.seen[i / 64] & (1 << (i % 64)) != 0 {
                continue;
            }
            let gone = self.instances.swap_remove(i);
            let placement = self.placements.swap_remove(i);
            self.data.swap_remove(i);
            // The id may already name a new entity (spawned this frame into a reused id).
            if let Some(slot) = self.index_of.get_mut(gone.entity.id() as usize).filter(|s| **s == i as u32 + 1) {
                *slot = 0;
            }
            materials.release(gone.material, textures);
            self.release_batch(placement.batch);
            if let Some(moved) = self.instances.get(i) {
                self.index_of[moved.entity.id() as usize] = i as u32 + 1;
                self.mark_dirty(i);
            }
            self.changed = true;
        }
        if let Some(r) = &self.dirty {
            let len = self.instances.len();
            self.dirty = (r.start < len).then(|| r.start..r.end.min(len));
        }
    }

    /// Writes the dirty slots (all of them when the buffer had to grow).
    fn flush(&mut self, device: &wgpu::Device, queue: &wgpu::Queue) {
        if self.transforms.reserve(device, self.data.len() as u64) {
            self.dirty = (!self.data.is_empty()).then_some(0..self.data.len());
            self.rebind(device);
            // The gather reads the new buffer: the draws are rebuilt, so that it runs.
            self.changed = true;
        }
        if let Some(range) = self.dirty.take() {
            let offset = range.start as u64 * std::mem::size_of::<InstanceData>() as u64;
            queue.write_buffer(&self.transforms.buffer, offset, bytemuck::cast_slice(&self.data[range.clone()]));
            self.stats.transform_writes += range.len() as u64;
        }
    }
}

/// Whether two world matrices are the same bit for bit (a NaN matrix equals itself, so it is not
/// rewritten every frame; -0 and +0 differ, which costs one write).
fn same_matrix(a: &Mat4, b: &Mat4) -> bool {
    bytemuck::bytes_of(a) == bytemuck::bytes_of(b)
}
