//! The chosen scene: its node trees in parent-before-child order (cycles and shared nodes
//! rejected), each node's transform, mesh, camera and `KHR_lights_punctual` light, and the
//! scene's world bounds.

use std::collections::hash_map::Entry;
use std::collections::{HashMap, HashSet};

use glam::{Mat4, Quat, Vec3};
use gltf::json;
use gltf::json::validation::Checked;

use super::accessor::Document;
use super::geometry::primitive_data;
use super::material::{finite_or, has_source};
use super::{GltfError, MaterialDesc, NodeDesc, PrimitiveData, SkinDesc};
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
    pub(super) skins: Vec<SkinDesc>,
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
        let light_index =
            node.extensions.as_ref().and_then(|e| e.khr_lights_punctual.as_ref()).map(|l| l.light.value());
        let light = match light_index {
            Some(l) => {
                let desc = lights.and_then(|ls| ls.lights.get(l)).ok_or_else(|| {
                    ctx.err(format!("{loc}.extensions.KHR_lights_punctual"), format!("light {l} does not exist"))
                })?;
                Some(light_desc(desc))
            }
            None => None,
        };
        let weights = node.weights.as_ref().map(|w| w.iter().map(|v| if v.is_finite() { *v } else { 0.0 }).collect());
        nodes.push(NodeDesc {
            name: node.name.clone(),
            parent,
            transform: node_transform(node),
            primitives: prims,
            camera,
            light,
            light_index,
            skin: None,
            weights,
            gltf_index: node_index,
        });
    }
    let skins = read_skins(doc, &order, &mut nodes, &primitives)?;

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
    Ok(SceneNodes { nodes, primitives, bounds, skins })
}

/// The skins the scene's nodes use: each joint a node of the scene, one inverse bind matrix
/// per joint (finite), every vertex's joint index within the skin. Sets each node's
/// [`NodeDesc::skin`] to its skin's index in the list returned.
fn read_skins(
    doc: &Document,
    order: &[(usize, Option<usize>)],
    nodes: &mut [NodeDesc],
    primitives: &[PrimitiveData],
) -> Result<Vec<SkinDesc>, GltfError> {
    let (root, ctx) = (&doc.root, &doc.ctx);
    let node_of: HashMap<usize, usize> = order.iter().enumerate().map(|(i, &(gltf, _))| (gltf, i)).collect();
    let mut skins = Vec::new();
    let mut read: HashMap<usize, usize> = HashMap::new();
    for (i, &(gltf_node, _)) in order.iter().enumerate() {
        let Some(skin_index) = root.nodes[gltf_node].skin.map(|s| s.value()) else { continue };
        let loc = format!("nodes[{gltf_node}]");
        let skinned =
            nodes[i].primitives.iter().any(|&p| primitives[p].deformation.as_ref().is_some_and(|d| d.skin.is_some()));
        if !skinned {
            log::warn!(
                "{}: {loc} has a skin but its mesh has no JOINTS_0 and WEIGHTS_0; drawn unskinned",
                ctx.file.display()
            );
            continue;
        }
        let index = match read.entry(skin_index) {
            Entry::Occupied(e) => *e.get(),
            Entry::Vacant(slot) => {
                let skin = root
                    .skins
                    .get(skin_index)
                    .ok_or_else(|| ctx.err(&loc, format!("skin {skin_index} does not exist")))?;
                let sloc = format!("skins[{skin_index}]");
                if skin.joints.is_empty() {
                    return Err(ctx.err(&sloc, "the skin has no joints"));
                }
                let joints = skin
                    .joints
                    .iter()
                    .enumerate()
                    .map(|(k, j)| {
                        node_of.get(&j.value()).copied().ok_or_else(|| {
                            ctx.err(
                                format!("{sloc}.joints[{k}]"),
                                format!("node {} is not a node of the scene", j.value()),
                            )
                        })
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                let inverse_bind = match skin.inverse_bind_matrices {
                    Some(accessor) => {
                        let mloc = format!("{sloc}.inverseBindMatrices");
                        let (values, _) = doc.read_floats(accessor.value(), &mloc, &[json::accessor::Type::Mat4])?;
                        if values.len() / 16 != joints.len() {
                            return Err(ctx.err(
                                mloc,
                                format!(
                                    "{} matrices for {} joints (one per joint is needed)",
                                    values.len() / 16,
                                    joints.len()
                                ),
                            ));
                        }
                        if let Some(bad) = values.iter().position(|v| !v.is_finite()) {
                            return Err(ctx.err(mloc, format!("matrix {} is not finite", bad / 16)));
                        }
                        values.chunks_exact(16).map(Mat4::from_cols_slice).collect()
                    }
                    None => vec![Mat4::IDENTITY; joints.len()],
                };
                skins.push(SkinDesc { name: skin.name.clone(), joints, inverse_bind });
                slot.insert(skins.len() - 1);
                skins.len() - 1
            }
        };
        let joint_count = skins[index].joints.len();
        for &p in &nodes[i].primitives {
            let Some(used) = primitives[p].deformation.as_ref().and_then(|d| d.skin.as_ref()).map(|s| s.joint_count)
            else {
                continue;
            };
            if used > joint_count {
                return Err(ctx.err(
                    &loc,
                    format!("its mesh's JOINTS name joint {} of a skin with {joint_count} joints", used - 1),
                ));
            }
        }
        nodes[i].skin = Some(index);
    }
    Ok(skins)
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

pub(super) fn scene_uses(root: &json::Root, scene: Option<usize>, animation_accessors: &[usize]) -> SceneUses {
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
    let (mut seen, mut meshes, mut accessors) = (HashSet::new(), Vec::new(), animation_accessors.to_vec());
    while let Some(index) = stack.pop() {
        let Some(node) = root.nodes.get(index).filter(|_| seen.insert(index)) else { continue };
        stack.extend(node.children.iter().flatten().map(|c| c.value()));
        meshes.extend(node.mesh.and_then(|m| root.meshes.get(m.value())));
        let skin = node.skin.and_then(|s| root.skins.get(s.value()));
        accessors.extend(skin.and_then(|s| s.inverse_bind_matrices).map(|a| a.value()));
    }
    for primitive in meshes.iter().flat_map(|m| &m.primitives) {
        accessors.extend(primitive.attributes.values().chain(primitive.indices.as_ref()).map(|a| a.value()));
        for target in primitive.targets.iter().flatten() {
            accessors
                .extend([target.positions, target.normals, target.tangents].into_iter().flatten().map(|a| a.value()));
        }
        // The primitive's material, and those its KHR_materials_variants mappings name.
        for m in primitive.material.map(|m| m.value()).into_iter().chain(super::variants::mapped_materials(primitive)) {
            if let Some(used) = materials.get_mut(m) {
                *used = true;
            }
        }
    }
    {
        for accessor in accessors.iter().filter_map(|&a| root.accessors.get(a)) {
            accessor.buffer_view.iter().for_each(|v| view(v.value()));
            if let Some(sparse) = &accessor.sparse {
                view(sparse.indices.buffer_view.value());
                view(sparse.values.buffer_view.value());
            }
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
        let others = material.extensions.as_ref().map(|e| &e.others);
        let extension_textures = others.map(super::extensions::texture_indices).unwrap_or_default();
        for texture in textures.into_iter().flatten().chain(extension_textures) {
            let image =
                root.textures.get(texture).filter(|t| has_source(t)).and_then(|t| root.images.get(t.source.value()));
            if let Some(v) = image.and_then(|i| i.buffer_view) {
                view(v.value());
            }
        }
    }
    SceneUses { buffers, materials }
}
