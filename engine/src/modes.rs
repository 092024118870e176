//! What the PBR pass outputs: the lit image, one of the terms it is the sum or product of, or one
//! of the material inputs it reads. One list, read by the shader (one `switch` in `pbr.wgsl`, on
//! the value [`ShadingMode::shader_id`] gives), the command line (`game render --mode NAME`,
//! `--list-modes`), the settings file and the viewer.
//!
//! The additive terms partition the image: `full = direct + indirect + emissive`,
//! `direct = direct-diffuse + direct-specular + direct-clearcoat + direct-sheen +
//! direct-transmission + direct-diffuse-transmission`, `indirect` the same of the `ibl-` parts,
//! and each lobe the sum of its two parts (`clearcoat = direct-clearcoat + ibl-clearcoat`, ...).
//! Under a clear coat, every other part is already scaled by what the coat's layering leaves it
//! (1 - `clearcoat-fresnel`); under a sheen, the diffuse, specular and transmitted parts by what
//! its albedo leaves them (`sheen-scaling` for the environment's); the diffuse parts by what the
//! transmission and the diffuse transmission leave them (1 - each factor).
//! The per-light factors (D, G, F, N·L) are those of the first light in the world.

/// How a mode's values are turned into display colours by the tonemap pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Display {
    /// Radiance: exposure, the tone curve, then sRGB encoding (the lit image and its parts).
    Radiance,
    /// A linear colour shown as a texture would be: sRGB encoding only (base colour, emissive colour).
    Color,
    /// A value in [0, 1] written as it is (factors, scalars, vectors stored as v * 0.5 + 0.5).
    Raw,
}

/// Which list a mode belongs to in the viewer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModeGroup {
    /// The image and the parts it adds up from.
    Light,
    /// Factors of the BRDF and of the image-based light.
    Term,
    /// What the material and the mesh give the shading.
    Input,
}

macro_rules! modes {
    ($($variant:ident = $id:literal, $name:literal, $group:ident, $display:ident, $text:literal;)*) => {
        /// What the PBR pass outputs (see the module docs for how the parts add up).
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
        pub enum ShadingMode {
            #[default]
            $(#[doc = $text] $variant,)*
        }

        impl ShadingMode {
            /// Every mode, in the order the viewer lists them.
            pub const ALL: [ShadingMode; [$($id),*].len()] = [$(ShadingMode::$variant),*];

            /// The name used on the command line, in the settings file and in the viewer.
            pub fn name(self) -> &'static str {
                match self { $(ShadingMode::$variant => $name,)* }
            }

            /// One line on what the mode shows.
            pub fn description(self) -> &'static str {
                match self { $(ShadingMode::$variant => $text,)* }
            }

            /// The viewer list the mode belongs to.
            pub fn group(self) -> ModeGroup {
                match self { $(ShadingMode::$variant => ModeGroup::$group,)* }
            }

            /// How the tonemap pass turns the mode's values into display colours.
            pub fn display(self) -> Display {
                match self { $(ShadingMode::$variant => Display::$display,)* }
            }

            /// The value of `MODE_*` in `pbr.wgsl`.
            pub fn shader_id(self) -> u32 {
                match self { $(ShadingMode::$variant => $id,)* }
            }
        }
    };
}

modes! {
    Full = 0, "full", Light, Radiance, "direct + indirect + emissive: the image";
    Direct = 1, "direct", Light, Radiance, "punctual lights only (direct-diffuse + direct-specular + direct-clearcoat + direct-sheen + direct-transmission + direct-diffuse-transmission)";
    Indirect = 2, "indirect", Light, Radiance, "image-based light only (ibl-diffuse + ibl-specular + ibl-clearcoat + ibl-sheen + ibl-transmission + ibl-diffuse-transmission)";
    Emissive = 3, "emissive", Light, Radiance, "emitted radiance (emissive factor x strength x texture, under the clear coat)";
    DirectDiffuse = 4, "direct-diffuse", Light, Radiance, "diffuse lobe of the punctual lights, (1 - F)(1 - metallic) base x Fd x E x N.L, x (1 - transmission)(1 - diffuse transmission)";
    DirectSpecular = 5, "direct-specular", Light, Radiance, "specular lobe of the punctual lights, D x V x F x E x N.L";
    IblDiffuse = 6, "ibl-diffuse", Light, Radiance, "irradiance x diffuse colour (what specular leaves) x occlusion, x (1 - transmission)(1 - diffuse transmission)";
    IblSpecular = 7, "ibl-specular", Light, Radiance, "prefiltered x split-sum x specular occlusion, plus multiple scattering";
    Clearcoat = 27, "clearcoat", Light, Radiance, "the clear coat's reflection (direct-clearcoat + ibl-clearcoat)";
    DirectClearcoat = 28, "direct-clearcoat", Light, Radiance, "the coat's lobe of the punctual lights, clearcoat-fresnel x D x V x E x Nc.L";
    IblClearcoat = 29, "ibl-clearcoat", Light, Radiance, "the coat under the environment, clearcoat-fresnel x prefiltered x (A + B) x specular occlusion";
    Sheen = 42, "sheen", Light, Radiance, "the sheen's reflection (direct-sheen + ibl-sheen)";
    DirectSheen = 43, "direct-sheen", Light, Radiance, "the sheen's lobe of the punctual lights, sheen colour x Charlie D x V x E x N.L";
    IblSheen = 44, "ibl-sheen", Light, Radiance, "the sheen under the environment, sheen colour x Charlie-prefiltered x E_sheen(N.V) x occlusion";
    Transmission = 48, "transmission", Light, Radiance, "the light through the surface (direct-transmission + ibl-transmission)";
    DirectTransmission = 49, "direct-transmission", Light, Radiance, "punctual lights behind the surface through it, transmission x (1 - F) x base x D x V at the mirrored direction x E x |N.L|, absorbed in a volume";
    IblTransmission = 50, "ibl-transmission", Light, Radiance, "the scene behind, seen through (whatever lights it): transmission x (A + B - split-sum) x base x the opaque scene where the refracted ray reaches it (through a volume's far side; blurred by the roughness's spread over the distance), absorbed in a volume";
    DiffuseTransmission = 53, "diffuse-transmission", Light, Radiance, "the light diffusely through the surface (direct-diffuse-transmission + ibl-diffuse-transmission)";
    DirectDiffuseTransmission = 54, "direct-diffuse-transmission", Light, Radiance, "punctual lights behind the surface through its Lambertian BTDF, diffuse transmission x (1 - F)(1 - metallic) x colour / pi x E x |N.L|, absorbed over a volume's thickness";
    IblDiffuseTransmission = 55, "ibl-diffuse-transmission", Light, Radiance, "the environment behind through the Lambertian BTDF, diffuse transmission x (1 - metallic) x colour x what specular leaves x the irradiance about -N x occlusion, absorbed over a volume's thickness";
    Distribution = 8, "d", Term, Radiance, "GGX normal distribution D of the first light (unbounded: tone-mapped)";
    Geometry = 9, "g", Term, Raw, "masking-shadowing G = V x 4 N.L N.V of the first light, in [0, 1]";
    Fresnel = 10, "f", Term, Raw, "Schlick Fresnel F of the first light, at V.H";
    NDotL = 11, "n-dot-l", Term, Raw, "cosine N.L of the first light (0 facing away)";
    Prefiltered = 12, "prefiltered", Term, Radiance, "prefiltered specular sample along the reflected ray, at the roughness's mip";
    SplitSum = 13, "split-sum", Term, Raw, "split-sum specular albedo F0 x A + B from the BRDF LUT (for an anisotropic lobe at the roughness of the isotropic one with its mean squared slope)";
    EnergyCompensation = 14, "energy-compensation", Term, Raw, "energy multiple scattering adds, as a fraction of single scattering (factor - 1)";
    SpecularOcclusion = 15, "specular-occlusion", Term, Raw, "specular occlusion from ambient occlusion, N.V and roughness (Lagarde 2014)";
    Shadow = 26, "shadow", Term, Raw, "visibility of the first light: 1 lit, 0 in its shadow (its shadow map; 1 where it casts none)";
    ClearcoatFresnel = 30, "clearcoat-fresnel", Term, Raw, "the coat's layering weight, factor x Schlick(0.04) at Nc.V: it takes this and leaves the rest (1 - it) to what lies under";
    SheenScaling = 45, "sheen-scaling", Term, Raw, "what the sheen leaves the material under it of the environment's light, 1 - max(sheen colour) x E_sheen(N.V) (each light's: the smaller of that and its value at N.L); 1 without a sheen";
    IridescenceFresnel = 39, "iridescence-fresnel", Term, Raw, "the thin film's reflectance at N.V (KHR_materials_iridescence), which every lobe's F mixes in by the iridescence factor; black without a film";
    BaseColor = 16, "base-color", Input, Color, "base colour factor x texture x vertex colour (linear, shown sRGB-encoded)";
    Metallic = 17, "metallic", Input, Raw, "metalness factor x texture (B)";
    Roughness = 18, "roughness", Input, Raw, "perceptual roughness factor x texture (G)";
    Occlusion = 19, "occlusion", Input, Raw, "ambient occlusion after its strength (texture R)";
    EmissiveColor = 20, "emissive-color", Input, Color, "emissive factor x texture, without the strength";
    Alpha = 21, "alpha", Input, Raw, "base colour alpha";
    Uv0 = 22, "uv0", Input, Raw, "TEXCOORD_0 as red and green, wrapped into [0, 1) so tiling shows";
    GeometricNormal = 23, "geometric-normal", Input, Raw, "interpolated vertex normal, world space, as n x 0.5 + 0.5";
    Tangent = 24, "tangent", Input, Raw, "interpolated tangent, world space, as t x 0.5 + 0.5";
    ShadingNormal = 25, "shading-normal", Input, Raw, "normal after the normal map, world space, as n x 0.5 + 0.5";
    Ior = 36, "ior", Input, Raw, "index of refraction (KHR_materials_ior) as (ior - 1) / 2: 1 black, 1.5 a quarter, 3 white";
    SpecularWeight = 34, "specular-weight", Input, Raw, "specular strength (KHR_materials_specular) factor x texture (A)";
    SpecularColor = 35, "specular-color", Input, Color, "specular colour, the dielectric F0's tint, factor x texture (linear, shown sRGB-encoded)";
    ClearcoatFactor = 31, "clearcoat-factor", Input, Raw, "clear coat factor x texture (R); 0 without KHR_materials_clearcoat";
    ClearcoatRoughness = 32, "clearcoat-roughness", Input, Raw, "the coat's perceptual roughness, factor x texture (G)";
    ClearcoatNormal = 33, "clearcoat-normal", Input, Raw, "the coat's normal (its own normal map, else the geometry's), world space, as n x 0.5 + 0.5; black without a coat";
    AnisotropyStrength = 37, "anisotropy-strength", Input, Raw, "anisotropy strength (KHR_materials_anisotropy) factor x texture (B); 0 isotropic";
    AnisotropyDirection = 38, "anisotropy-direction", Input, Raw, "the direction the specular lobe is stretched along, world space, as t x 0.5 + 0.5; black when isotropic";
    IridescenceFactor = 40, "iridescence-factor", Input, Raw, "iridescence factor (KHR_materials_iridescence) x texture (R); 0 without a film";
    SheenColor = 46, "sheen-color", Input, Color, "sheen colour (KHR_materials_sheen) factor x texture (linear, shown sRGB-encoded); black without a sheen";
    SheenRoughness = 47, "sheen-roughness", Input, Raw, "the sheen's perceptual roughness, factor x texture (A)";
    IridescenceThickness = 41, "iridescence-thickness", Input, Raw, "the film's thickness, mix(minimum, maximum, texture G), as nm / 1000; 0 without a film";
    TransmissionFactor = 51, "transmission-factor", Input, Raw, "transmission factor (KHR_materials_transmission) x texture (R); 0 opaque";
    Thickness = 52, "thickness", Input, Raw, "the volume's thickness (KHR_materials_volume) factor x texture (G) x the instance's scale, world units; 0 thin-walled";
    DiffuseTransmissionFactor = 56, "diffuse-transmission-factor", Input, Raw, "diffuse transmission factor (KHR_materials_diffuse_transmission) x texture (A); 0 opaque";
    DiffuseTransmissionColor = 57, "diffuse-transmission-color", Input, Color, "the diffusely transmitted light's colour, factor x texture (linear, shown sRGB-encoded)";
}

impl ShadingMode {
    /// The mode called `name` ([`ShadingMode::name`]), if any.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }

    /// `name  description` for every mode, one per line (`game render --list-modes`).
    pub fn listing() -> String {
        let width = Self::ALL.iter().map(|m| m.name().len()).max().unwrap_or(0);
        Self::ALL.iter().map(|m| format!("{:width$}  {}\n", m.name(), m.description())).collect()
    }
}
