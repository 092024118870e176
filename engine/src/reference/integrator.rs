//! What one pixel sample of the reference computes: a path from the camera through the scene.
//!
//! The camera ray meets the nearest surface (back faces of single-sided materials culled,
//! masked texels let through, blended surfaces kept with probability alpha); every vertex then
//! adds, through the [`Bsdf`] there,
//! - the punctual lights exactly, each behind a shadow ray (next-event estimation);
//! - the environment by multiple importance sampling (Veach 1997): one direction drawn from its
//!   luminance behind a shadow ray, and the BSDF's own sample, which continues the path and
//!   counts the environment where it escapes, each weighted by the power heuristic;
//! - the emission of a surface the path reaches (emissive and unlit surfaces);
//!
//! and the path goes on along the BSDF's sample, ended by Russian roulette after
//! [`ROULETTE_AFTER`] bounces (unbiased: survivors are divided by their survival probability) or
//! after [`Transport::Paths`]' bounce count. [`Transport::Unoccluded`] is the raster path's own
//! model instead: the first surface's light only, nothing occluded, the material's occlusion
//! texture applied to the environment's light (what the split sum approximates); but through a
//! transmissive surface the path goes on to what lies behind it (whose light is again that
//! model's), as the raster path's copy of the opaque scene shows it.
//!
//! The light is kept by part, for the shading modes that show one: where it came from (a
//! punctual light, the environment, an emitter) and which lobe of the first surface it left by
//! (diffuse, or specular reflection and transmission).

use glam::{DVec3, Vec3};

use super::anisotropic::AnisotropicGgx;
use super::brdf::{self, Lobes, MIN_ROUGHNESS};
use super::bsdf::{Bsdf, BsdfSample, BsdfValue, LobeKind};
use super::parts::{Parts, Source, Throughput};
use super::sampling::{self, Rng};
use super::scene::{ReferenceScene, SurfacePoint};
use super::thin_wall;
use crate::modes::{Display, ShadingMode};
use crate::settings::Background;

/// Events a [`Transport::Unoccluded`] path may have past the first surface's (transmission
/// through a surface, scattering inside a volume).
pub const MAX_CROSSINGS: u32 = 16;

/// Bounces after which Russian roulette may end a path.
pub const ROULETTE_AFTER: u32 = 3;

/// The default bounce count of [`Transport::Paths`]: in effect every bounce (Russian roulette
/// ends paths long before; a closed room of albedo 0.9 has a mean path of 10 bounces).
pub const ALL_BOUNCES: u32 = 1024;

/// What light the reference follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Transport {
    /// The raster path's model: light at the first surface only, from the punctual lights and
    /// the environment, nothing occluded, the material's occlusion texture applied to the
    /// environment's light; light transmitted through a surface comes from the surface behind
    /// it, and light inside a volume is followed until it leaves (at most [`MAX_CROSSINGS`]
    /// such events), as the raster path's scene copy holds what is behind: no light reaches the
    /// inside of a volume, the environment behind a surface is not sampled through it, and a
    /// path that leaves through it into nothing sees the background. A surface that transmits
    /// only diffusely (`KHR_materials_diffuse_transmission`) is lit from behind as from in
    /// front, by the lights and the unoccluded environment.
    Unoccluded,
    /// Paths of up to `bounces` scattering events, every light behind a shadow ray (the
    /// material's occlusion texture is then not applied: the rays are the occlusion). One bounce
    /// is the direct light of the lights and the environment with occlusion.
    Paths {
        /// Scattering events a path may have (at least 1).
        bounces: u32,
    },
}

impl Default for Transport {
    /// Every bounce.
    fn default() -> Self {
        Self::Paths { bounces: ALL_BOUNCES }
    }
}

impl Transport {
    fn occlusion(self) -> bool {
        matches!(self, Self::Paths { .. })
    }

    fn bounces(self) -> u32 {
        match self {
            Self::Unoccluded => 1,
            Self::Paths { bounces } => bounces.max(1),
        }
    }
}

/// What a pixel sample cost: rays traced and surfaces met.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PathCounts {
    /// Rays traced: camera, continuation and shadow rays.
    pub rays: u64,
    /// Surfaces the paths met (0 for a sample that sees the background).
    pub vertices: u64,
    /// Samples whose camera ray met a surface.
    pub covered: u64,
}

impl std::ops::AddAssign for PathCounts {
    fn add_assign(&mut self, other: Self) {
        self.rays += other.rays;
        self.vertices += other.vertices;
        self.covered += other.covered;
    }
}

/// One pixel sample: a path through image point (`px`, `py`), its premultiplied RGB and coverage.
pub(crate) fn sample_pixel(
    scene: &ReferenceScene,
    transport: Transport,
    (px, py): (f64, f64),
    rng: &mut Rng,
    counts: &mut PathCounts,
) -> [f64; 4] {
    let direction = scene.camera.ray(px, py, scene.width, scene.height);
    let origin = scene.camera.eye;
    let blend_u = rng.next_f64();
    counts.rays += 1;
    match scene.trace(origin, direction, true, blend_u) {
        Some(hit) => {
            counts.vertices += 1;
            counts.covered += 1;
            // The occlusion texture stands in for occlusion rays where there are none, and is
            // a mode's value.
            let occlusion = !transport.occlusion() || scene.settings.mode == ShadingMode::Occlusion;
            let surface = scene.surface(&hit, (origin, direction), occlusion);
            let tracer = Tracer { scene, transport, blend_u };
            let c = tracer.shade(&surface, -direction.as_dvec3(), rng, counts);
            // Rgba16Float saturates above 65504 in the raster path; keep the same bound.
            let c = c.min(DVec3::splat(65504.0));
            [c.x, c.y, c.z, 1.0]
        }
        None => background(scene, direction),
    }
}

/// What fills a pixel sample no surface covers (as `skybox_at` in `skybox.wgsl`).
fn background(scene: &ReferenceScene, direction: Vec3) -> [f64; 4] {
    let settings = &scene.settings;
    match settings.background {
        Background::Transparent => return [0.0; 4],
        _ if settings.mode.display() != Display::Radiance => return [0.0, 0.0, 0.0, 1.0],
        Background::Color([r, g, b]) => return [r as f64, g as f64, b as f64, 1.0],
        Background::Environment => {}
    }
    let mut c = scene.environment.radiance(direction.as_dvec3());
    // The procedural sky shows its sun disc where the first directional light comes from.
    if let (Some(sun), true) = (scene.sun, scene.environment.is_sky()) {
        let sky = &settings.sky;
        if sky.sun_angular_radius_deg > 0.0
            && direction.dot(sun.normalize()) >= sky.sun_angular_radius_deg.to_radians().cos()
        {
            c += Vec3::from(sky.sun_radiance).as_dvec3() * scene.environment.intensity();
        }
    }
    [c.x, c.y, c.z, 1.0]
}

/// An origin just off the surface on the side of `direction`, against self-intersection.
fn offset(s: &SurfacePoint, direction: DVec3) -> Vec3 {
    let side = if s.face_normal.dot(direction) >= 0.0 { 1.0 } else { -1.0 };
    let scale = 1e-4 * (1.0 + s.position.abs().max_element());
    (s.position + s.face_normal * (side * scale)).as_vec3()
}

/// One pixel sample's path through a scene.
struct Tracer<'a> {
    scene: &'a ReferenceScene,
    transport: Transport,
    /// The sample's uniform for blended surfaces (the same along its rays).
    blend_u: f64,
}

impl Tracer<'_> {
    /// Whether light arrives at `s` from `l` over `distance` (always, without occlusion).
    fn visible(&self, s: &SurfacePoint, l: DVec3, distance: f32, counts: &mut PathCounts) -> bool {
        if !self.transport.occlusion() {
            return true;
        }
        counts.rays += 1;
        !self.scene.occluded(offset(s, l), l.as_vec3(), distance, self.blend_u)
    }

    /// The first surface's value in the shading mode: a factor or input modes' value, or the
    /// light of the image's parts the mode shows.
    fn shade(&self, s: &SurfacePoint, v: DVec3, rng: &mut Rng, counts: &mut PathCounts) -> DVec3 {
        let scene = self.scene;
        let mode = scene.settings.mode;
        let base = s.base.truncate().as_dvec3();
        let first = || scene.lights.first().map(|light| lobes(scene, s, v, light.at(s.position).0)).unwrap_or_default();
        match mode {
            ShadingMode::Distribution => return DVec3::splat(first().d),
            ShadingMode::Geometry => return DVec3::splat(first().g),
            ShadingMode::Fresnel => return first().f,
            ShadingMode::NDotL => return DVec3::splat(first().n_dot_l),
            ShadingMode::SplitSum => return specular_albedo(scene, s, v, rng),
            ShadingMode::Shadow => {
                let lit = scene.lights.first().is_none_or(|light| {
                    let (l, _, distance) = light.at(s.position);
                    !light.shadows || self.visible(s, l, (distance * (1.0 - 1e-4)) as f32, counts)
                });
                return DVec3::splat(if lit { 1.0 } else { 0.0 });
            }
            ShadingMode::BaseColor => return base,
            ShadingMode::Metallic => return DVec3::splat(s.metallic),
            ShadingMode::Roughness => return DVec3::splat(s.roughness),
            ShadingMode::Occlusion => return DVec3::splat(s.occlusion),
            ShadingMode::EmissiveColor => return s.emissive_color,
            ShadingMode::Alpha => return DVec3::splat(s.base.w as f64),
            ShadingMode::Uv0 => {
                let uv = s.uv0.as_dvec2();
                return DVec3::new(uv.x - uv.x.floor(), uv.y - uv.y.floor(), 0.0);
            }
            ShadingMode::GeometricNormal => return s.geometric_normal * 0.5 + 0.5,
            ShadingMode::Tangent => return s.tangent.map_or(DVec3::ZERO, |t| t * 0.5 + 0.5),
            ShadingMode::ShadingNormal => return s.normal * 0.5 + 0.5,
            ShadingMode::ClearcoatFresnel => return DVec3::splat(s.clearcoat.weight(v)),
            ShadingMode::ClearcoatFactor => return DVec3::splat(s.clearcoat.factor),
            ShadingMode::ClearcoatRoughness => return DVec3::splat(s.clearcoat.roughness),
            ShadingMode::ClearcoatNormal => {
                return if s.clearcoat.factor > 0.0 { s.clearcoat.normal * 0.5 + 0.5 } else { DVec3::ZERO };
            }
            ShadingMode::SpecularWeight => return DVec3::splat(s.specular),
            ShadingMode::SpecularColor => return s.specular_color,
            ShadingMode::Ior => return DVec3::splat(((s.ior - 1.0) * 0.5).clamp(0.0, 1.0)),
            ShadingMode::AnisotropyStrength => return DVec3::splat(s.anisotropy.map_or(0.0, |a| a.strength)),
            ShadingMode::AnisotropyDirection => return s.anisotropy.map_or(DVec3::ZERO, |a| a.t * 0.5 + 0.5),
            // The film's reflectance at N.V, as the raster path shows it (the BSDF itself takes it
            // at each microfacet's V.H).
            ShadingMode::IridescenceFresnel => {
                let f0 = s.brdf_material().f0();
                return s.thin_film.map_or(DVec3::ZERO, |film| film.reflectance(s.normal.dot(v).max(1e-4), f0));
            }
            ShadingMode::IridescenceFactor => return DVec3::splat(s.thin_film.map_or(0.0, |f| f.factor)),
            ShadingMode::IridescenceThickness => {
                return DVec3::splat(s.thin_film.map_or(0.0, |f| f.thickness / 1000.0));
            }
            // The view's side of the specification's scaling (the BSDF takes the smaller of it
            // and the light's side, for every direction).
            ShadingMode::SheenScaling => {
                let leaves = s.sheen.leaves(s.normal.dot(v).clamp(1e-4, 1.0));
                return DVec3::splat(if s.sheen.is_some() { leaves } else { 1.0 });
            }
            ShadingMode::SheenColor => return s.sheen.color,
            ShadingMode::SheenRoughness => return DVec3::splat(s.sheen.roughness),
            ShadingMode::TransmissionFactor => return DVec3::splat(s.transmission),
            ShadingMode::DiffuseTransmissionFactor => return DVec3::splat(s.diffuse_transmission.factor),
            // Black without the extension, as the raster path's variant without it shows.
            ShadingMode::DiffuseTransmissionColor => {
                let dt = &s.diffuse_transmission;
                return if dt.is_some() { dt.color } else { DVec3::ZERO };
            }
            // The raster path's thickness is the material's estimate of the geometry's; the
            // reference has the geometry (see [`super::supports`]).
            ShadingMode::Thickness => return DVec3::ZERO,
            // The raster path's approximation factors have no counterpart here ([`super::supports`]).
            ShadingMode::Prefiltered | ShadingMode::EnergyCompensation | ShadingMode::SpecularOcclusion => {
                return DVec3::ZERO;
            }
            // The image and its parts: the light the path gathers, below.
            ShadingMode::Full
            | ShadingMode::Direct
            | ShadingMode::Indirect
            | ShadingMode::Emissive
            | ShadingMode::DirectDiffuse
            | ShadingMode::DirectSpecular
            | ShadingMode::IblDiffuse
            | ShadingMode::IblSpecular
            | ShadingMode::Clearcoat
            | ShadingMode::DirectClearcoat
            | ShadingMode::IblClearcoat
            | ShadingMode::Sheen
            | ShadingMode::DirectSheen
            | ShadingMode::IblSheen
            | ShadingMode::Transmission
            | ShadingMode::DirectTransmission
            | ShadingMode::IblTransmission
            | ShadingMode::DiffuseTransmission
            | ShadingMode::DirectDiffuseTransmission
            | ShadingMode::IblDiffuseTransmission => {}
        }
        let p = self.path(s, v, rng, counts);
        let (direct, indirect) = (p.direct(), p.indirect());
        let parts = p;
        match mode {
            ShadingMode::Direct => direct,
            ShadingMode::Indirect => indirect,
            ShadingMode::Clearcoat => parts.direct_clearcoat + parts.ibl_clearcoat,
            ShadingMode::DirectClearcoat => parts.direct_clearcoat,
            ShadingMode::IblClearcoat => parts.ibl_clearcoat,
            ShadingMode::Sheen => parts.direct_sheen + parts.ibl_sheen,
            ShadingMode::DirectSheen => parts.direct_sheen,
            ShadingMode::IblSheen => parts.ibl_sheen,
            ShadingMode::Transmission => parts.direct_transmission + parts.ibl_transmission,
            ShadingMode::DirectTransmission => parts.direct_transmission,
            ShadingMode::IblTransmission => parts.ibl_transmission,
            ShadingMode::DiffuseTransmission => parts.direct_diffuse_transmission + parts.ibl_diffuse_transmission,
            ShadingMode::DirectDiffuseTransmission => parts.direct_diffuse_transmission,
            ShadingMode::IblDiffuseTransmission => parts.ibl_diffuse_transmission,
            ShadingMode::Emissive => parts.emitted,
            ShadingMode::DirectDiffuse => parts.direct_diffuse,
            ShadingMode::DirectSpecular => parts.direct_specular,
            ShadingMode::IblDiffuse => parts.ibl_diffuse,
            ShadingMode::IblSpecular => parts.ibl_specular,
            ShadingMode::Full => direct + indirect + parts.emitted,
            // Returned by the first match (every mode is named in both, so a new one is a compile
            // error here rather than a silent full image).
            ShadingMode::Distribution
            | ShadingMode::Geometry
            | ShadingMode::Fresnel
            | ShadingMode::NDotL
            | ShadingMode::Prefiltered
            | ShadingMode::SplitSum
            | ShadingMode::Shadow
            | ShadingMode::EnergyCompensation
            | ShadingMode::SpecularOcclusion
            | ShadingMode::BaseColor
            | ShadingMode::Metallic
            | ShadingMode::Roughness
            | ShadingMode::Occlusion
            | ShadingMode::EmissiveColor
            | ShadingMode::Alpha
            | ShadingMode::Uv0
            | ShadingMode::GeometricNormal
            | ShadingMode::Tangent
            | ShadingMode::ShadingNormal
            | ShadingMode::ClearcoatFresnel
            | ShadingMode::ClearcoatFactor
            | ShadingMode::ClearcoatRoughness
            | ShadingMode::ClearcoatNormal
            | ShadingMode::SpecularWeight
            | ShadingMode::SpecularColor
            | ShadingMode::Ior
            | ShadingMode::AnisotropyStrength
            | ShadingMode::AnisotropyDirection
            | ShadingMode::IridescenceFresnel
            | ShadingMode::IridescenceFactor
            | ShadingMode::IridescenceThickness
            | ShadingMode::SheenScaling
            | ShadingMode::SheenColor
            | ShadingMode::SheenRoughness
            | ShadingMode::TransmissionFactor
            | ShadingMode::Thickness
            | ShadingMode::DiffuseTransmissionFactor
            | ShadingMode::DiffuseTransmissionColor => DVec3::ZERO,
        }
    }

    /// The light a path starting at the first surface `first` (seen from `v`) gathers, by part.
    fn path(&self, first: &SurfacePoint, v: DVec3, rng: &mut Rng, counts: &mut PathCounts) -> Parts {
        let scene = self.scene;
        let env = &scene.environment;
        let bounces = self.transport.bounces();
        let mut parts = Parts::default();
        let mut surface = *first;
        let mut v = v;
        // None at the first surface; afterwards the path's weight up to the current surface.
        let mut path: Option<Throughput> = None;
        // The product of eta^2 over the refractions so far: Russian roulette weighs the path
        // without the radiance scaling of refraction, which the way out undoes (pbrt-v4's
        // `etaScale`), so that light inside glass is not cut short.
        let mut eta_scale = 1.0;
        let mut depth = 1;
        // The volume the path is in (KHR_materials_volume): its absorption per unit length.
        let mut absorption = DVec3::ZERO;
        // KHR_materials_dispersion: the colour channel a path that met a dispersive volume
        // carries from then on (each index refracts its own way), as three times that channel
        // alone (a one-sample estimate of the three: unbiased per channel).
        let mut channel: Option<usize> = None;
        let mut crossings = 0;
        // Inside a volume: entered through its surface and not yet left.
        let mut inside = false;
        let mut spectral = DVec3::ONE;
        loop {
            let s = &surface;
            match &path {
                None => parts.emitted += s.emitted(v) * spectral,
                Some(p) => {
                    // Seen through the first surface, an emitter is the scene behind it.
                    let emitted = s.emitted(v) * spectral * p.rest;
                    parts.ibl_transmission += p.first.transmission * emitted;
                    parts.emitted += (p.first.total() - p.first.transmission) * emitted;
                }
            }
            // Past the last bounce only what the surface emits counts.
            if s.unlit || depth > bounces {
                return parts;
            }
            let mut inputs = s.bsdf_inputs(&scene.settings);
            if s.volume && s.dispersion > 0.0 && s.transmission > 0.0 {
                let c = *channel.get_or_insert_with(|| ((rng.next_f64() * 3.0) as usize).min(2));
                spectral = DVec3::from_array(std::array::from_fn(|i| if i == c { 3.0 } else { 0.0 }));
                inputs.ior = thin_wall::channel_ior(s.ior, s.dispersion, c);
            }
            let bsdf = Bsdf::new(&inputs, v);
            // The occlusion texture stands in for the occlusion rays the raster model has not.
            let ao = if self.transport.occlusion() { 1.0 } else { s.occlusion };
            // The raster model lights nothing inside a volume, and sees what is behind a surface
            // (the environment included) only through it, in its scene copy: here, along the
            // traced sample, not by sampling the environment behind.
            let raster_model = !self.transport.occlusion();
            if !bsdf.is_delta() {
                for light in &scene.lights {
                    let (l, irradiance, distance) = light.at(s.position);
                    if irradiance == DVec3::ZERO || (raster_model && inside) {
                        continue;
                    }
                    let value = bsdf.eval(l);
                    if value.total().max_element() <= 0.0
                        || (light.shadows && !self.visible(s, l, (distance * (1.0 - 1e-4)) as f32, counts))
                    {
                        continue;
                    }
                    parts.add(Source::Light, value.times(irradiance * spectral), path.as_ref());
                }
                // Behind a transmissive surface the raster model sees its scene copy, not the
                // environment, but for the diffuse transmission's light: the environment's
                // irradiance about -N, sampled here as in front.
                let e = env.sample(rng.next_2d());
                let behind = s.face_normal.dot(e.direction) < 0.0 && s.transmission > 0.0;
                if e.pdf > 0.0 && !(raster_model && inside) {
                    let mut value = bsdf.eval(e.direction);
                    if raster_model && behind {
                        value = BsdfValue::only(LobeKind::DiffuseTransmission, value.diffuse_transmission);
                    }
                    if value.total().max_element() > 0.0 && self.visible(s, e.direction, f32::INFINITY, counts) {
                        let weight = sampling::power_heuristic(e.pdf, bsdf.pdf(e.direction)) / e.pdf * ao;
                        parts.add(Source::Environment, value.times(e.radiance * weight * spectral), path.as_ref());
                    }
                }
            }
            let Some(mut sample) = bsdf.sample(rng) else { return parts };
            // Where the sample leads: the environment (with its MIS weight) or the next surface.
            let origin = offset(s, sample.l);
            // Into a volume through its surface, or out of it. The raster model sees through a
            // transmissive surface to what lies behind, and follows the light inside a volume
            // until it leaves; what only transmits diffusely is lit by the environment behind
            // as in front, and is no way into its volume.
            let through = s.face_normal.dot(sample.l) < 0.0;
            let refracts = through && !(raster_model && s.transmission <= 0.0);
            if s.volume && refracts {
                inside = s.outward_normal.dot(sample.l) < 0.0;
                absorption = if inside { s.absorption } else { DVec3::ZERO };
            }
            let crossed = raster_model && (refracts || inside) && crossings < MAX_CROSSINGS;
            if crossed && sample.weight.diffuse_transmission != DVec3::ZERO {
                // The diffuse transmission's share of a crossing sample sees the environment, as
                // the raster model's irradiance about -N does (weighted against the environment's
                // own sample above); the rest goes on through.
                let weight = sampling::power_heuristic(sample.pdf, env.pdf(sample.l));
                let through = BsdfValue::only(LobeKind::DiffuseTransmission, sample.weight.diffuse_transmission);
                let radiance = env.radiance(sample.l) * (weight * ao) * spectral;
                parts.add(Source::Environment, through.times(radiance), path.as_ref());
                sample.weight.diffuse_transmission = DVec3::ZERO;
            }
            let hit = if self.transport.occlusion() || crossed {
                counts.rays += 1;
                // Seen through a thin wall, single-sided back faces are culled, as the camera's
                // (and the raster path's) are.
                let cull = crossed && !inside;
                scene.trace(origin, sample.l.as_vec3(), cull, self.blend_u)
            } else {
                None
            };
            let Some(hit) = hit else {
                // A path inside an absorbing volume that escapes it (an open mesh) is absorbed.
                if absorption != DVec3::ZERO {
                    return parts;
                }
                // Seen through a surface in the raster model: the background behind it, as the
                // scene copy holds it (and no environment sample competes for the direction).
                let radiance = if crossed {
                    let [r, g, b, _] = background(scene, sample.l.as_vec3());
                    DVec3::new(r, g, b) * spectral
                } else {
                    let weight =
                        if sample.delta { 1.0 } else { sampling::power_heuristic(sample.pdf, env.pdf(sample.l)) };
                    env.radiance(sample.l) * (weight * ao) * spectral
                };
                parts.add(Source::Environment, sample.weight.times(radiance), path.as_ref());
                return parts;
            };
            counts.vertices += 1;
            surface = scene.surface(&hit, (origin, sample.l.as_vec3()), !self.transport.occlusion());
            // Beer-Lambert over the way to it: what the volume's absorption leaves.
            let through = (-absorption * surface.position.distance(origin.as_dvec3())).exp();
            let sample = BsdfSample { weight: sample.weight.times(through), ..sample };
            v = -sample.l;
            path = Some(match path {
                None => Throughput { first: sample.weight, rest: DVec3::ONE },
                Some(p) => Throughput { first: p.first, rest: p.rest * sample.weight.total() },
            });
            if crossed {
                crossings += 1;
            } else {
                depth += 1;
            }
            eta_scale *= sample.eta * sample.eta;
            if depth > ROULETTE_AFTER
                && depth <= bounces
                && let Some(p) = &mut path
            {
                let survive = (p.total().max_element() * eta_scale).min(1.0);
                if survive <= 0.0 || rng.next_f64() >= survive {
                    return parts;
                }
                p.rest /= survive;
            }
        }
    }
}

/// The core BRDF's lobes and factors towards `l` at `s` (the factor modes' values).
fn lobes(scene: &ReferenceScene, s: &SurfacePoint, v: DVec3, l: DVec3) -> Lobes {
    let inputs = s.bsdf_inputs(&scene.settings);
    brdf::lobes(s.normal, v, l, inputs.material, inputs.variants)
}

/// The specular lobe's directional albedo (what the split sum's F0 A + B approximates): one
/// visible-normal sample of the specular lobe (anisotropic where the material is) under a white
/// environment.
fn specular_albedo(scene: &ReferenceScene, s: &SurfacePoint, v: DVec3, rng: &mut Rng) -> DVec3 {
    let alpha = s.roughness.clamp(MIN_ROUGHNESS, 1.0).powi(2);
    let (h, pdf) = match s.anisotropy.filter(|a| a.strength > 0.0) {
        Some(a) => {
            let lobe = AnisotropicGgx::new(s.normal, a, alpha);
            let h = lobe.sample(v, rng.next_2d());
            (h, lobe.pdf(v, h))
        }
        None => {
            let h = sampling::sample_ggx_vndf(s.normal, v, alpha, rng.next_2d());
            (h, sampling::ggx_vndf_pdf(s.normal.dot(v), s.normal.dot(h), alpha))
        }
    };
    let l = (2.0 * v.dot(h) * h - v).normalize_or_zero();
    let f = lobes(scene, s, v, l);
    if pdf <= 0.0 || f.n_dot_l <= 0.0 {
        return DVec3::ZERO;
    }
    f.specular * f.n_dot_l / pdf
}
