//! The material extensions past the core, read from the material's raw JSON (the `gltf` crate
//! keeps the ones it is not built with in `others`, as Bevy reads them): `KHR_materials_ior`,
//! `KHR_materials_specular`, `KHR_materials_clearcoat`, `KHR_materials_anisotropy`,
//! `KHR_materials_iridescence`, `KHR_materials_sheen`, `KHR_materials_transmission`,
//! `KHR_materials_volume`, `KHR_materials_dispersion` and `KHR_materials_diffuse_transmission`,
//! and
//! `KHR_materials_pbrSpecularGlossiness` converted on load. One mechanism for all of them: a
//! factor with its specification's default where it is absent, and a texture reference in the
//! core's `textureInfo` schema (with its `KHR_texture_transform`). A field of the wrong type is
//! an error naming where it is; an out-of-range value is clamped into the range the
//! specification gives.

use gltf::json;
use serde_json::{Map, Value};

use super::accessor::Document;
use super::material::{ImageUses, Texels, TextureInfo, finite_or, raw_transform, texture_ref};
use super::{GltfError, TextureRef};
use crate::ecs::{PbrMaterial, TEXTURE_SLOTS};

/// Texture slot indices ([`TEXTURE_SLOTS`] order).
const BASE_COLOR: usize = 0;
const METALLIC_ROUGHNESS: usize = 1;
const SPECULAR: usize = 5;
const SPECULAR_COLOR: usize = 6;
const CLEARCOAT: usize = 7;
const CLEARCOAT_ROUGHNESS: usize = 8;
const CLEARCOAT_NORMAL: usize = 9;
const ANISOTROPY: usize = 10;
const IRIDESCENCE: usize = 11;
const IRIDESCENCE_THICKNESS: usize = 12;
const SHEEN_COLOR: usize = 13;
const SHEEN_ROUGHNESS: usize = 14;
const TRANSMISSION: usize = 15;
const THICKNESS: usize = 16;
const DIFFUSE_TRANSMISSION: usize = 17;
const DIFFUSE_TRANSMISSION_COLOR: usize = 18;

/// One extension object of one material, and where it is in the file.
struct Extension<'a> {
    doc: &'a Document<'a>,
    location: String,
    fields: &'a Map<String, Value>,
}

impl Extension<'_> {
    fn err(&self, key: &str, what: &str) -> GltfError {
        self.doc.ctx.err(format!("{}.{key}", self.location), what.to_string())
    }

    /// A number field, `default` where it is absent.
    fn number(&self, key: &str, default: f32) -> Result<f32, GltfError> {
        match self.fields.get(key) {
            None => Ok(default),
            Some(v) => v.as_f64().map(|n| finite_or(n as f32, default)).ok_or_else(|| self.err(key, "is not a number")),
        }
    }

    /// A factor in [0, 1], `default` where it is absent.
    fn factor(&self, key: &str, default: f32) -> Result<f32, GltfError> {
        Ok(self.number(key, default)?.clamp(0.0, 1.0))
    }

    /// An array of N numbers, each at least 0 (a linear colour, a colour and alpha), `default`
    /// where it is absent.
    fn numbers<const N: usize>(&self, key: &str, default: [f32; N]) -> Result<[f32; N], GltfError> {
        let Some(v) = self.fields.get(key) else { return Ok(default) };
        let what = format!("is not an array of {N} numbers");
        let items = v.as_array().filter(|a| a.len() == N).ok_or_else(|| self.err(key, &what))?;
        let mut out = default;
        for (i, item) in items.iter().enumerate() {
            let n = item.as_f64().ok_or_else(|| self.err(key, &what))?;
            out[i] = finite_or(n as f32, default[i]).max(0.0);
        }
        Ok(out)
    }

    /// A `textureInfo` field into texture slot `slot` of `textures`; for a normal texture
    /// (`normalTextureInfo`) its `scale` too.
    fn texture(
        &self,
        uses: &mut ImageUses,
        key: &str,
        (slot, texels): (usize, Texels),
        textures: &mut [Option<TextureRef>; TEXTURE_SLOTS.len()],
    ) -> Result<Option<f32>, GltfError> {
        let Some(value) = self.fields.get(key) else { return Ok(None) };
        let location = format!("{}.{key}", self.location);
        let info: json::material::NormalTexture = serde_json::from_value(strip_extras(value))
            .map_err(|e| self.doc.ctx.err(&location, format!("is not a textureInfo: {e}")))?;
        let transform = raw_transform(self.doc, &location, info.extensions.as_ref().map(|e| &e.others))?;
        let tex_coord = info.tex_coord;
        textures[slot] = texture_ref(
            self.doc,
            uses,
            &location,
            TextureInfo { index: info.index.value(), tex_coord, transform: transform.as_ref(), texels },
        )?;
        Ok(Some(finite_or(info.scale, 1.0)))
    }
}

/// `value` without its `extras` (any JSON; the loader reads none, as `lenient` does for the rest).
fn strip_extras(value: &Value) -> Value {
    let mut value = value.clone();
    if let Some(map) = value.as_object_mut() {
        map.remove("extras");
    }
    value
}

/// The textures a material's extensions name (every `…Texture` field's `index`, of any
/// extension), so that the buffers their images are in are read.
pub(super) fn texture_indices(others: &Map<String, Value>) -> Vec<usize> {
    others
        .values()
        .filter_map(Value::as_object)
        .flat_map(|fields| fields.iter())
        .filter(|(key, _)| key.ends_with("Texture"))
        .filter_map(|(_, info)| info.get("index")?.as_u64())
        .map(|i| i as usize)
        .collect()
}

/// The material's extension called `name`, if it has it as an object.
fn extension<'a>(
    doc: &'a Document<'a>,
    index: usize,
    others: &'a Map<String, Value>,
    name: &str,
) -> Result<Option<Extension<'a>>, GltfError> {
    let Some(value) = others.get(name) else { return Ok(None) };
    let location = format!("materials[{index}].extensions.{name}");
    let fields = value.as_object().ok_or_else(|| doc.ctx.err(&location, "is not an object".to_string()))?;
    Ok(Some(Extension { doc, location, fields }))
}

/// Reads material `index`'s ior, specular, clear-coat, anisotropy, iridescence, sheen,
/// transmission, volume, dispersion, diffuse-transmission and specular-glossiness extensions from its raw extension JSON
/// `others` into `material` and the extension slots of `textures`.
pub(super) fn read_material_extensions(
    doc: &Document,
    uses: &mut ImageUses,
    index: usize,
    others: &Map<String, Value>,
    (material, textures): (&mut PbrMaterial, &mut [Option<TextureRef>; TEXTURE_SLOTS.len()]),
) -> Result<(), GltfError> {
    if let Some(e) = extension(doc, index, others, "KHR_materials_ior")? {
        let ior = e.number("ior", 1.5)?;
        // The schema's range: 1 and above (an index below 1 has no dielectric meaning here).
        if ior < 1.0 {
            log::warn!("{}: {}.ior is {ior}, below 1; using 1", doc.ctx.file.display(), e.location);
        }
        material.ior = ior.max(1.0);
    }
    if let Some(e) = extension(doc, index, others, "KHR_materials_specular")? {
        material.specular = e.factor("specularFactor", 1.0)?;
        material.specular_color = e.numbers("specularColorFactor", [1.0; 3])?;
        e.texture(uses, "specularTexture", (SPECULAR, Texels::Linear), textures)?;
        e.texture(uses, "specularColorTexture", (SPECULAR_COLOR, Texels::Srgb), textures)?;
    }
    if let Some(e) = extension(doc, index, others, "KHR_materials_clearcoat")? {
        material.clearcoat = e.factor("clearcoatFactor", 0.0)?;
        material.clearcoat_roughness = e.factor("clearcoatRoughnessFactor", 0.0)?;
        e.texture(uses, "clearcoatTexture", (CLEARCOAT, Texels::Linear), textures)?;
        e.texture(uses, "clearcoatRoughnessTexture", (CLEARCOAT_ROUGHNESS, Texels::Linear), textures)?;
        if let Some(scale) = e.texture(uses, "clearcoatNormalTexture", (CLEARCOAT_NORMAL, Texels::Linear), textures)? {
            material.clearcoat_normal_scale = scale;
        }
    }
    if let Some(e) = extension(doc, index, others, "KHR_materials_anisotropy")? {
        material.anisotropy_strength = e.factor("anisotropyStrength", 0.0)?;
        material.anisotropy_rotation = e.number("anisotropyRotation", 0.0)?;
        e.texture(uses, "anisotropyTexture", (ANISOTROPY, Texels::Linear), textures)?;
    }
    if let Some(e) = extension(doc, index, others, "KHR_materials_iridescence")? {
        material.iridescence = e.factor("iridescenceFactor", 0.0)?;
        // The film's index is at least 1 and its thicknesses are lengths (nanometres).
        material.iridescence_ior = e.number("iridescenceIor", 1.3)?.max(1.0);
        material.iridescence_thickness_min = e.number("iridescenceThicknessMinimum", 100.0)?.max(0.0);
        material.iridescence_thickness_max = e.number("iridescenceThicknessMaximum", 400.0)?.max(0.0);
        e.texture(uses, "iridescenceTexture", (IRIDESCENCE, Texels::Linear), textures)?;
        e.texture(uses, "iridescenceThicknessTexture", (IRIDESCENCE_THICKNESS, Texels::Linear), textures)?;
    }
    if let Some(e) = extension(doc, index, others, "KHR_materials_sheen")? {
        material.sheen_color = e.numbers("sheenColorFactor", [0.0; 3])?.map(|c| c.min(1.0));
        material.sheen_roughness = e.factor("sheenRoughnessFactor", 0.0)?;
        e.texture(uses, "sheenColorTexture", (SHEEN_COLOR, Texels::Srgb), textures)?;
        e.texture(uses, "sheenRoughnessTexture", (SHEEN_ROUGHNESS, Texels::Linear), textures)?;
    }
    if let Some(e) = extension(doc, index, others, "KHR_materials_transmission")? {
        material.transmission = e.factor("transmissionFactor", 0.0)?;
        e.texture(uses, "transmissionTexture", (TRANSMISSION, Texels::Linear), textures)?;
    }
    if let Some(e) = extension(doc, index, others, "KHR_materials_volume")? {
        // A thickness and a distance are lengths; the distance's default is infinity (no
        // absorption), and the schema's minimum is exclusive of 0.
        material.thickness = e.number("thicknessFactor", 0.0)?.max(0.0);
        let distance = e.number("attenuationDistance", f32::INFINITY)?;
        material.attenuation_distance = if distance > 0.0 { distance } else { f32::INFINITY };
        material.attenuation_color = e.numbers("attenuationColor", [1.0; 3])?.map(|c| c.min(1.0));
        e.texture(uses, "thicknessTexture", (THICKNESS, Texels::Linear), textures)?;
    }
    if let Some(e) = extension(doc, index, others, "KHR_materials_dispersion")? {
        material.dispersion = e.number("dispersion", 0.0)?.max(0.0);
    }
    if let Some(e) = extension(doc, index, others, "KHR_materials_diffuse_transmission")? {
        material.diffuse_transmission = e.factor("diffuseTransmissionFactor", 0.0)?;
        material.diffuse_transmission_color =
            e.numbers("diffuseTransmissionColorFactor", [1.0; 3])?.map(|c| c.min(1.0));
        e.texture(uses, "diffuseTransmissionTexture", (DIFFUSE_TRANSMISSION, Texels::Linear), textures)?;
        e.texture(uses, "diffuseTransmissionColorTexture", (DIFFUSE_TRANSMISSION_COLOR, Texels::Srgb), textures)?;
    }
    if let Some(e) = extension(doc, index, others, "KHR_materials_pbrSpecularGlossiness")? {
        specular_glossiness(&e, uses, (material, textures))?;
    }
    Ok(())
}

/// `KHR_materials_pbrSpecularGlossiness` as the metallic-roughness material with
/// `KHR_materials_specular` that reflects alike: a dielectric (metallic 0) whose base colour is
/// the diffuse colour, whose F0 is the specular colour (the specular colour factor is it over
/// the 0.04 of index 1.5, capped at F0 = 1 as the specular extension caps it; F90 is 1) and whose
/// roughness is 1 - glossiness. The specular-glossiness texture serves twice: its RGB as the
/// specular colour texture, and its A, times the glossiness factor, as a metallic-roughness
/// texture made from it on load ([`Texels::RoughnessFromGlossiness`]). The one difference left:
/// the extension scales its diffuse by 1 - max(F0), where this model, like the core, leaves the
/// diffuse lobe (1 - F) of each direction's Fresnel.
fn specular_glossiness(
    e: &Extension<'_>,
    uses: &mut ImageUses,
    (material, textures): (&mut PbrMaterial, &mut [Option<TextureRef>; TEXTURE_SLOTS.len()]),
) -> Result<(), GltfError> {
    // The extension replaces pbrMetallicRoughness wholly.
    textures[BASE_COLOR] = None;
    textures[METALLIC_ROUGHNESS] = None;
    let diffuse = e.numbers("diffuseFactor", [1.0; 4])?;
    material.base_color = diffuse.map(|c| c.min(1.0));
    let specular = e.numbers("specularFactor", [1.0; 3])?;
    material.specular_color = specular.map(|c| c.min(1.0) / 0.04);
    material.specular = 1.0;
    material.ior = 1.5;
    material.metallic = 0.0;
    let glossiness = e.factor("glossinessFactor", 1.0)?;
    material.roughness = 1.0 - glossiness;
    e.texture(uses, "diffuseTexture", (BASE_COLOR, Texels::Srgb), textures)?;
    let converted = Texels::RoughnessFromGlossiness(glossiness.to_bits());
    if e.texture(uses, "specularGlossinessTexture", (METALLIC_ROUGHNESS, converted), textures)?.is_some() {
        // Roughness is the made texture's alone; the specular colour is the texture's RGB.
        material.roughness = 1.0;
        e.texture(uses, "specularGlossinessTexture", (SPECULAR_COLOR, Texels::Srgb), textures)?;
    }
    Ok(())
}
