//! How a frame looks, apart from the world's entities: the BRDF's variants, what the shading
//! outputs, the environment's look, the background, exposure and tone curve.
//!
//! Plain data, no GPU types: the GPU renderer (`render/`, which maps each variant to its WGSL
//! constant in `render/uniforms.rs`) and the CPU reference (`reference/`) both read it, so the two
//! describe the same image. Switching any of it at run time costs no shader edit: each setting is
//! a pipeline constant of the variant drawn (built once on first use, then cached: `warm_up`
//! builds them ahead), or per pixel in the wipe's variant.

pub use crate::modes::{Display, ModeGroup, ShadingMode};

/// Tone curve applied after exposure (`tonemap.wgsl`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Tonemap {
    /// Clamp to [0, 1]: the image is the scene's linear radiance.
    None,
    /// Reinhard et al. 2002, x / (1 + x) per channel.
    Reinhard,
    /// Stephen Hill's fit of the ACES RRT + sRGB ODT.
    AcesFitted,
    /// Krzysztof Narkowicz's one-curve fit of ACES (2016), per channel.
    AcesNarkowicz,
    /// AgX (Troy Sobotka), in Benjamin Wrensch's minimal form: a log2 encoding in an inset
    /// gamut and a sigmoid fit, desaturating highlights towards white.
    Agx,
    /// Khronos PBR Neutral: colour-faithful below ~0.8, soft highlight roll-off above.
    #[default]
    PbrNeutral,
}

impl Tonemap {
    /// Every curve, in the order the viewer lists them.
    pub const ALL: [Tonemap; 6] = [
        Tonemap::None,
        Tonemap::Reinhard,
        Tonemap::AcesFitted,
        Tonemap::AcesNarkowicz,
        Tonemap::Agx,
        Tonemap::PbrNeutral,
    ];

    /// The name used on the command line, in the settings file and in the viewer.
    pub fn name(self) -> &'static str {
        match self {
            Tonemap::None => "none",
            Tonemap::Reinhard => "reinhard",
            Tonemap::AcesFitted => "aces",
            Tonemap::AcesNarkowicz => "aces-narkowicz",
            Tonemap::Agx => "agx",
            Tonemap::PbrNeutral => "neutral",
        }
    }

    /// One line on the curve.
    pub fn description(self) -> &'static str {
        match self {
            Tonemap::None => "clamp linear radiance to [0, 1]",
            Tonemap::Reinhard => "x / (1 + x) per channel (Reinhard 2002)",
            Tonemap::AcesFitted => "ACES RRT + sRGB ODT, Stephen Hill's fit",
            Tonemap::AcesNarkowicz => "ACES, Krzysztof Narkowicz's one-curve fit (2016)",
            Tonemap::Agx => "AgX (Troy Sobotka), Benjamin Wrensch's minimal fit",
            Tonemap::PbrNeutral => "Khronos PBR Neutral: base colours kept, highlights rolled off",
        }
    }

    /// The curve called `name` ([`Tonemap::name`]), if any.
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
    /// Every term, in the order the viewer lists them.
    pub const ALL: [Visibility; 2] = [Visibility::SmithCorrelated, Visibility::SchlickGgx];

    /// The name used on the command line, in the settings file and in the viewer.
    pub fn name(self) -> &'static str {
        match self {
            Visibility::SmithCorrelated => "smith",
            Visibility::SchlickGgx => "schlick",
        }
    }

    /// One line on the term.
    pub fn description(self) -> &'static str {
        match self {
            Visibility::SmithCorrelated => "height-correlated Smith-GGX (Heitz 2014)",
            Visibility::SchlickGgx => "Schlick-GGX with k = (roughness + 1)^2 / 8 (Karis 2013)",
        }
    }

    /// The term called `name` ([`Visibility::name`]), if any.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|v| v.name() == name)
    }
}

/// The diffuse lobe of the punctual lights' BRDF (image-based diffuse is Lambertian either way,
/// as in Filament: the irradiance map is a cosine convolution).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Diffuse {
    /// base / pi (Lambert 1760), what the glTF spec's reference BRDF uses.
    #[default]
    Lambert,
    /// Burley 2012 ("Physically-Based Shading at Disney"): retro-reflection at grazing angles
    /// for rough surfaces, darkening for smooth ones.
    Burley,
}

impl Diffuse {
    /// Every lobe, in the order the viewer lists them.
    pub const ALL: [Diffuse; 2] = [Diffuse::Lambert, Diffuse::Burley];

    /// The name used on the command line, in the settings file and in the viewer.
    pub fn name(self) -> &'static str {
        match self {
            Diffuse::Lambert => "lambert",
            Diffuse::Burley => "burley",
        }
    }

    /// One line on the lobe.
    pub fn description(self) -> &'static str {
        match self {
            Diffuse::Lambert => "base / pi (Lambert)",
            Diffuse::Burley => "Burley 2012 (Disney): rough surfaces brighten at grazing angles",
        }
    }

    /// The lobe called `name` ([`Diffuse::name`]), if any.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|d| d.name() == name)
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
    /// Linear RGB radiance straight up.
    pub zenith: [f32; 3],
    /// Linear RGB radiance at the horizon.
    pub horizon: [f32; 3],
    /// Linear RGB radiance below the horizon.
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
    /// The environment (a panorama, the baked cube or the procedural sky), drawn behind the geometry
    /// by the tonemap pass (`skybox.wgsl`).
    #[default]
    Environment,
    /// A constant linear RGB radiance, opaque.
    Color([f32; 3]),
    /// Alpha 0: PNG output keeps the background transparent.
    Transparent,
}

/// An A/B wipe: the pixels right of a vertical split show other shading settings than the
/// frame's own (left), on the same frame. Both sides are computed by the same draws, each pixel
/// picking its side's mode, BRDF and tone curve, so a wipe costs almost nothing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wipe {
    /// The split, as a fraction of the image width from the left edge (clamped to [0, 1]).
    pub split: f32,
    /// The right side's shading mode.
    pub mode: ShadingMode,
    /// The right side's visibility term.
    pub visibility: Visibility,
    /// The right side's diffuse lobe.
    pub diffuse: Diffuse,
    /// Multiple-scattering energy compensation of the environment light.
    pub multiscatter: bool,
    /// The right side's tone curve.
    pub tonemap: Tonemap,
}

impl Wipe {
    /// A wipe at the middle whose right side starts as `settings` shows (change what to compare).
    pub fn like(settings: &RenderSettings) -> Self {
        Self {
            split: 0.5,
            mode: settings.mode,
            visibility: settings.visibility,
            diffuse: settings.diffuse,
            multiscatter: settings.environment.multiscatter,
            tonemap: settings.tonemap,
        }
    }
}

/// How shadow maps are filtered where the PBR pass reads them: percentage-closer filtering
/// (Reeves et al. 1987) over the 2x2 texels one hardware-filtered comparison reads, or a 3x3
/// tent of them. The lights are punctual (`KHR_lights_punctual`), so their exact shadows are hard
/// (the reference's shadow rays say so): a filter here only hides the maps' texels, and a wider,
/// contact-hardening one (PCSS) would draw a penumbra no light here casts. On a software
/// rasteriser each filtered comparison costs (the helmet's scene pass: the tent adds about 10%
/// over the bilinear filter), and the two are equally close to the reference
/// (`docs/fidelity.md`), so the bilinear filter is the default.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ShadowFilter {
    /// One bilinear depth comparison: PCF over 2x2 texels.
    #[default]
    Bilinear,
    /// Four bilinear comparisons half a texel out on each diagonal: PCF over a 3x3-texel tent
    /// (weights 1 2 1 by 1 2 1). Softer by a texel.
    Tent,
}

impl ShadowFilter {
    /// Every filter, in the order the viewer lists them.
    pub const ALL: [ShadowFilter; 2] = [ShadowFilter::Bilinear, ShadowFilter::Tent];

    /// The name used on the command line, in the settings file and in the viewer.
    pub fn name(self) -> &'static str {
        match self {
            ShadowFilter::Bilinear => "bilinear",
            ShadowFilter::Tent => "tent",
        }
    }

    /// One line on the filter.
    pub fn description(self) -> &'static str {
        match self {
            ShadowFilter::Bilinear => "PCF over 2x2 texels: one bilinear depth comparison",
            ShadowFilter::Tent => "PCF over a 3x3-texel tent: four bilinear depth comparisons",
        }
    }

    /// The filter called `name` ([`ShadowFilter::name`]), if any.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.name() == name)
    }

    /// The value of `SHADOW_FILTER` in `pbr.wgsl` (0 is "no shadows": compiled out).
    pub fn shader_id(self) -> u32 {
        match self {
            ShadowFilter::Bilinear => 1,
            ShadowFilter::Tent => 2,
        }
    }
}

/// Shadow maps: every punctual light whose [`crate::Light::shadows`] is set casts, while
/// `enabled` is. A directional light draws `cascades` orthographic maps fitted to slices of the
/// view; a spot light one perspective map; a point light six, a cube's faces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowSettings {
    /// Whether lights cast shadows at all (off: the shadow code is compiled out of the frame).
    pub enabled: bool,
    /// Width and height of each map in texels, clamped to [`ShadowSettings::MIN_MAP_SIZE`,
    /// `MAX_MAP_SIZE`].
    pub map_size: u32,
    /// How the maps are filtered.
    pub filter: ShadowFilter,
    /// How far the receiver is moved towards the light before the depth comparison, in texels
    /// of its map (a constant bias against acne).
    pub depth_bias: f32,
    /// How far the receiver is moved along its normal, in texels of its map, scaled by the sine
    /// of the light's angle of incidence (normal-offset shadows, Holbert 2011): the bias that
    /// grazing light needs, without the peter-panning a large depth bias gives.
    pub normal_bias: f32,
    /// Cascades of a directional light, 1 to [`ShadowSettings::MAX_CASCADES`].
    pub cascades: u32,
}

impl ShadowSettings {
    /// The smallest map size.
    pub const MIN_MAP_SIZE: u32 = 64;
    /// The largest map size.
    pub const MAX_MAP_SIZE: u32 = 4096;
    /// Most cascades of a directional light.
    pub const MAX_CASCADES: u32 = 4;

    /// The map size in use: `map_size` clamped to the allowed range.
    pub fn size(&self) -> u32 {
        self.map_size.clamp(Self::MIN_MAP_SIZE, Self::MAX_MAP_SIZE)
    }

    /// The cascade count in use: `cascades` clamped to 1..=[`ShadowSettings::MAX_CASCADES`].
    pub fn cascade_count(&self) -> u32 {
        self.cascades.clamp(1, Self::MAX_CASCADES)
    }

    /// A bias as shading uses it: finite and non-negative, else 0.
    pub fn bias(value: f32) -> f32 {
        if value.is_finite() { value.clamp(0.0, 64.0) } else { 0.0 }
    }
}

impl Default for ShadowSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            map_size: 2048,
            filter: ShadowFilter::Bilinear,
            depth_bias: 1.0,
            normal_bias: 2.0,
            cascades: 3,
        }
    }
}

/// Everything about a frame that is not in the ECS world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Tone curve applied after exposure.
    pub tonemap: Tonemap,
    /// Exposure in EV stops: radiance is scaled by 2^EV before the tone curve.
    pub exposure_ev: f32,
    /// What fills pixels no geometry covers.
    pub background: Background,
    /// The procedural sky as the background draws it (gradient and sun disc).
    pub sky: ProceduralSky,
    /// The specular BRDF's visibility term.
    pub visibility: Visibility,
    /// The punctual lights' diffuse lobe.
    pub diffuse: Diffuse,
    /// What the PBR pass outputs: the image, one term of it, or one material input.
    pub mode: ShadingMode,
    /// How the baked environment is applied.
    pub environment: EnvironmentLook,
    /// Other settings right of a split, for comparing on one frame.
    pub wipe: Option<Wipe>,
    /// The lights' shadow maps.
    pub shadows: ShadowSettings,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            tonemap: Tonemap::default(),
            exposure_ev: 0.0,
            background: Background::Environment,
            sky: ProceduralSky::default(),
            visibility: Visibility::default(),
            diffuse: Diffuse::default(),
            mode: ShadingMode::default(),
            environment: EnvironmentLook::default(),
            wipe: None,
            shadows: ShadowSettings::default(),
        }
    }
}
