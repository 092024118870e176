//! Keyframe sampling, as glTF 2.0 defines it (§3.11 and Appendix C): STEP holds a key's value,
//! LINEAR interpolates (rotations by spherical interpolation along the shortest path), and
//! CUBICSPLINE evaluates the Hermite spline through the keys with their in and out tangents
//! scaled by the key interval (rotations normalised after).

use glam::Quat;

/// How a sampler interpolates between its keys (glTF `sampler.interpolation`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// The value of the key at or before the time.
    Step,
    /// Linear between the keys (spherical, along the shortest path, for rotations).
    #[default]
    Linear,
    /// A cubic Hermite spline: each key holds an in-tangent, a value and an out-tangent.
    CubicSpline,
}

/// One glTF animation sampler: key times and their values.
#[derive(Clone, Debug, PartialEq)]
pub struct Sampler {
    /// Key times in seconds, strictly increasing (checked when read).
    pub input: Vec<f32>,
    /// `width` values per key (three times that for [`Interpolation::CubicSpline`]: in-tangent,
    /// value, out-tangent).
    pub output: Vec<f32>,
    /// How it interpolates.
    pub interpolation: Interpolation,
    /// Components per value: 3 (translation, scale, colours), 4 (rotation, RGBA), 1 (scalars), or
    /// the number of morph targets (weights).
    pub width: usize,
}

impl Sampler {
    /// Values per key in `output` (three for cubic splines).
    pub fn stride(&self) -> usize {
        match self.interpolation {
            Interpolation::CubicSpline => self.width * 3,
            _ => self.width,
        }
    }

    /// Checks what sampling relies on: keys, increasing finite times, `width` (or 3 × `width`)
    /// values per key. The message names the first problem.
    pub fn check(&self) -> Result<(), String> {
        if self.input.is_empty() {
            return Err("the sampler has no keys".into());
        }
        if let Some(i) = self.input.iter().position(|t| !t.is_finite()) {
            return Err(format!("key {i}'s time is not finite"));
        }
        if let Some(i) = self.input.windows(2).position(|w| w[1] <= w[0]) {
            return Err(format!(
                "key times are not increasing (key {} at {} after {})",
                i + 1,
                self.input[i + 1],
                self.input[i]
            ));
        }
        if self.width == 0 {
            return Err("the sampler's values have no components".into());
        }
        let expected = self.input.len() * self.stride();
        if self.output.len() != expected {
            return Err(format!(
                "{} output values for {} keys, where {} are needed ({} per key)",
                self.output.len(),
                self.input.len(),
                expected,
                self.stride()
            ));
        }
        Ok(())
    }

    /// The last key's time.
    pub fn end(&self) -> f32 {
        self.input.last().copied().unwrap_or(0.0)
    }

    /// Writes the value at time `t` into `out` (`width` components): the first key's value
    /// before it, the last key's after it. `rotation` marks a unit quaternion (x, y, z, w),
    /// interpolated on the sphere and normalised. Allocates nothing; a sampler that fails
    /// [`Self::check`] writes nothing.
    pub fn sample(&self, t: f32, rotation: bool, out: &mut [f32]) {
        let w = self.width;
        if out.len() < w || self.output.len() != self.input.len() * self.stride() || self.input.is_empty() {
            return;
        }
        let out = &mut out[..w];
        let cubic = self.interpolation == Interpolation::CubicSpline;
        // The value of key k (the middle third of a cubic key).
        let value = |k: usize| {
            let start = if cubic { k * 3 * w + w } else { k * w };
            &self.output[start..start + w]
        };
        let next = self.input.partition_point(|&key| key <= t);
        if next == 0 || next == self.input.len() || !t.is_finite() {
            let k = if next == 0 || t.is_nan() { 0 } else { self.input.len() - 1 };
            out.copy_from_slice(value(k));
            if rotation {
                normalise(out);
            }
            return;
        }
        let (k0, k1) = (next - 1, next);
        let (t0, t1) = (self.input[k0], self.input[k1]);
        let dt = t1 - t0;
        let s = ((t - t0) / dt).clamp(0.0, 1.0);
        match self.interpolation {
            Interpolation::Step => out.copy_from_slice(value(k0)),
            Interpolation::Linear if rotation && w == 4 => {
                let q = slerp(quat(value(k0)), quat(value(k1)), s);
                out.copy_from_slice(&q.to_array());
            }
            Interpolation::Linear => {
                for ((o, a), b) in out.iter_mut().zip(value(k0)).zip(value(k1)) {
                    *o = a + (b - a) * s;
                }
            }
            Interpolation::CubicSpline => {
                // glTF Appendix C: p(s) = (2s³ - 3s² + 1) v0 + (s³ - 2s² + s) dt b0
                //                        + (-2s³ + 3s²) v1 + (s³ - s²) dt a1,
                // with b0 the first key's out-tangent and a1 the second key's in-tangent.
                let (s2, s3) = (s * s, s * s * s);
                let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
                let h10 = (s3 - 2.0 * s2 + s) * dt;
                let h01 = -2.0 * s3 + 3.0 * s2;
                let h11 = (s3 - s2) * dt;
                let key0 = &self.output[k0 * 3 * w..(k0 + 1) * 3 * w];
                let key1 = &self.output[k1 * 3 * w..(k1 + 1) * 3 * w];
                for (c, o) in out.iter_mut().enumerate() {
                    let (v0, b0) = (key0[w + c], key0[2 * w + c]);
                    let (a1, v1) = (key1[c], key1[w + c]);
                    *o = h00 * v0 + h10 * b0 + h01 * v1 + h11 * a1;
                }
            }
        }
        if rotation {
            normalise(out);
        }
    }
}

fn quat(v: &[f32]) -> Quat {
    Quat::from_xyzw(v[0], v[1], v[2], v[3])
}

/// Spherical interpolation along the shortest arc (glTF Appendix C: the second key is negated
/// when the two are more than 90° apart as 4-vectors, i.e. more than 180° apart as rotations),
/// falling back to a normalised lerp for nearly equal keys.
pub fn slerp(a: Quat, b: Quat, s: f32) -> Quat {
    let mut cos = a.dot(b);
    let b = if cos < 0.0 {
        cos = -cos;
        -b
    } else {
        b
    };
    if cos > 0.9995 {
        return (a + (b - a) * s).normalize();
    }
    let angle = cos.clamp(-1.0, 1.0).acos();
    let sin = angle.sin();
    let (wa, wb) = (((1.0 - s) * angle).sin() / sin, (s * angle).sin() / sin);
    (a * wa + b * wb).normalize()
}

/// Normalises a quaternion in place (left as it is when its length is zero or not finite).
fn normalise(q: &mut [f32]) {
    if q.len() != 4 {
        return;
    }
    let length = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if length.is_finite() && length > 1e-12 {
        q.iter_mut().for_each(|c| *c /= length);
    }
}
