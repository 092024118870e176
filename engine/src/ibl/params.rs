//! The bake shaders' parameters: one struct per bake shader, each the Rust mirror of the WGSL
//! struct of the same name that the shader binds at group 0, binding 0 as `params` (field
//! offsets checked against naga's layout in `tests/tests/shaders.rs`, like `render/uniforms.rs`).

use crate::gpu_struct;

gpu_struct! {
    /// WGSL `ToCubeParams` (`shaders/ibl/to_cube.wgsl`): the source of mip 0 of the source cube.
    pub struct ToCubeParams {
        /// `SOURCE_*` in `to_cube.wgsl`: equirectangular 0, faces 1, sky 2, uniform 3.
        pub source_kind: u32,
        /// Bilinear taps per axis per output texel (supersampling a large panorama).
        pub taps: u32,
        /// The source image's width in texels.
        pub source_width: u32,
        /// The source image's height in texels.
        pub source_height: u32,
        /// Face size of the output mip.
        pub face_size: u32,
        /// Padding.
        pub _pad0: u32,
        /// Largest channel value kept (0 = no clamp).
        pub clamp_max: f32,
        /// The factor the cube stores radiance with (a power of two keeping it inside f16).
        pub store_scale: f32,
        /// The uniform source's linear RGB radiance.
        pub color: [f32; 3],
        /// Padding.
        pub _pad1: f32,
        /// The sky source's radiance straight up.
        pub zenith: [f32; 3],
        /// Padding.
        pub _pad2: f32,
        /// The sky source's radiance at the horizon.
        pub horizon: [f32; 3],
        /// Padding.
        pub _pad3: f32,
        /// The sky source's radiance below the horizon.
        pub ground: [f32; 3],
        /// Padding.
        pub _pad4: f32,
    }
}

gpu_struct! {
    /// WGSL `FaceParams` (`shaders/ibl/common.wgsl`): the bright-texel split (`bright.wgsl`) and
    /// the box downsample and face copy (`downsample.wgsl`), which need only a face size.
    pub struct FaceParams {
        /// Face size of the cube written (or read, for the histogram), in texels.
        pub face_size: u32,
        /// Padding.
        pub _pad0: u32,
        /// Padding.
        pub _pad1: u32,
        /// Padding.
        pub _pad2: u32,
    }
}

impl FaceParams {
    /// The parameters for faces `face_size` texels wide.
    pub fn new(face_size: u32) -> Self {
        Self { face_size, _pad0: 0, _pad1: 0, _pad2: 0 }
    }
}

gpu_struct! {
    /// WGSL `PrefilterParams` (`shaders/ibl/prefilter.wgsl`, `main` and `upsample`).
    pub struct PrefilterParams {
        /// Face size of the cube written: the lobe's evaluation size in `main`, the mip's in
        /// `upsample`.
        pub face_size: u32,
        /// `main`: the sample table's entries (samples with n.l > 0); `upsample`: the coarse
        /// cube's face size.
        pub count: u32,
        /// 1 when `main` adds the bright texels itself (0 when `upsample` adds them).
        pub add_bright: u32,
        /// Padding.
        pub _pad0: u32,
        /// Perceptual roughness of the mip.
        pub roughness: f32,
        /// Samples drawn (the table keeps those with n.l > 0).
        pub samples_drawn: f32,
        /// Sum of n.l over the table.
        pub weight_sum: f32,
        /// Padding.
        pub _pad1: f32,
    }
}

gpu_struct! {
    /// WGSL `IrradianceParams` (`shaders/ibl/irradiance.wgsl`, `main` and `project_sh`).
    pub struct IrradianceParams {
        /// Face size of the irradiance cube.
        pub face_size: u32,
        /// Face size of the source mip integrated.
        pub source_size: u32,
        /// Padding.
        pub _pad0: u32,
        /// Padding.
        pub _pad1: u32,
    }
}

gpu_struct! {
    /// WGSL `LutParams` (`shaders/ibl/brdf_lut.wgsl`).
    pub struct LutParams {
        /// The LUT's width and height in texels.
        pub size: u32,
        /// Samples per texel.
        pub samples: u32,
        /// Padding.
        pub _pad0: u32,
        /// Padding.
        pub _pad1: u32,
    }
}

/// `SOURCE_EQUIRECT` of `to_cube.wgsl`: an equirectangular panorama.
pub const SOURCE_EQUIRECT: u32 = 0;
/// `SOURCE_FACES`: six face images.
pub const SOURCE_FACES: u32 = 1;
/// `SOURCE_SKY`: the procedural sky's gradient.
pub const SOURCE_SKY: u32 = 2;
/// `SOURCE_UNIFORM`: one colour in every direction.
pub const SOURCE_UNIFORM: u32 = 3;

/// `BRIGHT_CAPACITY` of `shaders/ibl/common.wgsl`: the most entries of the bright-texel list.
pub const BRIGHT_CAPACITY: u64 = 1024;
/// `HISTOGRAM_BINS`: bins of the log2-luminance histogram the bright texels are chosen by.
pub const HISTOGRAM_BINS: u64 = 64;
/// `BRIGHT_BLOCK`: side, in mip-0 texels, of the blocks whose bright texels share one entry.
pub const BRIGHT_BLOCK: u32 = 4;
