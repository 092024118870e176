//! Renderer settings a viewer or CLI changes at run time. They reach the shaders as uniforms,
//! so switching costs no pipeline rebuild.

use crate::assets::{Background, ProceduralSky};

/// Tone curve applied after exposure (`tonemap.wgsl`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Tonemap {
    /// Clamp to [0, 1]: the image is the scene's linear radiance.
    None,
    /// Reinhard et al. 2002, x / (1 + x) per channel.
    Reinhard,
    /// Stephen Hill's fit of the ACES RRT + sRGB ODT.
    AcesFitted,
    /// Khronos PBR Neutral: colour-faithful below ~0.8, soft highlight roll-off above.
    #[default]
    PbrNeutral,
}

impl Tonemap {
    pub const ALL: [Tonemap; 4] = [Tonemap::None, Tonemap::Reinhard, Tonemap::AcesFitted, Tonemap::PbrNeutral];

    /// The value of `TONEMAP_*` in `tonemap.wgsl`.
    pub fn shader_id(self) -> u32 {
        match self {
            Tonemap::None => 0,
            Tonemap::Reinhard => 1,
            Tonemap::AcesFitted => 2,
            Tonemap::PbrNeutral => 3,
        }
    }

    /// The name used on the command line and in the viewer.
    pub fn name(self) -> &'static str {
        match self {
            Tonemap::None => "none",
            Tonemap::Reinhard => "reinhard",
            Tonemap::AcesFitted => "aces",
            Tonemap::PbrNeutral => "neutral",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.name() == name)
    }
}

/// The geometry (masking-shadowing) term of the specular BRDF.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Visibility {
    /// Height-correlated Smith-GGX (Heitz 2014), as Filament and the glTF spec use.
    #[default]
    SmithCorrelated,
    /// Separable Schlick-GGX with k = (roughness + 1)² / 8 (Karis 2013), the lab's original choice.
    SchlickGgx,
}

impl Visibility {
    /// The value of `VISIBILITY_*` in `common/bindings.wgsl`.
    pub fn shader_id(self) -> u32 {
        match self {
            Visibility::SmithCorrelated => 0,
            Visibility::SchlickGgx => 1,
        }
    }
}

/// Everything about a frame that is not in the ECS world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    pub tonemap: Tonemap,
    /// Exposure in EV stops: radiance is scaled by 2^EV before the tone curve.
    pub exposure_ev: f32,
    pub background: Background,
    pub sky: ProceduralSky,
    pub visibility: Visibility,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            tonemap: Tonemap::default(),
            exposure_ev: 0.0,
            background: Background::Environment,
            sky: ProceduralSky::default(),
            visibility: Visibility::default(),
        }
    }
}
