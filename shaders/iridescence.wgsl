// KHR_materials_iridescence: a thin dielectric film on the surface, whose interference tints the
// Fresnel term. The film's reflectance is the specification's (its appendix, after Belcour and
// Barla 2017, "A Practical Extension to Microfacet Theory for the Modeling of Varying
// Iridescence"): the Airy series of the film between air and the base, its first three terms,
// each integrated against the CIE XYZ matching functions in closed form (Gaussian fits), then
// taken to linear sRGB. As the Khronos Sample Viewer does, the raster path evaluates it once per
// pixel, at N.V, and the material's F becomes mix(F, film, factor) for every light and for the
// environment; the reference renderer evaluates it at each microfacet's V.H.

// CIE XYZ to linear sRGB (Rec. 709 primaries, D65), columns.
const XYZ_TO_REC709 = mat3x3<f32>(
    vec3<f32>(3.2404542, -0.9692660, 0.0556434),
    vec3<f32>(-1.5371385, 1.8760108, -0.2040259),
    vec3<f32>(-0.4985314, 0.0415560, 1.0572252),
);

// The XYZ sensitivity's Fourier transform at optical path difference `opd` (nm) and phase
// `shift`, as linear sRGB: the spectral integral of one interference term.
fn iridescence_sensitivity(opd: f32, shift: vec3<f32>) -> vec3<f32> {
    let phase = 2.0 * PI * opd * 1.0e-9;
    let val = vec3<f32>(5.4856e-13, 4.4201e-13, 5.2481e-13);
    let pos = vec3<f32>(1.6810e+06, 1.7953e+06, 2.2084e+06);
    let spread = vec3<f32>(4.3278e+09, 9.3046e+09, 6.6121e+09);
    var xyz = val * sqrt(2.0 * PI * spread) * cos(pos * phase + shift) * exp(-(phase * phase) * spread);
    xyz.x = xyz.x + 9.7470e-14 * sqrt(2.0 * PI * 4.5282e+09) * cos(2.2399e+06 * phase + shift.x) * exp(-4.5282e+09 * phase * phase);
    return XYZ_TO_REC709 * (xyz / 1.0685e-7);
}

// Schlick's F0 of the interface from index `incident` into `transmitted`.
fn ior_to_f0(transmitted: vec3<f32>, incident: f32) -> vec3<f32> {
    let r = (transmitted - vec3<f32>(incident)) / (transmitted + vec3<f32>(incident));
    return r * r;
}

// The film's reflectance seen from air at cos_theta1 (the angle with the microfacet), for a film
// of index `film_ior` and `thickness` nm over a base of reflectance `base_f0`.
fn iridescence_fresnel(film_ior_in: f32, cos_theta1: f32, thickness: f32, base_f0: vec3<f32>) -> vec3<f32> {
    // The film's index goes to the air's as it thins to nothing.
    let film_ior = mix(1.0, film_ior_in, smoothstep(0.0, 0.03, thickness));
    let sin2_theta2 = (1.0 / (film_ior * film_ior)) * (1.0 - cos_theta1 * cos_theta1);
    let cos2_theta2 = 1.0 - sin2_theta2;
    if (cos2_theta2 < 0.0) {
        // Total internal reflection.
        return vec3<f32>(1.0);
    }
    let cos_theta2 = sqrt(cos2_theta2);
    // Air to film.
    let r12 = F_Schlick(ior_to_f0(vec3<f32>(film_ior), 1.0), vec3<f32>(1.0), cos_theta1).x;
    let t121 = 1.0 - r12;
    let phi12 = select(0.0, PI, film_ior < 1.0);
    let phi21 = PI - phi12;
    // Film to base (the base's index from its F0, below 1 so that it stays finite).
    let sqrt_f0 = sqrt(clamp(base_f0, vec3<f32>(0.0), vec3<f32>(0.9999)));
    let base_ior = (vec3<f32>(1.0) + sqrt_f0) / (vec3<f32>(1.0) - sqrt_f0);
    let r23 = F_Schlick(ior_to_f0(base_ior, film_ior), vec3<f32>(1.0), cos_theta2);
    let phi23 = select(vec3<f32>(0.0), vec3<f32>(PI), base_ior < vec3<f32>(film_ior));
    let opd = 2.0 * film_ior * thickness * cos_theta2;
    let phi = vec3<f32>(phi21) + phi23;
    let r123 = clamp(r12 * r23, vec3<f32>(1e-5), vec3<f32>(0.9999));
    let rs = t121 * t121 * r23 / (vec3<f32>(1.0) - r123);
    // The DC term, then two pairs of interference terms.
    var reflectance = r12 + rs;
    var cm = rs - t121;
    for (var m = 1; m <= 2; m = m + 1) {
        cm = cm * sqrt(r123);
        reflectance = reflectance + cm * 2.0 * iridescence_sensitivity(f32(m) * opd, f32(m) * phi);
    }
    // Colours out of the sRGB gamut come back negative.
    return max(reflectance, vec3<f32>(0.0));
}

// The film's factor and thickness at this pixel, and its reflectance at N.V in the surface's
// Reflectance, which every lobe's Fresnel then mixes with (brdf_lobes, indirect_light).
fn iridescence_at(m: MaterialSamples, s_in: Surface) -> Surface {
    var s = s_in;
    s.iridescence = clamp(material.iridescence * m.iridescence, 0.0, 1.0);
    s.iridescence_thickness = material.iridescence_thickness_max;
    if ((TEXTURES & TEXTURE_IRIDESCENCE_THICKNESS) != 0u) {
        s.iridescence_thickness = mix(material.iridescence_thickness_min, material.iridescence_thickness_max, m.iridescence_thickness);
    }
    let n_dot_v = clamp(dot(s.n, s.v), 1e-4, 1.0);
    s.reflect.film = iridescence_fresnel(material.iridescence_ior, n_dot_v, s.iridescence_thickness, s.reflect.f0);
    // No film where it has no thickness.
    s.reflect.film_weight = select(s.iridescence, 0.0, s.iridescence_thickness <= 0.0);
    return s;
}
