//! The bake's disk cache: one file per (source content, settings), named by their 64-bit hash.
//! An entry is trusted only if its magic, version, key, settings, every length and the trailing
//! checksum match; anything else is reported and baked again (then overwritten).
//!
//! Layout (little-endian): magic `PBRIBL` + version u16 | key u64 | settings (32 bytes) |
//! procedural-sky flag u32 | radiance scale f32 | SH 27 x f32 | specular mips, irradiance, LUT, sheen mips
//! (f16 RGBA, sizes implied by the settings) | the skybox's panorama: width u32, height u32 (0, 0 for none), its
//! mips (f16 RGBA, sizes implied) | checksum u64 of everything before it.

use std::path::{Path, PathBuf};

use super::{BakedIbl, IblSettings};
use crate::error::{EngineError, Result};

/// Bumped whenever the bake's output for the same input changes.
pub const FORMAT_VERSION: u16 = 4;
const MAGIC: &[u8; 6] = b"PBRIBL";

/// A 64-bit FNV-1a over 8-byte words with a final avalanche (splitmix64): fast enough to hash
/// a panorama on every start (~1 ms per MB), and only used to tell contents apart, not for security.
#[derive(Clone, Debug)]
pub struct Hasher {
    state: u64,
}

impl Default for Hasher {
    fn default() -> Self {
        Self::new()
    }
}

impl Hasher {
    /// A hasher with nothing written yet (state: the FNV-1a 64-bit offset basis).
    pub fn new() -> Self {
        Self { state: 0xcbf2_9ce4_8422_2325 }
    }

    /// Feeds `bytes` (as little-endian 8-byte words, then the remaining bytes, then the length),
    /// so that a sequence of writes hashes differently from the same bytes split otherwise.
    pub fn write(&mut self, bytes: &[u8]) {
        const PRIME: u64 = 0x0000_0100_0000_01b3;
        let mut words = bytes.chunks_exact(8);
        for word in &mut words {
            let w = u64::from_le_bytes(word.try_into().unwrap_or([0; 8]));
            self.state = (self.state ^ w).wrapping_mul(PRIME);
        }
        for &b in words.remainder() {
            self.state = (self.state ^ b as u64).wrapping_mul(PRIME);
        }
        // The length separates "ab" + "c" from "a" + "bc".
        self.state = (self.state ^ bytes.len() as u64).wrapping_mul(PRIME);
    }

    /// The hash of everything written so far; the hasher is left as it is and can go on.
    pub fn finish(&self) -> u64 {
        let mut z = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
}

/// The cache file for `key` in `dir`.
pub fn entry_path(dir: &Path, key: u64) -> PathBuf {
    dir.join(format!("{key:016x}.iblcache"))
}

/// The default cache folder: `$PBR_IBL_CACHE`, else `pbr-lab/ibl` in the platform's cache folder
/// ([`dirs::cache_dir`]: `$XDG_CACHE_HOME` when it is absolute, else `~/.cache` on Linux;
/// `~/Library/Caches` on macOS; `%LOCALAPPDATA%` on Windows); `None` when the platform has none.
pub fn default_dir() -> Option<PathBuf> {
    if let Some(dir) = std::env::var_os("PBR_IBL_CACHE") {
        return Some(PathBuf::from(dir));
    }
    Some(dirs::cache_dir()?.join("pbr-lab").join("ibl"))
}

/// Texels (f16 words) of each specular mip, the irradiance cube, the LUT and each sheen mip.
fn expected_texels(settings: &IblSettings) -> (Vec<usize>, usize, usize, Vec<usize>) {
    let cube = |size: u32| 6 * 4 * (size as usize).pow(2);
    let mips = (0..settings.specular_mips).map(|m| cube(settings.specular_mip_size(m))).collect();
    let sheen = (0..settings.specular_mips).map(|m| cube(settings.sheen_mip_size(m))).collect();
    (mips, cube(settings.irradiance_size), 4 * (settings.lut_size as usize).pow(2), sheen)
}

/// Serialises `baked` under `key`.
pub fn encode(key: u64, baked: &BakedIbl) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&key.to_le_bytes());
    out.extend_from_slice(&baked.settings.key_bytes());
    out.extend_from_slice(&(baked.procedural_sky as u32).to_le_bytes());
    out.extend_from_slice(&baked.radiance_scale.to_le_bytes());
    for c in baked.sh.iter().flatten() {
        out.extend_from_slice(&c.to_le_bytes());
    }
    for data in baked.specular.iter().chain([&baked.irradiance, &baked.lut]).chain(&baked.sheen) {
        out.extend_from_slice(bytemuck::cast_slice(data));
    }
    let (w, h) = baked.sky_panorama.as_ref().map_or((0, 0), |p| (p.width, p.height));
    out.extend_from_slice(&w.to_le_bytes());
    out.extend_from_slice(&h.to_le_bytes());
    for data in baked.sky_panorama.iter().flat_map(|p| p.mips.iter()) {
        out.extend_from_slice(bytemuck::cast_slice(data));
    }
    let mut hasher = Hasher::new();
    hasher.write(&out);
    out.extend_from_slice(&hasher.finish().to_le_bytes());
    out
}

/// Parses an entry, or says why it cannot be trusted.
pub fn decode(bytes: &[u8], key: u64, settings: &IblSettings) -> std::result::Result<BakedIbl, String> {
    let header = MAGIC.len() + 2 + 8 + 32 + 4 + 4 + 27 * 4;
    if bytes.len() < header + 8 {
        return Err(format!("{} bytes is too short", bytes.len()));
    }
    let (body, checksum) = bytes.split_at(bytes.len() - 8);
    let mut hasher = Hasher::new();
    hasher.write(body);
    if hasher.finish().to_le_bytes() != checksum {
        return Err("checksum mismatch (corrupt)".into());
    }
    if &body[..6] != MAGIC || body[6..8] != FORMAT_VERSION.to_le_bytes() {
        return Err("not a cache entry of this version".into());
    }
    if body[8..16] != key.to_le_bytes() || body[16..48] != settings.key_bytes()[..] {
        return Err("made for another source or other settings".into());
    }
    let procedural_sky = body[48..52] != [0; 4];
    let radiance_scale = f32::from_le_bytes([body[52], body[53], body[54], body[55]]);
    if !(radiance_scale.is_finite() && radiance_scale > 0.0) {
        return Err(format!("radiance scale {radiance_scale} is not a positive number"));
    }
    let floats: Vec<f32> = bytemuck::pod_collect_to_vec(&body[56..56 + 27 * 4]);
    let sh = std::array::from_fn(|k| [floats[k * 3], floats[k * 3 + 1], floats[k * 3 + 2]]);
    let (mips, irradiance, lut, sheen) = expected_texels(settings);
    let total: usize = mips.iter().chain(&sheen).sum::<usize>() + irradiance + lut;
    let data = &body[header..];
    if data.len() < total * 2 + 8 {
        return Err(format!("{} data bytes, expected at least {}", data.len(), total * 2 + 8));
    }
    let (data, panorama) = data.split_at(total * 2);
    let sky_panorama = decode_panorama(panorama)?;
    let mut offset = 0;
    let mut take = |count: usize| {
        let slice: Vec<u16> = bytemuck::pod_collect_to_vec(&data[offset..offset + count * 2]);
        offset += count * 2;
        slice
    };
    let specular = mips.iter().map(|&n| take(n)).collect();
    let irradiance = take(irradiance);
    let lut = take(lut);
    let sheen = sheen.iter().map(|&n| take(n)).collect();
    Ok(BakedIbl {
        settings: *settings,
        specular,
        sheen,
        irradiance,
        lut,
        sh,
        procedural_sky,
        radiance_scale,
        sky_panorama,
    })
}

/// The skybox's panorama section: its size, then its mips (each half the one before, down to
/// one texel high or wide), or none for a size of 0 x 0.
fn decode_panorama(bytes: &[u8]) -> std::result::Result<Option<std::sync::Arc<super::SkyPanorama>>, String> {
    let word = |i: usize| u32::from_le_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    let (width, height) = (word(0), word(4));
    let data = &bytes[8..];
    if (width, height) == (0, 0) {
        return if data.is_empty() { Ok(None) } else { Err(format!("{} bytes after the maps", data.len())) };
    }
    if width == 0 || height == 0 || width > super::SkyPanorama::MAX_WIDTH || height > 16384 {
        return Err(format!("a sky panorama of {width}x{height}"));
    }
    let mut sizes = vec![(width as usize, height as usize)];
    while let Some(&(w, h)) = sizes.last().filter(|(w, h)| *w > 1 && *h > 1) {
        sizes.push((w / 2, h / 2));
    }
    let expected: usize = sizes.iter().map(|(w, h)| w * h * 8).sum();
    if data.len() != expected {
        return Err(format!("{} sky panorama bytes, expected {expected}", data.len()));
    }
    let mut offset = 0;
    let mips = sizes
        .iter()
        .map(|(w, h)| {
            let n = w * h * 8;
            let mip: Vec<u16> = bytemuck::pod_collect_to_vec(&data[offset..offset + n]);
            offset += n;
            mip
        })
        .collect();
    Ok(Some(std::sync::Arc::new(super::SkyPanorama { width, height, mips })))
}

/// The entry at `path` if it exists and is valid; a bad one is reported (and later replaced).
pub fn load(path: &Path, key: u64, settings: &IblSettings) -> Option<BakedIbl> {
    let bytes = std::fs::read(path).ok()?;
    match decode(&bytes, key, settings) {
        Ok(baked) => Some(baked),
        Err(why) => {
            log::warn!("{}: IBL cache entry ignored and rebuilt: {why}", path.display());
            None
        }
    }
}

/// Writes the entry atomically (a temporary file renamed into place), creating the folder.
pub fn store(path: &Path, key: u64, baked: &BakedIbl) -> Result<()> {
    let io = |error| EngineError::Io { path: path.to_path_buf(), error };
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, encode(key, baked)).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}
