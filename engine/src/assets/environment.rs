//! Where image-based lighting comes from ([`EnvironmentSource`]: the procedural sky, a colour, a
//! panorama or six faces), and the HDR/EXR readers behind panorama and face sources. (How the
//! skybox and the sky look is in [`crate::settings`].)

use std::path::{Path, PathBuf};

use crate::error::{EngineError, Result};
use crate::settings::ProceduralSky;

/// Where image-based lighting comes from. Every source becomes the same thing, a cube map with a
/// full mip chain, before the bake ([`crate::ibl`]).
#[derive(Clone, Debug, PartialEq)]
pub enum EnvironmentSource {
    /// The procedural sky's gradient (without the sun disc: the directional light is the sun).
    Sky(ProceduralSky),
    /// The same linear radiance in every direction (`white` = 1.0, the furnace test's light).
    Uniform([f32; 3]),
    /// An equirectangular panorama, `.hdr` (Radiance RGBE) or `.exr` (OpenEXR, half or float).
    Panorama(PathBuf),
    /// Six face images named by a path pattern containing `{face}`, which is replaced by
    /// `px nx py ny pz nz` or, when those files do not exist, `right left top bottom front back`
    /// (the same order: +X -X +Y -Y +Z -Z; "front" is +Z). Faces are `.hdr`, `.exr` or `.png`,
    /// square and of one size, oriented as [`crate::ibl::convention`] describes.
    Faces(String),
}

impl EnvironmentSource {
    /// Parses the command-line form: `sky`, `white`, `R,G,B`, a panorama path or a `{face}` pattern.
    pub fn parse(text: &str) -> std::result::Result<Self, String> {
        let text = text.trim();
        match text {
            "" => return Err("empty environment".into()),
            "sky" => return Ok(Self::Sky(ProceduralSky::default())),
            "white" => return Ok(Self::Uniform([1.0; 3])),
            _ => {}
        }
        if text.contains("{face}") {
            return Ok(Self::Faces(text.to_string()));
        }
        let parts: Vec<&str> = text.split(',').collect();
        if parts.len() == 3 && parts.iter().all(|p| p.trim().parse::<f32>().is_ok()) {
            let mut rgb = [0.0f32; 3];
            for (slot, part) in rgb.iter_mut().zip(parts) {
                *slot = part.trim().parse().unwrap_or(0.0);
            }
            if rgb.iter().any(|c| !c.is_finite() || *c < 0.0) {
                return Err(format!("'{text}': colour components must be finite and non-negative"));
            }
            return Ok(Self::Uniform(rgb));
        }
        Ok(Self::Panorama(PathBuf::from(text)))
    }

    /// The command-line form [`EnvironmentSource::parse`] reads back (the procedural sky's own
    /// parameters are not part of it: `sky` is always the default sky).
    pub fn to_text(&self) -> String {
        match self {
            Self::Sky(_) => "sky".into(),
            Self::Uniform([r, g, b]) => format!("{r},{g},{b}"),
            Self::Panorama(path) => path.display().to_string(),
            Self::Faces(pattern) => pattern.clone(),
        }
    }

    /// A short name for logs and the viewer.
    pub fn describe(&self) -> String {
        match self {
            Self::Sky(_) => "procedural sky".into(),
            Self::Uniform([r, g, b]) => format!("uniform {r},{g},{b}"),
            Self::Panorama(path) => path.display().to_string(),
            Self::Faces(pattern) => pattern.clone(),
        }
    }
}

/// Face names substituted for `{face}`, in layer order (+X -X +Y -Y +Z -Z).
pub const FACE_NAMES: [&str; 6] = ["px", "nx", "py", "ny", "pz", "nz"];
/// The alternative names, same order.
pub const FACE_NAMES_LONG: [&str; 6] = ["right", "left", "top", "bottom", "front", "back"];

/// Largest panorama used as is; larger ones are box-filtered down by a whole factor (with a warning).
pub const MAX_PANORAMA: (u32, u32) = (8192, 4096);
/// Largest image the loader decodes at all (the largest panoramas published, 16k x 8k).
pub const MAX_DECODED: (u32, u32) = (16384, 8192);

/// A linear HDR image on the CPU: RGBA f32, row-major, top row first, `layers` images stacked
/// (1 for a panorama, 6 for cube faces).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct HdrImage {
    /// Width of each layer in pixels.
    pub width: u32,
    /// Height of each layer in pixels.
    pub height: u32,
    /// Number of layers (1 for a panorama, 6 for cube faces).
    pub layers: u32,
    /// Linear RGBA, `width * height * layers * 4` floats.
    pub rgba: Vec<f32>,
}

impl HdrImage {
    /// Replaces non-finite and negative channel values with 0 and returns how many it replaced.
    pub fn sanitize(&mut self) -> usize {
        let mut count = 0;
        for (i, v) in self.rgba.iter_mut().enumerate() {
            if i % 4 != 3 && !(v.is_finite() && *v >= 0.0) {
                *v = 0.0;
                count += 1;
            }
        }
        count
    }

    /// The largest colour channel value.
    pub fn max_value(&self) -> f32 {
        self.rgba.chunks_exact(4).fold(0.0f32, |m, p| m.max(p[0]).max(p[1]).max(p[2]))
    }

    /// A box-filtered copy `factor` times smaller in each dimension (whole pixels only).
    pub(crate) fn downscaled(&self, factor: u32) -> Self {
        let (w, h) = (self.width / factor, self.height / factor);
        let mut rgba = vec![0.0f32; (w * h * 4 * self.layers) as usize];
        let scale = 1.0 / (factor * factor) as f32;
        for layer in 0..self.layers {
            for y in 0..h {
                for x in 0..w {
                    let out = (((layer * h + y) * w + x) * 4) as usize;
                    for dy in 0..factor {
                        for dx in 0..factor {
                            let sx = x * factor + dx;
                            let sy = y * factor + dy;
                            let i = (((layer * self.height + sy) * self.width + sx) * 4) as usize;
                            for c in 0..4 {
                                rgba[out + c] += self.rgba[i + c] * scale;
                            }
                        }
                    }
                }
            }
        }
        Self { width: w, height: h, layers: self.layers, rgba }
    }
}

fn env_error(path: &Path, message: impl Into<String>) -> EngineError {
    EngineError::Environment { path: path.to_path_buf(), message: message.into() }
}

/// Rejects sizes that are zero, over [`MAX_DECODED`], or more than `file_len` bytes could encode
/// at `max_pixels_per_byte` (the format's best compression), before anything is allocated.
fn check_declared_size(path: &Path, width: u64, height: u64, file_len: usize, max_pixels_per_byte: u64) -> Result<()> {
    if width == 0 || height == 0 {
        return Err(env_error(path, format!("image size {width}x{height} is empty")));
    }
    if width > MAX_DECODED.0 as u64 || height > MAX_DECODED.1 as u64 {
        return Err(env_error(
            path,
            format!("image size {width}x{height} is over the {}x{} limit", MAX_DECODED.0, MAX_DECODED.1),
        ));
    }
    if width * height > (file_len as u64).saturating_mul(max_pixels_per_byte) {
        return Err(env_error(
            path,
            format!("header declares {width}x{height} pixels, more than a {file_len}-byte file can hold"),
        ));
    }
    Ok(())
}

/// Reads a panorama or face image: `.hdr`, `.exr`, or (faces only) `.png`, from `bytes` (the
/// file's content; `path` names it in errors). Values are linear; non-finite and negative
/// texels are zeroed with a warning; images over [`MAX_PANORAMA`] are downscaled with a warning.
pub fn decode_hdr_image(path: &Path, bytes: &[u8]) -> Result<HdrImage> {
    let ext = path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).unwrap_or_default();
    let decoded = std::panic::catch_unwind(|| match ext.as_str() {
        "hdr" => decode_radiance(path, bytes),
        "exr" => decode_openexr(path, bytes),
        "png" => decode_png(path, bytes),
        _ => Err(env_error(path, "unsupported environment format (use .hdr or .exr)")),
    })
    .map_err(|_| env_error(path, "the image decoder failed on malformed data"))?;
    let mut image = decoded?;
    let zeroed = image.sanitize();
    if zeroed > 0 {
        log::warn!("{}: {zeroed} non-finite or negative channel values set to 0", path.display());
    }
    let factor = (image.width.div_ceil(MAX_PANORAMA.0)).max(image.height.div_ceil(MAX_PANORAMA.1));
    if factor > 1 {
        log::warn!(
            "{}: {}x{} is over {}x{}; downscaled by {factor}",
            path.display(),
            image.width,
            image.height,
            MAX_PANORAMA.0,
            MAX_PANORAMA.1
        );
        image = image.downscaled(factor);
    }
    Ok(image)
}

fn rgb_to_rgba(rgb: &[f32]) -> Vec<f32> {
    let mut rgba = Vec::with_capacity(rgb.len() / 3 * 4);
    for p in rgb.chunks_exact(3) {
        rgba.extend_from_slice(&[p[0], p[1], p[2], 1.0]);
    }
    rgba
}

fn decode_radiance(path: &Path, bytes: &[u8]) -> Result<HdrImage> {
    use image::ImageDecoder;
    let decoder = image::codecs::hdr::HdrDecoder::new(std::io::Cursor::new(bytes))
        .map_err(|e| env_error(path, format!("not a Radiance HDR file: {e}")))?;
    let (width, height) = decoder.dimensions();
    // Run-length encoding spends at least 2 bytes per 127 equal channel values: ~16 pixels a byte.
    check_declared_size(path, width as u64, height as u64, bytes.len(), 16)?;
    let mut rgb = vec![0.0f32; width as usize * height as usize * 3];
    decoder
        .read_image(bytemuck::cast_slice_mut(&mut rgb))
        .map_err(|e| env_error(path, format!("Radiance HDR data: {e}")))?;
    Ok(HdrImage { width, height, layers: 1, rgba: rgb_to_rgba(&rgb) })
}

fn decode_openexr(path: &Path, bytes: &[u8]) -> Result<HdrImage> {
    use exr::prelude::*;
    let meta = exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(bytes), false)
        .map_err(|e| env_error(path, format!("not a readable OpenEXR file: {e}")))?;
    let header = meta.headers.first().ok_or_else(|| env_error(path, "OpenEXR file has no layers"))?;
    let size = header.layer_size;
    let bytes_per_pixel: u64 = header.channels.list.iter().map(|c| c.sample_type.bytes_per_sample() as u64).sum();
    // Deflate compresses at most ~1032:1, the best any OpenEXR codec reaches.
    let pixels_per_byte = (1100 / bytes_per_pixel.max(1)).max(1);
    check_declared_size(path, size.width() as u64, size.height() as u64, bytes.len(), pixels_per_byte)?;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |resolution, _channels| (resolution.width(), vec![0.0f32; resolution.area() * 4]),
            |(width, pixels): &mut (usize, Vec<f32>), position, (r, g, b, a): (f32, f32, f32, f32)| {
                let i = (position.y() * *width + position.x()) * 4;
                pixels[i..i + 4].copy_from_slice(&[r, g, b, a]);
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes))
        .map_err(|e| env_error(path, format!("OpenEXR data: {e}")))?;
    let layer = image.layer_data;
    let (width, pixels) = layer.channel_data.pixels;
    let height = pixels.len() / 4 / width.max(1);
    Ok(HdrImage { width: width as u32, height: height as u32, layers: 1, rgba: pixels })
}

fn decode_png(path: &Path, bytes: &[u8]) -> Result<HdrImage> {
    let mut reader = image::ImageReader::with_format(std::io::Cursor::new(bytes), image::ImageFormat::Png);
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_DECODED.0);
    limits.max_image_height = Some(MAX_DECODED.1);
    limits.max_alloc = Some(1 << 30);
    reader.limits(limits);
    let decoded = reader.decode().map_err(|e| env_error(path, format!("PNG: {e}")))?.into_rgba32f();
    let (width, height) = decoded.dimensions();
    // 8-bit PNG faces are sRGB-encoded; the cube holds linear radiance.
    let mut rgba = decoded.into_raw();
    for (i, v) in rgba.iter_mut().enumerate() {
        if i % 4 != 3 {
            *v = crate::color::srgb_to_linear(*v);
        }
    }
    Ok(HdrImage { width, height, layers: 1, rgba })
}

/// Reads a whole file, naming it in the error.
pub fn read_file(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|error| EngineError::Io { path: path.to_path_buf(), error })
}

/// The six face files of a `{face}` pattern (short names first, then long names).
pub fn face_paths(pattern: &str) -> Result<[PathBuf; 6]> {
    for names in [FACE_NAMES, FACE_NAMES_LONG] {
        let paths = names.map(|name| PathBuf::from(pattern.replace("{face}", name)));
        if paths.iter().all(|p| p.is_file()) {
            return Ok(paths);
        }
    }
    Err(env_error(
        Path::new(pattern),
        "needs six face files, {face} = px nx py ny pz nz or right left top bottom front back",
    ))
}

/// Stacks six decoded faces into one 6-layer image; they must be square and of one size.
pub fn stack_faces(pattern: &str, faces: Vec<HdrImage>) -> Result<HdrImage> {
    let size = faces.first().map(|f| f.width).unwrap_or(0);
    if faces.len() != 6 || faces.iter().any(|f| f.width != size || f.height != size || f.layers != 1) {
        return Err(env_error(Path::new(pattern), "cube faces must be six square images of one size"));
    }
    let rgba = faces.into_iter().flat_map(|f| f.rgba).collect();
    Ok(HdrImage { width: size, height: size, layers: 6, rgba })
}
