//! The anisotropic GGX of `KHR_materials_anisotropy`, evaluated as its specification writes it
//! (D and height-correlated Smith V with alpha_t = mix(alpha, 1, strength^2) along the anisotropy
//! direction t and alpha_b = alpha across it, b = normalize(geometric normal x t)) and sampled by
//! its visible normals ([`sampling::sample_ggx_vndf_frame`], with both alphas) in the orthonormal
//! frame about the shading normal.

use glam::DVec3;

use super::sampling;

const PI: f64 = std::f64::consts::PI;

/// The anisotropy at a surface point: its directions and strength.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Anisotropy {
    /// The direction the lobe is stretched along (unit, in the tangent plane).
    pub t: DVec3,
    /// The direction across it (unit).
    pub b: DVec3,
    /// Strength in [0, 1].
    pub strength: f64,
}

/// The anisotropic GGX lobe of one material at one point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnisotropicGgx {
    n: DVec3,
    t: DVec3,
    b: DVec3,
    /// Alpha along `t` and across it.
    pub alpha_t: f64,
    /// Alpha across `t`.
    pub alpha_b: f64,
}

impl AnisotropicGgx {
    /// The lobe about shading normal `n` for isotropic alpha `alpha`.
    pub fn new(n: DVec3, a: Anisotropy, alpha: f64) -> Self {
        let s = a.strength.clamp(0.0, 1.0);
        Self { n, t: a.t, b: a.b, alpha_t: alpha + (1.0 - alpha) * s * s, alpha_b: alpha }
    }

    /// D at half vector `h` (the specification's `D_GGX_anisotropic`).
    pub fn d(&self, h: DVec3) -> f64 {
        let (at, ab) = (self.alpha_t, self.alpha_b);
        let a2 = at * ab;
        let f = DVec3::new(ab * self.t.dot(h), at * self.b.dot(h), a2 * self.n.dot(h).max(0.0));
        let w2 = a2 / f.length_squared().max(1e-300);
        a2 * w2 * w2 / PI
    }

    /// Height-correlated Smith visibility G2 / (4 N.L N.V) (the specification's
    /// `V_GGX_anisotropic`, Heitz 2014 eq. 99 with anisotropic Lambda).
    pub fn visibility(&self, v: DVec3, l: DVec3) -> f64 {
        let (at, ab) = (self.alpha_t, self.alpha_b);
        let (n_dot_v, n_dot_l) = (self.n.dot(v).max(1e-4), self.n.dot(l));
        let ggx_v = n_dot_l * DVec3::new(at * self.t.dot(v), ab * self.b.dot(v), n_dot_v).length();
        let ggx_l = n_dot_v * DVec3::new(at * self.t.dot(l), ab * self.b.dot(l), n_dot_l).length();
        (0.5 / (ggx_v + ggx_l).max(1e-300)).min(1.0)
    }

    /// The orthonormal frame about `n` the sampler works in: `t` made perpendicular to `n`.
    fn frame(&self) -> (DVec3, DVec3) {
        let t = (self.t - self.n * self.n.dot(self.t)).normalize_or(DVec3::X);
        (t, self.n.cross(t))
    }

    /// Lambda of direction `w` in the sampler's frame (Heitz 2014, eq. 86).
    fn lambda(&self, w: DVec3) -> f64 {
        let (t, b) = self.frame();
        let z = self.n.dot(w);
        let (x, y) = (t.dot(w) * self.alpha_t, b.dot(w) * self.alpha_b);
        let tan2 = (x * x + y * y) / (z * z).max(1e-300);
        0.5 * (-1.0 + (1.0 + tan2).sqrt())
    }

    /// D in the sampler's frame (equal to [`Self::d`] where the shading and geometric normals agree).
    fn d_frame(&self, h: DVec3) -> f64 {
        let (t, b) = self.frame();
        let (x, y, z) = (t.dot(h) / self.alpha_t, b.dot(h) / self.alpha_b, self.n.dot(h));
        if z <= 0.0 {
            return 0.0;
        }
        let k = x * x + y * y + z * z;
        1.0 / (PI * self.alpha_t * self.alpha_b * k * k)
    }

    /// A half vector drawn from the visible normals seen from `v`.
    pub fn sample(&self, v: DVec3, u: (f64, f64)) -> DVec3 {
        let (t, b) = self.frame();
        sampling::sample_ggx_vndf_frame((t, b, self.n), v, (self.alpha_t, self.alpha_b), u)
    }

    /// The density per solid angle of L of reflecting `v` about a half vector [`Self::sample`]
    /// draws: G1(V) D(H) / (4 N.V).
    pub fn pdf(&self, v: DVec3, h: DVec3) -> f64 {
        let n_dot_v = self.n.dot(v);
        if n_dot_v <= 0.0 || self.n.dot(h) <= 0.0 {
            return 0.0;
        }
        let g1 = 1.0 / (1.0 + self.lambda(v));
        g1 * self.d_frame(h) / (4.0 * n_dot_v)
    }
}
