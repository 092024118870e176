//! A dielectric interface: reflection and refraction with the exact Fresnel equations (total
//! internal reflection included), smooth or rough. The rough one is Walter et al.'s microfacet
//! BSDF (2007, "Microfacet Models for Refraction through Rough Surfaces", eqs. 20-21) with GGX
//! and height-correlated Smith masking, sampled by visible normals; the formulas follow pbrt-v4's
//! `DielectricBxDF` (Pharr, Jakob, Humphreys, "Physically Based Rendering", 4th ed., 9.5 and 9.7).
//! Radiance is carried, so refraction scales it by 1 / eta'^2.

use glam::DVec3;

use super::brdf::d_ggx;
use super::sampling;

/// Below this GGX alpha the interface is treated as smooth (pbrt's `EffectivelySmooth`).
pub const SMOOTH_ALPHA: f64 = 1e-3;

/// Unpolarised Fresnel reflectance of a dielectric for an incident cosine `cos_i` (negative:
/// arriving from inside) and relative index `eta` = inside / outside (pbrt-v4 eq. 9.6).
pub fn fresnel(cos_i: f64, eta: f64) -> f64 {
    let (mut cos_i, mut eta) = (cos_i.clamp(-1.0, 1.0), eta);
    if cos_i < 0.0 {
        eta = 1.0 / eta;
        cos_i = -cos_i;
    }
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).max(0.0).sqrt();
    let parallel = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let perpendicular = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    (parallel * parallel + perpendicular * perpendicular) / 2.0
}

/// `w` refracted through a surface of normal `n` (on either side) with relative index `eta`,
/// and the relative index eta' along the way; `None` on total internal reflection.
pub fn refract(w: DVec3, n: DVec3, eta: f64) -> Option<(DVec3, f64)> {
    let (mut n, mut eta) = (n, eta);
    let mut cos_i = n.dot(w);
    if cos_i < 0.0 {
        eta = 1.0 / eta;
        cos_i = -cos_i;
        n = -n;
    }
    let sin2_t = (1.0 - cos_i * cos_i).max(0.0) / (eta * eta);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some(((-w / eta + n * (cos_i / eta - cos_t)).normalize(), eta))
}

/// Smith's GGX Lambda for a direction at cosine `cos` to the normal (Heitz 2014, eq. 72).
fn lambda(cos: f64, alpha: f64) -> f64 {
    let c2 = (cos * cos).max(1e-12);
    let tan2 = (1.0 - c2).max(0.0) / c2;
    0.5 * (-1.0 + (1.0 + alpha * alpha * tan2).sqrt())
}

/// A dielectric interface at a surface point.
#[derive(Clone, Copy, Debug)]
pub struct Dielectric {
    /// The normal on the outside of the interface.
    pub n: DVec3,
    /// Index of refraction inside relative to outside.
    pub eta: f64,
    /// GGX alpha (roughness squared; below [`SMOOTH_ALPHA`] the interface is smooth).
    pub alpha: f64,
    /// What refraction multiplies the light by (the base colour, as `KHR_materials_transmission`).
    pub tint: DVec3,
}

/// One direction drawn from the interface.
#[derive(Clone, Copy, Debug)]
pub struct DielectricSample {
    /// The new direction, away from the surface.
    pub l: DVec3,
    /// f |N.L| / pdf.
    pub weight: DVec3,
    /// Density per solid angle (for a smooth interface, the discrete probability of the event).
    pub pdf: f64,
    /// The direction crossed the interface.
    pub transmitted: bool,
    /// The relative index eta' the direction crossed (1 for a reflection).
    pub eta: f64,
}

/// The interface's value towards `l` split into its reflected and its transmitted part, f |N.L|.
#[derive(Clone, Copy, Debug, Default)]
pub struct DielectricValue {
    /// Reflection (untinted).
    pub reflected: DVec3,
    /// Refraction (tinted).
    pub transmitted: DVec3,
}

impl Dielectric {
    /// Whether the interface is smooth (its lobes are Dirac deltas: no evaluation, only samples).
    pub fn is_smooth(&self) -> bool {
        self.alpha < SMOOTH_ALPHA
    }

    /// Draws a direction for light leaving towards `v`, with uniforms `uc` (reflect or refract)
    /// and `u` (the microfacet normal).
    pub fn sample(&self, v: DVec3, uc: f64, u: (f64, f64)) -> Option<DielectricSample> {
        let n = self.n;
        let cos_o = n.dot(v);
        if cos_o == 0.0 {
            return None;
        }
        if self.is_smooth() {
            let r = fresnel(cos_o, self.eta);
            if uc < r {
                let l = 2.0 * cos_o * n - v;
                return Some(DielectricSample { l, weight: DVec3::ONE, pdf: r, transmitted: false, eta: 1.0 });
            }
            let (l, etap) = refract(v, n, self.eta)?;
            let weight = self.tint / (etap * etap);
            return Some(DielectricSample { l, weight, pdf: 1.0 - r, transmitted: true, eta: etap });
        }
        // A visible normal on the viewer's side of the interface.
        let side = if cos_o > 0.0 { n } else { -n };
        let m = sampling::sample_ggx_vndf(side, v, self.alpha, u);
        let r = fresnel(v.dot(m) * cos_o.signum(), self.eta);
        let (l, eta) = if uc < r { (2.0 * v.dot(m) * m - v, 1.0) } else { refract(v, m * cos_o.signum(), self.eta)? };
        let pdf = self.pdf(v, l);
        if pdf <= 0.0 {
            return None;
        }
        let value = self.eval(v, l);
        let transmitted = n.dot(l) * cos_o < 0.0;
        let eta = if transmitted { eta } else { 1.0 };
        Some(DielectricSample { l, weight: (value.reflected + value.transmitted) / pdf, pdf, transmitted, eta })
    }

    /// The generalised half vector of `v` and `l` on the outside (`None` where it is undefined or
    /// a microfacet would face away), the relative index along `l`, and whether `l` reflects.
    fn half_vector(&self, v: DVec3, l: DVec3) -> Option<(DVec3, f64, bool)> {
        let n = self.n;
        let (cos_o, cos_i) = (n.dot(v), n.dot(l));
        if cos_o == 0.0 || cos_i == 0.0 {
            return None;
        }
        let reflect = cos_o * cos_i > 0.0;
        let etap = if reflect {
            1.0
        } else if cos_o > 0.0 {
            self.eta
        } else {
            1.0 / self.eta
        };
        let mut m = l * etap + v;
        if m.length_squared() == 0.0 {
            return None;
        }
        m = m.normalize();
        if n.dot(m) < 0.0 {
            m = -m;
        }
        // Microfacets facing away from either direction carry nothing.
        if m.dot(l) * cos_i < 0.0 || m.dot(v) * cos_o < 0.0 {
            return None;
        }
        Some((m, etap, reflect))
    }

    /// f |N.L| towards `l` for light leaving towards `v` (zero for a smooth interface).
    pub fn eval(&self, v: DVec3, l: DVec3) -> DielectricValue {
        if self.is_smooth() {
            return DielectricValue::default();
        }
        let Some((m, etap, reflect)) = self.half_vector(v, l) else { return DielectricValue::default() };
        let n = self.n;
        let (cos_o, cos_i) = (n.dot(v), n.dot(l));
        let d = d_ggx(n.dot(m), self.alpha);
        let g = 1.0 / (1.0 + lambda(cos_o, self.alpha) + lambda(cos_i, self.alpha));
        let f = fresnel(v.dot(m), self.eta);
        if reflect {
            let value = d * g * f / (4.0 * cos_o.abs());
            return DielectricValue { reflected: DVec3::splat(value), transmitted: DVec3::ZERO };
        }
        let denom = l.dot(m) + v.dot(m) / etap;
        let value = d * (1.0 - f) * g * (l.dot(m) * v.dot(m) / (cos_o * denom * denom)).abs() / (etap * etap);
        DielectricValue { reflected: DVec3::ZERO, transmitted: self.tint * value }
    }

    /// The density [`Dielectric::sample`] draws `l` with (zero for a smooth interface).
    pub fn pdf(&self, v: DVec3, l: DVec3) -> f64 {
        if self.is_smooth() {
            return 0.0;
        }
        let Some((m, etap, reflect)) = self.half_vector(v, l) else { return 0.0 };
        let n = self.n;
        let cos_o = n.dot(v).abs();
        // The visible-normal density of m seen from v: G1(v) D(m) |V.M| / |N.V| (Heitz 2018, eq. 3).
        let d_v = sampling::g1_smith(cos_o, self.alpha) * d_ggx(n.dot(m), self.alpha) * v.dot(m).abs() / cos_o;
        let r = fresnel(v.dot(m), self.eta);
        if reflect {
            d_v / (4.0 * v.dot(m).abs()) * r
        } else {
            let denom = l.dot(m) + v.dot(m) / etap;
            d_v * l.dot(m).abs() / (denom * denom) * (1.0 - r)
        }
    }
}
