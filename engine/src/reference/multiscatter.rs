//! Multiple scattering between microfacets, the energy single-scattering GGX loses at high
//! roughness: Kulla and Conty's lobe (2017, "Revisiting Physically Based Shading at Imageworks",
//! section "Energy compensation"),
//!
//! f_ms(v, l) = F_ms (1 - E(N.V)) (1 - E(N.L)) / (pi (1 - E_avg)),
//! F_ms = F_avg^2 E_avg / (1 - F_avg (1 - E_avg)),  F_avg = F0 + (F90 - F0) / 21 (Schlick's),
//!
//! where E(mu) is the specular lobe's directional albedo with F = 1 and E_avg = 2 int E(mu) mu dmu.
//! E is tabulated here by integrating this crate's own single-scattering lobe ([`super::brdf`]),
//! not read from the raster path's LUT, so that a white metal (F = 1) reflects exactly all the
//! light it receives. The raster path's counterpart is its energy compensation
//! (`settings.environment.multiscatter`).

use std::sync::OnceLock;

use glam::DVec3;
use rayon::prelude::*;

use super::brdf::{self, BrdfMaterial, BrdfVariants, MIN_ROUGHNESS};
use super::sampling;
use crate::settings::{Diffuse, Visibility};

/// Nodes of the table along N.V and along perceptual roughness.
const MU_NODES: usize = 32;
const ROUGHNESS_NODES: usize = 32;
/// Stratified visible-normal samples per node (a square number).
const SAMPLES_PER_SIDE: usize = 32;

/// E(mu, roughness) on a grid, and E_avg(roughness), for one visibility term.
pub struct AlbedoTable {
    e: Vec<f64>,
    e_avg: Vec<f64>,
}

fn mu_of(i: usize) -> f64 {
    (i as f64 / (MU_NODES - 1) as f64).max(1e-3)
}

fn roughness_of(j: usize) -> f64 {
    MIN_ROUGHNESS + (1.0 - MIN_ROUGHNESS) * j as f64 / (ROUGHNESS_NODES - 1) as f64
}

/// A linear interpolation position: the lower node and the weight of the upper one.
fn locate(x: f64, nodes: usize) -> (usize, f64) {
    let f = (x.clamp(0.0, 1.0) * (nodes - 1) as f64).min((nodes - 1) as f64 - 1e-9);
    let i = f.floor() as usize;
    (i, f - i as f64)
}

impl AlbedoTable {
    /// The table of `visibility`, computed once per process (about 1 M lobe evaluations).
    pub fn of(visibility: Visibility) -> &'static AlbedoTable {
        static SMITH: OnceLock<AlbedoTable> = OnceLock::new();
        static SCHLICK: OnceLock<AlbedoTable> = OnceLock::new();
        match visibility {
            Visibility::SmithCorrelated => SMITH.get_or_init(|| Self::build(visibility)),
            Visibility::SchlickGgx => SCHLICK.get_or_init(|| Self::build(visibility)),
        }
    }

    fn build(visibility: Visibility) -> Self {
        let n = DVec3::Z;
        let white = BrdfMaterial::new(DVec3::ONE, 1.0, 1.0);
        let variants = BrdfVariants { visibility, diffuse: Diffuse::Lambert };
        // One roughness per task, on all cores.
        let e: Vec<f64> = (0..ROUGHNESS_NODES)
            .into_par_iter()
            .flat_map_iter(|j| {
                let roughness = roughness_of(j);
                let alpha = roughness * roughness;
                let m = BrdfMaterial { perceptual_roughness: roughness, ..white };
                (0..MU_NODES).map(move |i| {
                    let mu = mu_of(i);
                    let v = DVec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
                    let mut sum = 0.0;
                    for a in 0..SAMPLES_PER_SIDE {
                        for b in 0..SAMPLES_PER_SIDE {
                            let side = SAMPLES_PER_SIDE as f64;
                            let u = ((a as f64 + 0.5) / side, (b as f64 + 0.5) / side);
                            let h = sampling::sample_ggx_vndf(n, v, alpha, u);
                            let l = (2.0 * v.dot(h) * h - v).normalize_or_zero();
                            let pdf = sampling::ggx_vndf_pdf(n.dot(v), n.dot(h), alpha);
                            let f = brdf::lobes(n, v, l, m, variants);
                            if pdf > 0.0 && f.n_dot_l > 0.0 {
                                sum += f.specular.x * f.n_dot_l / pdf;
                            }
                        }
                    }
                    (sum / (SAMPLES_PER_SIDE * SAMPLES_PER_SIDE) as f64).min(1.0)
                })
            })
            .collect();
        let mut table = Self { e, e_avg: vec![0.0; ROUGHNESS_NODES] };
        // E_avg = 2 int_0^1 E(mu) mu dmu over the same interpolant `albedo` reads, so that the
        // lobe's own integral closes the energy balance.
        let steps = 4096;
        for j in 0..ROUGHNESS_NODES {
            let roughness = roughness_of(j);
            let mut sum = 0.0;
            for k in 0..steps {
                let mu = (k as f64 + 0.5) / steps as f64;
                sum += table.albedo(mu, roughness) * mu;
            }
            table.e_avg[j] = 2.0 * sum / steps as f64;
        }
        table
    }

    /// E(mu) at perceptual roughness `roughness`: the single-scattering specular albedo with F = 1.
    pub fn albedo(&self, mu: f64, roughness: f64) -> f64 {
        let (j, tj) = locate((roughness - MIN_ROUGHNESS) / (1.0 - MIN_ROUGHNESS), ROUGHNESS_NODES);
        let (i, ti) = locate(mu, MU_NODES);
        let at = |i: usize, j: usize| self.e[j * MU_NODES + i];
        let lower = at(i, j) + (at(i + 1, j) - at(i, j)) * ti;
        let upper = at(i, j + 1) + (at(i + 1, j + 1) - at(i, j + 1)) * ti;
        lower + (upper - lower) * tj
    }

    /// E_avg at perceptual roughness `roughness`.
    pub fn average(&self, roughness: f64) -> f64 {
        let (j, t) = locate((roughness - MIN_ROUGHNESS) / (1.0 - MIN_ROUGHNESS), ROUGHNESS_NODES);
        self.e_avg[j] + (self.e_avg[j + 1] - self.e_avg[j]) * t
    }
}

/// The multiple-scattering lobe at one shading point (its view direction fixed).
#[derive(Clone, Copy, Debug)]
pub struct MultiscatterLobe {
    /// F_ms (1 - E(N.V)) / (pi (1 - E_avg)): what multiplies 1 - E(N.L).
    scale: DVec3,
    roughness: f64,
    table: &'static AlbedoTable,
}

impl std::fmt::Debug for AlbedoTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AlbedoTable").finish_non_exhaustive()
    }
}

impl MultiscatterLobe {
    /// The lobe of `m` seen at N.V = `n_dot_v`, or `None` where it carries nothing.
    pub fn new(m: &BrdfMaterial, visibility: Visibility, n_dot_v: f64) -> Option<Self> {
        let table = AlbedoTable::of(visibility);
        let roughness = m.perceptual_roughness.clamp(MIN_ROUGHNESS, 1.0);
        let e_avg = table.average(roughness);
        let e_v = table.albedo(n_dot_v, roughness);
        if 1.0 - e_avg < 1e-6 || 1.0 - e_v <= 0.0 {
            return None;
        }
        let f_avg = m.f0() + (m.f90() - m.f0()) / 21.0;
        let f_ms = f_avg * f_avg * e_avg / (DVec3::ONE - f_avg * (1.0 - e_avg));
        let scale = f_ms * ((1.0 - e_v) / (std::f64::consts::PI * (1.0 - e_avg)));
        (scale.max_element() > 0.0).then_some(Self { scale, roughness, table })
    }

    /// f_ms towards a direction with N.L = `n_dot_l` (zero below the surface).
    pub fn eval(&self, n_dot_l: f64) -> DVec3 {
        if n_dot_l <= 0.0 {
            return DVec3::ZERO;
        }
        self.scale * (1.0 - self.table.albedo(n_dot_l, self.roughness))
    }

    /// The lobe's directional albedo at this view: F_ms (1 - E(N.V)) (its integral over N.L).
    pub fn albedo(&self) -> DVec3 {
        self.scale * (std::f64::consts::PI * (1.0 - self.table.average(self.roughness)))
    }
}
