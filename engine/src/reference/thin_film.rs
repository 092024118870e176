//! `KHR_materials_iridescence`: a thin dielectric film over the material, whose interference
//! replaces the Fresnel term by mix(F, film, factor). The film's reflectance is the
//! specification's (its appendix, after Belcour and Barla 2017, "A Practical Extension to
//! Microfacet Theory for the Modeling of Varying Iridescence"): the Airy series of the film
//! between air and the base, each term integrated against the CIE XYZ matching functions in
//! closed form, then taken to linear sRGB. The raster path evaluates it once per pixel at N·V;
//! here it is evaluated at each microfacet's V·H, as the specification's BRDF does, so `game
//! compare` measures that approximation.

use std::f64::consts::PI;

use glam::{DMat3, DVec3};

/// A thin film on a surface point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThinFilm {
    /// The iridescence factor: how much of the Fresnel term is the film's, in [0, 1].
    pub factor: f64,
    /// The film's index of refraction (at least 1).
    pub ior: f64,
    /// The film's thickness in nanometres (no film at 0).
    pub thickness: f64,
}

/// CIE XYZ to linear sRGB (Rec. 709 primaries, D65), by columns.
const XYZ_TO_REC709: DMat3 = DMat3::from_cols_array(&[
    3.2404542, -0.9692660, 0.0556434, -1.5371385, 1.8760108, -0.2040259, -0.4985314, 0.0415560, 1.0572252,
]);

/// The XYZ matching functions' Fourier transform at optical path difference `opd` (nm) and
/// phase `shift`, as linear sRGB: the spectral integral of one interference term (Belcour and
/// Barla's Gaussian fits).
fn sensitivity(opd: f64, shift: DVec3) -> DVec3 {
    let phase = 2.0 * PI * opd * 1.0e-9;
    let val = DVec3::new(5.4856e-13, 4.4201e-13, 5.2481e-13);
    let pos = DVec3::new(1.6810e+06, 1.7953e+06, 2.2084e+06);
    let var = DVec3::new(4.3278e+09, 9.3046e+09, 6.6121e+09);
    let term = |val: f64, pos: f64, var: f64, shift: f64| {
        val * (2.0 * PI * var).sqrt() * (pos * phase + shift).cos() * (-phase * phase * var).exp()
    };
    let mut xyz = DVec3::new(
        term(val.x, pos.x, var.x, shift.x),
        term(val.y, pos.y, var.y, shift.y),
        term(val.z, pos.z, var.z, shift.z),
    );
    xyz.x += term(9.7470e-14, 2.2399e+06, 4.5282e+09, shift.x);
    XYZ_TO_REC709 * (xyz / 1.0685e-7)
}

/// Schlick's Fresnel with F90 = 1, per channel.
fn schlick(f0: DVec3, cos: f64) -> DVec3 {
    f0 + (DVec3::ONE - f0) * (1.0 - cos).clamp(0.0, 1.0).powi(5)
}

/// The F0 of the interface from index `incident` into `transmitted`.
fn ior_to_f0(transmitted: DVec3, incident: f64) -> DVec3 {
    let r = (transmitted - DVec3::splat(incident)) / (transmitted + DVec3::splat(incident));
    r * r
}

impl ThinFilm {
    /// The film's reflectance seen from air at `cos_theta1` (the cosine with the microfacet's
    /// normal), over a base of reflectance `base_f0` at normal incidence.
    pub fn reflectance(&self, cos_theta1: f64, base_f0: DVec3) -> DVec3 {
        let cos_theta1 = cos_theta1.clamp(0.0, 1.0);
        // The film's index goes to the air's as it thins to nothing (smoothstep over 0.03 nm).
        let t = (self.thickness / 0.03).clamp(0.0, 1.0);
        let film_ior = 1.0 + (self.ior - 1.0) * t * t * (3.0 - 2.0 * t);
        let cos2_theta2 = 1.0 - (1.0 - cos_theta1 * cos_theta1) / (film_ior * film_ior);
        if cos2_theta2 < 0.0 {
            return DVec3::ONE;
        }
        let cos_theta2 = cos2_theta2.sqrt();
        // Air to film.
        let r12 = schlick(ior_to_f0(DVec3::splat(film_ior), 1.0), cos_theta1).x;
        let t121 = 1.0 - r12;
        let phi12 = if film_ior < 1.0 { PI } else { 0.0 };
        let phi21 = PI - phi12;
        // Film to base, the base's index from its F0 (kept below 1 so that it stays finite).
        let sqrt_f0 = base_f0.clamp(DVec3::ZERO, DVec3::splat(0.9999)).map(f64::sqrt);
        let base_ior = (DVec3::ONE + sqrt_f0) / (DVec3::ONE - sqrt_f0);
        let r23 = schlick(ior_to_f0(base_ior, film_ior), cos_theta2);
        let phi23 = base_ior.map(|n| if n < film_ior { PI } else { 0.0 });
        let opd = 2.0 * film_ior * self.thickness * cos_theta2;
        let phi = DVec3::splat(phi21) + phi23;
        let r123 = (r12 * r23).clamp(DVec3::splat(1e-5), DVec3::splat(0.9999));
        let rs = t121 * t121 * r23 / (DVec3::ONE - r123);
        // The DC term, then two pairs of interference terms.
        let mut reflectance = r12 + rs;
        let mut cm = rs - DVec3::splat(t121);
        for m in 1..=2 {
            cm *= r123.map(f64::sqrt);
            reflectance += cm * 2.0 * sensitivity(m as f64 * opd, m as f64 * phi);
        }
        reflectance.max(DVec3::ZERO)
    }

    /// The Fresnel term `f` (the material's own at this angle) with the film mixed in: mix(f,
    /// film, factor); `f` alone where the film has no thickness.
    pub fn mix(&self, f: DVec3, cos_theta1: f64, base_f0: DVec3) -> DVec3 {
        if self.thickness <= 0.0 || self.factor <= 0.0 {
            return f;
        }
        f.lerp(self.reflectance(cos_theta1, base_f0), self.factor)
    }
}
