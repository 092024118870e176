// KHR_materials_clearcoat in the PBR pass: a clear dielectric coat (index 1.5) layered over the
// whole material as its specification layers it (mix(material, coat BRDF, factor x Fresnel),
// emission under the coat), compiled in only where CLEARCOAT is set (pbr.wgsl). Its inputs
// (coat_at, from surface_at), its lobe for one light (clearcoat_direct, from evaluate_lights)
// and under the environment (clearcoat_indirect), and the layering (coat_lighting).

// KHR_materials_clearcoat: the coat's Fresnel weight in the specification's fresnel_coat, its
// factor x Schlick at index 1.5 (F0 0.04) with N_c.V (not V.H, so that the mix conserves
// energy): the coated material is mix(material, coat BRDF, this), its emission x (1 - this).
fn clearcoat_fresnel(n_c: vec3<f32>, v: vec3<f32>, factor: f32) -> f32 {
    return factor * (0.04 + 0.96 * pow(1.0 - clamp(abs(dot(n_c, v)), 0.0, 1.0), 5.0));
}

// The coat's BRDF towards one light times N_c.L: GGX D V with the coat's normal and roughness
// (the specification's specular_brdf; no Fresnel, which the mix carries).
fn clearcoat_direct(n_c: vec3<f32>, v: vec3<f32>, l: vec3<f32>, perceptual_roughness: f32, visibility_variant: u32) -> f32 {
    let n_dot_l = dot(n_c, l);
    if (n_dot_l <= 0.0) {
        return 0.0;
    }
    let h = normalize(v + l);
    let n_dot_v = max(dot(n_c, v), 1e-4);
    let roughness = clamp(perceptual_roughness, MIN_ROUGHNESS, 1.0);
    let alpha = roughness * roughness;
    let d = D_GGX(clamp(dot(n_c, h), 0.0, 1.0), alpha);
    return d * visibility(n_dot_v, n_dot_l, roughness, alpha, visibility_variant) * n_dot_l;
}

// KHR_materials_clearcoat's layer under the environment: the specification's coat BRDF (GGX
// D V, no Fresnel: the layering mix carries it) by the split sum, its albedo at F0 = F90 = 1
// being A + B, along the coat's reflected ray at its roughness; with the specular occlusion of
// the coat's own N.V and roughness. Not yet weighted by the coat's Fresnel mix.
fn clearcoat_indirect(n_c: vec3<f32>, v: vec3<f32>, perceptual_roughness: f32, ao: f32) -> vec3<f32> {
    let n_dot_v = clamp(dot(n_c, v), 1e-4, 1.0);
    let roughness = clamp(perceptual_roughness, 0.0, 1.0);
    let lut = textureSampleLevel(brdf_lut, environment_sampler, vec2<f32>(n_dot_v, roughness), 0.0).rgb;
    let r = reflect(-v, n_c);
    let prefiltered = textureSampleLevel(specular_cube, environment_sampler, environment_direction(r), roughness * environment_data.specular_max_mip).rgb;
    return prefiltered * (lut.r + lut.g) * specular_occlusion(n_dot_v, ao, roughness) * environment_data.ibl_scale;
}

// KHR_materials_clearcoat's inputs: without a coat normal texture the coat has the geometry's
// normal, not the base's normal map (the specification).
fn coat_at(m: MaterialSamples, base: Surface) -> Surface {
    var s = base;
    s.clearcoat = clamp(material.clearcoat * m.clearcoat, 0.0, 1.0);
    s.clearcoat_roughness = clamp(material.clearcoat_roughness * m.clearcoat_roughness, 0.0, 1.0);
    s.clearcoat_normal = s.geometric_normal;
    if ((TEXTURES & TEXTURE_CLEARCOAT_NORMAL) != 0u && s.tbn.has_frame) {
        let scale = material.clearcoat_normal_scale;
        let mapped = mat3x3<f32>(s.tbn.t, s.tbn.b, s.tbn.n) * vec3<f32>(m.clearcoat_normal.xy * scale, m.clearcoat_normal.z);
        if (dot(mapped, mapped) > 1e-12) {
            s.clearcoat_normal = normalize(mapped);
        }
    }
    s.clearcoat_fresnel = clearcoat_fresnel(s.clearcoat_normal, s.v, s.clearcoat);
    return s;
}

// KHR_materials_clearcoat's layering: mix(material, coat, factor x Fresnel) for reflected
// light, emission x (1 - factor x Fresnel) (the coat lies over it).
fn coat_lighting(s: Surface, lit: Lighting) -> Lighting {
    var out = lit;
    let under = 1.0 - s.clearcoat_fresnel;
    out.direct_diffuse = lit.direct_diffuse * under;
    out.direct_specular = lit.direct_specular * under;
    out.indirect.diffuse = lit.indirect.diffuse * under;
    out.indirect.specular = lit.indirect.specular * under;
    out.emitted = lit.emitted * under;
    if (SHEEN) {
        out.direct_sheen = lit.direct_sheen * under;
        out.ibl_sheen = lit.ibl_sheen * under;
    }
    if (TRANSMISSION) {
        out.direct_transmission = lit.direct_transmission * under;
        out.ibl_transmission = lit.ibl_transmission * under;
    }
    if (DIFFUSE_TRANSMISSION) {
        out.direct_diffuse_transmission = lit.direct_diffuse_transmission * under;
        out.ibl_diffuse_transmission = lit.ibl_diffuse_transmission * under;
    }
    out.direct_clearcoat = lit.direct_clearcoat * s.clearcoat_fresnel;
    out.ibl_clearcoat = vec3<f32>(0.0);
    if (ENVIRONMENT) {
        out.ibl_clearcoat = clearcoat_indirect(s.clearcoat_normal, s.v, s.clearcoat_roughness, s.ao) * s.clearcoat_fresnel;
    }
    return out;
}
