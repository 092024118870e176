//! GPU mirror structs: one `#[repr(C)]` + bytemuck struct with named fields per WGSL struct, made
//! by [`gpu_struct!`](crate::gpu_struct), which also records each field's byte offset
//! ([`GpuStruct::FIELDS`]). `tests/tests/shaders.rs` checks every field's name and offset, and
//! the struct's size, against the layout naga computes for the WGSL struct of the same name, so
//! a field added, removed or moved on one side only fails a test.
//!
//! Padding is explicit on both sides and named with a leading `_` (those names are not compared,
//! only the offsets of the fields around them).

/// One field of a GPU mirror struct: its Rust name (the WGSL member's name) and byte offset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GpuField {
    /// The field's name, as the WGSL member is named.
    pub name: &'static str,
    /// Byte offset from the start of the struct.
    pub offset: usize,
}

/// A Rust struct that mirrors the WGSL struct [`GpuStruct::WGSL_NAME`] byte for byte.
pub trait GpuStruct: bytemuck::Pod {
    /// The WGSL struct's name.
    const WGSL_NAME: &'static str;
    /// Every field, padding included, in declaration order.
    const FIELDS: &'static [GpuField];
}

/// Declares a GPU mirror struct: `#[repr(C)]`, `Clone, Copy, Debug, PartialEq`, bytemuck's
/// `Pod` and `Zeroable`, and a [`GpuStruct`](crate::gpu::layout::GpuStruct) impl listing its
/// fields' offsets. Every field is public and documented (padding fields start with `_`).
#[macro_export]
macro_rules! gpu_struct {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $( $(#[$field_meta:meta])* pub $field:ident : $ty:ty ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[repr(C)]
        #[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
        pub struct $name {
            $( $(#[$field_meta])* pub $field: $ty ),*
        }

        impl $crate::gpu::layout::GpuStruct for $name {
            const WGSL_NAME: &'static str = stringify!($name);
            const FIELDS: &'static [$crate::gpu::layout::GpuField] = &[
                $( $crate::gpu::layout::GpuField {
                    name: stringify!($field),
                    offset: std::mem::offset_of!($name, $field),
                } ),*
            ];
        }
    };
}
