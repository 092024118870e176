//! Rendered images on the CPU and their files: PNG (tonemapped sRGB with alpha) and EXR (linear
//! HDR radiance before exposure and tone mapping, 32-bit float RGBA).

use std::path::Path;

use crate::error::{EngineError, Result};

/// A frame read back from the GPU.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderedImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Linear radiance, RGBA f32 row-major, top row first.
    pub hdr: Vec<f32>,
    /// Tonemapped, sRGB-encoded RGBA8, row-major, top row first.
    pub ldr: Vec<u8>,
}

/// File formats the headless renderer writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// PNG: the tonemapped sRGB RGBA8 image.
    Png,
    /// OpenEXR: the linear HDR radiance, 32-bit float RGBA.
    Exr,
}

impl ImageFormat {
    /// The format named by `path`'s extension (case-insensitive).
    pub fn from_path(path: &Path) -> Result<Self> {
        match path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).as_deref() {
            Some("png") => Ok(Self::Png),
            Some("exr") => Ok(Self::Exr),
            _ => Err(EngineError::UnsupportedFormat { path: path.to_path_buf() }),
        }
    }
}

impl RenderedImage {
    /// Linear RGBA radiance at pixel (x, y).
    pub fn hdr_pixel(&self, x: u32, y: u32) -> [f32; 4] {
        let i = ((y * self.width + x) * 4) as usize;
        [self.hdr[i], self.hdr[i + 1], self.hdr[i + 2], self.hdr[i + 3]]
    }

    /// sRGB-encoded RGBA8 at pixel (x, y).
    pub fn ldr_pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = ((y * self.width + x) * 4) as usize;
        [self.ldr[i], self.ldr[i + 1], self.ldr[i + 2], self.ldr[i + 3]]
    }

    /// Writes the image in the format `path`'s extension names.
    pub fn save(&self, path: &Path) -> Result<()> {
        match ImageFormat::from_path(path)? {
            ImageFormat::Png => self.save_png(path),
            ImageFormat::Exr => self.save_exr(path),
        }
    }

    /// Writes the tonemapped sRGB image (`ldr`) as an RGBA8 PNG.
    pub fn save_png(&self, path: &Path) -> Result<()> {
        let file = std::fs::File::create(path).map_err(|error| EngineError::Io { path: path.to_path_buf(), error })?;
        let encoder = image::codecs::png::PngEncoder::new(std::io::BufWriter::new(file));
        image::ImageEncoder::write_image(encoder, &self.ldr, self.width, self.height, image::ExtendedColorType::Rgba8)
            .map_err(|e| EngineError::Encode { path: path.to_path_buf(), message: e.to_string() })
    }

    /// Writes the linear HDR radiance (`hdr`) as a 32-bit float RGBA OpenEXR file.
    pub fn save_exr(&self, path: &Path) -> Result<()> {
        // Create the file first so a bad path reports the OS error, not the encoder's.
        std::fs::File::create(path).map_err(|error| EngineError::Io { path: path.to_path_buf(), error })?;
        let width = self.width as usize;
        exr::prelude::write_rgba_file(path, width, self.height as usize, |x, y| {
            let i = (y * width + x) * 4;
            (self.hdr[i], self.hdr[i + 1], self.hdr[i + 2], self.hdr[i + 3])
        })
        .map_err(|e| EngineError::Encode { path: path.to_path_buf(), message: e.to_string() })
    }
}
