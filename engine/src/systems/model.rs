//! Models as entities: a glTF scene read on worker threads ([`crate::assets::gltf`], CPU data
//! only) is uploaded to the renderer as it arrives and spawned into a world, and despawned again
//! as a unit, freeing its meshes and textures.

use std::path::Path;

use glam::Vec3;

use std::sync::Arc;

use super::prefab::{Prefab, PrefabAnimation, PrefabDeform, PrefabNode, free_resources};
use crate::assets::gltf::{GltfError, GltfEvent, GltfStream, ModelData, StreamEvent};
use crate::assets::texture::TextureData;
use crate::ecs::{MeshHandle, PbrMaterial, TextureHandle, TextureSlot, Transform};
use crate::error::Result;
use crate::render::Renderer;

/// Where the time of a load went, in seconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoadTimings {
    /// Reading files, JSON, accessors, geometry (normals, tangents).
    pub parse: f64,
    /// Decoding images with their mip chains, on all cores (wall time, from the end of `parse`).
    pub decode: f64,
    /// CPU seconds of the mip chains within `decode`, summed over the decoding threads.
    pub mips_cpu: f64,
    /// Time the renderer's thread spent uploading textures and meshes (textures while later
    /// images still decode, when loaded through [`ModelLoad`]).
    pub upload: f64,
}

/// A loaded model: one root entity (move it to move the model), every entity spawned for it, and
/// the GPU resources it owns.
#[derive(Clone, Debug)]
pub struct Model {
    /// The entity the top-level nodes hang off; it has a transform and a name, nothing drawn.
    pub root: hecs::Entity,
    /// Every entity spawned for the model but the root, in node order.
    pub entities: Vec<hecs::Entity>,
    /// The meshes the model owns.
    pub meshes: Vec<MeshHandle>,
    /// The textures the model owns.
    pub textures: Vec<TextureHandle>,
    /// World-space bounds of the model's geometry (with the root at identity).
    pub bounds: Option<(Vec3, Vec3)>,
    /// Entities carrying a glTF camera, in scene order.
    pub cameras: Vec<hecs::Entity>,
    /// Where the load's time went.
    pub timings: LoadTimings,
}

/// Loads a `.gltf` or `.glb` file's default scene into `world` ([`ModelLoad`] without the wait
/// in between).
pub fn load_model(renderer: &mut Renderer, world: &mut hecs::World, path: &Path) -> Result<Model> {
    ModelLoad::start(path, None).wait(renderer, world)
}

/// Uploads parsed model data (with its decoded images) and spawns its entities.
pub fn spawn_model(renderer: &mut Renderer, world: &mut hecs::World, mut data: ModelData) -> Result<Model> {
    let start = std::time::Instant::now();
    let mut textures = Vec::with_capacity(data.images.len());
    for image in std::mem::take(&mut data.images) {
        match upload_image(renderer, image, &data.path) {
            Ok(handle) => textures.push(handle),
            Err(e) => {
                free_resources(renderer, &[], &textures);
                return Err(e);
            }
        }
    }
    let upload = start.elapsed().as_secs_f64();
    spawn_parsed(renderer, world, data, textures, upload)
}

/// A model being read on worker threads: the file is parsed, then its images decode on all
/// cores. The renderer's thread takes each decoded image as it arrives ([`ModelLoad::poll`] each
/// frame, or [`ModelLoad::wait`]) and uploads it at once, so uploads overlap the decoding of the
/// rest, and GPU copies start before the last image is ready. Start it before the device and
/// pipelines are made and they overlap the parse too.
///
/// A load that is given up must be [`cancel`](ModelLoad::cancel)led with the renderer, which
/// frees the textures already uploaded (dropping it instead leaves them in the renderer, with a
/// warning).
#[derive(Debug)]
#[must_use = "a model load uploads into the renderer only when polled, waited for or cancelled"]
pub struct ModelLoad {
    stream: GltfStream,
    /// The parsed scene, once it has arrived.
    scene: Option<ModelData>,
    /// One slot per image, filled as each is uploaded.
    textures: Vec<Option<TextureHandle>>,
    upload_seconds: f64,
    finished: bool,
}

impl ModelLoad {
    /// Starts reading `path` (its default scene, or `scene`) on a worker thread.
    pub fn start(path: &Path, scene: Option<usize>) -> Self {
        Self {
            stream: GltfStream::start(path, scene),
            scene: None,
            textures: Vec::new(),
            upload_seconds: 0.0,
            finished: false,
        }
    }

    /// The file being loaded.
    pub fn path(&self) -> &Path {
        self.stream.path()
    }

    /// Images uploaded so far and the number the model has (known once the scene is parsed).
    pub fn progress(&self) -> (usize, Option<usize>) {
        (self.textures.iter().flatten().count(), self.scene.as_ref().map(|_| self.textures.len()))
    }

    /// Takes what has arrived without blocking, uploading at most one image per call (so a
    /// viewer polling once a frame spreads a model's uploads over frames); returns the model
    /// (spawned into `world`) once the load is complete, or its error, and `None` while it is
    /// still going (and after it has ended).
    pub fn poll(&mut self, renderer: &mut Renderer, world: &mut hecs::World) -> Option<Result<Model>> {
        self.poll_prefab(renderer).map(|done| done.map(|prefab| Model::spawn(prefab, world)))
    }

    /// [`ModelLoad::poll`] that returns the uploaded model as a [`Prefab`] instead of spawning
    /// it (the figure cache's path: it spawns and despawns the prefab as figures are swapped).
    pub fn poll_prefab(&mut self, renderer: &mut Renderer) -> Option<Result<Prefab>> {
        if self.finished {
            return None;
        }
        while let Some(event) = self.stream.try_next() {
            let image = matches!(event, StreamEvent::Read(GltfEvent::Image { .. }));
            if let Some(done) = self.take(event, renderer) {
                return Some(done);
            }
            if image {
                return None;
            }
        }
        None
    }

    /// Blocks until the load is complete, uploading each image as it arrives. A load that has
    /// already ended (its result came from [`ModelLoad::poll`]) is an error.
    pub fn wait(self, renderer: &mut Renderer, world: &mut hecs::World) -> Result<Model> {
        self.wait_prefab(renderer).map(|prefab| Model::spawn(prefab, world))
    }

    /// [`ModelLoad::wait`] that returns the uploaded model as a [`Prefab`] instead of spawning it.
    pub fn wait_prefab(mut self, renderer: &mut Renderer) -> Result<Prefab> {
        if self.finished {
            return Err(GltfError::whole_file(self.path(), "the load has already ended").into());
        }
        loop {
            let event = self.stream.next();
            if let Some(done) = self.take(event, renderer) {
                return done;
            }
        }
    }

    /// Gives the load up: the worker stops at its next image and the textures already uploaded
    /// are freed.
    pub fn cancel(mut self, renderer: &mut Renderer) {
        self.free(renderer);
    }

    fn take(&mut self, event: StreamEvent, renderer: &mut Renderer) -> Option<Result<Prefab>> {
        if self.finished {
            return None;
        }
        let failed = match event {
            StreamEvent::Read(GltfEvent::Scene { data, images }) => {
                self.textures = vec![None; images];
                self.scene = Some(data);
                return None;
            }
            StreamEvent::Read(GltfEvent::Image { index, texture }) => {
                // read_gltf sends the scene (which sizes `textures`) before any image.
                let Some(slot) = self.textures.get(index) else {
                    return Some(self.lost(renderer));
                };
                debug_assert!(slot.is_none(), "image {index} arrived twice");
                let start = std::time::Instant::now();
                let uploaded = upload_image(renderer, texture, self.stream.path());
                // Submit now so the GPU copies this image while the others decode.
                renderer.gpu().queue.submit(std::iter::empty());
                self.upload_seconds += start.elapsed().as_secs_f64();
                match uploaded {
                    Ok(handle) => {
                        self.textures[index] = Some(handle);
                        return None;
                    }
                    Err(e) => e,
                }
            }
            StreamEvent::Done(timings) => {
                self.finished = true;
                let textures: Option<Vec<TextureHandle>> = self.textures.iter().copied().collect();
                let (Some(mut data), Some(textures)) = (self.scene.take(), textures) else {
                    return Some(self.lost(renderer));
                };
                self.textures.clear();
                data.timings = timings;
                let upload = self.upload_seconds;
                return Some(build_prefab(renderer, data, textures, upload));
            }
            StreamEvent::Failed(e) => e.into(),
        };
        self.finished = true;
        self.free(renderer);
        Some(Err(failed))
    }

    /// The worker's events came out of order (they cannot, but a load must still end).
    fn lost(&mut self, renderer: &mut Renderer) -> Result<Prefab> {
        self.finished = true;
        self.free(renderer);
        Err(GltfError::whole_file(self.path(), "the loader stopped early").into())
    }

    fn free(&mut self, renderer: &mut Renderer) {
        let uploaded: Vec<TextureHandle> = self.textures.drain(..).flatten().collect();
        free_resources(renderer, &[], &uploaded);
    }
}

impl Drop for ModelLoad {
    fn drop(&mut self) {
        let left = self.textures.iter().flatten().count();
        if left > 0 {
            log::warn!(
                "{}: a model load was dropped with {left} textures uploaded; cancel it to free them",
                self.path().display()
            );
        }
    }
}

/// One decoded image to the GPU, fitted to the device's size limit.
fn upload_image(renderer: &mut Renderer, image: TextureData, file: &Path) -> Result<TextureHandle> {
    let max = renderer.gpu().max_texture_size();
    if image.width > max || image.height > max {
        log::warn!(
            "{}: a {}x{} image exceeds the device's {max} limit; downscaled",
            file.display(),
            image.width,
            image.height
        );
    }
    renderer.add_texture_owned(image.fit_within(max))
}

/// Uploads the meshes of a parsed scene whose images are uploaded (`textures`, one per image)
/// and spawns its entities; on failure nothing is left behind, textures included.
fn spawn_parsed(
    renderer: &mut Renderer,
    world: &mut hecs::World,
    data: ModelData,
    textures: Vec<TextureHandle>,
    texture_upload: f64,
) -> Result<Model> {
    let prefab = build_prefab(renderer, data, textures, texture_upload)?;
    Ok(Model::spawn(prefab, world))
}

/// Uploads the meshes of a parsed scene whose images are uploaded (`textures`, one per image)
/// and describes its entities as a [`Prefab`]; on failure the meshes and textures are freed.
pub fn build_prefab(
    renderer: &mut Renderer,
    data: ModelData,
    textures: Vec<TextureHandle>,
    texture_upload: f64,
) -> Result<Prefab> {
    let start = std::time::Instant::now();
    let texture_bytes: u64 = textures.iter().filter_map(|&t| renderer.texture_bytes(t)).sum();
    let mut prefab = Prefab {
        name: data.path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(),
        textures,
        bounds: data.bounds,
        gpu_bytes: texture_bytes,
        timings: LoadTimings {
            parse: data.timings.parse,
            decode: data.timings.decode,
            mips_cpu: data.timings.mips_cpu,
            upload: 0.0,
        },
        variants: data.variants.clone(),
        ..Prefab::default()
    };
    let mut data = data;
    // Per primitive, whether it has skin influences and how many morph targets: what the nodes
    // below need once the deformations have moved to the renderer.
    let shapes: Vec<Option<(bool, usize)>> =
        data.primitives.iter().map(|p| p.deformation.as_ref().map(|d| (d.skin.is_some(), d.targets.len()))).collect();
    for primitive in &mut data.primitives {
        let uploaded = renderer.add_mesh(&primitive.mesh).and_then(|mesh| {
            prefab.meshes.push(mesh);
            prefab.gpu_bytes += renderer.mesh_bytes(mesh).unwrap_or(0);
            match primitive.deformation.take() {
                Some(deformation) => renderer.add_deformation(mesh, deformation),
                None => Ok(()),
            }
        });
        if let Err(e) = uploaded {
            // Leave nothing behind from a half-loaded model.
            prefab.free(renderer);
            return Err(e);
        }
    }
    let materials: Vec<PbrMaterial> = data
        .materials
        .iter()
        .map(|m| {
            let mut material = m.material;
            for (slot, t) in material.texture_slots_mut().into_iter().zip(&m.textures) {
                *slot = match t {
                    Some(t) => TextureSlot {
                        texture: Some(prefab.textures[t.image]),
                        uv_set: t.uv_set,
                        sampler: t.sampler,
                        transform: t.transform,
                    },
                    None => TextureSlot::default(),
                };
            }
            material
        })
        .collect();
    // One prefab node per glTF node, each followed by one child node per primitive.
    let mut node_index = Vec::with_capacity(data.nodes.len());
    let mut drawn_by: Vec<Vec<usize>> = Vec::with_capacity(data.nodes.len());
    for node in &data.nodes {
        let index = prefab.nodes.len();
        prefab.nodes.push(PrefabNode {
            name: node.name.clone(),
            camera: node.camera,
            light: node.light,
            ..PrefabNode::empty(node.parent.map(|p| node_index[p]), node.transform)
        });
        node_index.push(index);
        let mut children = Vec::with_capacity(node.primitives.len());
        for &p in &node.primitives {
            let primitive = &data.primitives[p];
            let material = primitive.material.map(|m| materials[m]).unwrap_or_default();
            let deform = shapes[p].and_then(|(skinned, targets)| {
                let skin = node.skin.filter(|_| skinned).map(|s| &data.skins[s]);
                (skin.is_some() || targets > 0).then(|| PrefabDeform {
                    // Joints are earlier or later nodes: mapped once every node has its index.
                    skin: skin.map(|s| (s.joints.clone(), Arc::from(s.inverse_bind.as_slice()))),
                    weights: match &node.weights {
                        Some(w) if w.len() == targets => w.clone(),
                        _ => primitive.weights.clone(),
                    },
                })
            });
            children.push(prefab.nodes.len());
            prefab.nodes.push(PrefabNode {
                draw: Some((prefab.meshes[p], material)),
                deform,
                variants: primitive.variants.iter().map(|&(v, m)| (v, materials[m])).collect(),
                ..PrefabNode::empty(Some(index), Transform::IDENTITY)
            });
        }
        drawn_by.push(children);
    }
    for node in &mut prefab.nodes {
        if let Some((joints, _)) = node.deform.as_mut().and_then(|d| d.skin.as_mut()) {
            joints.iter_mut().for_each(|j| *j = node_index[*j]);
        }
    }
    if !data.animations.is_empty() {
        let mut by_material = vec![Vec::new(); data.materials.len()];
        let lights = data.nodes.iter().filter_map(|n| n.light_index).max().map_or(0, |l| l + 1);
        let mut by_light = vec![Vec::new(); lights];
        for (i, node) in data.nodes.iter().enumerate() {
            for (&p, &child) in node.primitives.iter().zip(&drawn_by[i]) {
                if let Some(list) = data.primitives[p].material.and_then(|m| by_material.get_mut(m)) {
                    list.push(child);
                }
            }
            if let Some(l) = node.light_index {
                by_light[l].push(node_index[i]);
            }
        }
        prefab.animation = Some(PrefabAnimation {
            clips: Arc::from(std::mem::take(&mut data.animations)),
            nodes: node_index,
            morphs: drawn_by,
            materials: by_material,
            lights: by_light,
        });
    }
    prefab.timings.upload = texture_upload + start.elapsed().as_secs_f64();
    Ok(prefab)
}

impl Model {
    /// Spawns `prefab` at the origin as a model that owns its meshes and textures.
    pub fn spawn(prefab: Prefab, world: &mut hecs::World) -> Self {
        let spawned = prefab.spawn(world, Transform::IDENTITY);
        Model {
            root: spawned.root,
            entities: spawned.entities,
            meshes: prefab.meshes,
            textures: prefab.textures,
            bounds: prefab.bounds,
            cameras: spawned.cameras,
            timings: prefab.timings,
        }
    }
}

/// Despawns every entity of `model` and frees its meshes and textures.
pub fn despawn_model(world: &mut hecs::World, renderer: &mut Renderer, model: &Model) {
    for &entity in model.entities.iter().chain(std::iter::once(&model.root)) {
        let _ = world.despawn(entity);
    }
    free_resources(renderer, &model.meshes, &model.textures);
}
