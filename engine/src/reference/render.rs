//! The reference renderer: unbiased Monte Carlo estimates of what each pixel shows, for the same
//! scene and settings the raster path draws, accumulated progressively on all cores.
//!
//! Per pixel sample: a primary ray through a uniformly jittered point of the pixel (a box
//! filter, as the MSAA resolve), the nearest surface through the hierarchy (back faces of
//! single-sided materials culled, masked texels let through, blended surfaces kept with
//! probability alpha), then at that point
//! - the punctual lights exactly (the same BRDF as `pbr.wgsl`: GGX, the selected visibility,
//!   Schlick, the selected diffuse), with [`ReferenceOptions::occlusion`] a shadow ray each;
//! - the environment by multiple importance sampling (Veach 1997): one direction from the BRDF
//!   (the diffuse lobe by cosine, the specular lobe by GGX visible normals) and one from the
//!   environment's luminance, weighted by the power heuristic; single scattering, the
//!   environment unoccluded by default (what the split sum approximates) and occluded with
//!   [`ReferenceOptions::occlusion`];
//! - emission.
//!
//! The material's occlusion texture scales the environment's light by default, as glTF defines
//! it; with occlusion rays it is left out (the rays are the occlusion).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use glam::{DVec3, Vec3};
use rayon::prelude::*;

use super::brdf::{self, Lobes, MIN_ROUGHNESS};
use super::sampling::{self, Rng};
use super::scene::{ReferenceScene, SurfacePoint};
use crate::error::{EngineError, Result};
use crate::image_io::RenderedImage;
use crate::modes::{Display, ShadingMode};
use crate::settings::Background;

/// Largest image [`Reference`] accumulates (40 bytes a pixel, twice while a pass runs: 1.3 GB).
pub const MAX_PIXELS: usize = 4096 * 4096;

/// What the reference computes beyond the raster path's model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct ReferenceOptions {
    /// Shadow rays for the punctual lights and occlusion of the environment by the scene.
    pub occlusion: bool,
}

/// The shading modes the reference computes: the lit image and its parts, the first light's
/// factors, the specular albedo the split sum approximates, and the material inputs. The
/// prefiltered sample, the energy compensation and the specular occlusion are factors of the
/// raster path's approximation and have no counterpart here.
pub fn supports(mode: ShadingMode) -> bool {
    !matches!(mode, ShadingMode::Prefiltered | ShadingMode::EnergyCompensation | ShadingMode::SpecularOcclusion)
}

/// Samples accumulated so far, per pixel, and what makes more.
pub struct Reference {
    scene: Arc<ReferenceScene>,
    options: ReferenceOptions,
    seed: u64,
    spp: u32,
    /// Per pixel: the sum of the samples' premultiplied RGB and coverage.
    sum: Vec<[f64; 4]>,
    /// Per pixel: the sum of the samples' squared luminance.
    sum_sq: Vec<f64>,
}

/// The estimate after some samples per pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Samples per pixel in the estimate.
    pub spp: u32,
    /// Mean linear RGB (premultiplied by coverage) and coverage, row-major.
    pub rgba: Vec<f32>,
    /// Per pixel, the variance of the mean's luminance (the sample variance over spp).
    pub variance: Vec<f32>,
}

impl Reference {
    /// A reference of `scene` with no samples yet. Modes without a counterpart
    /// ([`supports`]) are an error.
    pub fn new(scene: Arc<ReferenceScene>, options: ReferenceOptions, seed: u64) -> Result<Self> {
        let mode = scene.settings.mode;
        if !supports(mode) {
            return Err(EngineError::InvalidSettings(format!(
                "the reference renderer has no counterpart of mode '{}': it is a factor of the raster path's split-sum approximation",
                mode.name()
            )));
        }
        let pixels = scene.width as usize * scene.height as usize;
        if pixels > MAX_PIXELS {
            return Err(EngineError::InvalidSettings(format!(
                "a reference of {}x{} pixels is over the {MAX_PIXELS} its accumulation buffers are sized for (4096 x 4096)",
                scene.width, scene.height
            )));
        }
        Ok(Self { scene, options, seed, spp: 0, sum: vec![[0.0; 4]; pixels], sum_sq: vec![0.0; pixels] })
    }

    /// The scene being rendered.
    pub fn scene(&self) -> &Arc<ReferenceScene> {
        &self.scene
    }

    /// Samples per pixel so far.
    pub fn spp(&self) -> u32 {
        self.spp
    }

    /// Adds `spp` samples to every pixel on all cores. `progress` counts finished rows (of
    /// this call's `spp` passes over the image); when `cancel` is set the call stops early,
    /// keeps what it had and returns false (the image stays at the last whole pass).
    pub fn add_samples(&mut self, spp: u32, cancel: &AtomicBool, progress: &AtomicU64) -> bool {
        let width = self.scene.width as usize;
        for _ in 0..spp {
            let pass = self.spp;
            let scene = &self.scene;
            let (options, seed) = (self.options, self.seed);
            let mut next_sum = self.sum.clone();
            let mut next_sq = self.sum_sq.clone();
            next_sum.par_chunks_mut(width).zip(next_sq.par_chunks_mut(width)).enumerate().for_each(|(y, (row, sq))| {
                if cancel.load(Ordering::Relaxed) {
                    return;
                }
                for (x, (acc, acc_sq)) in row.iter_mut().zip(sq.iter_mut()).enumerate() {
                    let pixel = (y * width + x) as u64;
                    let mut rng = Rng::for_sample(seed, pixel, pass as u64);
                    let v = sample_pixel(scene, options, x, y, &mut rng);
                    for c in 0..4 {
                        acc[c] += v[c];
                    }
                    *acc_sq += sampling::luminance(DVec3::new(v[0], v[1], v[2])).powi(2);
                }
                progress.fetch_add(1, Ordering::Relaxed);
            });
            if cancel.load(Ordering::Relaxed) {
                return false;
            }
            self.sum = next_sum;
            self.sum_sq = next_sq;
            self.spp += 1;
        }
        true
    }

    /// The mean and its variance after the samples so far.
    pub fn image(&self) -> ReferenceImage {
        let n = self.spp.max(1) as f64;
        let rgba = self.sum.iter().flat_map(|s| s.map(|v| (v / n) as f32)).collect();
        let variance = self
            .sum
            .iter()
            .zip(&self.sum_sq)
            .map(|(s, sq)| {
                if self.spp < 2 {
                    return f32::INFINITY;
                }
                let mean = sampling::luminance(DVec3::new(s[0], s[1], s[2])) / n;
                (((sq / n - mean * mean) * n / (n - 1.0)).max(0.0) / n) as f32
            })
            .collect();
        ReferenceImage { width: self.scene.width, height: self.scene.height, spp: self.spp, rgba, variance }
    }
}

impl ReferenceImage {
    /// The image as the renderer's frames are: linear HDR and its display colours through the
    /// same tone curve, exposure and display transform as the tonemap pass.
    pub fn to_rendered(&self, settings: &crate::settings::RenderSettings) -> RenderedImage {
        let display = settings.mode.display();
        let ldr = self
            .rgba
            .chunks_exact(4)
            .flat_map(|p| {
                crate::tonemap::display_pixel([p[0], p[1], p[2], p[3]], display, settings.tonemap, settings.exposure_ev)
            })
            .collect();
        RenderedImage { width: self.width, height: self.height, hdr: self.rgba.clone(), ldr }
    }

    /// Linear RGBA at pixel (x, y).
    pub fn pixel(&self, x: u32, y: u32) -> [f32; 4] {
        let i = ((y * self.width + x) * 4) as usize;
        [self.rgba[i], self.rgba[i + 1], self.rgba[i + 2], self.rgba[i + 3]]
    }

    /// The standard error of the mean luminance at pixel (x, y).
    pub fn standard_error(&self, x: u32, y: u32) -> f32 {
        self.variance[(y * self.width + x) as usize].sqrt()
    }
}

/// One sample of pixel (x, y): premultiplied RGB and coverage.
fn sample_pixel(scene: &ReferenceScene, options: ReferenceOptions, x: usize, y: usize, rng: &mut Rng) -> [f64; 4] {
    let (jx, jy) = rng.next_2d();
    let direction = scene.camera.ray(x as f64 + jx, y as f64 + jy, scene.width, scene.height);
    let origin = scene.camera.eye;
    let blend_u = rng.next_f64();
    match scene.trace(origin, direction, true, blend_u) {
        Some(hit) => {
            let surface = scene.surface(&hit, origin, direction);
            let point = Shading { scene, options, s: &surface, v: -direction.as_dvec3(), blend_u };
            let c = shade(&point, rng);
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

/// The parts of the lit image at a surface point.
#[derive(Clone, Copy, Debug, Default)]
struct Parts {
    direct_diffuse: DVec3,
    direct_specular: DVec3,
    ibl_diffuse: DVec3,
    ibl_specular: DVec3,
    emitted: DVec3,
}

/// An origin just off the surface on the side of `direction`, against self-intersection.
fn offset(s: &SurfacePoint, direction: DVec3) -> Vec3 {
    let side = if s.face_normal.dot(direction) >= 0.0 { 1.0 } else { -1.0 };
    let scale = 1e-4 * (1.0 + s.position.abs().max_element());
    (s.position + s.face_normal * (side * scale)).as_vec3()
}

/// A surface point being shaded for one pixel sample.
struct Shading<'a> {
    scene: &'a ReferenceScene,
    options: ReferenceOptions,
    s: &'a SurfacePoint,
    /// Towards the viewer.
    v: DVec3,
    /// The sample's uniform for blended surfaces (the same along its rays).
    blend_u: f64,
}

impl Shading<'_> {
    /// The BRDF's lobes towards `l`.
    fn lobes(&self, l: DVec3) -> Lobes {
        let (s, settings) = (self.s, &self.scene.settings);
        let m = brdf::BrdfMaterial {
            base_color: s.base.truncate().as_dvec3(),
            metallic: s.metallic,
            perceptual_roughness: s.roughness,
        };
        brdf::lobes(
            s.normal,
            self.v,
            l,
            m,
            brdf::BrdfVariants { visibility: settings.visibility, diffuse: settings.diffuse },
        )
    }

    /// Whether light arrives from `l` over `distance` (always, without occlusion rays).
    fn visible(&self, l: DVec3, distance: f32) -> bool {
        !self.options.occlusion || !self.scene.occluded(offset(self.s, l), l.as_vec3(), distance, self.blend_u)
    }
}

fn shade(p: &Shading, rng: &mut Rng) -> DVec3 {
    let (scene, s) = (p.scene, p.s);
    let settings = &scene.settings;
    let mode = settings.mode;
    let base = s.base.truncate().as_dvec3();
    let first = || scene.lights.first().map(|light| p.lobes(light.at(s.position).0)).unwrap_or_default();
    match mode {
        ShadingMode::Distribution => return DVec3::splat(first().d),
        ShadingMode::Geometry => return DVec3::splat(first().g),
        ShadingMode::Fresnel => return first().f,
        ShadingMode::NDotL => return DVec3::splat(first().n_dot_l),
        ShadingMode::SplitSum => return specular_albedo(p, rng),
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
        // The raster path's approximation factors have no counterpart here ([`supports`]).
        ShadingMode::Prefiltered | ShadingMode::EnergyCompensation | ShadingMode::SpecularOcclusion => {
            return DVec3::ZERO;
        }
        // The image and its parts: the light arriving at the point, below.
        ShadingMode::Full
        | ShadingMode::Direct
        | ShadingMode::Indirect
        | ShadingMode::Emissive
        | ShadingMode::DirectDiffuse
        | ShadingMode::DirectSpecular
        | ShadingMode::IblDiffuse
        | ShadingMode::IblSpecular => {}
    }
    let mut parts = Parts { emitted: s.emissive_color * s.emissive_strength, ..Parts::default() };
    if s.unlit {
        parts.emitted = base;
    } else {
        let wants_direct = matches!(
            mode,
            ShadingMode::Full | ShadingMode::Direct | ShadingMode::DirectDiffuse | ShadingMode::DirectSpecular
        );
        let wants_indirect = matches!(
            mode,
            ShadingMode::Full | ShadingMode::Indirect | ShadingMode::IblDiffuse | ShadingMode::IblSpecular
        );
        if wants_direct {
            for light in &scene.lights {
                let (l, irradiance, distance) = light.at(s.position);
                let f = p.lobes(l);
                if f.n_dot_l <= 0.0 || irradiance == DVec3::ZERO || !p.visible(l, (distance * (1.0 - 1e-4)) as f32) {
                    continue;
                }
                parts.direct_diffuse += f.diffuse * irradiance * f.n_dot_l;
                parts.direct_specular += f.specular * irradiance * f.n_dot_l;
            }
        }
        if wants_indirect {
            let (d, sp) = environment_light(p, rng);
            let ao = if p.options.occlusion { 1.0 } else { s.occlusion };
            parts.ibl_diffuse = d * ao;
            parts.ibl_specular = sp * ao;
        }
    }
    match mode {
        ShadingMode::Direct => parts.direct_diffuse + parts.direct_specular,
        ShadingMode::Indirect => parts.ibl_diffuse + parts.ibl_specular,
        ShadingMode::Emissive => parts.emitted,
        ShadingMode::DirectDiffuse => parts.direct_diffuse,
        ShadingMode::DirectSpecular => parts.direct_specular,
        ShadingMode::IblDiffuse => parts.ibl_diffuse,
        ShadingMode::IblSpecular => parts.ibl_specular,
        ShadingMode::Full => {
            parts.direct_diffuse + parts.direct_specular + parts.ibl_diffuse + parts.ibl_specular + parts.emitted
        }
        // Returned by the first match (every mode is named in both, so a new one is a compile
        // error here rather than a silent full image).
        ShadingMode::Distribution
        | ShadingMode::Geometry
        | ShadingMode::Fresnel
        | ShadingMode::NDotL
        | ShadingMode::Prefiltered
        | ShadingMode::SplitSum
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
        | ShadingMode::ShadingNormal => DVec3::ZERO,
    }
}

/// How the BRDF is sampled at a point: the probability of the specular lobe and its alpha.
struct Strategy {
    p_specular: f64,
    alpha: f64,
}

fn strategy(s: &SurfacePoint, v: DVec3) -> Strategy {
    let base = s.base.truncate().as_dvec3();
    let f0 = DVec3::splat(0.04).lerp(base, s.metallic);
    let n_dot_v = s.normal.dot(v).clamp(0.0, 1.0);
    let specular = sampling::luminance(brdf::f_schlick(f0, n_dot_v));
    let diffuse = sampling::luminance(base * (1.0 - s.metallic)) * (1.0 - specular);
    let p_specular = if diffuse <= 0.0 { 1.0 } else { (specular / (specular + diffuse)).clamp(0.1, 0.9) };
    let roughness = s.roughness.clamp(MIN_ROUGHNESS, 1.0);
    Strategy { p_specular, alpha: roughness * roughness }
}

impl Strategy {
    fn sample(&self, s: &SurfacePoint, v: DVec3, rng: &mut Rng) -> DVec3 {
        let choice = rng.next_f64();
        let u = rng.next_2d();
        if choice < self.p_specular {
            let h = sampling::sample_ggx_vndf(s.normal, v, self.alpha, u);
            (2.0 * v.dot(h) * h - v).normalize_or_zero()
        } else {
            sampling::sample_cosine(s.normal, u)
        }
    }

    fn pdf(&self, s: &SurfacePoint, v: DVec3, l: DVec3) -> f64 {
        let n_dot_l = s.normal.dot(l);
        if n_dot_l <= 0.0 {
            return 0.0;
        }
        let h = (v + l).normalize_or_zero();
        let specular = sampling::ggx_vndf_pdf(s.normal.dot(v), s.normal.dot(h), self.alpha);
        self.p_specular * specular + (1.0 - self.p_specular) * n_dot_l / std::f64::consts::PI
    }
}

/// The environment's reflected light, diffuse and specular lobes apart: one BRDF sample and
/// one environment sample, combined by the power heuristic.
fn environment_light(p: &Shading, rng: &mut Rng) -> (DVec3, DVec3) {
    let (s, v) = (p.s, p.v);
    let env = &p.scene.environment;
    let strategy = strategy(s, v);
    let (mut diffuse, mut specular) = (DVec3::ZERO, DVec3::ZERO);
    let mut add = |l: DVec3, radiance: DVec3, weight_over_pdf: f64| {
        let f = p.lobes(l);
        if f.n_dot_l <= 0.0 || weight_over_pdf <= 0.0 || !p.visible(l, f32::INFINITY) {
            return;
        }
        diffuse += f.diffuse * radiance * (f.n_dot_l * weight_over_pdf);
        specular += f.specular * radiance * (f.n_dot_l * weight_over_pdf);
    };
    // From the BRDF.
    let l = strategy.sample(s, v, rng);
    let pdf = strategy.pdf(s, v, l);
    if pdf > 0.0 {
        add(l, env.radiance(l), sampling::power_heuristic(pdf, env.pdf(l)) / pdf);
    }
    // From the environment.
    let e = env.sample(rng.next_2d());
    if e.pdf > 0.0 {
        let brdf_pdf = strategy.pdf(s, v, e.direction);
        add(e.direction, e.radiance, sampling::power_heuristic(e.pdf, brdf_pdf) / e.pdf);
    }
    (diffuse, specular)
}

/// The specular lobe's directional albedo (what the split sum's F0 A + B approximates): one
/// visible-normal sample of the specular lobe under a white environment.
fn specular_albedo(p: &Shading, rng: &mut Rng) -> DVec3 {
    let (s, v) = (p.s, p.v);
    let alpha = s.roughness.clamp(MIN_ROUGHNESS, 1.0).powi(2);
    let h = sampling::sample_ggx_vndf(s.normal, v, alpha, rng.next_2d());
    let l = (2.0 * v.dot(h) * h - v).normalize_or_zero();
    let pdf = sampling::ggx_vndf_pdf(s.normal.dot(v), s.normal.dot(h), alpha);
    let f = p.lobes(l);
    if pdf <= 0.0 || f.n_dot_l <= 0.0 {
        return DVec3::ZERO;
    }
    f.specular * f.n_dot_l / pdf
}
