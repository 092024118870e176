//! GPU resources owned by the renderer, keyed by handle (meshes, textures) or entity (materials).

use std::collections::HashMap;
use std::sync::Arc;

use wgpu::util::DeviceExt;

use super::bindings::{MATERIAL_SWITCHES_BINDING, MATERIAL_TEXTURE_SLOTS, SceneLayouts};
use super::uniforms::{MaterialSwitches, MaterialUniforms};
use crate::assets::{MeshData, TextureData, Vertex};
use crate::ecs::{AlphaMode, Filter, MeshHandle, PbrMaterial, SamplerSettings, TextureHandle, WrapMode};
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

    pub fn get(&self, index: u32, generation: u32) -> Option<&T> {
        match self.entries.get(index as usize) {
            Some((g, Some(value))) if *g == generation => Some(value),
            _ => None,
        }
    }

    pub fn remove(&mut self, index: u32, generation: u32) -> Option<T> {
        match self.entries.get_mut(index as usize) {
            Some((g, value @ Some(_))) if *g == generation => {
                self.free.push(index);
                value.take()
            }
            _ => None,
        }
    }

    pub fn len(&self) -> usize {
        self.entries.len() - self.free.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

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
    pub vertex_buffer: wgpu::Buffer,
    pub index_buffer: wgpu::Buffer,
    pub index_count: u32,
    pub bytes: u64,
    pub source: Arc<MeshData>,
}

/// Meshes uploaded with [`crate::Renderer::add_mesh`].
#[derive(Debug, Default)]
pub struct MeshCache {
    meshes: Slab<GpuMesh>,
}

impl MeshCache {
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

    /// The same meshes, under the same handles, uploaded again on `device`.
    pub fn rebuild(&self, device: &wgpu::Device) -> Result<Self> {
        Ok(Self { meshes: self.meshes.try_map(|mesh| Ok(upload_mesh(device, mesh.source.clone())))? })
    }

    pub fn get(&self, handle: MeshHandle) -> Option<&GpuMesh> {
        self.meshes.get(handle.index, handle.generation)
    }

    /// Frees the mesh's buffers; returns false for a stale handle.
    pub fn remove(&mut self, handle: MeshHandle) -> bool {
        self.meshes.remove(handle.index, handle.generation).is_some()
    }

    pub fn len(&self) -> usize {
        self.meshes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.meshes.is_empty()
    }

    pub fn bytes(&self) -> u64 {
        self.meshes.values().map(|m| m.bytes).sum()
    }

    /// Bytes of the CPU copies kept for recovery.
    pub fn source_bytes(&self) -> u64 {
        self.meshes
            .values()
            .map(|m| (m.source.vertices.len() * std::mem::size_of::<Vertex>() + m.source.indices.len() * 4) as u64)
            .sum()
    }
}

/// Buffers for a mesh [`MeshCache::add`] has checked.
fn upload_mesh(device: &wgpu::Device, data: Arc<MeshData>) -> GpuMesh {
    let vertex_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("mesh::vertices"),
        contents: bytemuck::cast_slice(&data.vertices),
        usage: wgpu::BufferUsages::VERTEX,
    });
    let index_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("mesh::indices"),
        contents: bytemuck::cast_slice(&data.indices),
        usage: wgpu::BufferUsages::INDEX,
    });
    let bytes = (data.vertices.len() * std::mem::size_of::<Vertex>() + data.indices.len() * 4) as u64;
    GpuMesh { vertex_buffer, index_buffer, index_count: data.indices.len() as u32, bytes, source: data }
}

/// A sampled texture with its full mip chain, and the top level it was made from (kept so that
/// [`crate::Renderer::recover`] can rebuild it on a new device; the mips are rebuilt from it).
#[derive(Debug)]
pub struct GpuTexture {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    pub bytes: u64,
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

/// Uploads `data` with its mip chain; a copy of the top level is kept as the texture's source.
fn upload_texture(device: &wgpu::Device, queue: &wgpu::Queue, data: &TextureData) -> Result<GpuTexture> {
    let source = Arc::new(TextureData::new(data.width, data.height, data.rgba8.clone(), data.srgb));
    upload_texture_from(device, queue, data, source)
}

/// Uploads `data` with its mip chain, then keeps its top level as the texture's source (no copy).
fn upload_texture_owned(device: &wgpu::Device, queue: &wgpu::Queue, mut data: TextureData) -> Result<GpuTexture> {
    let mut texture = upload_texture_from(device, queue, &data, Arc::new(TextureData::solid([0; 4], false)))?;
    data.mips = Vec::new();
    texture.source = Arc::new(data);
    Ok(texture)
}

fn upload_texture_from(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    data: &TextureData,
    source: Arc<TextureData>,
) -> Result<GpuTexture> {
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
    Ok(GpuTexture { texture, view, bytes, source })
}

impl TextureCache {
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Self> {
        let solid = |rgba, srgb| upload_texture(device, queue, &TextureData::solid(rgba, srgb));
        Ok(Self {
            textures: Slab::default(),
            samplers: HashMap::new(),
            white_srgb: solid([255; 4], true)?,
            white_linear: solid([255; 4], false)?,
            flat_normal: solid([128, 128, 255, 255], false)?,
        })
    }

    pub fn add(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, data: &TextureData) -> Result<TextureHandle> {
        let texture = upload_texture(device, queue, data)?;
        let (index, generation) = self.textures.insert(texture);
        Ok(TextureHandle { index, generation })
    }

    pub fn add_owned(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        data: TextureData,
    ) -> Result<TextureHandle> {
        let texture = upload_texture_owned(device, queue, data)?;
        let (index, generation) = self.textures.insert(texture);
        Ok(TextureHandle { index, generation })
    }

    /// The same textures, under the same handles, uploaded again on `device` (the neutral
    /// defaults and the samplers made anew).
    pub fn rebuild(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Self> {
        let textures = self.textures.try_map(|t| upload_texture_from(device, queue, &t.source, t.source.clone()))?;
        Ok(Self { textures, ..Self::new(device, queue)? })
    }

    /// Bytes of the CPU copies kept for recovery.
    pub fn source_bytes(&self) -> u64 {
        self.textures.values().map(|t| t.source.rgba8.len() as u64).sum()
    }

    pub fn get(&self, handle: TextureHandle) -> Option<&GpuTexture> {
        self.textures.get(handle.index, handle.generation)
    }

    pub fn remove(&mut self, handle: TextureHandle) -> bool {
        self.textures.remove(handle.index, handle.generation).is_some()
    }

    pub fn len(&self) -> usize {
        self.textures.len()
    }

    pub fn is_empty(&self) -> bool {
        self.textures.is_empty()
    }

    pub fn bytes(&self) -> u64 {
        self.textures.values().map(|t| t.bytes).sum()
    }

    /// The sampler for `settings`, created on first use.
    fn sampler(&mut self, device: &wgpu::Device, settings: SamplerSettings) -> wgpu::Sampler {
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
    fn resolve(&self, slot: usize, handle: Option<TextureHandle>) -> &GpuTexture {
        if let Some(texture) = handle.and_then(|h| self.get(h)) {
            return texture;
        }
        match slot {
            0 | 4 => &self.white_srgb,
            2 => &self.flat_normal,
            _ => &self.white_linear,
        }
    }
}

/// Size of one material's slot in the shared material buffer (covers any device's uniform offset alignment).
/// Bytes per material slot: its `MaterialUniforms` at the slot's start, its `MaterialSwitches`
/// 256 bytes in (both offsets meet every device's binding alignment).
pub const MATERIAL_STRIDE: u64 = 512;
const SWITCHES_OFFSET: u64 = 256;

/// A material as the shader reads it: its factors and UV transforms (uniform), and the values
/// that steer control flow (storage).
pub fn material_data(m: &PbrMaterial) -> (MaterialUniforms, MaterialSwitches) {
    let (alpha_mode, alpha_cutoff) = match m.alpha_mode {
        AlphaMode::Opaque => (0, 0.5),
        AlphaMode::Mask { cutoff } => (1, cutoff),
        AlphaMode::Blend => (2, 0.5),
    };
    let slots = m.texture_slots();
    let uniforms = MaterialUniforms {
        base_color: m.base_color,
        emissive: [m.emissive[0], m.emissive[1], m.emissive[2], m.emissive_strength],
        metallic: m.metallic,
        roughness: m.roughness,
        normal_scale: m.normal_scale,
        occlusion_strength: m.occlusion_strength,
        alpha_cutoff,
        _pad: [0; 3],
        uv_transforms: std::array::from_fn(|i| {
            let row = slots[i / 2].transform.rows()[i % 2];
            [row[0], row[1], row[2], 0.0]
        }),
    };
    let switches = MaterialSwitches {
        alpha_mode,
        double_sided: m.double_sided as u32,
        flags: slots.iter().enumerate().filter(|(_, s)| s.texture.is_some()).map(|(i, _)| 1u32 << i).sum::<u32>()
            | if m.unlit { super::uniforms::MATERIAL_UNLIT } else { 0 },
        _pad: 0,
        uv_sets: [slots[0].uv_set, slots[1].uv_set, slots[2].uv_set, slots[3].uv_set],
        uv_sets_emissive: [slots[4].uv_set, 0, 0, 0],
    };
    (uniforms, switches)
}

/// One material entity's slot in the shared buffer and its bind group.
#[derive(Debug)]
struct MaterialEntry {
    slot: u32,
    material: PbrMaterial,
    bind_group: wgpu::BindGroup,
    /// Frame number when the entity was last seen with this material.
    seen: u64,
}

/// Counters that tests and the viewer read.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MaterialStats {
    /// Uniform writes of a material's slot since the renderer was created.
    pub writes: u64,
    /// Bind groups created (new materials, texture changes, buffer growth).
    pub bind_groups_created: u64,
}

/// Materials of entities: one 256-byte slot each in one uniform buffer, written only when the
/// material was added or changed; freed slots are reused.
#[derive(Debug)]
pub struct MaterialCache {
    buffer: wgpu::Buffer,
    capacity: u32,
    free: Vec<u32>,
    next: u32,
    entries: HashMap<hecs::Entity, MaterialEntry>,
    pub stats: MaterialStats,
}

impl MaterialCache {
    const INITIAL_CAPACITY: u32 = 64;

    pub fn new(device: &wgpu::Device) -> Self {
        Self {
            buffer: Self::create_buffer(device, Self::INITIAL_CAPACITY),
            capacity: Self::INITIAL_CAPACITY,
            free: Vec::new(),
            next: 0,
            entries: HashMap::new(),
            stats: MaterialStats::default(),
        }
    }

    fn create_buffer(device: &wgpu::Device, capacity: u32) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("material::uniforms"),
            size: capacity as u64 * MATERIAL_STRIDE,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    pub fn buffer_bytes(&self) -> u64 {
        self.capacity as u64 * MATERIAL_STRIDE
    }

    pub fn bind_group(&self, entity: hecs::Entity) -> Option<&wgpu::BindGroup> {
        self.entries.get(&entity).map(|e| &e.bind_group)
    }

    pub fn material(&self, entity: hecs::Entity) -> Option<&PbrMaterial> {
        self.entries.get(&entity).map(|e| &e.material)
    }

    fn create_bind_group(
        &mut self,
        device: &wgpu::Device,
        layouts: &SceneLayouts,
        textures: &mut TextureCache,
        slot: u32,
        material: &PbrMaterial,
    ) -> wgpu::BindGroup {
        self.stats.bind_groups_created += 1;
        let handles = material.texture_slots();
        let samplers: Vec<wgpu::Sampler> = handles.iter().map(|s| textures.sampler(device, s.sampler)).collect();
        let resolved: Vec<&GpuTexture> =
            handles.iter().enumerate().map(|(i, s)| textures.resolve(i, s.texture)).collect();
        let mut entries = vec![wgpu::BindGroupEntry {
            binding: 0,
            resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                buffer: &self.buffer,
                offset: slot as u64 * MATERIAL_STRIDE,
                size: wgpu::BufferSize::new(std::mem::size_of::<MaterialUniforms>() as u64),
            }),
        }];
        entries.push(wgpu::BindGroupEntry {
            binding: MATERIAL_SWITCHES_BINDING,
            resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                buffer: &self.buffer,
                offset: slot as u64 * MATERIAL_STRIDE + SWITCHES_OFFSET,
                size: wgpu::BufferSize::new(std::mem::size_of::<MaterialSwitches>() as u64),
            }),
        });
        for (i, texture) in resolved.iter().enumerate().take(MATERIAL_TEXTURE_SLOTS as usize) {
            entries.push(wgpu::BindGroupEntry {
                binding: 1 + 2 * i as u32,
                resource: wgpu::BindingResource::TextureView(&texture.view),
            });
            entries.push(wgpu::BindGroupEntry {
                binding: 2 + 2 * i as u32,
                resource: wgpu::BindingResource::Sampler(&samplers[i]),
            });
        }
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("material::bind_group"),
            layout: &layouts.material,
            entries: &entries,
        })
    }

    fn write(&mut self, queue: &wgpu::Queue, slot: u32, material: &PbrMaterial) {
        let (uniforms, switches) = material_data(material);
        let start = slot as u64 * MATERIAL_STRIDE;
        queue.write_buffer(&self.buffer, start, bytemuck::bytes_of(&uniforms));
        queue.write_buffer(&self.buffer, start + SWITCHES_OFFSET, bytemuck::bytes_of(&switches));
        self.stats.writes += 1;
    }

    /// Brings the cache up to date with the materials present this frame: new entities get a slot,
    /// changed materials are rewritten (and their bind group rebuilt if their textures changed),
    /// and entities not present any more give their slot back.
    pub fn sync<'a>(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        layouts: &SceneLayouts,
        textures: &mut TextureCache,
        frame: u64,
        materials: impl Iterator<Item = (hecs::Entity, &'a PbrMaterial)>,
    ) {
        for (entity, material) in materials {
            if let Some(entry) = self.entries.get_mut(&entity) {
                entry.seen = frame;
                if entry.material == *material {
                    continue;
                }
                let textures_changed = entry.material.texture_slots() != material.texture_slots();
                let slot = entry.slot;
                entry.material = *material;
                if textures_changed {
                    let bind_group = self.create_bind_group(device, layouts, textures, slot, material);
                    if let Some(entry) = self.entries.get_mut(&entity) {
                        entry.bind_group = bind_group;
                    }
                }
                self.write(queue, slot, material);
                continue;
            }
            let slot = self.allocate(device, layouts, textures, queue);
            let bind_group = self.create_bind_group(device, layouts, textures, slot, material);
            self.write(queue, slot, material);
            self.entries.insert(entity, MaterialEntry { slot, material: *material, bind_group, seen: frame });
        }
        let stale: Vec<hecs::Entity> =
            self.entries.iter().filter(|(_, e)| e.seen != frame).map(|(entity, _)| *entity).collect();
        for entity in stale {
            if let Some(entry) = self.entries.remove(&entity) {
                self.free.push(entry.slot);
            }
        }
    }

    fn allocate(
        &mut self,
        device: &wgpu::Device,
        layouts: &SceneLayouts,
        textures: &mut TextureCache,
        queue: &wgpu::Queue,
    ) -> u32 {
        if let Some(slot) = self.free.pop() {
            return slot;
        }
        if self.next == self.capacity {
            // Grow: a new buffer means every bind group and every slot's contents are redone.
            self.capacity *= 2;
            self.buffer = Self::create_buffer(device, self.capacity);
            let keys: Vec<hecs::Entity> = self.entries.keys().copied().collect();
            for entity in keys {
                let (slot, material) = {
                    let e = &self.entries[&entity];
                    (e.slot, e.material)
                };
                let bind_group = self.create_bind_group(device, layouts, textures, slot, &material);
                self.write(queue, slot, &material);
                if let Some(e) = self.entries.get_mut(&entity) {
                    e.bind_group = bind_group;
                }
            }
        }
        self.next += 1;
        self.next - 1
    }
}
