//! The BSDF at a surface point, as the path tracer reads it: evaluate, sample and pdf of a
//! layered material, reflection and transmission.
//!
//! The material is a weighted sum of lobes, sampled by choosing one in proportion to an estimate
//! of what it reflects and weighted by the whole sum's value over the whole sum's density (the
//! one-sample mixture estimator), so that a lobe added to the sum (the material extensions' clear
//! coat, sheen, ...) needs its own `eval`, `pdf` and `sample` and nothing else:
//!
//! - the core metallic-roughness BRDF ([`brdf::lobes`]: diffuse and GGX specular, exactly as the
//!   shaders evaluate it), with Kulla and Conty's multiple-scattering lobe beside the specular one
//!   when the settings ask for multiscatter ([`super::multiscatter`]), and a Lambertian BTDF
//!   taking its share of the diffuse lobe ([`DiffuseTransmission`],
//!   `KHR_materials_diffuse_transmission`), sampled by the cosine behind the surface;
//! - for a volume (`KHR_materials_volume`), a dielectric interface ([`Dielectric`]: refraction,
//!   total internal reflection) for the transmitted fraction of a dielectric
//!   (`KHR_materials_transmission`): f = (1 - w) core + w interface, w = (1 - metallic)
//!   transmission;
//! - for a thin wall (no volume), the transmission's own BTDF as its specification defines it:
//!   the core's diffuse lobe scaled by 1 - transmission, and w (1 - F) base D V |N.L| at the
//!   direction mirrored through the surface, H_T = normalize(V + L - 2 (N.L) N);
//! - a sheen over those ([`Sheen`], `KHR_materials_sheen`), as its specification layers it:
//!   f_sheened = f_sheen + f_under x min(1 - max(colour) E(N.V), 1 - max(colour) E(N.L)), sampled
//!   by the cosine;
//! - a clear coat over all of it ([`Clearcoat`], `KHR_materials_clearcoat`), exactly as the
//!   specification layers it: f = (1 - c) f_sheened + c D_c V_c, c = factor x (0.04 + 0.96 (1 -
//!   |N_c.V|)^5), the coat's GGX lobe with its own normal and roughness.
//!
//! Where the transmission and the diffuse transmission meet, the transmission takes precedence
//! (`KHR_materials_diffuse_transmission`, "Combining"): the diffuse transmission is part of the
//! core's diffuse, which the transmission's weight takes from.

use glam::DVec3;

use super::anisotropic::AnisotropicGgx;
use super::brdf::{self, BrdfMaterial, BrdfVariants, MIN_ROUGHNESS};
pub use super::clearcoat::Clearcoat;
use super::dielectric::Dielectric;
pub use super::diffuse_transmission::DiffuseTransmission;
use super::multiscatter::MultiscatterLobe;
use super::sampling::{self, Rng};
pub use super::sheen::Sheen;
use super::thin_wall::ThinWall;

const PI: f64 = std::f64::consts::PI;

/// Which part of the material a direction's light went through.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LobeKind {
    /// The diffuse lobe.
    Diffuse,
    /// Specular reflection (single and multiple scattering, the interface's reflection).
    Specular,
    /// Refraction through a dielectric interface.
    Transmission,
    /// The clear coat's reflection.
    Clearcoat,
    /// The sheen's reflection.
    Sheen,
    /// The Lambertian BTDF (`KHR_materials_diffuse_transmission`).
    DiffuseTransmission,
}

/// f |N.L| towards a direction, by lobe.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BsdfValue {
    /// The diffuse lobe.
    pub diffuse: DVec3,
    /// Specular reflection.
    pub specular: DVec3,
    /// Transmission.
    pub transmission: DVec3,
    /// The clear coat.
    pub clearcoat: DVec3,
    /// The sheen.
    pub sheen: DVec3,
    /// The diffuse transmission.
    pub diffuse_transmission: DVec3,
}

impl BsdfValue {
    /// All lobes together.
    pub fn total(&self) -> DVec3 {
        self.diffuse + self.specular + self.transmission + self.clearcoat + self.sheen + self.diffuse_transmission
    }

    /// Every lobe scaled by `k`.
    pub fn scaled(&self, k: f64) -> Self {
        self.times(DVec3::splat(k))
    }

    /// Every lobe times `light` (per channel).
    pub fn times(&self, light: DVec3) -> Self {
        Self {
            diffuse: self.diffuse * light,
            specular: self.specular * light,
            transmission: self.transmission * light,
            clearcoat: self.clearcoat * light,
            sheen: self.sheen * light,
            diffuse_transmission: self.diffuse_transmission * light,
        }
    }

    /// The value carried wholly by `lobe`.
    pub fn only(lobe: LobeKind, value: DVec3) -> Self {
        let mut out = Self::default();
        match lobe {
            LobeKind::Diffuse => out.diffuse = value,
            LobeKind::Specular => out.specular = value,
            LobeKind::Transmission => out.transmission = value,
            LobeKind::Clearcoat => out.clearcoat = value,
            LobeKind::Sheen => out.sheen = value,
            LobeKind::DiffuseTransmission => out.diffuse_transmission = value,
        }
        out
    }
}

/// A direction drawn from the BSDF.
#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    /// The new direction (unit length, away from the point).
    pub l: DVec3,
    /// f |N.L| / pdf, by lobe.
    pub weight: BsdfValue,
    /// The mixture's density per solid angle, for multiple importance sampling (0 for a delta lobe).
    pub pdf: f64,
    /// The direction came from a Dirac delta lobe (a smooth interface): no other strategy can find it.
    pub delta: bool,
    /// The relative index of refraction the direction crossed (1 unless it refracted), which
    /// scales the radiance it carries by 1 / eta^2.
    pub eta: f64,
}

/// The shading inputs a BSDF is built from.
#[derive(Clone, Copy, Debug)]
pub struct BsdfInputs {
    /// Shading normal, on the viewer's side for double-sided materials.
    pub normal: DVec3,
    /// Geometric normal on the side the viewer is on.
    pub face_normal: DVec3,
    /// The shading normal on the outside of the surface (its front face's side).
    pub outward_normal: DVec3,
    /// The core material.
    pub material: BrdfMaterial,
    /// The core BRDF's variants.
    pub variants: BrdfVariants,
    /// Kulla-Conty multiple scattering beside the specular lobe.
    pub multiscatter: bool,
    /// `KHR_materials_transmission`'s factor: the transmitted fraction of the dielectric.
    pub transmission: f64,
    /// No volume behind the surface (`KHR_materials_volume` absent or of thickness 0): the
    /// transmission's thin-walled BTDF, not an interface that refracts.
    pub thin_walled: bool,
    /// Index of refraction of the inside (`KHR_materials_ior`).
    pub ior: f64,
    /// The clear coat over everything ([`Clearcoat::NONE`] without one).
    pub clearcoat: Clearcoat,
    /// The sheen over the core and the interface, under the coat ([`Sheen::NONE`] without one).
    pub sheen: Sheen,
    /// The core's Lambertian BTDF ([`DiffuseTransmission::NONE`] without one).
    pub diffuse_transmission: DiffuseTransmission,
}

/// The BSDF at one point for one view direction.
#[derive(Clone, Copy, Debug)]
pub struct Bsdf {
    n: DVec3,
    face: DVec3,
    v: DVec3,
    material: BrdfMaterial,
    variants: BrdfVariants,
    multiscatter: Option<MultiscatterLobe>,
    /// GGX alpha of the core specular lobe.
    alpha: f64,
    /// The core specular lobe's anisotropic GGX, where the material is anisotropic.
    anisotropic: Option<AnisotropicGgx>,
    /// Within the core: probability of sampling the specular lobe (else the cosine lobe, which
    /// the diffuse and multiple-scattering lobes share).
    p_specular: f64,
    /// The core's diffuse transmission, and of its cosine samples the share drawn behind.
    diffuse_transmission: DiffuseTransmission,
    p_back: f64,
    interface: Dielectric,
    /// w: the interface's weight, and the probability of sampling it (for a thin wall, the
    /// thin-walled BTDF's weight).
    transmission: f64,
    /// The transmission factor itself (what a thin wall's diffuse lobe keeps 1 - of).
    transmission_factor: f64,
    /// A thin wall: the mirrored specular BTDF in place of the interface.
    thin: Option<ThinWall>,
    /// For a thin wall, the probability of sampling its BTDF.
    p_thin: f64,
    /// The core lobes reflect towards the viewer: not where a normal map turns the shading
    /// normal away from it. (The shaders clamp N.V to 1e-4 there, where a glossy lobe's value
    /// reaches 1e7 per steradian: no energy-conserving BRDF has such values, and paths through
    /// such points are fireflies that add energy no surface has.)
    core_visible: bool,
    coat: Clearcoat,
    /// The coat's layering weight towards `v` ([`Clearcoat::weight`]).
    coat_weight: f64,
    /// The probability of sampling the coat's lobe (0 without a coat).
    p_coat: f64,
    sheen: Sheen,
    /// What the sheen leaves the layer under it towards `v` (1 without a sheen).
    sheen_leaves_v: f64,
    /// Under the coat, the probability of sampling the sheen's lobe (0 without a sheen).
    p_sheen: f64,
}

impl Bsdf {
    /// The BSDF of `inputs` for light leaving towards `v`.
    pub fn new(inputs: &BsdfInputs, v: DVec3) -> Self {
        let m = inputs.material;
        let n = inputs.normal;
        let n_dot_v = n.dot(v).clamp(1e-4, 1.0);
        let multiscatter =
            if inputs.multiscatter { MultiscatterLobe::new(&m, inputs.variants.visibility, n_dot_v) } else { None };
        let specular = sampling::luminance(m.fresnel(n_dot_v));
        let dt = inputs.diffuse_transmission;
        let diffuse_color = m.base_color * (1.0 - dt.factor) + dt.color * dt.factor;
        let diffuse = sampling::luminance(diffuse_color * (1.0 - m.metallic)) * (1.0 - specular);
        let cosine = diffuse + multiscatter.map_or(0.0, |ms| sampling::luminance(ms.albedo()));
        // In proportion to the lobes' estimated albedos; a diffuse lobe and the specular lobe
        // each keep at least a tenth (against estimates far off at grazing angles), while the
        // multiple-scattering lobe alone (a metal) gets just its share: a mirror's is nearly 0.
        let p_specular = if cosine <= 0.0 {
            1.0
        } else if specular <= 0.0 {
            0.0
        } else if diffuse > 0.0 {
            (specular / (specular + cosine)).clamp(0.1, 0.9)
        } else {
            specular / (specular + cosine)
        };
        let roughness = m.perceptual_roughness.clamp(MIN_ROUGHNESS, 1.0);
        // The interface's roughness is not clamped: 0 is a smooth (delta) interface.
        let glass_roughness = m.perceptual_roughness.clamp(0.0, 1.0);
        let coat_weight = inputs.clearcoat.weight(v);
        let sheen_leaves_v = if inputs.sheen.is_some() { inputs.sheen.leaves(n_dot_v) } else { 1.0 };
        // w: the dielectric's transmitted fraction (the interface's or the thin wall's weight).
        let transmission = ((1.0 - m.metallic) * inputs.transmission).clamp(0.0, 1.0);
        let interface = Dielectric {
            n: inputs.outward_normal,
            eta: inputs.ior.max(1.0 + 1e-6),
            alpha: glass_roughness * glass_roughness,
            tint: m.base_color,
        };
        Self {
            n,
            face: inputs.face_normal,
            v,
            material: m,
            variants: inputs.variants,
            multiscatter,
            alpha: roughness * roughness,
            anisotropic: m
                .anisotropy
                .filter(|a| a.strength > 0.0)
                .map(|a| AnisotropicGgx::new(n, a, roughness * roughness)),
            p_specular,
            diffuse_transmission: dt,
            p_back: dt.back_probability(m.base_color),
            interface,
            transmission,
            transmission_factor: inputs.transmission.clamp(0.0, 1.0),
            thin: inputs.thin_walled.then_some(ThinWall {
                n,
                face: inputs.face_normal,
                v,
                alpha: roughness * roughness,
                weight: transmission,
                visibility: inputs.variants.visibility,
            }),
            // What the specular layer leaves, in proportion.
            p_thin: if inputs.thin_walled { (transmission * (1.0 - specular)).clamp(0.0, 0.9) } else { 0.0 },
            core_visible: n.dot(v) > 0.0,
            coat: inputs.clearcoat,
            coat_weight,
            // Half the weight or more where there is a coat: its lobe is the sharpest.
            p_coat: if coat_weight > 0.0 { (2.0 * coat_weight).clamp(0.25, 0.75) } else { 0.0 },
            sheen: inputs.sheen,
            sheen_leaves_v,
            // In proportion to what the sheen takes (its albedo), within [0.1, 0.5].
            p_sheen: if inputs.sheen.is_some() { (1.0 - sheen_leaves_v).clamp(0.1, 0.5) } else { 0.0 },
        }
    }

    /// The sheen's albedo scaling for the pair (v, `l`): the smaller of what it leaves towards
    /// each (1 without a sheen).
    fn sheen_scaling(&self, l: DVec3) -> f64 {
        if !self.sheen.is_some() {
            return 1.0;
        }
        self.sheen_leaves_v.min(self.sheen.leaves(self.n.dot(l)))
    }

    /// The sheen's lobe towards `l` (zero below the shading or the geometric surface).
    fn sheen_value(&self, l: DVec3) -> DVec3 {
        if !self.sheen.is_some() || self.face.dot(l) <= 0.0 || !self.core_visible {
            return DVec3::ZERO;
        }
        self.sheen.value(self.n, self.v, l)
    }

    fn sheen_pdf(&self, l: DVec3) -> f64 {
        let n_dot_l = self.n.dot(l);
        if n_dot_l <= 0.0 || self.face.dot(l) <= 0.0 { 0.0 } else { n_dot_l / PI }
    }

    /// Under the coat: the sheen over the core and the interface, f |N.L| towards `l`.
    fn sheened(&self, l: DVec3) -> BsdfValue {
        let under = self.under(l);
        if !self.sheen.is_some() {
            return under;
        }
        let mut value = under.scaled(self.sheen_scaling(l));
        value.sheen = self.sheen_value(l);
        value
    }

    /// The density of directions drawn under the coat, its delta lobes left out.
    fn sheened_pdf(&self, l: DVec3) -> f64 {
        if self.p_sheen <= 0.0 {
            return self.under_pdf(l);
        }
        self.p_sheen * self.sheen_pdf(l) + (1.0 - self.p_sheen) * self.under_pdf(l)
    }

    /// The core BRDF's value towards `l` (zero below the shading or the geometric surface), and
    /// its diffuse transmission's behind them.
    fn core(&self, l: DVec3) -> BsdfValue {
        if !self.core_visible {
            return BsdfValue::default();
        }
        if self.face.dot(l) <= 0.0 {
            let frame = (self.n, self.face, self.v);
            let through = self.diffuse_transmission.eval(&self.material, frame, l);
            return BsdfValue { diffuse_transmission: through, ..BsdfValue::default() };
        }
        let f = brdf::lobes(self.n, self.v, l, self.material, self.variants);
        if f.n_dot_l <= 0.0 {
            return BsdfValue::default();
        }
        let ms = self.multiscatter.map_or(DVec3::ZERO, |ms| ms.eval(f.n_dot_l));
        // What the diffuse transmission takes of the diffuse lobe.
        let diffuse = f.diffuse * (f.n_dot_l * (1.0 - self.diffuse_transmission.factor));
        BsdfValue { diffuse, specular: (f.specular + ms) * f.n_dot_l, ..BsdfValue::default() }
    }

    fn core_pdf(&self, l: DVec3) -> f64 {
        let n_dot_l = self.n.dot(l);
        if !self.core_visible {
            return 0.0;
        }
        if n_dot_l < 0.0 && self.face.dot(l) < 0.0 {
            return (1.0 - self.p_specular) * self.p_back * -n_dot_l / PI;
        }
        if n_dot_l <= 0.0 || self.face.dot(l) <= 0.0 {
            return 0.0;
        }
        let h = (self.v + l).normalize_or_zero();
        let specular = match &self.anisotropic {
            Some(lobe) => lobe.pdf(self.v, h),
            None => sampling::ggx_vndf_pdf(self.n.dot(self.v), self.n.dot(h), self.alpha),
        };
        self.p_specular * specular + (1.0 - self.p_specular) * (1.0 - self.p_back) * n_dot_l / PI
    }

    /// The interface's value towards `l`, on the side the geometry allows.
    fn interface_value(&self, l: DVec3) -> BsdfValue {
        let value = self.interface.eval(self.v, l);
        let crossed = self.face.dot(l) < 0.0;
        BsdfValue {
            specular: if crossed { DVec3::ZERO } else { value.reflected },
            transmission: if crossed { value.transmitted } else { DVec3::ZERO },
            ..BsdfValue::default()
        }
    }

    /// Whether every lobe is a Dirac delta (no light arrives from a sampled light direction).
    pub fn is_delta(&self) -> bool {
        self.transmission >= 1.0
            && self.thin.is_none()
            && self.interface.is_smooth()
            && self.coat_weight <= 0.0
            && !self.sheen.is_some()
    }

    /// f |N.L| towards `l`, by lobe (delta lobes contribute nothing here).
    pub fn eval(&self, l: DVec3) -> BsdfValue {
        let mut value = self.sheened(l).scaled(1.0 - self.coat_weight);
        value.clearcoat =
            DVec3::splat(self.coat.value((self.v, self.face), l, self.variants.visibility, self.coat_weight));
        value
    }

    /// The density [`Bsdf::sample`] draws `l` with, its delta lobes left out.
    pub fn pdf(&self, l: DVec3) -> f64 {
        let coat = if self.p_coat > 0.0 { self.p_coat * self.coat.pdf((self.v, self.face), l) } else { 0.0 };
        coat + (1.0 - self.p_coat) * self.sheened_pdf(l)
    }

    /// Draws a direction; `None` where the drawn direction carries nothing.
    pub fn sample(&self, rng: &mut Rng) -> Option<BsdfSample> {
        if self.p_coat <= 0.0 && self.p_sheen <= 0.0 {
            return self.sample_under(rng);
        }
        let (l, eta) = if self.p_coat > 0.0 && rng.next_f64() < self.p_coat {
            let h = sampling::sample_ggx_vndf(self.coat.normal, self.v, self.coat.alpha(), rng.next_2d());
            let l = (2.0 * self.v.dot(h) * h - self.v).normalize_or_zero();
            // The coat only reflects: a direction it draws below the surface carries nothing.
            if self.face.dot(l) <= 0.0 {
                return None;
            }
            (l, 1.0)
        } else if self.p_sheen > 0.0 && rng.next_f64() < self.p_sheen {
            (sampling::sample_cosine(self.n, rng.next_2d()), 1.0)
        } else {
            match self.draw_under(rng)? {
                Drawn::Delta(s) => {
                    // A delta lobe under the coat and the sheen: its weight, times what they
                    // leave, over the probability of having chosen the layer under them.
                    let keep =
                        (1.0 - self.coat_weight) / (1.0 - self.p_coat) * self.sheen_scaling(s.l) / (1.0 - self.p_sheen);
                    return Some(BsdfSample { weight: s.weight.scaled(keep), ..s });
                }
                // Weighted below by the whole mixture, whatever the layer under reflects there
                // (the coat or the sheen may reflect where it does not).
                Drawn::Direction(l, eta) => (l, eta),
            }
        };
        let pdf = self.pdf(l);
        if pdf <= 0.0 {
            return None;
        }
        let value = self.eval(l);
        (value.total().max_element() > 0.0).then(|| BsdfSample {
            l,
            weight: value.scaled(1.0 / pdf),
            pdf,
            delta: false,
            eta,
        })
    }

    /// What lies under the coat: the core and the interface, f |N.L| towards `l`.
    fn under(&self, l: DVec3) -> BsdfValue {
        if self.thin.is_some() {
            let mut value = self.core(l);
            value.diffuse *= 1.0 - self.transmission_factor;
            value.diffuse_transmission *= 1.0 - self.transmission_factor;
            value.transmission = self
                .thin
                .map_or(DVec3::ZERO, |t| if self.core_visible { t.eval(&self.material, l) } else { DVec3::ZERO });
            return value;
        }
        let w = self.transmission;
        let mut value = if w < 1.0 { self.core(l).scaled(1.0 - w) } else { BsdfValue::default() };
        if w > 0.0 && !self.interface.is_smooth() {
            let glass = self.interface_value(l).scaled(w);
            value.specular += glass.specular;
            value.transmission += glass.transmission;
        }
        value
    }

    /// The density [`Bsdf::sample_under`] draws `l` with, its delta lobes left out.
    fn under_pdf(&self, l: DVec3) -> f64 {
        if let Some(thin) = &self.thin {
            let through = if self.core_visible { thin.pdf(l) } else { 0.0 };
            return self.p_thin * through + (1.0 - self.p_thin) * self.core_pdf(l);
        }
        let w = self.transmission;
        let core = if w < 1.0 { (1.0 - w) * self.core_pdf(l) } else { 0.0 };
        let glass = if w > 0.0 { w * self.interface.pdf(self.v, l) } else { 0.0 };
        core + glass
    }

    /// Draws a direction from the layer under the coat, weighted by it alone.
    fn sample_under(&self, rng: &mut Rng) -> Option<BsdfSample> {
        let (l, eta) = match self.draw_under(rng)? {
            Drawn::Delta(s) => return Some(s),
            Drawn::Direction(l, eta) => (l, eta),
        };
        let pdf = self.under_pdf(l);
        if pdf <= 0.0 {
            return None;
        }
        let value = self.under(l);
        (value.total().max_element() > 0.0).then(|| BsdfSample {
            l,
            weight: value.scaled(1.0 / pdf),
            pdf,
            delta: false,
            eta,
        })
    }

    /// A direction from the layer under the coat's own strategies: a delta lobe's sample whole,
    /// or a direction and the relative index it crossed (1 unless it went below the geometry).
    fn draw_under(&self, rng: &mut Rng) -> Option<Drawn> {
        let (choice, uc) = rng.next_2d();
        let u = rng.next_2d();
        if let Some(thin) = &self.thin {
            if choice < self.p_thin {
                return Some(Drawn::Direction(thin.sample(u)?, 1.0));
            }
            return Some(Drawn::Direction(self.draw_core(uc, u)?, 1.0));
        }
        let (l, eta) = if choice < self.transmission {
            let s = self.interface.sample(self.v, uc, u)?;
            if self.interface.is_smooth() {
                // A delta lobe: the mixture's weight is the lobe's own (w f / (w p)).
                let crossed = self.face.dot(s.l) < 0.0;
                if crossed != s.transmitted {
                    return None;
                }
                let lobe = if s.transmitted { LobeKind::Transmission } else { LobeKind::Specular };
                return Some(Drawn::Delta(BsdfSample {
                    l: s.l,
                    weight: BsdfValue::only(lobe, s.weight),
                    pdf: 0.0,
                    delta: true,
                    eta: s.eta,
                }));
            }
            (s.l, s.eta)
        } else {
            (self.draw_core(uc, u)?, 1.0)
        };
        // A direction drawn by the interface but reached by the core lobes too crossed nothing.
        let eta = if self.face.dot(l) < 0.0 { eta } else { 1.0 };
        Some(Drawn::Direction(l, eta))
    }
}

impl Bsdf {
    /// A direction from the core's lobes: the specular one's (`uc` below its probability), the
    /// diffuse transmission's cosine behind the surface, or the cosine's; `None` for a specular
    /// direction below the shading surface or a transmitted one in front of the geometry (the
    /// core's density counts none there, so the other lobes' values there must not be weighted
    /// by it).
    fn draw_core(&self, uc: f64, u: (f64, f64)) -> Option<DVec3> {
        if uc < self.p_specular {
            let h = match &self.anisotropic {
                Some(lobe) => lobe.sample(self.v, u),
                None => sampling::sample_ggx_vndf(self.n, self.v, self.alpha, u),
            };
            let l = (2.0 * self.v.dot(h) * h - self.v).normalize_or_zero();
            (self.n.dot(l) > 0.0).then_some(l)
        } else if (uc - self.p_specular) < self.p_back * (1.0 - self.p_specular) {
            // The diffuse transmission's cosine lobe, behind the surface (and the geometry).
            let l = sampling::sample_cosine(-self.n, u);
            (self.face.dot(l) < 0.0).then_some(l)
        } else {
            Some(sampling::sample_cosine(self.n, u))
        }
    }
}

/// What the layer under the coat's strategies drew ([`Bsdf::draw_under`]).
enum Drawn {
    /// A delta lobe's sample, weighted by that lobe.
    Delta(BsdfSample),
    /// A direction and the relative index of refraction it crossed.
    Direction(DVec3, f64),
}
