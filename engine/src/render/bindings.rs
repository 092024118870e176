//! Bind-group numbers, named once. Ordered by how often they change (Bevy's view / environment /
//! material ordering): a pass binds group 0 once per frame and group 2 once per material. The
//! instances' matrices are not a group: they reach the PBR pass as a per-instance vertex buffer
//! (`instances/gather.rs`).

/// Camera and lights: `FrameUniforms` at binding 0, `LightsUniform` at binding 1, and the same
/// two buffers as uniforms at 2 and 3 (what no branch reads comes from those: `storage_entry`);
/// the shadow views at 4, the shadow maps at 5 and their comparison sampler at 6.
pub const FRAME: u32 = 0;
/// Environment: `EnvironmentUniforms` at binding 0, the specular cube (1), the irradiance cube (2),
/// the BRDF LUT (3) and their sampler (4), the panorama (5) and its sampler (6),
/// `EnvironmentUniforms` again as a uniform (7), and the sheen cube (8).
pub const ENVIRONMENT: u32 = 1;
/// Material: `MaterialUniforms` at binding 0, then a texture/sampler pair per texture slot the
/// material samples ([`material::texture`], [`material::sampler`]); the layout is per set of
/// slots ([`SceneLayouts::material`]).
pub const MATERIAL: u32 = 2;

/// The opaque scene behind transmissive surfaces, in the PBR pass's transmissive variants only:
/// the frame's mip-mapped copy of it ([`scene_copy::SCENE_COPY`]), its trilinear sampler
/// ([`scene_copy::SCENE_COPY_SAMPLER`]) and its depth ([`scene_copy::SCENE_DEPTH`]). Other
/// variants' layouts have no group 3.
pub const SCENE_COPY: u32 = 3;

/// The bit of the PBR module's generated part (`material::wgsl`) past the slots' that declares
/// group 3 ([`SCENE_COPY`]) and reads it, for the transmissive variants.
pub const SCENE_COPY_MODULE: u32 = 1 << 31;

/// Tonemap pass inputs (after the frame and environment groups, which it reads for the
/// background): the scene colour at binding 0, `TonemapUniforms` at binding 1 and, as a
/// uniform, at binding 2.
pub const TONEMAP_INPUT: u32 = 2;

/// The bindings of group 0 ([`FRAME`]), named as the WGSL variables (`common/bindings.wgsl`).
pub mod frame {
    /// `frame`: `FrameUniforms`, read-only storage (the values branches read).
    pub const FRAME: u32 = 0;
    /// `lights`: `LightsUniform`, read-only storage.
    pub const LIGHTS: u32 = 1;
    /// `frame_data`: the same buffer as [`FRAME`], as a uniform (data).
    pub const FRAME_DATA: u32 = 2;
    /// `lights_data`: the same buffer as [`LIGHTS`], as a uniform.
    pub const LIGHTS_DATA: u32 = 3;
    /// `shadows_data`: `ShadowUniforms`, a uniform.
    pub const SHADOWS_DATA: u32 = 4;
    /// `shadow_maps`: the shadow maps, a depth texture array with a layer per shadow view.
    pub const SHADOW_MAPS: u32 = 5;
    /// `shadow_sampler`: a comparison sampler (less-equal, bilinear).
    pub const SHADOW_SAMPLER: u32 = 6;
    /// Every binding with its WGSL variable's name.
    pub const ALL: [(&str, u32); 7] = [
        ("frame", FRAME),
        ("lights", LIGHTS),
        ("frame_data", FRAME_DATA),
        ("lights_data", LIGHTS_DATA),
        ("shadows_data", SHADOWS_DATA),
        ("shadow_maps", SHADOW_MAPS),
        ("shadow_sampler", SHADOW_SAMPLER),
    ];
}

/// The bindings of group 1 ([`ENVIRONMENT`]), named as the WGSL variables.
pub mod environment {
    /// `environment`: `EnvironmentUniforms`, read-only storage.
    pub const ENVIRONMENT: u32 = 0;
    /// `specular_cube`: the GGX-prefiltered radiance cube.
    pub const SPECULAR_CUBE: u32 = 1;
    /// `irradiance_cube`: irradiance / pi.
    pub const IRRADIANCE_CUBE: u32 = 2;
    /// `brdf_lut`: the split-sum LUT.
    pub const BRDF_LUT: u32 = 3;
    /// `environment_sampler`: trilinear, for the three maps above.
    pub const ENVIRONMENT_SAMPLER: u32 = 4;
    /// `sky_panorama`: a panorama source at its own resolution, for the skybox.
    pub const SKY_PANORAMA: u32 = 5;
    /// `panorama_sampler`: repeats in u, clamps in v.
    pub const PANORAMA_SAMPLER: u32 = 6;
    /// `environment_data`: the same buffer as [`ENVIRONMENT`], as a uniform.
    pub const ENVIRONMENT_DATA: u32 = 7;
    /// `sheen_cube`: the Charlie-prefiltered radiance cube (`KHR_materials_sheen`).
    pub const SHEEN_CUBE: u32 = 8;
    /// Every binding with its WGSL variable's name.
    pub const ALL: [(&str, u32); 9] = [
        ("environment", ENVIRONMENT),
        ("specular_cube", SPECULAR_CUBE),
        ("irradiance_cube", IRRADIANCE_CUBE),
        ("brdf_lut", BRDF_LUT),
        ("environment_sampler", ENVIRONMENT_SAMPLER),
        ("sky_panorama", SKY_PANORAMA),
        ("panorama_sampler", PANORAMA_SAMPLER),
        ("environment_data", ENVIRONMENT_DATA),
        ("sheen_cube", SHEEN_CUBE),
    ];
}

/// The bindings of group 2 ([`MATERIAL`]) in the PBR pass, named as the WGSL variables.
pub mod material {
    /// `material`: `MaterialUniforms`.
    pub const MATERIAL: u32 = 0;
    /// The texture of texture slot `slot` (`PbrMaterial::texture_slots` order).
    pub const fn texture(slot: u32) -> u32 {
        1 + 2 * slot
    }
    /// The sampler of texture slot `slot`.
    pub const fn sampler(slot: u32) -> u32 {
        2 + 2 * slot
    }
    /// Every binding with its WGSL variable's name: `material`, then `NAME_texture` and
    /// `NAME_sampler` for each of [`crate::ecs::TEXTURE_SLOTS`] (what [`wgsl`] declares for
    /// every slot).
    pub fn all() -> Vec<(String, u32)> {
        let slots = crate::ecs::TEXTURE_SLOTS.iter().zip(0u32..);
        let pairs = slots
            .flat_map(|(name, i)| [(format!("{name}_texture"), texture(i)), (format!("{name}_sampler"), sampler(i))]);
        std::iter::once(("material".to_string(), MATERIAL)).chain(pairs).collect()
    }

    /// What a slot's shader function gives where the material has no texture there: white, a
    /// flat tangent-space normal for the two normal slots, and for the anisotropy slot the
    /// tangent direction at full strength (`KHR_materials_anisotropy`'s neutral texel).
    pub fn neutral(slot: usize) -> [f32; 4] {
        match crate::ecs::TEXTURE_SLOTS.get(slot) {
            Some(&"normal" | &"clearcoat_normal") => [0.5, 0.5, 1.0, 1.0],
            Some(&"anisotropy") => [1.0, 0.5, 1.0, 1.0],
            _ => [1.0; 4],
        }
    }

    /// The WGSL of a material's texture slots for a pipeline variant that samples `slots` (bit i
    /// for slot i): for each sampled slot its texture and sampler, and for every slot the two
    /// functions the shaders read it with, `NAME_texel(uv0, uv1)` (a filtered sample) and
    /// `NAME_texel_top(uv0, uv1)` (mip 0), which give [`neutral`] for a slot not sampled.
    /// A variant thus binds only what it samples, as the Khronos Sample Viewer compiles in only
    /// the maps a material has: a material with no extension pays no binding for them, and a
    /// stage's texture and sampler limits (16 each on downlevel devices) bound the textures one
    /// material samples rather than every slot the engine knows.
    pub fn wgsl(slots: u32) -> String {
        use std::fmt::Write;
        let mut out = super::scene_copy::wgsl(slots & super::SCENE_COPY_MODULE != 0);
        for (i, name) in crate::ecs::TEXTURE_SLOTS.iter().enumerate() {
            let sampled = slots & (1 << i) != 0;
            let [r, g, b, a] = neutral(i);
            let neutral = format!("vec4<f32>({r:?}, {g:?}, {b:?}, {a:?})");
            if sampled {
                let (t, s) = (texture(i as u32), sampler(i as u32));
                let _ = writeln!(out, "@group(2) @binding({t}) var {name}_texture: texture_2d<f32>;");
                let _ = writeln!(out, "@group(2) @binding({s}) var {name}_sampler: sampler;");
            }
            for (suffix, call) in [("", "textureSample"), ("_top", "textureSampleLevel")] {
                let _ = writeln!(out, "fn {name}_texel{suffix}(uv0: vec2<f32>, uv1: vec2<f32>) -> vec4<f32> {{");
                if sampled {
                    let lod = if suffix.is_empty() { "" } else { ", 0.0" };
                    let _ = writeln!(
                        out,
                        "    return {call}({name}_texture, {name}_sampler, slot_uv(uv0, uv1, {i}u){lod});"
                    );
                } else {
                    let _ = writeln!(out, "    return {neutral};");
                }
                let _ = writeln!(out, "}}");
            }
        }
        out
    }
}

/// The bindings of group 3 ([`SCENE_COPY`]), named as the WGSL variables.
pub mod scene_copy {
    /// `scene_copy`: the opaque scene's linear HDR over its background, with a mip chain.
    pub const SCENE_COPY: u32 = 0;
    /// `scene_copy_sampler`: trilinear, clamped to the edges.
    pub const SCENE_COPY_SAMPLER: u32 = 1;
    /// `scene_depth`: the opaque scene's depth from the camera, a sample a pixel (1 where the
    /// background shows).
    pub const SCENE_DEPTH: u32 = 2;
    /// `scene_volumes`: the transmissive volumes' far sides from the camera, a pixel's farthest
    /// surface: its outward world normal.
    pub const SCENE_VOLUMES: u32 = 3;
    /// `scene_volume_depth`: those far sides' depth (0 where there is none).
    pub const SCENE_VOLUME_DEPTH: u32 = 4;
    /// Every binding with its WGSL variable's name.
    pub const ALL: [(&str, u32); 5] = [
        ("scene_copy", SCENE_COPY),
        ("scene_copy_sampler", SCENE_COPY_SAMPLER),
        ("scene_depth", SCENE_DEPTH),
        ("scene_volumes", SCENE_VOLUMES),
        ("scene_volume_depth", SCENE_VOLUME_DEPTH),
    ];

    /// The WGSL of the scene copy's readers for a module with group 3 (`bound`) or without:
    /// `scene_behind(uv, lod)`, the copy's radiance at `uv` and mip `lod` (black without it), and
    /// `opaque_depth(pixel)`, the opaque scene's depth at a pixel (1, the background, without),
    /// and `volume_far_normal(pixel)` and `volume_far_depth(pixel)`, the volumes' far side there
    /// (depth 0: none; and without group 3).
    pub fn wgsl(bound: bool) -> String {
        if bound {
            format!(
                "@group(3) @binding({SCENE_COPY}) var scene_copy: texture_2d<f32>;\n\
                 @group(3) @binding({SCENE_COPY_SAMPLER}) var scene_copy_sampler: sampler;\n\
                 @group(3) @binding({SCENE_DEPTH}) var scene_depth: texture_2d<f32>;\n\
                 fn scene_behind(uv: vec2<f32>, lod: f32) -> vec3<f32> {{\n    \
                 return textureSampleLevel(scene_copy, scene_copy_sampler, uv, lod).rgb;\n}}\n\
                 fn opaque_depth(pixel: vec2<i32>) -> f32 {{\n    \
                 let last = vec2<i32>(textureDimensions(scene_depth)) - vec2<i32>(1);\n    \
                 return textureLoad(scene_depth, clamp(pixel, vec2<i32>(0), last), 0).r;\n}}\n\
                 @group(3) @binding({SCENE_VOLUMES}) var scene_volumes: texture_2d<f32>;\n\
                 @group(3) @binding({SCENE_VOLUME_DEPTH}) var scene_volume_depth: texture_2d<f32>;\n\
                 fn volume_far_normal(pixel: vec2<i32>) -> vec3<f32> {{\n    \
                 let last = vec2<i32>(textureDimensions(scene_volumes)) - vec2<i32>(1);\n    \
                 return textureLoad(scene_volumes, clamp(pixel, vec2<i32>(0), last), 0).xyz;\n}}\n\
                 fn volume_far_depth(pixel: vec2<i32>) -> f32 {{\n    \
                 let last = vec2<i32>(textureDimensions(scene_volume_depth)) - vec2<i32>(1);\n    \
                 return textureLoad(scene_volume_depth, clamp(pixel, vec2<i32>(0), last), 0).r;\n}}\n"
            )
        } else {
            "fn scene_behind(uv: vec2<f32>, lod: f32) -> vec3<f32> {\n    return vec3<f32>(0.0);\n}\n\
             fn opaque_depth(pixel: vec2<i32>) -> f32 {\n    return 1.0;\n}\n\
             fn volume_far_normal(pixel: vec2<i32>) -> vec3<f32> {\n    return vec3<f32>(0.0);\n}\n\
             fn volume_far_depth(pixel: vec2<i32>) -> f32 {\n    return 0.0;\n}\n"
                .to_string()
        }
    }
}

/// The bindings of the tonemap pass's group 2 ([`TONEMAP_INPUT`]), named as the WGSL variables.
pub mod tonemap {
    /// `scene`: the scene's linear HDR colour (multisampled or not).
    pub const SCENE: u32 = 0;
    /// `params`: `TonemapUniforms`, read-only storage.
    pub const PARAMS: u32 = 1;
    /// `params_data`: the same buffer as a uniform.
    pub const PARAMS_DATA: u32 = 2;
    /// Every binding with its WGSL variable's name.
    pub const ALL: [(&str, u32); 3] = [("scene", SCENE), ("params", PARAMS), ("params_data", PARAMS_DATA)];
}

/// The bindings of the deform pass's group 0 (`shaders/deform.wgsl`).
pub mod deform {
    /// `source`: the bind-pose mesh's vertices.
    pub const SOURCE: u32 = 0;
    /// `deform`: the mesh's morph deltas and skin influences.
    pub const DEFORM: u32 = 1;
    /// `poses`: each copy's `DeformParams`, morph weights and joint matrices.
    pub const POSES: u32 = 2;
    /// `posed`: the posed copies' vertices, copy after copy.
    pub const POSED: u32 = 3;
    /// Every binding with its WGSL variable's name.
    pub const ALL: [(&str, u32); 4] = [("source", SOURCE), ("deform", DEFORM), ("poses", POSES), ("posed", POSED)];
}

/// The bindings of the instance gather's group 0 (`shaders/instances.wgsl`).
pub mod gather {
    /// `instances`: every drawable entity's `InstanceData`.
    pub const INSTANCES: u32 = 0;
    /// `visible`: the visible instances' slots, in draw order.
    pub const VISIBLE: u32 = 1;
    /// `drawn`: the gathered `InstanceData`, the PBR pass's per-instance vertex buffer.
    pub const DRAWN: u32 = 2;
    /// `params`: `GatherParams`.
    pub const PARAMS: u32 = 3;
    /// Every binding with its WGSL variable's name.
    pub const ALL: [(&str, u32); 4] =
        [("instances", INSTANCES), ("visible", VISIBLE), ("drawn", DRAWN), ("params", PARAMS)];
}

use std::collections::HashMap;
use std::num::NonZeroU64;
use std::sync::Mutex;

use super::uniforms::{EnvironmentUniforms, FrameUniforms, LightsUniform, MaterialUniforms, ShadowUniforms};

/// Number of texture/sampler pairs in the material group ([`crate::ecs::TEXTURE_SLOTS`]).
pub const MATERIAL_TEXTURE_SLOTS: u32 = crate::ecs::TEXTURE_SLOTS.len() as u32;

/// The bits of a variant's `TEXTURES` that name texture slots (bit i for slot i).
pub const SLOT_BITS: u32 = (1 << MATERIAL_TEXTURE_SLOTS) - 1;

/// Textures and samplers every PBR variant's fragment stage binds besides the material's: the
/// shadow maps, the environment's four maps (specular, sheen, irradiance, LUT) and its panorama;
/// the shadow, environment and panorama samplers. A material may sample as many slots as the
/// device's per-stage limits leave ([`material_slot_budget`]).
pub const SCENE_STAGE_TEXTURES: u32 = 6;
/// Samplers of the PBR fragment stage outside the material group (see [`SCENE_STAGE_TEXTURES`]).
pub const SCENE_STAGE_SAMPLERS: u32 = 3;
/// What a transmissive variant binds besides (group 3, [`SCENE_COPY`]): the scene copy, the
/// opaque depth and the volumes' far sides (normals and depth); the copy's sampler.
pub const SCENE_COPY_TEXTURES: u32 = 4;
/// The transmissive variant's one more sampler (see [`SCENE_COPY_TEXTURES`]).
pub const SCENE_COPY_SAMPLERS: u32 = 1;

/// How many texture slots one material may sample on a device with `limits`: what the
/// per-stage texture and sampler limits leave after the scene's own, and a transmissive
/// material's scene copy (10, or 6 transmissive, at the downlevel 16).
pub fn material_slot_budget(limits: &wgpu::Limits, transmissive: bool) -> u32 {
    let (textures, samplers) = match transmissive {
        true => (SCENE_STAGE_TEXTURES + SCENE_COPY_TEXTURES, SCENE_STAGE_SAMPLERS + SCENE_COPY_SAMPLERS),
        false => (SCENE_STAGE_TEXTURES, SCENE_STAGE_SAMPLERS),
    };
    let textures = limits.max_sampled_textures_per_shader_stage.saturating_sub(textures);
    let samplers = limits.max_samplers_per_shader_stage.saturating_sub(samplers);
    textures.min(samplers)
}

/// `slots` (bit i for slot i) with at most `budget` set: where a material samples more slots
/// than the device can bind in one stage, the extensions' slots go first, the highest first
/// (the core five last). Also the dropped slots.
pub fn fit_slot_budget(slots: u32, budget: u32) -> (u32, u32) {
    let mut kept = slots & SLOT_BITS;
    let mut slot = MATERIAL_TEXTURE_SLOTS;
    while kept.count_ones() > budget && slot > 0 {
        slot -= 1;
        kept &= !(1 << slot);
    }
    (kept, slots & SLOT_BITS & !kept)
}

/// The bind-group layouts of the scene passes, created once per renderer.
#[derive(Debug)]
pub struct SceneLayouts {
    /// Group 0 ([`FRAME`]): frame and light buffers, each as storage and as a uniform.
    pub frame: wgpu::BindGroupLayout,
    /// Group 1 ([`ENVIRONMENT`]): the environment's uniforms, maps and samplers.
    pub environment: wgpu::BindGroupLayout,
    /// Group 2 ([`MATERIAL`]) by the texture slots a variant samples ([`SceneLayouts::material`]).
    materials: Mutex<HashMap<u32, wgpu::BindGroupLayout>>,
    /// Group 3 ([`SCENE_COPY`]) of the transmissive variants: the scene copy, its sampler and
    /// depth, and the volumes' far sides.
    pub scene_copy: wgpu::BindGroupLayout,
}

/// A layout entry for a read-only storage buffer holding one `T`: how every value that steers a
/// fragment shader's control flow and is not a pipeline constant (modes, light counts and kinds,
/// the wipe) is bound.
///
/// Not a uniform buffer, because Mesa's lavapipe (22.3, the software Vulkan driver here and a
/// common fallback) specialises shaders on the uniform values their branches read and, for each
/// render pass, leaks the specialised copy: about 0.3 MB per pass per frame, so a viewer left
/// open would grow without bound. Storage buffers are not specialised on. Pinned by
/// `game/tests/soak.rs`, which measures the process's memory over many frames.
///
/// Storage is only for those values, though: llvmpipe (Mesa 22.3) loads a storage value lane by
/// lane, bounds-checked, where a uniform is one load for all lanes. So the frame, light,
/// environment and tonemap buffers are bound twice, as storage and as a uniform (`frame_data`,
/// `lights_data`, `environment_data`, `params_data` in the shaders), and what no branch's
/// condition depends on alone (colours, matrices, intensities, a sun direction compared with
/// the pixel's) is read from the uniform. On an AMD EPYC (Zen 2) host the procedural sky's
/// seven storage reads cost the tonemap pass 55 of its 77 ms.
pub(crate) fn storage_entry<T>(
    binding: u32,
    visibility: wgpu::ShaderStages,
    dynamic: bool,
) -> wgpu::BindGroupLayoutEntry {
    buffer_entry::<T>(binding, visibility, wgpu::BufferBindingType::Storage { read_only: true }, dynamic)
}

/// A layout entry for a uniform buffer holding one `T` (data no branch reads: matrices, factors).
pub(crate) fn uniform_entry<T>(
    binding: u32,
    visibility: wgpu::ShaderStages,
    dynamic: bool,
) -> wgpu::BindGroupLayoutEntry {
    buffer_entry::<T>(binding, visibility, wgpu::BufferBindingType::Uniform, dynamic)
}

/// A fragment-stage layout entry for a filterable float texture of `view_dimension`.
pub(crate) fn texture_entry(binding: u32, view_dimension: wgpu::TextureViewDimension) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension,
            multisampled: false,
        },
        count: None,
    }
}

/// A fragment-stage layout entry for a 2D texture read with `textureLoad` (unfilterable float:
/// also a depth texture's binding).
pub(crate) fn unfilterable_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: false },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

/// A fragment-stage layout entry for a filtering sampler.
pub(crate) fn sampler_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
        count: None,
    }
}

/// A layout entry for a buffer of `ty` holding at least one `T`.
pub(crate) fn buffer_entry<T>(
    binding: u32,
    visibility: wgpu::ShaderStages,
    ty: wgpu::BufferBindingType,
    dynamic: bool,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: dynamic,
            min_binding_size: NonZeroU64::new(std::mem::size_of::<T>() as u64),
        },
        count: None,
    }
}

impl SceneLayouts {
    /// Creates the frame and environment layouts on `device` (the material's are made per set of
    /// slots, on first use).
    pub fn new(device: &wgpu::Device) -> Self {
        let all = wgpu::ShaderStages::VERTEX_FRAGMENT;
        let frame = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene::frame_layout"),
            entries: &[
                storage_entry::<FrameUniforms>(frame::FRAME, all, false),
                storage_entry::<LightsUniform>(frame::LIGHTS, all, false),
                uniform_entry::<FrameUniforms>(frame::FRAME_DATA, all, false),
                uniform_entry::<LightsUniform>(frame::LIGHTS_DATA, all, false),
                uniform_entry::<ShadowUniforms>(frame::SHADOWS_DATA, wgpu::ShaderStages::FRAGMENT, false),
                wgpu::BindGroupLayoutEntry {
                    binding: frame::SHADOW_MAPS,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2Array,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: frame::SHADOW_SAMPLER,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
            ],
        });
        let environment = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene::environment_layout"),
            entries: &[
                storage_entry::<EnvironmentUniforms>(environment::ENVIRONMENT, wgpu::ShaderStages::FRAGMENT, false),
                texture_entry(environment::SPECULAR_CUBE, wgpu::TextureViewDimension::Cube),
                texture_entry(environment::IRRADIANCE_CUBE, wgpu::TextureViewDimension::Cube),
                texture_entry(environment::BRDF_LUT, wgpu::TextureViewDimension::D2),
                sampler_entry(environment::ENVIRONMENT_SAMPLER),
                texture_entry(environment::SKY_PANORAMA, wgpu::TextureViewDimension::D2),
                sampler_entry(environment::PANORAMA_SAMPLER),
                uniform_entry::<EnvironmentUniforms>(
                    environment::ENVIRONMENT_DATA,
                    wgpu::ShaderStages::FRAGMENT,
                    false,
                ),
                texture_entry(environment::SHEEN_CUBE, wgpu::TextureViewDimension::Cube),
            ],
        });
        let scene_copy = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene::scene_copy_layout"),
            entries: &[
                texture_entry(scene_copy::SCENE_COPY, wgpu::TextureViewDimension::D2),
                sampler_entry(scene_copy::SCENE_COPY_SAMPLER),
                // The depths are read with textureLoad as unfilterable float textures: WGSL's
                // textureLoad of a depth texture does not translate to GLSL (wgpu 30's GL
                // backend).
                unfilterable_entry(scene_copy::SCENE_DEPTH),
                unfilterable_entry(scene_copy::SCENE_VOLUMES),
                unfilterable_entry(scene_copy::SCENE_VOLUME_DEPTH),
            ],
        });
        Self { frame, environment, materials: Mutex::new(HashMap::new()), scene_copy }
    }

    /// Group 2 ([`MATERIAL`]) for a variant sampling `slots` (bit i for texture slot i; bits past
    /// [`MATERIAL_TEXTURE_SLOTS`] are ignored): `MaterialUniforms`, and a texture/sampler pair
    /// for each slot in `slots` ([`material::wgsl`] declares the same). Made once per set.
    pub fn material(&self, device: &wgpu::Device, slots: u32) -> wgpu::BindGroupLayout {
        let slots = slots & SLOT_BITS;
        let mut layouts = self.materials.lock().unwrap_or_else(|e| e.into_inner());
        layouts
            .entry(slots)
            .or_insert_with(|| {
                let mut entries =
                    vec![uniform_entry::<MaterialUniforms>(material::MATERIAL, wgpu::ShaderStages::FRAGMENT, false)];
                for slot in (0..MATERIAL_TEXTURE_SLOTS).filter(|i| slots & (1 << i) != 0) {
                    entries.push(texture_entry(material::texture(slot), wgpu::TextureViewDimension::D2));
                    entries.push(sampler_entry(material::sampler(slot)));
                }
                device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some(&format!("scene::material_layout({slots:b})")),
                    entries: &entries,
                })
            })
            .clone()
    }
}
