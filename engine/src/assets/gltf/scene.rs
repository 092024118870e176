//! The chosen scene: its node trees in parent-before-child order (cycles and shared nodes
//! rejected), each node's transform, mesh, camera and `KHR_lights_punctual` light, and the
//! scene's world bounds.

use std::collections::hash_map::Entry;
use std::collections::{HashMap, HashSet};

use glam::{Mat4, Quat, Vec3};
use gltf::json;
use gltf::json::validation::Checked;

use super::accessor::Document;
use super::geometry::{ATTRIBUTES_READ, primitive_data};
use super::material::{finite_or, has_source};
use super::{GltfError, MaterialDesc, NodeDesc, PrimitiveData};
use crate::ecs::{Camera, Light, LightKind, Transform};

pub(super) fn node_transform(node: &json::Node) -> Transform {
    if let Some(m) = node.matrix {
        let m = Mat4::from_cols_array(&m);
        if m.is_finite() {
            let (scale, rotation, translation) = m.to_scale_rotation_translation();
            if scale.is_finite() && rotation.is_finite() {
                return Transform { translation, rotation: rotation.normalize(), scale };
            }
        }
        return Transform::IDENTITY;
    }
    let t = node.translation.map(Vec3::from).filter(|v| v.is_finite()).unwrap_or(Vec3::ZERO);
    let r = node
        .rotation
        .map(|q| Quat::from_array(q.0))
        .filter(|q| q.is_finite() && q.length_squared() > 1e-12)
        .map(Quat::normalize)
        .unwrap_or(Quat::IDENTITY);
    let s = node.scale.map(Vec3::from).filter(|v| v.is_finite()).unwrap_or(Vec3::ONE);
    Transform { translation: t, rotation: r, scale: s }
}

pub(super) fn light_desc(light: &json::extensions::scene::khr_lights_punctual::Light) -> Light {
    use json::extensions::scene::khr_lights_punctual::Type;
    let kind = match light.type_ {
        Checked::Valid(Type::Point) => LightKind::Point,
        Checked::Valid(Type::Spot) => {
            let spot = light.spot.as_ref();
            LightKind::Spot {
                inner_cone_angle: spot.map(|s| finite_or(s.inner_cone_angle, 0.0)).unwrap_or(0.0),
                outer_cone_angle: spot
                    .map(|s| finite_or(s.outer_cone_angle, 0.785))
                    .unwrap_or(std::f32::consts::FRAC_PI_4),
            }
        }
        _ => LightKind::Directional,
    };
    Light {
        kind,
        color: light.color.map(|c| finite_or(c, 1.0).max(0.0)),
        intensity: finite_or(light.intensity, 1.0).max(0.0),
        range: light.range.filter(|r| r.is_finite() && *r > 0.0),
        shadows: true,
    }
}

/// What the chosen scene holds: its nodes, the primitives of the meshes they use (each mesh read
/// once), and the world bounds of those primitives.
pub(super) struct SceneNodes {
    pub(super) nodes: Vec<NodeDesc>,
    pub(super) primitives: Vec<PrimitiveData>,
    pub(super) bounds: Option<(Vec3, Vec3)>,
}

/// Reads scene `scene` (or the file's default) into nodes, parents before children.
pub(super) fn read_scene(
    doc: &Document,
    scene: Option<usize>,
    materials: &[MaterialDesc],
) -> Result<SceneNodes, GltfError> {
    let (root, ctx, path) = (&doc.root, &doc.ctx, doc.ctx.file);
    // The scene's node trees, parents before children, rejecting cycles and shared nodes.
    let scene_index = scene.or(root.scene.map(|s| s.value())).unwrap_or(0);
    let scene_nodes: Vec<usize> = match root.scenes.get(scene_index) {
        Some(s) => s.nodes.iter().map(|n| n.value()).collect(),
        None if root.scenes.is_empty() && scene.is_none() => {
            log::warn!("{}: the file has no scene; the model is empty", path.display());
            Vec::new()
        }
        None => return Err(ctx.err("scene", format!("scene {scene_index} does not exist"))),
    };
    if scene_nodes.is_empty() && !root.scenes.is_empty() {
        log::warn!("{}: scenes[{scene_index}] has no nodes; the model is empty", path.display());
    }
    let mut order: Vec<(usize, Option<usize>)> = Vec::new();
    let mut seen = HashSet::new();
    let mut stack: Vec<(usize, Option<usize>)> = scene_nodes.iter().rev().map(|&n| (n, None)).collect();
    while let Some((node, parent)) = stack.pop() {
        let Some(json_node) = root.nodes.get(node) else {
            return Err(ctx.err(format!("scenes[{scene_index}]"), format!("node {node} does not exist")));
        };
        if !seen.insert(node) {
            return Err(ctx.err(format!("nodes[{node}]"), "node is reached twice (a cycle, or a child of two parents)"));
        }
        let index = order.len();
        order.push((node, parent));
        for child in json_node.children.iter().flatten().rev() {
            stack.push((child.value(), Some(index)));
        }
    }

    // Primitives of the meshes the scene uses, each mesh read once.
    let mut primitives = Vec::new();
    let mut mesh_primitives: HashMap<usize, Vec<usize>> = HashMap::new();
    let lights = root.extensions.as_ref().and_then(|e| e.khr_lights_punctual.as_ref());
    let mut nodes = Vec::with_capacity(order.len());
    for &(node_index, parent) in &order {
        let node = &root.nodes[node_index];
        let loc = format!("nodes[{node_index}]");
        let mut prims = Vec::new();
        if let Some(mesh) = node.mesh {
            let mesh_index = mesh.value();
            let json_mesh = root
                .meshes
                .get(mesh_index)
                .ok_or_else(|| ctx.err(&loc, format!("mesh {mesh_index} does not exist")))?;
            prims = match mesh_primitives.entry(mesh_index) {
                Entry::Occupied(read) => read.get().clone(),
                Entry::Vacant(slot) => {
                    let mut list = Vec::new();
                    for (pi, prim) in json_mesh.primitives.iter().enumerate() {
                        if let Some(data) = primitive_data(doc, mesh_index, pi, prim, materials)? {
                            primitives.push(data);
                            list.push(primitives.len() - 1);
                        }
                    }
                    slot.insert(list).clone()
                }
            };
        }
        let camera = match node.camera {
            Some(c) => {
                let cam = root
                    .cameras
                    .get(c.value())
                    .ok_or_else(|| ctx.err(&loc, format!("camera {} does not exist", c.value())))?;
                match &cam.perspective {
                    Some(p) if p.yfov.is_finite() && p.yfov > 0.0 && p.znear.is_finite() && p.znear > 0.0 => {
                        Some(Camera {
                            fov_y: p.yfov,
                            near: p.znear,
                            far: p.zfar.filter(|f| f.is_finite() && *f > p.znear),
                        })
                    }
                    _ => {
                        log::warn!(
                            "{}: cameras[{}]: only valid perspective cameras are used",
                            path.display(),
                            c.value()
                        );
                        None
                    }
                }
            }
            None => None,
        };
        let light = match node.extensions.as_ref().and_then(|e| e.khr_lights_punctual.as_ref()) {
            Some(l) => {
                let desc = lights.and_then(|ls| ls.lights.get(l.light.value())).ok_or_else(|| {
                    ctx.err(
                        format!("{loc}.extensions.KHR_lights_punctual"),
                        format!("light {} does not exist", l.light.value()),
                    )
                })?;
                Some(light_desc(desc))
            }
            None => None,
        };
        nodes.push(NodeDesc {
            name: node.name.clone(),
            parent,
            transform: node_transform(node),
            primitives: prims,
            camera,
            light,
        });
    }

    // World bounds of the scene (for framing).
    let mut world = vec![Mat4::IDENTITY; nodes.len()];
    let mut bounds: Option<(Vec3, Vec3)> = None;
    for (i, node) in nodes.iter().enumerate() {
        world[i] = node.parent.map(|p| world[p]).unwrap_or(Mat4::IDENTITY) * node.transform.matrix();
        for &p in &node.primitives {
            let (lo, hi) = primitives[p].bounds;
            for k in 0..8 {
                let corner = Vec3::new(
                    if k & 1 == 0 { lo.x } else { hi.x },
                    if k & 2 == 0 { lo.y } else { hi.y },
                    if k & 4 == 0 { lo.z } else { hi.z },
                );
                let c = world[i].transform_point3(corner);
                bounds = Some(match bounds {
                    Some((a, b)) => (a.min(c), b.max(c)),
                    None => (c, c),
                });
            }
        }
    }
    Ok(SceneNodes { nodes, primitives, bounds })
}

/// What the chosen scene reads, worked out before anything is loaded, so that a buffer or a
/// material nothing drawn uses cannot make the file fail: the buffers behind the accessors of
/// its primitives (the attributes the loader reads, indices, sparse data) and behind the images
/// of its materials, and the materials themselves. Indices out of range are skipped here; the
/// read that follows reports them where they matter.
pub(super) struct SceneUses {
    pub(super) buffers: Vec<bool>,
    pub(super) materials: Vec<bool>,
}

pub(super) fn scene_uses(root: &json::Root, scene: Option<usize>) -> SceneUses {
    let mut buffers = vec![false; root.buffers.len()];
    let mut materials = vec![false; root.materials.len()];
    let mut view = |index: usize| {
        if let Some(used) = root.buffer_views.get(index).and_then(|v| buffers.get_mut(v.buffer.value())) {
            *used = true;
        }
    };
    let scene_index = scene.or(root.scene.map(|s| s.value())).unwrap_or(0);
    let mut stack: Vec<usize> =
        root.scenes.get(scene_index).map(|s| s.nodes.iter().map(|n| n.value()).collect()).unwrap_or_default();
    let (mut seen, mut meshes) = (HashSet::new(), Vec::new());
    while let Some(index) = stack.pop() {
        let Some(node) = root.nodes.get(index).filter(|_| seen.insert(index)) else { continue };
        stack.extend(node.children.iter().flatten().map(|c| c.value()));
        meshes.extend(node.mesh.and_then(|m| root.meshes.get(m.value())));
    }
    for primitive in meshes.iter().flat_map(|m| &m.primitives) {
        let attributes = ATTRIBUTES_READ.iter().filter_map(|s| primitive.attributes.get(&Checked::Valid(s.clone())));
        for accessor in attributes.chain(primitive.indices.as_ref()).filter_map(|a| root.accessors.get(a.value())) {
            accessor.buffer_view.iter().for_each(|v| view(v.value()));
            if let Some(sparse) = &accessor.sparse {
                view(sparse.indices.buffer_view.value());
                view(sparse.values.buffer_view.value());
            }
        }
        if let Some(used) = primitive.material.and_then(|m| materials.get_mut(m.value())) {
            *used = true;
        }
    }
    for material in root.materials.iter().zip(&materials).filter(|(_, used)| **used).map(|(m, _)| m) {
        let pbr = &material.pbr_metallic_roughness;
        let textures = [
            pbr.base_color_texture.as_ref().map(|t| t.index.value()),
            pbr.metallic_roughness_texture.as_ref().map(|t| t.index.value()),
            material.normal_texture.as_ref().map(|t| t.index.value()),
            material.occlusion_texture.as_ref().map(|t| t.index.value()),
            material.emissive_texture.as_ref().map(|t| t.index.value()),
        ];
        for texture in textures.into_iter().flatten() {
            let image =
                root.textures.get(texture).filter(|t| has_source(t)).and_then(|t| root.images.get(t.source.value()));
            if let Some(v) = image.and_then(|i| i.buffer_view) {
                view(v.value());
            }
        }
    }
    SceneUses { buffers, materials }
}
