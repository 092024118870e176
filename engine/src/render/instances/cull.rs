//! Culling and batching: the frame's draws from the instance table, for a view.

use glam::{Mat4, Vec3};

use super::{Batch, Draw, InstanceTable, enclose};

impl InstanceTable {
    /// Builds the frame's draws for the view `view_proj` from `eye`: the instances whose bounds
    /// meet the frustum, grouped by batch into the visible-index buffer (opaque batches in
    /// pipeline, material and mesh order), then the blended and transmissive ones back to front
    /// ([`Self::opaque_draws`] is where they begin), and asks for
    /// their gather into the drawn buffer ([`Self::record_gather`]). With `casters`, every
    /// instance (in view or not: it may shadow what is) is gathered once more after them, by
    /// batch, for the shadow pass ([`Self::shadow_draws`]). Reuses the last frame's draws (and
    /// the drawn buffer) when neither the view, the casters' need nor any instance changed.
    pub fn prepare_draws(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        view_proj: Mat4,
        eye: Vec3,
        casters: bool,
    ) {
        if !self.changed && self.last_view == Some(view_proj) && self.last_casters == casters {
            return;
        }
        self.changed = false;
        self.last_view = Some(view_proj);
        self.last_casters = casters;
        self.stats.draw_builds += 1;
        let frustum = Frustum::from_view_proj(view_proj);
        for batch in &mut self.batches {
            batch.count = 0;
            batch.casters = 0;
        }
        self.blended.clear();
        let mut culled = 0;
        self.by_depth.clear();
        let mut bounds: Option<(Vec3, Vec3)> = None;
        let mut visible_bounds: Option<(Vec3, Vec3)> = None;
        for (i, placement) in self.placements.iter_mut().enumerate() {
            placement.in_view = placement.bounds.is_some_and(|b| frustum.intersects(b));
            if let Some(b) = placement.bounds {
                bounds = enclose(bounds, b);
                if placement.in_view {
                    visible_bounds = enclose(visible_bounds, b);
                }
                if casters {
                    self.batches[placement.batch as usize].casters += 1;
                }
            }
            let Some((centre, _)) = placement.bounds.filter(|_| placement.in_view) else {
                culled += placement.bounds.is_some() as u32;
                continue;
            };
            let distance2 = centre.distance_squared(eye);
            if placement.late {
                self.blended.push((distance2, i as u32));
            } else {
                self.batches[placement.batch as usize].count += 1;
                self.by_depth.push((depth_key(distance2), i as u32));
            }
        }
        self.culled = culled;
        self.bounds = bounds;
        self.visible_bounds = visible_bounds;
        // Opaque batches in (pipeline, material, mesh) order, each a range of the visible list.
        let batches = &mut self.batches;
        draw_order(&mut self.order, batches, |b| b.count > 0);
        self.draws.clear();
        let mut first = 0;
        for &b in &self.order {
            let batch = &mut batches[b as usize];
            self.draws.push(Draw {
                key: batch.key.pipeline,
                mesh: batch.key.mesh,
                material: batch.key.material,
                instances: first..first + batch.count,
            });
            batch.first = first;
            first += batch.count;
        }
        // Each visible opaque instance into its batch's range, nearest first, so that the depth
        // test rejects what lies behind before it is shaded; the blended ones after, far first.
        radix_sort(&mut self.by_depth, &mut self.sort_scratch);
        self.blended.sort_unstable_by(|a, b| b.0.total_cmp(&a.0));
        let total = first as usize + self.blended.len();
        self.visible.clear();
        self.visible.resize(total, 0);
        for &(_, i) in &self.by_depth {
            let batch = &mut batches[self.placements[i as usize].batch as usize];
            self.visible[batch.first as usize] = i;
            batch.first += 1;
        }
        self.opaque_draws = self.draws.len();
        self.transmits = false;
        for (n, &(_, i)) in self.blended.iter().enumerate() {
            let at = first + n as u32;
            self.visible[at as usize] = i;
            let key = batches[self.placements[i as usize].batch as usize].key;
            self.transmits |= key.pipeline.transmission;
            self.draws.push(Draw { key: key.pipeline, mesh: key.mesh, material: key.material, instances: at..at + 1 });
        }
        // The casters after them, batch by batch (in the opaque batches' order).
        self.shadow_draws.clear();
        let mut at = total as u32;
        if casters {
            draw_order(&mut self.order, batches, |b| b.casters > 0);
            for &b in &self.order {
                let batch = &mut batches[b as usize];
                self.shadow_draws.push(Draw {
                    key: batch.key.pipeline,
                    mesh: batch.key.mesh,
                    material: batch.key.material,
                    instances: at..at + batch.casters,
                });
                batch.caster_first = at;
                at += batch.casters;
            }
            self.visible.resize(at as usize, 0);
            for (i, placement) in self.placements.iter().enumerate() {
                if placement.bounds.is_some() {
                    let batch = &mut batches[placement.batch as usize];
                    self.visible[batch.caster_first as usize] = i as u32;
                    batch.caster_first += 1;
                }
            }
        }
        let total = at as usize;
        self.drawn = first + self.blended.len() as u32;
        // `|`, not `||`: each buffer must make room, not only the first.
        let grew = self.visible_buffer.reserve(device, total as u64) | self.drawn_buffer.reserve(device, total as u64);
        if grew {
            self.rebind(device);
        }
        if !self.visible.is_empty() {
            queue.write_buffer(&self.visible_buffer.buffer, 0, bytemuck::cast_slice(&self.visible));
            self.gather.request(queue, total as u32);
        }
    }
}

/// The batches that `keep` keeps, into `order`, in (pipeline, material, mesh) order: the order
/// draws bind the least in.
fn draw_order(order: &mut Vec<u32>, batches: &[Batch], keep: impl Fn(&Batch) -> bool) {
    order.clear();
    order.extend((0..batches.len() as u32).filter(|&b| keep(&batches[b as usize])));
    order.sort_unstable_by_key(|&b| {
        let k = batches[b as usize].key;
        (k.pipeline, k.material, k.mesh.index, k.mesh.generation)
    });
}

/// A 16-bit key that orders squared distances: the top bits of the (non-negative) float, whose
/// bit patterns sort as integers do (exponent, then 7 bits of mantissa: 1% steps).
fn depth_key(distance2: f32) -> u16 {
    (distance2.max(0.0).to_bits() >> 15).min(u16::MAX as u32) as u16
}

/// Sorts `items` by key, stably, in two passes of 8 bits (linear time: at 100,000 instances a
/// comparison sort would cost more than the rest of the frame's CPU work).
fn radix_sort(items: &mut Vec<(u16, u32)>, scratch: &mut Vec<(u16, u32)>) {
    for shift in [0, 8] {
        let mut counts = [0usize; 257];
        for &(key, _) in items.iter() {
            counts[((key >> shift) & 0xff) as usize + 1] += 1;
        }
        for b in 1..257 {
            counts[b] += counts[b - 1];
        }
        scratch.clear();
        scratch.resize(items.len(), (0, 0));
        for &item in items.iter() {
            let b = ((item.0 >> shift) & 0xff) as usize;
            scratch[counts[b]] = item;
            counts[b] += 1;
        }
        std::mem::swap(items, scratch);
    }
}

/// The planes of a view frustum, each (n, d) with n·p + d ≥ 0 inside: left, right, bottom, top
/// and near (the far plane is left out: projections may have none), from the rows of the
/// view-projection matrix (Gribb and Hartmann 2001, for clip z in [0, w] as wgpu has it).
pub(crate) struct Frustum {
    planes: [glam::Vec4; 5],
}

impl Frustum {
    pub fn from_view_proj(m: Mat4) -> Self {
        let (r0, r1, r2, r3) = (m.row(0), m.row(1), m.row(2), m.row(3));
        Self { planes: [r3 + r0, r3 - r0, r3 + r1, r3 - r1, r2] }
    }

    /// False when the world box (centre, half-extents) lies wholly outside one plane (it may
    /// still be invisible when it is not: the test is conservative).
    pub fn intersects(&self, (centre, extent): (Vec3, Vec3)) -> bool {
        if !(centre.is_finite() && extent.is_finite()) {
            return true;
        }
        self.planes.iter().all(|p| {
            let n = p.truncate();
            n.dot(centre) + p.w + n.abs().dot(extent) >= 0.0
        })
    }
}
