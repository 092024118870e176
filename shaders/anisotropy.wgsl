// KHR_materials_anisotropy in the PBR pass: the specular lobe's GGX stretched along a direction
// in the tangent plane, its alpha there mix(alpha, 1, strength^2) and alpha across it, for the
// lights exactly as the specification's implementation (anisotropic D, height-correlated
// anisotropic Smith V), and for the environment by taps of the prefiltered map along the
// stretch (anisotropic_prefiltered) under the split sum's albedo of the stretched lobe
// (anisotropic_indirect). Compiled in only where ANISOTROPY is set (pbr.wgsl).

// The anisotropy direction and strength at this pixel: the texture's RG (x 2 - 1) rotated by
// the material's rotation, or the rotation alone without a texture; its B times the strength.
fn anisotropy_at(m: MaterialSamples, base: Surface) -> Surface {
    var s = base;
    let rotation = vec2<f32>(cos(material.anisotropy_rotation), sin(material.anisotropy_rotation));
    var direction = rotation;
    if ((TEXTURES & TEXTURE_ANISOTROPY) != 0u) {
        let d = m.anisotropy.xy * 2.0 - 1.0;
        let r = mat2x2<f32>(rotation.x, rotation.y, -rotation.y, rotation.x);
        direction = r * select(vec2<f32>(1.0, 0.0), normalize(d), dot(d, d) > 1e-12);
    }
    s.anisotropy = clamp(material.anisotropy_strength * m.anisotropy.z, 0.0, 1.0);
    let roughness = clamp(s.roughness, MIN_ROUGHNESS, 1.0);
    let alpha = roughness * roughness;
    s.anisotropic_alpha = vec2<f32>(mix(alpha, 1.0, s.anisotropy * s.anisotropy), alpha);
    let t = mat3x3<f32>(s.tbn.t, s.tbn.b, s.tbn.n) * vec3<f32>(direction, 0.0);
    s.anisotropic_t = normalize(t);
    s.anisotropic_b = normalize(cross(s.geometric_normal, s.anisotropic_t));
    return s;
}

// D of the anisotropic GGX (Burley 2012 with alpha_t, alpha_b).
fn D_GGX_anisotropic(n_dot_h: f32, t_dot_h: f32, b_dot_h: f32, at: f32, ab: f32) -> f32 {
    let a2 = at * ab;
    let f = vec3<f32>(ab * t_dot_h, at * b_dot_h, a2 * n_dot_h);
    let w2 = a2 / dot(f, f);
    return a2 * w2 * w2 / PI;
}

// Height-correlated Smith visibility of the anisotropic GGX (Heitz 2014), G2 / (4 N.L N.V).
fn V_GGX_anisotropic(n_dot_l: f32, n_dot_v: f32, t_dot_v: f32, b_dot_v: f32, t_dot_l: f32, b_dot_l: f32, at: f32, ab: f32) -> f32 {
    let ggx_v = n_dot_l * length(vec3<f32>(at * t_dot_v, ab * b_dot_v, n_dot_v));
    let ggx_l = n_dot_v * length(vec3<f32>(at * t_dot_l, ab * b_dot_l, n_dot_l));
    return clamp(0.5 / max(ggx_v + ggx_l, 1e-7), 0.0, 1.0);
}

// The core lobes towards l with the specular lobe made anisotropic (D, G and the specular
// replaced; F and the diffuse are the isotropic lobes').
fn anisotropic_lobes(isotropic: BrdfLobes, s: Surface, l: vec3<f32>) -> BrdfLobes {
    var lobes = isotropic;
    if (lobes.n_dot_l <= 0.0) {
        return lobes;
    }
    let h = normalize(s.v + l);
    let n_dot_v = max(dot(s.n, s.v), 1e-4);
    let at = s.anisotropic_alpha.x;
    let ab = s.anisotropic_alpha.y;
    let t = s.anisotropic_t;
    let b = s.anisotropic_b;
    lobes.d = D_GGX_anisotropic(clamp(dot(s.n, h), 0.0, 1.0), dot(t, h), dot(b, h), at, ab);
    let vis = V_GGX_anisotropic(lobes.n_dot_l, n_dot_v, dot(t, s.v), dot(b, s.v), dot(t, l), dot(b, l), at, ab);
    lobes.g = vis * 4.0 * lobes.n_dot_l * n_dot_v;
    lobes.specular = lobes.d * vis * lobes.f;
    return lobes;
}

// The environment's specular light through the stretched lobe: the prefiltered map, read at the
// roughness across the stretch (alpha_b blurs every way), along ANISOTROPIC_TAPS reflections
// about normals leaning along the stretch direction by the quantiles of GGX's slope
// distribution along one axis (a Student t of 2 degrees of freedom), scaled by the width the
// stretch adds, sqrt(alpha_t^2 - alpha_b^2) (widths add in quadrature); each tap weighted by
// what the lobe carries through its normal (drawn by D (n.m): G2 (v.m) / (n.m), the height-
// correlated anisotropic Smith G2), the taps below the horizon left out. A reflection of a small
// bright source becomes a streak, as the true lobe makes it; one lookup at the isotropic
// roughness (the Sample Viewer's bent normal) keeps a spot.
const ANISOTROPIC_TAPS: u32 = 16u;

fn anisotropic_prefiltered(s: Surface) -> vec3<f32> {
    let at = s.anisotropic_alpha.x;
    let ab = s.anisotropic_alpha.y;
    let extra = sqrt(max(at * at - ab * ab, 0.0));
    let lod = clamp(s.roughness, 0.0, 1.0) * environment_data.specular_max_mip;
    let n_dot_v = max(dot(s.n, s.v), 1e-4);
    let t = s.anisotropic_t;
    let b = s.anisotropic_b;
    var sum = vec3<f32>(0.0);
    var weight = 0.0;
    for (var k = 0u; k < ANISOTROPIC_TAPS; k = k + 1u) {
        let q = 2.0 * (f32(k) + 0.5) / f32(ANISOTROPIC_TAPS) - 1.0;
        let slope = q * inverseSqrt(max(1.0 - q * q, 1e-6));
        let m = normalize(s.n + t * (extra * slope));
        let r = reflect(-s.v, m);
        let n_dot_l = dot(r, s.n);
        if (n_dot_l > 0.0) {
            // A normal drawn by D (n.m) carries G2 F (v.m) / (n.v n.m) of the lobe's light.
            let vis = V_GGX_anisotropic(n_dot_l, n_dot_v, dot(t, s.v), dot(b, s.v), dot(t, r), dot(b, r), at, ab);
            let w = vis * n_dot_l * max(dot(s.v, m), 0.0) / max(dot(s.n, m), 1e-4);
            sum = sum + textureSampleLevel(specular_cube, environment_sampler, environment_direction(r), lod).rgb * w;
            weight = weight + w;
        }
    }
    if (weight <= 0.0) {
        return textureSampleLevel(specular_cube, environment_sampler, environment_direction(reflect(-s.v, s.n)), lod).rgb;
    }
    return sum / weight;
}

// The environment's light through the stretched lobe: its prefiltered radiance, under the split
// sum's single-scattering albedo F0 A + F90 B of the isotropic lobe with its mean squared slope,
// alpha = sqrt((alpha_t^2 + alpha_b^2) / 2) (a stretched lobe loses more to masking and
// shadowing than its narrow side's: measured against the reference's anisotropic GGX,
// docs/fidelity.md); the occlusion, the multiple scattering and the diffuse lobe as the
// isotropic lobe's.
fn anisotropic_indirect(ind: IndirectLight, s: Surface) -> IndirectLight {
    var out = ind;
    let prefiltered = anisotropic_prefiltered(s) * environment_data.ibl_scale;
    let at = s.anisotropic_alpha.x;
    let ab = s.anisotropic_alpha.y;
    let r_eff = sqrt(sqrt(0.5 * (at * at + ab * ab)));
    let n_dot_v = clamp(dot(s.n, s.v), 1e-4, 1.0);
    let lut = textureSampleLevel(brdf_lut, environment_sampler, vec2<f32>(n_dot_v, r_eff), 0.0).rg;
    var split_sum = s.reflect.f0 * lut.r + s.reflect.f90 * lut.g;
    if (IRIDESCENCE) {
        split_sum = mix(split_sum, s.reflect.film * (lut.r + lut.g), s.reflect.film_weight);
    }
    // What multiple scattering adds, as the isotropic lobe's.
    let multiple = ind.specular - ind.split_sum * ind.prefiltered * ind.specular_occlusion;
    out.specular = split_sum * prefiltered * ind.specular_occlusion + multiple;
    out.split_sum = split_sum;
    out.prefiltered = prefiltered;
    return out;
}
