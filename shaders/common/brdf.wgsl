// Cook-Torrance microfacet BRDF terms, named after their papers (as in Filament's brdf.fs).
// alpha = roughness^2 throughout ("perceptual" roughness is what materials store).

const PI: f32 = 3.14159265358979;
// Filament's MIN_PERCEPTUAL_ROUGHNESS: keeps alpha^2 representable and the highlight finite.
const MIN_ROUGHNESS: f32 = 0.045;

// Visibility term selection (ShadingSwitches.visibility).
const VISIBILITY_SMITH: u32 = 0u;
const VISIBILITY_SCHLICK: u32 = 1u;

// Diffuse lobe selection (ShadingSwitches.diffuse).
const DIFFUSE_LAMBERT: u32 = 0u;
const DIFFUSE_BURLEY: u32 = 1u;

// GGX / Trowbridge-Reitz normal distribution (Walter et al. 2007, "Microfacet Models for Refraction").
fn D_GGX(n_dot_h: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let f = (n_dot_h * a2 - n_dot_h) * n_dot_h + 1.0;
    return a2 / (PI * f * f);
}

// Height-correlated Smith visibility V = G2 / (4 N.L N.V) (Heitz 2014, "Understanding the Masking-Shadowing Function").
fn V_SmithGGXCorrelated(n_dot_v: f32, n_dot_l: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let lambda_v = n_dot_l * sqrt((n_dot_v - a2 * n_dot_v) * n_dot_v + a2);
    let lambda_l = n_dot_v * sqrt((n_dot_l - a2 * n_dot_l) * n_dot_l + a2);
    return 0.5 / max(lambda_v + lambda_l, 1e-7);
}

// Separable Schlick-GGX geometry with k = (roughness + 1)^2 / 8 for analytic lights
// (Karis 2013, "Real Shading in Unreal Engine 4"), returned as visibility G / (4 N.L N.V).
fn V_SchlickGGX(n_dot_v: f32, n_dot_l: f32, roughness: f32) -> f32 {
    let k = (roughness + 1.0) * (roughness + 1.0) / 8.0;
    let g_v = n_dot_v / (n_dot_v * (1.0 - k) + k);
    let g_l = n_dot_l / (n_dot_l * (1.0 - k) + k);
    return g_v * g_l / max(4.0 * n_dot_v * n_dot_l, 1e-7);
}

// KHR_materials_sheen's Charlie distribution (Estevez and Kulla 2017, "Production Friendly
// Microfacet Sheen BRDF"), alpha = sheen roughness^2: (2 + 1/alpha) sin(theta_h)^(1/alpha) / 2pi.
fn D_Charlie(n_dot_h: f32, alpha: f32) -> f32 {
    let inv_alpha = 1.0 / alpha;
    let sin2_h = max(1.0 - n_dot_h * n_dot_h, 0.0);
    return (2.0 + inv_alpha) * pow(sin2_h, 0.5 * inv_alpha) / (2.0 * PI);
}

// The fit of the Charlie lobe's Lambda (Estevez and Kulla 2017, table 1, interpolated in
// (1 - alpha)^2), as the sheen specification writes it.
fn sheen_lambda_fit(x: f32, alpha: f32) -> f32 {
    let t = (1.0 - alpha) * (1.0 - alpha);
    let a = mix(21.5473, 25.3245, t);
    let b = mix(3.82987, 3.32435, t);
    let c = mix(0.19823, 0.16801, t);
    let d = mix(-1.97760, -1.27393, t);
    let e = mix(-4.32054, -4.85967, t);
    return a / (1.0 + b * pow(x, c)) + d * x + e;
}

fn sheen_lambda(cos_theta: f32, alpha: f32) -> f32 {
    if (abs(cos_theta) < 0.5) {
        return exp(sheen_lambda_fit(cos_theta, alpha));
    }
    return exp(2.0 * sheen_lambda_fit(0.5, alpha) - sheen_lambda_fit(1.0 - cos_theta, alpha));
}

// The sheen's visibility, 1 / ((1 + Lambda(v) + Lambda(l)) 4 N.V N.L), at most 1.
fn V_Sheen(n_dot_v: f32, n_dot_l: f32, alpha: f32) -> f32 {
    let g = 1.0 + sheen_lambda(n_dot_v, alpha) + sheen_lambda(n_dot_l, alpha);
    return clamp(1.0 / (g * 4.0 * n_dot_v * n_dot_l), 0.0, 1.0);
}

// Schlick's Fresnel approximation (Schlick 1994), evaluated with V.H, towards a grazing
// reflectance f90 (1 in Schlick's form; KHR_materials_specular's strength for a dielectric).
fn F_Schlick(f0: vec3<f32>, f90: vec3<f32>, v_dot_h: f32) -> vec3<f32> {
    let f = pow(1.0 - v_dot_h, 5.0);
    return f0 + (f90 - f0) * f;
}

// KHR_materials_iridescence: the PBR variant whose Fresnel mixes in a thin film's
// (iridescence.wgsl); the bake shaders that share this file never set it.
override IRIDESCENCE: bool = false;

// The core material's reflectance at normal and at grazing incidence: a dielectric's F0 is
// ((ior - 1) / (ior + 1))^2 tinted by KHR_materials_specular's colour (at most 1), and its F0
// and F90 are scaled by the specular strength; a metal's are its base colour and 1. With
// IRIDESCENCE, every Fresnel term becomes mix(F, film, film_weight): the film's reflectance at
// N.V and the iridescence factor (0 elsewhere).
struct Reflectance {
    f0: vec3<f32>,
    f90: vec3<f32>,
    film: vec3<f32>,
    film_weight: f32,
}

fn reflectance(base_color: vec3<f32>, metallic: f32, ior: f32, specular: f32, specular_color: vec3<f32>) -> Reflectance {
    let r = (ior - 1.0) / (ior + 1.0);
    let dielectric = min(vec3<f32>(r * r) * specular_color, vec3<f32>(1.0)) * specular;
    var out: Reflectance;
    out.f0 = mix(dielectric, base_color, metallic);
    out.f90 = mix(vec3<f32>(specular), vec3<f32>(1.0), metallic);
    return out;
}

// Lambertian diffuse (Lambert 1760): albedo / pi.
fn Fd_Lambert() -> f32 {
    return 1.0 / PI;
}

// Burley's diffuse (Burley 2012, "Physically-Based Shading at Disney", eq. in 5.3), with the
// perceptual roughness as Disney's code uses it: f90 = 0.5 + 2 roughness (L.H)^2.
fn Fd_Burley(n_dot_v: f32, n_dot_l: f32, l_dot_h: f32, roughness: f32) -> f32 {
    let f90 = 0.5 + 2.0 * roughness * l_dot_h * l_dot_h;
    let light_scatter = 1.0 + (f90 - 1.0) * pow(1.0 - n_dot_l, 5.0);
    let view_scatter = 1.0 + (f90 - 1.0) * pow(1.0 - n_dot_v, 5.0);
    return light_scatter * view_scatter / PI;
}

// Visibility term selected by ShadingSwitches.visibility.
fn visibility(n_dot_v: f32, n_dot_l: f32, roughness: f32, alpha: f32, variant: u32) -> f32 {
    if (variant == VISIBILITY_SCHLICK) {
        return V_SchlickGGX(n_dot_v, n_dot_l, roughness);
    }
    return V_SmithGGXCorrelated(n_dot_v, n_dot_l, alpha);
}

// The BRDF for one light direction, as named lobes and factors (so each can be shown alone):
// f = diffuse + specular, diffuse = (1 - F)(1 - metallic) base Fd, specular = D V F.
struct BrdfLobes {
    diffuse: vec3<f32>,
    specular: vec3<f32>,
    d: f32,
    // G = V 4 N.L N.V, the masking-shadowing term itself.
    g: f32,
    f: vec3<f32>,
    // Zero (and every lobe zero) when the light is behind the surface.
    n_dot_l: f32,
}

// `visibility_variant` is VISIBILITY_*, `diffuse_variant` DIFFUSE_*.
fn brdf_lobes(
    n: vec3<f32>, v: vec3<f32>, l: vec3<f32>,
    base_color: vec3<f32>, metallic: f32, perceptual_roughness: f32, refl: Reflectance,
    visibility_variant: u32, diffuse_variant: u32,
) -> BrdfLobes {
    var lobes: BrdfLobes;
    let n_dot_l = dot(n, l);
    if (n_dot_l <= 0.0) {
        return lobes;
    }
    let h = normalize(v + l);
    let n_dot_v = max(dot(n, v), 1e-4);
    let n_dot_h = clamp(dot(n, h), 0.0, 1.0);
    let v_dot_h = clamp(dot(v, h), 0.0, 1.0);
    let roughness = clamp(perceptual_roughness, MIN_ROUGHNESS, 1.0);
    let alpha = roughness * roughness;
    lobes.f = F_Schlick(refl.f0, refl.f90, v_dot_h);
    if (IRIDESCENCE) {
        lobes.f = mix(lobes.f, refl.film, refl.film_weight);
    }
    lobes.d = D_GGX(n_dot_h, alpha);
    let vis = visibility(n_dot_v, n_dot_l, roughness, alpha, visibility_variant);
    lobes.g = vis * 4.0 * n_dot_l * n_dot_v;
    lobes.specular = lobes.d * vis * lobes.f;
    var fd = Fd_Lambert();
    if (diffuse_variant == DIFFUSE_BURLEY) {
        // L.H = V.H for the half vector.
        fd = Fd_Burley(n_dot_v, n_dot_l, v_dot_h, roughness);
    }
    lobes.diffuse = (vec3<f32>(1.0) - lobes.f) * (1.0 - metallic) * base_color * fd;
    lobes.n_dot_l = n_dot_l;
    return lobes;
}
