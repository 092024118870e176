//! What identifies a material in the [`super::materials::MaterialCache`]: every field of a
//! [`PbrMaterial`] as bits, so that equal materials share one slot and a NaN equals itself.

use crate::ecs::{AlphaMode, PbrMaterial, SamplerSettings, TEXTURE_SLOTS, TextureHandle, TextureSlot, UvTransform};

/// A texture transform as bits (what [`MaterialKey`] compares; a NaN equals itself).
pub(super) fn transform_bits(t: &UvTransform) -> [u32; 5] {
    [t.offset[0], t.offset[1], t.rotation, t.scale[0], t.scale[1]].map(f32::to_bits)
}

/// The value that identifies a material: every field of [`PbrMaterial`] as bits, so that equal
/// materials (on however many entities) share one slot and one bind group.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) struct MaterialKey {
    factors: [u32; FACTORS],
    slots: [(Option<TextureHandle>, u32, SamplerSettings, [u32; 5]); TEXTURE_SLOTS.len()],
}

/// How many words [`factor_bits`] gives.
const FACTORS: usize = 45;

/// Every field of a material but its texture slots, as bits (a NaN equals itself).
fn factor_bits(m: &PbrMaterial) -> [u32; FACTORS] {
    let (alpha_mode, cutoff) = match m.alpha_mode {
        AlphaMode::Opaque => (0, 0.0),
        AlphaMode::Mask { cutoff } => (1, cutoff),
        AlphaMode::Blend => (2, 0.0),
    };
    let [r, g, b, a] = m.base_color.map(f32::to_bits);
    let [er, eg, eb] = m.emissive.map(f32::to_bits);
    let [sr, sg, sb] = m.specular_color.map(f32::to_bits);
    let bits = f32::to_bits;
    [
        r,
        g,
        b,
        a,
        er,
        eg,
        eb,
        bits(m.emissive_strength),
        bits(m.metallic),
        bits(m.roughness),
        bits(m.normal_scale),
        bits(m.occlusion_strength),
        alpha_mode,
        bits(cutoff),
        m.double_sided as u32,
        m.unlit as u32,
        bits(m.specular),
        sr,
        sg,
        sb,
        bits(m.transmission),
        bits(m.ior),
        bits(m.clearcoat),
        bits(m.clearcoat_roughness),
        bits(m.clearcoat_normal_scale),
        bits(m.anisotropy_strength),
        bits(m.anisotropy_rotation),
        bits(m.iridescence),
        bits(m.iridescence_ior),
        bits(m.iridescence_thickness_min),
        bits(m.iridescence_thickness_max),
        bits(m.sheen_color[0]),
        bits(m.sheen_color[1]),
        bits(m.sheen_color[2]),
        bits(m.sheen_roughness),
        bits(m.thickness),
        bits(m.attenuation_distance),
        bits(m.attenuation_color[0]),
        bits(m.attenuation_color[1]),
        bits(m.attenuation_color[2]),
        bits(m.dispersion),
        bits(m.diffuse_transmission),
        bits(m.diffuse_transmission_color[0]),
        bits(m.diffuse_transmission_color[1]),
        bits(m.diffuse_transmission_color[2]),
    ]
}

impl MaterialKey {
    pub(super) fn of(m: &PbrMaterial) -> Self {
        let slots = m.texture_slots().map(|s| (s.texture, s.uv_set, s.sampler, transform_bits(&s.transform)));
        Self { factors: factor_bits(m), slots }
    }
}

/// Whether `a` and `b` are the same bits, so have the same [`MaterialKey`]. The instance sync
/// asks it of every drawable entity each frame. It combines the fields' differences without
/// branches: the derived `==` stops at each field and compares floats as floats, so a NaN factor
/// was never equal to itself and its entity took its material again every frame.
pub(super) fn same_bits(a: &PbrMaterial, b: &PbrMaterial) -> bool {
    let f = |x: f32, y: f32| x.to_bits() ^ y.to_bits();
    let slot = |x: &TextureSlot, y: &TextureSlot| {
        ((x.texture != y.texture) as u32)
            | (x.uv_set ^ y.uv_set)
            | ((x.sampler != y.sampler) as u32)
            | f(x.transform.offset[0], y.transform.offset[0])
            | f(x.transform.offset[1], y.transform.offset[1])
            | f(x.transform.rotation, y.transform.rotation)
            | f(x.transform.scale[0], y.transform.scale[0])
            | f(x.transform.scale[1], y.transform.scale[1])
    };
    let factors = factor_bits(a).iter().zip(factor_bits(b)).fold(0, |d, (x, y)| d | (x ^ y));
    let slots = a.texture_slots().into_iter().zip(b.texture_slots()).fold(0, |d, (x, y)| d | slot(x, y));
    factors | slots == 0
}
