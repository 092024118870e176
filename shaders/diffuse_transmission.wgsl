// KHR_materials_diffuse_transmission: of the dielectric's diffuse light, the fraction
// `diffuse_transmission` passes to the other side of the surface by a Lambertian BTDF, tinted by
// its colour (the specification's mix(diffuse_brdf(base), diffuse_btdf(colour), factor) under the
// Fresnel mix: leaves, paper, wax). The lights behind the surface reach the viewer through it,
// their Fresnel weight taken at the light mirrored through the surface, as the Khronos Sample
// Viewer takes it; the environment behind by its irradiance about -N. Through a volume
// (KHR_materials_volume) both are absorbed over the volume's thickness (Beer-Lambert,
// transmission.wgsl's volume_attenuation), as the Sample Viewer does. The transmission
// (KHR_materials_transmission) takes precedence: its weight takes from this as from the diffuse
// lobe (transmission_lighting). Compiled in by DIFFUSE_TRANSMISSION
// (PipelineKey::diffuse_transmission).

override DIFFUSE_TRANSMISSION: bool = false;

// The factor (texture A) and the colour (texture RGB).
fn diffuse_transmission_at(m: MaterialSamples, s: Surface) -> Surface {
    var out = s;
    out.diffuse_transmission = clamp(material.diffuse_transmission * m.diffuse_transmission, 0.0, 1.0);
    out.diffuse_transmission_color = material.diffuse_transmission_color * m.diffuse_transmission_color;
    return out;
}

// The BTDF towards a light at `l` behind the surface, times |N.L| (zero for a light in front):
// (1 - F) (1 - metallic) factor colour / pi, F at the half vector of the mirrored light.
fn diffuse_transmission_direct(s: Surface, l: vec3<f32>) -> vec3<f32> {
    let n_dot_l = -dot(s.n, l);
    if (n_dot_l <= 0.0) {
        return vec3<f32>(0.0);
    }
    let h = normalize(s.v + l + 2.0 * n_dot_l * s.n);
    var f = F_Schlick(s.reflect.f0, s.reflect.f90, clamp(dot(s.v, h), 0.0, 1.0));
    if (IRIDESCENCE) {
        f = mix(f, s.reflect.film, s.reflect.film_weight);
    }
    let weight = (1.0 - s.metallic) * s.diffuse_transmission * n_dot_l / PI;
    return (vec3<f32>(1.0) - f) * s.diffuse_transmission_color * weight * volume_attenuation(s.thickness);
}

// The environment's share, and the diffuse lobes' shrinking: the factor's share of the diffuse
// light is the environment's irradiance about -N instead, tinted by the colour, weighted as the
// diffuse lobe is by what specular scattering leaves (IndirectLight.diffuse_weight).
fn diffuse_transmission_lighting(s: Surface, lit: Lighting) -> Lighting {
    var out = lit;
    let k = s.diffuse_transmission;
    out.direct_diffuse = lit.direct_diffuse * (1.0 - k);
    out.indirect.diffuse = lit.indirect.diffuse * (1.0 - k);
    out.ibl_diffuse_transmission = vec3<f32>(0.0);
    if (ENVIRONMENT) {
        let irradiance = textureSampleLevel(irradiance_cube, environment_sampler, environment_direction(-s.n), 0.0).rgb;
        let weight = lit.indirect.diffuse_weight * s.diffuse_transmission_color * ((1.0 - s.metallic) * k * s.ao);
        out.ibl_diffuse_transmission = weight * irradiance * environment_data.ibl_scale * volume_attenuation(s.thickness);
    }
    return out;
}
