//! CPU-side textures and sampler settings, and the 2x2 box-filter mip chain built before upload.

/// Texture coordinate wrapping (glTF sampler `wrapS` / `wrapT`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum WrapMode {
    #[default]
    Repeat,
    MirroredRepeat,
    ClampToEdge,
}

/// Texel filtering.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Filter {
    Nearest,
    #[default]
    Linear,
}

/// How a texture is sampled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SamplerSettings {
    pub wrap_u: WrapMode,
    pub wrap_v: WrapMode,
    pub mag_filter: Filter,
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

/// An 8-bit RGBA image ready for upload; the renderer adds its full mip chain.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureData {
    pub width: u32,
    pub height: u32,
    /// Row-major RGBA8, `width * height * 4` bytes.
    pub rgba8: Vec<u8>,
    /// True for colour data stored sRGB-encoded (base colour, emissive): sampled through an sRGB
    /// format so shaders read linear values.
    pub srgb: bool,
}

impl TextureData {
    /// A 1x1 texture of one texel.
    pub fn solid(rgba: [u8; 4], srgb: bool) -> Self {
        Self { width: 1, height: 1, rgba8: rgba.to_vec(), srgb }
    }

    /// Number of levels in a full mip chain for this size.
    pub fn full_mip_count(&self) -> u32 {
        32 - self.width.max(self.height).max(1).leading_zeros()
    }

    /// Level `level` (>= 1) of the mip chain, or `None` when the chain is shorter.
    pub fn mip_chain_level(&self, level: usize) -> Option<(u32, u32, Vec<u8>)> {
        self.mip_chain().into_iter().nth(level.checked_sub(1)?)
    }

    /// The mip chain below level 0, each level a 2x2 box filter of the one above (odd sizes
    /// clamp the last row/column). sRGB data is averaged in linear light.
    pub fn mip_chain(&self) -> Vec<(u32, u32, Vec<u8>)> {
        let mut levels = Vec::new();
        let (mut w, mut h) = (self.width, self.height);
        let mut src: std::borrow::Cow<[u8]> = std::borrow::Cow::Borrowed(&self.rgba8);
        while w > 1 || h > 1 {
            let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
            let mut dst = vec![0u8; (nw * nh * 4) as usize];
            for y in 0..nh {
                for x in 0..nw {
                    for c in 0..4 {
                        let texel = |sx: u32, sy: u32| {
                            let (sx, sy) = (sx.min(w - 1), sy.min(h - 1));
                            let v = src[((sy * w + sx) * 4 + c) as usize];
                            if self.srgb && c < 3 { SRGB_TO_LINEAR[v as usize] } else { v as f32 / 255.0 }
                        };
                        let avg = 0.25
                            * (texel(2 * x, 2 * y)
                                + texel(2 * x + 1, 2 * y)
                                + texel(2 * x, 2 * y + 1)
                                + texel(2 * x + 1, 2 * y + 1));
                        let encoded = if self.srgb && c < 3 { linear_to_srgb(avg) } else { avg };
                        dst[((y * nw + x) * 4 + c) as usize] = (encoded * 255.0 + 0.5).clamp(0.0, 255.0) as u8;
                    }
                }
            }
            levels.push((nw, nh, dst.clone()));
            src = std::borrow::Cow::Owned(dst);
            (w, h) = (nw, nh);
        }
        levels
    }
}

/// sRGB EOTF lookup for 8-bit values.
static SRGB_TO_LINEAR: std::sync::LazyLock<[f32; 256]> =
    std::sync::LazyLock::new(|| std::array::from_fn(|i| crate::reference::color::srgb_to_linear(i as f32 / 255.0)));

fn linear_to_srgb(v: f32) -> f32 {
    crate::reference::color::linear_to_srgb(v)
}
