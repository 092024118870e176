//! Models as entities: a parsed glTF scene uploaded to the renderer and spawned into a world, and
//! despawned again as a unit, freeing its meshes and textures.

use std::path::Path;

use glam::Vec3;

use super::gltf::{ModelData, parse_gltf};
use super::texture::TextureData;
use crate::ecs::{Mesh, MeshHandle, Name, Parent, PbrMaterial, TextureHandle, TextureSlot, Transform};
use crate::error::Result;
use crate::render::Renderer;

/// Where the time of a load went, in seconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoadTimings {
    /// Reading files, JSON, accessors, geometry (normals, tangents).
    pub parse: f64,
    /// Decoding images (in parallel).
    pub decode: f64,
    /// Mip generation (part of `upload`).
    pub mips: f64,
    /// Mip generation and upload of textures and meshes.
    pub upload: f64,
}

/// A loaded model: one root entity (move it to move the model), every entity spawned for it, and
/// the GPU resources it owns.
#[derive(Clone, Debug)]
pub struct Model {
    pub root: hecs::Entity,
    pub entities: Vec<hecs::Entity>,
    pub meshes: Vec<MeshHandle>,
    pub textures: Vec<TextureHandle>,
    /// World-space bounds of the model's geometry (with the root at identity).
    pub bounds: Option<(Vec3, Vec3)>,
    /// Entities carrying a glTF camera, in scene order.
    pub cameras: Vec<hecs::Entity>,
    pub timings: LoadTimings,
}

/// Halves an image until it fits the device (a warning says so).
fn fit_to_device(mut texture: TextureData, max: u32, file: &Path) -> TextureData {
    if texture.width <= max && texture.height <= max {
        return texture;
    }
    log::warn!(
        "{}: a {}x{} image exceeds the device's {max} limit; downscaled",
        file.display(),
        texture.width,
        texture.height
    );
    texture.build_mips();
    let srgb = texture.srgb;
    let mut levels = std::mem::take(&mut texture.mips).into_iter();
    while texture.width > max || texture.height > max {
        let Some(level) = levels.next() else { break };
        texture = TextureData::new(level.width, level.height, level.rgba8, srgb);
    }
    texture.mips = levels.collect();
    texture
}

/// Loads a `.gltf` or `.glb` file's default scene into `world`.
pub fn load_model(renderer: &mut Renderer, world: &mut hecs::World, path: &Path) -> Result<Model> {
    let data = parse_gltf(path, None)?;
    spawn_model(renderer, world, data)
}

/// Uploads parsed model data and spawns its entities.
pub fn spawn_model(renderer: &mut Renderer, world: &mut hecs::World, data: ModelData) -> Result<Model> {
    let upload_start = std::time::Instant::now();
    let mut model = Model {
        root: world.spawn((
            Transform::IDENTITY,
            Name(data.path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()),
        )),
        entities: Vec::new(),
        meshes: Vec::new(),
        textures: Vec::new(),
        bounds: data.bounds,
        cameras: Vec::new(),
        timings: LoadTimings { parse: data.timings.parse, decode: data.timings.decode, mips: 0.0, upload: 0.0 },
    };
    let mips_before = renderer.mip_seconds();
    let result = upload_and_spawn(renderer, world, data, &mut model);
    if let Err(e) = result {
        // Leave nothing behind from a half-loaded model.
        despawn_model(world, renderer, &model);
        return Err(e);
    }
    model.timings.upload = upload_start.elapsed().as_secs_f64();
    model.timings.mips = renderer.mip_seconds() - mips_before;
    Ok(model)
}

fn upload_and_spawn(
    renderer: &mut Renderer,
    world: &mut hecs::World,
    mut data: ModelData,
    model: &mut Model,
) -> Result<()> {
    let max = renderer.gpu().max_texture_size();
    // The decoded images (tens of megabytes for a typical model) move to the GPU without a copy.
    for image in std::mem::take(&mut data.images) {
        let texture = fit_to_device(image, max, &data.path);
        model.textures.push(renderer.add_texture(&texture)?);
    }
    for primitive in &data.primitives {
        model.meshes.push(renderer.add_mesh(&primitive.mesh)?);
    }
    let materials: Vec<PbrMaterial> = data
        .materials
        .iter()
        .map(|m| {
            let slot = |i: usize| match m.textures[i] {
                Some(t) => TextureSlot {
                    texture: Some(model.textures[t.image]),
                    uv_set: t.uv_set,
                    sampler: t.sampler,
                    transform: t.transform,
                },
                None => TextureSlot::default(),
            };
            PbrMaterial {
                base_color_texture: slot(0),
                metallic_roughness_texture: slot(1),
                normal_texture: slot(2),
                occlusion_texture: slot(3),
                emissive_texture: slot(4),
                ..m.material
            }
        })
        .collect();
    let mut node_entities = Vec::with_capacity(data.nodes.len());
    for node in &data.nodes {
        let parent = node.parent.map(|p| node_entities[p]).unwrap_or(model.root);
        let entity = world.spawn((node.transform, Parent(parent)));
        if let Some(name) = &node.name {
            let _ = world.insert_one(entity, Name(name.clone()));
        }
        if let Some(camera) = node.camera {
            let _ = world.insert_one(entity, camera);
            model.cameras.push(entity);
        }
        if let Some(light) = node.light {
            let _ = world.insert_one(entity, light);
        }
        model.entities.push(entity);
        node_entities.push(entity);
        for &p in &node.primitives {
            let primitive = &data.primitives[p];
            let material = primitive.material.map(|m| materials[m]).unwrap_or_default();
            let child = world.spawn((Mesh(model.meshes[p]), material, Transform::IDENTITY, Parent(entity)));
            model.entities.push(child);
        }
    }
    Ok(())
}

/// Despawns every entity of `model` and frees its meshes and textures.
pub fn despawn_model(world: &mut hecs::World, renderer: &mut Renderer, model: &Model) {
    for &entity in model.entities.iter().chain(std::iter::once(&model.root)) {
        let _ = world.despawn(entity);
    }
    for &mesh in &model.meshes {
        let _ = renderer.remove_mesh(mesh);
    }
    for &texture in &model.textures {
        let _ = renderer.remove_texture(texture);
    }
}
