//! GPU resources owned by the renderer and keyed by handle: meshes and textures, each with the CPU
//! copy it was made from. Materials, keyed by entity, are in [`super::materials`].

use std::collections::HashMap;
use std::sync::Arc;

use wgpu::util::DeviceExt;

use crate::assets::{MeshData, TextureData, Vertex};
use crate::ecs::{Filter, MeshHandle, SamplerSettings, TextureHandle, WrapMode};
use crate::error::{EngineError, Result};

/// A generational slot map: freed slots are reused, and stale handles are detected.
#[derive(Debug)]
pub struct Slab<T> {
    entries: Vec<(u32, Option<T>)>,
    free: Vec<u32>,
}

impl<T> Default for Slab<T> {
    fn default() -> Self {
        Self { entries: Vec::new(), free: Vec::new() }
    }
}

impl<T> Slab<T> {
    /// Stores `value`, returning (index, generation).
    pub fn insert(&mut self, value: T) -> (u32, u32) {
        match self.free.pop() {
            Some(index) => {
                let entry = &mut self.entries[index as usize];
                entry.0 = entry.0.wrapping_add(1);
                entry.1 = Some(value);
                (index, entry.0)
            }
            None => {
                self.entries.push((0, Some(value)));
                ((self.entries.len() - 1) as u32, 0)
            }
        }
    }

    /// The value at `index`, if the slot still holds the one of `generation`.
    pub fn get(&self, index: u32, generation: u32) -> Option<&T> {
        match self.entries.get(index as usize) {
            Some((g, Some(value))) if *g == generation => Some(value),
            _ => None,
        }
    }

    /// The value at `index` for writing, if the slot still holds the one of `generation`.
    pub fn get_mut(&mut self, index: u32, generation: u32) -> Option<&mut T> {
        match self.entries.get_mut(index as usize) {
            Some((g, Some(value))) if *g == generation => Some(value),
            _ => None,
        }
    }

    /// Takes the value at `index` out and frees its slot, if it is still the one of `generation`.
    pub fn remove(&mut self, index: u32, generation: u32) -> Option<T> {
        match self.entries.get_mut(index as usize) {
            Some((g, value @ Some(_))) if *g == generation => {
                self.free.push(index);
                value.take()
            }
            _ => None,
        }
    }

    /// Number of values held.
    pub fn len(&self) -> usize {
        self.entries.len() - self.free.len()
    }

    /// Whether no values are held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The values held, in slot order.
    pub fn values(&self) -> impl Iterator<Item = &T> {
        self.entries.iter().filter_map(|(_, v)| v.as_ref())
    }

    /// A slab with every value mapped through `f`, each at the same index and generation (so
    /// handles into this one stay valid in the new one), or the first error of `f`.
    pub fn try_map<U>(&self, mut f: impl FnMut(&T) -> Result<U>) -> Result<Slab<U>> {
        let entries = self
            .entries
            .iter()
            .map(|(generation, value)| Ok((*generation, value.as_ref().map(&mut f).transpose()?)))
            .collect::<Result<_>>()?;
        Ok(Slab { entries, free: self.free.clone() })
    }
}

/// A mesh's vertex and index buffers, and the CPU data they were made from (kept so that
/// [`crate::Renderer::recover`] can rebuild them on a new device).
#[derive(Debug)]
pub struct GpuMesh {
    /// Vertex buffer: the mesh's [`Vertex`] array, at `vertices` (a posed copy's range of a
    /// buffer its source's copies share; the whole buffer for any other mesh).
    pub vertex_buffer: wgpu::Buffer,
    /// The byte range of `vertex_buffer` that holds the mesh's vertices.
    pub vertices: std::ops::Range<u64>,
    /// Index buffer: `u32` triangle-list indices.
    pub index_buffer: wgpu::Buffer,
    /// Number of indices (a multiple of 3).
    pub index_count: u32,
    /// Size of the vertex and index data on the GPU, in bytes.
    pub bytes: u64,
    /// Bounds of the vertex positions (for culling).
    pub bounds: (glam::Vec3, glam::Vec3),
    /// The CPU data the buffers were made from.
    pub source: Arc<MeshData>,
}

/// Meshes uploaded with [`crate::Renderer::add_mesh`].
#[derive(Debug, Default)]
pub struct MeshCache {
    meshes: Slab<GpuMesh>,
}

impl MeshCache {
    /// Uploads `data` (copied, for recovery) and returns its handle; an error for an empty mesh, an
    /// index count that is not a multiple of 3, or an index past the vertices.
    pub fn add(&mut self, device: &wgpu::Device, data: &MeshData) -> Result<MeshHandle> {
        if data.vertices.is_empty() || data.indices.is_empty() || !data.indices.len().is_multiple_of(3) {
            return Err(EngineError::InvalidHandle(format!(
                "a mesh needs vertices and a multiple of 3 indices (got {} vertices, {} indices)",
                data.vertices.len(),
                data.indices.len()
            )));
        }
        if let Some(bad) = data.indices.iter().find(|&&i| i as usize >= data.vertices.len()) {
            return Err(EngineError::InvalidHandle(format!(
                "mesh index {bad} is past the vertex count {}",
                data.vertices.len()
            )));
        }
        let (index, generation) = self.meshes.insert(upload_mesh(device, Arc::new(data.clone())));
        Ok(MeshHandle { index, generation })
    }

    /// A mesh whose vertices are at byte `offset` of `buffer` (a posed copy: its source's CPU
    /// data, index buffer and bounds until posed), or `None` when `source` names no mesh.
    pub(crate) fn add_view(&mut self, source: MeshHandle, buffer: wgpu::Buffer, offset: u64) -> Option<MeshHandle> {
        let src = self.get(source)?;
        let size = (src.source.vertices.len() * std::mem::size_of::<Vertex>()) as u64;
        let view = GpuMesh {
            vertex_buffer: buffer,
            vertices: offset..offset + size,
            index_buffer: src.index_buffer.clone(),
            index_count: src.index_count,
            bytes: size,
            bounds: src.bounds,
            source: src.source.clone(),
        };
        let (index, generation) = self.meshes.insert(view);
        Some(MeshHandle { index, generation })
    }

    /// Moves a view ([`Self::add_view`]) to byte `offset` of `buffer`.
    pub(crate) fn repoint(&mut self, handle: MeshHandle, buffer: wgpu::Buffer, offset: u64) {
        if let Some(mesh) = self.meshes.get_mut(handle.index, handle.generation) {
            let size = mesh.vertices.end - mesh.vertices.start;
            mesh.vertex_buffer = buffer;
            mesh.vertices = offset..offset + size;
        }
    }

    /// Sets the bounds culling uses for `handle` (a posed mesh's, each frame).
    pub(crate) fn set_bounds(&mut self, handle: MeshHandle, bounds: (glam::Vec3, glam::Vec3)) {
        if let Some(mesh) = self.meshes.get_mut(handle.index, handle.generation) {
            mesh.bounds = bounds;
        }
    }

    /// The same meshes, under the same handles, uploaded again on `device`.
    pub fn rebuild(&self, device: &wgpu::Device) -> Result<Self> {
        Ok(Self { meshes: self.meshes.try_map(|mesh| Ok(upload_mesh(device, mesh.source.clone())))? })
    }

    /// The mesh of `handle`, or None for a stale handle.
    pub fn get(&self, handle: MeshHandle) -> Option<&GpuMesh> {
        self.meshes.get(handle.index, handle.generation)
    }

    /// Frees the mesh's buffers; returns false for a stale handle.
    pub fn remove(&mut self, handle: MeshHandle) -> bool {
        self.meshes.remove(handle.index, handle.generation).is_some()
    }

    /// Number of meshes held.
    pub fn len(&self) -> usize {
        self.meshes.len()
    }

    /// Whether no meshes are held.
    pub fn is_empty(&self) -> bool {
        self.meshes.is_empty()
    }

    /// Bytes of vertex and index buffers held.
    pub fn bytes(&self) -> u64 {
        self.meshes.values().map(|m| m.bytes).sum()
    }

    /// Bytes of the CPU copies kept for recovery: the same vertices and indices as the buffers.
    pub fn source_bytes(&self) -> u64 {
        self.bytes()
    }
}

/// Buffers for a mesh [`MeshCache::add`] has checked.
fn upload_mesh(device: &wgpu::Device, data: Arc<MeshData>) -> GpuMesh {
    let vertex_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("mesh::vertices"),
        contents: bytemuck::cast_slice(&data.vertices),
        // Storage too: the deform pass (`super::deform`) reads a source mesh's vertices. Copy
        // source: they can be read back.
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
    });
    let index_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("mesh::indices"),
        contents: bytemuck::cast_slice(&data.indices),
        usage: wgpu::BufferUsages::INDEX,
    });
    let bytes = (data.vertices.len() * std::mem::size_of::<Vertex>() + data.indices.len() * 4) as u64;
    // MeshCache::add refuses empty meshes, so there are bounds.
    let bounds = data.bounds().unwrap_or((glam::Vec3::ZERO, glam::Vec3::ZERO));
    let vertices = 0..vertex_buffer.size();
    GpuMesh {
        vertex_buffer,
        vertices,
        index_buffer,
        index_count: data.indices.len() as u32,
        bytes,
        bounds,
        source: data,
    }
}

/// A sampled texture with its full mip chain, and the top level it was made from (kept so that
/// [`crate::Renderer::recover`] can rebuild it on a new device; the mips are rebuilt from it).
#[derive(Debug)]
pub struct GpuTexture {
    /// The texture, RGBA8 (sRGB or linear as the data says), with its full mip chain.
    pub texture: wgpu::Texture,
    /// View of the whole texture, every mip.
    pub view: wgpu::TextureView,
    /// Texel bytes uploaded, every mip included.
    pub bytes: u64,
    /// The top level it was made from (no mips), the CPU copy for recovery.
    pub source: Arc<TextureData>,
}

/// Textures uploaded with [`crate::Renderer::add_texture`], plus the neutral defaults that empty
/// material slots read.
#[derive(Debug)]
pub struct TextureCache {
    textures: Slab<GpuTexture>,
    /// One sampler per distinct setting, shared by every material that uses it.
    samplers: HashMap<SamplerSettings, wgpu::Sampler>,
    /// White, sRGB (base colour, emissive).
    pub white_srgb: GpuTexture,
    /// White, linear (metallic-roughness, occlusion).
    pub white_linear: GpuTexture,
    /// (0.5, 0.5, 1): an unperturbed tangent-space normal.
    pub flat_normal: GpuTexture,
    /// Metallic-roughness textures with an occlusion texture in their red channel, keyed by the
    /// two ([`TextureCache::acquire_packed`]): a material that reads both the same way samples
    /// one texture instead of two. Each is kept while both its sources are (so a model shown
    /// again finds it) or a material binds it, and freed when neither holds.
    packed: HashMap<(TextureHandle, TextureHandle), PackedTexture>,
}

/// A texture [`TextureCache::acquire_packed`] made from two others (no CPU copy of its own: it
/// is made again from theirs after a recovery), and how many materials bind it.
#[derive(Debug)]
struct PackedTexture {
    _texture: wgpu::Texture,
    view: wgpu::TextureView,
    bytes: u64,
    refs: u32,
}

fn address_mode(mode: WrapMode) -> wgpu::AddressMode {
    match mode {
        WrapMode::Repeat => wgpu::AddressMode::Repeat,
        WrapMode::MirroredRepeat => wgpu::AddressMode::MirrorRepeat,
        WrapMode::ClampToEdge => wgpu::AddressMode::ClampToEdge,
    }
}

fn filter_mode(filter: Filter) -> wgpu::FilterMode {
    match filter {
        Filter::Nearest => wgpu::FilterMode::Nearest,
        Filter::Linear => wgpu::FilterMode::Linear,
    }
}

impl GpuTexture {
    /// Uploads `data` with its mip chain, keeping a copy of its top level as the CPU copy.
    fn upload(device: &wgpu::Device, queue: &wgpu::Queue, data: &TextureData) -> Result<Self> {
        let (texture, view, bytes) = upload_levels(device, queue, data)?;
        let source = Arc::new(TextureData::new(data.width, data.height, data.rgba8.clone(), data.srgb));
        Ok(Self { texture, view, bytes, source })
    }

    /// Uploads `data` with its mip chain and keeps its own top level as the CPU copy (no copy).
    fn upload_owned(device: &wgpu::Device, queue: &wgpu::Queue, mut data: TextureData) -> Result<Self> {
        let (texture, view, bytes) = upload_levels(device, queue, &data)?;
        data.mips = Vec::new();
        Ok(Self { texture, view, bytes, source: Arc::new(data) })
    }

    /// The same texture on `device`, sharing this one's CPU copy.
    fn reupload(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Self> {
        let (texture, view, bytes) = upload_levels(device, queue, &self.source)?;
        Ok(Self { texture, view, bytes, source: self.source.clone() })
    }
}

/// Checks `data` and uploads it with its full mip chain (built here when `data` lacks it).
fn upload_levels(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    data: &TextureData,
) -> Result<(wgpu::Texture, wgpu::TextureView, u64)> {
    let max = device.limits().max_texture_dimension_2d;
    if data.width == 0 || data.height == 0 || data.width > max || data.height > max {
        return Err(EngineError::InvalidSize { width: data.width, height: data.height, max });
    }
    let expected = data.width as usize * data.height as usize * 4;
    if data.rgba8.len() != expected {
        return Err(EngineError::InvalidHandle(format!(
            "texture data is {} bytes, {}x{} RGBA8 needs {expected}",
            data.rgba8.len(),
            data.width,
            data.height
        )));
    }
    let built;
    let mips = if data.mips.len() + 1 == data.full_mip_count() as usize {
        &data.mips
    } else {
        built = data.mip_chain();
        &built
    };
    let format = if data.srgb { wgpu::TextureFormat::Rgba8UnormSrgb } else { wgpu::TextureFormat::Rgba8Unorm };
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("texture::material"),
        size: wgpu::Extent3d { width: data.width, height: data.height, depth_or_array_layers: 1 },
        mip_level_count: 1 + mips.len() as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let mut bytes = 0u64;
    let levels = std::iter::once((data.width, data.height, data.rgba8.as_slice()))
        .chain(mips.iter().map(|l| (l.width, l.height, l.rgba8.as_slice())));
    for (level, (w, h, pixels)) in levels.enumerate() {
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: level as u32,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            pixels,
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(w * 4), rows_per_image: Some(h) },
            wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        );
        bytes += pixels.len() as u64;
    }
    let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
    Ok((texture, view, bytes))
}

impl TextureCache {
    /// An empty cache with its neutral 1x1 defaults uploaded.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Self> {
        let solid = |rgba, srgb| GpuTexture::upload_owned(device, queue, TextureData::solid(rgba, srgb));
        Ok(Self {
            textures: Slab::default(),
            samplers: HashMap::new(),
            white_srgb: solid([255; 4], true)?,
            white_linear: solid([255; 4], false)?,
            flat_normal: solid([128, 128, 255, 255], false)?,
            packed: HashMap::new(),
        })
    }

    /// Uploads `data` with its mip chain (built when it has none), keeping a copy of its top level,
    /// and returns its handle; an error for an empty or too large size or a wrong data length.
    pub fn add(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, data: &TextureData) -> Result<TextureHandle> {
        let texture = GpuTexture::upload(device, queue, data)?;
        let (index, generation) = self.textures.insert(texture);
        Ok(TextureHandle { index, generation })
    }

    /// Like [`TextureCache::add`], but keeps `data` itself as the CPU copy instead of copying it.
    pub fn add_owned(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        data: TextureData,
    ) -> Result<TextureHandle> {
        let texture = GpuTexture::upload_owned(device, queue, data)?;
        let (index, generation) = self.textures.insert(texture);
        Ok(TextureHandle { index, generation })
    }

    /// The same textures, under the same handles, uploaded again on `device` (the neutral
    /// defaults and the samplers made anew; packed textures are made again as materials ask).
    pub fn rebuild(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Self> {
        let textures = self.textures.try_map(|t| t.reupload(device, queue))?;
        Ok(Self { textures, ..Self::new(device, queue)? })
    }

    /// Bytes of the CPU copies kept for recovery.
    pub fn source_bytes(&self) -> u64 {
        self.textures.values().map(|t| t.source.rgba8.len() as u64).sum()
    }

    /// The texture of `handle`, or None for a stale handle.
    pub fn get(&self, handle: TextureHandle) -> Option<&GpuTexture> {
        self.textures.get(handle.index, handle.generation)
    }

    /// Frees a texture, and the packed textures made from it that no material binds (one that a
    /// material binds goes when that material is released: its bind group holds it until then).
    pub fn remove(&mut self, handle: TextureHandle) -> bool {
        let removed = self.textures.remove(handle.index, handle.generation).is_some();
        if removed {
            self.packed.retain(|&(a, b), packed| packed.refs > 0 || (a != handle && b != handle));
        }
        removed
    }

    /// Number of textures held (not the packed ones or the neutral defaults).
    pub fn len(&self) -> usize {
        self.textures.len()
    }

    /// Whether no textures are held (the packed ones and the neutral defaults aside).
    pub fn is_empty(&self) -> bool {
        self.textures.is_empty()
    }

    /// Texel bytes of the textures held, packed textures included (neutral defaults excluded).
    pub fn bytes(&self) -> u64 {
        self.textures.values().map(|t| t.bytes).sum::<u64>() + self.packed.values().map(|p| p.bytes).sum::<u64>()
    }

    /// Packed textures held ([`TextureCache::acquire_packed`]).
    pub fn packed_len(&self) -> usize {
        self.packed.len()
    }

    /// Whether [`TextureCache::acquire_packed`] can pack `occlusion` into `metallic_roughness`:
    /// both are here, linear, and of one size.
    pub fn packable(&self, metallic_roughness: TextureHandle, occlusion: TextureHandle) -> bool {
        matches!((self.get(metallic_roughness), self.get(occlusion)), (Some(a), Some(b))
            if !a.source.srgb && !b.source.srgb && (a.source.width, a.source.height) == (b.source.width, b.source.height))
    }

    /// One more user of the metallic-roughness texture with `occlusion`'s R in its R channel
    /// ([`TextureData::with_occlusion`]), made and uploaded with its mips on first use; false
    /// (nothing held) where the two cannot be packed ([`TextureCache::packable`]; a removed
    /// texture cannot) or the upload failed. Give it back with [`TextureCache::release_packed`].
    pub fn acquire_packed(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        metallic_roughness: TextureHandle,
        occlusion: TextureHandle,
    ) -> bool {
        if !self.packable(metallic_roughness, occlusion) {
            return false;
        }
        let key = (metallic_roughness, occlusion);
        if let Some(packed) = self.packed.get_mut(&key) {
            packed.refs += 1;
            return true;
        }
        let (Some(a), Some(b)) = (self.get(metallic_roughness), self.get(occlusion)) else { return false };
        let Some(data) = a.source.with_occlusion(&b.source) else { return false };
        let Ok((texture, view, bytes)) = upload_levels(device, queue, &data) else { return false };
        self.packed.insert(key, PackedTexture { _texture: texture, view, bytes, refs: 1 });
        true
    }

    /// The view of a packed texture [`TextureCache::acquire_packed`] made.
    pub fn packed_view(
        &self,
        metallic_roughness: TextureHandle,
        occlusion: TextureHandle,
    ) -> Option<&wgpu::TextureView> {
        self.packed.get(&(metallic_roughness, occlusion)).map(|p| &p.view)
    }

    /// One user fewer of a packed texture. With none left it stays while both its sources do
    /// (the same material is likely to come back: a figure shown again), and goes with the first
    /// of them removed ([`TextureCache::remove`]); if one is gone already, it goes now.
    pub fn release_packed(&mut self, metallic_roughness: TextureHandle, occlusion: TextureHandle) {
        let key = (metallic_roughness, occlusion);
        let sources = self.get(metallic_roughness).is_some() && self.get(occlusion).is_some();
        if let Some(packed) = self.packed.get_mut(&key) {
            packed.refs = packed.refs.saturating_sub(1);
            if packed.refs == 0 && !sources {
                self.packed.remove(&key);
            }
        }
    }

    /// The sampler for `settings`, created on first use.
    pub(super) fn sampler(&mut self, device: &wgpu::Device, settings: SamplerSettings) -> wgpu::Sampler {
        self.samplers
            .entry(settings)
            .or_insert_with(|| {
                device.create_sampler(&wgpu::SamplerDescriptor {
                    label: Some("texture::sampler"),
                    address_mode_u: address_mode(settings.wrap_u),
                    address_mode_v: address_mode(settings.wrap_v),
                    address_mode_w: wgpu::AddressMode::Repeat,
                    mag_filter: filter_mode(settings.mag_filter),
                    min_filter: filter_mode(settings.min_filter),
                    mipmap_filter: match settings.mipmap_filter.unwrap_or(Filter::Nearest) {
                        Filter::Nearest => wgpu::MipmapFilterMode::Nearest,
                        Filter::Linear => wgpu::MipmapFilterMode::Linear,
                    },
                    // No mipmap filter in glTF terms means the top level only.
                    lod_max_clamp: if settings.mipmap_filter.is_some() { 32.0 } else { 0.0 },
                    ..Default::default()
                })
            })
            .clone()
    }

    /// The texture a material slot reads: its own, or the neutral default for that slot.
    pub(super) fn resolve(&self, slot: usize, handle: Option<TextureHandle>) -> &GpuTexture {
        if let Some(texture) = handle.and_then(|h| self.get(h)) {
            return texture;
        }
        // Colour slots (base colour, emissive, specular colour, diffuse transmission colour) are
        // sRGB; the two normal maps flat.
        match slot {
            0 | 4 | 6 | 18 => &self.white_srgb,
            2 | 9 => &self.flat_normal,
            _ => &self.white_linear,
        }
    }
}
