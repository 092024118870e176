//! glTF 2.0 (`.gltf` with external or data-URI buffers and images, and `.glb`) to CPU-side model
//! data, with every index, range and size checked before use.
//!
//! The `gltf` crate supplies the JSON schema (`gltf::json`); everything that reads bytes is here:
//! GLB chunks, URIs (resolved inside the model's folder only), accessors (checked arithmetic,
//! strides, sparse substitution, normalised integers), and images (sizes checked from their headers
//! against the file's size, then decoded in parallel under the decoders' size and allocation
//! limits). Nothing here touches the GPU; [`super::model`] uploads and spawns the result.

use std::collections::HashSet;
use std::path::{Component, Path, PathBuf};

use glam::{Mat4, Quat, Vec3};
use gltf::json;
use gltf::json::validation::Checked;

use super::shapes::MeshData;
use super::texture::{Filter, SamplerSettings, TextureData, WrapMode};
use crate::ecs::{AlphaMode, UvTransform};
use crate::render::uniforms::Vertex;

/// A problem with a model file: the file, where in it (a glTF JSON path such as `accessors[3]`),
/// and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}: {location}: {message}", file.display())]
pub struct GltfError {
    pub file: PathBuf,
    pub location: String,
    pub message: String,
}

/// Extensions the loader implements; other used extensions are ignored with a warning, other
/// required ones are an error.
pub const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_materials_unlit",
    "KHR_texture_transform",
    "KHR_mesh_quantization",
];

/// Largest file the loader reads (buffers and images included, each).
pub const MAX_FILE_BYTES: u64 = 2 << 30;
/// Largest decoded image side; bigger declared sizes are refused before decoding.
pub const MAX_IMAGE_SIDE: u32 = 16384;

/// A texture reference inside a material: which image, how it is sampled and transformed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    pub image: usize,
    pub uv_set: u32,
    pub sampler: SamplerSettings,
    pub transform: UvTransform,
}

/// A glTF material: the component with its factors (texture slots empty until upload) and, per
/// slot, the image it samples.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct MaterialDesc {
    pub name: Option<String>,
    pub material: crate::ecs::PbrMaterial,
    /// Base colour, metallic-roughness, normal, occlusion, emissive.
    pub textures: [Option<TextureRef>; 5],
}

/// One drawable primitive: geometry in the mesh's space, its material (`None` = glTF default).
#[derive(Clone, Debug)]
pub struct PrimitiveData {
    pub mesh: MeshData,
    pub material: Option<usize>,
    pub bounds: (Vec3, Vec3),
}

/// A light from `KHR_lights_punctual`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightDesc {
    pub light: crate::ecs::Light,
}

/// A node of the chosen scene, parents before children.
#[derive(Clone, Debug)]
pub struct NodeDesc {
    pub name: Option<String>,
    /// Index into [`ModelData::nodes`] of the parent, `None` for scene roots.
    pub parent: Option<usize>,
    pub transform: crate::ecs::Transform,
    /// Primitives of the node's mesh (indices into [`ModelData::primitives`]).
    pub primitives: Vec<usize>,
    pub camera: Option<crate::ecs::Camera>,
    pub light: Option<crate::ecs::Light>,
}

/// Timings of the CPU side of a load, in seconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ParseTimings {
    pub parse: f64,
    /// Wall time of reading the images, decoding them and building their mip chains (in parallel).
    pub decode: f64,
    /// CPU seconds of the mip chains within `decode`, summed over the decoding threads.
    pub mips_cpu: f64,
}

/// Everything a glTF file's chosen scene contains, on the CPU.
#[derive(Clone, Debug)]
pub struct ModelData {
    pub path: PathBuf,
    pub nodes: Vec<NodeDesc>,
    pub primitives: Vec<PrimitiveData>,
    pub materials: Vec<MaterialDesc>,
    /// One per (glTF image, colour space) that materials use.
    pub images: Vec<TextureData>,
    /// World-space bounds of all primitives in the scene.
    pub bounds: Option<(Vec3, Vec3)>,
    pub timings: ParseTimings,
}

struct Ctx<'a> {
    file: &'a Path,
}

impl Ctx<'_> {
    fn err(&self, location: impl Into<String>, message: impl Into<String>) -> GltfError {
        GltfError { file: self.file.to_path_buf(), location: location.into(), message: message.into() }
    }
}

fn read_file(ctx: &Ctx, location: &str, path: &Path) -> Result<Vec<u8>, GltfError> {
    let meta = std::fs::metadata(path).map_err(|e| ctx.err(location, format!("{}: {e}", path.display())))?;
    if !meta.is_file() {
        return Err(ctx.err(location, format!("{} is not a file", path.display())));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(ctx.err(
            location,
            format!("{} is {} bytes, over the {} byte limit", path.display(), meta.len(), MAX_FILE_BYTES),
        ));
    }
    std::fs::read(path).map_err(|e| ctx.err(location, format!("{}: {e}", path.display())))
}

/// Splits a GLB container into its JSON and optional BIN chunk (glTF 2.0 spec, section 4.4).
fn parse_glb<'a>(ctx: &Ctx, bytes: &'a [u8]) -> Result<(&'a [u8], Option<&'a [u8]>), GltfError> {
    let u32_at = |offset: usize| -> Option<u32> {
        bytes.get(offset..offset.checked_add(4)?).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let header = |m: &str| ctx.err("GLB header", m.to_string());
    if bytes.len() < 12 {
        return Err(header(&format!("file is {} bytes, shorter than the 12-byte header", bytes.len())));
    }
    if &bytes[0..4] != b"glTF" {
        return Err(header("magic is not 'glTF'"));
    }
    let version = u32_at(4).unwrap_or(0);
    if version != 2 {
        return Err(header(&format!("version {version} (only 2 is supported)")));
    }
    let length = u32_at(8).unwrap_or(0) as usize;
    if length > bytes.len() {
        return Err(header(&format!("declares {length} bytes but the file has {}", bytes.len())));
    }
    let bytes = &bytes[..length];
    let mut offset = 12usize;
    let mut chunks = Vec::new();
    while offset < bytes.len() {
        let location = format!("GLB chunk {}", chunks.len());
        let (Some(chunk_len), Some(kind)) = (u32_at(offset), u32_at(offset + 4)) else {
            return Err(ctx.err(location, "truncated chunk header"));
        };
        let start = offset + 8;
        let end = start
            .checked_add(chunk_len as usize)
            .filter(|&e| e <= bytes.len())
            .ok_or_else(|| ctx.err(&location, format!("chunk length {chunk_len} runs past the end of the file")))?;
        chunks.push((kind, &bytes[start..end]));
        // Chunks are 4-byte aligned.
        offset = end.div_ceil(4) * 4;
    }
    const JSON: u32 = 0x4E4F_534A;
    const BIN: u32 = 0x004E_4942;
    let json = match chunks.first() {
        Some((JSON, data)) => *data,
        Some(_) => return Err(ctx.err("GLB chunk 0", "the first chunk is not JSON")),
        None => return Err(ctx.err("GLB", "no JSON chunk")),
    };
    let bin = chunks.get(1).filter(|(kind, _)| *kind == BIN).map(|(_, d)| *d);
    Ok((json, bin))
}

/// Resolves a relative URI inside `base`: percent-decoded, no absolute paths, no `..`, no schemes.
fn resolve_uri(ctx: &Ctx, location: &str, base: &Path, uri: &str) -> Result<PathBuf, GltfError> {
    let decoded = percent_encoding::percent_decode_str(uri)
        .decode_utf8()
        .map_err(|_| ctx.err(location, format!("URI '{uri}' is not valid UTF-8 once percent-decoded")))?;
    if decoded.is_empty() {
        return Err(ctx.err(location, "empty URI"));
    }
    if let Some(colon) = decoded.find(':')
        && !decoded[..colon].contains('/')
    {
        return Err(ctx.err(location, format!("URI '{uri}' has a scheme; only relative paths and data: URIs are read")));
    }
    let relative = Path::new(decoded.as_ref());
    let mut resolved = base.to_path_buf();
    for component in relative.components() {
        match component {
            Component::Normal(part) => resolved.push(part),
            Component::CurDir => {}
            Component::ParentDir | Component::RootDir | Component::Prefix(_) => {
                return Err(ctx.err(location, format!("URI '{uri}' leaves the model's folder")));
            }
        }
    }
    Ok(resolved)
}

/// Decodes `data:[<media type>][;base64],<data>`.
fn decode_data_uri(ctx: &Ctx, location: &str, uri: &str) -> Result<Vec<u8>, GltfError> {
    use base64::Engine as _;
    let rest = &uri["data:".len()..];
    let (meta, data) =
        rest.split_once(',').ok_or_else(|| ctx.err(location, "data: URI without a ',' before its data"))?;
    if !meta.ends_with(";base64") {
        return Err(ctx.err(location, "data: URI is not base64-encoded"));
    }
    base64::engine::general_purpose::STANDARD
        .decode(data.trim())
        .map_err(|e| ctx.err(location, format!("data: URI is not valid base64: {e}")))
}

/// The bytes a URI names (data: URI or a file inside `base`).
fn load_uri(ctx: &Ctx, location: &str, base: &Path, uri: &str) -> Result<Vec<u8>, GltfError> {
    if uri.starts_with("data:") {
        decode_data_uri(ctx, location, uri)
    } else {
        let path = resolve_uri(ctx, location, base, uri)?;
        read_file(ctx, location, &path)
    }
}

fn component_size(c: json::accessor::ComponentType) -> usize {
    use json::accessor::ComponentType::*;
    match c {
        I8 | U8 => 1,
        I16 | U16 => 2,
        U32 | F32 => 4,
    }
}

fn type_components(t: json::accessor::Type) -> usize {
    use json::accessor::Type::*;
    match t {
        Scalar => 1,
        Vec2 => 2,
        Vec3 => 3,
        Vec4 | Mat2 => 4,
        Mat3 => 9,
        Mat4 => 16,
    }
}

/// One component read as f32: floats as they are, integers normalised when asked (glTF 3.11).
fn read_component(bytes: &[u8], c: json::accessor::ComponentType, normalized: bool) -> f32 {
    use json::accessor::ComponentType::*;
    match c {
        F32 => f32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]),
        U8 if normalized => bytes[0] as f32 / 255.0,
        U8 => bytes[0] as f32,
        I8 if normalized => (bytes[0] as i8 as f32 / 127.0).max(-1.0),
        I8 => bytes[0] as i8 as f32,
        U16 if normalized => u16::from_le_bytes([bytes[0], bytes[1]]) as f32 / 65535.0,
        U16 => u16::from_le_bytes([bytes[0], bytes[1]]) as f32,
        I16 if normalized => (i16::from_le_bytes([bytes[0], bytes[1]]) as f32 / 32767.0).max(-1.0),
        I16 => i16::from_le_bytes([bytes[0], bytes[1]]) as f32,
        U32 => u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]) as f32,
    }
}

fn read_index(bytes: &[u8], c: json::accessor::ComponentType) -> Option<u32> {
    use json::accessor::ComponentType::*;
    match c {
        U8 => Some(bytes[0] as u32),
        U16 => Some(u16::from_le_bytes([bytes[0], bytes[1]]) as u32),
        U32 => Some(u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]])),
        _ => None,
    }
}

struct Document<'a> {
    ctx: Ctx<'a>,
    root: json::Root,
    buffers: Vec<std::sync::Arc<Vec<u8>>>,
    /// Bytes the geometry may still allocate: a multiple of what the file holds, shared by every
    /// accessor read, index list and vertex expansion, so no layout of the file can make the
    /// loader allocate much more than its real size.
    budget: std::cell::Cell<usize>,
}

/// A validated slice of a buffer view: `count` elements of `elem_size` bytes, `stride` apart.
struct Strided<'a> {
    data: &'a [u8],
    stride: usize,
    elem_size: usize,
    count: usize,
}

impl Strided<'_> {
    fn element(&self, i: usize) -> &[u8] {
        &self.data[i * self.stride..i * self.stride + self.elem_size]
    }
}

/// How many times the file's own bytes the decoded geometry may take (vertices grow from 12-byte
/// positions to 72-byte vertices, and generated normals or tangents unweld them).
const GEOMETRY_EXPANSION: usize = 64;
/// Geometry budget for tiny files.
const MIN_GEOMETRY_BUDGET: usize = 64 << 20;
/// Total decoded image memory (RGBA8 with mips) allowed, at least.
const MIN_IMAGE_BUDGET: u64 = 2 << 30;

impl Document<'_> {
    /// Takes `bytes` from the geometry budget, or fails naming `location`.
    fn spend(&self, location: &str, bytes: usize) -> Result<(), GltfError> {
        let left = self.budget.get();
        if bytes > left {
            return Err(self.ctx.err(location, "the model expands to more memory than the file's size justifies"));
        }
        self.budget.set(left - bytes);
        Ok(())
    }

    /// The bytes of `count` elements read through buffer view `view` at `offset`, every range checked.
    fn view_slice(
        &self,
        location: &str,
        view_index: usize,
        offset: u64,
        count: usize,
        elem_size: usize,
        allow_stride: bool,
    ) -> Result<Strided<'_>, GltfError> {
        let ctx = &self.ctx;
        let view = self
            .root
            .buffer_views
            .get(view_index)
            .ok_or_else(|| ctx.err(location, format!("bufferView {view_index} does not exist")))?;
        let vloc = format!("bufferViews[{view_index}]");
        let buffer = self
            .buffers
            .get(view.buffer.value())
            .ok_or_else(|| ctx.err(&vloc, format!("buffer {} does not exist", view.buffer.value())))?;
        let view_offset = view.byte_offset.map(|o| o.0).unwrap_or(0);
        let view_len = view.byte_length.0;
        let view_end = view_offset.checked_add(view_len).filter(|&e| e <= buffer.len() as u64).ok_or_else(|| {
            ctx.err(
                &vloc,
                format!(
                    "byteOffset {view_offset} + byteLength {view_len} exceeds buffers[{}] ({} bytes)",
                    view.buffer.value(),
                    buffer.len()
                ),
            )
        })?;
        let stride = match view.byte_stride {
            Some(s) if allow_stride => {
                if s.0 < elem_size {
                    return Err(ctx.err(
                        &vloc,
                        format!("byteStride {} is smaller than the {elem_size}-byte element of {location}", s.0),
                    ));
                }
                if !(4..=252).contains(&s.0) || s.0 % 4 != 0 {
                    return Err(ctx.err(&vloc, format!("byteStride {} is not a multiple of 4 in 4..=252", s.0)));
                }
                s.0
            }
            _ => elem_size,
        };
        let needed = (count as u64)
            .checked_sub(1)
            .and_then(|n| n.checked_mul(stride as u64))
            .and_then(|n| n.checked_add(elem_size as u64))
            .and_then(|n| n.checked_add(offset));
        match needed {
            Some(n) if n <= view_len => {}
            _ => {
                return Err(ctx.err(
                    location,
                    format!("byteOffset + count × stride exceeds {vloc} ({offset} + {count} × {stride} > {view_len})"),
                ));
            }
        }
        let start = (view_offset + offset) as usize;
        Ok(Strided { data: &buffer[start..view_end as usize], stride, elem_size, count })
    }

    fn accessor(&self, index: usize, location: &str) -> Result<(&json::Accessor, String), GltfError> {
        let loc = format!("accessors[{index}]");
        let acc = self
            .root
            .accessors
            .get(index)
            .ok_or_else(|| self.ctx.err(location, format!("accessor {index} does not exist")))?;
        Ok((acc, loc))
    }

    /// Reads accessor `index` as `components` f32 per element (normalising integers as declared),
    /// with sparse substitution. `allowed` lists the element types the caller accepts.
    fn read_floats(
        &self,
        index: usize,
        location: &str,
        allowed_types: &[json::accessor::Type],
    ) -> Result<(Vec<f32>, usize), GltfError> {
        let ctx = &self.ctx;
        let (acc, loc) = self.accessor(index, location)?;
        let Checked::Valid(json::accessor::GenericComponentType(ctype)) = acc.component_type else {
            return Err(ctx.err(&loc, "invalid componentType"));
        };
        let Checked::Valid(atype) = acc.type_ else { return Err(ctx.err(&loc, "invalid type")) };
        if !allowed_types.contains(&atype) {
            return Err(ctx.err(&loc, format!("type {atype:?} where {location} needs one of {allowed_types:?}")));
        }
        let count = usize::try_from(acc.count.0).map_err(|_| ctx.err(&loc, "count does not fit in memory"))?;
        if count == 0 {
            return Err(ctx.err(&loc, "count is 0 (must be at least 1)"));
        }
        let comps = type_components(atype);
        let csize = component_size(ctype);
        let elem_size = comps * csize;
        // Bound the allocation by what the file holds, whatever count says.
        let bytes = count.checked_mul(comps * 4).ok_or_else(|| ctx.err(&loc, format!("count {count} overflows")))?;
        self.spend(&loc, bytes)
            .map_err(|_| ctx.err(&loc, format!("count {count} needs more memory than the file justifies")))?;
        let mut out = vec![0.0f32; count * comps];
        if let Some(view) = acc.buffer_view {
            let offset = acc.byte_offset.map(|o| o.0).unwrap_or(0);
            let s = self.view_slice(&loc, view.value(), offset, count, elem_size, true)?;
            for i in 0..count {
                let e = s.element(i);
                for c in 0..comps {
                    out[i * comps + c] = read_component(&e[c * csize..], ctype, acc.normalized);
                }
            }
        } else if acc.sparse.is_none() {
            return Err(ctx.err(&loc, "neither bufferView nor sparse: no data"));
        }
        if let Some(sparse) = &acc.sparse {
            let sloc = format!("{loc}.sparse");
            let scount = usize::try_from(sparse.count.0).unwrap_or(usize::MAX);
            if scount == 0 || scount > count {
                return Err(ctx.err(&sloc, format!("count {scount} is outside 1..={count}")));
            }
            let Checked::Valid(json::accessor::IndexComponentType(itype)) = sparse.indices.component_type else {
                return Err(ctx.err(format!("{sloc}.indices"), "invalid componentType"));
            };
            let isize_ = component_size(itype);
            let idx = self.view_slice(
                &format!("{sloc}.indices"),
                sparse.indices.buffer_view.value(),
                sparse.indices.byte_offset.0,
                scount,
                isize_,
                false,
            )?;
            let vals = self.view_slice(
                &format!("{sloc}.values"),
                sparse.values.buffer_view.value(),
                sparse.values.byte_offset.0,
                scount,
                elem_size,
                false,
            )?;
            for k in 0..idx.count {
                let target = read_index(idx.element(k), itype)
                    .ok_or_else(|| ctx.err(format!("{sloc}.indices"), "componentType must be unsigned"))?
                    as usize;
                if target >= count {
                    return Err(ctx.err(format!("{sloc}.indices"), format!("index {target} is past count {count}")));
                }
                let e = vals.element(k);
                for c in 0..comps {
                    out[target * comps + c] = read_component(&e[c * csize..], ctype, acc.normalized);
                }
            }
        }
        Ok((out, comps))
    }

    /// Reads an index accessor (unsigned scalar) as u32.
    fn read_indices(&self, index: usize, location: &str) -> Result<Vec<u32>, GltfError> {
        let ctx = &self.ctx;
        let (acc, loc) = self.accessor(index, location)?;
        let Checked::Valid(json::accessor::GenericComponentType(ctype)) = acc.component_type else {
            return Err(ctx.err(&loc, "invalid componentType"));
        };
        use json::accessor::ComponentType::*;
        if !matches!(ctype, U8 | U16 | U32) || acc.type_ != Checked::Valid(json::accessor::Type::Scalar) {
            return Err(ctx.err(&loc, "indices must be unsigned scalars"));
        }
        if acc.sparse.is_some() {
            // Sparse index data is legal but unheard of; read it through the float path.
            let (values, _) = self.read_floats(index, location, &[json::accessor::Type::Scalar])?;
            return Ok(values.into_iter().map(|v| v as u32).collect());
        }
        let count = usize::try_from(acc.count.0).map_err(|_| ctx.err(&loc, "count does not fit in memory"))?;
        if count == 0 {
            return Err(ctx.err(&loc, "count is 0 (must be at least 1)"));
        }
        self.spend(&loc, count.saturating_mul(4))?;
        let view = acc.buffer_view.ok_or_else(|| ctx.err(&loc, "index accessor without bufferView"))?;
        let csize = component_size(ctype);
        let s = self.view_slice(&loc, view.value(), acc.byte_offset.map(|o| o.0).unwrap_or(0), count, csize, false)?;
        Ok((0..count).map(|i| read_index(s.element(i), ctype).unwrap_or(0)).collect())
    }
}

fn sampler_settings(root: &json::Root, texture: &json::Texture) -> SamplerSettings {
    use json::texture::{MagFilter, MinFilter, WrappingMode};
    let Some(sampler) = texture.sampler.and_then(|s| root.samplers.get(s.value())) else {
        return SamplerSettings::default();
    };
    let wrap = |w: Checked<WrappingMode>| match w {
        Checked::Valid(WrappingMode::ClampToEdge) => WrapMode::ClampToEdge,
        Checked::Valid(WrappingMode::MirroredRepeat) => WrapMode::MirroredRepeat,
        _ => WrapMode::Repeat,
    };
    let mag_filter = match sampler.mag_filter {
        Some(Checked::Valid(MagFilter::Nearest)) => Filter::Nearest,
        _ => Filter::Linear,
    };
    let (min_filter, mipmap_filter) = match sampler.min_filter {
        Some(Checked::Valid(MinFilter::Nearest)) => (Filter::Nearest, None),
        Some(Checked::Valid(MinFilter::Linear)) => (Filter::Linear, None),
        Some(Checked::Valid(MinFilter::NearestMipmapNearest)) => (Filter::Nearest, Some(Filter::Nearest)),
        Some(Checked::Valid(MinFilter::LinearMipmapNearest)) => (Filter::Linear, Some(Filter::Nearest)),
        Some(Checked::Valid(MinFilter::NearestMipmapLinear)) => (Filter::Nearest, Some(Filter::Linear)),
        _ => (Filter::Linear, Some(Filter::Linear)),
    };
    SamplerSettings {
        wrap_u: wrap(sampler.wrap_s),
        wrap_v: wrap(sampler.wrap_t),
        mag_filter,
        min_filter,
        mipmap_filter,
    }
}

/// Which images each colour space needs: (glTF image index, sRGB) → index into `ModelData::images`.
#[derive(Default)]
struct ImageUses {
    uses: Vec<(usize, bool)>,
    index: std::collections::HashMap<(usize, bool), usize>,
}

impl ImageUses {
    fn slot(&mut self, image: usize, srgb: bool) -> usize {
        *self.index.entry((image, srgb)).or_insert_with(|| {
            self.uses.push((image, srgb));
            self.uses.len() - 1
        })
    }
}

fn texture_ref(
    doc: &Document,
    uses: &mut ImageUses,
    location: &str,
    index: usize,
    tex_coord: u32,
    ext: Option<&json::extensions::texture::Info>,
    srgb: bool,
) -> Result<TextureRef, GltfError> {
    let root = &doc.root;
    let texture =
        root.textures.get(index).ok_or_else(|| doc.ctx.err(location, format!("texture {index} does not exist")))?;
    let image = texture.source.value();
    if image >= root.images.len() {
        return Err(doc.ctx.err(format!("textures[{index}]"), format!("image {image} does not exist")));
    }
    let mut uv_set = tex_coord;
    let mut transform = UvTransform::default();
    if let Some(t) = ext.and_then(|e| e.texture_transform.as_ref()) {
        transform = UvTransform { offset: t.offset.0, rotation: t.rotation.0, scale: t.scale.0 };
        if let Some(tc) = t.tex_coord {
            uv_set = tc;
        }
    }
    if uv_set > 1 {
        log::warn!("{}: {location}: TEXCOORD_{uv_set} is not supported; using TEXCOORD_0", doc.ctx.file.display());
        uv_set = 0;
    }
    Ok(TextureRef { image: uses.slot(image, srgb), uv_set, sampler: sampler_settings(root, texture), transform })
}

fn finite_or(v: f32, default: f32) -> f32 {
    if v.is_finite() { v } else { default }
}

fn material_desc(doc: &Document, uses: &mut ImageUses, index: usize) -> Result<MaterialDesc, GltfError> {
    let m = &doc.root.materials[index];
    let loc = format!("materials[{index}]");
    let pbr = &m.pbr_metallic_roughness;
    let ext = m.extensions.as_ref();
    let mut textures = [None; 5];
    if let Some(t) = &pbr.base_color_texture {
        let l = format!("{loc}.pbrMetallicRoughness.baseColorTexture");
        textures[0] = Some(texture_ref(doc, uses, &l, t.index.value(), t.tex_coord, t.extensions.as_ref(), true)?);
    }
    if let Some(t) = &pbr.metallic_roughness_texture {
        let l = format!("{loc}.pbrMetallicRoughness.metallicRoughnessTexture");
        textures[1] = Some(texture_ref(doc, uses, &l, t.index.value(), t.tex_coord, t.extensions.as_ref(), false)?);
    }
    if let Some(t) = &m.normal_texture {
        let l = format!("{loc}.normalTexture");
        textures[2] = Some(texture_ref(doc, uses, &l, t.index.value(), t.tex_coord, None, false)?);
    }
    if let Some(t) = &m.occlusion_texture {
        let l = format!("{loc}.occlusionTexture");
        textures[3] = Some(texture_ref(doc, uses, &l, t.index.value(), t.tex_coord, None, false)?);
    }
    if let Some(t) = &m.emissive_texture {
        let l = format!("{loc}.emissiveTexture");
        textures[4] = Some(texture_ref(doc, uses, &l, t.index.value(), t.tex_coord, t.extensions.as_ref(), true)?);
    }
    let alpha_mode = match m.alpha_mode {
        Checked::Valid(json::material::AlphaMode::Mask) => {
            AlphaMode::Mask { cutoff: finite_or(m.alpha_cutoff.map(|c| c.0).unwrap_or(0.5), 0.5) }
        }
        Checked::Valid(json::material::AlphaMode::Blend) => AlphaMode::Blend,
        _ => AlphaMode::Opaque,
    };
    let b = pbr.base_color_factor.0;
    let material = crate::ecs::PbrMaterial {
        base_color: b.map(|v| finite_or(v, 1.0).clamp(0.0, 1.0)),
        metallic: finite_or(pbr.metallic_factor.0, 1.0).clamp(0.0, 1.0),
        roughness: finite_or(pbr.roughness_factor.0, 1.0).clamp(0.0, 1.0),
        emissive: m.emissive_factor.0.map(|v| finite_or(v, 0.0).max(0.0)),
        emissive_strength: ext
            .and_then(|e| e.emissive_strength.as_ref())
            .map(|s| finite_or(s.emissive_strength.0, 1.0).max(0.0))
            .unwrap_or(1.0),
        normal_scale: m.normal_texture.as_ref().map(|t| finite_or(t.scale, 1.0)).unwrap_or(1.0),
        occlusion_strength: m
            .occlusion_texture
            .as_ref()
            .map(|t| finite_or(t.strength.0, 1.0).clamp(0.0, 1.0))
            .unwrap_or(1.0),
        alpha_mode,
        double_sided: m.double_sided,
        unlit: ext.is_some_and(|e| e.unlit.is_some()),
        ..crate::ecs::PbrMaterial::default()
    };
    Ok(MaterialDesc { name: m.name.clone(), material, textures })
}

/// Converts the primitive's topology to a triangle list.
fn triangulate(ctx: &Ctx, loc: &str, mode: json::mesh::Mode, indices: Vec<u32>) -> Result<Vec<u32>, GltfError> {
    use json::mesh::Mode;
    match mode {
        Mode::Triangles => {
            if indices.len() % 3 != 0 {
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
struct MikkGeometry<'a> {
    vertices: &'a mut [Vertex],
    faces: &'a [usize],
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
fn is_unwelded(mesh: &MeshData) -> bool {
    mesh.indices.len() == mesh.vertices.len() && mesh.indices.iter().enumerate().all(|(i, &v)| v as usize == i)
}

/// Largest number of triangle corners MikkTSpace may see at one position: its vertex grouping
/// recurses once per corner and compares corners pairwise, so crafted files could otherwise
/// overflow the stack or take hours.
const MAX_CORNERS_PER_POSITION: usize = 512;
/// Most triangles handed to MikkTSpace; beyond it tangents are per face.
const MAX_MIKKTSPACE_FACES: usize = 4 << 20;

/// Per-face tangents from each triangle's UV derivatives (glTF handedness: the bitangent follows
/// decreasing V), for triangles MikkTSpace did not process.
fn face_tangent(v: &[Vertex]) -> Option<[f32; 4]> {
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
fn generate_tangents(mesh: &mut MeshData, file: &Path, loc: &str) {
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
fn unweld(mesh: &MeshData) -> MeshData {
    let vertices: Vec<Vertex> = mesh.indices.iter().map(|&i| mesh.vertices[i as usize]).collect();
    let indices = (0..vertices.len() as u32).collect();
    MeshData { vertices, indices }
}

fn primitive_data(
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
            let (values, comps) = doc.read_floats(index, &attr_loc(name), types)?;
            if values.len() / comps != n {
                return Err(ctx.err(attr_loc(name), format!("{} elements but POSITION has {n}", values.len() / comps)));
            }
            Ok(Some((values, comps)))
        };
    let normals = read_matching(Semantic::Normals, "NORMAL", &[Type::Vec3])?;
    let tangents = read_matching(Semantic::Tangents, "TANGENT", &[Type::Vec4])?;
    let uv0 = read_matching(Semantic::TexCoords(0), "TEXCOORD_0", &[Type::Vec2])?;
    let uv1 = read_matching(Semantic::TexCoords(1), "TEXCOORD_1", &[Type::Vec2])?;
    let colors = read_matching(Semantic::Colors(0), "COLOR_0", &[Type::Vec3, Type::Vec4])?;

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
    let needs_tangents = material.is_some_and(|m| materials[m].textures[2].is_some());
    if tangents.is_none() && needs_tangents {
        if !is_unwelded(&mesh) {
            doc.spend(&loc, mesh.indices.len().saturating_mul(std::mem::size_of::<Vertex>()))?;
            mesh = unweld(&mesh);
        }
        generate_tangents(&mut mesh, ctx.file, &loc);
    }
    let bounds = mesh.bounds().unwrap_or((Vec3::ZERO, Vec3::ZERO));
    Ok(Some(PrimitiveData { mesh, material, bounds }))
}

fn node_transform(node: &json::Node) -> crate::ecs::Transform {
    if let Some(m) = node.matrix {
        let m = Mat4::from_cols_array(&m);
        if m.is_finite() {
            let (scale, rotation, translation) = m.to_scale_rotation_translation();
            if scale.is_finite() && rotation.is_finite() {
                return crate::ecs::Transform { translation, rotation: rotation.normalize(), scale };
            }
        }
        return crate::ecs::Transform::IDENTITY;
    }
    let t = node.translation.map(Vec3::from).filter(|v| v.is_finite()).unwrap_or(Vec3::ZERO);
    let r = node
        .rotation
        .map(|q| Quat::from_array(q.0))
        .filter(|q| q.is_finite() && q.length_squared() > 1e-12)
        .map(Quat::normalize)
        .unwrap_or(Quat::IDENTITY);
    let s = node.scale.map(Vec3::from).filter(|v| v.is_finite()).unwrap_or(Vec3::ONE);
    crate::ecs::Transform { translation: t, rotation: r, scale: s }
}

fn light_desc(light: &json::extensions::scene::khr_lights_punctual::Light) -> crate::ecs::Light {
    use json::extensions::scene::khr_lights_punctual::Type;
    let kind = match light.type_ {
        Checked::Valid(Type::Point) => crate::ecs::LightKind::Point,
        Checked::Valid(Type::Spot) => {
            let spot = light.spot.as_ref();
            crate::ecs::LightKind::Spot {
                inner_cone_angle: spot.map(|s| finite_or(s.inner_cone_angle, 0.0)).unwrap_or(0.0),
                outer_cone_angle: spot
                    .map(|s| finite_or(s.outer_cone_angle, 0.785))
                    .unwrap_or(std::f32::consts::FRAC_PI_4),
            }
        }
        _ => crate::ecs::LightKind::Directional,
    };
    crate::ecs::Light {
        kind,
        color: light.color.map(|c| finite_or(c, 1.0).max(0.0)),
        intensity: finite_or(light.intensity, 1.0).max(0.0),
        range: light.range.filter(|r| r.is_finite() && *r > 0.0),
    }
}

/// The most bytes one decoded image may take (RGBA8 at 16384×8192, or RGB at 16384²).
const MAX_DECODED_BYTES: u64 = 2 * (MAX_IMAGE_SIDE as u64) * (MAX_IMAGE_SIDE as u64);

/// Decodes one image and builds its mip chain; also returns the mip chain's CPU seconds.
fn decode_image(bytes: &[u8], srgb: bool) -> Result<(TextureData, f64), String> {
    let jpeg = if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) { decode_jpeg_rgba(bytes)? } else { None };
    let (width, height, rgba8) = match jpeg {
        Some(decoded) => decoded,
        None => {
            let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
                .with_guessed_format()
                .map_err(|e| e.to_string())?;
            let mut limits = image::Limits::default();
            limits.max_image_width = Some(MAX_IMAGE_SIDE);
            limits.max_image_height = Some(MAX_IMAGE_SIDE);
            limits.max_alloc = Some(MAX_DECODED_BYTES);
            reader.limits(limits);
            let image = reader.decode().map_err(|e| e.to_string())?.into_rgba8();
            let (width, height) = image.dimensions();
            (width, height, image.into_raw())
        }
    };
    if width == 0 || height == 0 {
        return Err(format!("the image is {width}x{height}"));
    }
    let mut texture = TextureData::new(width, height, rgba8, srgb);
    // The mip chain is built here, on the decoding threads, off the upload path.
    let start = std::time::Instant::now();
    texture.build_mips();
    Ok((texture, start.elapsed().as_secs_f64()))
}

/// A JPEG decoded straight to RGBA8, which saves the RGB buffer and the conversion pass of the
/// `image` crate's path, for the colour spaces the decoder converts to RGBA itself (YCbCr, grey,
/// CMYK, YCCK); `None` for the others (a JPEG stored as RGB), which take the `image` path.
fn decode_jpeg_rgba(bytes: &[u8]) -> Result<Option<(u32, u32, Vec<u8>)>, String> {
    use zune_core::bytestream::ZCursor;
    use zune_core::colorspace::ColorSpace;
    let options = zune_core::options::DecoderOptions::default()
        .set_strict_mode(false)
        .set_max_width(MAX_IMAGE_SIDE as usize)
        .set_max_height(MAX_IMAGE_SIDE as usize)
        .jpeg_set_out_colorspace(ColorSpace::RGBA);
    let mut decoder = zune_jpeg::JpegDecoder::new_with_options(ZCursor::new(bytes), options);
    decoder.decode_headers().map_err(|e| e.to_string())?;
    let input = decoder.input_colorspace().ok_or("the JPEG has no frame header")?;
    if !matches!(input, ColorSpace::YCbCr | ColorSpace::Luma | ColorSpace::CMYK | ColorSpace::YCCK) {
        return Ok(None);
    }
    let (width, height) = decoder.dimensions().ok_or("the JPEG has no frame header")?;
    let size = decoder.output_buffer_size().ok_or("the JPEG's size overflows")?;
    if decoder.output_colorspace() != Some(ColorSpace::RGBA) || size != width * height * 4 {
        return Err(format!("the JPEG decodes to {:?}, not RGBA", decoder.output_colorspace()));
    }
    if size as u64 > MAX_DECODED_BYTES {
        return Err(format!("a {width}x{height} image needs more than {MAX_DECODED_BYTES} bytes"));
    }
    let mut rgba8 = vec![0u8; size];
    decoder.decode_into(&mut rgba8).map_err(|e| e.to_string())?;
    Ok(Some((width as u32, height as u32, rgba8)))
}

/// An encoded image to decode: its glTF location (for errors), bytes and colour space.
struct ImageJob {
    location: String,
    bytes: Vec<u8>,
    srgb: bool,
}

/// Decodes images on all cores (the work is split by image), handing each to `sink` as soon as
/// it is ready; returns the CPU seconds of the mip chains. Images are taken in index order, so
/// when several are bad the one reported (the lowest index) does not depend on timing.
fn decode_images(jobs: &[ImageJob], ctx: &Ctx, sink: &(dyn Fn(GltfEvent) -> bool + Sync)) -> Result<f64, GltfError> {
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(2).min(jobs.len().max(1));
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let first_error: std::sync::Mutex<Option<(usize, String)>> = std::sync::Mutex::new(None);
    let mips_cpu = std::sync::Mutex::new(0.0f64);
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                while !stop.load(Ordering::Relaxed) {
                    let index = next.fetch_add(1, Ordering::Relaxed);
                    let Some(job) = jobs.get(index) else { break };
                    // A decoder bug must not take the loader down with it.
                    let decoded = std::panic::catch_unwind(|| decode_image(&job.bytes, job.srgb))
                        .unwrap_or_else(|_| Err("the image decoder panicked".to_string()));
                    match decoded {
                        Ok((texture, seconds)) => {
                            if let Ok(mut total) = mips_cpu.lock() {
                                *total += seconds;
                            }
                            if !sink(GltfEvent::Image { index, texture }) {
                                stop.store(true, Ordering::Relaxed);
                            }
                        }
                        Err(message) => {
                            stop.store(true, Ordering::Relaxed);
                            if let Ok(mut first) = first_error.lock()
                                && first.as_ref().is_none_or(|(i, _)| index < *i)
                            {
                                *first = Some((index, message));
                            }
                        }
                    }
                }
            });
        }
    });
    match first_error.into_inner().ok().flatten() {
        Some((index, message)) => Err(ctx.err(&jobs[index].location, format!("cannot decode image: {message}"))),
        None => Ok(mips_cpu.into_inner().unwrap_or(0.0)),
    }
}

/// What [`read_gltf`] hands over while it reads: first the scene, then each image as soon as it
/// is decoded (in any order).
#[derive(Debug)]
pub enum GltfEvent {
    /// The scene without its images ([`ModelData::images`] is empty); `images` of them follow.
    Scene { data: ModelData, images: usize },
    /// Image `index` (what [`TextureRef::image`] counts), decoded, with its mip chain.
    Image { index: usize, texture: TextureData },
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
    let ctx = Ctx { file: path };
    let bytes = read_file(&ctx, "file", path)?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let is_glb = bytes.starts_with(b"glTF");
    let (json_bytes, bin) = if is_glb { parse_glb(&ctx, &bytes)? } else { (bytes.as_slice(), None) };
    let root = json::Root::from_slice(json_bytes).map_err(|e| ctx.err("JSON", e.to_string()))?;

    for ext in &root.extensions_required {
        if !SUPPORTED_EXTENSIONS.contains(&ext.as_str()) {
            return Err(ctx.err("extensionsRequired", format!("required extension {ext} is not supported")));
        }
    }
    for ext in &root.extensions_used {
        if !SUPPORTED_EXTENSIONS.contains(&ext.as_str()) {
            log::warn!("{}: extension {ext} is not supported and is ignored", path.display());
        }
    }

    let mut buffers = Vec::with_capacity(root.buffers.len());
    let mut loaded: std::collections::HashMap<String, std::sync::Arc<Vec<u8>>> = std::collections::HashMap::new();
    let bin = bin.map(|b| std::sync::Arc::new(b.to_vec()));
    let mut read_bytes = bytes.len() as u64;
    for (i, buffer) in root.buffers.iter().enumerate() {
        let loc = format!("buffers[{i}]");
        let data = match &buffer.uri {
            // glTF 2.0 section 4.4.3.2: only the first buffer may refer to the BIN chunk.
            None if i == 0 => bin.clone().ok_or_else(|| ctx.err(&loc, "no uri and no GLB BIN chunk"))?,
            None => return Err(ctx.err(&loc, "no uri (only buffers[0] may use the GLB BIN chunk)")),
            Some(uri) => match loaded.get(uri) {
                Some(data) => data.clone(),
                None => {
                    let data = std::sync::Arc::new(load_uri(&ctx, &loc, &base, uri)?);
                    read_bytes += data.len() as u64;
                    if read_bytes > MAX_FILE_BYTES {
                        return Err(ctx.err(&loc, format!("buffers total more than {MAX_FILE_BYTES} bytes")));
                    }
                    loaded.insert(uri.clone(), data.clone());
                    data
                }
            },
        };
        let declared = buffer.byte_length.0;
        if (data.len() as u64) < declared {
            return Err(ctx.err(&loc, format!("byteLength {declared} but only {} bytes of data", data.len())));
        }
        buffers.push(data);
    }
    let file_bytes = read_bytes as usize;
    let budget = file_bytes.saturating_mul(GEOMETRY_EXPANSION).max(MIN_GEOMETRY_BUDGET);
    let doc = Document { ctx: Ctx { file: path }, root, buffers, budget: std::cell::Cell::new(budget) };
    let root = &doc.root;

    // Materials first (primitives need to know which have normal maps).
    let mut uses = ImageUses::default();
    let materials =
        (0..root.materials.len()).map(|i| material_desc(&doc, &mut uses, i)).collect::<Result<Vec<_>, _>>()?;

    // The scene's node trees, parents before children, rejecting cycles and shared nodes.
    let scene_index = scene.or(root.scene.map(|s| s.value())).unwrap_or(0);
    let scene_nodes: Vec<usize> = match root.scenes.get(scene_index) {
        Some(s) => s.nodes.iter().map(|n| n.value()).collect(),
        None if root.scenes.is_empty() && scene.is_none() => Vec::new(),
        None => return Err(ctx.err("scene", format!("scene {scene_index} does not exist"))),
    };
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
    let mut mesh_primitives: std::collections::HashMap<usize, Vec<usize>> = std::collections::HashMap::new();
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
            if !mesh_primitives.contains_key(&mesh_index) {
                let mut list = Vec::new();
                for (pi, prim) in json_mesh.primitives.iter().enumerate() {
                    if let Some(data) = primitive_data(&doc, mesh_index, pi, prim, &materials)? {
                        primitives.push(data);
                        list.push(primitives.len() - 1);
                    }
                }
                mesh_primitives.insert(mesh_index, list);
            }
            prims = mesh_primitives[&mesh_index].clone();
        }
        let camera = match node.camera {
            Some(c) => {
                let cam = root
                    .cameras
                    .get(c.value())
                    .ok_or_else(|| ctx.err(&loc, format!("camera {} does not exist", c.value())))?;
                match &cam.perspective {
                    Some(p) if p.yfov.is_finite() && p.yfov > 0.0 && p.znear.is_finite() && p.znear > 0.0 => {
                        Some(crate::ecs::Camera {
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
    let parse_time = start.elapsed().as_secs_f64();

    // Images, decoded in parallel.
    let decode_start = std::time::Instant::now();
    let mut jobs = Vec::with_capacity(uses.uses.len());
    let mut image_bytes = 0u64;
    let mut source_bytes = file_bytes as u64;
    for &(image_index, srgb) in &uses.uses {
        let image = &root.images[image_index];
        let loc = format!("images[{image_index}]");
        let bytes = match (&image.uri, image.buffer_view) {
            (Some(uri), _) => load_uri(&ctx, &loc, &base, uri)?,
            (None, Some(view)) => {
                let len = root.buffer_views.get(view.value()).map(|v| v.byte_length.0 as usize).unwrap_or(0);
                doc.view_slice(&loc, view.value(), 0, 1, len.max(1), false)?.data[..len.max(1)].to_vec()
            }
            (None, None) => return Err(ctx.err(&loc, "neither uri nor bufferView")),
        };
        // Decoded RGBA8 plus mips, from the header alone, against the budget for the whole model.
        let (w, h) = image::ImageReader::new(std::io::Cursor::new(&bytes))
            .with_guessed_format()
            .ok()
            .and_then(|r| r.into_dimensions().ok())
            .ok_or_else(|| ctx.err(&loc, "cannot decode image: unknown format or unreadable header"))?;
        if w == 0 || h == 0 || w > MAX_IMAGE_SIDE || h > MAX_IMAGE_SIDE {
            return Err(ctx.err(&loc, format!("cannot decode image: {w}x{h} is outside 1..={MAX_IMAGE_SIDE} per side")));
        }
        image_bytes += (w as u64) * (h as u64) * 16 / 3;
        source_bytes += bytes.len() as u64;
        if source_bytes > MAX_FILE_BYTES {
            return Err(ctx.err(&loc, format!("buffers and images total more than {MAX_FILE_BYTES} bytes")));
        }
        if image_bytes > source_bytes.saturating_mul(GEOMETRY_EXPANSION as u64).max(MIN_IMAGE_BUDGET) {
            return Err(
                ctx.err(&loc, "cannot decode image: the images need more memory than the file's size justifies")
            );
        }
        jobs.push(ImageJob { location: loc, bytes, srgb });
    }
    let mut timings = ParseTimings { parse: parse_time, decode: 0.0, mips_cpu: 0.0 };
    let data =
        ModelData { path: path.to_path_buf(), nodes, primitives, materials, images: Vec::new(), bounds, timings };
    if sink(GltfEvent::Scene { data, images: jobs.len() }) {
        timings.mips_cpu = decode_images(&jobs, &ctx, sink)?;
    }
    timings.decode = decode_start.elapsed().as_secs_f64();
    Ok(timings)
}
