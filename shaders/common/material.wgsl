// A glTF material as the scene passes read it (the PBR pass, and the shadow pass for the alpha
// of masked and blended casters): its uniforms and textures (group 2), the texture slots a
// pipeline variant samples, and the mesh's vertex and per-instance inputs.

// The material's texture slots that hold a texture (bit i for slot i: TEXTURE_* below), per
// pipeline variant (PipelineKey::textures). Software rasterisers run both sides of a branch, so
// a slot without a texture is compiled out rather than skipped at run time: the variant's module
// declares only the slots it samples (the NAME_texel functions below). With
// OCCLUSION_IN_METALLIC_ROUGHNESS the occlusion bit is clear and occlusion is the
// metallic-roughness texel's R (one texture holds both: materials.rs, OcclusionRead).
override TEXTURES: u32 = 524287u;

// Of the sampled slots (bit i for slot i), those that read TEXCOORD_1, and those with a
// KHR_texture_transform other than the identity (PipelineKey::uv1, uv_transformed): each slot's
// UV set and transform are constants of the variant, not a per-pixel select.
override UV1_SLOTS: u32 = 0u;
override UV_TRANSFORMS: u32 = 524287u;

const TEXTURE_BASE_COLOR: u32 = 1u;
const TEXTURE_METALLIC_ROUGHNESS: u32 = 2u;
const TEXTURE_NORMAL: u32 = 4u;
const TEXTURE_OCCLUSION: u32 = 8u;
const TEXTURE_EMISSIVE: u32 = 16u;
const TEXTURE_SPECULAR: u32 = 32u;
const TEXTURE_SPECULAR_COLOR: u32 = 64u;
const TEXTURE_CLEARCOAT: u32 = 128u;
const TEXTURE_CLEARCOAT_ROUGHNESS: u32 = 256u;
const TEXTURE_CLEARCOAT_NORMAL: u32 = 512u;
const TEXTURE_ANISOTROPY: u32 = 1024u;
const TEXTURE_IRIDESCENCE: u32 = 2048u;
const TEXTURE_IRIDESCENCE_THICKNESS: u32 = 4096u;
const TEXTURE_SHEEN_COLOR: u32 = 8192u;
const TEXTURE_SHEEN_ROUGHNESS: u32 = 16384u;
const TEXTURE_TRANSMISSION: u32 = 32768u;
const TEXTURE_THICKNESS: u32 = 65536u;
const TEXTURE_DIFFUSE_TRANSMISSION: u32 = 131072u;
const TEXTURE_DIFFUSE_TRANSMISSION_COLOR: u32 = 262144u;
const OCCLUSION_IN_METALLIC_ROUGHNESS: u32 = 524288u;

// A KHR_texture_transform as the rows of its 2x3 matrix: uv' = (dot(u, (uv, 1)), dot(v, (uv, 1))).
struct UvTransformRows {
    u: vec3<f32>,
    _pad0: f32,
    v: vec3<f32>,
    _pad1: f32,
}

struct MaterialUniforms {
    base_color: vec4<f32>,
    emissive: vec3<f32>,
    // KHR_materials_emissive_strength.
    emissive_strength: f32,
    metallic: f32,
    roughness: f32,
    normal_scale: f32,
    occlusion_strength: f32,
    alpha_cutoff: f32,
    // KHR_materials_ior, KHR_materials_specular (strength, linear F0 tint), KHR_materials_clearcoat.
    ior: f32,
    specular: f32,
    clearcoat: f32,
    specular_color: vec3<f32>,
    clearcoat_roughness: f32,
    clearcoat_normal_scale: f32,
    // KHR_materials_anisotropy: strength, and rotation from the tangent (radians).
    anisotropy_strength: f32,
    anisotropy_rotation: f32,
    // KHR_materials_iridescence: factor, the film's index, and its thickness range (nm).
    iridescence: f32,
    iridescence_ior: f32,
    iridescence_thickness_min: f32,
    iridescence_thickness_max: f32,
    // KHR_materials_sheen: perceptual roughness and linear colour.
    sheen_roughness: f32,
    sheen_color: vec3<f32>,
    // KHR_materials_transmission's factor; KHR_materials_volume's attenuation colour, thickness
    // (0: thin-walled) and attenuation distance (0: infinite); KHR_materials_dispersion.
    transmission: f32,
    attenuation_color: vec3<f32>,
    thickness: f32,
    attenuation_distance: f32,
    dispersion: f32,
    _pad0: vec2<f32>,
    // KHR_materials_diffuse_transmission: the transmitted light's linear colour, and the factor.
    diffuse_transmission_color: vec3<f32>,
    diffuse_transmission: f32,
    // KHR_texture_transform per slot (TEXTURE_* order).
    uv_transforms: array<UvTransformRows, 19>,
}

@group(2) @binding(0) var<uniform> material: MaterialUniforms;
// The slots' textures and samplers, and the functions that read them (NAME_texel, a filtered
// sample, and NAME_texel_top, mip 0), follow this file: the renderer writes them per pipeline
// variant, declaring only the slots the variant samples (render/bindings.rs, material::wgsl).

struct VertexInput {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) tangent: vec4<f32>,
    @location(3) uv0: vec2<f32>,
    @location(4) uv1: vec2<f32>,
    @location(5) color: vec4<f32>,
}

// The drawn instance's InstanceData (shaders/instances.wgsl), from the per-instance vertex
// buffer: the model matrix's columns, then the normal matrix's (normal_x.w = -1 where the model
// matrix mirrors, else 1).
struct InstanceInput {
    @location(6) model_0: vec4<f32>,
    @location(7) model_1: vec4<f32>,
    @location(8) model_2: vec4<f32>,
    @location(9) model_3: vec4<f32>,
    @location(10) normal_x: vec4<f32>,
    @location(11) normal_y: vec4<f32>,
    @location(12) normal_z: vec4<f32>,
}

// Texture coordinates of texture slot `slot`: its UV set, then its KHR_texture_transform (both
// chosen by the variant's constants).
fn slot_uv(uv0: vec2<f32>, uv1: vec2<f32>, slot: u32) -> vec2<f32> {
    var uv = uv0;
    if ((UV1_SLOTS & (1u << slot)) != 0u) {
        uv = uv1;
    }
    if ((UV_TRANSFORMS & (1u << slot)) == 0u) {
        return uv;
    }
    let h = vec3<f32>(uv, 1.0);
    let m = material.uv_transforms[slot];
    return vec2<f32>(dot(m.u, h), dot(m.v, h));
}
