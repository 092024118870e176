//! The bytes of a model: the file itself, the GLB container's chunks, and every URI (data: URIs,
//! or files resolved inside the model's folder only), each read once.

use std::collections::HashMap;
use std::ops::Range;
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;

use gltf::json;

use super::{GltfError, MAX_FILE_BYTES};

pub(super) struct Ctx<'a> {
    pub(super) file: &'a Path,
}

impl Ctx<'_> {
    pub(super) fn err(&self, location: impl Into<String>, message: impl Into<String>) -> GltfError {
        GltfError { file: self.file.to_path_buf(), location: location.into(), message: message.into() }
    }
}

pub(super) fn read_file(ctx: &Ctx, location: &str, path: &Path) -> Result<Vec<u8>, GltfError> {
    let meta = std::fs::metadata(path).map_err(|e| ctx.err(location, format!("{}: {e}", path.display())))?;
    if !meta.is_file() {
        return Err(ctx.err(location, format!("{} is not a file", path.display())));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(ctx.err(
            location,
            format!("{} is {} bytes, over the {} byte limit", path.display(), meta.len(), MAX_FILE_BYTES),
        ));
    }
    std::fs::read(path).map_err(|e| ctx.err(location, format!("{}: {e}", path.display())))
}

/// Finds the byte ranges of a GLB container's JSON chunk and optional BIN chunk (glTF 2.0 spec, section 4.4).
pub(super) fn parse_glb(ctx: &Ctx, bytes: &[u8]) -> Result<(Range<usize>, Option<Range<usize>>), GltfError> {
    let u32_at = |offset: usize| -> Option<u32> {
        bytes.get(offset..offset.checked_add(4)?).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let header = |m: &str| ctx.err("GLB header", m.to_string());
    if bytes.len() < 12 {
        return Err(header(&format!("file is {} bytes, shorter than the 12-byte header", bytes.len())));
    }
    if &bytes[0..4] != b"glTF" {
        return Err(header("magic is not 'glTF'"));
    }
    let version = u32_at(4).unwrap_or(0);
    if version != 2 {
        return Err(header(&format!("version {version} (only 2 is supported)")));
    }
    let length = u32_at(8).unwrap_or(0) as usize;
    if length > bytes.len() {
        return Err(header(&format!("declares {length} bytes but the file has {}", bytes.len())));
    }
    let bytes = &bytes[..length];
    let mut offset = 12usize;
    let mut chunks = Vec::new();
    while offset < bytes.len() {
        let location = format!("GLB chunk {}", chunks.len());
        let (Some(chunk_len), Some(kind)) = (u32_at(offset), u32_at(offset + 4)) else {
            return Err(ctx.err(location, "truncated chunk header"));
        };
        let start = offset + 8;
        let end = start
            .checked_add(chunk_len as usize)
            .filter(|&e| e <= bytes.len())
            .ok_or_else(|| ctx.err(&location, format!("chunk length {chunk_len} runs past the end of the file")))?;
        chunks.push((kind, start..end));
        // Chunks are 4-byte aligned.
        offset = end.div_ceil(4) * 4;
    }
    const JSON: u32 = 0x4E4F_534A;
    const BIN: u32 = 0x004E_4942;
    let json = match chunks.first() {
        Some((JSON, data)) => data.clone(),
        Some(_) => return Err(ctx.err("GLB chunk 0", "the first chunk is not JSON")),
        None => return Err(ctx.err("GLB", "no JSON chunk")),
    };
    let bin = chunks.get(1).filter(|(kind, _)| *kind == BIN).map(|(_, d)| d.clone());
    Ok((json, bin))
}

/// Resolves a relative URI inside `base`: percent-decoded, no absolute paths, no `..`, no schemes.
pub(super) fn resolve_uri(ctx: &Ctx, location: &str, base: &Path, uri: &str) -> Result<PathBuf, GltfError> {
    let decoded = percent_encoding::percent_decode_str(uri)
        .decode_utf8()
        .map_err(|_| ctx.err(location, format!("URI '{uri}' is not valid UTF-8 once percent-decoded")))?;
    if decoded.is_empty() {
        return Err(ctx.err(location, "empty URI"));
    }
    if let Some(colon) = decoded.find(':')
        && !decoded[..colon].contains('/')
    {
        return Err(ctx.err(location, format!("URI '{uri}' has a scheme; only relative paths and data: URIs are read")));
    }
    let relative = Path::new(decoded.as_ref());
    let mut resolved = base.to_path_buf();
    for component in relative.components() {
        match component {
            Component::Normal(part) => resolved.push(part),
            Component::CurDir => {}
            Component::ParentDir | Component::RootDir | Component::Prefix(_) => {
                return Err(ctx.err(location, format!("URI '{uri}' leaves the model's folder")));
            }
        }
    }
    Ok(resolved)
}

/// Decodes `data:[<media type>][;base64],<data>`.
pub(super) fn decode_data_uri(ctx: &Ctx, location: &str, uri: &str) -> Result<Vec<u8>, GltfError> {
    use base64::Engine as _;
    let rest = &uri["data:".len()..];
    let (meta, data) =
        rest.split_once(',').ok_or_else(|| ctx.err(location, "data: URI without a ',' before its data"))?;
    if !meta.ends_with(";base64") {
        return Err(ctx.err(location, "data: URI is not base64-encoded"));
    }
    base64::engine::general_purpose::STANDARD
        .decode(data.trim())
        .map_err(|e| ctx.err(location, format!("data: URI is not valid base64: {e}")))
}

/// The bytes a URI names (data: URI or a file inside `base`).
pub(super) fn load_uri(ctx: &Ctx, location: &str, base: &Path, uri: &str) -> Result<Vec<u8>, GltfError> {
    if uri.starts_with("data:") {
        decode_data_uri(ctx, location, uri)
    } else {
        let path = resolve_uri(ctx, location, base, uri)?;
        read_file(ctx, location, &path)
    }
}

/// One buffer's bytes, shared where several buffers name the same URI.
pub(super) type Buffer = Arc<Vec<u8>>;

/// The bytes of every buffer the scene reads (`needed`; the others, which nothing reads, stay
/// empty and unchecked): the GLB BIN chunk for `buffers[0]` without a URI, a URI named twice
/// read once, each at least its declared `byteLength`. Also the bytes read in all, the file of
/// `file_len` bytes included.
pub(super) fn load_buffers(
    ctx: &Ctx,
    root: &json::Root,
    bin: Option<Vec<u8>>,
    base: &Path,
    file_len: usize,
    needed: &[bool],
) -> Result<(Vec<Buffer>, u64), GltfError> {
    let mut buffers = Vec::with_capacity(root.buffers.len());
    let mut loaded: HashMap<String, Arc<Vec<u8>>> = HashMap::new();
    let bin = bin.map(Arc::new);
    let mut read_bytes = file_len as u64;
    for (i, buffer) in root.buffers.iter().enumerate() {
        if !needed.get(i).copied().unwrap_or(true) {
            buffers.push(Arc::default());
            continue;
        }
        let loc = format!("buffers[{i}]");
        let data = match &buffer.uri {
            // glTF 2.0 section 4.4.3.2: only the first buffer may refer to the BIN chunk.
            None if i == 0 => bin.clone().ok_or_else(|| ctx.err(&loc, "no uri and no GLB BIN chunk"))?,
            None => return Err(ctx.err(&loc, "no uri (only buffers[0] may use the GLB BIN chunk)")),
            Some(uri) => match loaded.get(uri) {
                Some(data) => data.clone(),
                None => {
                    let data = Arc::new(load_uri(ctx, &loc, base, uri)?);
                    read_bytes += data.len() as u64;
                    if read_bytes > MAX_FILE_BYTES {
                        return Err(ctx.err(&loc, format!("buffers total more than {MAX_FILE_BYTES} bytes")));
                    }
                    loaded.insert(uri.clone(), data.clone());
                    data
                }
            },
        };
        let declared = buffer.byte_length.0;
        if (data.len() as u64) < declared {
            return Err(ctx.err(&loc, format!("byteLength {declared} but only {} bytes of data", data.len())));
        }
        buffers.push(data);
    }
    Ok((buffers, read_bytes))
}
