//! CPU-side textures and the 2x2 box-filter mip chain built before upload (how a texture is
//! sampled is part of the material's [`crate::ecs::TextureSlot`]).

/// One level of a mip chain: size and RGBA8 texels.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MipLevel {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Row-major RGBA8, `width * height * 4` bytes.
    pub rgba8: Vec<u8>,
}

/// An 8-bit RGBA image ready for upload, with the levels below it when already built (else the
/// renderer builds them at upload).
#[derive(Clone, Debug, PartialEq)]
pub struct TextureData {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Row-major RGBA8, `width * height * 4` bytes.
    pub rgba8: Vec<u8>,
    /// True for colour data stored sRGB-encoded (base colour, emissive): sampled through an sRGB
    /// format so shaders read linear values.
    pub srgb: bool,
    /// Levels 1.. of the mip chain ([`TextureData::mip_chain`]); empty = not built yet.
    pub mips: Vec<MipLevel>,
}

impl TextureData {
    /// A 1x1 texture of one texel.
    pub fn solid(rgba: [u8; 4], srgb: bool) -> Self {
        Self { width: 1, height: 1, rgba8: rgba.to_vec(), srgb, mips: Vec::new() }
    }

    /// An image without its mip chain.
    pub fn new(width: u32, height: u32, rgba8: Vec<u8>, srgb: bool) -> Self {
        Self { width, height, rgba8, srgb, mips: Vec::new() }
    }

    /// Number of levels in a full mip chain for this size.
    pub fn full_mip_count(&self) -> u32 {
        32 - self.width.max(self.height).max(1).leading_zeros()
    }

    /// This image halved (through its mip chain) until neither side exceeds `max`.
    pub fn fit_within(mut self, max: u32) -> Self {
        if self.width <= max && self.height <= max {
            return self;
        }
        self.build_mips();
        let srgb = self.srgb;
        let mut levels = std::mem::take(&mut self.mips).into_iter();
        while self.width > max || self.height > max {
            let Some(level) = levels.next() else { break };
            self = TextureData::new(level.width, level.height, level.rgba8, srgb);
        }
        self.mips = levels.collect();
        self
    }

    /// This metallic-roughness image (roughness in G, metalness in B; glTF leaves R unused) with
    /// `occlusion`'s R in its R channel: the "ORM" layout many exporters write, so one sample
    /// reads all three. `None` unless both are linear data of the same size. Its mips equal the
    /// two images' own, channel for channel: the box filter of linear data is per channel.
    pub fn with_occlusion(&self, occlusion: &TextureData) -> Option<TextureData> {
        let texels = self.width as usize * self.height as usize * 4;
        if self.srgb
            || occlusion.srgb
            || (self.width, self.height) != (occlusion.width, occlusion.height)
            || self.rgba8.len() != texels
            || occlusion.rgba8.len() != texels
        {
            return None;
        }
        let mut rgba8 = self.rgba8.clone();
        for (texel, ao) in rgba8.chunks_exact_mut(4).zip(occlusion.rgba8.chunks_exact(4)) {
            texel[0] = ao[0];
        }
        Some(TextureData::new(self.width, self.height, rgba8, false))
    }

    /// Builds the mip chain into [`Self::mips`] unless it is there already.
    pub fn build_mips(&mut self) {
        if self.mips.len() + 1 != self.full_mip_count() as usize {
            self.mips = self.mip_chain();
        }
    }

    /// Levels 1.. of the mip chain, each a 2x2 box filter of the one above (a level is half the
    /// size rounded down, so an odd size leaves its last row/column out; a side of 1 stays 1).
    /// sRGB colour is averaged in linear light, alpha and linear data as stored.
    pub fn mip_chain(&self) -> Vec<MipLevel> {
        let mut levels: Vec<MipLevel> = Vec::new();
        let (mut w, mut h) = (self.width as usize, self.height as usize);
        if w == 0 || h == 0 || self.rgba8.len() < w * h * 4 {
            return levels;
        }
        while w > 1 || h > 1 {
            let src = levels.last().map(|l| l.rgba8.as_slice()).unwrap_or(&self.rgba8);
            let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
            let mut dst = vec![0u8; nw * nh * 4];
            for (y, out) in dst.chunks_exact_mut(nw * 4).enumerate() {
                let row0 = &src[(2 * y).min(h - 1) * w * 4..][..w * 4];
                let row1 = &src[(2 * y + 1).min(h - 1) * w * 4..][..w * 4];
                if self.srgb { box_row_srgb(row0, row1, out, w) } else { box_row_linear(row0, row1, out, w) }
            }
            levels.push(MipLevel { width: nw as u32, height: nh as u32, rgba8: dst });
            (w, h) = (nw, nh);
        }
        levels
    }
}

/// Calls `f` with each 2x2 block of two RGBA8 rows `w` texels wide (two texels side by side,
/// 8 bytes, from each row) and its output texel; a 1-texel-wide row uses its texel twice.
#[inline(always)]
fn for_each_block(row0: &[u8], row1: &[u8], out: &mut [u8], w: usize, mut f: impl FnMut(&[u8], &[u8], &mut [u8])) {
    if w == 1 {
        let twice = |row: &[u8]| [row[0], row[1], row[2], row[3], row[0], row[1], row[2], row[3]];
        f(&twice(row0), &twice(row1), &mut out[..4]);
        return;
    }
    for ((a, b), texel) in row0.chunks_exact(8).zip(row1.chunks_exact(8)).zip(out.chunks_exact_mut(4)) {
        f(a, b, texel);
    }
}

/// One output row of linear data: the rounded mean of each 2x2 block, per channel.
fn box_row_linear(row0: &[u8], row1: &[u8], out: &mut [u8], w: usize) {
    for_each_block(row0, row1, out, w, |a, b, texel| {
        for c in 0..4 {
            let sum = a[c] as u16 + a[c + 4] as u16 + b[c] as u16 + b[c + 4] as u16;
            texel[c] = ((sum + 2) >> 2) as u8;
        }
    });
}

/// One output row of sRGB colour: RGB averaged in linear light (16-bit fixed point), alpha as stored.
fn box_row_srgb(row0: &[u8], row1: &[u8], out: &mut [u8], w: usize) {
    let (decode, encode) = (&*SRGB_DECODE, &SRGB_ENCODE[..]);
    for_each_block(row0, row1, out, w, |a, b, texel| {
        for c in 0..3 {
            let sum = decode[a[c] as usize] as u32
                + decode[a[c + 4] as usize] as u32
                + decode[b[c] as usize] as u32
                + decode[b[c + 4] as usize] as u32;
            // sum / 4 is the mean in 1/65535 steps; the table has one entry per 4 of those.
            texel[c] = encode[((sum + 8) >> 4) as usize];
        }
        let alpha = a[3] as u16 + a[7] as u16 + b[3] as u16 + b[7] as u16;
        texel[3] = ((alpha + 2) >> 2) as u8;
    });
}

/// sRGB EOTF for each 8-bit value, in linear 1/65535 steps.
static SRGB_DECODE: std::sync::LazyLock<[u16; 256]> = std::sync::LazyLock::new(|| {
    std::array::from_fn(|i| (crate::color::srgb_to_linear(i as f32 / 255.0) * 65535.0 + 0.5) as u16)
});

/// Entries of the linear-to-sRGB table, one per 4/65535 of linear light: fine enough that the
/// steepest part of the curve (12.92x near black) stays within a fifth of an 8-bit step.
const SRGB_ENCODE_STEPS: usize = ((4 * 65535 + 8) >> 4) + 1;

/// Linear light in `SRGB_ENCODE_STEPS` steps to the nearest 8-bit sRGB value.
static SRGB_ENCODE: std::sync::LazyLock<Vec<u8>> = std::sync::LazyLock::new(|| {
    (0..SRGB_ENCODE_STEPS)
        .map(|i| {
            let v = (i as f32 * 4.0 / 65535.0).min(1.0);
            (crate::color::linear_to_srgb(v) * 255.0 + 0.5) as u8
        })
        .collect()
});
