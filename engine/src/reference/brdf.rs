//! Cook-Torrance with GGX, Smith visibility and Schlick Fresnel, on the CPU in f64.

use glam::DVec3;

use super::anisotropic::{AnisotropicGgx, Anisotropy};
use super::thin_film::ThinFilm;
use crate::settings::{Diffuse, Visibility};

const PI: f64 = std::f64::consts::PI;
/// Smallest perceptual roughness the shaders use (Filament's MIN_PERCEPTUAL_ROUGHNESS).
pub const MIN_ROUGHNESS: f64 = 0.045;

/// GGX normal distribution (Walter et al. 2007).
pub fn d_ggx(n_dot_h: f64, alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    let d = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
    a2 / (PI * d * d)
}

/// Height-correlated Smith visibility G2 / (4 N.L N.V) (Heitz 2014, eq. 99).
pub fn v_smith_ggx_correlated(n_dot_v: f64, n_dot_l: f64, alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    let lambda = |c: f64| 0.5 * (-1.0 + (1.0 + a2 * (1.0 - c * c) / (c * c)).sqrt());
    let g2 = 1.0 / (1.0 + lambda(n_dot_v) + lambda(n_dot_l));
    g2 / (4.0 * n_dot_v * n_dot_l)
}

/// Schlick-GGX with k = (roughness + 1)^2 / 8 (Karis 2013), as visibility G / (4 N.L N.V).
pub fn v_schlick_ggx(n_dot_v: f64, n_dot_l: f64, roughness: f64) -> f64 {
    let k = (roughness + 1.0).powi(2) / 8.0;
    let g1 = |c: f64| c / (c * (1.0 - k) + k);
    g1(n_dot_v) * g1(n_dot_l) / (4.0 * n_dot_v * n_dot_l)
}

/// Schlick Fresnel (Schlick 1994) with the angle between V and H.
pub fn f_schlick(f0: DVec3, v_dot_h: f64) -> DVec3 {
    f_schlick_f90(f0, DVec3::ONE, v_dot_h)
}

/// Schlick Fresnel towards a grazing reflectance `f90` (1 in Schlick's form; the specular weight
/// of `KHR_materials_specular` for dielectrics).
pub fn f_schlick_f90(f0: DVec3, f90: DVec3, v_dot_h: f64) -> DVec3 {
    f0 + (f90 - f0) * (1.0 - v_dot_h).powi(5)
}

/// Burley's diffuse over pi (Burley 2012, section 5.3), with Disney's perceptual roughness.
pub fn fd_burley(n_dot_v: f64, n_dot_l: f64, l_dot_h: f64, roughness: f64) -> f64 {
    let f90 = 0.5 + 2.0 * roughness * l_dot_h * l_dot_h;
    let scatter = |c: f64| 1.0 + (f90 - 1.0) * (1.0 - c).powi(5);
    scatter(n_dot_l) * scatter(n_dot_v) / PI
}

/// The BRDF for one pair of directions as named lobes and factors, as `brdf_lobes` in
/// `shaders/common/brdf.wgsl` computes them: f = diffuse + specular, diffuse = (1 - F)(1 -
/// metallic) base Fd, specular = D V F. All zero when `l` is below the surface.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Lobes {
    /// Diffuse lobe of the BRDF, (1 - F)(1 - metallic) base Fd, per steradian.
    pub diffuse: DVec3,
    /// Specular lobe of the BRDF, D V F, per steradian.
    pub specular: DVec3,
    /// D, the GGX normal distribution at the half vector.
    pub d: f64,
    /// G = V 4 N.L N.V, the masking-shadowing term itself.
    pub g: f64,
    /// F, the Schlick Fresnel reflectance at V.H.
    pub f: DVec3,
    /// N.L, the cosine of the light direction with the normal (positive unless all lobes are zero).
    pub n_dot_l: f64,
}

/// A metallic-roughness material at a point, as the BRDF reads it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BrdfMaterial {
    /// Linear RGB base colour.
    pub base_color: DVec3,
    /// Metalness in [0, 1].
    pub metallic: f64,
    /// Perceptual roughness in [0, 1] (clamped to [`MIN_ROUGHNESS`], 1 as in the shader).
    pub perceptual_roughness: f64,
    /// Strength of the dielectric's specular layer (`KHR_materials_specular`'s `specularFactor`,
    /// 1 by default): it scales the dielectric F0 and F90, and 0 leaves a Lambertian diffuse alone.
    pub specular: f64,
    /// Index of refraction of the dielectric (`KHR_materials_ior`, 1.5 by default): its F0 is
    /// ((ior - 1) / (ior + 1))^2.
    pub ior: f64,
    /// Tint of the dielectric's F0 (`KHR_materials_specular`'s colour, white by default).
    pub specular_color: DVec3,
    /// `KHR_materials_anisotropy`: the specular lobe's stretch (`None`: isotropic).
    pub anisotropy: Option<Anisotropy>,
    /// `KHR_materials_iridescence`: a thin film whose reflectance the Fresnel term mixes in
    /// (`None`: no film).
    pub thin_film: Option<ThinFilm>,
}

impl BrdfMaterial {
    /// A material with the core glTF factors and the full specular layer.
    pub fn new(base_color: DVec3, metallic: f64, perceptual_roughness: f64) -> Self {
        Self {
            base_color,
            metallic,
            perceptual_roughness,
            specular: 1.0,
            ior: 1.5,
            specular_color: DVec3::ONE,
            anisotropy: None,
            thin_film: None,
        }
    }

    /// Reflectance at normal incidence: for a dielectric min(((ior - 1) / (ior + 1))^2 x the
    /// specular colour, 1) (0.04 at ior 1.5) times the specular weight (`KHR_materials_specular`),
    /// for a metal the base colour.
    pub fn f0(&self) -> DVec3 {
        let r = (self.ior - 1.0) / (self.ior + 1.0);
        let dielectric = (self.specular_color * (r * r)).min(DVec3::ONE) * self.specular;
        dielectric.lerp(self.base_color, self.metallic)
    }

    /// Reflectance at grazing incidence: the specular weight for a dielectric, 1 for a metal.
    pub fn f90(&self) -> DVec3 {
        DVec3::splat(self.specular + (1.0 - self.specular) * self.metallic)
    }

    /// The Fresnel term at `v_dot_h`: Schlick's from [`Self::f0`] to [`Self::f90`], with the thin
    /// film's reflectance at the same angle mixed in by its factor where there is one.
    pub fn fresnel(&self, v_dot_h: f64) -> DVec3 {
        let f = f_schlick_f90(self.f0(), self.f90(), v_dot_h);
        match self.thin_film {
            Some(film) => film.mix(f, v_dot_h, self.f0()),
            None => f,
        }
    }
}

/// The BRDF's variants the lab switches between.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BrdfVariants {
    /// The specular visibility term.
    pub visibility: Visibility,
    /// The diffuse lobe.
    pub diffuse: Diffuse,
}

/// The lobes at unit vectors `n`, `v`, `l` for material `m`.
pub fn lobes(n: DVec3, v: DVec3, l: DVec3, m: BrdfMaterial, variants: BrdfVariants) -> Lobes {
    let BrdfMaterial { base_color, metallic, perceptual_roughness, .. } = m;
    let BrdfVariants { visibility, diffuse } = variants;
    let n_dot_l = n.dot(l);
    if n_dot_l <= 0.0 {
        return Lobes::default();
    }
    let n_dot_v = n.dot(v).max(1e-4);
    let h = (v + l).normalize_or_zero();
    let roughness = perceptual_roughness.clamp(MIN_ROUGHNESS, 1.0);
    let alpha = roughness * roughness;
    let v_dot_h = v.dot(h).clamp(0.0, 1.0);
    let f = m.fresnel(v_dot_h);
    let vis = match visibility {
        Visibility::SmithCorrelated => v_smith_ggx_correlated(n_dot_v, n_dot_l, alpha),
        Visibility::SchlickGgx => v_schlick_ggx(n_dot_v, n_dot_l, roughness),
    };
    let mut d = d_ggx(n.dot(h).clamp(0.0, 1.0), alpha);
    let mut vis = vis;
    // An anisotropic lobe replaces D and V with the specification's (its visibility is the
    // height-correlated Smith one whichever variant the lab selects).
    if let Some(a) = m.anisotropy.filter(|a| a.strength > 0.0) {
        let lobe = AnisotropicGgx::new(n, a, alpha);
        d = lobe.d(h);
        vis = lobe.visibility(v, l);
    }
    let fd = match diffuse {
        Diffuse::Lambert => 1.0 / PI,
        // L.H = V.H for the half vector.
        Diffuse::Burley => fd_burley(n_dot_v, n_dot_l, v_dot_h, roughness),
    };
    Lobes {
        diffuse: (DVec3::ONE - f) * (1.0 - metallic) * base_color * fd,
        specular: f * d * vis,
        d,
        g: vis * 4.0 * n_dot_l * n_dot_v,
        f,
        n_dot_l,
    }
}

/// Outgoing radiance towards `v` for a light arriving from `l` with irradiance `irradiance`
/// (measured perpendicular to the light), on a surface with normal `n` of material `m`.
pub fn cook_torrance(
    n: DVec3,
    v: DVec3,
    l: DVec3,
    m: BrdfMaterial,
    irradiance: DVec3,
    variants: BrdfVariants,
) -> DVec3 {
    let (n, v, l) = (n.normalize(), v.normalize(), l.normalize());
    let f = lobes(n, v, l, m, variants);
    (f.diffuse + f.specular) * irradiance * f.n_dot_l
}
