//! Every path into `shaders/` lives here. WGSL has no includes, so each pipeline's module is an
//! ordered list of files concatenated into one source: shared definitions first, the pass last.

/// One WGSL file, embedded at compile time.
#[derive(Clone, Copy, Debug)]
pub struct ShaderFile {
    /// Path relative to `shaders/`.
    pub path: &'static str,
    /// The file's WGSL text.
    pub source: &'static str,
}

macro_rules! shader_file {
    ($path:literal) => {
        ShaderFile { path: $path, source: include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../shaders/", $path)) }
    };
}

const BINDINGS: ShaderFile = shader_file!("common/bindings.wgsl");
const BRDF: ShaderFile = shader_file!("common/brdf.wgsl");
const COLOR: ShaderFile = shader_file!("common/color.wgsl");
const FULLSCREEN: ShaderFile = shader_file!("common/fullscreen.wgsl");
const SKY: ShaderFile = shader_file!("common/sky.wgsl");
const CUBEMAP: ShaderFile = shader_file!("common/cubemap.wgsl");
const SAMPLING: ShaderFile = shader_file!("common/sampling.wgsl");
const IBL: ShaderFile = shader_file!("common/ibl.wgsl");
const MATERIAL: ShaderFile = shader_file!("common/material.wgsl");
const IBL_COMMON: ShaderFile = shader_file!("ibl/common.wgsl");
const IBL_BRIGHT_LIST: ShaderFile = shader_file!("ibl/bright_list.wgsl");

/// A shader module made of several files.
#[derive(Clone, Copy, Debug)]
pub struct ShaderModuleSource {
    /// Module name, used as the wgpu debug label.
    pub name: &'static str,
    /// The files concatenated into the module, in order: shared definitions first, the pass last.
    pub files: &'static [ShaderFile],
    /// WGSL the renderer writes per variant, appended after the files (WGSL's module-scope
    /// declarations may come in any order): the material's texture slots for a set of slots
    /// (`render::bindings::material::wgsl`), in the modules that read the material's textures.
    pub generated: Option<fn(u32) -> String>,
}

impl ShaderModuleSource {
    /// The concatenated WGSL, each file preceded by a comment naming it, with the generated part
    /// for every texture slot: the module as tests validate it.
    pub fn source(&self) -> String {
        self.source_for(u32::MAX)
    }

    /// The concatenated WGSL with the generated part for the texture slots in `slots`.
    pub fn source_for(&self, slots: u32) -> String {
        let mut out = String::new();
        for file in self.files {
            out.push_str("// ---- ");
            out.push_str(file.path);
            out.push_str(" ----\n");
            out.push_str(file.source);
            out.push('\n');
        }
        if let Some(generated) = self.generated {
            out.push_str("// ---- generated: the material's texture slots ----\n");
            out.push_str(&generated(slots));
        }
        out
    }

    /// Compiles the concatenated [`source`](Self::source) into a shader module on `device`,
    /// labelled with [`name`](Self::name).
    pub fn create(&self, device: &wgpu::Device) -> wgpu::ShaderModule {
        self.create_for(device, u32::MAX)
    }

    /// Compiles [`source_for`](Self::source_for)`(slots)` on `device`.
    pub fn create_for(&self, device: &wgpu::Device, slots: u32) -> wgpu::ShaderModule {
        device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(self.name),
            source: wgpu::ShaderSource::Wgsl(self.source_for(slots).into()),
        })
    }
}

/// The PBR forward pass (vertex and fragment): glTF metallic-roughness materials lit by punctual
/// lights and image-based lighting, into the HDR scene target.
pub const PBR: ShaderModuleSource = ShaderModuleSource {
    name: "pbr::shader",
    files: &[
        BINDINGS,
        BRDF,
        IBL,
        SKY,
        BACKGROUND,
        MATERIAL,
        shader_file!("clearcoat.wgsl"),
        shader_file!("anisotropy.wgsl"),
        shader_file!("iridescence.wgsl"),
        shader_file!("sheen.wgsl"),
        shader_file!("transmission.wgsl"),
        shader_file!("diffuse_transmission.wgsl"),
        shader_file!("pbr.wgsl"),
    ],
    generated: Some(crate::render::bindings::material::wgsl),
};

/// The shadow pass (vertex, and a fragment stage for masked and blended casters): the casters'
/// depth from one shadow view.
pub const SHADOW: ShaderModuleSource = ShaderModuleSource {
    name: "shadow::shader",
    files: &[MATERIAL, shader_file!("shadow.wgsl")],
    generated: Some(crate::render::bindings::material::wgsl),
};

/// The drawn-instance gather (compute): the visible instances' matrices in draw order.
pub const INSTANCES: ShaderModuleSource =
    ShaderModuleSource { name: "instances::gather", files: &[shader_file!("instances.wgsl")], generated: None };
/// The deform pass (compute): skinned and morphed meshes posed into their drawn copies.
pub const DEFORM: ShaderModuleSource =
    ShaderModuleSource { name: "deform::pose", files: &[shader_file!("deform.wgsl")], generated: None };

const BACKGROUND: ShaderFile = shader_file!("common/background.wgsl");
const SKYBOX: ShaderFile = shader_file!("skybox.wgsl");
const TONEMAP_PASS: ShaderFile = shader_file!("tonemap.wgsl");

/// The tonemap pass (resolve, background, tone curve) reading a multisampled scene.
pub const TONEMAP_MULTISAMPLED: ShaderModuleSource = ShaderModuleSource {
    name: "tonemap::shader(multisampled)",
    files: &[
        BINDINGS,
        FULLSCREEN,
        COLOR,
        SKY,
        BACKGROUND,
        SKYBOX,
        shader_file!("tonemap/scene_multisampled.wgsl"),
        TONEMAP_PASS,
    ],
    generated: None,
};

/// The tonemap pass reading a single-sample scene (MSAA off).
pub const TONEMAP_SINGLE: ShaderModuleSource = ShaderModuleSource {
    name: "tonemap::shader(single)",
    files: &[
        BINDINGS,
        FULLSCREEN,
        COLOR,
        SKY,
        BACKGROUND,
        SKYBOX,
        shader_file!("tonemap/scene_single.wgsl"),
        TONEMAP_PASS,
    ],
    generated: None,
};

/// The scene copy's mip chain (transmission): each mip the 2x2 mean of the one above.
pub const SCENE_MIPS: ShaderModuleSource = ShaderModuleSource {
    name: "transmission::scene_mips",
    files: &[FULLSCREEN, shader_file!("scene_mips.wgsl")],
    generated: None,
};

/// Environment bake, step 1: any source into mip 0 of a cube.
pub const IBL_TO_CUBE: ShaderModuleSource = ShaderModuleSource {
    name: "ibl::to_cube",
    files: &[CUBEMAP, SKY, IBL_COMMON, shader_file!("ibl/to_cube.wgsl")],
    generated: None,
};

/// Environment bake, step 1b: the brightest texels split off into a list.
pub const IBL_BRIGHT: ShaderModuleSource = ShaderModuleSource {
    name: "ibl::bright",
    files: &[CUBEMAP, IBL_COMMON, shader_file!("ibl/bright.wgsl")],
    generated: None,
};

/// Environment bake, step 2: the source cube's mip chain.
pub const IBL_DOWNSAMPLE: ShaderModuleSource = ShaderModuleSource {
    name: "ibl::downsample",
    files: &[CUBEMAP, IBL_COMMON, shader_file!("ibl/downsample.wgsl")],
    generated: None,
};

/// Environment bake, step 3: GGX-prefiltered specular mips.
pub const IBL_PREFILTER: ShaderModuleSource = ShaderModuleSource {
    name: "ibl::prefilter",
    files: &[CUBEMAP, SAMPLING, BRDF, IBL_COMMON, IBL_BRIGHT_LIST, shader_file!("ibl/prefilter.wgsl")],
    generated: None,
};

/// Environment bake, step 4: irradiance cube and SH coefficients.
pub const IBL_IRRADIANCE: ShaderModuleSource = ShaderModuleSource {
    name: "ibl::irradiance",
    files: &[CUBEMAP, IBL_COMMON, IBL_BRIGHT_LIST, shader_file!("ibl/irradiance.wgsl")],
    generated: None,
};

/// Environment bake, step 5: the split-sum BRDF LUT.
pub const IBL_BRDF_LUT: ShaderModuleSource = ShaderModuleSource {
    name: "ibl::brdf_lut",
    files: &[SAMPLING, BRDF, IBL_COMMON, shader_file!("ibl/brdf_lut.wgsl")],
    generated: None,
};

/// Every module the engine builds (validated on the CPU by the test suite).
pub const ALL: &[ShaderModuleSource] = &[
    PBR,
    SHADOW,
    INSTANCES,
    DEFORM,
    TONEMAP_MULTISAMPLED,
    TONEMAP_SINGLE,
    SCENE_MIPS,
    IBL_TO_CUBE,
    IBL_BRIGHT,
    IBL_DOWNSAMPLE,
    IBL_PREFILTER,
    IBL_IRRADIANCE,
    IBL_BRDF_LUT,
];
