//! The distinct materials in use, in one shared buffer: each material's factors and UV transforms
//! (read as a uniform), with a bind group per material naming its textures; what steers the
//! shader's control flow (alpha mode, double-sided, unlit, the texture slots in use) is its
//! pipeline variant's constants ([`super::passes::pbr::PipelineKey`]). Entities with equal
//! materials share one slot ([`super::instances`] keeps which entity uses which).

use std::collections::HashMap;

use super::bindings::material as bindings;
use super::bindings::{MATERIAL_TEXTURE_SLOTS, SLOT_BITS, SceneLayouts, fit_slot_budget};
use super::caches::TextureCache;
use super::material_key::{MaterialKey, same_bits, transform_bits};
use super::uniforms::{MaterialUniforms, UvTransformRows};
use crate::ecs::{AlphaMode, PbrMaterial, TEXTURE_SLOTS, TextureHandle, UvTransform};

/// Bytes per material slot: its `MaterialUniforms` (784 bytes), padded to a multiple of 256
/// (every device's uniform binding alignment).
pub const MATERIAL_STRIDE: u64 = 1024;
const _: () = assert!(std::mem::size_of::<MaterialUniforms>() as u64 <= MATERIAL_STRIDE);

/// The clear coat's texture slots (factor, roughness, normal), read only by a coated material.
const CLEARCOAT_SLOTS: u32 = 0b111 << 7;
/// The anisotropy texture's slot, read only by an anisotropic material.
const ANISOTROPY_SLOT: u32 = 1 << 10;
/// The iridescence's texture slots (factor, thickness), read only by an iridescent material.
const IRIDESCENCE_SLOTS: u32 = 0b11 << 11;
/// The sheen's texture slots (colour, roughness), read only by a material with a sheen.
const SHEEN_SLOTS: u32 = 0b11 << 13;
/// The transmission's texture slot, read only by a transmissive material.
const TRANSMISSION_SLOT: u32 = 1 << 15;
/// The volume's thickness texture slot, read only by a (diffusely) transmissive material.
const THICKNESS_SLOT: u32 = 1 << 16;
/// The diffuse transmission's texture slots (factor, colour), read only by a material that
/// transmits diffusely.
const DIFFUSE_TRANSMISSION_SLOTS: u32 = 0b11 << 17;

/// Bit i set when texture slot i ([`PbrMaterial::texture_slots`], [`TEXTURE_SLOTS`]) has a
/// texture the material reads (the coat's only where it has a coat, the anisotropy's only where
/// it is anisotropic): the shader's `TEXTURE_*`
/// flags, and the PBR pipeline variant's `TEXTURES` constant.
pub fn texture_flags(m: &PbrMaterial) -> u32 {
    let mut read = u32::MAX;
    if !m.has_clearcoat() {
        read &= !CLEARCOAT_SLOTS;
    }
    if !m.has_anisotropy() {
        read &= !ANISOTROPY_SLOT;
    }
    if !m.has_iridescence() {
        read &= !IRIDESCENCE_SLOTS;
    }
    if !m.has_sheen() {
        read &= !SHEEN_SLOTS;
    }
    if !m.has_transmission() {
        read &= !TRANSMISSION_SLOT;
    }
    if !m.has_transmission() && !m.has_diffuse_transmission() {
        read &= !THICKNESS_SLOT;
    }
    if !m.has_diffuse_transmission() {
        read &= !DIFFUSE_TRANSMISSION_SLOTS;
    }
    let present: u32 =
        m.texture_slots().iter().enumerate().filter(|(_, s)| s.texture.is_some()).map(|(i, _)| 1u32 << i).sum();
    present & read
}

/// The PBR variant's `TEXTURES` bit (past the slots' bits) for a material whose occlusion
/// is read from the metallic-roughness texel's R, with no sample of its own (`OcclusionRead`).
pub const OCCLUSION_IN_METALLIC_ROUGHNESS: u32 = 1 << MATERIAL_TEXTURE_SLOTS;

/// Where the shader reads a material's occlusion. glTF leaves the metallic-roughness texture's R
/// channel unused, and many files keep occlusion there (one "ORM" texture named by both slots);
/// where a material samples the two slots alike (UV set, transform, sampler), one sample serves
/// both. The material itself is unchanged: this is how the renderer binds it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum OcclusionRead {
    /// Its own slot: its own sample, or none without a texture.
    Own,
    /// The two slots name one texture.
    SameTexture,
    /// A texture the renderer packed from the two ([`TextureCache::acquire_packed`]).
    Packed(TextureHandle, TextureHandle),
}

impl OcclusionRead {
    /// How `m`'s occlusion can be read with the textures in `textures`.
    fn of(m: &PbrMaterial, textures: &TextureCache) -> Self {
        let (mr, ao) = (&m.metallic_roughness_texture, &m.occlusion_texture);
        let (Some(a), Some(b)) = (mr.texture, ao.texture) else { return Self::Own };
        let alike = mr.uv_set == ao.uv_set
            && mr.sampler == ao.sampler
            && transform_bits(&mr.transform) == transform_bits(&ao.transform);
        if !alike {
            Self::Own
        } else if a == b {
            Self::SameTexture
        } else if textures.packable(a, b) {
            Self::Packed(a, b)
        } else {
            Self::Own
        }
    }

    /// The PBR variant's `TEXTURES` constant for `m` read this way: [`texture_flags`], with the
    /// occlusion slot's bit traded for [`OCCLUSION_IN_METALLIC_ROUGHNESS`] where it is shared.
    fn variant_flags(self, m: &PbrMaterial) -> u32 {
        let flags = texture_flags(m);
        match self {
            Self::Own => flags,
            Self::SameTexture | Self::Packed(..) => {
                (flags & !(1 << TEXTURE_SLOT_OCCLUSION)) | OCCLUSION_IN_METALLIC_ROUGHNESS
            }
        }
    }
}

/// What a material fixes of its PBR pipeline variant (`PipelineKey`): the slots it samples
/// (`TEXTURES`, `OcclusionRead::variant_flags`), and of those, the ones that read `TEXCOORD_1`
/// (`UV1_SLOTS`) and the ones with a `KHR_texture_transform` other than the identity
/// (`UV_TRANSFORMS`). Slots that are not sampled have no bits: their UVs are never computed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MaterialVariant {
    /// The sampled texture slots, bit i for slot i (the `TEXTURES` constant).
    pub textures: u32,
    /// Of the sampled slots, those that read `TEXCOORD_1` (the `UV1_SLOTS` constant).
    pub uv1: u32,
    /// Of the sampled slots, those with a non-identity `KHR_texture_transform` (`UV_TRANSFORMS`).
    pub uv_transformed: u32,
    /// The coat's lobe (`CLEARCOAT`): [`PbrMaterial::has_clearcoat`].
    pub clearcoat: bool,
    /// The anisotropic specular lobe (`ANISOTROPY`): [`PbrMaterial::has_anisotropy`].
    pub anisotropy: bool,
    /// The thin film's Fresnel (`IRIDESCENCE`): [`PbrMaterial::has_iridescence`].
    pub iridescence: bool,
    /// The sheen's lobe and albedo scaling (`SHEEN`): [`PbrMaterial::has_sheen`].
    pub sheen: bool,
    /// The transmitted light from the opaque scene behind (`TRANSMISSION`), drawn after the
    /// opaque geometry: [`PbrMaterial::has_transmission`].
    pub transmission: bool,
    /// The Lambertian BTDF (`DIFFUSE_TRANSMISSION`): [`PbrMaterial::has_diffuse_transmission`].
    pub diffuse_transmission: bool,
}

impl MaterialVariant {
    /// The variant of `m` read as `occlusion` says, sampling at most `budget` slots
    /// ([`fit_slot_budget`]: past it, the extensions' slots are left out, with a warning).
    fn of(m: &PbrMaterial, occlusion: OcclusionRead, budget: u32) -> Self {
        let flags = occlusion.variant_flags(m);
        let (slots, dropped) = fit_slot_budget(flags, budget);
        if dropped != 0 {
            let names: Vec<&str> =
                (0..TEXTURE_SLOTS.len()).filter(|i| dropped & (1 << i) != 0).map(|i| TEXTURE_SLOTS[i]).collect();
            log::warn!(
                "a material samples {} texture slots, more than the {budget} this device binds in one shader \
                 stage: drawn without its {} texture(s) (their factors still apply)",
                (flags & SLOT_BITS).count_ones(),
                names.join(", ")
            );
        }
        let textures = slots | (flags & !SLOT_BITS);
        let identity = UvTransform::default().rows();
        let (mut uv1, mut uv_transformed) = (0u32, 0u32);
        for (i, slot) in m.texture_slots().iter().enumerate() {
            if textures & (1 << i) == 0 {
                continue;
            }
            uv1 |= ((slot.uv_set == 1) as u32) << i;
            uv_transformed |= ((slot.transform.rows() != identity) as u32) << i;
        }
        Self {
            textures,
            uv1,
            uv_transformed,
            clearcoat: m.has_clearcoat(),
            anisotropy: m.has_anisotropy(),
            iridescence: m.has_iridescence(),
            sheen: m.has_sheen(),
            transmission: m.has_transmission(),
            diffuse_transmission: m.has_diffuse_transmission(),
        }
    }
}

/// Whether instances of `material` are drawn after the opaque ones, back to front: blended, or
/// transmissive.
pub(super) fn drawn_late(material: &PbrMaterial) -> bool {
    material.alpha_mode == AlphaMode::Blend || material.has_transmission()
}

/// Index of the occlusion slot in [`PbrMaterial::texture_slots`].
const TEXTURE_SLOT_OCCLUSION: u32 = 3;
/// Index of the metallic-roughness slot in [`PbrMaterial::texture_slots`].
const TEXTURE_SLOT_METALLIC_ROUGHNESS: usize = 1;

/// A material as the shader reads it: its factors and UV transforms.
pub fn material_data(m: &PbrMaterial) -> MaterialUniforms {
    let alpha_cutoff = match m.alpha_mode {
        AlphaMode::Mask { cutoff } => cutoff,
        AlphaMode::Opaque | AlphaMode::Blend => 0.5,
    };
    let slots = m.texture_slots();
    MaterialUniforms {
        base_color: m.base_color,
        emissive: m.emissive,
        emissive_strength: m.emissive_strength,
        metallic: m.metallic,
        roughness: m.roughness,
        normal_scale: m.normal_scale,
        occlusion_strength: m.occlusion_strength,
        alpha_cutoff,
        ior: m.ior,
        specular: m.specular,
        specular_color: m.specular_color,
        clearcoat: m.clearcoat,
        clearcoat_roughness: m.clearcoat_roughness,
        clearcoat_normal_scale: m.clearcoat_normal_scale,
        anisotropy_strength: m.anisotropy_strength,
        anisotropy_rotation: m.anisotropy_rotation,
        iridescence: m.iridescence,
        iridescence_ior: m.iridescence_ior,
        iridescence_thickness_min: m.iridescence_thickness_min,
        iridescence_thickness_max: m.iridescence_thickness_max,
        sheen_roughness: m.sheen_roughness,
        sheen_color: m.sheen_color,
        transmission: m.transmission,
        attenuation_color: m.attenuation_color,
        thickness: m.thickness,
        // 0 stands for an infinite distance (no absorption): WGSL has no infinity literal, and
        // an infinite uniform is undefined in some shading languages.
        attenuation_distance: if m.attenuation_distance.is_finite() { m.attenuation_distance } else { 0.0 },
        dispersion: m.dispersion,
        _pad0: [0.0; 2],
        diffuse_transmission_color: m.diffuse_transmission_color,
        diffuse_transmission: m.diffuse_transmission,
        uv_transforms: slots.map(|slot| {
            let [u, v] = slot.transform.rows();
            UvTransformRows { u, _pad0: 0.0, v, _pad1: 0.0 }
        }),
    }
}

#[derive(Clone, Copy)]
/// What one material slot's bind group binds: the slot (its offset in the material buffer), the
/// material's textures and how its occlusion is read.
struct SlotBinding<'a> {
    slot: u32,
    material: &'a PbrMaterial,
    occlusion: OcclusionRead,
    /// The slots bound (bit i for slot i): the variant's, or for the shadow pass its base colour's.
    slots: u32,
}

/// One distinct material: its slot in the shared buffer (its id), its bind group and how many
/// instances use it.
#[derive(Debug)]
struct MaterialEntry {
    key: MaterialKey,
    material: PbrMaterial,
    occlusion: OcclusionRead,
    /// Its PBR variant's constants ([`MaterialCache::variant`]).
    variant: MaterialVariant,
    bind_group: wgpu::BindGroup,
    /// What the shadow pass binds for a masked or blended caster: the uniform and the base
    /// colour's texture where the variant samples it (`ShadowKey`).
    shadow_bind_group: Option<wgpu::BindGroup>,
    refs: u32,
}

/// Counters that tests and the viewer read.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MaterialStats {
    /// Uniform writes of a material's slot since the renderer was created.
    pub writes: u64,
    /// Bind groups created (new materials, buffer growth).
    pub bind_groups_created: u64,
}

/// The distinct materials in use: one 256-byte slot each in one buffer (the uniform factors and
/// UV transforms), written once when the material first appears; a slot is freed
/// when no instance uses its material any more, and reused.
#[derive(Debug)]
pub struct MaterialCache {
    buffer: wgpu::Buffer,
    capacity: u32,
    free: Vec<u32>,
    /// By id (= slot).
    entries: Vec<Option<MaterialEntry>>,
    by_key: HashMap<MaterialKey, u32>,
    /// Texture slots one material may sample on this device, without and with transmission
    /// ([`super::bindings::material_slot_budget`]).
    slot_budget: [u32; 2],
    /// Running counters of uniform writes and bind groups created.
    pub stats: MaterialStats,
}

impl MaterialCache {
    const INITIAL_CAPACITY: u32 = 64;

    /// An empty cache, its uniform buffer sized for 64 materials (doubled when full).
    pub fn new(device: &wgpu::Device) -> Self {
        Self {
            buffer: Self::create_buffer(device, Self::INITIAL_CAPACITY),
            capacity: Self::INITIAL_CAPACITY,
            free: Vec::new(),
            entries: Vec::new(),
            by_key: HashMap::new(),
            slot_budget: [false, true].map(|t| super::bindings::material_slot_budget(&device.limits(), t)),
            stats: MaterialStats::default(),
        }
    }

    fn create_buffer(device: &wgpu::Device, capacity: u32) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("material::uniforms"),
            size: capacity as u64 * MATERIAL_STRIDE,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    /// Distinct materials in use.
    pub fn len(&self) -> usize {
        self.by_key.len()
    }

    /// Whether no materials are in use.
    pub fn is_empty(&self) -> bool {
        self.by_key.is_empty()
    }

    /// Bytes of the material uniform buffer (every slot of its capacity).
    pub fn buffer_bytes(&self) -> u64 {
        self.capacity as u64 * MATERIAL_STRIDE
    }

    fn entry(&self, id: u32) -> Option<&MaterialEntry> {
        self.entries.get(id as usize).and_then(Option::as_ref)
    }

    /// The group-2 bind group of material `id` (its uniform slot and textures), if in use.
    pub fn bind_group(&self, id: u32) -> Option<&wgpu::BindGroup> {
        self.entry(id).map(|e| &e.bind_group)
    }

    /// The shadow pass's group 2 for material `id`, if in use and masked or blended.
    pub fn shadow_bind_group(&self, id: u32) -> Option<&wgpu::BindGroup> {
        self.entry(id).and_then(|e| e.shadow_bind_group.as_ref())
    }

    /// The material held in slot `id`, if the slot is in use.
    pub fn material(&self, id: u32) -> Option<&PbrMaterial> {
        self.entry(id).map(|e| &e.material)
    }

    /// The PBR variant constants of material `id` ([`MaterialVariant`]).
    pub fn variant(&self, id: u32) -> MaterialVariant {
        self.entry(id).map_or(MaterialVariant::default(), |e| e.variant)
    }

    /// Whether slot `id` holds `material`, bit for bit (as `MaterialKey` compares).
    pub fn holds(&self, id: u32, material: &PbrMaterial) -> bool {
        self.entry(id).is_some_and(|e| same_bits(&e.material, material))
    }

    /// The id of `material`'s slot, made (written, with its bind group) if no instance uses an
    /// equal material yet; one more user either way. Give it back with [`MaterialCache::release`].
    pub fn acquire(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        layouts: &SceneLayouts,
        textures: &mut TextureCache,
        material: &PbrMaterial,
    ) -> u32 {
        let key = MaterialKey::of(material);
        if let Some(&id) = self.by_key.get(&key) {
            if let Some(Some(entry)) = self.entries.get_mut(id as usize) {
                entry.refs += 1;
            }
            return id;
        }
        let id = self.allocate(device, layouts, textures, queue);
        let mut occlusion = OcclusionRead::of(material, textures);
        if let OcclusionRead::Packed(a, b) = occlusion
            && !textures.acquire_packed(device, queue, a, b)
        {
            occlusion = OcclusionRead::Own;
        }
        let budget = self.slot_budget[material.has_transmission() as usize];
        let variant = MaterialVariant::of(material, occlusion, budget);
        let slots = variant.textures & SLOT_BITS;
        let binding = SlotBinding { slot: id, material, occlusion, slots };
        let (bind_group, shadow_bind_group) = self.create_bind_groups(device, layouts, textures, binding);
        self.write(queue, id, material);
        self.entries[id as usize] = Some(MaterialEntry {
            key,
            material: *material,
            occlusion,
            variant,
            bind_group,
            shadow_bind_group,
            refs: 1,
        });
        self.by_key.insert(key, id);
        id
    }

    /// One user fewer of material `id`; its slot (and its packed texture, when no other
    /// material binds it) is freed when none is left.
    pub fn release(&mut self, id: u32, textures: &mut TextureCache) {
        let Some(Some(entry)) = self.entries.get_mut(id as usize) else { return };
        entry.refs -= 1;
        if entry.refs == 0 {
            let key = entry.key;
            if let OcclusionRead::Packed(a, b) = entry.occlusion {
                textures.release_packed(a, b);
            }
            self.entries[id as usize] = None;
            self.by_key.remove(&key);
            self.free.push(id);
        }
    }

    /// The PBR pass's bind group of `binding` and, for a masked or blended material, the shadow
    /// pass's (its base colour's texture alone).
    fn create_bind_groups(
        &mut self,
        device: &wgpu::Device,
        layouts: &SceneLayouts,
        textures: &mut TextureCache,
        binding: SlotBinding<'_>,
    ) -> (wgpu::BindGroup, Option<wgpu::BindGroup>) {
        let SlotBinding { slot, material, occlusion, slots } = binding;
        let shadow = (material.alpha_mode != AlphaMode::Opaque).then(|| {
            let binding = SlotBinding { slot, material, occlusion, slots: slots & 1 };
            self.create_bind_group(device, layouts, textures, binding)
        });
        (self.create_bind_group(device, layouts, textures, binding), shadow)
    }

    /// The bind group of `binding.slot`, for `binding.material` read as `binding.occlusion` says,
    /// binding the slots in `binding.slots`.
    fn create_bind_group(
        &mut self,
        device: &wgpu::Device,
        layouts: &SceneLayouts,
        textures: &mut TextureCache,
        binding: SlotBinding<'_>,
    ) -> wgpu::BindGroup {
        let SlotBinding { slot, material, occlusion, slots } = binding;
        self.stats.bind_groups_created += 1;
        let handles = material.texture_slots();
        let samplers: Vec<wgpu::Sampler> = handles.iter().map(|s| textures.sampler(device, s.sampler)).collect();
        let layout = layouts.material(device, slots);
        let mut resolved: Vec<&wgpu::TextureView> =
            handles.iter().enumerate().map(|(i, s)| &textures.resolve(i, s.texture).view).collect();
        if let OcclusionRead::Packed(a, b) = occlusion
            && let Some(view) = textures.packed_view(a, b)
        {
            resolved[TEXTURE_SLOT_METALLIC_ROUGHNESS] = view;
        }
        let mut entries = vec![wgpu::BindGroupEntry {
            binding: bindings::MATERIAL,
            resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                buffer: &self.buffer,
                offset: slot as u64 * MATERIAL_STRIDE,
                size: wgpu::BufferSize::new(std::mem::size_of::<MaterialUniforms>() as u64),
            }),
        }];
        let bound = resolved.iter().enumerate().take(MATERIAL_TEXTURE_SLOTS as usize);
        for (i, texture) in bound.filter(|(i, _)| slots & (1 << i) != 0) {
            entries.push(wgpu::BindGroupEntry {
                binding: bindings::texture(i as u32),
                resource: wgpu::BindingResource::TextureView(texture),
            });
            entries.push(wgpu::BindGroupEntry {
                binding: bindings::sampler(i as u32),
                resource: wgpu::BindingResource::Sampler(&samplers[i]),
            });
        }
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("material::bind_group"),
            layout: &layout,
            entries: &entries,
        })
    }

    fn write(&mut self, queue: &wgpu::Queue, slot: u32, material: &PbrMaterial) {
        let uniforms = material_data(material);
        queue.write_buffer(&self.buffer, slot as u64 * MATERIAL_STRIDE, bytemuck::bytes_of(&uniforms));
        self.stats.writes += 1;
    }

    /// A free slot, the buffer doubled when there is none (every slot's contents and bind
    /// group are then made again).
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
        if self.entries.len() as u32 == self.capacity {
            self.capacity *= 2;
            self.buffer = Self::create_buffer(device, self.capacity);
            for id in 0..self.entries.len() as u32 {
                let Some((material, occlusion, variant)) = self.entry(id).map(|e| (e.material, e.occlusion, e.variant))
                else {
                    continue;
                };
                let slots = variant.textures & SLOT_BITS;
                let binding = SlotBinding { slot: id, material: &material, occlusion, slots };
                let groups = self.create_bind_groups(device, layouts, textures, binding);
                self.write(queue, id, &material);
                if let Some(Some(e)) = self.entries.get_mut(id as usize) {
                    (e.bind_group, e.shadow_bind_group) = groups;
                }
            }
        }
        self.entries.push(None);
        self.entries.len() as u32 - 1
    }
}
