//! `KHR_materials_diffuse_transmission`: a Lambertian BTDF beside the diffuse BRDF, as its
//! specification defines it. Of the dielectric's diffuse light the fraction `factor` passes to
//! the other side of the surface, tinted by `color`: the base of the Fresnel mix becomes
//! mix(diffuse_brdf(base colour), diffuse_btdf(colour), factor), with diffuse_btdf = colour / pi
//! for the view and the light on opposite sides ("Implementation"). The Fresnel mix's weight for
//! a light behind is taken, as the Khronos Sample Viewer takes it, at the light mirrored through
//! the surface: (1 - F(V.H)), H = normalize(V + L - 2 (N.L) N). The specular lobes are untouched.

use glam::DVec3;

use super::brdf::BrdfMaterial;

const PI: f64 = std::f64::consts::PI;

/// The diffuse transmission at a surface point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiffuseTransmission {
    /// Factor x texture (A), in [0, 1]: 0 none.
    pub factor: f64,
    /// The transmitted light's linear colour, factor x texture (RGB).
    pub color: DVec3,
}

impl DiffuseTransmission {
    /// None.
    pub const NONE: Self = Self { factor: 0.0, color: DVec3::ONE };

    /// Whether any light passes.
    pub fn is_some(&self) -> bool {
        self.factor > 0.0
    }

    /// The BTDF's f |N.L| towards `l` behind the surface (normal `n`, geometric normal `face`,
    /// both on the viewer's side at `v`): (1 - F) (1 - metallic) factor colour / pi |N.L|; zero
    /// for `l` in front of the shading or the geometric surface.
    pub fn eval(&self, material: &BrdfMaterial, (n, face, v): (DVec3, DVec3, DVec3), l: DVec3) -> DVec3 {
        let n_dot_l = -n.dot(l);
        if self.factor <= 0.0 || n_dot_l <= 0.0 || face.dot(l) >= 0.0 || n.dot(v) <= 0.0 {
            return DVec3::ZERO;
        }
        let mirrored = l + 2.0 * n_dot_l * n;
        let h = (v + mirrored).normalize_or_zero();
        let f = material.fresnel(v.dot(h).clamp(0.0, 1.0));
        (DVec3::ONE - f) * self.color * ((1.0 - material.metallic) * self.factor * n_dot_l / PI)
    }

    /// The share of the cosine lobes' samples to draw behind the surface: in proportion to the
    /// estimated albedos of the transmitted and the reflected diffuse light, each at least a tenth.
    pub fn back_probability(&self, base_color: DVec3) -> f64 {
        if self.factor <= 0.0 {
            return 0.0;
        }
        let through = self.factor * super::sampling::luminance(self.color);
        let back = (1.0 - self.factor) * super::sampling::luminance(base_color);
        if through + back <= 0.0 { 0.5 } else { (through / (through + back)).clamp(0.1, 0.9) }
    }
}
