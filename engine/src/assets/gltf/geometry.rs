//! Primitives to triangle meshes: attributes read through the checked accessors, topologies
//! triangulated, indices checked, missing normals generated flat and missing tangents with
//! MikkTSpace (per face where it cannot run safely).

use std::collections::HashSet;
use std::path::Path;

use glam::Vec3;
use gltf::json;
use gltf::json::validation::Checked;

use super::accessor::Document;
use super::file::Ctx;
use super::{GltfError, MaterialDesc, PrimitiveData};
use crate::assets::deform::{Deformation, MorphTarget, SkinWeights};
use crate::assets::mesh::{MeshData, Vertex};

/// Converts the primitive's topology to a triangle list.
pub(super) fn triangulate(
    ctx: &Ctx,
    loc: &str,
    mode: json::mesh::Mode,
    indices: Vec<u32>,
) -> Result<Vec<u32>, GltfError> {
    use json::mesh::Mode;
    match mode {
        Mode::Triangles => {
            if !indices.len().is_multiple_of(3) {
                return Err(ctx.err(loc, format!("{} indices is not a multiple of 3", indices.len())));
            }
            Ok(indices)
        }
        Mode::TriangleStrip => Ok((2..indices.len())
            .flat_map(|i| {
                if i % 2 == 0 {
                    [indices[i - 2], indices[i - 1], indices[i]]
                } else {
                    [indices[i - 1], indices[i - 2], indices[i]]
                }
            })
            .collect()),
        Mode::TriangleFan => Ok((2..indices.len()).flat_map(|i| [indices[0], indices[i - 1], indices[i]]).collect()),
        _ => unreachable!("callers skip non-triangle modes"),
    }
}

/// An unwelded mesh (three vertices per triangle) seen by MikkTSpace through `faces`, the
/// triangles it may process.
pub(super) struct MikkGeometry<'a> {
    pub(super) vertices: &'a mut [Vertex],
    pub(super) faces: &'a [usize],
}

impl bevy_mikktspace::Geometry for MikkGeometry<'_> {
    fn num_faces(&self) -> usize {
        self.faces.len()
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.vertices[self.faces[face] * 3 + vert].position
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.vertices[self.faces[face] * 3 + vert].normal
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.vertices[self.faces[face] * 3 + vert].uv0
    }
    fn set_tangent(&mut self, tangent: Option<bevy_mikktspace::TangentSpace>, face: usize, vert: usize) {
        if let Some(t) = tangent {
            // MikkTSpace's bitangent follows +V; glTF's V runs down the image while normal maps
            // store +Y up, so the handedness flips (as in Bevy and the glTF Sample Viewer).
            let [x, y, z, w] = t.tangent_encoded();
            self.vertices[self.faces[face] * 3 + vert].tangent = [x, y, z, -w];
        }
    }
}

/// Whether every triangle corner already has its own vertex (indices are exactly 0..n).
pub(super) fn is_unwelded(mesh: &MeshData) -> bool {
    mesh.indices.len() == mesh.vertices.len() && mesh.indices.iter().enumerate().all(|(i, &v)| v as usize == i)
}

/// Largest number of triangle corners MikkTSpace may see at one position: its vertex grouping
/// recurses once per corner and compares corners pairwise, so crafted files could otherwise
/// overflow the stack or take hours.
pub(super) const MAX_CORNERS_PER_POSITION: usize = 512;
/// Most triangles handed to MikkTSpace; beyond it tangents are per face.
pub(super) const MAX_MIKKTSPACE_FACES: usize = 4 << 20;

/// Per-face tangents from each triangle's UV derivatives (glTF handedness: the bitangent follows
/// decreasing V), for triangles MikkTSpace did not process.
pub(super) fn face_tangent(v: &[Vertex]) -> Option<[f32; 4]> {
    let p = [0, 1, 2].map(|k| Vec3::from(v[k].position));
    let uv = [0, 1, 2].map(|k| glam::Vec2::from(v[k].uv0));
    let (e1, e2, d1, d2) = (p[1] - p[0], p[2] - p[0], uv[1] - uv[0], uv[2] - uv[0]);
    let det = d1.x * d2.y - d2.x * d1.y;
    if !det.is_finite() || det.abs() < 1e-20 {
        return None;
    }
    let dp_du = (e1 * d2.y - e2 * d1.y) / det;
    let dp_dv = (e2 * d1.x - e1 * d2.x) / det;
    let n = Vec3::from(v[0].normal);
    let t = (dp_du - n * n.dot(dp_du)).try_normalize()?;
    let w = if n.cross(t).dot(-dp_dv) >= 0.0 { 1.0 } else { -1.0 };
    Some([t.x, t.y, t.z, w])
}

/// Tangents for an unwelded mesh: MikkTSpace (Mikkelsen 2008, as the glTF spec asks) on its
/// well-formed triangles, per-face tangents where MikkTSpace cannot or must not run, and any
/// frame around the normal for corners with degenerate UVs.
pub(super) fn generate_tangents(mesh: &mut MeshData, file: &Path, loc: &str) {
    let triangles = mesh.vertices.len() / 3;
    let faces: Vec<usize> = (0..triangles)
        .filter(|&f| {
            let v = &mesh.vertices[f * 3..f * 3 + 3];
            let p = [0, 1, 2].map(|k| Vec3::from(v[k].position));
            (p[1] - p[0]).cross(p[2] - p[0]).length_squared() > 0.0 && face_tangent(v).is_some()
        })
        .collect();
    let mut corners: std::collections::HashMap<[u32; 3], usize> = std::collections::HashMap::new();
    let mut crowded = faces.len() > MAX_MIKKTSPACE_FACES;
    for &f in faces.iter().take(MAX_MIKKTSPACE_FACES) {
        for v in &mesh.vertices[f * 3..f * 3 + 3] {
            let count = corners.entry(v.position.map(f32::to_bits)).or_insert(0);
            *count += 1;
            crowded |= *count > MAX_CORNERS_PER_POSITION;
        }
    }
    if crowded {
        log::warn!(
            "{}: {loc}: too many triangles or corners per vertex for MikkTSpace; using per-face tangents",
            file.display()
        );
    } else if let Err(e) =
        bevy_mikktspace::generate_tangents(&mut MikkGeometry { vertices: &mut mesh.vertices, faces: &faces })
    {
        log::warn!("{}: {loc}: MikkTSpace could not generate tangents ({e:?})", file.display());
        crowded = true;
    }
    let processed: HashSet<usize> = if crowded { HashSet::new() } else { faces.into_iter().collect() };
    for f in 0..triangles {
        let tri = &mut mesh.vertices[f * 3..f * 3 + 3];
        if !processed.contains(&f)
            && let Some(t) = face_tangent(tri)
        {
            tri.iter_mut().for_each(|v| v.tangent = t);
        }
        for v in tri {
            if Vec3::from_slice(&v.tangent[..3]).length_squared() < 1e-12 {
                v.tangent = Vec3::from(v.normal).any_orthonormal_vector().extend(1.0).to_array();
            }
        }
    }
}

/// Expands an indexed mesh to one vertex per triangle corner.
pub(super) fn unweld(mesh: &MeshData) -> MeshData {
    let vertices: Vec<Vertex> = mesh.indices.iter().map(|&i| mesh.vertices[i as usize]).collect();
    let indices = (0..vertices.len() as u32).collect();
    MeshData { vertices, indices }
}

pub(super) fn primitive_data(
    doc: &Document,
    mesh_index: usize,
    prim_index: usize,
    prim: &json::mesh::Primitive,
    materials: &[MaterialDesc],
) -> Result<Option<PrimitiveData>, GltfError> {
    use json::accessor::Type;
    use json::mesh::Semantic;
    let ctx = &doc.ctx;
    let loc = format!("meshes[{mesh_index}].primitives[{prim_index}]");
    let Checked::Valid(mode) = prim.mode else { return Err(ctx.err(&loc, "invalid mode")) };
    if !matches!(mode, json::mesh::Mode::Triangles | json::mesh::Mode::TriangleStrip | json::mesh::Mode::TriangleFan) {
        log::warn!("{}: {loc}: mode {mode:?} is not drawn (only triangles)", ctx.file.display());
        return Ok(None);
    }
    let attribute = |semantic: Semantic| prim.attributes.get(&Checked::Valid(semantic)).map(|a| a.value());
    let position_index = attribute(Semantic::Positions).ok_or_else(|| ctx.err(&loc, "no POSITION attribute"))?;
    let attr_loc = |name: &str| format!("{loc}.attributes.{name}");
    let (positions, _) = doc.read_floats(position_index, &attr_loc("POSITION"), &[Type::Vec3])?;
    let n = positions.len() / 3;
    if let Some(bad) = positions.iter().position(|v| !v.is_finite()) {
        return Err(ctx.err(attr_loc("POSITION"), format!("vertex {} has a non-finite position", bad / 3)));
    }
    let read_matching =
        |semantic: Semantic, name: &str, types: &[Type]| -> Result<Option<(Vec<f32>, usize)>, GltfError> {
            let Some(index) = attribute(semantic) else { return Ok(None) };
            per_vertex(doc, index, &attr_loc(name), types, n).map(Some)
        };
    let normals = read_matching(Semantic::Normals, "NORMAL", &[Type::Vec3])?;
    let tangents = read_matching(Semantic::Tangents, "TANGENT", &[Type::Vec4])?;
    let uv0 = read_matching(Semantic::TexCoords(0), "TEXCOORD_0", &[Type::Vec2])?;
    let uv1 = read_matching(Semantic::TexCoords(1), "TEXCOORD_1", &[Type::Vec2])?;
    let colors = read_matching(Semantic::Colors(0), "COLOR_0", &[Type::Vec3, Type::Vec4])?;
    let skin = read_influences(doc, &loc, prim, n)?;
    let targets = read_targets(doc, &loc, prim, n)?;

    let indices = match prim.indices {
        Some(i) => {
            let indices = doc.read_indices(i.value(), &format!("{loc}.indices"))?;
            if let Some(bad) = indices.iter().find(|&&i| i as usize >= n) {
                return Err(ctx.err(format!("{loc}.indices"), format!("index {bad} is past the {n} vertices")));
            }
            indices
        }
        None => (0..n as u32).collect(),
    };
    if mode != json::mesh::Mode::Triangles {
        doc.spend(&loc, indices.len().saturating_mul(12))?;
    }
    let indices = triangulate(ctx, &format!("{loc}.indices"), mode, indices)?;
    if indices.is_empty() {
        log::warn!("{}: {loc}: no triangles", ctx.file.display());
        return Ok(None);
    }
    // The triangle list before any unwelding: what maps unwelded vertices back to the file's
    // (for the per-vertex skin influences and morph deltas).
    let file_indices = (skin.is_some() || !targets.is_empty()).then(|| indices.clone());

    let finite = |v: f32| if v.is_finite() { v } else { 0.0 };
    doc.spend(&loc, n.saturating_mul(std::mem::size_of::<Vertex>()))?;
    let mut vertices: Vec<Vertex> = (0..n)
        .map(|i| {
            let p = Vec3::new(positions[i * 3], positions[i * 3 + 1], positions[i * 3 + 2]);
            let mut v = Vertex::new(p, Vec3::Z, [0.0; 2]);
            if let Some((ns, _)) = &normals {
                let normal = Vec3::new(finite(ns[i * 3]), finite(ns[i * 3 + 1]), finite(ns[i * 3 + 2]));
                v.normal = normal.normalize_or(Vec3::Z).to_array();
            }
            if let Some((ts, _)) = &tangents {
                let w = if ts[i * 4 + 3] < 0.0 { -1.0 } else { 1.0 };
                v.tangent = [finite(ts[i * 4]), finite(ts[i * 4 + 1]), finite(ts[i * 4 + 2]), w];
            }
            if let Some((uv, _)) = &uv0 {
                v.uv0 = [finite(uv[i * 2]), finite(uv[i * 2 + 1])];
                v.uv1 = v.uv0;
            }
            if let Some((uv, _)) = &uv1 {
                v.uv1 = [finite(uv[i * 2]), finite(uv[i * 2 + 1])];
            }
            if let Some((c, comps)) = &colors {
                let a = if *comps == 4 { c[i * 4 + 3] } else { 1.0 };
                v.color = [finite(c[i * comps]), finite(c[i * comps + 1]), finite(c[i * comps + 2]), finite(a)];
            }
            v
        })
        .collect();

    let mut mesh = MeshData { vertices: std::mem::take(&mut vertices), indices };
    if normals.is_none() {
        // Flat normals: one vertex per corner, each face's geometric normal.
        doc.spend(&loc, mesh.indices.len().saturating_mul(std::mem::size_of::<Vertex>()))?;
        mesh = unweld(&mesh);
        for tri in mesh.vertices.chunks_exact_mut(3) {
            let [a, b, c] = [0, 1, 2].map(|k| Vec3::from(tri[k].position));
            let normal = (b - a).cross(c - a).normalize_or(Vec3::Z).to_array();
            for v in tri {
                v.normal = normal;
            }
        }
    }
    let material = match prim.material {
        Some(m) if m.value() < materials.len() => Some(m.value()),
        Some(m) => return Err(ctx.err(format!("{loc}.material"), format!("material {} does not exist", m.value()))),
        None => None,
    };
    // The base's normal map or the clear coat's (slots 2 and 9), or anisotropy, needs a tangent
    // frame.
    let needs_tangents = material.is_some_and(|m| {
        let desc = &materials[m];
        desc.textures[2].is_some() || desc.textures[9].is_some() || desc.material.has_anisotropy()
    });
    if tangents.is_none() && needs_tangents {
        if !is_unwelded(&mesh) {
            doc.spend(&loc, mesh.indices.len().saturating_mul(std::mem::size_of::<Vertex>()))?;
            mesh = unweld(&mesh);
        }
        generate_tangents(&mut mesh, ctx.file, &loc);
    }
    let bounds = mesh.bounds().unwrap_or((Vec3::ZERO, Vec3::ZERO));
    let deformation = file_indices.map(|file_indices| {
        // Unwelded: vertex i is the file's vertex file_indices[i].
        let map: Option<&[u32]> = (mesh.vertices.len() != n).then_some(&file_indices[..]);
        let (skin, targets) = match map {
            Some(map) => {
                (skin.map(|s| remap_influences(s, map)), targets.into_iter().map(|t| remap_target(t, map)).collect())
            }
            None => (skin, targets),
        };
        Deformation::new(&mesh, targets, skin)
    });
    let weights = match &deformation {
        Some(d) if !d.targets.is_empty() => mesh_weights(doc, mesh_index, d.targets.len()),
        _ => Vec::new(),
    };
    let variants =
        super::variants::primitive_variants(doc, &loc, prim, (super::variants::variant_count(doc), materials.len()))?;
    Ok(Some(PrimitiveData { mesh, material, bounds, deformation, weights, variants }))
}

/// The mesh's default morph weights (`mesh.weights`), one per target (zeros where it has none,
/// or a warning and zeros where its length is not the target count).
fn mesh_weights(doc: &Document, mesh_index: usize, targets: usize) -> Vec<f32> {
    let weights = doc.root.meshes.get(mesh_index).and_then(|m| m.weights.as_ref());
    match weights {
        Some(w) if w.len() == targets => w.iter().map(|v| if v.is_finite() { *v } else { 0.0 }).collect(),
        Some(w) => {
            log::warn!(
                "{}: meshes[{mesh_index}].weights has {} values for {targets} morph targets; using zeros",
                doc.ctx.file.display(),
                w.len()
            );
            vec![0.0; targets]
        }
        None => vec![0.0; targets],
    }
}

/// Accessor `index` read as one value per vertex of the primitive's `n` (an error naming
/// `location` for any other count): its floats and components per value.
fn per_vertex(
    doc: &Document,
    index: usize,
    location: &str,
    types: &[json::accessor::Type],
    n: usize,
) -> Result<(Vec<f32>, usize), GltfError> {
    let (values, comps) = doc.read_floats(index, location, types)?;
    if values.len() / comps != n {
        return Err(doc.ctx.err(location, format!("{} elements but POSITION has {n}", values.len() / comps)));
    }
    Ok((values, comps))
}

/// Most four-joint influence sets a vertex may have (`JOINTS_0`..`JOINTS_7`: 32 joints).
pub(super) const MAX_INFLUENCE_SETS: usize = 8;

/// `JOINTS_n` and `WEIGHTS_n`, n = 0, 1, ... while both are present, every vertex's weights
/// normalised to sum to 1 (a vertex with no weight follows joint 0).
fn read_influences(
    doc: &Document,
    loc: &str,
    prim: &json::mesh::Primitive,
    n: usize,
) -> Result<Option<SkinWeights>, GltfError> {
    use json::accessor::Type;
    use json::mesh::Semantic;
    let ctx = &doc.ctx;
    let attribute = |semantic: Semantic| prim.attributes.get(&Checked::Valid(semantic)).map(|a| a.value());
    let mut sets = Vec::new();
    for set in 0..=MAX_INFLUENCE_SETS as u32 {
        let (joints, weights) = (attribute(Semantic::Joints(set)), attribute(Semantic::Weights(set)));
        let (Some(joints), Some(weights)) = (joints, weights) else {
            if joints.is_some() != weights.is_some() {
                return Err(ctx.err(loc, format!("JOINTS_{set} and WEIGHTS_{set} must come together")));
            }
            break;
        };
        if set as usize == MAX_INFLUENCE_SETS {
            log::warn!("{}: {loc}: influences past JOINTS_{} are ignored", ctx.file.display(), MAX_INFLUENCE_SETS - 1);
            break;
        }
        let read = |index: usize, name: String| -> Result<Vec<f32>, GltfError> {
            Ok(per_vertex(doc, index, &format!("{loc}.attributes.{name}"), &[Type::Vec4], n)?.0)
        };
        sets.push((read(joints, format!("JOINTS_{set}"))?, read(weights, format!("WEIGHTS_{set}"))?));
    }
    if sets.is_empty() {
        return Ok(None);
    }
    let per_vertex = sets.len() * 4;
    doc.spend(loc, n.saturating_mul(per_vertex * 8))?;
    let mut skin = SkinWeights {
        sets: sets.len(),
        joints: vec![0; n * per_vertex],
        weights: vec![0.0; n * per_vertex],
        joint_count: 0,
    };
    let mut highest = 0u32;
    for v in 0..n {
        let mut total = 0.0;
        for (s, (joints, weights)) in sets.iter().enumerate() {
            for k in 0..4 {
                let j = joints[v * 4 + k];
                if !(j.is_finite() && j >= 0.0 && j < u32::MAX as f32) {
                    return Err(ctx.err(format!("{loc}.attributes.JOINTS_{s}"), format!("vertex {v} has joint {j}")));
                }
                let w = weights[v * 4 + k];
                let w = if w.is_finite() && w > 0.0 { w } else { 0.0 };
                skin.joints[v * per_vertex + s * 4 + k] = j as u32;
                skin.weights[v * per_vertex + s * 4 + k] = w;
                total += w;
                if w > 0.0 {
                    highest = highest.max(j as u32);
                }
            }
        }
        let vertex = &mut skin.weights[v * per_vertex..(v + 1) * per_vertex];
        if total > 0.0 {
            vertex.iter_mut().for_each(|w| *w /= total);
        } else {
            vertex[0] = 1.0;
            skin.joints[v * per_vertex] = 0;
        }
    }
    skin.joint_count = highest as usize + 1;
    Ok(Some(skin))
}

/// The primitive's morph targets: POSITION, NORMAL and TANGENT deltas (each optional), one per
/// vertex.
fn read_targets(
    doc: &Document,
    loc: &str,
    prim: &json::mesh::Primitive,
    n: usize,
) -> Result<Vec<MorphTarget>, GltfError> {
    use json::accessor::Type;
    let mut targets = Vec::new();
    for (t, target) in prim.targets.iter().flatten().enumerate() {
        let read = |index: Option<json::Index<json::Accessor>>, name: &str| -> Result<Vec<[f32; 3]>, GltfError> {
            let Some(index) = index else { return Ok(Vec::new()) };
            let (values, _) = per_vertex(doc, index.value(), &format!("{loc}.targets[{t}].{name}"), &[Type::Vec3], n)?;
            Ok(values
                .chunks_exact(3)
                .map(|d| [d[0], d[1], d[2]].map(|c| if c.is_finite() { c } else { 0.0 }))
                .collect())
        };
        let mut target = MorphTarget {
            positions: read(target.positions, "POSITION")?,
            normals: read(target.normals, "NORMAL")?,
            tangents: read(target.tangents, "TANGENT")?,
        };
        if target.positions.is_empty() {
            target.positions = vec![[0.0; 3]; n];
        }
        targets.push(target);
    }
    Ok(targets)
}

fn remap_influences(skin: SkinWeights, map: &[u32]) -> SkinWeights {
    let per_vertex = skin.sets * 4;
    let pick = |list: &[u32]| {
        map.iter().flat_map(|&v| list[v as usize * per_vertex..][..per_vertex].iter().copied()).collect()
    };
    let joints = pick(&skin.joints);
    let weights =
        map.iter().flat_map(|&v| skin.weights[v as usize * per_vertex..][..per_vertex].iter().copied()).collect();
    SkinWeights { joints, weights, ..skin }
}

fn remap_target(target: MorphTarget, map: &[u32]) -> MorphTarget {
    let pick = |list: &[[f32; 3]]| {
        if list.is_empty() { Vec::new() } else { map.iter().map(|&v| list[v as usize]).collect() }
    };
    MorphTarget { positions: pick(&target.positions), normals: pick(&target.normals), tangents: pick(&target.tangents) }
}
