//! Materials of entities in one shared buffer: each material's factors and UV transforms (read as
//! a uniform) and the values that steer the shader's control flow (read as storage, see
//! `bindings::storage_entry`), with a bind group per material naming its textures.

use std::collections::HashMap;

use super::bindings::{MATERIAL_SWITCHES_BINDING, MATERIAL_TEXTURE_SLOTS, SceneLayouts};
use super::caches::{GpuTexture, TextureCache};
use super::uniforms::{MaterialSwitches, MaterialUniforms};
use crate::ecs::{AlphaMode, PbrMaterial};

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

/// Materials of entities: one 512-byte slot each in one buffer (the uniform factors, then the
/// storage switches), written only when the material was added or changed; freed slots are reused.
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
