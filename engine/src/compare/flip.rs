//! LDR-FLIP (Andersson, Nilsson, Akenine-Möller, Oskarsson, Åström, Fairchild 2020, "FLIP: A
//! Difference Evaluator for Alternating Images"), written from the paper: a per-pixel perceptual
//! difference in [0, 1] between two sRGB images. The one implementation in the project: `game
//! compare`, the viewer's reference view and the golden-image and fidelity tests all use it.

/// Pixels per degree for the paper's default viewing setup: a 0.7 m wide 3840-pixel monitor seen
/// from 0.7 m.
pub const PIXELS_PER_DEGREE: f32 = 0.7 * (3840.0 / 0.7) * std::f32::consts::PI / 180.0;

const QC: f32 = 0.7;
const QF: f32 = 0.5;
const PC: f32 = 0.4;
const PT: f32 = 0.95;
/// D65 white of linear sRGB (1, 1, 1) in XYZ.
const WHITE: [f32; 3] = [0.950_456, 1.0, 1.088_754];

fn rgb_to_xyz([r, g, b]: [f32; 3]) -> [f32; 3] {
    [
        0.412_456_4 * r + 0.357_576_1 * g + 0.180_437_5 * b,
        0.212_672_9 * r + 0.715_152_2 * g + 0.072_175 * b,
        0.019_333_9 * r + 0.119_192 * g + 0.950_304_1 * b,
    ]
}

fn xyz_to_rgb([x, y, z]: [f32; 3]) -> [f32; 3] {
    [
        3.240_454_2 * x - 1.537_138_5 * y - 0.498_531_4 * z,
        -0.969_266 * x + 1.876_010_8 * y + 0.041_556 * z,
        0.055_643_4 * x - 0.204_025_9 * y + 1.057_225_2 * z,
    ]
}

fn xyz_to_ycxcz([x, y, z]: [f32; 3]) -> [f32; 3] {
    let (x, y, z) = (x / WHITE[0], y / WHITE[1], z / WHITE[2]);
    [116.0 * y - 16.0, 500.0 * (x - y), 200.0 * (y - z)]
}

fn ycxcz_to_xyz([l, cx, cz]: [f32; 3]) -> [f32; 3] {
    let y = (l + 16.0) / 116.0;
    [(cx / 500.0 + y) * WHITE[0], y * WHITE[1], (y - cz / 200.0) * WHITE[2]]
}

/// CIELAB with the D65 white, then Hunt's adjustment of the chroma by lightness.
pub(crate) fn hunt_lab(rgb: [f32; 3]) -> [f32; 3] {
    let [x, y, z] = rgb_to_xyz(rgb);
    let delta = 6.0f32 / 29.0;
    let f = |t: f32| if t > delta.powi(3) { t.cbrt() } else { t / (3.0 * delta * delta) + 4.0 / 29.0 };
    let (fx, fy, fz) = (f(x / WHITE[0]), f(y / WHITE[1]), f(z / WHITE[2]));
    let l = 116.0 * fy - 16.0;
    let (a, b) = (500.0 * (fx - fy), 200.0 * (fy - fz));
    [l, 0.01 * l * a, 0.01 * l * b]
}

pub(crate) fn hyab(p: [f32; 3], q: [f32; 3]) -> f32 {
    (p[0] - q[0]).abs() + ((p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
}

/// One separable 1D kernel applied along x then y (clamped borders).
fn separable(src: &[f32], w: usize, h: usize, kx: &[f32], ky: &[f32]) -> Vec<f32> {
    let (rx, ry) = (kx.len() / 2, ky.len() / 2);
    let mut tmp = vec![0.0; w * h];
    for y in 0..h {
        for x in 0..w {
            let mut s = 0.0;
            for (i, k) in kx.iter().enumerate() {
                let sx = (x + i).saturating_sub(rx).min(w - 1);
                s += k * src[y * w + sx];
            }
            tmp[y * w + x] = s;
        }
    }
    let mut out = vec![0.0; w * h];
    for y in 0..h {
        for x in 0..w {
            let mut s = 0.0;
            for (i, k) in ky.iter().enumerate() {
                let sy = (y + i).saturating_sub(ry).min(h - 1);
                s += k * tmp[sy * w + x];
            }
            out[y * w + x] = s;
        }
    }
    out
}

/// The contrast sensitivity filter of one YCxCz channel: a sum of (up to) two Gaussians
/// a * sqrt(pi / b) * exp(-pi² x² / b), x in degrees, normalised to unit sum.
fn csf_filter(src: &[f32], w: usize, h: usize, terms: [(f32, f32); 2], radius: usize) -> Vec<f32> {
    let deg = |i: usize| (i as f32 - radius as f32) / PIXELS_PER_DEGREE;
    let mut total = 0.0;
    let mut parts = Vec::new();
    for (a, b) in terms {
        if a == 0.0 {
            continue;
        }
        let k: Vec<f32> =
            (0..2 * radius + 1).map(|i| (-std::f32::consts::PI.powi(2) * deg(i).powi(2) / b).exp()).collect();
        let weight = a * (std::f32::consts::PI / b).sqrt();
        let sum: f32 = k.iter().sum();
        total += weight * sum * sum;
        parts.push((weight, k));
    }
    let mut out = vec![0.0; w * h];
    for (weight, k) in parts {
        let filtered = separable(src, w, h, &k, &k);
        for (o, f) in out.iter_mut().zip(filtered) {
            *o += weight * f / total;
        }
    }
    out
}

/// Per-pixel FLIP error of `test` against `reference`, both sRGB-encoded RGBA8 (alpha ignored),
/// or `None` when either buffer is not `width` x `height` x 4 bytes.
pub fn flip(reference: &[u8], test: &[u8], width: u32, height: u32) -> Option<Vec<f32>> {
    let (w, h) = (width as usize, height as usize);
    if reference.len() != w * h * 4 || test.len() != w * h * 4 || w == 0 || h == 0 {
        return None;
    }
    let to_ycxcz = |img: &[u8]| -> [Vec<f32>; 3] {
        let mut ch = [vec![0.0; w * h], vec![0.0; w * h], vec![0.0; w * h]];
        for i in 0..w * h {
            let rgb = [0, 1, 2].map(|c| crate::color::srgb_to_linear(img[i * 4 + c] as f32 / 255.0));
            let v = xyz_to_ycxcz(rgb_to_xyz(rgb));
            for c in 0..3 {
                ch[c][i] = v[c];
            }
        }
        ch
    };
    let (yr, yt) = (to_ycxcz(reference), to_ycxcz(test));

    // Colour pipeline: CSF filtering in YCxCz, Hunt-adjusted CIELAB, HyAB distance.
    let csf = [[(1.0, 0.0047), (0.0, 1e-5)], [(1.0, 0.0053), (0.0, 1e-5)], [(34.1, 0.04), (13.5, 0.025)]];
    let b_max: f32 = 0.04;
    let radius = (3.0 * (b_max / (2.0 * std::f32::consts::PI.powi(2))).sqrt() * PIXELS_PER_DEGREE).ceil() as usize;
    let filter = |ch: &[Vec<f32>; 3]| -> Vec<[f32; 3]> {
        let f: Vec<Vec<f32>> = (0..3).map(|c| csf_filter(&ch[c], w, h, csf[c], radius)).collect();
        (0..w * h)
            .map(|i| hunt_lab(xyz_to_rgb(ycxcz_to_xyz([f[0][i], f[1][i], f[2][i]])).map(|v| v.clamp(0.0, 1.0))))
            .collect()
    };
    let (lr, lt) = (filter(&yr), filter(&yt));
    let c_max = hyab(hunt_lab([0.0, 1.0, 0.0]), hunt_lab([0.0, 0.0, 1.0])).powf(QC);
    let colour: Vec<f32> = lr
        .iter()
        .zip(&lt)
        .map(|(p, q)| {
            let d = hyab(*p, *q).powf(QC);
            if d < PC * c_max {
                d * PT / (PC * c_max)
            } else {
                PT + (d - PC * c_max) / (c_max - PC * c_max) * (1.0 - PT)
            }
        })
        .collect();

    // Feature pipeline: edges and points of the achromatic channel.
    let sigma = 0.5 * 0.082 * PIXELS_PER_DEGREE;
    let r = (3.0 * sigma).ceil() as i32;
    let xs: Vec<f32> = (-r..=r).map(|x| x as f32).collect();
    let g: Vec<f32> = xs.iter().map(|x| (-x * x / (2.0 * sigma * sigma)).exp()).collect();
    let g_sum: f32 = g.iter().sum();
    let smooth: Vec<f32> = g.iter().map(|v| v / g_sum).collect();
    let edge: Vec<f32> = {
        let raw: Vec<f32> = xs.iter().zip(&g).map(|(x, g)| -x * g).collect();
        let pos: f32 = raw.iter().filter(|v| **v > 0.0).sum();
        raw.iter().map(|v| v / pos).collect()
    };
    let point: Vec<f32> = {
        let raw: Vec<f32> = xs.iter().zip(&g).map(|(x, g)| (x * x / (sigma * sigma) - 1.0) * g).collect();
        let pos: f32 = raw.iter().filter(|v| **v > 0.0).sum();
        let neg: f32 = -raw.iter().filter(|v| **v < 0.0).sum::<f32>();
        raw.iter().map(|v| if *v > 0.0 { v / pos } else { v / neg }).collect()
    };
    let features = |ch: &[Vec<f32>; 3]| -> (Vec<f32>, Vec<f32>) {
        let lum: Vec<f32> = ch[0].iter().map(|y| (y + 16.0) / 116.0).collect();
        let magnitude = |k: &[f32]| -> Vec<f32> {
            let dx = separable(&lum, w, h, k, &smooth);
            let dy = separable(&lum, w, h, &smooth, k);
            dx.iter().zip(&dy).map(|(a, b)| (a * a + b * b).sqrt()).collect()
        };
        (magnitude(&edge), magnitude(&point))
    };
    let ((er, pr), (et, pt)) = (features(&yr), features(&yt));
    Some(
        (0..w * h)
            .map(|i| {
                let f = ((er[i] - et[i]).abs().max((pr[i] - pt[i]).abs()) / std::f32::consts::SQRT_2).powf(QF);
                colour[i].powf(1.0 - f)
            })
            .collect(),
    )
}

/// Mean of a FLIP map.
pub fn mean(map: &[f32]) -> f32 {
    map.iter().sum::<f32>() / map.len().max(1) as f32
}

/// The `q`-quantile (0..=1) of a FLIP map.
pub fn percentile(map: &[f32], q: f32) -> f32 {
    if map.is_empty() {
        return 0.0;
    }
    let mut sorted = map.to_vec();
    sorted.sort_by(f32::total_cmp);
    sorted[((sorted.len() - 1) as f32 * q.clamp(0.0, 1.0)).round() as usize]
}

/// A FLIP map as an RGBA8 false-colour image: black (no difference) through red and yellow to
/// white (1, the largest).
pub fn heat_image(map: &[f32]) -> Vec<u8> {
    map.iter()
        .flat_map(|&e| {
            let e = e.clamp(0.0, 1.0);
            [
                (255.0 * (e * 3.0).min(1.0)) as u8,
                (255.0 * (e * 3.0 - 1.0).clamp(0.0, 1.0)) as u8,
                (255.0 * (e * 3.0 - 2.0).clamp(0.0, 1.0)) as u8,
                255,
            ]
        })
        .collect()
}
