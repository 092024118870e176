//! The material an entity draws with ([`PbrMaterial`]: glTF's metallic-roughness model and the
//! Khronos extensions this engine renders) and its texture slots.

/// A handle into the renderer's texture cache ([`crate::Renderer::add_texture`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TextureHandle {
    pub(crate) index: u32,
    pub(crate) generation: u32,
}

/// glTF `alphaMode`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum AlphaMode {
    /// Fully opaque; alpha is ignored.
    #[default]
    Opaque,
    /// Fragments with alpha below the cutoff are discarded; the rest are opaque.
    Mask {
        /// Alpha below which a fragment is discarded (glTF `alphaCutoff`).
        cutoff: f32,
    },
    /// Alpha-blended over what is behind.
    Blend,
}

/// `KHR_texture_transform`: uv' = translate(offset) x rotate(rotation) x scale(scale) x uv.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvTransform {
    /// Translation in UV space.
    pub offset: [f32; 2],
    /// Radians, counter-clockwise in UV space.
    pub rotation: f32,
    /// Scale along U and V.
    pub scale: [f32; 2],
}

impl Default for UvTransform {
    fn default() -> Self {
        Self { offset: [0.0; 2], rotation: 0.0, scale: [1.0; 2] }
    }
}

impl UvTransform {
    /// The two rows of the 2x3 affine matrix (the extension's translation x rotation x scale).
    pub fn rows(&self) -> [[f32; 3]; 2] {
        let (s, c) = self.rotation.sin_cos();
        let [sx, sy] = self.scale;
        let [ox, oy] = self.offset;
        // The extension's rotation matrix has columns (cos, sin) and (-sin, cos).
        [[c * sx, -s * sy, ox], [s * sx, c * sy, oy]]
    }
}

/// Texture coordinate wrapping (glTF sampler `wrapS` / `wrapT`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum WrapMode {
    /// The coordinate wraps around.
    #[default]
    Repeat,
    /// The coordinate wraps around, mirrored every other repeat.
    MirroredRepeat,
    /// The coordinate is clamped to the edge texel.
    ClampToEdge,
}

/// Texel filtering.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Filter {
    /// The nearest texel.
    Nearest,
    /// Bilinear interpolation between texels.
    #[default]
    Linear,
}

/// How a texture is sampled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SamplerSettings {
    /// Wrapping of the U coordinate (`wrapS`).
    pub wrap_u: WrapMode,
    /// Wrapping of the V coordinate (`wrapT`).
    pub wrap_v: WrapMode,
    /// Filter when magnifying.
    pub mag_filter: Filter,
    /// Filter when minifying.
    pub min_filter: Filter,
    /// `None` samples only the top level.
    pub mipmap_filter: Option<Filter>,
}

impl Default for SamplerSettings {
    fn default() -> Self {
        Self {
            wrap_u: WrapMode::Repeat,
            wrap_v: WrapMode::Repeat,
            mag_filter: Filter::Linear,
            min_filter: Filter::Linear,
            mipmap_filter: Some(Filter::Linear),
        }
    }
}

/// One texture slot of a material: which texture, read with which UV set, sampler and transform.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct TextureSlot {
    /// `None` reads as a neutral texel (white; flat normal for the normal slot).
    pub texture: Option<TextureHandle>,
    /// 0 = TEXCOORD_0, 1 = TEXCOORD_1.
    pub uv_set: u32,
    /// How the texture is filtered and wrapped.
    pub sampler: SamplerSettings,
    /// The slot's `KHR_texture_transform`, applied to the UVs before sampling.
    pub transform: UvTransform,
}

/// A material's texture slots, in binding order ([`PbrMaterial::texture_slots`]), by the name
/// their WGSL variables have (`NAME_texture`, `NAME_sampler`).
pub const TEXTURE_SLOTS: [&str; 19] = [
    "base_color",
    "metallic_roughness",
    "normal",
    "occlusion",
    "emissive",
    "specular",
    "specular_color",
    "clearcoat",
    "clearcoat_roughness",
    "clearcoat_normal",
    "anisotropy",
    "iridescence",
    "iridescence_thickness",
    "sheen_color",
    "sheen_roughness",
    "transmission",
    "thickness",
    "diffuse_transmission",
    "diffuse_transmission_color",
];

/// The glTF 2.0 metallic-roughness material and the Khronos extensions this engine renders
/// (`KHR_materials_ior`, `_specular`, `_clearcoat`, `_anisotropy`, `_iridescence`, `_sheen`,
/// `_transmission`, `_volume`, `_dispersion`, `_diffuse_transmission`).
/// Factors multiply their textures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PbrMaterial {
    /// Linear RGB and alpha.
    pub base_color: [f32; 4],
    /// Metalness in [0, 1].
    pub metallic: f32,
    /// Perceptual roughness; the BRDF uses alpha = roughness².
    pub roughness: f32,
    /// Linear RGB.
    pub emissive: [f32; 3],
    /// `KHR_materials_emissive_strength` multiplier.
    pub emissive_strength: f32,
    /// Scale of the normal map's X and Y (glTF `normalTexture.scale`).
    pub normal_scale: f32,
    /// How much of the occlusion texture applies: 1 + strength x (occlusion - 1) (glTF `occlusionTexture.strength`).
    pub occlusion_strength: f32,
    /// How alpha is used: opaque, masked or blended.
    pub alpha_mode: AlphaMode,
    /// Draw back faces too, shaded with the normal flipped (back faces are culled otherwise).
    pub double_sided: bool,
    /// `KHR_materials_unlit`: the base colour is the output radiance, no lighting.
    pub unlit: bool,
    /// Strength of the dielectric's specular layer (`KHR_materials_specular`'s `specularFactor`,
    /// 1 by default; 0 leaves a Lambertian diffuse): it scales the dielectric's F0 and F90.
    pub specular: f32,
    /// Linear RGB tint of the dielectric's F0 (`KHR_materials_specular`'s
    /// `specularColorFactor`, white by default): F0 = min(((ior - 1) / (ior + 1))^2 x colour, 1).
    pub specular_color: [f32; 3],
    /// The dielectric's transmitted fraction (`KHR_materials_transmission`'s `transmissionFactor`,
    /// 0 by default): of the light its specular layer does not reflect, the part that passes
    /// through (the rest is diffuse). Without a volume ([`Self::thickness`] 0) the surface is
    /// thin-walled: light passes straight through, blurred by the roughness.
    pub transmission: f32,
    /// `KHR_materials_diffuse_transmission`'s `diffuseTransmissionFactor` (0 by default): of the
    /// dielectric's diffuse light, the fraction a Lambertian BTDF passes to the other side of the
    /// surface (leaves, paper, wax) instead of reflecting. [`Self::transmission`] takes
    /// precedence: this shares what it leaves.
    pub diffuse_transmission: f32,
    /// Linear RGB of the diffusely transmitted light (`diffuseTransmissionColorFactor`, white by
    /// default).
    pub diffuse_transmission_color: [f32; 3],
    /// `KHR_materials_volume`'s `thicknessFactor` (0, thin-walled, by default): above 0 the mesh
    /// bounds a volume that light refracts into, and this is its thickness under the surface
    /// in the mesh's own units (what the raster path's refraction travels).
    pub thickness: f32,
    /// The distance light travels in the volume before its colour is `attenuation_color`
    /// (`attenuationDistance`, infinite, no absorption, by default): Beer-Lambert absorption.
    pub attenuation_distance: f32,
    /// Linear RGB the volume leaves of white light after `attenuation_distance`
    /// (`attenuationColor`, white by default).
    pub attenuation_color: [f32; 3],
    /// `KHR_materials_dispersion`'s `dispersion` (0, none, by default): 20 / the Abbe number of
    /// the volume; its index of refraction differs by colour.
    pub dispersion: f32,
    /// Index of refraction (`KHR_materials_ior`, 1.5 by default): the dielectric's F0 is
    /// ((ior - 1) / (ior + 1))^2 and its interface (in the reference renderer) refracts by it.
    pub ior: f32,
    /// `KHR_materials_clearcoat`'s `clearcoatFactor`: the weight of a clear dielectric coat
    /// (index 1.5) over the whole material, 0 (no coat) by default.
    pub clearcoat: f32,
    /// The coat's perceptual roughness (`clearcoatRoughnessFactor`, 0 by default).
    pub clearcoat_roughness: f32,
    /// Scale of the coat's normal map's X and Y (`clearcoatNormalTexture.scale`).
    pub clearcoat_normal_scale: f32,
    /// `KHR_materials_anisotropy`'s `anisotropyStrength` (0, isotropic, by default): the alpha
    /// roughness along the anisotropy direction is mix(alpha, 1, strength^2).
    pub anisotropy_strength: f32,
    /// `anisotropyRotation`: the direction's angle from the tangent, counter-clockwise, radians.
    pub anisotropy_rotation: f32,
    /// `KHR_materials_iridescence`'s `iridescenceFactor` (0, none, by default): the weight of a
    /// thin dielectric film's interference on the Fresnel term.
    pub iridescence: f32,
    /// The film's index of refraction (`iridescenceIor`, 1.3 by default).
    pub iridescence_ior: f32,
    /// The film's thickness in nanometres where the thickness texture's G is 0
    /// (`iridescenceThicknessMinimum`, 100 by default).
    pub iridescence_thickness_min: f32,
    /// The film's thickness in nanometres where the thickness texture's G is 1, and everywhere
    /// without that texture (`iridescenceThicknessMaximum`, 400 by default).
    pub iridescence_thickness_max: f32,
    /// `KHR_materials_sheen`'s `sheenColorFactor`, linear RGB (black, no sheen, by default): the
    /// colour of a Charlie-distributed sheen over the material (velvet, cloth).
    pub sheen_color: [f32; 3],
    /// The sheen's perceptual roughness (`sheenRoughnessFactor`, 0 by default).
    pub sheen_roughness: f32,
    /// sRGB-encoded texture, sampled through an sRGB format.
    pub base_color_texture: TextureSlot,
    /// Linear; G = roughness, B = metalness.
    pub metallic_roughness_texture: TextureSlot,
    /// Linear tangent-space normal map.
    pub normal_texture: TextureSlot,
    /// Linear; R = occlusion.
    pub occlusion_texture: TextureSlot,
    /// sRGB-encoded texture.
    pub emissive_texture: TextureSlot,
    /// Linear; A = specular strength (`specularTexture`).
    pub specular_texture: TextureSlot,
    /// sRGB-encoded; RGB = specular colour (`specularColorTexture`).
    pub specular_color_texture: TextureSlot,
    /// Linear; R = clear coat factor (`clearcoatTexture`).
    pub clearcoat_texture: TextureSlot,
    /// Linear; G = clear coat roughness (`clearcoatRoughnessTexture`).
    pub clearcoat_roughness_texture: TextureSlot,
    /// Linear tangent-space normal map of the coat (`clearcoatNormalTexture`); without one the
    /// coat has the geometry's normal, not the base's normal map.
    pub clearcoat_normal_texture: TextureSlot,
    /// Linear; RG = the anisotropy direction in tangent space (x 2 - 1), B = strength
    /// (`anisotropyTexture`).
    pub anisotropy_texture: TextureSlot,
    /// Linear; R = iridescence factor (`iridescenceTexture`).
    pub iridescence_texture: TextureSlot,
    /// Linear; G = where the film's thickness lies between its minimum and maximum
    /// (`iridescenceThicknessTexture`).
    pub iridescence_thickness_texture: TextureSlot,
    /// sRGB-encoded; RGB = sheen colour (`sheenColorTexture`).
    pub sheen_color_texture: TextureSlot,
    /// Linear; A = sheen roughness (`sheenRoughnessTexture`).
    pub sheen_roughness_texture: TextureSlot,
    /// Linear; R = transmission (`transmissionTexture`).
    pub transmission_texture: TextureSlot,
    /// Linear; G = the volume's thickness, times its factor (`thicknessTexture`).
    pub thickness_texture: TextureSlot,
    /// Linear; A = diffuse transmission (`diffuseTransmissionTexture`).
    pub diffuse_transmission_texture: TextureSlot,
    /// sRGB-encoded; RGB = the diffusely transmitted light's colour
    /// (`diffuseTransmissionColorTexture`).
    pub diffuse_transmission_color_texture: TextureSlot,
}

impl Default for PbrMaterial {
    /// The glTF defaults: white, fully metallic and rough, no emission.
    fn default() -> Self {
        Self {
            base_color: [1.0; 4],
            metallic: 1.0,
            roughness: 1.0,
            emissive: [0.0; 3],
            emissive_strength: 1.0,
            normal_scale: 1.0,
            occlusion_strength: 1.0,
            alpha_mode: AlphaMode::Opaque,
            double_sided: false,
            unlit: false,
            specular: 1.0,
            specular_color: [1.0; 3],
            transmission: 0.0,
            diffuse_transmission: 0.0,
            diffuse_transmission_color: [1.0; 3],
            thickness: 0.0,
            attenuation_distance: f32::INFINITY,
            attenuation_color: [1.0; 3],
            dispersion: 0.0,
            ior: 1.5,
            clearcoat: 0.0,
            clearcoat_roughness: 0.0,
            clearcoat_normal_scale: 1.0,
            anisotropy_strength: 0.0,
            anisotropy_rotation: 0.0,
            iridescence: 0.0,
            iridescence_ior: 1.3,
            iridescence_thickness_min: 100.0,
            iridescence_thickness_max: 400.0,
            sheen_color: [0.0; 3],
            sheen_roughness: 0.0,
            base_color_texture: TextureSlot::default(),
            metallic_roughness_texture: TextureSlot::default(),
            normal_texture: TextureSlot::default(),
            occlusion_texture: TextureSlot::default(),
            emissive_texture: TextureSlot::default(),
            specular_texture: TextureSlot::default(),
            specular_color_texture: TextureSlot::default(),
            clearcoat_texture: TextureSlot::default(),
            clearcoat_roughness_texture: TextureSlot::default(),
            clearcoat_normal_texture: TextureSlot::default(),
            anisotropy_texture: TextureSlot::default(),
            iridescence_texture: TextureSlot::default(),
            iridescence_thickness_texture: TextureSlot::default(),
            sheen_color_texture: TextureSlot::default(),
            sheen_roughness_texture: TextureSlot::default(),
            transmission_texture: TextureSlot::default(),
            thickness_texture: TextureSlot::default(),
            diffuse_transmission_texture: TextureSlot::default(),
            diffuse_transmission_color_texture: TextureSlot::default(),
        }
    }
}

impl PbrMaterial {
    /// An untextured material with the given factors.
    pub fn with_factors(base_color: [f32; 3], metallic: f32, roughness: f32) -> Self {
        Self { base_color: [base_color[0], base_color[1], base_color[2], 1.0], metallic, roughness, ..Self::default() }
    }

    /// The textures this material reads, in binding order ([`TEXTURE_SLOTS`] names them).
    pub fn texture_slots(&self) -> [&TextureSlot; TEXTURE_SLOTS.len()] {
        [
            &self.base_color_texture,
            &self.metallic_roughness_texture,
            &self.normal_texture,
            &self.occlusion_texture,
            &self.emissive_texture,
            &self.specular_texture,
            &self.specular_color_texture,
            &self.clearcoat_texture,
            &self.clearcoat_roughness_texture,
            &self.clearcoat_normal_texture,
            &self.anisotropy_texture,
            &self.iridescence_texture,
            &self.iridescence_thickness_texture,
            &self.sheen_color_texture,
            &self.sheen_roughness_texture,
            &self.transmission_texture,
            &self.thickness_texture,
            &self.diffuse_transmission_texture,
            &self.diffuse_transmission_color_texture,
        ]
    }

    /// The texture slots, mutable, in the order of [`Self::texture_slots`].
    pub fn texture_slots_mut(&mut self) -> [&mut TextureSlot; TEXTURE_SLOTS.len()] {
        [
            &mut self.base_color_texture,
            &mut self.metallic_roughness_texture,
            &mut self.normal_texture,
            &mut self.occlusion_texture,
            &mut self.emissive_texture,
            &mut self.specular_texture,
            &mut self.specular_color_texture,
            &mut self.clearcoat_texture,
            &mut self.clearcoat_roughness_texture,
            &mut self.clearcoat_normal_texture,
            &mut self.anisotropy_texture,
            &mut self.iridescence_texture,
            &mut self.iridescence_thickness_texture,
            &mut self.sheen_color_texture,
            &mut self.sheen_roughness_texture,
            &mut self.transmission_texture,
            &mut self.thickness_texture,
            &mut self.diffuse_transmission_texture,
            &mut self.diffuse_transmission_color_texture,
        ]
    }

    /// Whether the material has a clear coat (`KHR_materials_clearcoat` with a factor above 0):
    /// the PBR pipeline variant with the coat's lobe.
    pub fn has_clearcoat(&self) -> bool {
        self.clearcoat > 0.0
    }

    /// Whether the material is anisotropic (`KHR_materials_anisotropy` with a strength above
    /// 0): the PBR pipeline variant with the anisotropic specular lobe.
    pub fn has_anisotropy(&self) -> bool {
        self.anisotropy_strength > 0.0
    }

    /// Whether the material is iridescent (`KHR_materials_iridescence` with a factor above 0):
    /// the PBR pipeline variant with the thin film's Fresnel.
    pub fn has_iridescence(&self) -> bool {
        self.iridescence > 0.0
    }

    /// Whether the material has a sheen (`KHR_materials_sheen` with a colour above black): the
    /// PBR pipeline variant with the sheen's lobe and its albedo scaling.
    pub fn has_sheen(&self) -> bool {
        self.sheen_color.iter().any(|&c| c > 0.0)
    }

    /// Whether the material transmits (`KHR_materials_transmission` with a factor above 0): the
    /// PBR pipeline variant that samples the opaque scene behind it, drawn after the opaque
    /// geometry.
    pub fn has_transmission(&self) -> bool {
        self.transmission > 0.0
    }

    /// Whether the material transmits diffusely (`KHR_materials_diffuse_transmission` with a
    /// factor above 0): the PBR pipeline variant with the Lambertian BTDF, lit from behind.
    pub fn has_diffuse_transmission(&self) -> bool {
        self.diffuse_transmission > 0.0
    }

    /// Whether the material bounds a volume (`KHR_materials_volume` with a thickness above 0):
    /// light refracts into it and is absorbed along its way; thin-walled otherwise.
    pub fn has_volume(&self) -> bool {
        self.thickness > 0.0
    }
}
