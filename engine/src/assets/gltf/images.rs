//! Images: sizes checked from their headers against the model's memory budget, then decoded on
//! all cores (JPEGs straight to RGBA) with their mip chains, each handed over as soon as it is
//! ready.

use super::accessor::{Document, GEOMETRY_EXPANSION, MIN_IMAGE_BUDGET, Span};
use super::file::{Ctx, load_uri};
use super::material::Texels;
use super::{GltfError, GltfEvent, MAX_FILE_BYTES, MAX_IMAGE_SIDE};
use crate::assets::texture::TextureData;

/// The most bytes one decoded image may take (RGBA8 at 16384×8192, or RGB at 16384²).
pub(super) const MAX_DECODED_BYTES: u64 = 2 * (MAX_IMAGE_SIDE as u64) * (MAX_IMAGE_SIDE as u64);

/// Decodes one image, makes it into `texels`, and builds its mip chain; also returns the mip
/// chain's CPU seconds.
pub(super) fn decode_image(bytes: &[u8], texels: Texels) -> Result<(TextureData, f64), String> {
    let jpeg = if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) { decode_jpeg_rgba(bytes)? } else { None };
    let (width, height, rgba8) = match jpeg {
        Some(decoded) => decoded,
        None => {
            let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
                .with_guessed_format()
                .map_err(|e| e.to_string())?;
            let mut limits = image::Limits::default();
            limits.max_image_width = Some(MAX_IMAGE_SIDE);
            limits.max_image_height = Some(MAX_IMAGE_SIDE);
            limits.max_alloc = Some(MAX_DECODED_BYTES);
            reader.limits(limits);
            let image = reader.decode().map_err(|e| e.to_string())?.into_rgba8();
            let (width, height) = image.dimensions();
            (width, height, image.into_raw())
        }
    };
    if width == 0 || height == 0 {
        return Err(format!("the image is {width}x{height}"));
    }
    let mut rgba8 = rgba8;
    texels.apply(&mut rgba8);
    let mut texture = TextureData::new(width, height, rgba8, texels.srgb());
    // The mip chain is built here, on the decoding threads, off the upload path.
    let start = std::time::Instant::now();
    texture.build_mips();
    Ok((texture, start.elapsed().as_secs_f64()))
}

/// A JPEG decoded straight to RGBA8, which saves the RGB buffer and the conversion pass of the
/// `image` crate's path, for the colour spaces the decoder converts to RGBA itself (YCbCr, grey,
/// CMYK, YCCK); `None` for the others (a JPEG stored as RGB), which take the `image` path.
pub(super) fn decode_jpeg_rgba(bytes: &[u8]) -> Result<Option<(u32, u32, Vec<u8>)>, String> {
    use zune_core::bytestream::ZCursor;
    use zune_core::colorspace::ColorSpace;
    let options = zune_core::options::DecoderOptions::default()
        .set_strict_mode(false)
        .set_max_width(MAX_IMAGE_SIDE as usize)
        .set_max_height(MAX_IMAGE_SIDE as usize)
        .jpeg_set_out_colorspace(ColorSpace::RGBA);
    let mut decoder = zune_jpeg::JpegDecoder::new_with_options(ZCursor::new(bytes), options);
    decoder.decode_headers().map_err(|e| e.to_string())?;
    let input = decoder.input_colorspace().ok_or("the JPEG has no frame header")?;
    if !matches!(input, ColorSpace::YCbCr | ColorSpace::Luma | ColorSpace::CMYK | ColorSpace::YCCK) {
        return Ok(None);
    }
    let (width, height) = decoder.dimensions().ok_or("the JPEG has no frame header")?;
    let size = decoder.output_buffer_size().ok_or("the JPEG's size overflows")?;
    if decoder.output_colorspace() != Some(ColorSpace::RGBA) || size != width * height * 4 {
        return Err(format!("the JPEG decodes to {:?}, not RGBA", decoder.output_colorspace()));
    }
    if size as u64 > MAX_DECODED_BYTES {
        return Err(format!("a {width}x{height} image needs more than {MAX_DECODED_BYTES} bytes"));
    }
    let mut rgba8 = vec![0u8; size];
    decoder.decode_into(&mut rgba8).map_err(|e| e.to_string())?;
    Ok(Some((width as u32, height as u32, rgba8)))
}

/// An encoded image to decode: its glTF location (for errors), bytes and how it is read.
pub(super) struct ImageJob {
    pub(super) location: String,
    pub(super) bytes: Vec<u8>,
    pub(super) texels: Texels,
}

/// The encoded images `uses` lists (glTF image index, how it is read), read and checked: each one's size
/// from its header, all of them together against the memory the file's size justifies.
pub(super) fn image_jobs(
    doc: &Document,
    uses: &[(usize, Texels)],
    base: &std::path::Path,
    file_bytes: usize,
) -> Result<Vec<ImageJob>, GltfError> {
    let mut jobs = Vec::with_capacity(uses.len());
    let mut image_bytes = 0u64;
    let mut source_bytes = file_bytes as u64;
    for &(image_index, texels) in uses {
        let image = &doc.root.images[image_index];
        let loc = format!("images[{image_index}]");
        let bytes = match (&image.uri, image.buffer_view) {
            (Some(uri), _) => load_uri(&doc.ctx, &loc, base, uri)?,
            (None, Some(view)) => {
                let len = doc.root.buffer_views.get(view.value()).map(|v| v.byte_length.0 as usize).unwrap_or(0);
                doc.view_slice(&loc, view.value(), Span { offset: 0, count: 1, elem_size: len.max(1) }, false)?.data
                    [..len.max(1)]
                    .to_vec()
            }
            (None, None) => return Err(doc.ctx.err(&loc, "neither uri nor bufferView")),
        };
        // Decoded RGBA8 plus mips, from the header alone, against the budget for the whole model.
        let (w, h) = image::ImageReader::new(std::io::Cursor::new(&bytes))
            .with_guessed_format()
            .ok()
            .and_then(|r| r.into_dimensions().ok())
            .ok_or_else(|| doc.ctx.err(&loc, "cannot decode image: unknown format or unreadable header"))?;
        if w == 0 || h == 0 || w > MAX_IMAGE_SIDE || h > MAX_IMAGE_SIDE {
            return Err(doc
                .ctx
                .err(&loc, format!("cannot decode image: {w}x{h} is outside 1..={MAX_IMAGE_SIDE} per side")));
        }
        image_bytes += (w as u64) * (h as u64) * 16 / 3;
        source_bytes += bytes.len() as u64;
        if source_bytes > MAX_FILE_BYTES {
            return Err(doc.ctx.err(&loc, format!("buffers and images total more than {MAX_FILE_BYTES} bytes")));
        }
        if image_bytes > source_bytes.saturating_mul(GEOMETRY_EXPANSION as u64).max(MIN_IMAGE_BUDGET) {
            return Err(doc
                .ctx
                .err(&loc, "cannot decode image: the images need more memory than the file's size justifies"));
        }
        jobs.push(ImageJob { location: loc, bytes, texels });
    }
    Ok(jobs)
}

/// Decodes images on all cores (the work is split by image), handing each to `sink` as soon as
/// it is ready; returns the CPU seconds of the mip chains. Images are taken in index order, so
/// when several are bad the one reported (the lowest index) does not depend on timing.
pub(super) fn decode_images(
    jobs: &[ImageJob],
    ctx: &Ctx,
    sink: &(dyn Fn(GltfEvent) -> bool + Sync),
) -> Result<f64, GltfError> {
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(2).min(jobs.len().max(1));
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let first_error: std::sync::Mutex<Option<(usize, String)>> = std::sync::Mutex::new(None);
    let mips_cpu = std::sync::Mutex::new(0.0f64);
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                while !stop.load(Ordering::Relaxed) {
                    let index = next.fetch_add(1, Ordering::Relaxed);
                    let Some(job) = jobs.get(index) else { break };
                    // A decoder bug must not take the loader down with it.
                    let decoded = std::panic::catch_unwind(|| decode_image(&job.bytes, job.texels))
                        .unwrap_or_else(|_| Err("the image decoder panicked".to_string()));
                    match decoded {
                        Ok((texture, seconds)) => {
                            if let Ok(mut total) = mips_cpu.lock() {
                                *total += seconds;
                            }
                            if !sink(GltfEvent::Image { index, texture }) {
                                stop.store(true, Ordering::Relaxed);
                            }
                        }
                        Err(message) => {
                            stop.store(true, Ordering::Relaxed);
                            if let Ok(mut first) = first_error.lock()
                                && first.as_ref().is_none_or(|(i, _)| index < *i)
                            {
                                *first = Some((index, message));
                            }
                        }
                    }
                }
            });
        }
    });
    match first_error.into_inner().ok().flatten() {
        Some((index, message)) => Err(ctx.err(&jobs[index].location, format!("cannot decode image: {message}"))),
        None => Ok(mips_cpu.into_inner().unwrap_or(0.0)),
    }
}
