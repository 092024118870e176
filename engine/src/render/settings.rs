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
    /// The value of `VISIBILITY_*` in `common/brdf.wgsl`.
    pub fn shader_id(self) -> u32 {
        match self {
            Visibility::SmithCorrelated => 0,
            Visibility::SchlickGgx => 1,
        }
    }
}

/// What the PBR pass outputs: the full image or one half of the light (a uniform, so switching
/// costs no pipeline).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ShadingOutput {
    /// Direct + indirect + emission.
    #[default]
    Full,
    /// Punctual lights only.
    Direct,
    /// Image-based lighting only.
    Indirect,
}

impl ShadingOutput {
    pub const ALL: [ShadingOutput; 3] = [ShadingOutput::Full, ShadingOutput::Direct, ShadingOutput::Indirect];

    /// The value of `OUTPUT_*` in `common/bindings.wgsl`.
    pub fn shader_id(self) -> u32 {
        match self {
            ShadingOutput::Full => 0,
            ShadingOutput::Direct => 1,
            ShadingOutput::Indirect => 2,
        }
    }

    /// The name used on the command line and in the viewer.
    pub fn name(self) -> &'static str {
        match self {
            ShadingOutput::Full => "full",
            ShadingOutput::Direct => "direct",
            ShadingOutput::Indirect => "indirect",
        }
    }
}

/// How the baked environment is applied (uniforms; changing them needs no re-bake).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvironmentLook {
    /// Scale of the environment's radiance, for lighting and the skybox alike.
    pub intensity: f32,
    /// Yaw in degrees about +Y; positive turns +Z towards +X ([`crate::ibl::convention`]).
    pub rotation_deg: f32,
    /// Multiple-scattering energy compensation (Fdez-Agüera 2019).
    pub multiscatter: bool,
    /// Roughness whose prefiltered mip the skybox shows: 0 = sharp.
    pub skybox_blur: f32,
}

impl Default for EnvironmentLook {
    fn default() -> Self {
        Self { intensity: 1.0, rotation_deg: 0.0, multiscatter: true, skybox_blur: 0.0 }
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
    pub output: ShadingOutput,
    pub environment: EnvironmentLook,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            tonemap: Tonemap::default(),
            exposure_ev: 0.0,
            background: Background::Environment,
            sky: ProceduralSky::default(),
            visibility: Visibility::default(),
            output: ShadingOutput::default(),
            environment: EnvironmentLook::default(),
        }
    }
}
