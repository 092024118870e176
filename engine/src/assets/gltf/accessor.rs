//! Accessors and buffer views, checked before any byte is read: offsets, strides, counts and
//! sparse substitution with checked arithmetic, normalised integers, index lists, and the memory
//! budget every geometry allocation is taken from.

use gltf::json;
use gltf::json::validation::Checked;

use super::GltfError;
use super::file::{Buffer, Ctx};

pub(super) fn component_size(c: json::accessor::ComponentType) -> usize {
    use json::accessor::ComponentType::*;
    match c {
        I8 | U8 => 1,
        I16 | U16 => 2,
        U32 | F32 => 4,
    }
}

pub(super) fn type_components(t: json::accessor::Type) -> usize {
    use json::accessor::Type::*;
    match t {
        Scalar => 1,
        Vec2 => 2,
        Vec3 => 3,
        Vec4 | Mat2 => 4,
        Mat3 => 9,
        Mat4 => 16,
    }
}

/// One component read as f32: floats as they are, integers normalised when asked (glTF 3.11).
pub(super) fn read_component(bytes: &[u8], c: json::accessor::ComponentType, normalized: bool) -> f32 {
    use json::accessor::ComponentType::*;
    match c {
        F32 => f32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]),
        U8 if normalized => bytes[0] as f32 / 255.0,
        U8 => bytes[0] as f32,
        I8 if normalized => (bytes[0] as i8 as f32 / 127.0).max(-1.0),
        I8 => bytes[0] as i8 as f32,
        U16 if normalized => u16::from_le_bytes([bytes[0], bytes[1]]) as f32 / 65535.0,
        U16 => u16::from_le_bytes([bytes[0], bytes[1]]) as f32,
        I16 if normalized => (i16::from_le_bytes([bytes[0], bytes[1]]) as f32 / 32767.0).max(-1.0),
        I16 => i16::from_le_bytes([bytes[0], bytes[1]]) as f32,
        U32 => u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]) as f32,
    }
}

pub(super) fn read_index(bytes: &[u8], c: json::accessor::ComponentType) -> Option<u32> {
    use json::accessor::ComponentType::*;
    match c {
        U8 => Some(bytes[0] as u32),
        U16 => Some(u16::from_le_bytes([bytes[0], bytes[1]]) as u32),
        U32 => Some(u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]])),
        _ => None,
    }
}

pub(super) struct Document<'a> {
    pub(super) ctx: Ctx<'a>,
    pub(super) root: json::Root,
    pub(super) buffers: Vec<Buffer>,
    /// Bytes the geometry may still allocate: a multiple of what the file holds, shared by every
    /// accessor read, index list and vertex expansion, so no layout of the file can make the
    /// loader allocate much more than its real size.
    pub(super) budget: std::cell::Cell<usize>,
}

/// Which elements of a buffer view a read takes: `count` elements of `elem_size` bytes from
/// byte `offset` of the view.
#[derive(Clone, Copy, Debug)]
pub(super) struct Span {
    pub offset: u64,
    pub count: usize,
    pub elem_size: usize,
}

/// A validated slice of a buffer view: `count` elements of `elem_size` bytes, `stride` apart.
pub(super) struct Strided<'a> {
    pub(super) data: &'a [u8],
    pub(super) stride: usize,
    pub(super) elem_size: usize,
    pub(super) count: usize,
}

impl Strided<'_> {
    pub(super) fn element(&self, i: usize) -> &[u8] {
        &self.data[i * self.stride..i * self.stride + self.elem_size]
    }
}

/// How many times the file's own bytes the decoded geometry may take (vertices grow from 12-byte
/// positions to 72-byte vertices, and generated normals or tangents unweld them).
pub(super) const GEOMETRY_EXPANSION: usize = 64;
/// Geometry budget for tiny files.
pub(super) const MIN_GEOMETRY_BUDGET: usize = 64 << 20;
/// Total decoded image memory (RGBA8 with mips) allowed, at least.
pub(super) const MIN_IMAGE_BUDGET: u64 = 2 << 30;

impl Document<'_> {
    /// Takes `bytes` from the geometry budget, or fails naming `location`.
    pub(super) fn spend(&self, location: &str, bytes: usize) -> Result<(), GltfError> {
        let left = self.budget.get();
        if bytes > left {
            return Err(self.ctx.err(location, "the model expands to more memory than the file's size justifies"));
        }
        self.budget.set(left - bytes);
        Ok(())
    }

    /// The bytes of `span.count` elements read through buffer view `view_index` at
    /// `span.offset`, every range checked.
    pub(super) fn view_slice(
        &self,
        location: &str,
        view_index: usize,
        span: Span,
        allow_stride: bool,
    ) -> Result<Strided<'_>, GltfError> {
        let Span { offset, count, elem_size } = span;
        let ctx = &self.ctx;
        let view = self
            .root
            .buffer_views
            .get(view_index)
            .ok_or_else(|| ctx.err(location, format!("bufferView {view_index} does not exist")))?;
        let vloc = format!("bufferViews[{view_index}]");
        let buffer = self
            .buffers
            .get(view.buffer.value())
            .ok_or_else(|| ctx.err(&vloc, format!("buffer {} does not exist", view.buffer.value())))?;
        let view_offset = view.byte_offset.map(|o| o.0).unwrap_or(0);
        let view_len = view.byte_length.0;
        let view_end = view_offset.checked_add(view_len).filter(|&e| e <= buffer.len() as u64).ok_or_else(|| {
            ctx.err(
                &vloc,
                format!(
                    "byteOffset {view_offset} + byteLength {view_len} exceeds buffers[{}] ({} bytes)",
                    view.buffer.value(),
                    buffer.len()
                ),
            )
        })?;
        let stride = match view.byte_stride {
            Some(s) if allow_stride => {
                if s.0 < elem_size {
                    return Err(ctx.err(
                        &vloc,
                        format!("byteStride {} is smaller than the {elem_size}-byte element of {location}", s.0),
                    ));
                }
                if !(4..=252).contains(&s.0) || s.0 % 4 != 0 {
                    return Err(ctx.err(&vloc, format!("byteStride {} is not a multiple of 4 in 4..=252", s.0)));
                }
                s.0
            }
            _ => elem_size,
        };
        let needed = (count as u64)
            .checked_sub(1)
            .and_then(|n| n.checked_mul(stride as u64))
            .and_then(|n| n.checked_add(elem_size as u64))
            .and_then(|n| n.checked_add(offset));
        match needed {
            Some(n) if n <= view_len => {}
            _ => {
                return Err(ctx.err(
                    location,
                    format!("byteOffset + count × stride exceeds {vloc} ({offset} + {count} × {stride} > {view_len})"),
                ));
            }
        }
        let start = (view_offset + offset) as usize;
        Ok(Strided { data: &buffer[start..view_end as usize], stride, elem_size, count })
    }

    pub(super) fn accessor(&self, index: usize, location: &str) -> Result<(&json::Accessor, String), GltfError> {
        let loc = format!("accessors[{index}]");
        let acc = self
            .root
            .accessors
            .get(index)
            .ok_or_else(|| self.ctx.err(location, format!("accessor {index} does not exist")))?;
        Ok((acc, loc))
    }

    /// Reads accessor `index` as `components` f32 per element (normalising integers as declared),
    /// with sparse substitution. `allowed` lists the element types the caller accepts.
    pub(super) fn read_floats(
        &self,
        index: usize,
        location: &str,
        allowed_types: &[json::accessor::Type],
    ) -> Result<(Vec<f32>, usize), GltfError> {
        let ctx = &self.ctx;
        let (acc, loc) = self.accessor(index, location)?;
        let Checked::Valid(json::accessor::GenericComponentType(ctype)) = acc.component_type else {
            return Err(ctx.err(&loc, "invalid componentType"));
        };
        let Checked::Valid(atype) = acc.type_ else { return Err(ctx.err(&loc, "invalid type")) };
        if !allowed_types.contains(&atype) {
            return Err(ctx.err(&loc, format!("type {atype:?} where {location} needs one of {allowed_types:?}")));
        }
        let count = usize::try_from(acc.count.0).map_err(|_| ctx.err(&loc, "count does not fit in memory"))?;
        if count == 0 {
            return Err(ctx.err(&loc, "count is 0 (must be at least 1)"));
        }
        let comps = type_components(atype);
        let csize = component_size(ctype);
        let elem_size = comps * csize;
        // Bound the allocation by what the file holds, whatever count says.
        let bytes = count.checked_mul(comps * 4).ok_or_else(|| ctx.err(&loc, format!("count {count} overflows")))?;
        self.spend(&loc, bytes)
            .map_err(|_| ctx.err(&loc, format!("count {count} needs more memory than the file justifies")))?;
        let mut out = vec![0.0f32; count * comps];
        if let Some(view) = acc.buffer_view {
            let offset = acc.byte_offset.map(|o| o.0).unwrap_or(0);
            let s = self.view_slice(&loc, view.value(), Span { offset, count, elem_size }, true)?;
            for i in 0..count {
                let e = s.element(i);
                for c in 0..comps {
                    out[i * comps + c] = read_component(&e[c * csize..], ctype, acc.normalized);
                }
            }
        } else if acc.sparse.is_none() {
            return Err(ctx.err(&loc, "neither bufferView nor sparse: no data"));
        }
        if let Some(sparse) = &acc.sparse {
            let sloc = format!("{loc}.sparse");
            let scount = usize::try_from(sparse.count.0).unwrap_or(usize::MAX);
            if scount == 0 || scount > count {
                return Err(ctx.err(&sloc, format!("count {scount} is outside 1..={count}")));
            }
            let Checked::Valid(json::accessor::IndexComponentType(itype)) = sparse.indices.component_type else {
                return Err(ctx.err(format!("{sloc}.indices"), "invalid componentType"));
            };
            let isize_ = component_size(itype);
            let idx = self.view_slice(
                &format!("{sloc}.indices"),
                sparse.indices.buffer_view.value(),
                Span { offset: sparse.indices.byte_offset.0, count: scount, elem_size: isize_ },
                false,
            )?;
            let vals = self.view_slice(
                &format!("{sloc}.values"),
                sparse.values.buffer_view.value(),
                Span { offset: sparse.values.byte_offset.0, count: scount, elem_size },
                false,
            )?;
            for k in 0..idx.count {
                let target = read_index(idx.element(k), itype)
                    .ok_or_else(|| ctx.err(format!("{sloc}.indices"), "componentType must be unsigned"))?
                    as usize;
                if target >= count {
                    return Err(ctx.err(format!("{sloc}.indices"), format!("index {target} is past count {count}")));
                }
                let e = vals.element(k);
                for c in 0..comps {
                    out[target * comps + c] = read_component(&e[c * csize..], ctype, acc.normalized);
                }
            }
        }
        Ok((out, comps))
    }

    /// Reads an index accessor (unsigned scalar) as u32.
    pub(super) fn read_indices(&self, index: usize, location: &str) -> Result<Vec<u32>, GltfError> {
        let ctx = &self.ctx;
        let (acc, loc) = self.accessor(index, location)?;
        let Checked::Valid(json::accessor::GenericComponentType(ctype)) = acc.component_type else {
            return Err(ctx.err(&loc, "invalid componentType"));
        };
        use json::accessor::ComponentType::*;
        if !matches!(ctype, U8 | U16 | U32) || acc.type_ != Checked::Valid(json::accessor::Type::Scalar) {
            return Err(ctx.err(&loc, "indices must be unsigned scalars"));
        }
        if acc.sparse.is_some() {
            // Sparse index data is legal but unheard of; read it through the float path.
            let (values, _) = self.read_floats(index, location, &[json::accessor::Type::Scalar])?;
            return Ok(values.into_iter().map(|v| v as u32).collect());
        }
        let count = usize::try_from(acc.count.0).map_err(|_| ctx.err(&loc, "count does not fit in memory"))?;
        if count == 0 {
            return Err(ctx.err(&loc, "count is 0 (must be at least 1)"));
        }
        self.spend(&loc, count.saturating_mul(4))?;
        let view = acc.buffer_view.ok_or_else(|| ctx.err(&loc, "index accessor without bufferView"))?;
        let csize = component_size(ctype);
        let s = self.view_slice(
            &loc,
            view.value(),
            Span { offset: acc.byte_offset.map(|o| o.0).unwrap_or(0), count, elem_size: csize },
            false,
        )?;
        Ok((0..count).map(|i| read_index(s.element(i), ctype).unwrap_or(0)).collect())
    }
}
