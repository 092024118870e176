// KHR_materials_transmission and KHR_materials_volume (and KHR_materials_dispersion): of the
// light the dielectric's specular layer does not reflect, the fraction `transmission` passes
// through instead of scattering diffusely (the specification's
// mix(diffuse_brdf, specular_btdf * baseColor, transmission) under the Fresnel mix).
// - Thin-walled (thickness 0): no refraction on the whole; the BTDF is the specular lobe
//   mirrored through the surface (KHR_materials_transmission, "Transmission BTDF": H_T =
//   normalize(V + L - 2 (N.L) N)), and the environment's light through it is the opaque scene
//   straight behind the pixel.
// - A volume: the view ray refracts into it (index `ior`) and leaves `thickness` further on
//   (the thickness in the mesh's units, scaled by the instance), where the opaque scene is read;
//   absorbed on the way by Beer-Lambert's law, attenuation_color^(distance /
//   attenuation_distance) (KHR_materials_volume). With dispersion each channel refracts by its
//   own index (KHR_materials_dispersion: a spread of (ior - 1) / V_d over F to C, V_d = 20 /
//   dispersion).
// The opaque scene behind is the frame's copy (scene_behind, group 3: render/passes/
// transmission.rs), blurred by reading a mip as rough as the surface, as the Khronos Sample
// Viewer does (its roughness scaled by the index for a volume: applyIorToRoughness). Compiled in
// by TRANSMISSION (PipelineKey::transmission).

override TRANSMISSION: bool = false;

// The material's transmission factor, from the factor and the texel (R).
fn transmission_at(m: MaterialSamples, s: Surface) -> Surface {
    var out = s;
    out.transmission = clamp(material.transmission * m.transmission, 0.0, 1.0);
    return out;
}

// The volume's thickness in world units (0: thin-walled), from the factor, the texel (G) and the
// instance's scale: what the transmission refracts through and both transmissions are absorbed
// over.
fn volume_thickness(m: MaterialSamples, scale: f32) -> f32 {
    return max(material.thickness * m.thickness, 0.0) * scale;
}

// What the volume leaves of light that travels `distance` through it (1 without absorption).
fn volume_attenuation(distance: f32) -> vec3<f32> {
    if (material.attenuation_distance <= 0.0 || distance <= 0.0) {
        return vec3<f32>(1.0);
    }
    return pow(max(material.attenuation_color, vec3<f32>(1e-6)), vec3<f32>(distance / material.attenuation_distance));
}

// The specular BTDF towards a light at `l` behind the surface, times |N.L|, tinted by the base
// colour and by what the Fresnel term leaves, weighted by the transmission (zero for a light in
// front): the specular lobe at the mirrored direction l - 2 (N.L) N.
fn transmission_direct(s: Surface, l: vec3<f32>, visibility_variant: u32) -> vec3<f32> {
    let n_dot_l = -dot(s.n, l);
    if (n_dot_l <= 0.0) {
        return vec3<f32>(0.0);
    }
    let mirrored = l + 2.0 * n_dot_l * s.n;
    let h = normalize(s.v + mirrored);
    let n_dot_v = max(dot(s.n, s.v), 1e-4);
    let roughness = clamp(s.roughness, MIN_ROUGHNESS, 1.0);
    let alpha = roughness * roughness;
    var f = F_Schlick(s.reflect.f0, s.reflect.f90, clamp(dot(s.v, h), 0.0, 1.0));
    if (IRIDESCENCE) {
        f = mix(f, s.reflect.film, s.reflect.film_weight);
    }
    let d = D_GGX(clamp(dot(s.n, h), 0.0, 1.0), alpha);
    let vis = visibility(n_dot_v, n_dot_l, roughness, alpha, visibility_variant);
    let weight = s.transmission * (1.0 - s.metallic);
    return (vec3<f32>(1.0) - f) * s.base_color.rgb * (d * vis * n_dot_l * weight) * volume_attenuation(s.thickness);
}

// Where the view ray through this pixel leaves the volume for an index `ior`, in the scene copy's
// texture coordinates (the pixel itself when thin-walled), and how far it went inside.
struct Exit {
    uv: vec2<f32>,
    distance: f32,
}

fn exit_at(s: Surface, ior: f32) -> Exit {
    var out: Exit;
    var exit = s.position;
    if (s.thickness > 0.0) {
        exit = exit + normalize(refract(-s.v, s.n, 1.0 / max(ior, 1.0))) * s.thickness;
        out.distance = s.thickness;
    }
    out.uv = frame_position_uv(exit);
    return out;
}

// A world position's texture coordinates in the frame (and in the scene copy).
fn frame_position_uv(p: vec3<f32>) -> vec2<f32> {
    let clip = frame_data.view_proj * vec4<f32>(p, 1.0);
    let ndc = clip.xy / max(clip.w, 1e-6);
    return vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
}

// The opaque scene behind the surface, through it: at the exit of the refracted ray (per channel
// with dispersion), blurred by the roughness, absorbed in the volume.
fn transmitted_scene(s: Surface) -> vec3<f32> {
    // The Sample Viewer's applyIorToRoughness for a volume; the thin wall's lobe is the
    // specular one's (KHR_materials_transmission), as wide as its roughness.
    var roughness = s.roughness;
    if (s.thickness > 0.0) {
        roughness = roughness * clamp(material.ior * 2.0 - 2.0, 0.0, 1.0);
    }
    if (material.dispersion > 0.0 && s.thickness > 0.0) {
        let spread = (material.ior - 1.0) * 0.025 * material.dispersion;
        let r = exit_at(s, material.ior - spread);
        let g = exit_at(s, material.ior);
        let b = exit_at(s, material.ior + spread);
        let light = vec3<f32>(scene_behind(r.uv, roughness).r, scene_behind(g.uv, roughness).g, scene_behind(b.uv, roughness).b);
        return light * volume_attenuation(g.distance);
    }
    let exit = exit_at(s, material.ior);
    return scene_behind(exit.uv, roughness) * volume_attenuation(exit.distance);
}

// The environment's share (the light from the scene copy) and the diffuse lobes' shrinking:
// the transmitted part of the base takes the place of as much of the diffuse. What passes is
// the BTDF's single-scattering albedo, as the reference's microfacet interfaces have it: the
// mirrored specular lobe's, E_ss - (F0 A + F90 B) (E_ss = A + B from the split-sum LUT). A
// volume's exit interface takes nothing more: what its single scattering loses, the light's
// bounces inside the volume mostly return (measured against the reference: docs/fidelity.md).
fn transmission_lighting(s: Surface, lit: Lighting) -> Lighting {
    var out = lit;
    let t = s.transmission;
    let n_dot_v = clamp(dot(s.n, s.v), 1e-4, 1.0);
    let lut = textureSampleLevel(brdf_lut, environment_sampler, vec2<f32>(n_dot_v, s.roughness), 0.0).rg;
    let e_ss = lut.r + lut.g;
    var passes = vec3<f32>(e_ss) - (s.reflect.f0 * lut.r + s.reflect.f90 * lut.g);
    if (IRIDESCENCE) {
        passes = mix(passes, vec3<f32>(e_ss) - s.reflect.film * e_ss, s.reflect.film_weight);
    }
    let weight = t * (1.0 - s.metallic);
    out.ibl_transmission = max(passes, vec3<f32>(0.0)) * s.base_color.rgb * transmitted_scene(s) * weight;
    out.direct_diffuse = lit.direct_diffuse * (1.0 - t);
    out.indirect.diffuse = lit.indirect.diffuse * (1.0 - t);
    // The transmission takes precedence over a diffuse transmission, which is part of the
    // diffuse (KHR_materials_diffuse_transmission, "Combining").
    if (DIFFUSE_TRANSMISSION) {
        out.direct_diffuse_transmission = lit.direct_diffuse_transmission * (1.0 - t);
        out.ibl_diffuse_transmission = lit.ibl_diffuse_transmission * (1.0 - t);
    }
    return out;
}
