// Bake step 5: the split-sum BRDF LUT (Karis 2013) for height-correlated Smith GGX, indexed by
// (n.v, perceptual roughness) at texel centres. r = A (scale of F0), g = B (bias), so that the
// specular albedo is F0 A + B; b = A + B = E_ss, the single-scattering directional albedo that
// multiple-scattering compensation needs (Fdez-Aguera 2019). Half vectors come from the
// distribution of visible normals, so each sample weighs G2 / G1(v) in (0, 1]: a smooth
// integrand that a quasi-random set integrates well even at grazing n.v. a = E_sheen, the
// directional albedo of KHR_materials_sheen's Charlie lobe (D_Charlie V_Sheen, white) at sheen
// roughness y: both the split-sum scale of its image light and what its albedo scaling takes
// from the base (1 - max(sheen colour) E_sheen), integrated over cosine-distributed l.

// LutParams in engine/src/ibl/params.rs.
struct LutParams {
    // The LUT's width and height in texels.
    size: u32,
    // Samples per texel.
    samples: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: LutParams;
@group(0) @binding(1) var output: texture_storage_2d<rgba16float, write>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = params.size;
    if (id.x >= size || id.y >= size) {
        return;
    }
    let n_dot_v = (f32(id.x) + 0.5) / f32(size);
    let roughness = (f32(id.y) + 0.5) / f32(size);
    let alpha = roughness * roughness;
    let v = vec3<f32>(sqrt(1.0 - n_dot_v * n_dot_v), 0.0, n_dot_v);
    let count = max(params.samples, 1u);
    var a = 0.0;
    var b = 0.0;
    // Smith G1 of the view direction (Heitz 2014, eq. 72 with the GGX Lambda).
    let g1_v = 2.0 * n_dot_v / (n_dot_v + sqrt(alpha * alpha + (1.0 - alpha * alpha) * n_dot_v * n_dot_v));
    for (var i = 0u; i < count; i = i + 1u) {
        let h = sample_visible_ggx(v, alpha, hammersley(i, count));
        let v_dot_h = dot(v, h);
        let l = 2.0 * v_dot_h * h - v;
        let n_dot_l = l.z;
        if (n_dot_l > 0.0 && v_dot_h > 0.0) {
            // f n.l / pdf(l) with pdf(l) = G1(v) D / (4 n.v) and f = D V F: G2 / G1(v).
            let g = 4.0 * V_SmithGGXCorrelated(n_dot_v, n_dot_l, alpha) * n_dot_l * n_dot_v / g1_v;
            let fc = pow(1.0 - v_dot_h, 5.0);
            a = a + (1.0 - fc) * g;
            b = b + fc * g;
        }
    }
    a = a / f32(count);
    b = b / f32(count);
    textureStore(output, id.xy, vec4<f32>(a, b, a + b, sheen_albedo(n_dot_v, roughness, count)));
}

// E_sheen(n.v, roughness): with l cosine-distributed (pdf n.l / pi), f n.l / pdf = pi D V.
fn sheen_albedo(n_dot_v: f32, roughness: f32, count: u32) -> f32 {
    let alpha = max(roughness, MIN_ROUGHNESS) * max(roughness, MIN_ROUGHNESS);
    let v = vec3<f32>(sqrt(1.0 - n_dot_v * n_dot_v), 0.0, n_dot_v);
    var e = 0.0;
    for (var i = 0u; i < count; i = i + 1u) {
        let xi = hammersley(i, count);
        let r = sqrt(xi.y);
        let phi = 2.0 * PI * xi.x;
        let l = vec3<f32>(r * cos(phi), r * sin(phi), sqrt(max(1.0 - xi.y, 0.0)));
        if (l.z > 0.0) {
            let h = normalize(v + l);
            e = e + PI * D_Charlie(h.z, alpha) * V_Sheen(n_dot_v, l.z, alpha);
        }
    }
    return e / f32(count);
}
