//! What poses a mesh beyond its vertices: morph targets (glTF §3.7.2.2: per-vertex position,
//! normal and tangent deltas, added in proportion to the weights) and skin influences (§3.7.3:
//! joints and weights per vertex, any number of four-joint sets), and the CPU posing that the
//! GPU's (`shaders/deform.wgsl`) must equal: morph first, then skin.

use glam::{Mat3, Mat4, Vec3, Vec4};

use super::mesh::{MeshData, Vertex};

/// One morph target's deltas, one per vertex of the mesh.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MorphTarget {
    /// Position deltas.
    pub positions: Vec<[f32; 3]>,
    /// Normal deltas (empty when the target has none).
    pub normals: Vec<[f32; 3]>,
    /// Tangent deltas, xyz (empty when the target has none).
    pub tangents: Vec<[f32; 3]>,
}

/// The joints and weights of each vertex: `sets` groups of four per vertex (`JOINTS_n` /
/// `WEIGHTS_n`), vertex-major. Weights of a vertex sum to 1 (normalised when read).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SkinWeights {
    /// Four-joint groups per vertex.
    pub sets: usize,
    /// Joint indices into the skin's joints, `sets` × 4 per vertex.
    pub joints: Vec<u32>,
    /// The joints' weights, `sets` × 4 per vertex.
    pub weights: Vec<f32>,
    /// How many joints the skin has (every index is below it).
    pub joint_count: usize,
}

/// Everything that deforms one mesh, with what bounds the posed mesh cheaply.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Deformation {
    /// The morph targets (the mesh's `weights` say how much of each).
    pub targets: Vec<MorphTarget>,
    /// The skin's influences, if the mesh is skinned.
    pub skin: Option<SkinWeights>,
    /// Per target, the box of its position deltas (min, max).
    pub target_bounds: Vec<(Vec3, Vec3)>,
    /// Per joint, the box of the bind-pose positions it influences (`None`: it moves none).
    pub joint_bounds: Vec<Option<(Vec3, Vec3)>>,
}

impl Deformation {
    /// A deformation of `mesh` by `targets` and `skin`, with its bounds worked out.
    pub fn new(mesh: &MeshData, targets: Vec<MorphTarget>, skin: Option<SkinWeights>) -> Self {
        let target_bounds = targets
            .iter()
            .map(|t| {
                t.positions
                    .iter()
                    .map(|&d| Vec3::from(d))
                    .fold((Vec3::ZERO, Vec3::ZERO), |(lo, hi), d| (lo.min(d), hi.max(d)))
            })
            .collect();
        let mut joint_bounds = Vec::new();
        if let Some(skin) = &skin {
            joint_bounds = vec![None; skin.joint_count];
            let per_vertex = skin.sets * 4;
            for (v, vertex) in mesh.vertices.iter().enumerate() {
                let p = Vec3::from(vertex.position);
                for k in 0..per_vertex {
                    let (joint, weight) = (skin.joints[v * per_vertex + k], skin.weights[v * per_vertex + k]);
                    if weight > 0.0
                        && let Some(b) = joint_bounds.get_mut(joint as usize)
                    {
                        *b = Some(b.map_or((p, p), |(lo, hi): (Vec3, Vec3)| (lo.min(p), hi.max(p))));
                    }
                }
            }
        }
        Self { targets, skin, target_bounds, joint_bounds }
    }

    /// Whether any target has normal deltas.
    pub fn has_normals(&self) -> bool {
        self.targets.iter().any(|t| !t.normals.is_empty())
    }

    /// Whether any target has tangent deltas.
    pub fn has_tangents(&self) -> bool {
        self.targets.iter().any(|t| !t.tangents.is_empty())
    }

    /// How far the weighted targets can move a vertex, per axis: (most negative, most positive).
    fn morph_reach(&self, weights: &[f32]) -> (Vec3, Vec3) {
        let mut reach = (Vec3::ZERO, Vec3::ZERO);
        for (&(lo, hi), &w) in self.target_bounds.iter().zip(weights) {
            let (a, b) = (lo * w, hi * w);
            reach.0 += a.min(b);
            reach.1 += a.max(b);
        }
        reach
    }

    /// A box around the posed mesh, in the mesh's space: the bind-pose `bounds` grown by the
    /// weighted targets' reach, then, when skinned, the union of each joint's box (grown alike)
    /// moved by its joint matrix. Conservative, and a handful of box transforms per joint.
    pub fn posed_bounds(&self, bounds: (Vec3, Vec3), weights: &[f32], joints: &[Mat4]) -> (Vec3, Vec3) {
        let (down, up) = self.morph_reach(weights);
        if self.skin.is_none() {
            return (bounds.0 + down, bounds.1 + up);
        }
        let mut posed: Option<(Vec3, Vec3)> = None;
        for (b, m) in self.joint_bounds.iter().zip(joints) {
            let Some((lo, hi)) = b else { continue };
            let (lo, hi) = (*lo + down, *hi + up);
            let centre = m.transform_point3((lo + hi) * 0.5);
            let half = (hi - lo) * 0.5;
            let m3 = Mat3::from_mat4(*m);
            let extent = m3.x_axis.abs() * half.x + m3.y_axis.abs() * half.y + m3.z_axis.abs() * half.z;
            let (a, c) = (centre - extent, centre + extent);
            posed = Some(posed.map_or((a, c), |(p, q)| (p.min(a), q.max(c))));
        }
        posed.filter(|(lo, hi)| lo.is_finite() && hi.is_finite()).unwrap_or((bounds.0 + down, bounds.1 + up))
    }
}

/// The posed vertices of `mesh`: each target's deltas added times its weight (positions,
/// normals, tangents), then, when skinned, each vertex moved by the weighted sum of its joints'
/// matrices (`joints`, in the mesh's space), normals by that matrix's cofactor (the inverse
/// transpose up to scale), tangents by the matrix, both renormalised. What `deform.wgsl` does
/// on the GPU.
pub fn pose_vertices(mesh: &MeshData, deformation: &Deformation, weights: &[f32], joints: &[Mat4]) -> Vec<Vertex> {
    let mut out = mesh.vertices.clone();
    for (v, vertex) in out.iter_mut().enumerate() {
        let mut p = Vec3::from(vertex.position);
        let mut n = Vec3::from(vertex.normal);
        let mut t = Vec3::from_slice(&vertex.tangent[..3]);
        for (target, &w) in deformation.targets.iter().zip(weights) {
            if w == 0.0 {
                continue;
            }
            p += Vec3::from(target.positions[v]) * w;
            if let Some(d) = target.normals.get(v) {
                n += Vec3::from(*d) * w;
            }
            if let Some(d) = target.tangents.get(v) {
                t += Vec3::from(*d) * w;
            }
        }
        if let Some(skin) = &deformation.skin {
            let m = skin_matrix(skin, v, joints);
            p = m.transform_point3(p);
            let m3 = Mat3::from_mat4(m);
            n = cofactor(m3) * n;
            t = m3 * t;
        }
        vertex.position = p.to_array();
        vertex.normal = n.normalize_or(Vec3::Z).to_array();
        let t = t.normalize_or_zero();
        vertex.tangent = [t.x, t.y, t.z, vertex.tangent[3]];
    }
    out
}

/// The weighted sum of vertex `v`'s joint matrices (an index past `joints` counts as identity).
pub fn skin_matrix(skin: &SkinWeights, v: usize, joints: &[Mat4]) -> Mat4 {
    let per_vertex = skin.sets * 4;
    let mut m = Mat4::ZERO;
    for k in 0..per_vertex {
        let w = skin.weights[v * per_vertex + k];
        if w != 0.0 {
            m += joints.get(skin.joints[v * per_vertex + k] as usize).copied().unwrap_or(Mat4::IDENTITY) * w;
        }
    }
    m
}

/// The cofactor matrix of `m`: det(m) × inverse transpose, which carries normals for any
/// invertible `m` (its sign flips them back where `m` mirrors).
pub fn cofactor(m: Mat3) -> Mat3 {
    let c = Mat3::from_cols(m.y_axis.cross(m.z_axis), m.z_axis.cross(m.x_axis), m.x_axis.cross(m.y_axis));
    if m.determinant() < 0.0 { c * -1.0 } else { c }
}

/// Joint indices and weights of one vertex, packed for the GPU: indices, then weights (bits).
pub(crate) fn pack_influences(skin: &SkinWeights) -> impl Iterator<Item = [u32; 4]> + '_ {
    skin.joints
        .chunks_exact(4)
        .zip(skin.weights.chunks_exact(4))
        .flat_map(|(j, w)| [[j[0], j[1], j[2], j[3]], [w[0].to_bits(), w[1].to_bits(), w[2].to_bits(), w[3].to_bits()]])
}

/// A target's deltas for vertex `v` as the GPU reads them: position, then normal and tangent
/// where the deformation has them (zero where this target has none).
pub(crate) fn target_rows(target: &MorphTarget, v: usize, normals: bool, tangents: bool) -> impl Iterator<Item = Vec4> {
    let get = |list: &[[f32; 3]]| list.get(v).map_or(Vec4::ZERO, |d| Vec3::from(*d).extend(0.0));
    let mut rows = [Vec4::ZERO; 3];
    let mut n = 0;
    rows[n] = get(&target.positions);
    n += 1;
    if normals {
        rows[n] = get(&target.normals);
        n += 1;
    }
    if tangents {
        rows[n] = get(&target.tangents);
        n += 1;
    }
    rows.into_iter().take(n)
}
