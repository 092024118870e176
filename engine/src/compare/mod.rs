//! How far one image is from another: RMSE and PSNR on linear values, mean and 99th-percentile
//! FLIP on the display colours ([`flip`]), and a false-colour map of the per-pixel FLIP error.
//! `game compare`, the viewer's reference view and the fidelity tests call [`compare`].
//!
//! An image enters as a [`CompareImage`]: its linear RGB (premultiplied by coverage, as the
//! renderers' EXRs store it) and its display colours (sRGB RGBA8, as their PNGs store them).
//! From a PNG the linear values are the decoded sRGB; from an EXR the display colours are the
//! tone curve's, through the same transform the tonemap pass applies ([`crate::tonemap`]).

pub mod flip;

use std::path::Path;

use crate::error::{EngineError, Result};
use crate::image_io::{ImageFormat, RenderedImage};
use crate::modes::Display;
use crate::settings::Tonemap;

/// An image as the comparison reads it.
#[derive(Clone, Debug, PartialEq)]
pub struct CompareImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Linear RGB premultiplied by coverage, row-major, 3 floats a pixel.
    pub linear: Vec<f32>,
    /// sRGB-encoded RGBA8, row-major.
    pub display: Vec<u8>,
}

/// How the display colours of a linear (EXR) input are made.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisplayTransform {
    /// How the linear values become display colours (tone-mapped radiance, a colour, or raw).
    pub display: Display,
    /// The tone curve for [`Display::Radiance`].
    pub tonemap: Tonemap,
    /// Exposure in EV for [`Display::Radiance`]: values are scaled by 2^EV before the tone curve.
    pub exposure_ev: f32,
}

impl Default for DisplayTransform {
    /// Radiance through the renderer's default tone curve at exposure 0.
    fn default() -> Self {
        Self { display: Display::Radiance, tonemap: Tonemap::default(), exposure_ev: 0.0 }
    }
}

impl CompareImage {
    /// A rendered frame: its linear HDR and its display colours as they are.
    pub fn from_rendered(image: &RenderedImage) -> Self {
        let linear = image.hdr.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
        Self { width: image.width, height: image.height, linear, display: image.ldr.clone() }
    }

    /// Linear RGBA (premultiplied) with display colours made by `transform`.
    pub fn from_linear(width: u32, height: u32, rgba: &[f32], transform: DisplayTransform) -> Self {
        let display = rgba
            .chunks_exact(4)
            .flat_map(|p| {
                crate::tonemap::display_pixel(
                    [p[0], p[1], p[2], p[3]],
                    transform.display,
                    transform.tonemap,
                    transform.exposure_ev,
                )
            })
            .collect();
        let linear = rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
        Self { width, height, linear, display }
    }

    /// Reads a PNG (display colours as stored, linear by decoding sRGB, times alpha) or an EXR
    /// (linear as stored, display colours by `transform`).
    pub fn load(path: &Path, transform: DisplayTransform) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|error| EngineError::Io { path: path.to_path_buf(), error })?;
        match ImageFormat::from_path(path)? {
            ImageFormat::Exr => {
                let image = crate::assets::environment::decode_hdr_image(path, &bytes)?;
                Ok(Self::from_linear(image.width, image.height, &image.rgba, transform))
            }
            ImageFormat::Png => {
                let decoded = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
                    .map_err(|e| EngineError::Environment { path: path.to_path_buf(), message: format!("PNG: {e}") })?
                    .into_rgba8();
                let (width, height) = decoded.dimensions();
                let display = decoded.into_raw();
                let linear = display
                    .chunks_exact(4)
                    .flat_map(|p| {
                        let a = p[3] as f32 / 255.0;
                        [0, 1, 2].map(|c| crate::color::srgb_to_linear(p[c] as f32 / 255.0) * a)
                    })
                    .collect();
                Ok(Self { width, height, linear, display })
            }
        }
    }
}

/// How far a test image is from a reference image.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Root mean square difference of the linear RGB values (every channel of every pixel).
    pub rmse: f64,
    /// 10 log10(1 / MSE) in dB: peak 1, display white (infinite for equal images).
    pub psnr: f64,
    /// Mean of the per-pixel FLIP error.
    pub mean_flip: f32,
    /// 99th percentile of the per-pixel FLIP error.
    pub p99_flip: f32,
    /// Per-pixel FLIP error in [0, 1], row-major.
    pub flip: Vec<f32>,
    /// Mean linear luminance of both images over bands of the reference's luminance: the
    /// reference's covered pixels (display alpha above 0) by quantile, darkest first
    /// ([`BAND_QUANTILES`]), which shows where a test image is too dark or too bright.
    pub bands: Vec<Band>,
}

/// The quantiles of the reference's luminance that bound the [`Comparison::bands`]: the darkest
/// tenth, the next 15%, the next quarter, and the two brightest quarters.
pub const BAND_QUANTILES: [f64; 6] = [0.0, 0.1, 0.25, 0.5, 0.75, 1.0];

/// Both images' mean luminance over the pixels of one band of the reference's luminance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Band {
    /// The band's lower quantile.
    pub from: f64,
    /// Its upper quantile.
    pub to: f64,
    /// Pixels in the band.
    pub pixels: usize,
    /// The reference's mean linear (Rec. 709) luminance there.
    pub reference: f64,
    /// The test image's.
    pub test: f64,
}

/// The bands of [`BAND_QUANTILES`] over the pixels the reference covers (all of them where it
/// has no transparent pixel).
fn bands(reference: &CompareImage, test: &CompareImage) -> Vec<Band> {
    let luminance = |rgb: &[f32]| 0.2126 * rgb[0] as f64 + 0.7152 * rgb[1] as f64 + 0.0722 * rgb[2] as f64;
    let mut pixels: Vec<(f64, f64)> = reference
        .linear
        .chunks_exact(3)
        .zip(test.linear.chunks_exact(3))
        .zip(reference.display.chunks_exact(4))
        .filter(|(_, display)| display[3] > 0)
        .map(|((r, t), _)| (luminance(r), luminance(t)))
        .collect();
    pixels.sort_by(|a, b| a.0.total_cmp(&b.0));
    let n = pixels.len();
    BAND_QUANTILES
        .windows(2)
        .map(|q| {
            let (start, end) = ((q[0] * n as f64) as usize, (q[1] * n as f64) as usize);
            let band = &pixels[start..end.max(start)];
            let count = band.len().max(1) as f64;
            Band {
                from: q[0],
                to: q[1],
                pixels: band.len(),
                reference: band.iter().map(|p| p.0).sum::<f64>() / count,
                test: band.iter().map(|p| p.1).sum::<f64>() / count,
            }
        })
        .collect()
}

impl Comparison {
    /// The FLIP map as a false-colour RGBA8 image ([`flip::heat_image`]).
    pub fn heat_image(&self) -> Vec<u8> {
        flip::heat_image(&self.flip)
    }

    /// Writes the false-colour FLIP map as a PNG.
    pub fn save_heat_image(&self, path: &Path) -> Result<()> {
        let image = RenderedImage { width: self.width, height: self.height, hdr: Vec::new(), ldr: self.heat_image() };
        image.save_png(path)
    }

    /// The numbers as one JSON object.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "width": self.width,
            "height": self.height,
            "rmse": self.rmse,
            "psnr_db": if self.psnr.is_finite() { serde_json::json!(self.psnr) } else { serde_json::json!("inf") },
            "mean_flip": self.mean_flip,
            "p99_flip": self.p99_flip,
            "luminance_bands": self.bands.iter().map(|b| serde_json::json!({
                "quantiles": [b.from, b.to],
                "pixels": b.pixels,
                "reference": b.reference,
                "test": b.test,
            })).collect::<Vec<_>>(),
        })
    }
}

/// Compares `test` against `reference` (FLIP is not symmetric: the reference comes first).
/// Images of different sizes are an error.
pub fn compare(reference: &CompareImage, test: &CompareImage) -> Result<Comparison> {
    if (reference.width, reference.height) != (test.width, test.height) {
        return Err(EngineError::InvalidSettings(format!(
            "the images differ in size: {}x{} and {}x{}",
            reference.width, reference.height, test.width, test.height
        )));
    }
    let map = flip::flip(&reference.display, &test.display, reference.width, reference.height).ok_or_else(|| {
        EngineError::InvalidSettings(format!("empty or inconsistent image of {}x{}", reference.width, reference.height))
    })?;
    let n = reference.linear.len().min(test.linear.len()).max(1);
    let sum: f64 = reference.linear.iter().zip(&test.linear).map(|(a, b)| (*a as f64 - *b as f64).powi(2)).sum();
    let mse = sum / n as f64;
    Ok(Comparison {
        width: reference.width,
        height: reference.height,
        rmse: mse.sqrt(),
        psnr: if mse > 0.0 { -10.0 * mse.log10() } else { f64::INFINITY },
        mean_flip: flip::mean(&map),
        p99_flip: flip::percentile(&map, 0.99),
        flip: map,
        bands: bands(reference, test),
    })
}
