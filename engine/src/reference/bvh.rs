//! A bounding-volume hierarchy over the scene's triangles: binned surface-area-heuristic build
//! (Wald 2007, "On fast Construction of SAH-based Bounding Volume Hierarchies") of a binary
//! tree, collapsed into a 4-wide one whose nodes keep their children's boxes side by side (Wald,
//! Benthin, Boulos 2008, "Getting Rid of Packets", the QBVH layout), so that one ray meets four
//! boxes in the same few vector instructions; traversed nearest child first; triangles are
//! intersected with Möller and Trumbore (1997).

use glam::Vec3;

const BINS: usize = 12;
const LEAF_SIZE: usize = 4;
const MAX_DEPTH: usize = 60;

#[derive(Clone, Copy, Debug)]
struct Node {
    min: Vec3,
    max: Vec3,
    /// Leaf: the first triangle; inner node: the second child (the first follows this node).
    index: u32,
    /// Triangles in a leaf; 0 for an inner node.
    count: u32,
}

/// A 4-wide node: its children's boxes as lanes, and what each child is.
#[derive(Clone, Copy, Debug)]
struct Node4 {
    min: [[f32; 4]; 3],
    max: [[f32; 4]; 3],
    /// Per child: an inner node's index, or a leaf's first triangle.
    index: [u32; 4],
    /// Per child: triangles in a leaf, 0 for an inner node, [`EMPTY`] for no child.
    count: [u32; 4],
}

const EMPTY: u32 = u32::MAX;

impl Node4 {
    fn empty() -> Self {
        Self { min: [[0.0; 4]; 3], max: [[0.0; 4]; 3], index: [0; 4], count: [EMPTY; 4] }
    }

    /// The entry distances of the ray into the four boxes within (t_min, t_max), or infinity
    /// where it misses one.
    #[inline]
    fn slabs(&self, origin: Vec3, inv: Vec3, t_min: f32, t_max: f32) -> [f32; 4] {
        let (o, d) = (origin.to_array(), inv.to_array());
        let mut near = [t_min; 4];
        let mut far = [t_max; 4];
        for axis in 0..3 {
            for lane in 0..4 {
                let t0 = (self.min[axis][lane] - o[axis]) * d[axis];
                let t1 = (self.max[axis][lane] - o[axis]) * d[axis];
                // NaN (0 * inf) reads as "no constraint" through min/max's NaN handling.
                near[lane] = near[lane].max(t0.min(t1));
                far[lane] = far[lane].min(t0.max(t1));
            }
        }
        let mut out = [f32::INFINITY; 4];
        for lane in 0..4 {
            if near[lane] <= far[lane] {
                out[lane] = near[lane];
            }
        }
        out
    }
}

/// A ray's hit on a triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    /// The triangle's index in the list the hierarchy was built from.
    pub triangle: u32,
    /// Ray parameter of the hit: distance along the ray in units of its direction's length.
    pub t: f32,
    /// Barycentric coordinates of vertices 1 and 2 (vertex 0 has 1 - u - v).
    pub u: f32,
    /// Barycentric coordinate of vertex 2 (`u` is that of vertex 1).
    pub v: f32,
    /// The ray meets the counter-clockwise (front) side.
    pub front: bool,
}

/// The hierarchy and its triangles' corners, in its own order.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    /// The binary tree, while building.
    nodes: Vec<Node>,
    /// The 4-wide tree traversed; node 0 is the root.
    wide: Vec<Node4>,
    /// Levels of the 4-wide tree (its traversal stack holds at most 3 per level, plus one).
    depth: usize,
    /// Corner 0 and the edges to corners 1 and 2, per triangle in leaf order.
    corners: Vec<[Vec3; 3]>,
    /// Index in the original list of each triangle in leaf order.
    order: Vec<u32>,
}

struct Build {
    centroid: Vec3,
    min: Vec3,
    max: Vec3,
}

fn area(min: Vec3, max: Vec3) -> f32 {
    let d = (max - min).max(Vec3::ZERO);
    2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
}

/// A ray segment: the points `origin + t * direction` for `t` in (`t_min`, `t_max`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Where the ray starts.
    pub origin: Vec3,
    /// Its direction (not necessarily unit length: `t` is in its units).
    pub direction: Vec3,
    /// Hits at or before this `t` are not hits.
    pub t_min: f32,
    /// Hits at or past this `t` are not hits.
    pub t_max: f32,
}

impl Ray {
    /// The ray from `origin` along `direction` for `t` in (`t_min`, `t_max`).
    pub fn new(origin: Vec3, direction: Vec3, t_min: f32, t_max: f32) -> Self {
        Self { origin, direction, t_min, t_max }
    }
}

impl Bvh {
    /// Builds the hierarchy over `triangles` (three corners each). Degenerate and non-finite
    /// triangles are left out.
    pub fn build(triangles: &[[Vec3; 3]]) -> Self {
        let mut items: Vec<u32> = (0..triangles.len() as u32)
            .filter(|&i| {
                let [a, b, c] = triangles[i as usize];
                a.is_finite() && b.is_finite() && c.is_finite() && (b - a).cross(c - a).length_squared() > 0.0
            })
            .collect();
        let info: Vec<Build> = triangles
            .iter()
            .map(|&[a, b, c]| {
                let (min, max) = (a.min(b).min(c), a.max(b).max(c));
                Build { centroid: (min + max) * 0.5, min, max }
            })
            .collect();
        let mut bvh = Self { nodes: Vec::with_capacity(items.len() * 2 / LEAF_SIZE + 1), ..Self::default() };
        if !items.is_empty() {
            let n = items.len();
            bvh.split(&info, &mut items, 0, n, 0);
        }
        bvh.corners = items
            .iter()
            .map(|&i| {
                let [a, b, c] = triangles[i as usize];
                [a, b - a, c - a]
            })
            .collect();
        bvh.order = items;
        if !bvh.nodes.is_empty() {
            bvh.wide.push(Node4::empty());
            bvh.collapse(0, 0, 1);
        }
        bvh.nodes = Vec::new();
        bvh
    }

    /// Fills 4-wide node `wide` from binary node `node`'s descendants: its children, then the
    /// inner one of largest surface area opened in their place, up to four.
    fn collapse(&mut self, node: usize, wide: usize, level: usize) {
        self.depth = self.depth.max(level);
        let mut children: Vec<usize> =
            if self.nodes[node].count > 0 { vec![node] } else { vec![node + 1, self.nodes[node].index as usize] };
        while children.len() < 4 {
            let open = children
                .iter()
                .enumerate()
                .filter(|(_, c)| self.nodes[**c].count == 0)
                .max_by(|(_, a), (_, b)| {
                    let (a, b) = (&self.nodes[**a], &self.nodes[**b]);
                    area(a.min, a.max).total_cmp(&area(b.min, b.max))
                })
                .map(|(i, _)| i);
            let Some(i) = open else { break };
            let c = children.swap_remove(i);
            children.push(c + 1);
            children.push(self.nodes[c].index as usize);
        }
        for (lane, &c) in children.iter().enumerate() {
            let child = self.nodes[c];
            for axis in 0..3 {
                self.wide[wide].min[axis][lane] = child.min[axis];
                self.wide[wide].max[axis][lane] = child.max[axis];
            }
            if child.count > 0 {
                self.wide[wide].index[lane] = child.index;
                self.wide[wide].count[lane] = child.count;
            } else {
                let next = self.wide.len();
                self.wide.push(Node4::empty());
                self.wide[wide].index[lane] = next as u32;
                self.wide[wide].count[lane] = 0;
                self.collapse(c, next, level + 1);
            }
        }
    }

    /// Number of triangles in the hierarchy.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    /// True when the hierarchy holds no triangle.
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    fn split(&mut self, info: &[Build], items: &mut [u32], start: usize, end: usize, depth: usize) {
        let span = &mut items[start..end];
        let (mut min, mut max) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
        let (mut cmin, mut cmax) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
        for &i in span.iter() {
            let b = &info[i as usize];
            min = min.min(b.min);
            max = max.max(b.max);
            cmin = cmin.min(b.centroid);
            cmax = cmax.max(b.centroid);
        }
        let node = self.nodes.len();
        self.nodes.push(Node { min, max, index: start as u32, count: (end - start) as u32 });
        let extent = cmax - cmin;
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        if span.len() <= LEAF_SIZE || depth >= MAX_DEPTH || extent[axis] <= 0.0 {
            return;
        }
        // Binned SAH along the widest centroid axis.
        let scale = BINS as f32 / extent[axis];
        let bin_of = |c: Vec3| (((c[axis] - cmin[axis]) * scale) as usize).min(BINS - 1);
        let mut counts = [0usize; BINS];
        let mut bounds = [(Vec3::INFINITY, Vec3::NEG_INFINITY); BINS];
        for &i in span.iter() {
            let b = &info[i as usize];
            let k = bin_of(b.centroid);
            counts[k] += 1;
            bounds[k] = (bounds[k].0.min(b.min), bounds[k].1.max(b.max));
        }
        let mut right_cost = [0.0f32; BINS];
        let (mut acc, mut n) = ((Vec3::INFINITY, Vec3::NEG_INFINITY), 0usize);
        for k in (1..BINS).rev() {
            acc = (acc.0.min(bounds[k].0), acc.1.max(bounds[k].1));
            n += counts[k];
            right_cost[k] = if n > 0 { area(acc.0, acc.1) * n as f32 } else { 0.0 };
        }
        let (mut best, mut best_cost) = (0usize, f32::INFINITY);
        let (mut acc, mut n) = ((Vec3::INFINITY, Vec3::NEG_INFINITY), 0usize);
        for k in 0..BINS - 1 {
            acc = (acc.0.min(bounds[k].0), acc.1.max(bounds[k].1));
            n += counts[k];
            if n == 0 || n == span.len() {
                continue;
            }
            let cost = area(acc.0, acc.1) * n as f32 + right_cost[k + 1];
            if cost < best_cost {
                best_cost = cost;
                best = k;
            }
        }
        let leaf_cost = area(min, max) * span.len() as f32;
        if !best_cost.is_finite() || (best_cost >= leaf_cost && span.len() <= 2 * LEAF_SIZE) {
            return;
        }
        let mut mid = 0;
        for j in 0..span.len() {
            if bin_of(info[span[j] as usize].centroid) <= best {
                span.swap(j, mid);
                mid += 1;
            }
        }
        if mid == 0 || mid == span.len() {
            return;
        }
        self.nodes[node].count = 0;
        self.split(info, items, start, start + mid, depth + 1);
        self.nodes[node].index = self.nodes.len() as u32;
        self.split(info, items, start + mid, end, depth + 1);
    }

    /// The nearest hit along `ray` on a triangle `accept` agrees to (called with each candidate
    /// closer than the best so far), or with `any` the first accepted hit found.
    pub fn intersect<F>(&self, ray: &Ray, any: bool, accept: &mut F) -> Option<TriangleHit>
    where
        F: FnMut(&TriangleHit) -> bool + ?Sized,
    {
        // A stack no larger than the tree needs: it is cleared for every ray.
        if self.depth <= 16 {
            self.traverse::<{ 3 * 16 + 1 }, F>(ray, any, accept)
        } else {
            self.traverse::<{ 3 * (MAX_DEPTH + 1) + 1 }, F>(ray, any, accept)
        }
    }

    fn traverse<const STACK: usize, F>(&self, ray: &Ray, any: bool, accept: &mut F) -> Option<TriangleHit>
    where
        F: FnMut(&TriangleHit) -> bool + ?Sized,
    {
        let Ray { origin, direction, t_min, t_max } = *ray;
        if self.wide.is_empty() {
            return None;
        }
        let inv = direction.recip();
        let mut best: Option<TriangleHit> = None;
        let mut t_far = t_max;
        // Nodes still to visit with the distance at which the ray enters their box, so that a
        // node farther than the best hit found since it was pushed is dropped without a test.
        let mut stack = [(0u32, 0f32); STACK];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let (index, entry) = stack[top];
            if entry > t_far {
                continue;
            }
            let node = &self.wide[index as usize];
            let near = node.slabs(origin, inv, t_min, t_far);
            // Inner children to push, nearest last (to be visited first).
            let mut inner = [(0u32, 0f32); 4];
            let mut n_inner = 0;
            for (lane, &entry) in near.iter().enumerate() {
                let count = node.count[lane];
                // Infinite: missed, which an infinite t_far would let through.
                if count == EMPTY || entry == f32::INFINITY || entry > t_far {
                    continue;
                }
                if count == 0 {
                    let mut k = n_inner;
                    while k > 0 && inner[k - 1].1 < entry {
                        inner[k] = inner[k - 1];
                        k -= 1;
                    }
                    inner[k] = (node.index[lane], entry);
                    n_inner += 1;
                    continue;
                }
                let first = node.index[lane];
                for k in first..first + count {
                    let Some(mut hit) = triangle(&self.corners[k as usize], origin, direction, t_min, t_far) else {
                        continue;
                    };
                    hit.triangle = self.order[k as usize];
                    if accept(&hit) {
                        t_far = hit.t;
                        best = Some(hit);
                        if any {
                            return best;
                        }
                    }
                }
            }
            for &child in &inner[..n_inner] {
                stack[top] = child;
                top += 1;
            }
        }
        best
    }
}

/// Where the ray from `origin` along `direction` meets triangle `corners` within (`t_min`,
/// `t_max`) (Möller and Trumbore 1997); its `triangle` index is 0.
pub fn ray_triangle(
    origin: Vec3,
    direction: Vec3,
    [a, b, c]: [Vec3; 3],
    t_min: f32,
    t_max: f32,
) -> Option<TriangleHit> {
    triangle(&[a, b - a, c - a], origin, direction, t_min, t_max)
}

fn triangle(corners: &[Vec3; 3], origin: Vec3, direction: Vec3, t_min: f32, t_max: f32) -> Option<TriangleHit> {
    let [a, e1, e2] = *corners;
    let p = direction.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-12 {
        return None;
    }
    let inv_det = 1.0 / det;
    let s = origin - a;
    let u = s.dot(p) * inv_det;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = direction.dot(q) * inv_det;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv_det;
    (t > t_min && t < t_max).then_some(TriangleHit { triangle: 0, t, u, v, front: det > 0.0 })
}
