//! What a bake makes: cube sizes, mip count, sample counts, the LUT, the firefly clamp; the
//! roughness of each specular mip and its importance-sample table.

use crate::error::{EngineError, Result};

/// Largest face of the sheen cube ([`IblSettings::sheen_size`]).
pub const SHEEN_MAX_SIZE: u32 = 32;
/// Directions per texel of the sheen cube ([`IblSettings::sheen_samples`]).
pub const SHEEN_SAMPLES: u32 = 384;
/// Lowest sheen roughness the sheen cube's lobes are made at ([`IblSettings::sheen_samples`]).
pub const SHEEN_MIN_PREFILTER_ROUGHNESS: f32 = 0.1;

/// Sizes and sample counts of a bake. Sizes are powers of two.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IblSettings {
    /// Face size of the specular cube's mip 0 (and of the source cube).
    pub specular_size: u32,
    /// Mips of the specular cube; mip m holds roughness m / (mips − 1).
    pub specular_mips: u32,
    /// GGX samples per texel of specular mip 1 (filtered importance sampling keeps low counts
    /// smooth); coarser mips, which have fewer texels to evaluate, take up to twice as many.
    pub specular_samples: u32,
    /// Face size of the irradiance cube.
    pub irradiance_size: u32,
    /// Face size of the source mip the irradiance quadrature integrates over.
    pub irradiance_source_size: u32,
    /// Side of the BRDF LUT.
    pub lut_size: u32,
    /// GGX samples per LUT texel.
    pub lut_samples: u32,
    /// Largest channel value kept from the source (suppresses fireflies from tiny, very bright
    /// suns); 0 keeps everything.
    pub clamp: f32,
}

impl Default for IblSettings {
    fn default() -> Self {
        Self {
            specular_size: 256,
            specular_mips: 5,
            specular_samples: 640,
            irradiance_size: 16,
            irradiance_source_size: 16,
            lut_size: 128,
            lut_samples: 1024,
            clamp: 0.0,
        }
    }
}

pub(super) fn invalid(message: String) -> EngineError {
    EngineError::InvalidSettings(message)
}

impl IblSettings {
    /// Checks that sizes are powers of two in range and counts are usable.
    pub fn validate(&self) -> Result<()> {
        let pow2 = |name: &str, v: u32, max: u32| {
            if v.is_power_of_two() && v <= max {
                Ok(())
            } else {
                Err(invalid(format!("{name} {v} must be a power of two in 1..={max}")))
            }
        };
        pow2("specular size", self.specular_size, 4096)?;
        pow2("irradiance size", self.irradiance_size, 256)?;
        pow2("irradiance source size", self.irradiance_source_size, 64)?;
        pow2("LUT size", self.lut_size, 1024)?;
        if self.irradiance_source_size > self.specular_size {
            return Err(invalid(format!(
                "irradiance source size {} is larger than the specular size {}",
                self.irradiance_source_size, self.specular_size
            )));
        }
        let max_mips = self.specular_size.ilog2() + 1;
        if !(2..=max_mips).contains(&self.specular_mips) {
            return Err(invalid(format!(
                "specular mips {} must be in 2..={max_mips} for size {}",
                self.specular_mips, self.specular_size
            )));
        }
        for (name, v) in [("specular samples", self.specular_samples), ("LUT samples", self.lut_samples)] {
            if !(1..=65536).contains(&v) {
                return Err(invalid(format!("{name} {v} must be in 1..=65536")));
            }
        }
        if !(self.clamp.is_finite() && self.clamp >= 0.0) {
            return Err(invalid(format!("clamp {} must be finite and non-negative", self.clamp)));
        }
        Ok(())
    }

    /// Perceptual roughness that specular mip `mip` holds.
    pub fn roughness(&self, mip: u32) -> f32 {
        mip as f32 / (self.specular_mips - 1) as f32
    }

    /// Face size of specular mip `mip`.
    pub fn specular_mip_size(&self, mip: u32) -> u32 {
        (self.specular_size >> mip).max(1)
    }

    /// Face size the GGX lobe of specular mip `mip` is evaluated at before it is resampled to
    /// the mip's own size: about twelve texels across the lobe (whose width in l is about
    /// 4 atan(alpha)), rounded to a power of two, never below 16 or above the mip's size.
    pub fn prefilter_eval_size(&self, mip: u32) -> u32 {
        let alpha = self.roughness(mip).powi(2).max(1e-4);
        let texel_degrees = (4.0 * alpha.atan()).to_degrees() / 12.0;
        let wanted = (90.0 / texel_degrees).log2().round().clamp(4.0, 12.0) as u32;
        (1u32 << wanted).min(self.specular_mip_size(mip))
    }

    /// GGX samples drawn per texel of specular mip `mip`.
    pub fn prefilter_sample_count(&self, mip: u32) -> u32 {
        let texels = |m: u32| (self.prefilter_eval_size(m) as u64).pow(2);
        let boost = (texels(1) / texels(mip).max(1)).clamp(1, 2) as u32;
        self.specular_samples.saturating_mul(boost).min(65536)
    }

    /// The sample table of specular mip `mip`, shared by all its texels: for each GGX-sampled
    /// half vector whose reflection l lies above the horizon, l in the texel's frame (z = n)
    /// and the source mip to read it at (filtered importance sampling: the mip whose texel
    /// solid angle is the sample's 1 / (N pdf)); plus the sum of n·l over the table.
    pub fn prefilter_samples(&self, mip: u32) -> (Vec<[f32; 4]>, f32) {
        use std::f32::consts::PI;
        let count = self.prefilter_sample_count(mip);
        let alpha = self.roughness(mip).powi(2).max(1e-4);
        let a2 = alpha * alpha;
        let texel_solid_angle = 4.0 * PI / (6.0 * (self.specular_size as f32).powi(2));
        let max_lod = (self.source_mips() - 1) as f32;
        let mut table = Vec::with_capacity(count as usize);
        let mut weight = 0.0;
        for i in 0..count {
            // Hammersley point i (Dammertz), then GGX half vector (Walter et al. 2007, eq. 35-36).
            let (u, v) = (i as f32 / count as f32, i.reverse_bits() as f32 * 2.328_306_4e-10);
            let cos_h = ((1.0 - v) / (1.0 + (a2 - 1.0) * v)).sqrt();
            let sin_h = (1.0 - cos_h * cos_h).max(0.0).sqrt();
            let phi = 2.0 * PI * u;
            let h = glam::Vec3::new(sin_h * phi.cos(), sin_h * phi.sin(), cos_h);
            let l = 2.0 * cos_h * h - glam::Vec3::Z;
            if l.z <= 0.0 {
                continue;
            }
            // pdf(l) = D(h) n.h / (4 v.h) = D(h) / 4 with v = n.
            let d = a2 / (PI * ((cos_h * cos_h) * (a2 - 1.0) + 1.0).powi(2));
            let sample_solid_angle = 4.0 / (count as f32 * d);
            let lod = (0.5 * (sample_solid_angle / texel_solid_angle).log2()).clamp(0.0, max_lod).round();
            table.push([l.x, l.y, l.z, lod]);
            weight += l.z;
        }
        (table, weight)
    }

    /// Face size of the Charlie-prefiltered sheen cube's mip 0 (`KHR_materials_sheen`): the
    /// specular size up to 32 (the sheen's lobes are wide at every roughness: at the lowest a
    /// ring about the horizon), and large enough to hold as many mips as the specular cube.
    pub fn sheen_size(&self) -> u32 {
        self.specular_size.min(SHEEN_MAX_SIZE).max(1 << (self.specular_mips - 1))
    }

    /// Face size of sheen mip `mip`; mip m holds sheen roughness m / (mips − 1), as the
    /// specular cube's.
    pub fn sheen_mip_size(&self, mip: u32) -> u32 {
        (self.sheen_size() >> mip).max(1)
    }

    /// The sample table of sheen mip `mip`, shared by all its texels: `SHEEN_SAMPLES` (384)
    /// directions l spread uniformly over the hemisphere (Hammersley), each weighted by the
    /// Charlie lobe D_Charlie(h) n·l at h = normalize(n + l) (n = v, as the specular cube's),
    /// stored as l × D_Charlie so that its z is the weight; the source mip whose texel solid
    /// angle is a sample's share 2π / N (filtered importance sampling); and the weights' sum.
    /// Samples of no weight are left out. The lobe's roughness is at least
    /// `SHEEN_MIN_PREFILTER_ROUGHNESS` (0.1): below it the lobe with n = v is a ring at the horizon,
    /// where n·l vanishes, and its weights underflow.
    pub fn sheen_samples(&self, mip: u32) -> (Vec<[f32; 4]>, f32) {
        use std::f64::consts::PI;
        let roughness = (self.roughness(mip) as f64).max(SHEEN_MIN_PREFILTER_ROUGHNESS as f64);
        let inv_alpha = 1.0 / (roughness * roughness);
        let count = SHEEN_SAMPLES;
        let texel_solid_angle = 4.0 * PI / (6.0 * (self.specular_size as f64).powi(2));
        let max_lod = (self.source_mips() - 1) as f64;
        let lod = (0.5 * (2.0 * PI / count as f64 / texel_solid_angle).log2()).clamp(0.0, max_lod).round();
        let mut table = Vec::with_capacity(count as usize);
        let mut weight = 0.0f64;
        for i in 0..count {
            // Uniform on the hemisphere: cos(theta) = 1 - v.
            let (u, v) = (i as f64 / count as f64, i.reverse_bits() as f64 * 2.328_306_436_538_696_3e-10);
            let (cos_l, phi) = (1.0 - v, 2.0 * PI * u);
            let sin_l = (1.0 - cos_l * cos_l).max(0.0).sqrt();
            let l = glam::DVec3::new(sin_l * phi.cos(), sin_l * phi.sin(), cos_l);
            let h = (l + glam::DVec3::Z).normalize();
            let d = (2.0 + inv_alpha) * (1.0 - h.z * h.z).max(0.0).powf(0.5 * inv_alpha) / (2.0 * PI);
            let w = d * cos_l;
            if w.is_nan() || w <= 1e-30 {
                continue;
            }
            let scaled = l * d;
            table.push([scaled.x as f32, scaled.y as f32, scaled.z as f32, lod as f32]);
            weight += w;
        }
        (table, weight as f32)
    }

    /// Mips of the source cube: a full chain down to 1x1.
    pub fn source_mips(&self) -> u32 {
        self.specular_size.ilog2() + 1
    }

    /// The settings as bytes, part of the cache key.
    pub(crate) fn key_bytes(&self) -> Vec<u8> {
        let fields = [
            self.specular_size,
            self.specular_mips,
            self.specular_samples,
            self.irradiance_size,
            self.irradiance_source_size,
            self.lut_size,
            self.lut_samples,
            self.clamp.to_bits(),
        ];
        fields.iter().flat_map(|v| v.to_le_bytes()).collect()
    }
}
