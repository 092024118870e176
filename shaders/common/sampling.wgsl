// Quasi-random sampling of the GGX lobe (shared by the specular prefilter and the BRDF LUT).

// Van der Corput radical inverse in base 2 (Hammersley point set; Dammertz, "Hammersley Points on the Hemisphere").
fn hammersley(i: u32, count: u32) -> vec2<f32> {
    return vec2<f32>(f32(i) / f32(count), f32(reverseBits(i)) * 2.3283064365386963e-10);
}

// Half vector sampled in tangent space (z = normal) with pdf D(h) (n.h) for GGX of width alpha
// (Walter et al. 2007, eq. 35-36).
fn importance_sample_ggx(xi: vec2<f32>, alpha: f32) -> vec3<f32> {
    let a2 = alpha * alpha;
    let phi = 2.0 * 3.14159265358979 * xi.x;
    let cos_theta = sqrt((1.0 - xi.y) / (1.0 + (a2 - 1.0) * xi.y));
    let sin_theta = sqrt(max(1.0 - cos_theta * cos_theta, 0.0));
    return vec3<f32>(sin_theta * cos(phi), sin_theta * sin(phi), cos_theta);
}

// An orthonormal basis (tangent, bitangent, n) around unit vector n (Frisvad 2012, revised by
// Duff et al. 2017, "Building an Orthonormal Basis, Revisited").
fn basis_around(n: vec3<f32>) -> mat3x3<f32> {
    let sign = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    let t = vec3<f32>(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    let bt = vec3<f32>(b, sign + n.y * n.y * a, -n.y);
    return mat3x3<f32>(t, bt, n);
}

// Half vector sampled from the GGX distribution of normals visible from v (tangent space,
// z = normal), pdf G1(v) max(v.h, 0) D(h) / v.z (Heitz 2018, "Sampling the GGX Distribution of
// Visible Normals", listing 1).
fn sample_visible_ggx(v: vec3<f32>, alpha: f32, xi: vec2<f32>) -> vec3<f32> {
    let vh = normalize(vec3<f32>(alpha * v.x, alpha * v.y, v.z));
    let len2 = vh.x * vh.x + vh.y * vh.y;
    var t1 = vec3<f32>(1.0, 0.0, 0.0);
    if (len2 > 0.0) {
        t1 = vec3<f32>(-vh.y, vh.x, 0.0) * inverseSqrt(len2);
    }
    let t2 = cross(vh, t1);
    let r = sqrt(xi.x);
    let phi = 2.0 * 3.14159265358979 * xi.y;
    let p1 = r * cos(phi);
    let s = 0.5 * (1.0 + vh.z);
    let p2 = (1.0 - s) * sqrt(max(1.0 - p1 * p1, 0.0)) + s * r * sin(phi);
    let nh = p1 * t1 + p2 * t2 + sqrt(max(1.0 - p1 * p1 - p2 * p2, 0.0)) * vh;
    return normalize(vec3<f32>(alpha * nh.x, alpha * nh.y, max(nh.z, 0.0)));
}
