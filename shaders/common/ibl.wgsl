// Image-based lighting with the split sum (Karis 2013), multiple-scattering energy compensation
// (Fdez-Aguera 2019, "A Multiple-Scattering Microfacet Model for Real-Time Image-based Lighting")
// and specular occlusion (Lagarde & de Rousiers 2014, "Moving Frostbite to PBR", eq. 48).

// The image-based light and the factors it is made of (each one a shading mode).
struct IndirectLight {
    diffuse: vec3<f32>,
    specular: vec3<f32>,
    // Prefiltered radiance along the reflected ray (times the environment's intensity).
    prefiltered: vec3<f32>,
    // Single-scattering specular albedo F0 A + B.
    split_sum: vec3<f32>,
    // Multiple-scattering energy as a fraction of single scattering: (Fss Ess + Fms Ems) / (Fss Ess) - 1.
    energy_compensation: vec3<f32>,
    specular_occlusion: f32,
    // What specular scattering leaves the diffuse lobe, 1 - Fss Ess - Fms Ems (the diffuse light
    // is diffuse colour x it x irradiance x occlusion).
    diffuse_weight: vec3<f32>,
}

fn specular_occlusion(n_dot_v: f32, ao: f32, roughness: f32) -> f32 {
    return clamp(pow(n_dot_v + ao, exp2(-16.0 * roughness - 1.0)) - 1.0 + ao, 0.0, 1.0);
}

// What indirect_light returns for black maps (the PBR variant without an environment,
// IblMaps::lights), without a lookup: no light, and the specular occlusion factor, which is the
// surface's own.
fn no_indirect_light(n: vec3<f32>, v: vec3<f32>, perceptual_roughness: f32, ao: f32) -> IndirectLight {
    var out: IndirectLight;
    out.specular_occlusion = specular_occlusion(clamp(dot(n, v), 1e-4, 1.0), ao, clamp(perceptual_roughness, 0.0, 1.0));
    return out;
}

// Radiance towards v from the environment, for a surface with normal n; `ao` is the material's
// ambient occlusion (applied to diffuse, and through specular_occlusion to specular);
// `multiscatter` adds the energy multiple scattering brings back.
fn indirect_light(n: vec3<f32>, v: vec3<f32>, base_color: vec3<f32>, metallic: f32, perceptual_roughness: f32, reflect_at: Reflectance, ao: f32, multiscatter: bool) -> IndirectLight {
    let n_dot_v = clamp(dot(n, v), 1e-4, 1.0);
    let roughness = clamp(perceptual_roughness, 0.0, 1.0);
    let r = reflect(-v, n);
    let f0 = reflect_at.f0;
    let lut = textureSampleLevel(brdf_lut, environment_sampler, vec2<f32>(n_dot_v, roughness), 0.0).rgb;
    // Single scattering: F0 A + F90 B; its F0 = F90 = 1 albedo E_ss = A + B.
    var fss_ess = f0 * lut.r + reflect_at.f90 * lut.g;
    if (IRIDESCENCE) {
        // The film's Fresnel, taken at N.V, is constant over the lobe: its albedo is film (A + B).
        fss_ess = mix(fss_ess, reflect_at.film * (lut.r + lut.g), reflect_at.film_weight);
    }
    var fms_ems = vec3<f32>(0.0);
    if (multiscatter) {
        let e_ms = 1.0 - lut.b;
        // Average Schlick Fresnel over the hemisphere: F0 + (F90 - F0) / 21.
        let f_avg = f0 + (reflect_at.f90 - f0) / 21.0;
        fms_ems = fss_ess * f_avg / (vec3<f32>(1.0) - e_ms * f_avg) * e_ms;
    }
    let irradiance = textureSampleLevel(irradiance_cube, environment_sampler, environment_direction(n), 0.0).rgb;
    let prefiltered = textureSampleLevel(specular_cube, environment_sampler, environment_direction(r), roughness * environment_data.specular_max_mip).rgb;
    let diffuse_color = base_color * (1.0 - metallic);
    // What single and multiple specular scattering leave goes to the diffuse lobe.
    var out: IndirectLight;
    out.diffuse_weight = vec3<f32>(1.0) - fss_ess - fms_ems;
    let k_d = diffuse_color * out.diffuse_weight;
    out.specular_occlusion = specular_occlusion(n_dot_v, ao, roughness);
    out.prefiltered = prefiltered * environment_data.ibl_scale;
    out.split_sum = fss_ess;
    out.energy_compensation = fms_ems / max(fss_ess, vec3<f32>(1e-6));
    out.diffuse = k_d * irradiance * ao * environment_data.ibl_scale;
    out.specular = (fss_ess * prefiltered * out.specular_occlusion + fms_ems * irradiance * ao) * environment_data.ibl_scale;
    return out;
}
