// KHR_materials_sheen: a sheen layer over the material (velvet, cloth), as the specification
// layers it: material = sheen + base x albedo scaling. The sheen's lobe is sheen colour x
// D_Charlie x V_Sheen (common/brdf.wgsl); the base keeps 1 - max(sheen colour) E_sheen of its
// light, E_sheen the sheen lobe's directional albedo (the BRDF LUT's A): for each light the
// smaller of its values at N.V and N.L, for the environment its value at N.V (the Khronos Sample
// Viewer's choices). The sheen's environment light is the split sum over the Charlie-prefiltered
// cube, read along the reflected ray at the sheen roughness's mip, times E_sheen(N.V).

// E_sheen at (cosine, sheen roughness), at most 1: at grazing angles the Charlie lobe with its
// visibility fit integrates past 1 (its V is clamped, not derived), and the base can lose no
// more than all of its light.
fn sheen_albedo(n_dot: f32, roughness: f32) -> f32 {
    let e = textureSampleLevel(brdf_lut, environment_sampler, vec2<f32>(clamp(n_dot, 0.0, 1.0), roughness), 0.0).a;
    return min(e, 1.0);
}

fn max3(c: vec3<f32>) -> f32 {
    return max(c.x, max(c.y, c.z));
}

// The sheen's colour (factor x texture RGB) and roughness (factor x texture A), its albedo
// towards the view, and what that leaves the base of the environment's light.
fn sheen_at(m: MaterialSamples, s_in: Surface) -> Surface {
    var s = s_in;
    s.sheen_color = material.sheen_color * m.sheen_color;
    s.sheen_roughness = clamp(material.sheen_roughness * m.sheen_roughness, 0.0, 1.0);
    s.sheen_albedo = sheen_albedo(dot(s.n, s.v), s.sheen_roughness);
    s.sheen_scaling = 1.0 - max3(s.sheen_color) * s.sheen_albedo;
    return s;
}

// One light's sheen: rgb = sheen colour x D x V x N.L (times the light's irradiance, the
// radiance it reflects), a = what it leaves the base of that light.
fn sheen_direct(s: Surface, l: vec3<f32>) -> vec4<f32> {
    let n_dot_l = dot(s.n, l);
    if (n_dot_l <= 0.0) {
        return vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
    let n_dot_v = max(dot(s.n, s.v), 1e-4);
    let h = normalize(s.v + l);
    let roughness = max(s.sheen_roughness, MIN_ROUGHNESS);
    let alpha = roughness * roughness;
    let lobe = s.sheen_color * (D_Charlie(dot(s.n, h), alpha) * V_Sheen(n_dot_v, n_dot_l, alpha) * n_dot_l);
    let scaling = min(s.sheen_scaling, 1.0 - max3(s.sheen_color) * sheen_albedo(n_dot_l, s.sheen_roughness));
    return vec4<f32>(lobe, scaling);
}

// The sheen under the environment, and the base's environment light scaled by what it leaves.
fn sheen_lighting(s: Surface, lit: Lighting) -> Lighting {
    var out = lit;
    out.indirect.diffuse = lit.indirect.diffuse * s.sheen_scaling;
    out.indirect.specular = lit.indirect.specular * s.sheen_scaling;
    if (TRANSMISSION) {
        out.ibl_transmission = lit.ibl_transmission * s.sheen_scaling;
    }
    if (DIFFUSE_TRANSMISSION) {
        out.ibl_diffuse_transmission = lit.ibl_diffuse_transmission * s.sheen_scaling;
    }
    out.ibl_sheen = vec3<f32>(0.0);
    if (ENVIRONMENT) {
        let r = reflect(-s.v, s.n);
        let lod = s.sheen_roughness * environment_data.specular_max_mip;
        let prefiltered = textureSampleLevel(sheen_cube, environment_sampler, environment_direction(s.n), lod).rgb;
        out.ibl_sheen = s.sheen_color * prefiltered * (s.sheen_albedo * s.ao * environment_data.ibl_scale);
    }
    return out;
}
