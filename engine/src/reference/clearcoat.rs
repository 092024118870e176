//! `KHR_materials_clearcoat` at a point: a clear dielectric coat (index 1.5) over the whole
//! material, exactly as the specification layers it: f = (1 - c) f_under + c D_c V_c, c = factor x
//! (0.04 + 0.96 (1 - |N_c.V|)^5), the coat's GGX lobe with its own normal and roughness
//! ([`super::bsdf`] layers it).

use glam::DVec3;

use super::brdf::{self, MIN_ROUGHNESS};
use super::sampling;
use crate::settings::Visibility;

/// `KHR_materials_clearcoat` at a point: a clear dielectric coat (index 1.5) over the material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clearcoat {
    /// The coat's factor x texture (0: no coat).
    pub factor: f64,
    /// Its perceptual roughness (alpha = roughness^2, at least the core's [`MIN_ROUGHNESS`]).
    pub roughness: f64,
    /// Its normal: its own normal map, else the geometry's (on the viewer's side).
    pub normal: DVec3,
}

impl Clearcoat {
    /// No coat.
    pub const NONE: Self = Self { factor: 0.0, roughness: 0.0, normal: DVec3::Z };

    /// The specification's layering weight for light leaving towards `v`: factor x Schlick's
    /// Fresnel at index 1.5 with |N_c.V| (`fresnel_coat`); what lies under keeps 1 - it, the
    /// emission included.
    pub fn weight(&self, v: DVec3) -> f64 {
        if self.factor <= 0.0 {
            return 0.0;
        }
        self.factor * (0.04 + 0.96 * (1.0 - self.normal.dot(v).abs().min(1.0)).powi(5))
    }

    /// The coat's GGX alpha (its roughness squared, at least the core's [`MIN_ROUGHNESS`]).
    pub fn alpha(&self) -> f64 {
        self.roughness.clamp(MIN_ROUGHNESS, 1.0).powi(2)
    }

    /// The coat's lobe towards `l` for the view `v` (`face`: the geometric normal on its side),
    /// weighted by its layering weight `weight`: weight D V |N_c.L| (zero below the coat or the
    /// geometry).
    pub fn value(&self, (v, face): (DVec3, DVec3), l: DVec3, visibility: Visibility, weight: f64) -> f64 {
        let n = self.normal;
        let (n_dot_l, n_dot_v) = (n.dot(l), n.dot(v));
        if weight <= 0.0 || n_dot_l <= 0.0 || n_dot_v <= 0.0 || face.dot(l) <= 0.0 {
            return 0.0;
        }
        let h = (v + l).normalize_or_zero();
        let alpha = self.alpha();
        let vis = match visibility {
            Visibility::SmithCorrelated => brdf::v_smith_ggx_correlated(n_dot_v, n_dot_l, alpha),
            Visibility::SchlickGgx => brdf::v_schlick_ggx(n_dot_v, n_dot_l, alpha.sqrt()),
        };
        weight * brdf::d_ggx(n.dot(h).clamp(0.0, 1.0), alpha) * vis * n_dot_l
    }

    /// The density of the coat's visible-normal samples of `l` for the view `v`.
    pub fn pdf(&self, (v, face): (DVec3, DVec3), l: DVec3) -> f64 {
        let n = self.normal;
        if n.dot(l) <= 0.0 || n.dot(v) <= 0.0 || face.dot(l) <= 0.0 {
            return 0.0;
        }
        let h = (v + l).normalize_or_zero();
        sampling::ggx_vndf_pdf(n.dot(v), n.dot(h), self.alpha())
    }
}
