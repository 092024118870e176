//! Animation as data and systems: glTF clips (keyframe samplers and the channels that aim them at
//! node transforms, morph weights and, through `KHR_animation_pointer`, material and light
//! properties), the [`AnimationPlayer`] component that plays one clip of a figure, and the two
//! systems: [`advance_animations`] moves each player's clock by a frame's time, and
//! [`apply_animations`] writes the pose of its clip at that time into the world, before the
//! transform system runs ([`crate::systems::update_scene`]).
//!
//! Skins and morph targets are posed from what this writes: `crate::systems::deform`.

mod sampler;

use std::sync::Arc;

pub use sampler::{Interpolation, Sampler, slerp};

use crate::ecs::{Light, MorphWeights, PbrMaterial, Transform};

/// What a channel animates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Target {
    /// A glTF node (index into the model's nodes).
    Node(usize),
    /// A glTF material (`KHR_animation_pointer`).
    Material(usize),
    /// A `KHR_lights_punctual` light (`KHR_animation_pointer`).
    Light(usize),
}

/// The property of a [`Target`] a channel writes, and its number of components.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Property {
    /// A node's translation (3).
    Translation,
    /// A node's rotation, a unit quaternion x, y, z, w (4).
    Rotation,
    /// A node's scale (3).
    Scale,
    /// The morph target weights of a node's mesh (one per target).
    Weights,
    /// A material's `baseColorFactor` (4).
    BaseColor,
    /// A material's `metallicFactor` (1).
    Metallic,
    /// A material's `roughnessFactor` (1).
    Roughness,
    /// A material's `emissiveFactor` (3).
    Emissive,
    /// A material's `KHR_materials_emissive_strength` (1).
    EmissiveStrength,
    /// A material's `alphaCutoff` (1).
    AlphaCutoff,
    /// A material's `normalTexture.scale` (1).
    NormalScale,
    /// A material's `occlusionTexture.strength` (1).
    OcclusionStrength,
    /// A material's `KHR_materials_ior` index (1).
    Ior,
    /// A material's `KHR_materials_specular` strength (1).
    Specular,
    /// A material's `KHR_materials_specular` colour (3).
    SpecularColor,
    /// A material's `KHR_materials_clearcoat` factor (1).
    Clearcoat,
    /// A material's clear-coat roughness (1).
    ClearcoatRoughness,
    /// A material's `KHR_materials_anisotropy` strength (1).
    AnisotropyStrength,
    /// A material's anisotropy rotation (1).
    AnisotropyRotation,
    /// A material's `KHR_materials_iridescence` factor (1).
    Iridescence,
    /// A material's iridescence film index (1).
    IridescenceIor,
    /// A material's iridescence film's thinnest thickness, nanometres (1).
    IridescenceThicknessMin,
    /// A material's iridescence film's thickest thickness, nanometres (1).
    IridescenceThicknessMax,
    /// A material's `KHR_materials_sheen` colour (3).
    SheenColor,
    /// A material's sheen roughness (1).
    SheenRoughness,
    /// A material's `KHR_materials_transmission` factor (1).
    Transmission,
    /// A material's `KHR_materials_volume` thickness (1).
    Thickness,
    /// A material's volume attenuation distance (1).
    AttenuationDistance,
    /// A material's volume attenuation colour (3).
    AttenuationColor,
    /// A material's `KHR_materials_dispersion` (1).
    Dispersion,
    /// A material's `KHR_materials_diffuse_transmission` factor (1).
    DiffuseTransmission,
    /// A material's diffuse transmission colour (3).
    DiffuseTransmissionColor,
    /// A light's colour (3).
    LightColor,
    /// A light's intensity (1).
    LightIntensity,
    /// A light's range (1).
    LightRange,
    /// A spot light's inner cone angle (1).
    SpotInner,
    /// A spot light's outer cone angle (1).
    SpotOuter,
}

impl Property {
    /// Components per value; `None` for morph weights (as many as the mesh has targets).
    pub fn width(self) -> Option<usize> {
        use Property::*;
        match self {
            Translation
            | Scale
            | Emissive
            | SpecularColor
            | SheenColor
            | AttenuationColor
            | DiffuseTransmissionColor
            | LightColor => Some(3),
            Rotation | BaseColor => Some(4),
            Weights => None,
            _ => Some(1),
        }
    }
}

/// One channel: a sampler aimed at a property.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Channel {
    /// What it animates.
    pub target: Target,
    /// Which of its properties.
    pub property: Property,
    /// Index into [`AnimationClip::samplers`].
    pub sampler: usize,
}

impl Channel {
    /// The node it animates, if it animates one.
    pub fn target_node(&self) -> Option<usize> {
        match self.target {
            Target::Node(n) => Some(n),
            _ => None,
        }
    }
}

/// One glTF animation.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct AnimationClip {
    /// The glTF animation's `name`, if it has one.
    pub name: Option<String>,
    /// Its samplers, each checked ([`Sampler::check`]).
    pub samplers: Vec<Sampler>,
    /// Its channels, each naming a sampler of `samplers` and a target of the model.
    pub channels: Vec<Channel>,
    /// The last key time of any sampler: the clip plays from 0 to here.
    pub duration: f32,
}

impl AnimationClip {
    /// The clip's name, or "animation N" for an unnamed clip at `index`.
    pub fn label(&self, index: usize) -> String {
        self.name.clone().filter(|n| !n.is_empty()).unwrap_or_else(|| format!("animation {index}"))
    }
}

/// The entities a spawned figure's clips write to, by glTF index.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AnimationTargets {
    /// glTF node → its entity.
    pub nodes: Vec<hecs::Entity>,
    /// glTF node → the local transform it was spawned with (restored when the clip changes).
    pub rest: Vec<Transform>,
    /// glTF node → the entities that draw its mesh's primitives (their [`MorphWeights`] are the
    /// node's weights).
    pub morphs: Vec<Vec<hecs::Entity>>,
    /// glTF node → the weights it was spawned with.
    pub rest_weights: Vec<Vec<f32>>,
    /// glTF material → the entities that draw with it.
    pub materials: Vec<Vec<hecs::Entity>>,
    /// `KHR_lights_punctual` light → the entities that carry it.
    pub lights: Vec<Vec<hecs::Entity>>,
}

/// Plays one clip of a figure at a time: put on the figure's root when it has animations.
#[derive(Clone, Debug)]
pub struct AnimationPlayer {
    /// Every clip of the figure.
    pub clips: Arc<[AnimationClip]>,
    /// The entities they animate.
    pub targets: Arc<AnimationTargets>,
    /// The clip playing (an index into `clips`).
    pub clip: usize,
    /// Seconds into the clip.
    pub time: f32,
    /// Playback rate: 1 is real time; negative plays backwards.
    pub speed: f32,
    /// Wrap around at the ends (else stop there).
    pub looping: bool,
    /// Whether [`advance_animations`] moves the clock.
    pub playing: bool,
    /// The clip and time last written to the world.
    applied: Option<(usize, u32)>,
    /// Sample values (reused: applying a pose allocates nothing).
    scratch: Vec<f32>,
}

impl AnimationPlayer {
    /// A player of `clips` writing to `targets`: the first clip, at time 0, playing, looping.
    pub fn new(clips: Arc<[AnimationClip]>, targets: Arc<AnimationTargets>) -> Self {
        let width = clips.iter().flat_map(|c| &c.samplers).map(|s| s.width).max().unwrap_or(0);
        Self {
            clips,
            targets,
            clip: 0,
            time: 0.0,
            speed: 1.0,
            looping: true,
            playing: true,
            applied: None,
            scratch: vec![0.0; width.max(4)],
        }
    }

    /// The clip playing, if the index names one.
    pub fn current(&self) -> Option<&AnimationClip> {
        self.clips.get(self.clip)
    }

    /// The playing clip's duration in seconds (0 with none).
    pub fn duration(&self) -> f32 {
        self.current().map_or(0.0, |c| c.duration)
    }

    /// Finds a clip by name, or by index when `selector` is a number that names none by name.
    pub fn find(&self, selector: &str) -> Option<usize> {
        find_clip(&self.clips, selector)
    }

    /// Moves the clock by `seconds` of real time, times the speed: wrapping when looping, else
    /// stopping (and pausing) at the end it reached.
    pub fn advance(&mut self, seconds: f32) {
        if !self.playing || !seconds.is_finite() {
            return;
        }
        let duration = self.duration();
        let time = self.time + seconds * self.speed;
        if duration <= 0.0 {
            self.time = 0.0;
        } else if self.looping {
            self.time = time.rem_euclid(duration);
        } else if !(0.0..=duration).contains(&time) {
            self.time = time.clamp(0.0, duration);
            self.playing = false;
        } else {
            self.time = time;
        }
    }
}

/// A clip of `clips` by name, or by index when `selector` is a number that is no clip's name.
pub fn find_clip(clips: &[AnimationClip], selector: &str) -> Option<usize> {
    clips
        .iter()
        .position(|c| c.name.as_deref() == Some(selector))
        .or_else(|| selector.parse::<usize>().ok().filter(|&i| i < clips.len()))
}

/// Moves every playing [`AnimationPlayer`]'s clock by `seconds` ([`AnimationPlayer::advance`]).
pub fn advance_animations(world: &mut hecs::World, seconds: f32) {
    for player in world.query_mut::<&mut AnimationPlayer>() {
        player.advance(seconds);
    }
}

/// Writes each [`AnimationPlayer`]'s pose (its clip at its time) into the world: the animated
/// nodes' [`Transform`]s, the [`MorphWeights`] of their meshes, and the materials' and lights'
/// animated properties. A player whose clip and time have not changed since it was last applied
/// writes nothing; a changed clip first puts every node and weight back to how it was spawned.
/// Allocates nothing.
pub fn apply_animations(world: &mut hecs::World) {
    let world = &*world;
    for player in world.query::<&mut AnimationPlayer>().iter() {
        let now = (player.clip, player.time.to_bits());
        if player.applied == Some(now) {
            continue;
        }
        let clip_changed = player.applied.is_none_or(|(clip, _)| clip != player.clip);
        player.applied = Some(now);
        let AnimationPlayer { clips, targets, clip, time, scratch, .. } = player;
        if clip_changed {
            restore_rest(world, targets);
        }
        let Some(clip) = clips.get(*clip) else { continue };
        for channel in &clip.channels {
            let Some(sampler) = clip.samplers.get(channel.sampler) else { continue };
            let width = sampler.width;
            if scratch.len() < width {
                continue;
            }
            let value = &mut scratch[..width];
            sampler.sample(*time, channel.property == Property::Rotation, value);
            write(world, targets, channel, value);
        }
    }
}

fn restore_rest(world: &hecs::World, targets: &AnimationTargets) {
    for (&entity, rest) in targets.nodes.iter().zip(&targets.rest) {
        if let Ok(mut transform) = world.get::<&mut Transform>(entity) {
            *transform = *rest;
        }
    }
    for (entities, rest) in targets.morphs.iter().zip(&targets.rest_weights) {
        for &entity in entities {
            if let Ok(mut weights) = world.get::<&mut MorphWeights>(entity) {
                set_weights(&mut weights.0, rest);
            }
        }
    }
}

fn set_weights(weights: &mut [f32], value: &[f32]) {
    for (w, v) in weights.iter_mut().zip(value.iter().chain(std::iter::repeat(&0.0))) {
        *w = if v.is_finite() { *v } else { 0.0 };
    }
}

/// One sampled value into its target.
fn write(world: &hecs::World, targets: &AnimationTargets, channel: &Channel, value: &[f32]) {
    if !value.iter().all(|v| v.is_finite()) {
        return;
    }
    let v3 = || glam::Vec3::from_slice(value);
    match channel.target {
        Target::Node(node) => {
            if channel.property == Property::Weights {
                for &entity in targets.morphs.get(node).into_iter().flatten() {
                    if let Ok(mut weights) = world.get::<&mut MorphWeights>(entity) {
                        set_weights(&mut weights.0, value);
                    }
                }
                return;
            }
            let Some(&entity) = targets.nodes.get(node) else { return };
            let Ok(mut transform) = world.get::<&mut Transform>(entity) else { return };
            match channel.property {
                Property::Translation => transform.translation = v3(),
                Property::Rotation => {
                    let q = glam::Quat::from_slice(value);
                    if q.length_squared() > 1e-12 {
                        transform.rotation = q.normalize();
                    }
                }
                Property::Scale => transform.scale = v3(),
                _ => {}
            }
        }
        Target::Material(material) => {
            for &entity in targets.materials.get(material).into_iter().flatten() {
                let Ok(mut m) = world.get::<&mut PbrMaterial>(entity) else { continue };
                match channel.property {
                    Property::BaseColor => m.base_color = [value[0], value[1], value[2], value[3]],
                    Property::Metallic => m.metallic = value[0].clamp(0.0, 1.0),
                    Property::Roughness => m.roughness = value[0].clamp(0.0, 1.0),
                    Property::Emissive => m.emissive = [value[0], value[1], value[2]],
                    Property::EmissiveStrength => m.emissive_strength = value[0].max(0.0),
                    Property::NormalScale => m.normal_scale = value[0],
                    Property::OcclusionStrength => m.occlusion_strength = value[0].clamp(0.0, 1.0),
                    Property::Ior => m.ior = value[0].max(1.0),
                    Property::Specular => m.specular = value[0].clamp(0.0, 1.0),
                    Property::SpecularColor => m.specular_color = [value[0], value[1], value[2]].map(|c| c.max(0.0)),
                    Property::Clearcoat => m.clearcoat = value[0].clamp(0.0, 1.0),
                    Property::ClearcoatRoughness => m.clearcoat_roughness = value[0].clamp(0.0, 1.0),
                    Property::AnisotropyStrength => m.anisotropy_strength = value[0].clamp(0.0, 1.0),
                    Property::AnisotropyRotation => m.anisotropy_rotation = value[0],
                    Property::Iridescence => m.iridescence = value[0].clamp(0.0, 1.0),
                    Property::IridescenceIor => m.iridescence_ior = value[0].max(1.0),
                    Property::IridescenceThicknessMin => m.iridescence_thickness_min = value[0].max(0.0),
                    Property::IridescenceThicknessMax => m.iridescence_thickness_max = value[0].max(0.0),
                    Property::SheenColor => m.sheen_color = [value[0], value[1], value[2]].map(|c| c.clamp(0.0, 1.0)),
                    Property::SheenRoughness => m.sheen_roughness = value[0].clamp(0.0, 1.0),
                    Property::Transmission => m.transmission = value[0].clamp(0.0, 1.0),
                    Property::Thickness => m.thickness = value[0].max(0.0),
                    Property::AttenuationDistance => {
                        m.attenuation_distance = if value[0] > 0.0 { value[0] } else { f32::INFINITY }
                    }
                    Property::AttenuationColor => {
                        m.attenuation_color = [value[0], value[1], value[2]].map(|c| c.clamp(0.0, 1.0))
                    }
                    Property::Dispersion => m.dispersion = value[0].max(0.0),
                    Property::DiffuseTransmission => m.diffuse_transmission = value[0].clamp(0.0, 1.0),
                    Property::DiffuseTransmissionColor => {
                        m.diffuse_transmission_color = [value[0], value[1], value[2]].map(|c| c.clamp(0.0, 1.0))
                    }
                    Property::AlphaCutoff => {
                        if let crate::ecs::AlphaMode::Mask { cutoff } = &mut m.alpha_mode {
                            *cutoff = value[0];
                        }
                    }
                    _ => {}
                }
            }
        }
        Target::Light(light) => {
            for &entity in targets.lights.get(light).into_iter().flatten() {
                let Ok(mut l) = world.get::<&mut Light>(entity) else { continue };
                match channel.property {
                    Property::LightColor => l.color = [value[0], value[1], value[2]].map(|c| c.max(0.0)),
                    Property::LightIntensity => l.intensity = value[0].max(0.0),
                    Property::LightRange => l.range = (value[0] > 0.0).then_some(value[0]),
                    Property::SpotInner | Property::SpotOuter => {
                        if let crate::ecs::LightKind::Spot { inner_cone_angle, outer_cone_angle } = &mut l.kind {
                            if channel.property == Property::SpotInner {
                                *inner_cone_angle = value[0];
                            } else {
                                *outer_cone_angle = value[0];
                            }
                        }
                    }
                    _ => {}
                }
            }
        }
    }
}

#[cfg(test)]
mod tests;
