//! Animations, read from their JSON (the `gltf` crate's schema has no `KHR_animation_pointer`
//! channels): samplers through the checked accessors, channels aimed at the scene's nodes (core
//! paths) or, through `KHR_animation_pointer`, at material and light properties. An animation
//! with bad data (a sampler or accessor that does not exist, key times that do not increase, an
//! output count that does not match) is dropped with a one-line warning naming it; the model
//! still loads.

use std::collections::HashMap;

use gltf::json;
use serde_json::Value;

use super::accessor::Document;
use super::{NodeDesc, PrimitiveData};
use crate::animation::{AnimationClip, Channel, Interpolation, Property, Sampler, Target};

/// Every accessor the animations' samplers name (their buffers are loaded with the scene's).
pub(super) fn accessors(animations: &[Value]) -> Vec<usize> {
    let samplers = animations.iter().filter_map(|a| a.get("samplers")?.as_array()).flatten();
    samplers.flat_map(|s| [index(s.get("input")), index(s.get("output"))]).flatten().collect()
}

/// A JSON number that is a valid index.
fn index(value: Option<&Value>) -> Option<usize> {
    let v = value?.as_f64()?;
    (v >= 0.0 && v.fract() == 0.0 && v < u32::MAX as f64).then_some(v as usize)
}

/// The file's animations as clips, their node targets mapped to indices into `nodes`.
pub(super) fn read_animations(
    doc: &Document,
    animations: &[Value],
    nodes: &[NodeDesc],
    primitives: &[PrimitiveData],
) -> Vec<AnimationClip> {
    let node_of: HashMap<usize, usize> = nodes.iter().enumerate().map(|(i, n)| (n.gltf_index, i)).collect();
    let lights =
        doc.root.extensions.as_ref().and_then(|e| e.khr_lights_punctual.as_ref()).map_or(0, |l| l.lights.len());
    let scope = Scope { node_of: &node_of, nodes, primitives, materials: doc.root.materials.len(), lights };
    let mut clips = Vec::new();
    for (i, animation) in animations.iter().enumerate() {
        match read_animation(doc, &scope, i, animation) {
            Ok(Some(clip)) => clips.push(clip),
            Ok(None) => {}
            Err(message) => {
                log::warn!("{}: animations[{i}]: {message}; the animation is dropped", doc.ctx.file.display())
            }
        }
    }
    clips
}

struct Scope<'a> {
    node_of: &'a HashMap<usize, usize>,
    nodes: &'a [NodeDesc],
    primitives: &'a [PrimitiveData],
    materials: usize,
    lights: usize,
}

impl Scope<'_> {
    /// How many morph targets node `node`'s mesh has (0 without a mesh or targets).
    fn targets(&self, node: usize) -> usize {
        let prims = &self.nodes[node].primitives;
        prims
            .iter()
            .filter_map(|&p| self.primitives[p].deformation.as_ref())
            .map(|d| d.targets.len())
            .max()
            .unwrap_or(0)
    }
}

fn read_animation(
    doc: &Document,
    scope: &Scope,
    number: usize,
    animation: &Value,
) -> Result<Option<AnimationClip>, String> {
    let name = animation.get("name").and_then(Value::as_str).map(str::to_owned);
    let samplers_json = animation.get("samplers").and_then(Value::as_array).ok_or("it has no samplers array")?;
    let channels_json = animation.get("channels").and_then(Value::as_array).ok_or("it has no channels array")?;
    let mut clip = AnimationClip { name, ..AnimationClip::default() };
    // (glTF sampler, width) → index into clip.samplers: a sampler is read once per width.
    let mut read: HashMap<(usize, usize), usize> = HashMap::new();
    let mut skipped: Vec<String> = Vec::new();
    for (c, channel) in channels_json.iter().enumerate() {
        let loc = format!("channels[{c}]");
        let sampler = index(channel.get("sampler")).ok_or_else(|| format!("{loc} has no valid sampler"))?;
        let target = channel.get("target").ok_or_else(|| format!("{loc} has no target"))?;
        let path = target.get("path").and_then(Value::as_str).ok_or_else(|| format!("{loc}.target has no path"))?;
        let aim = if path == "pointer" {
            let pointer = target
                .pointer("/extensions/KHR_animation_pointer/pointer")
                .and_then(Value::as_str)
                .ok_or_else(|| format!("{loc}: a pointer channel without KHR_animation_pointer.pointer"))?;
            match parse_pointer(pointer) {
                Some(aim) => aim,
                None => {
                    skipped.push(pointer.to_owned());
                    continue;
                }
            }
        } else {
            let property = match path {
                "translation" => Property::Translation,
                "rotation" => Property::Rotation,
                "scale" => Property::Scale,
                "weights" => Property::Weights,
                other => return Err(format!("{loc}.target.path {other:?} is not a glTF path")),
            };
            // A channel without a node is allowed (another extension may aim it); nothing to play.
            let Some(node) = index(target.get("node")) else { continue };
            (Target::Node(node), property)
        };
        let (target, property) = aim;
        // Map the target into the scene; one outside it is skipped.
        let target = match target {
            Target::Node(node) => match scope.node_of.get(&node) {
                Some(&n) => Target::Node(n),
                None if node < doc.root.nodes.len() => continue,
                None => return Err(format!("{loc}: node {node} does not exist")),
            },
            Target::Material(m) if m >= scope.materials => return Err(format!("{loc}: material {m} does not exist")),
            Target::Light(l) if l >= scope.lights => return Err(format!("{loc}: light {l} does not exist")),
            other => other,
        };
        let width = match (property.width(), target) {
            (Some(w), _) => w,
            (None, Target::Node(n)) => match scope.targets(n) {
                0 => {
                    log::warn!(
                        "{}: animations[{number}].{loc}: weights for a mesh without morph targets",
                        doc.ctx.file.display()
                    );
                    continue;
                }
                t => t,
            },
            (None, _) => continue,
        };
        let slot = match read.get(&(sampler, width)) {
            Some(&s) => s,
            None => {
                let s = read_sampler(doc, samplers_json, sampler, width)?;
                clip.duration = clip.duration.max(s.end());
                clip.samplers.push(s);
                read.insert((sampler, width), clip.samplers.len() - 1);
                clip.samplers.len() - 1
            }
        };
        clip.channels.push(Channel { target, property, sampler: slot });
    }
    if !skipped.is_empty() {
        log::warn!(
            "{}: animations[{number}]: {} pointer channel(s) aim at properties this engine does not animate (first: {}); they are ignored",
            doc.ctx.file.display(),
            skipped.len(),
            skipped[0]
        );
    }
    Ok((!clip.channels.is_empty()).then_some(clip))
}

fn read_sampler(doc: &Document, samplers: &[Value], index_: usize, width: usize) -> Result<Sampler, String> {
    use json::accessor::Type;
    let loc = format!("samplers[{index_}]");
    let sampler = samplers.get(index_).ok_or_else(|| format!("sampler {index_} does not exist"))?;
    let interpolation = match sampler.get("interpolation").and_then(Value::as_str) {
        None | Some("LINEAR") => Interpolation::Linear,
        Some("STEP") => Interpolation::Step,
        Some("CUBICSPLINE") => Interpolation::CubicSpline,
        Some(other) => return Err(format!("{loc}.interpolation {other:?} is not LINEAR, STEP or CUBICSPLINE")),
    };
    let input = index(sampler.get("input")).ok_or_else(|| format!("{loc} has no valid input"))?;
    let output = index(sampler.get("output")).ok_or_else(|| format!("{loc} has no valid output"))?;
    let (input, _) = doc.read_floats(input, &format!("{loc}.input"), &[Type::Scalar]).map_err(|e| e.message)?;
    let types = [Type::Scalar, Type::Vec3, Type::Vec4];
    let (output, _) = doc.read_floats(output, &format!("{loc}.output"), &types).map_err(|e| e.message)?;
    let sampler = Sampler { input, output, interpolation, width };
    sampler.check().map_err(|e| format!("{loc}: {e}"))?;
    Ok(sampler)
}

/// The target and property a `KHR_animation_pointer` JSON pointer names, where this engine
/// renders it.
fn parse_pointer(pointer: &str) -> Option<(Target, Property)> {
    let parts: Vec<&str> = pointer.strip_prefix('/')?.split('/').collect();
    let number = |s: &str| s.parse::<usize>().ok();
    Some(match parts.as_slice() {
        ["nodes", n, path] => {
            let property = match *path {
                "translation" => Property::Translation,
                "rotation" => Property::Rotation,
                "scale" => Property::Scale,
                "weights" => Property::Weights,
                _ => return None,
            };
            (Target::Node(number(n)?), property)
        }
        ["materials", m, rest @ ..] => {
            let property = match rest {
                ["pbrMetallicRoughness", "baseColorFactor"] => Property::BaseColor,
                ["pbrMetallicRoughness", "metallicFactor"] => Property::Metallic,
                ["pbrMetallicRoughness", "roughnessFactor"] => Property::Roughness,
                ["emissiveFactor"] => Property::Emissive,
                ["extensions", "KHR_materials_emissive_strength", "emissiveStrength"] => Property::EmissiveStrength,
                ["alphaCutoff"] => Property::AlphaCutoff,
                ["normalTexture", "scale"] => Property::NormalScale,
                ["occlusionTexture", "strength"] => Property::OcclusionStrength,
                ["extensions", "KHR_materials_ior", "ior"] => Property::Ior,
                ["extensions", "KHR_materials_specular", "specularFactor"] => Property::Specular,
                ["extensions", "KHR_materials_specular", "specularColorFactor"] => Property::SpecularColor,
                ["extensions", "KHR_materials_clearcoat", "clearcoatFactor"] => Property::Clearcoat,
                ["extensions", "KHR_materials_clearcoat", "clearcoatRoughnessFactor"] => Property::ClearcoatRoughness,
                ["extensions", "KHR_materials_anisotropy", "anisotropyStrength"] => Property::AnisotropyStrength,
                ["extensions", "KHR_materials_anisotropy", "anisotropyRotation"] => Property::AnisotropyRotation,
                ["extensions", "KHR_materials_iridescence", field] => match *field {
                    "iridescenceFactor" => Property::Iridescence,
                    "iridescenceIor" => Property::IridescenceIor,
                    "iridescenceThicknessMinimum" => Property::IridescenceThicknessMin,
                    "iridescenceThicknessMaximum" => Property::IridescenceThicknessMax,
                    _ => return None,
                },
                ["extensions", "KHR_materials_sheen", "sheenColorFactor"] => Property::SheenColor,
                ["extensions", "KHR_materials_sheen", "sheenRoughnessFactor"] => Property::SheenRoughness,
                ["extensions", "KHR_materials_transmission", "transmissionFactor"] => Property::Transmission,
                ["extensions", "KHR_materials_volume", field] => match *field {
                    "thicknessFactor" => Property::Thickness,
                    "attenuationDistance" => Property::AttenuationDistance,
                    "attenuationColor" => Property::AttenuationColor,
                    _ => return None,
                },
                ["extensions", "KHR_materials_dispersion", "dispersion"] => Property::Dispersion,
                ["extensions", "KHR_materials_diffuse_transmission", field] => match *field {
                    "diffuseTransmissionFactor" => Property::DiffuseTransmission,
                    "diffuseTransmissionColorFactor" => Property::DiffuseTransmissionColor,
                    _ => return None,
                },
                _ => return None,
            };
            (Target::Material(number(m)?), property)
        }
        ["extensions", "KHR_lights_punctual", "lights", l, rest @ ..] => {
            let property = match rest {
                ["color"] => Property::LightColor,
                ["intensity"] => Property::LightIntensity,
                ["range"] => Property::LightRange,
                ["spot", "innerConeAngle"] => Property::SpotInner,
                ["spot", "outerConeAngle"] => Property::SpotOuter,
                _ => return None,
            };
            (Target::Light(number(l)?), property)
        }
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pointers_reach_the_extension_factors_this_engine_renders() {
        for (pointer, property) in [
            ("/materials/2/extensions/KHR_materials_clearcoat/clearcoatFactor", Property::Clearcoat),
            ("/materials/2/extensions/KHR_materials_clearcoat/clearcoatRoughnessFactor", Property::ClearcoatRoughness),
            ("/materials/2/extensions/KHR_materials_ior/ior", Property::Ior),
            ("/materials/2/extensions/KHR_materials_specular/specularFactor", Property::Specular),
            ("/materials/2/extensions/KHR_materials_specular/specularColorFactor", Property::SpecularColor),
            ("/materials/2/extensions/KHR_materials_anisotropy/anisotropyStrength", Property::AnisotropyStrength),
            ("/materials/2/extensions/KHR_materials_anisotropy/anisotropyRotation", Property::AnisotropyRotation),
            ("/materials/2/extensions/KHR_materials_iridescence/iridescenceFactor", Property::Iridescence),
            ("/materials/2/extensions/KHR_materials_iridescence/iridescenceIor", Property::IridescenceIor),
            (
                "/materials/2/extensions/KHR_materials_iridescence/iridescenceThicknessMaximum",
                Property::IridescenceThicknessMax,
            ),
            ("/materials/2/extensions/KHR_materials_sheen/sheenColorFactor", Property::SheenColor),
            ("/materials/2/extensions/KHR_materials_sheen/sheenRoughnessFactor", Property::SheenRoughness),
            ("/materials/2/extensions/KHR_materials_transmission/transmissionFactor", Property::Transmission),
            ("/materials/2/extensions/KHR_materials_volume/thicknessFactor", Property::Thickness),
            ("/materials/2/extensions/KHR_materials_volume/attenuationDistance", Property::AttenuationDistance),
            ("/materials/2/extensions/KHR_materials_volume/attenuationColor", Property::AttenuationColor),
            ("/materials/2/extensions/KHR_materials_dispersion/dispersion", Property::Dispersion),
            (
                "/materials/2/extensions/KHR_materials_diffuse_transmission/diffuseTransmissionFactor",
                Property::DiffuseTransmission,
            ),
            (
                "/materials/2/extensions/KHR_materials_diffuse_transmission/diffuseTransmissionColorFactor",
                Property::DiffuseTransmissionColor,
            ),
        ] {
            assert_eq!(parse_pointer(pointer), Some((Target::Material(2), property)), "{pointer}");
        }
        assert_eq!(Property::SpecularColor.width(), Some(3));
        assert_eq!(Property::SheenColor.width(), Some(3));
        assert_eq!(Property::AttenuationColor.width(), Some(3));
        assert_eq!(Property::DiffuseTransmissionColor.width(), Some(3));
        // A field no extension has.
        assert_eq!(parse_pointer("/materials/2/extensions/KHR_materials_diffuse_transmission/thicknessFactor"), None);
    }
}
