// PBR forward pass: glTF metallic-roughness materials lit by punctual lights (Cook-Torrance) and
// by the environment (image-based lighting, common/ibl.wgsl).
// Output: linear HDR radiance (rgb) and coverage (a) into an Rgba16Float target.

const HALF_MAX: f32 = 65504.0;

// True only in the pipeline variant for masked materials (PipelineKey::masked). A shader that
// may discard has its depth test run after shading on software rasterisers (llvmpipe), so in
// every other variant the discard is compiled out and hidden fragments are never shaded.
override ALPHA_TEST: bool = false;
// The material's other switches, per pipeline variant (PipelineKey::blend, double_sided,
// unlit): alpha blending (the output's alpha is the base colour's), back faces shaded with the
// normal flipped, and KHR_materials_unlit.
override BLEND: bool = false;
override DOUBLE_SIDED: bool = false;
override UNLIT: bool = false;

// The material's texture slots that hold a texture (bit i for slot i: TEXTURE_* below), per
// pipeline variant (PipelineKey::textures). Software rasterisers run both sides of a branch, so
// a slot without a texture is compiled out rather than skipped at run time. With
// OCCLUSION_IN_METALLIC_ROUGHNESS the occlusion bit is clear and occlusion is the
// metallic-roughness texel's R (one texture holds both: materials.rs, OcclusionRead).
override TEXTURES: u32 = 31u;
// False in the variant for black environment maps (IblMaps::lights): every environment term is
// zero, and the three environment lookups are compiled out.
override ENVIRONMENT: bool = true;

// Of the sampled slots (bit i for slot i), those that read TEXCOORD_1, and those with a
// KHR_texture_transform other than the identity (PipelineKey::uv1, uv_transformed): each slot's
// UV set and transform are constants of the variant, not a per-pixel select.
override UV1_SLOTS: u32 = 0u;
override UV_TRANSFORMS: u32 = 31u;

// The frame's lights (LightSet in engine/src/render/passes/pbr.rs): how many, or DYNAMIC to read
// the count from the light buffer, and the kinds that occur (bit 1 << LIGHT_*). As constants the
// light loop has a fixed trip count, and the code of an absent kind is compiled out.
override LIGHT_COUNT: u32 = 255u;
override LIGHT_KINDS: u32 = 7u;

const TEXTURE_BASE_COLOR: u32 = 1u;
const TEXTURE_METALLIC_ROUGHNESS: u32 = 2u;
const TEXTURE_NORMAL: u32 = 4u;
const TEXTURE_OCCLUSION: u32 = 8u;
const TEXTURE_EMISSIVE: u32 = 16u;
const OCCLUSION_IN_METALLIC_ROUGHNESS: u32 = 32u;

// What the pass outputs (FrameUniforms.shading.y, or shading_b.y right of the wipe): ShadingMode::shader_id in engine/src/modes.rs.
const MODE_FULL: u32 = 0u;
const MODE_DIRECT: u32 = 1u;
const MODE_INDIRECT: u32 = 2u;
const MODE_EMISSIVE: u32 = 3u;
const MODE_DIRECT_DIFFUSE: u32 = 4u;
const MODE_DIRECT_SPECULAR: u32 = 5u;
const MODE_IBL_DIFFUSE: u32 = 6u;
const MODE_IBL_SPECULAR: u32 = 7u;
const MODE_D: u32 = 8u;
const MODE_G: u32 = 9u;
const MODE_F: u32 = 10u;
const MODE_N_DOT_L: u32 = 11u;
const MODE_PREFILTERED: u32 = 12u;
const MODE_SPLIT_SUM: u32 = 13u;
const MODE_ENERGY_COMPENSATION: u32 = 14u;
const MODE_SPECULAR_OCCLUSION: u32 = 15u;
const MODE_BASE_COLOR: u32 = 16u;
const MODE_METALLIC: u32 = 17u;
const MODE_ROUGHNESS: u32 = 18u;
const MODE_OCCLUSION: u32 = 19u;
const MODE_EMISSIVE_COLOR: u32 = 20u;
const MODE_ALPHA: u32 = 21u;
const MODE_UV0: u32 = 22u;
const MODE_GEOMETRIC_NORMAL: u32 = 23u;
const MODE_TANGENT: u32 = 24u;
const MODE_SHADING_NORMAL: u32 = 25u;

struct MaterialUniforms {
    base_color: vec4<f32>,
    // rgb = emissive colour factor, a = emissive strength.
    emissive: vec4<f32>,
    metallic: f32,
    roughness: f32,
    normal_scale: f32,
    occlusion_strength: f32,
    alpha_cutoff: f32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
    // KHR_texture_transform per slot: rows 2i and 2i+1 of slot i's 2x3 matrix.
    uv_transforms: array<vec4<f32>, 10>,
}

@group(2) @binding(0) var<uniform> material: MaterialUniforms;
@group(2) @binding(1) var base_color_texture: texture_2d<f32>;
@group(2) @binding(2) var base_color_sampler: sampler;
@group(2) @binding(3) var metallic_roughness_texture: texture_2d<f32>;
@group(2) @binding(4) var metallic_roughness_sampler: sampler;
@group(2) @binding(5) var normal_texture: texture_2d<f32>;
@group(2) @binding(6) var normal_sampler: sampler;
@group(2) @binding(7) var occlusion_texture: texture_2d<f32>;
@group(2) @binding(8) var occlusion_sampler: sampler;
@group(2) @binding(9) var emissive_texture: texture_2d<f32>;
@group(2) @binding(10) var emissive_sampler: sampler;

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

struct VertexOutput {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) world_normal: vec3<f32>,
    @location(2) world_tangent: vec4<f32>,
    @location(3) uv0: vec2<f32>,
    @location(4) uv1: vec2<f32>,
    @location(5) color: vec4<f32>,
}

@vertex
fn vs_main(in: VertexInput, object: InstanceInput) -> VertexOutput {
    let model = mat4x4<f32>(object.model_0, object.model_1, object.model_2, object.model_3);
    let world = model * vec4<f32>(in.position, 1.0);
    let normal_matrix = mat3x3<f32>(object.normal_x.xyz, object.normal_y.xyz, object.normal_z.xyz);
    let model3 = mat3x3<f32>(object.model_0.xyz, object.model_1.xyz, object.model_2.xyz);
    var out: VertexOutput;
    out.clip_position = frame_data.view_proj * world;
    out.world_position = world.xyz;
    out.world_normal = normal_matrix * in.normal;
    // A mirroring model matrix reverses the handedness of the tangent frame.
    out.world_tangent = vec4<f32>(model3 * in.tangent.xyz, in.tangent.w * object.normal_x.w);
    out.uv0 = in.uv0;
    out.uv1 = in.uv1;
    out.color = in.color;
    return out;
}

// Slot `slot`'s texel, or `neutral` (what the renderer's fallback texture holds) where the
// material has no texture there. The branch is on a pipeline constant, so the variant without
// the texture has no sample at all.
fn sample_slot(t: texture_2d<f32>, s: sampler, in: VertexOutput, slot: u32, flag: u32, neutral: vec4<f32>) -> vec4<f32> {
    if ((TEXTURES & flag) == 0u) {
        return neutral;
    }
    return textureSample(t, s, slot_uv(in, slot));
}

// Texture coordinates of texture slot `slot`: its UV set, then its KHR_texture_transform (both
// chosen by the variant's constants).
fn slot_uv(in: VertexOutput, slot: u32) -> vec2<f32> {
    var uv = in.uv0;
    if ((UV1_SLOTS & (1u << slot)) != 0u) {
        uv = in.uv1;
    }
    if ((UV_TRANSFORMS & (1u << slot)) == 0u) {
        return uv;
    }
    let h = vec3<f32>(uv, 1.0);
    return vec2<f32>(dot(material.uv_transforms[slot * 2u].xyz, h), dot(material.uv_transforms[slot * 2u + 1u].xyz, h));
}

// Irradiance at the shaded point from light `i` (per unit area facing the light) and the unit vector towards it.
struct LightSample {
    l: vec3<f32>,
    irradiance: vec3<f32>,
}

fn has_light_kind(kind: u32) -> bool {
    return (LIGHT_KINDS & (1u << kind)) != 0u;
}

fn sample_light(i: u32, position: vec3<f32>) -> LightSample {
    var s: LightSample;
    // The kind and the range steer branches: read from storage; the rest is data.
    let light = lights_data.lights[i];
    let only_suns = LIGHT_KINDS == (1u << LIGHT_DIRECTIONAL);
    if (only_suns || (has_light_kind(LIGHT_DIRECTIONAL) && lights.lights[i].kind == LIGHT_DIRECTIONAL)) {
        s.l = -light.direction;
        s.irradiance = light.color * light.intensity;
        return s;
    }
    let to_light = light.position - position;
    let d2 = max(dot(to_light, to_light), 1e-8);
    s.l = to_light * inverseSqrt(d2);
    // Inverse-square falloff with the smooth range window of KHR_lights_punctual.
    var attenuation = 1.0 / d2;
    if (lights.lights[i].range > 0.0) {
        let r = d2 / (light.range * light.range);
        attenuation = attenuation * clamp(1.0 - r * r, 0.0, 1.0);
    }
    if (has_light_kind(LIGHT_SPOT) && lights.lights[i].kind == LIGHT_SPOT) {
        let cd = dot(light.direction, -s.l);
        let t = clamp((cd - light.cos_outer) / max(light.cos_inner - light.cos_outer, 1e-4), 0.0, 1.0);
        attenuation = attenuation * t * t;
    }
    s.irradiance = light.color * light.intensity * attenuation;
    return s;
}

@fragment
fn fs_main(in: VertexOutput, @builtin(front_facing) front_facing: bool) -> @location(0) vec4<f32> {
    // Every texture is sampled first, before any discard: implicit-derivative sampling must stay
    // in uniform control flow (llvmpipe samples mip 0 after a discard).
    let base_sample = sample_slot(base_color_texture, base_color_sampler, in, 0u, TEXTURE_BASE_COLOR, vec4<f32>(1.0));
    let mr = sample_slot(metallic_roughness_texture, metallic_roughness_sampler, in, 1u, TEXTURE_METALLIC_ROUGHNESS, vec4<f32>(1.0));
    let tn = sample_slot(normal_texture, normal_sampler, in, 2u, TEXTURE_NORMAL, vec4<f32>(0.5, 0.5, 1.0, 1.0)).xyz * 2.0 - 1.0;
    var occlusion_sample = sample_slot(occlusion_texture, occlusion_sampler, in, 3u, TEXTURE_OCCLUSION, vec4<f32>(1.0)).r;
    if ((TEXTURES & OCCLUSION_IN_METALLIC_ROUGHNESS) != 0u) {
        occlusion_sample = mr.r;
    }
    let emissive_sample = sample_slot(emissive_texture, emissive_sampler, in, 4u, TEXTURE_EMISSIVE, vec4<f32>(1.0)).rgb;

    let base = material.base_color * base_sample * in.color;
    if (ALPHA_TEST && base.a < material.alpha_cutoff) {
        discard;
    }
    // glTF packs roughness in G and metalness in B.
    let metallic = clamp(material.metallic * mr.b, 0.0, 1.0);
    let roughness = clamp(material.roughness * mr.g, 0.0, 1.0);

    var n = normalize(in.world_normal);
    // Tangent-space normal map (glTF: +Y up in the texture, bitangent sign in tangent.w), applied
    // only with a texture: 8-bit encodings have no exact zero (128/255 tilts normals by 0.3 degrees).
    let t_raw = in.world_tangent.xyz;
    let has_frame = dot(t_raw, t_raw) > 1e-12;
    var t = vec3<f32>(1.0, 0.0, 0.0);
    var b = vec3<f32>(0.0, 1.0, 0.0);
    if (has_frame) {
        t = normalize(t_raw - n * dot(n, t_raw));
        b = cross(n, t) * in.world_tangent.w;
    }
    // Back faces of double-sided materials: the whole frame flips (as the glTF Sample Viewer does).
    if (DOUBLE_SIDED && !front_facing) {
        n = -n;
        t = -t;
        b = -b;
    }
    let geometric_normal = n;
    if ((TEXTURES & TEXTURE_NORMAL) != 0u && has_frame) {
        let mapped = mat3x3<f32>(t, b, n) * vec3<f32>(tn.xy * material.normal_scale, tn.z);
        if (dot(mapped, mapped) > 1e-12) {
            n = normalize(mapped);
        }
    }

    // Every term is computed in every mode, and the mode picks one below: one switch, no
    // variants of the shader, and the parts add up to the whole by construction.
    let v = normalize(frame_data.camera_position.xyz - in.world_position);
    // This pixel's side of the wipe: x = visibility, y = mode, z = diffuse, w = multiscatter.
    let shading = shading_at(in.clip_position.x);
    var direct_diffuse = vec3<f32>(0.0);
    var direct_specular = vec3<f32>(0.0);
    // The factors of the first light, for the per-light term views.
    var first: BrdfLobes;
    var count = min(lights.count.x, MAX_LIGHTS);
    if (LIGHT_COUNT != DYNAMIC) {
        count = LIGHT_COUNT;
    }
    for (var i = 0u; i < count; i = i + 1u) {
        let s = sample_light(i, in.world_position);
        let lobes = brdf_lobes(n, v, s.l, base.rgb, metallic, roughness, shading.x, shading.z);
        direct_diffuse = direct_diffuse + lobes.diffuse * s.irradiance * lobes.n_dot_l;
        direct_specular = direct_specular + lobes.specular * s.irradiance * lobes.n_dot_l;
        if (i == 0u) {
            first = lobes;
        }
    }
    // The occlusion texture (R, with strength) attenuates indirect light only (glTF 2.0 spec, 3.9.3).
    let ao = 1.0 + material.occlusion_strength * (occlusion_sample - 1.0);
    var indirect = no_indirect_light(n, v, roughness, ao);
    if (ENVIRONMENT) {
        indirect = indirect_light(n, v, base.rgb, metallic, roughness, ao, shading.w == 1u);
    }
    let emissive_color = material.emissive.rgb * emissive_sample;
    var emitted = emissive_color * material.emissive.a;
    // KHR_materials_unlit: the base colour is the radiance, counted as emission so the parts
    // still add up to the image.
    if (UNLIT) {
        direct_diffuse = vec3<f32>(0.0);
        direct_specular = vec3<f32>(0.0);
        indirect.diffuse = vec3<f32>(0.0);
        indirect.specular = vec3<f32>(0.0);
        emitted = base.rgb;
    }

    var radiance = vec3<f32>(0.0);
    switch shading.y {
        case MODE_FULL: { radiance = direct_diffuse + direct_specular + indirect.diffuse + indirect.specular + emitted; }
        case MODE_DIRECT: { radiance = direct_diffuse + direct_specular; }
        case MODE_INDIRECT: { radiance = indirect.diffuse + indirect.specular; }
        case MODE_EMISSIVE: { radiance = emitted; }
        case MODE_DIRECT_DIFFUSE: { radiance = direct_diffuse; }
        case MODE_DIRECT_SPECULAR: { radiance = direct_specular; }
        case MODE_IBL_DIFFUSE: { radiance = indirect.diffuse; }
        case MODE_IBL_SPECULAR: { radiance = indirect.specular; }
        case MODE_D: { radiance = vec3<f32>(first.d); }
        case MODE_G: { radiance = vec3<f32>(first.g); }
        case MODE_F: { radiance = first.f; }
        case MODE_N_DOT_L: { radiance = vec3<f32>(first.n_dot_l); }
        case MODE_PREFILTERED: { radiance = indirect.prefiltered; }
        case MODE_SPLIT_SUM: { radiance = indirect.split_sum; }
        case MODE_ENERGY_COMPENSATION: { radiance = indirect.energy_compensation; }
        case MODE_SPECULAR_OCCLUSION: { radiance = vec3<f32>(indirect.specular_occlusion); }
        case MODE_BASE_COLOR: { radiance = base.rgb; }
        case MODE_METALLIC: { radiance = vec3<f32>(metallic); }
        case MODE_ROUGHNESS: { radiance = vec3<f32>(roughness); }
        case MODE_OCCLUSION: { radiance = vec3<f32>(ao); }
        case MODE_EMISSIVE_COLOR: { radiance = emissive_color; }
        case MODE_ALPHA: { radiance = vec3<f32>(base.a); }
        case MODE_UV0: { radiance = vec3<f32>(fract(in.uv0), 0.0); }
        case MODE_GEOMETRIC_NORMAL: { radiance = geometric_normal * 0.5 + 0.5; }
        case MODE_TANGENT: { radiance = select(vec3<f32>(0.0), t * 0.5 + 0.5, has_frame); }
        case MODE_SHADING_NORMAL: { radiance = n * 0.5 + 0.5; }
        default: { radiance = vec3<f32>(0.0); }
    }

    var alpha = 1.0;
    if (BLEND) {
        alpha = base.a;
    }
    // Rgba16Float saturates to +inf above 65504; keep highlights finite so tone curves stay defined.
    return vec4<f32>(min(radiance, vec3<f32>(HALF_MAX)), alpha);
}
