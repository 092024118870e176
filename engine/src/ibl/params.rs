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
        /// Sum of the table's weights (n.l for GGX, D_Charlie n.l for the sheen).
        pub weight_sum: f32,
        /// A table weight's ratio to the sample's share (w / pdf): 1/4 for GGX, 1 / 2π for the
        /// sheen's uniform table; scales the bright texels' exact share.
        pub bright_scale: f32,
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

/// The bindings of each bake shader's group 0, named as its WGSL variables (tied to the shaders
/// by `tests/tests/shaders.rs`). Binding 0 is always the shader's parameters (`params`).
pub mod bindings {
    /// `params`: the shader's parameter struct.
    pub const PARAMS: u32 = 0;

    /// `to_cube.wgsl`.
    pub mod to_cube {
        /// `panorama`: an equirectangular source (a 1x1 placeholder otherwise).
        pub const PANORAMA: u32 = 1;
        /// `output`: the cube's faces, written.
        pub const OUTPUT: u32 = 2;
        /// `faces`: six face images (layers 0-5 of a 7-layer array; a placeholder otherwise).
        pub const FACES: u32 = 3;
        /// Every binding with its WGSL variable's name.
        pub const ALL: [(&str, u32); 4] =
            [("params", super::PARAMS), ("panorama", PANORAMA), ("output", OUTPUT), ("faces", FACES)];
    }

    /// `bright.wgsl` (`histogram`, `threshold`, `extract`).
    pub mod bright {
        /// `full`: mip 0 of the source cube, unclamped.
        pub const FULL: u32 = 1;
        /// `smooth_out`: mip 0 without its bright texels, written.
        pub const SMOOTH_OUT: u32 = 2;
        /// `stats`: the histogram, the threshold and the list's length.
        pub const STATS: u32 = 3;
        /// `bright`: the bright-texel list, written.
        pub const BRIGHT: u32 = 4;
        /// `nearest`: a nearest-texel sampler.
        pub const NEAREST: u32 = 5;
        /// Every binding with its WGSL variable's name.
        pub const ALL: [(&str, u32); 6] = [
            ("params", super::PARAMS),
            ("full", FULL),
            ("smooth_out", SMOOTH_OUT),
            ("stats", STATS),
            ("bright", BRIGHT),
            ("nearest", NEAREST),
        ];
    }

    /// `downsample.wgsl` (`main`, `copy_faces`).
    pub mod downsample {
        /// `upper`: the mip above (or the mip copied out).
        pub const UPPER: u32 = 1;
        /// `output`: the faces written.
        pub const OUTPUT: u32 = 2;
        /// `nearest`: a nearest-texel sampler.
        pub const NEAREST: u32 = 3;
        /// Every binding with its WGSL variable's name.
        pub const ALL: [(&str, u32); 4] =
            [("params", super::PARAMS), ("upper", UPPER), ("output", OUTPUT), ("nearest", NEAREST)];
    }

    /// The bright-texel list as `prefilter.wgsl` and `irradiance.wgsl` read it (`bright_list.wgsl`).
    pub mod bright_list {
        /// `bright_count`: the list's length (the stats buffer, read only).
        pub const BRIGHT_COUNT: u32 = 4;
        /// `bright`: the list.
        pub const BRIGHT: u32 = 5;
    }

    /// `prefilter.wgsl` (`main`, `upsample`).
    pub mod prefilter {
        pub use super::bright_list::{BRIGHT, BRIGHT_COUNT};
        /// `source_cube`: the filtered source cube (or the coarse cube `upsample` reads).
        pub const SOURCE_CUBE: u32 = 1;
        /// `source_sampler`: trilinear for `main`, nearest for `upsample`.
        pub const SOURCE_SAMPLER: u32 = 2;
        /// `output`: the faces written.
        pub const OUTPUT: u32 = 3;
        /// `samples`: the mip's table of GGX samples (`main` only).
        pub const SAMPLES: u32 = 6;
        /// Every binding with its WGSL variable's name.
        pub const ALL: [(&str, u32); 7] = [
            ("params", super::PARAMS),
            ("source_cube", SOURCE_CUBE),
            ("source_sampler", SOURCE_SAMPLER),
            ("output", OUTPUT),
            ("bright_count", BRIGHT_COUNT),
            ("bright", BRIGHT),
            ("samples", SAMPLES),
        ];
    }

    /// `irradiance.wgsl` (`main`, `project_sh`).
    pub mod irradiance {
        pub use super::bright_list::{BRIGHT, BRIGHT_COUNT};
        /// `source_mip`: a small mip of the filtered source.
        pub const SOURCE_MIP: u32 = 1;
        /// `output`: the irradiance cube's faces, written (`main`).
        pub const OUTPUT: u32 = 2;
        /// `sh_out`: the nine SH coefficients, written (`project_sh`).
        pub const SH_OUT: u32 = 3;
        /// `nearest`: a nearest-texel sampler.
        pub const NEAREST: u32 = 6;
        /// Every binding with its WGSL variable's name.
        pub const ALL: [(&str, u32); 7] = [
            ("params", super::PARAMS),
            ("source_mip", SOURCE_MIP),
            ("output", OUTPUT),
            ("sh_out", SH_OUT),
            ("bright_count", BRIGHT_COUNT),
            ("bright", BRIGHT),
            ("nearest", NEAREST),
        ];
    }

    /// `brdf_lut.wgsl`.
    pub mod lut {
        /// `output`: the LUT, written.
        pub const OUTPUT: u32 = 1;
        /// Every binding with its WGSL variable's name.
        pub const ALL: [(&str, u32); 2] = [("params", super::PARAMS), ("output", OUTPUT)];
    }
}
