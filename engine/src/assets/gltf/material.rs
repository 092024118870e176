//! Materials: the metallic-roughness factors, their textures' samplers, UV sets and
//! `KHR_texture_transform`, emissive strength and unlit, and which images each colour space needs.

use gltf::json;
use gltf::json::extensions::texture::TextureTransform;
use gltf::json::validation::Checked;

use super::accessor::Document;
use super::{GltfError, MaterialDesc, TextureRef};
use crate::ecs::{AlphaMode, Filter, SamplerSettings, UvTransform, WrapMode};

pub(super) fn sampler_settings(root: &json::Root, texture: &json::Texture) -> SamplerSettings {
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

/// How an image's texels become the texture a material slot samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) enum Texels {
    /// Data, as stored.
    Linear,
    /// Colour, sRGB-encoded (sampled through an sRGB format).
    Srgb,
    /// `KHR_materials_pbrSpecularGlossiness`' specular-glossiness texture read as a
    /// metallic-roughness one: G = 1 - glossiness factor x A (the roughness), B = 0 (no metal);
    /// the factor's bits.
    RoughnessFromGlossiness(u32),
}

impl Texels {
    /// The colour space of the texture made.
    pub(super) fn srgb(self) -> bool {
        self == Texels::Srgb
    }

    /// `rgba8` (row-major RGBA) made into these texels.
    pub(super) fn apply(self, rgba8: &mut [u8]) {
        if let Texels::RoughnessFromGlossiness(bits) = self {
            let glossiness = f32::from_bits(bits);
            for texel in rgba8.chunks_exact_mut(4) {
                let roughness = (1.0 - glossiness * texel[3] as f32 / 255.0).clamp(0.0, 1.0);
                texel.copy_from_slice(&[255, (roughness * 255.0).round() as u8, 0, 255]);
            }
        }
    }
}

/// Which images each use needs: (glTF image index, how its texels are read) → index into
/// `ModelData::images`.
#[derive(Default)]
pub(super) struct ImageUses {
    pub(super) uses: Vec<(usize, Texels)>,
    pub(super) index: std::collections::HashMap<(usize, Texels), usize>,
}

impl ImageUses {
    pub(super) fn slot(&mut self, image: usize, texels: Texels) -> usize {
        *self.index.entry((image, texels)).or_insert_with(|| {
            self.uses.push((image, texels));
            self.uses.len() - 1
        })
    }
}

/// Whether a texture names its image: `source` may be left out (an extension may supply the
/// image), which the `gltf` crate reads as image `u32::MAX`.
pub(super) fn has_source(texture: &json::Texture) -> bool {
    texture.source.value() != u32::MAX as usize
}

/// A material's reference to a texture, as its `textureInfo` (or normal / occlusion texture
/// info) gives it.
pub(super) struct TextureInfo<'a> {
    /// The texture's index in the document's `textures`.
    pub index: usize,
    /// The UV set (`texCoord`), unless the transform overrides it.
    pub tex_coord: u32,
    /// Its `KHR_texture_transform`, if any.
    pub transform: Option<&'a TextureTransform>,
    /// How the slot reads the image: data, colour (sRGB-encoded), or converted.
    pub texels: Texels,
}

/// The slot a material's texture reference fills: its image (marked as used, read as
/// `info.texels` says), UV set, sampler and transform; `None` for a texture without an image.
pub(super) fn texture_ref(
    doc: &Document,
    uses: &mut ImageUses,
    location: &str,
    info: TextureInfo<'_>,
) -> Result<Option<TextureRef>, GltfError> {
    let TextureInfo { index, tex_coord, transform: texture_transform, texels } = info;
    let root = &doc.root;
    let texture =
        root.textures.get(index).ok_or_else(|| doc.ctx.err(location, format!("texture {index} does not exist")))?;
    if !has_source(texture) {
        log::warn!(
            "{}: {location}: textures[{index}] has no source (an extension this loader lacks may supply it); \
             the slot is left empty",
            doc.ctx.file.display()
        );
        return Ok(None);
    }
    let image = texture.source.value();
    if image >= root.images.len() {
        return Err(doc.ctx.err(format!("textures[{index}]"), format!("image {image} does not exist")));
    }
    let mut uv_set = tex_coord;
    let mut transform = UvTransform::default();
    if let Some(t) = texture_transform {
        transform = UvTransform { offset: t.offset.0, rotation: t.rotation.0, scale: t.scale.0 };
        if let Some(tc) = t.tex_coord {
            uv_set = tc;
        }
    }
    if uv_set > 1 {
        log::warn!("{}: {location}: TEXCOORD_{uv_set} is not supported; using TEXCOORD_0", doc.ctx.file.display());
        uv_set = 0;
    }
    Ok(Some(TextureRef {
        image: uses.slot(image, texels),
        uv_set,
        sampler: sampler_settings(root, texture),
        transform,
    }))
}

/// The `KHR_texture_transform` of a `textureInfo` the `gltf` crate reads (base colour,
/// metallic-roughness, emissive).
fn info_transform(ext: Option<&json::extensions::texture::Info>) -> Option<&TextureTransform> {
    ext.and_then(|e| e.texture_transform.as_ref())
}

/// The `KHR_texture_transform` of a normal or occlusion texture: the `gltf` crate keeps the
/// extensions of those two as raw JSON (`others`), so it is read here, with the same schema as
/// the other slots'; one that does not fit it is an error naming `location`.
pub(super) fn raw_transform(
    doc: &Document,
    location: &str,
    others: Option<&serde_json::Map<String, serde_json::Value>>,
) -> Result<Option<TextureTransform>, GltfError> {
    let Some(value) = others.and_then(|o| o.get("KHR_texture_transform")) else { return Ok(None) };
    let mut value = value.clone();
    // `extras` may be any JSON value; the loader reads none (as `lenient` does for the rest).
    if let Some(map) = value.as_object_mut() {
        map.remove("extras");
    }
    serde_json::from_value(value)
        .map(Some)
        .map_err(|e| doc.ctx.err(format!("{location}.extensions.KHR_texture_transform"), e.to_string()))
}

pub(super) fn finite_or(v: f32, default: f32) -> f32 {
    if v.is_finite() { v } else { default }
}

pub(super) fn material_desc(doc: &Document, uses: &mut ImageUses, index: usize) -> Result<MaterialDesc, GltfError> {
    let m = &doc.root.materials[index];
    let loc = format!("materials[{index}]");
    let pbr = &m.pbr_metallic_roughness;
    let ext = m.extensions.as_ref();
    let mut textures = [None; crate::ecs::TEXTURE_SLOTS.len()];
    // One texture reference of this material: its place in the file, texture index, UV set,
    // transform and colour space.
    let mut slot = |l: &str, index: usize, tex_coord: u32, transform: Option<&TextureTransform>, srgb: bool| {
        let texels = if srgb { Texels::Srgb } else { Texels::Linear };
        texture_ref(doc, uses, l, TextureInfo { index, tex_coord, transform, texels })
    };
    if let Some(t) = &pbr.base_color_texture {
        let l = format!("{loc}.pbrMetallicRoughness.baseColorTexture");
        textures[0] = slot(&l, t.index.value(), t.tex_coord, info_transform(t.extensions.as_ref()), true)?;
    }
    if let Some(t) = &pbr.metallic_roughness_texture {
        let l = format!("{loc}.pbrMetallicRoughness.metallicRoughnessTexture");
        textures[1] = slot(&l, t.index.value(), t.tex_coord, info_transform(t.extensions.as_ref()), false)?;
    }
    if let Some(t) = &m.normal_texture {
        let l = format!("{loc}.normalTexture");
        let transform = raw_transform(doc, &l, t.extensions.as_ref().map(|e| &e.others))?;
        textures[2] = slot(&l, t.index.value(), t.tex_coord, transform.as_ref(), false)?;
    }
    if let Some(t) = &m.occlusion_texture {
        let l = format!("{loc}.occlusionTexture");
        let transform = raw_transform(doc, &l, t.extensions.as_ref().map(|e| &e.others))?;
        textures[3] = slot(&l, t.index.value(), t.tex_coord, transform.as_ref(), false)?;
    }
    if let Some(t) = &m.emissive_texture {
        let l = format!("{loc}.emissiveTexture");
        textures[4] = slot(&l, t.index.value(), t.tex_coord, info_transform(t.extensions.as_ref()), true)?;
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
    let mut material = material;
    if let Some(others) = ext.map(|e| &e.others) {
        super::extensions::read_material_extensions(doc, uses, index, others, (&mut material, &mut textures))?;
    }
    Ok(MaterialDesc { name: m.name.clone(), material, textures })
}
