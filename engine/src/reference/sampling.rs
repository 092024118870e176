//! Random numbers and the sample warps of the reference renderer: a counter-based generator (so
//! every pixel sample's numbers depend only on the seed, the pixel and the sample's index, not
//! on threads or batches), cosine-weighted directions, and GGX visible normals.

use glam::DVec3;

use super::brdf::d_ggx;

const PI: f64 = std::f64::consts::PI;

/// PCG32 (O'Neill 2014, "PCG: A Family of Simple Fast Space-Efficient Statistically Good
/// Algorithms for Random Number Generation"), one stream per pixel sample.
#[derive(Clone, Debug)]
pub struct Rng {
    state: u64,
    inc: u64,
}

/// SplitMix64's finaliser (Steele, Lea, Flood 2014): a well-mixed 64-bit hash.
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Rng {
    /// The stream of sample `sample` of pixel `pixel` for `seed`.
    pub fn for_sample(seed: u64, pixel: u64, sample: u64) -> Self {
        let key = mix64(seed ^ mix64(pixel.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ mix64(sample)));
        let mut rng = Self { state: 0, inc: (mix64(key ^ 0x5851_f42d_4c95_7f2d) << 1) | 1 };
        rng.next_u32();
        rng.state = rng.state.wrapping_add(key);
        rng.next_u32();
        rng
    }

    /// The next 32 uniformly distributed bits (PCG32's XSH RR output).
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        xorshifted.rotate_right((old >> 59) as u32)
    }

    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        let hi = (self.next_u32() as u64) << 21;
        let lo = (self.next_u32() >> 11) as u64;
        (hi | lo) as f64 / (1u64 << 53) as f64
    }

    /// Two uniform numbers in [0, 1).
    pub fn next_2d(&mut self) -> (f64, f64) {
        (self.next_f64(), self.next_f64())
    }
}

/// An orthonormal basis (t, b, n) around unit `n` (Duff et al. 2017, "Building an Orthonormal
/// Basis, Revisited").
pub fn basis(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x), DVec3::new(b, sign + n.y * n.y * a, -n.y))
}

/// A cosine-distributed direction about `n` (Malley's method); its density is N.L / pi.
pub fn sample_cosine(n: DVec3, (u1, u2): (f64, f64)) -> DVec3 {
    let r = u1.sqrt();
    let phi = 2.0 * PI * u2;
    let (t, b) = basis(n);
    (t * (r * phi.cos()) + b * (r * phi.sin()) + n * (1.0 - u1).max(0.0).sqrt()).normalize()
}

/// Smith's masking G1 for GGX (Heitz 2014, eq. 34 with the GGX Lambda).
pub fn g1_smith(n_dot_v: f64, alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    let c2 = n_dot_v * n_dot_v;
    2.0 * n_dot_v / (n_dot_v + (a2 + (1.0 - a2) * c2).sqrt())
}

/// A microfacet normal drawn from GGX's distribution of visible normals for view `v` (Heitz
/// 2018, "Sampling the GGX Distribution of Visible Normals"), about `n`.
pub fn sample_ggx_vndf(n: DVec3, v: DVec3, alpha: f64, u: (f64, f64)) -> DVec3 {
    let (t, b) = basis(n);
    sample_ggx_vndf_frame((t, b, n), v, (alpha, alpha), u)
}

/// The same for an anisotropic GGX in the orthonormal frame (`t`, `b`, `n`), of alpha
/// `alpha_t` along `t` and `alpha_b` along `b`.
pub fn sample_ggx_vndf_frame(
    (t, b, n): (DVec3, DVec3, DVec3),
    v: DVec3,
    (alpha_t, alpha_b): (f64, f64),
    (u1, u2): (f64, f64),
) -> DVec3 {
    let vl = DVec3::new(v.dot(t), v.dot(b), v.dot(n));
    let vh = DVec3::new(alpha_t * vl.x, alpha_b * vl.y, vl.z).normalize();
    let lensq = vh.x * vh.x + vh.y * vh.y;
    let t1 = if lensq > 0.0 { DVec3::new(-vh.y, vh.x, 0.0) / lensq.sqrt() } else { DVec3::X };
    let t2 = vh.cross(t1);
    let r = u1.sqrt();
    let phi = 2.0 * PI * u2;
    let p1 = r * phi.cos();
    let s = 0.5 * (1.0 + vh.z);
    let p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * r * phi.sin();
    let nh = t1 * p1 + t2 * p2 + vh * (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt();
    let hl = DVec3::new(alpha_t * nh.x, alpha_b * nh.y, nh.z.max(0.0)).normalize();
    (t * hl.x + b * hl.y + n * hl.z).normalize()
}

/// The density (per solid angle of L) of reflecting `v` about a VNDF-sampled normal:
/// G1(V) D(H) / (4 N.V).
pub fn ggx_vndf_pdf(n_dot_v: f64, n_dot_h: f64, alpha: f64) -> f64 {
    if n_dot_v <= 0.0 || n_dot_h <= 0.0 {
        return 0.0;
    }
    g1_smith(n_dot_v, alpha) * d_ggx(n_dot_h, alpha) / (4.0 * n_dot_v)
}

/// Veach's power heuristic (beta 2) for one sample of each of two strategies.
pub fn power_heuristic(pdf: f64, other: f64) -> f64 {
    let (a, b) = (pdf * pdf, other * other);
    if a + b > 0.0 { a / (a + b) } else { 0.0 }
}

/// Rec. 709 luminance.
pub fn luminance(c: DVec3) -> f64 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}
