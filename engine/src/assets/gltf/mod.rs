//! glTF 2.0 (`.gltf` with external or data-URI buffers and images, and `.glb`) to CPU-side model
//! data, with every index, range and size checked before use. Nothing here touches the GPU:
//! `crate::systems::model` uploads the result and spawns its entities.
//!
//! The `gltf` crate supplies the JSON schema (`gltf::json`); everything that reads bytes is here,
//! one file per stage of [`read_gltf`]:
//!
//! | stage | file |
//! |---|---|
//! | the JSON, read leniently where the `gltf` crate is stricter than the specification | `lenient.rs` |
//! | what the chosen scene uses, so that nothing else is read (and nothing else can fail the load) | `scene.rs` |
//! | the file, GLB chunks, URIs, buffers | `file.rs` |
//! | accessors and buffer views (checked arithmetic, strides, sparse, the memory budget) | `accessor.rs` |
//! | materials, samplers, texture transforms, which images each colour space needs | `material.rs` |
//! | primitives to triangle meshes: indices, normals, MikkTSpace tangents, skin influences, morph targets | `geometry.rs` |
//! | the scene's node tree, transforms, cameras, lights, skins, bounds | `scene.rs` |
//! | animations from their JSON: samplers, channels, `KHR_animation_pointer` targets | `animation.rs` |
//! | images: sizes from headers against the budget, parallel decoding with mips | `images.rs` |
//! | the whole read on a worker thread, handed over event by event | `stream.rs` |

mod accessor;
mod animation;
mod extensions;
mod file;
mod geometry;
mod images;
mod lenient;
mod material;
mod scene;
mod stream;
mod variants;

use std::path::{Path, PathBuf};

use glam::{Mat4, Vec3};
use gltf::json;

use super::deform::Deformation;
use super::mesh::MeshData;
use super::texture::TextureData;
use crate::animation::AnimationClip;
use crate::ecs::{Camera, Light, PbrMaterial, SamplerSettings, Transform, UvTransform};
pub use stream::{GltfStream, StreamEvent};

pub use crate::error::GltfError;

/// Extensions the loader implements; other used extensions are ignored with a warning, other
/// required ones are an error.
pub const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_materials_unlit",
    "KHR_materials_ior",
    "KHR_materials_specular",
    "KHR_materials_clearcoat",
    "KHR_materials_anisotropy",
    "KHR_materials_iridescence",
    "KHR_materials_sheen",
    "KHR_materials_transmission",
    "KHR_materials_volume",
    "KHR_materials_dispersion",
    "KHR_materials_diffuse_transmission",
    "KHR_materials_pbrSpecularGlossiness",
    "KHR_materials_variants",
    "KHR_texture_transform",
    "KHR_mesh_quantization",
    "KHR_animation_pointer",
];

/// Largest file the loader reads (buffers and images included, each).
pub const MAX_FILE_BYTES: u64 = 2 << 30;
/// Largest decoded image side; bigger declared sizes are refused before decoding.
pub const MAX_IMAGE_SIDE: u32 = 16384;

/// A texture reference inside a material: which image, how it is sampled and transformed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    /// Index into [`ModelData::images`] (one per glTF image and colour space), not the glTF
    /// image index.
    pub image: usize,
    /// The UV set it samples: 0 or 1 (`TEXCOORD_n`; higher sets fall back to 0 with a warning),
    /// after any `KHR_texture_transform` override.
    pub uv_set: u32,
    /// Filtering and wrapping, from the texture's glTF sampler (defaults when it has none).
    pub sampler: SamplerSettings,
    /// Its `KHR_texture_transform` (identity when it has none).
    pub transform: UvTransform,
}

/// A glTF material: the component with its factors (texture slots empty until upload) and, per
/// slot, the image it samples.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct MaterialDesc {
    /// The glTF material's `name`, if it has one.
    pub name: Option<String>,
    /// The material component: its factors and flags, with texture slots still empty.
    pub material: PbrMaterial,
    /// Per texture slot, in [`crate::ecs::TEXTURE_SLOTS`] order.
    pub textures: [Option<TextureRef>; crate::ecs::TEXTURE_SLOTS.len()],
}

/// One drawable primitive: geometry in the mesh's space, its material (`None` = glTF default).
#[derive(Clone, Debug)]
pub struct PrimitiveData {
    /// Indexed triangles; missing normals are generated flat, and missing tangents with
    /// MikkTSpace when the material has a normal map.
    pub mesh: MeshData,
    /// Index into [`ModelData::materials`].
    pub material: Option<usize>,
    /// Minimum and maximum corners of the vertex positions, in the mesh's space (both zero for
    /// a primitive without vertices).
    pub bounds: (Vec3, Vec3),
    /// Its morph targets and skin influences, if it has either.
    pub deformation: Option<Deformation>,
    /// The mesh's default morph weights (`mesh.weights`), one per target.
    pub weights: Vec<f32>,
    /// `KHR_materials_variants`: (variant, material) for each variant that gives this primitive
    /// a material of its own (indices into [`ModelData::variants`] and [`ModelData::materials`]).
    pub variants: Vec<(usize, usize)>,
}

/// A glTF skin: its joints (as indices into [`ModelData::nodes`]) and their inverse bind
/// matrices.
#[derive(Clone, Debug, PartialEq)]
pub struct SkinDesc {
    /// The glTF skin's `name`, if it has one.
    pub name: Option<String>,
    /// The joints, as indices into [`ModelData::nodes`].
    pub joints: Vec<usize>,
    /// One per joint: from the mesh's bind space into the joint's (identity when absent).
    pub inverse_bind: Vec<Mat4>,
}

/// A light from `KHR_lights_punctual`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightDesc {
    /// The light; its position and direction come from the node that holds it.
    pub light: Light,
}

/// A node of the chosen scene, parents before children.
#[derive(Clone, Debug)]
pub struct NodeDesc {
    /// The glTF node's `name`, if it has one.
    pub name: Option<String>,
    /// Index into [`ModelData::nodes`] of the parent, `None` for scene roots.
    pub parent: Option<usize>,
    /// Local transform relative to the parent (invalid values fall back to the identity's).
    pub transform: Transform,
    /// Primitives of the node's mesh (indices into [`ModelData::primitives`]).
    pub primitives: Vec<usize>,
    /// The node's camera, if it is a valid perspective one (others are dropped with a warning).
    pub camera: Option<Camera>,
    /// The node's `KHR_lights_punctual` light, if any.
    pub light: Option<Light>,
    /// Its light's index in `KHR_lights_punctual.lights` (what animation pointers name).
    pub light_index: Option<usize>,
    /// The skin its mesh is posed by (an index into [`ModelData::skins`]).
    pub skin: Option<usize>,
    /// The node's morph weights (`node.weights`), overriding the mesh's.
    pub weights: Option<Vec<f32>>,
    /// The glTF node's index in the file (what animation channels name are indices into
    /// [`ModelData::nodes`], already mapped).
    pub gltf_index: usize,
}

/// Timings of the CPU side of a load, in seconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ParseTimings {
    /// Wall time from the start of the read until the scene is parsed (file, JSON, buffers,
    /// materials, geometry), before any image is decoded.
    pub parse: f64,
    /// Wall time of reading the images, decoding them and building their mip chains (in parallel).
    pub decode: f64,
    /// CPU seconds of the mip chains within `decode`, summed over the decoding threads.
    pub mips_cpu: f64,
}

/// Everything a glTF file's chosen scene contains, on the CPU.
#[derive(Clone, Debug)]
pub struct ModelData {
    /// The `.gltf` or `.glb` file read, as given.
    pub path: PathBuf,
    /// The chosen scene's nodes, parents before children.
    pub nodes: Vec<NodeDesc>,
    /// The primitives of the meshes the scene's nodes use (each mesh read once, shared by the
    /// nodes that use it).
    pub primitives: Vec<PrimitiveData>,
    /// Every material of the file, at its glTF index; those the scene does not use are left at
    /// the default.
    pub materials: Vec<MaterialDesc>,
    /// One per (glTF image, colour space) that materials use.
    pub images: Vec<TextureData>,
    /// The skins the scene's nodes use.
    pub skins: Vec<SkinDesc>,
    /// The animations, their node channels mapped to indices into `nodes` (clips with bad data
    /// are dropped with a warning).
    pub animations: Vec<AnimationClip>,
    /// `KHR_materials_variants`' names, in the file's order ([`PrimitiveData::variants`]).
    pub variants: Vec<String>,
    /// World-space bounds of all primitives in the scene.
    pub bounds: Option<(Vec3, Vec3)>,
    /// Where the load's CPU time went ([`parse_gltf`] fills it in; a streamed read's scene has
    /// only `parse` set).
    pub timings: ParseTimings,
}

/// What [`read_gltf`] hands over while it reads: first the scene, then each image as soon as it
/// is decoded (in any order).
#[derive(Debug)]
pub enum GltfEvent {
    /// The scene without its images ([`ModelData::images`] is empty); `images` of them follow.
    Scene {
        /// The scene, with its `images` still empty and only [`ParseTimings::parse`] set.
        data: ModelData,
        /// How many [`GltfEvent::Image`]s follow: the length [`ModelData::images`] will have.
        images: usize,
    },
    /// Image `index` (what [`TextureRef::image`] counts), decoded, with its mip chain.
    Image {
        /// Index into [`ModelData::images`].
        index: usize,
        /// The decoded image with its mip chain.
        texture: TextureData,
    },
}

/// Reads and validates a `.gltf` or `.glb` file and its default scene (or `scene` when given),
/// with every image decoded.
pub fn parse_gltf(path: &Path, scene: Option<usize>) -> Result<ModelData, GltfError> {
    let parsed = std::sync::Mutex::new(None);
    let images = std::sync::Mutex::new(Vec::new());
    let timings = read_gltf(path, scene, &|event| {
        match event {
            GltfEvent::Scene { data, images: count } => {
                if let Ok(mut images) = images.lock() {
                    images.resize_with(count, || None);
                }
                if let Ok(mut parsed) = parsed.lock() {
                    *parsed = Some(data);
                }
            }
            GltfEvent::Image { index, texture } => {
                if let Ok(mut images) = images.lock() {
                    images[index] = Some(texture);
                }
            }
        }
        true
    })?;
    let missing = || GltfError { file: path.to_path_buf(), location: "images".into(), message: "not decoded".into() };
    let mut data = parsed.into_inner().ok().flatten().ok_or_else(missing)?;
    data.images =
        images.into_inner().unwrap_or_default().into_iter().collect::<Option<Vec<_>>>().ok_or_else(missing)?;
    data.timings = timings;
    Ok(data)
}

/// Reads and validates a `.gltf` or `.glb` file and its default scene (or `scene` when given),
/// handing the scene to `sink` once it is parsed and then each image as soon as it is decoded
/// (on all cores), so that a caller can upload images while the rest decode. `sink` returns
/// false to stop early. Returns the timings; the first error stops the read.
pub fn read_gltf(
    path: &Path,
    scene: Option<usize>,
    sink: &(dyn Fn(GltfEvent) -> bool + Sync),
) -> Result<ParseTimings, GltfError> {
    let start = std::time::Instant::now();
    let ctx = file::Ctx { file: path };
    let bytes = file::read_file(&ctx, "file", path)?;
    read_gltf_bytes(path, bytes, scene, start, sink)
}

/// [`parse_gltf`] of a file's bytes already in memory (`path` names it in errors, and external
/// URIs resolve beside it): how the built-in generated figures load.
pub fn parse_gltf_bytes(path: &Path, bytes: Vec<u8>, scene: Option<usize>) -> Result<ModelData, GltfError> {
    let parsed = std::sync::Mutex::new(None);
    let timings = read_gltf_bytes(path, bytes, scene, std::time::Instant::now(), &|event| {
        if let (GltfEvent::Scene { data, .. }, Ok(mut parsed)) = (event, parsed.lock()) {
            *parsed = Some(data);
        }
        true
    })?;
    let mut data = parsed.into_inner().ok().flatten().ok_or_else(|| GltfError {
        file: path.to_path_buf(),
        location: "file".into(),
        message: "not parsed".into(),
    })?;
    if !data.materials.iter().all(|m| m.textures.iter().all(Option::is_none)) {
        return Err(GltfError {
            file: path.to_path_buf(),
            location: "images".into(),
            message: "in-memory files have no images".into(),
        });
    }
    data.timings = timings;
    Ok(data)
}

fn read_gltf_bytes(
    path: &Path,
    bytes: Vec<u8>,
    scene: Option<usize>,
    start: std::time::Instant,
    sink: &(dyn Fn(GltfEvent) -> bool + Sync),
) -> Result<ParseTimings, GltfError> {
    let ctx = file::Ctx { file: path };
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let file_len = bytes.len();
    let is_glb = bytes.starts_with(b"glTF");
    let (json_range, bin_range) = if is_glb { file::parse_glb(&ctx, &bytes)? } else { (0..file_len, None) };
    let lenient::Parsed { root, animations } = lenient::parse_root(&ctx, &bytes[json_range])?;
    // The BIN chunk keeps the file's own allocation (moved to its front, not copied), so a large
    // .glb is held once.
    let bin = bin_range.map(|range| {
        let mut bin = bytes;
        bin.truncate(range.end);
        bin.drain(..range.start);
        bin
    });
    check_extensions(&ctx, &root)?;

    // Only what the scene draws is read: a buffer or material nothing uses cannot fail the load.
    let uses = scene::scene_uses(&root, scene, &animation::accessors(&animations));
    let (buffers, read_bytes) = file::load_buffers(&ctx, &root, bin, &base, file_len, &uses.buffers)?;
    let file_bytes = read_bytes as usize;
    let budget = file_bytes.saturating_mul(accessor::GEOMETRY_EXPANSION).max(accessor::MIN_GEOMETRY_BUDGET);
    let doc = accessor::Document { ctx: file::Ctx { file: path }, root, buffers, budget: std::cell::Cell::new(budget) };

    // Materials first (primitives need to know which have normal maps).
    let mut image_uses = material::ImageUses::default();
    let materials = (0..doc.root.materials.len())
        .map(|i| {
            if uses.materials[i] {
                material::material_desc(&doc, &mut image_uses, i)
            } else {
                Ok(MaterialDesc::default())
            }
        })
        .collect::<Result<Vec<_>, _>>()?;
    let scene::SceneNodes { nodes, primitives, bounds, skins } = scene::read_scene(&doc, scene, &materials)?;
    let animations = animation::read_animations(&doc, &animations, &nodes, &primitives);
    let parse_time = start.elapsed().as_secs_f64();

    // Images, decoded in parallel.
    let decode_start = std::time::Instant::now();
    let jobs = images::image_jobs(&doc, &image_uses.uses, &base, file_bytes)?;
    let mut timings = ParseTimings { parse: parse_time, decode: 0.0, mips_cpu: 0.0 };
    let data = ModelData {
        path: path.to_path_buf(),
        nodes,
        primitives,
        materials,
        images: Vec::new(),
        skins,
        animations,
        variants: variants::variant_names(&doc),
        bounds,
        timings,
    };
    if sink(GltfEvent::Scene { data, images: jobs.len() }) {
        timings.mips_cpu = images::decode_images(&jobs, &ctx, sink)?;
    }
    timings.decode = decode_start.elapsed().as_secs_f64();
    Ok(timings)
}

/// Unsupported required extensions are an error; unsupported used ones a warning.
fn check_extensions(ctx: &file::Ctx, root: &json::Root) -> Result<(), GltfError> {
    for ext in &root.extensions_required {
        if !SUPPORTED_EXTENSIONS.contains(&ext.as_str()) {
            return Err(ctx.err("extensionsRequired", format!("required extension {ext} is not supported")));
        }
    }
    for ext in &root.extensions_used {
        if !SUPPORTED_EXTENSIONS.contains(&ext.as_str()) {
            log::warn!("{}: extension {ext} is not supported and is ignored", ctx.file.display());
        }
    }
    Ok(())
}
