//! How a frame looks, apart from the world's entities: the BRDF's variants, what the shading
//! outputs, the environment's look, the background, exposure and tone curve.
//!
//! Plain data, no GPU types: the GPU renderer (`render/`, which maps each variant to its WGSL
//! constant in `render/uniforms.rs`) and the CPU reference (`reference/`) both read it, so the two
//! describe the same image. Switching any of it at run time costs no pipeline rebuild.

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

/// What the PBR pass outputs: the full image or one half of the light (a value the shader reads,
/// so switching costs no pipeline).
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

/// The built-in sky: a vertical gradient plus a sun disc placed opposite the first directional
/// light's direction (so the visible sun is where the light comes from). Radiance values are linear.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProceduralSky {
    pub zenith: [f32; 3],
    pub horizon: [f32; 3],
    pub ground: [f32; 3],
    /// Radiance added inside the sun disc.
    pub sun_radiance: [f32; 3],
    /// Angular radius of the sun disc in degrees; 0 hides it.
    pub sun_angular_radius_deg: f32,
}

impl Default for ProceduralSky {
    fn default() -> Self {
        Self {
            zenith: [0.18, 0.36, 0.78],
            horizon: [0.72, 0.80, 0.90],
            ground: [0.20, 0.18, 0.16],
            sun_radiance: [40.0, 36.0, 30.0],
            sun_angular_radius_deg: 1.5,
        }
    }
}

/// What fills pixels no geometry covers.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Background {
    /// The environment (the procedural sky), drawn by the skybox pass.
    #[default]
    Environment,
    /// A constant linear RGB radiance, opaque.
    Color([f32; 3]),
    /// Alpha 0: PNG output keeps the background transparent.
    Transparent,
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
