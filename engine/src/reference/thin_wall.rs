//! `KHR_materials_transmission` without a volume: a thin wall, as its specification defines it.
//! Two interfaces back to back, so no refraction on the whole; the microfacets of the two sides
//! blur what is seen through by the specular lobe mirrored through the surface ("Transmission
//! BTDF": f_T = (1 - F) base D(H_T) V_T, H_T = normalize(V + L - 2 (N.L) N), with the core
//! specular lobe's D and V, and F the core's Fresnel at V.H_T). Weighted by w = (1 - metallic)
//! transmission, it takes the place of as much of the diffuse lobe ([`super::bsdf`]).

use glam::DVec3;

use super::brdf::{self, BrdfMaterial};
use super::sampling;
use crate::settings::Visibility;

/// A thin wall's BTDF at a surface point for one view direction.
#[derive(Clone, Copy, Debug)]
pub struct ThinWall {
    /// The shading normal on the viewer's side.
    pub n: DVec3,
    /// The geometric normal on the viewer's side.
    pub face: DVec3,
    /// Towards the viewer.
    pub v: DVec3,
    /// GGX alpha of the core specular lobe.
    pub alpha: f64,
    /// w = (1 - metallic) transmission.
    pub weight: f64,
    /// The visibility term the core lobe uses.
    pub visibility: Visibility,
}

impl ThinWall {
    /// The mirror image of `l` through the surface's plane (on the viewer's side for `l` behind).
    fn mirrored(&self, l: DVec3) -> DVec3 {
        l - 2.0 * self.n.dot(l) * self.n
    }

    /// f |N.L| towards `l` (zero for `l` in front of the surface or the geometry).
    pub fn eval(&self, material: &BrdfMaterial, l: DVec3) -> DVec3 {
        let n_dot_l = -self.n.dot(l);
        let n_dot_v = self.n.dot(self.v);
        if self.weight <= 0.0 || n_dot_v <= 0.0 || n_dot_l <= 0.0 || self.face.dot(l) >= 0.0 {
            return DVec3::ZERO;
        }
        let h = (self.v + self.mirrored(l)).normalize_or_zero();
        let n_dot_v = n_dot_v.clamp(1e-4, 1.0);
        let vis = match self.visibility {
            Visibility::SmithCorrelated => brdf::v_smith_ggx_correlated(n_dot_v, n_dot_l, self.alpha),
            Visibility::SchlickGgx => brdf::v_schlick_ggx(n_dot_v, n_dot_l, self.alpha.sqrt()),
        };
        let d = brdf::d_ggx(self.n.dot(h).clamp(0.0, 1.0), self.alpha);
        let f = material.fresnel(self.v.dot(h).clamp(0.0, 1.0));
        (DVec3::ONE - f) * material.base_color * (self.weight * d * vis * n_dot_l)
    }

    /// The density [`Self::sample`] draws `l` with: the specular lobe's visible-normal density at
    /// the mirrored direction (mirroring keeps solid angle).
    pub fn pdf(&self, l: DVec3) -> f64 {
        if self.n.dot(l) >= 0.0 || self.face.dot(l) >= 0.0 || self.n.dot(self.v) <= 0.0 {
            return 0.0;
        }
        let h = (self.v + self.mirrored(l)).normalize_or_zero();
        sampling::ggx_vndf_pdf(self.n.dot(self.v), self.n.dot(h), self.alpha)
    }

    /// A direction behind the surface: the specular lobe's, mirrored; `None` where the lobe's
    /// direction is below the surface (its mirror image would be in front, where
    /// [`Self::pdf`] counts nothing).
    pub fn sample(&self, u: (f64, f64)) -> Option<DVec3> {
        let h = sampling::sample_ggx_vndf(self.n, self.v, self.alpha, u);
        let r = (2.0 * self.v.dot(h) * h - self.v).normalize_or_zero();
        (self.n.dot(r) > 0.0).then(|| self.mirrored(r))
    }
}

/// `KHR_materials_dispersion`: the index of refraction of colour channel `channel` (0 red, 1
/// green, 2 blue) for a volume of index `ior` (at the d line, green) and dispersion `dispersion`
/// = 20 / V_d. The Abbe number V_d = (n_d - 1) / (n_F - n_C) spreads the index over the F (blue)
/// to C (red) lines by (ior - 1) / V_d, and red and blue take its ends (as the Khronos Sample
/// Viewer places them).
pub fn channel_ior(ior: f64, dispersion: f64, channel: usize) -> f64 {
    let half_spread = (ior - 1.0) * dispersion / 40.0;
    match channel {
        0 => ior - half_spread,
        2 => ior + half_spread,
        _ => ior,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dispersion_of_one_spreads_the_index_by_one_twentieth_of_its_excess() {
        // V_d = 20: n_F - n_C = (1.5 - 1) / 20.
        let (r, g, b) = (channel_ior(1.5, 1.0, 0), channel_ior(1.5, 1.0, 1), channel_ior(1.5, 1.0, 2));
        assert!((b - r - 0.5 / 20.0).abs() < 1e-12);
        assert_eq!(g, 1.5);
        assert!(r < g && g < b);
        assert_eq!(channel_ior(1.5, 0.0, 0), 1.5);
    }
}
