//! The environment as the reference renderer sees it: the source's radiance itself (the
//! panorama at its full resolution, bilinear; cube faces resampled to a panorama; the sky's
//! gradient; a constant), not the baked cubes, with importance sampling of the panorama's
//! luminance (a piecewise-constant distribution over texels, Pharr, Jakob, Humphreys, PBRT 3rd
//! ed. 13.6.7 and 14.2.4, drawn through an alias table).

use std::f64::consts::PI;

use glam::{DVec3, Vec2, Vec3};

use super::sampling::luminance;
use crate::assets::environment::{EnvironmentSource, HdrImage};
use crate::error::Result;
use crate::ibl::convention;
use crate::settings::{EnvironmentLook, ProceduralSky};

/// Radiance arriving from every direction, in world space (rotation and intensity applied).
#[derive(Clone, Debug)]
pub struct Environment {
    /// Shared, so an environment with another look is a cheap copy.
    kind: std::sync::Arc<Kind>,
    /// Yaw in degrees ([`convention::rotate_yaw`]).
    rotation_deg: f32,
    /// Its cosine and sine.
    yaw: (f64, f64),
    intensity: f64,
}

#[derive(Clone, Debug)]
enum Kind {
    Uniform(DVec3),
    Sky(ProceduralSky),
    Panorama(Panorama),
}

#[derive(Clone, Debug)]
struct Panorama {
    width: usize,
    height: usize,
    rgb: Vec<[f32; 3]>,
    /// Probability of each texel (luminance x sin(theta), normalised).
    texel_pdf: Vec<f64>,
    /// Walker's alias table over the texels (Vose 1991, "A Linear Algorithm for Generating
    /// Random Numbers with a Given Distribution"): per slot, the probability of keeping it and
    /// the texel taken otherwise; a draw is one lookup.
    alias: Vec<(f64, u32)>,
}

/// One direction drawn from the environment, with its density per solid angle and radiance.
#[derive(Clone, Copy, Debug)]
pub struct EnvironmentSample {
    /// The direction drawn, world space, unit length (towards the environment).
    pub direction: DVec3,
    /// Its probability density per solid angle.
    pub pdf: f64,
    /// The linear RGB radiance arriving from that direction.
    pub radiance: DVec3,
}

impl Environment {
    /// The same radiance everywhere.
    pub fn uniform(rgb: [f32; 3]) -> Self {
        Self {
            kind: Kind::Uniform(DVec3::from(Vec3::from(rgb))).into(),
            rotation_deg: 0.0,
            yaw: (1.0, 0.0),
            intensity: 1.0,
        }
    }

    /// An equirectangular panorama ([`convention::equirect_uv`]), linear RGBA, one layer.
    pub fn panorama(image: &HdrImage) -> Self {
        let (width, height) = (image.width.max(1) as usize, image.height.max(1) as usize);
        let rgb: Vec<[f32; 3]> = if image.rgba.len() >= width * height * 4 {
            image.rgba.chunks_exact(4).take(width * height).map(|p| sanitize([p[0], p[1], p[2]])).collect()
        } else {
            vec![[0.0; 3]; width * height]
        };
        Self {
            kind: Kind::Panorama(Panorama::new(width, height, rgb)).into(),
            rotation_deg: 0.0,
            yaw: (1.0, 0.0),
            intensity: 1.0,
        }
    }

    /// Six square faces (one 6-layer image, +X -X +Y -Y +Z -Z) resampled to a panorama of 4 x 2
    /// face sizes, texel by nearest face texel.
    pub fn faces(image: &HdrImage) -> Self {
        let size = image.width.max(1);
        let (width, height) = (4 * size as usize, 2 * size as usize);
        let mut rgb = Vec::with_capacity(width * height);
        for y in 0..height {
            for x in 0..width {
                let uv = Vec2::new((x as f32 + 0.5) / width as f32, (y as f32 + 0.5) / height as f32);
                let (face, tx, ty) = convention::cube_texel(convention::equirect_direction(uv), size);
                let i = ((face as u32 * size + ty) * size + tx) as usize * 4;
                rgb.push(image.rgba.get(i..i + 3).map_or([0.0; 3], |p| sanitize([p[0], p[1], p[2]])));
            }
        }
        Self {
            kind: Kind::Panorama(Panorama::new(width, height, rgb)).into(),
            rotation_deg: 0.0,
            yaw: (1.0, 0.0),
            intensity: 1.0,
        }
    }

    /// The procedural sky's gradient (no sun disc: as in the image-based light, the directional
    /// light is the sun).
    pub fn sky(sky: ProceduralSky) -> Self {
        Self { kind: Kind::Sky(sky).into(), rotation_deg: 0.0, yaw: (1.0, 0.0), intensity: 1.0 }
    }

    /// Reads `source` on the CPU (panorama and faces decoded from their files).
    pub fn load(source: &EnvironmentSource) -> Result<Self> {
        use crate::assets::environment as files;
        Ok(match source {
            EnvironmentSource::Uniform(rgb) => Self::uniform(*rgb),
            EnvironmentSource::Sky(sky) => Self::sky(*sky),
            EnvironmentSource::Panorama(path) => {
                Self::panorama(&files::decode_hdr_image(path, &files::read_file(path)?)?)
            }
            EnvironmentSource::Faces(pattern) => {
                let paths = files::face_paths(pattern)?;
                let faces = paths
                    .iter()
                    .map(|p| files::decode_hdr_image(p, &files::read_file(p)?))
                    .collect::<Result<Vec<_>>>()?;
                Self::faces(&files::stack_faces(pattern, faces)?)
            }
        })
    }

    /// This environment with `look`'s rotation and intensity (the radiance data is shared).
    pub fn with_look(&self, look: &EnvironmentLook) -> Self {
        let mut out = self.clone();
        out.rotation_deg = if look.rotation_deg.is_finite() { look.rotation_deg } else { 0.0 };
        let (sin, cos) = (out.rotation_deg as f64).to_radians().sin_cos();
        out.yaw = (cos, sin);
        out.intensity = if look.intensity.is_finite() { look.intensity.max(0.0) as f64 } else { 0.0 };
        out
    }

    /// World direction `d` in the source's own frame (the yaw undone, as
    /// [`convention::rotate_yaw`] by minus the rotation).
    fn to_source(&self, d: DVec3) -> DVec3 {
        let (c, s) = self.yaw;
        DVec3::new(c * d.x - s * d.z, d.y, s * d.x + c * d.z)
    }

    /// The source's direction `e` in the world (as [`convention::rotate_yaw`] by the rotation).
    fn to_world(&self, e: DVec3) -> DVec3 {
        let (c, s) = self.yaw;
        DVec3::new(c * e.x + s * e.z, e.y, -s * e.x + c * e.z)
    }

    /// Radiance arriving from world direction `d` (unit).
    pub fn radiance(&self, d: DVec3) -> DVec3 {
        let e = self.to_source(d).as_vec3();
        let value = match self.kind.as_ref() {
            Kind::Uniform(rgb) => *rgb,
            Kind::Sky(sky) => {
                DVec3::from(super::sky::sky_radiance(&ProceduralSky { sun_angular_radius_deg: 0.0, ..*sky }, None, e))
            }
            Kind::Panorama(p) => p.bilinear(convention::equirect_uv(e)),
        };
        value * self.intensity
    }

    /// True for the procedural sky (whose background shows the sun disc).
    pub fn is_sky(&self) -> bool {
        matches!(self.kind.as_ref(), Kind::Sky(_))
    }

    /// The scale of the source's radiance.
    pub fn intensity(&self) -> f64 {
        self.intensity
    }

    /// True when [`Environment::sample`] follows the radiance (a panorama), not the sphere.
    pub fn importance_sampled(&self) -> bool {
        matches!(self.kind.as_ref(), Kind::Panorama(_))
    }

    /// A direction drawn in proportion to the panorama's luminance (uniform on the sphere for
    /// the constant and the sky).
    pub fn sample(&self, (u1, u2): (f64, f64)) -> EnvironmentSample {
        let (e, pdf) = match self.kind.as_ref() {
            Kind::Panorama(p) => p.sample(u1, u2),
            _ => {
                let z = 1.0 - 2.0 * u1;
                let r = (1.0 - z * z).max(0.0).sqrt();
                let phi = 2.0 * PI * u2;
                (DVec3::new(r * phi.cos(), r * phi.sin(), z), 1.0 / (4.0 * PI))
            }
        };
        let direction = self.to_world(e).normalize();
        EnvironmentSample { direction, pdf, radiance: self.radiance(direction) }
    }

    /// The density [`Environment::sample`] draws world direction `d` with.
    pub fn pdf(&self, d: DVec3) -> f64 {
        match self.kind.as_ref() {
            Kind::Panorama(p) => p.pdf(self.to_source(d)),
            _ => 1.0 / (4.0 * PI),
        }
    }
}

fn sanitize(rgb: [f32; 3]) -> [f32; 3] {
    rgb.map(|v| if v.is_finite() && v > 0.0 { v } else { 0.0 })
}

/// Vose's alias table of the distribution `pdf` (summing to 1).
fn alias_table(pdf: &[f64]) -> Vec<(f64, u32)> {
    let n = pdf.len();
    let mut table: Vec<(f64, u32)> = (0..n).map(|i| (pdf[i] * n as f64, i as u32)).collect();
    let (mut small, mut large): (Vec<usize>, Vec<usize>) = (0..n).partition(|&i| table[i].0 < 1.0);
    while let (Some(&s), Some(&l)) = (small.last(), large.last()) {
        small.pop();
        table[s].1 = l as u32;
        table[l].0 -= 1.0 - table[s].0;
        if table[l].0 < 1.0 {
            large.pop();
            small.push(l);
        }
    }
    // What is left is 1 up to rounding.
    for i in small.into_iter().chain(large) {
        table[i] = (1.0, i as u32);
    }
    table
}

impl Panorama {
    fn new(width: usize, height: usize, rgb: Vec<[f32; 3]>) -> Self {
        // Each texel's weight is the largest luminance of its 3 x 3 neighbourhood: the bilinear
        // lookup inside a dark texel beside a bright one (a sun's edge) reads part of the bright
        // one, and a density that did not cover it would turn those samples into fireflies.
        let lum: Vec<f64> = rgb.iter().map(|c| luminance(Vec3::from(*c).as_dvec3())).collect();
        let dilated = |x: usize, y: usize| {
            let mut m = 0.0f64;
            for dy in [-1i64, 0, 1] {
                let yy = (y as i64 + dy).clamp(0, height as i64 - 1) as usize;
                for dx in [-1i64, 0, 1] {
                    let xx = (x as i64 + dx).rem_euclid(width as i64) as usize;
                    m = m.max(lum[yy * width + xx]);
                }
            }
            m
        };
        // Each texel's probability: its weight times the sine of its row (the solid angle of a
        // texel) over the sum, or by solid angle alone for an all-black panorama.
        let sin = |y: usize| (PI * (y as f64 + 0.5) / height as f64).sin();
        let mut texel_pdf: Vec<f64> =
            (0..height * width).map(|i| dilated(i % width, i / width) * sin(i / width)).collect();
        let mut total: f64 = texel_pdf.iter().sum();
        if total <= 0.0 {
            texel_pdf = (0..height * width).map(|i| sin(i / width)).collect();
            total = texel_pdf.iter().sum();
        }
        for p in &mut texel_pdf {
            *p /= total;
        }
        let alias = alias_table(&texel_pdf);
        Self { width, height, rgb, texel_pdf, alias }
    }

    fn texel(&self, x: usize, y: usize) -> DVec3 {
        Vec3::from(self.rgb[y * self.width + x]).as_dvec3()
    }

    /// Bilinear lookup at panorama coordinates (u wraps, v clamps).
    fn bilinear(&self, uv: Vec2) -> DVec3 {
        let (w, h) = (self.width as f64, self.height as f64);
        let fx = uv.x as f64 * w - 0.5;
        let fy = (uv.y as f64 * h - 0.5).clamp(0.0, h - 1.0);
        let (x0, y0) = (fx.floor(), fy.floor());
        let (tx, ty) = (fx - x0, fy - y0);
        let wrap = |x: f64| (x.rem_euclid(w) as usize).min(self.width - 1);
        let (xa, xb) = (wrap(x0), wrap(x0 + 1.0));
        let (ya, yb) = (y0 as usize, (y0 as usize + 1).min(self.height - 1));
        let top = self.texel(xa, ya).lerp(self.texel(xb, ya), tx);
        let bottom = self.texel(xa, yb).lerp(self.texel(xb, yb), tx);
        top.lerp(bottom, ty)
    }

    fn sample(&self, u1: f64, u2: f64) -> (DVec3, f64) {
        // u1 picks a slot and, what is left of it, the position across the texel's rows.
        let n = self.alias.len();
        let f = u1 * n as f64;
        let slot = (f as usize).min(n - 1);
        let rest = (f - slot as f64).clamp(0.0, 1.0);
        let (keep, other) = self.alias[slot];
        let (texel, dv) = if rest < keep {
            (slot, rest / keep)
        } else {
            (other as usize, ((rest - keep) / (1.0 - keep)).clamp(0.0, 1.0))
        };
        let (x, y) = (texel % self.width, texel / self.width);
        let uv = Vec2::new(((x as f64 + u2) / self.width as f64) as f32, ((y as f64 + dv) / self.height as f64) as f32);
        let d = convention::equirect_direction(uv).as_dvec3().normalize();
        (d, self.density(x, y, uv.y as f64))
    }

    /// Density per solid angle of texel (x, y) at panorama v.
    fn density(&self, x: usize, y: usize, v: f64) -> f64 {
        let sin = (PI * v).sin();
        if sin <= 0.0 {
            return 0.0;
        }
        self.texel_pdf[y * self.width + x] * (self.width * self.height) as f64 / (2.0 * PI * PI * sin)
    }

    fn pdf(&self, e: DVec3) -> f64 {
        let uv = convention::equirect_uv(e.as_vec3());
        let x = ((uv.x as f64 * self.width as f64) as usize).min(self.width - 1);
        let y = ((uv.y as f64 * self.height as f64) as usize).min(self.height - 1);
        self.density(x, y, uv.y as f64)
    }
}
