//! `KHR_materials_sheen` as its specification defines it: a sheen layer over the material,
//! f = f_sheen + f_base × s(v, l), f_sheen = sheen colour × D_Charlie × V_Sheen (Estevez and
//! Kulla 2017, "Production Friendly Microfacet Sheen BRDF"), and the albedo scaling s(v, l) =
//! min(1 − max(sheen colour) E(N·V), 1 − max(sheen colour) E(N·L)), E the sheen lobe's
//! directional albedo. Here E is that integral itself, computed on first use by quadrature over
//! the hemisphere (a table of 33 × 33 nodes, read bilinearly: within 2e-3 of the integral), not
//! the raster path's LUT; and the scaling is the specification's min of both directions for
//! every direction, lights and environment alike (the raster path takes the view's alone for the
//! environment).

use std::f64::consts::PI;
use std::sync::OnceLock;

use glam::DVec3;

use super::brdf::MIN_ROUGHNESS;

/// The Charlie distribution at `n_dot_h` for alpha = sheen roughness².
pub fn d_charlie(n_dot_h: f64, alpha: f64) -> f64 {
    let inv = 1.0 / alpha;
    let sin2 = (1.0 - n_dot_h * n_dot_h).max(0.0);
    (2.0 + inv) * sin2.powf(0.5 * inv) / (2.0 * PI)
}

/// Estevez and Kulla's fit of the Charlie lobe's Lambda (their table 1, interpolated in
/// (1 − alpha)²), as the specification writes it.
fn lambda_fit(x: f64, alpha: f64) -> f64 {
    let t = (1.0 - alpha) * (1.0 - alpha);
    let mix = |a: f64, b: f64| a + (b - a) * t;
    let (a, b, c) = (mix(21.5473, 25.3245), mix(3.82987, 3.32435), mix(0.19823, 0.16801));
    let (d, e) = (mix(-1.97760, -1.27393), mix(-4.32054, -4.85967));
    a / (1.0 + b * x.powf(c)) + d * x + e
}

fn lambda(cos: f64, alpha: f64) -> f64 {
    if cos.abs() < 0.5 {
        lambda_fit(cos, alpha).exp()
    } else {
        (2.0 * lambda_fit(0.5, alpha) - lambda_fit(1.0 - cos, alpha)).exp()
    }
}

/// The sheen's visibility 1 / ((1 + Λ(v) + Λ(l)) 4 N·V N·L), at most 1.
pub fn v_sheen(n_dot_v: f64, n_dot_l: f64, alpha: f64) -> f64 {
    let g = 1.0 + lambda(n_dot_v, alpha) + lambda(n_dot_l, alpha);
    (1.0 / (g * 4.0 * n_dot_v * n_dot_l)).clamp(0.0, 1.0)
}

/// Alpha of a sheen roughness (the core's smallest roughness at least).
pub fn alpha(roughness: f64) -> f64 {
    roughness.clamp(MIN_ROUGHNESS, 1.0).powi(2)
}

/// Nodes of the albedo table along N·V and along roughness.
const NODES: usize = 33;

/// E at node (i, j): N·V = i / 32 (at least 1e-3), roughness j / 32; the integral of
/// D V N·L over the hemisphere by the midpoint rule in (cos θ_l, φ), φ over [0, π] doubled (the
/// lobe is symmetric about the plane of N and V).
fn node(i: usize, j: usize) -> f64 {
    let n_dot_v = (i as f64 / (NODES - 1) as f64).max(1e-3);
    let a = alpha(j as f64 / (NODES - 1) as f64);
    let v = DVec3::new((1.0 - n_dot_v * n_dot_v).sqrt(), 0.0, n_dot_v);
    let (steps_cos, steps_phi) = (96, 48);
    let mut sum = 0.0;
    for p in 0..steps_cos {
        let cos = (p as f64 + 0.5) / steps_cos as f64;
        let sin = (1.0 - cos * cos).sqrt();
        for q in 0..steps_phi {
            let phi = PI * (q as f64 + 0.5) / steps_phi as f64;
            let l = DVec3::new(sin * phi.cos(), sin * phi.sin(), cos);
            let h = (v + l).normalize();
            sum += d_charlie(h.z, a) * v_sheen(n_dot_v, cos, a) * cos;
        }
    }
    // d omega = d(cos) d(phi); phi over [0, pi], doubled.
    2.0 * sum * (1.0 / steps_cos as f64) * (PI / steps_phi as f64)
}

fn table() -> &'static [f64] {
    static TABLE: OnceLock<Vec<f64>> = OnceLock::new();
    TABLE.get_or_init(|| {
        use rayon::prelude::*;
        (0..NODES * NODES).into_par_iter().map(|k| node(k % NODES, k / NODES)).collect()
    })
}

/// E(N·V, roughness): the sheen lobe's directional albedo (white), from the table bilinearly.
pub fn albedo(n_dot_v: f64, roughness: f64) -> f64 {
    let t = table();
    let x = n_dot_v.clamp(0.0, 1.0) * (NODES - 1) as f64;
    let y = roughness.clamp(0.0, 1.0) * (NODES - 1) as f64;
    let (i, j) = ((x as usize).min(NODES - 2), (y as usize).min(NODES - 2));
    let (fx, fy) = (x - i as f64, y - j as f64);
    let at = |i: usize, j: usize| t[j * NODES + i];
    let lower = at(i, j) * (1.0 - fx) + at(i + 1, j) * fx;
    let upper = at(i, j + 1) * (1.0 - fx) + at(i + 1, j + 1) * fx;
    lower * (1.0 - fy) + upper * fy
}

/// A sheen at a surface point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sheen {
    /// Linear colour (black: no sheen).
    pub color: DVec3,
    /// Perceptual roughness.
    pub roughness: f64,
}

impl Sheen {
    /// No sheen.
    pub const NONE: Self = Self { color: DVec3::ZERO, roughness: 0.0 };

    /// Whether there is a sheen.
    pub fn is_some(&self) -> bool {
        self.color.max_element() > 0.0
    }

    /// The lobe's f N·L towards `l` for light leaving towards `v` about normal `n`.
    pub fn value(&self, n: DVec3, v: DVec3, l: DVec3) -> DVec3 {
        let (n_dot_v, n_dot_l) = (n.dot(v), n.dot(l));
        if n_dot_v <= 0.0 || n_dot_l <= 0.0 {
            return DVec3::ZERO;
        }
        let a = alpha(self.roughness);
        let h = (v + l).normalize_or_zero();
        self.color * (d_charlie(n.dot(h).clamp(0.0, 1.0), a) * v_sheen(n_dot_v.max(1e-4), n_dot_l, a) * n_dot_l)
    }

    /// What the sheen leaves the layer under it towards direction `cos` (|N·D|): 1 − max(colour)
    /// E(cos, roughness), with E at most 1 (at grazing angles the lobe with its visibility fit
    /// integrates past 1, and the layer under it can lose no more than all of its light).
    pub fn leaves(&self, cos: f64) -> f64 {
        1.0 - self.color.max_element().min(1.0) * albedo(cos.abs(), self.roughness).min(1.0)
    }
}
