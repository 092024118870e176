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
// KHR_materials_clearcoat with a coat (PipelineKey::clearcoat): without it the coat's lobe,
// textures and lookups are compiled out.
override CLEARCOAT: bool = false;
// KHR_materials_anisotropy with a strength (PipelineKey::anisotropy): the anisotropic specular
// lobe (anisotropy.wgsl); without it the isotropic lobe alone.
override ANISOTROPY: bool = false;
// KHR_materials_sheen with a colour: the sheen's lobe over the material (sheen.wgsl).
override SHEEN: bool = false;
// KHR_materials_transmission: TRANSMISSION, in transmission.wgsl; KHR_materials_diffuse_transmission:
// DIFFUSE_TRANSMISSION, in diffuse_transmission.wgsl.

// False in the variant for black environment maps (IblMaps::lights): every environment term is
// zero, and the three environment lookups are compiled out.
override ENVIRONMENT: bool = true;

// The frame's lights (LightSet in engine/src/render/passes/pbr.rs): how many, or DYNAMIC to read
// the count from the light buffer, and the kinds that occur (bit 1 << LIGHT_*). As constants the
// light loop has a fixed trip count, and the code of an absent kind is compiled out.
override LIGHT_COUNT: u32 = 255u;
override LIGHT_KINDS: u32 = 7u;
// The frame's shadows (ShadowVariant in engine/src/render/passes/pbr.rs): how the maps are read
// (ShadowFilter::shader_id; 0 when no light casts: the shadow code is compiled out, 1 one
// bilinear comparison, 2 four of them), which lights cast (bit i for light i, or DYNAMIC: read
// each light's shadow_view), and a directional light's cascades.
override SHADOW_FILTER: u32 = 2u;
override SHADOW_LIGHTS: u32 = 255u;
override SHADOW_CASCADES: u32 = 3u;

// What the pass outputs (ShadingSwitches.mode): ShadingMode::shader_id in engine/src/modes.rs.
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
const MODE_SHADOW: u32 = 26u;
const MODE_CLEARCOAT: u32 = 27u;
const MODE_DIRECT_CLEARCOAT: u32 = 28u;
const MODE_IBL_CLEARCOAT: u32 = 29u;
const MODE_CLEARCOAT_FRESNEL: u32 = 30u;
const MODE_CLEARCOAT_FACTOR: u32 = 31u;
const MODE_CLEARCOAT_ROUGHNESS: u32 = 32u;
const MODE_CLEARCOAT_NORMAL: u32 = 33u;
const MODE_SPECULAR_WEIGHT: u32 = 34u;
const MODE_SPECULAR_COLOR: u32 = 35u;
const MODE_IOR: u32 = 36u;
const MODE_ANISOTROPY_STRENGTH: u32 = 37u;
const MODE_ANISOTROPY_DIRECTION: u32 = 38u;
const MODE_IRIDESCENCE_FRESNEL: u32 = 39u;
const MODE_IRIDESCENCE_FACTOR: u32 = 40u;
const MODE_IRIDESCENCE_THICKNESS: u32 = 41u;
const MODE_SHEEN: u32 = 42u;
const MODE_DIRECT_SHEEN: u32 = 43u;
const MODE_IBL_SHEEN: u32 = 44u;
const MODE_SHEEN_SCALING: u32 = 45u;
const MODE_SHEEN_COLOR: u32 = 46u;
const MODE_SHEEN_ROUGHNESS: u32 = 47u;
const MODE_TRANSMISSION: u32 = 48u;
const MODE_DIRECT_TRANSMISSION: u32 = 49u;
const MODE_IBL_TRANSMISSION: u32 = 50u;
const MODE_TRANSMISSION_FACTOR: u32 = 51u;
const MODE_THICKNESS: u32 = 52u;
const MODE_DIFFUSE_TRANSMISSION: u32 = 53u;
const MODE_DIRECT_DIFFUSE_TRANSMISSION: u32 = 54u;
const MODE_IBL_DIFFUSE_TRANSMISSION: u32 = 55u;
const MODE_DIFFUSE_TRANSMISSION_FACTOR: u32 = 56u;
const MODE_DIFFUSE_TRANSMISSION_COLOR: u32 = 57u;



struct VertexOutput {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) world_normal: vec3<f32>,
    @location(2) world_tangent: vec4<f32>,
    @location(3) uv0: vec2<f32>,
    @location(4) uv1: vec2<f32>,
    @location(5) color: vec4<f32>,
    // The instance's scale (the mean of its model matrix's column lengths), which a volume's
    // thickness is in; set in the (diffusely) transmissive variants only.
    @location(6) @interpolate(flat) volume_scale: f32,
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
    if (TRANSMISSION || DIFFUSE_TRANSMISSION) {
        out.volume_scale = (length(model3[0]) + length(model3[1]) + length(model3[2])) / 3.0;
    }
    return out;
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

// Which of light i's shadow views holds `position`: a directional light's cascade by view
// depth, a point light's cube face by the major axis towards it, a spot light's one view. The
// first view and the splits are data (uniform, indexed by the light); the kind is read only where
// the frame has lights of more than one kind.
fn shadow_view_at(i: u32, position: vec3<f32>) -> u32 {
    let first = lights_data.lights[i].shadow_view;
    var kind = LIGHT_DIRECTIONAL;
    if (LIGHT_KINDS == (1u << LIGHT_POINT)) {
        kind = LIGHT_POINT;
    } else if (LIGHT_KINDS == (1u << LIGHT_SPOT)) {
        kind = LIGHT_SPOT;
    } else if (LIGHT_KINDS != (1u << LIGHT_DIRECTIONAL)) {
        kind = lights.lights[i].kind;
    }
    if (kind == LIGHT_POINT) {
        let d = position - lights_data.lights[i].position;
        let a = abs(d);
        if (a.x >= a.y && a.x >= a.z) {
            return first + select(1u, 0u, d.x > 0.0);
        }
        if (a.y >= a.z) {
            return first + select(3u, 2u, d.y > 0.0);
        }
        return first + select(5u, 4u, d.z > 0.0);
    }
    if (kind != LIGHT_DIRECTIONAL) {
        return first;
    }
    // Past each cascade's far end, the next: selects on the splits (data), not branches.
    let depth = -(frame_data.view * vec4<f32>(position, 1.0)).z;
    let splits = shadows_data.splits[i];
    var view = first;
    view = view + select(0u, 1u, SHADOW_CASCADES > 1u && depth > splits.x);
    view = view + select(0u, 1u, SHADOW_CASCADES > 2u && depth > splits.y);
    view = view + select(0u, 1u, SHADOW_CASCADES > 3u && depth > splits.z);
    return view;
}

// Whether light i casts: the variant's constant, or its shadow view where the light count is
// read from the buffer.
fn casts_shadow(i: u32) -> bool {
    if (SHADOW_FILTER == 0u) {
        return false;
    }
    if (SHADOW_LIGHTS != DYNAMIC) {
        return (SHADOW_LIGHTS & (1u << i)) != 0u;
    }
    return lights.lights[i].shadow_view != NO_SHADOW;
}

// The fraction of light i that reaches `position` past its shadow casters (1 where it casts
// none), from its shadow map: the receiver moved towards the light by the depth bias and along
// its geometric normal by the normal bias (both in texels of the map there; the normal offset
// scaled by the sine of the angle of incidence, Holbert 2011), then compared with the map by
// one bilinear comparison or four (percentage-closer filtering, Reeves et al. 1987: a 3x3-texel
// tent). Outside the map: lit.
fn light_visibility(i: u32, position: vec3<f32>, normal: vec3<f32>, l: vec3<f32>) -> f32 {
    if (!casts_shadow(i)) {
        return 1.0;
    }
    let index = shadow_view_at(i, position);
    let view = shadows_data.views[index];
    // Where every light is a sun, every map is orthographic: no w, no divide.
    let only_suns = LIGHT_KINDS == (1u << LIGHT_DIRECTIONAL);
    var texel = view.texel;
    if (!only_suns) {
        texel = texel * select(1.0, (view.view_proj * vec4<f32>(position, 1.0)).w, view.perspective == 1u);
    }
    let cos_l = clamp(dot(normal, l), -1.0, 1.0);
    let sin_l = sqrt(max(1.0 - cos_l * cos_l, 0.0));
    let n = select(-normal, normal, cos_l >= 0.0);
    let biased = position + texel * (l * shadows_data.depth_bias + n * (shadows_data.normal_bias * sin_l));
    let clip = view.view_proj * vec4<f32>(biased, 1.0);
    var ndc = clip.xyz;
    if (!only_suns) {
        if (clip.w <= 0.0) {
            return 1.0;
        }
        ndc = clip.xyz / clip.w;
    }
    let uv = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
    if (any(uv < vec2<f32>(0.0)) || any(uv > vec2<f32>(1.0)) || ndc.z > 1.0) {
        return 1.0;
    }
    let depth = max(ndc.z, 0.0);
    if (SHADOW_FILTER == 1u) {
        return textureSampleCompareLevel(shadow_maps, shadow_sampler, uv, index, depth);
    }
    // Four bilinear comparisons half a texel out on each diagonal: a 3x3-texel tent (weights
    // 1 2 1 by 1 2 1), the cost of four taps.
    let h = 0.5 * shadows_data.texel_uv;
    var sum = textureSampleCompareLevel(shadow_maps, shadow_sampler, uv + vec2<f32>(-h, -h), index, depth);
    sum = sum + textureSampleCompareLevel(shadow_maps, shadow_sampler, uv + vec2<f32>(h, -h), index, depth);
    sum = sum + textureSampleCompareLevel(shadow_maps, shadow_sampler, uv + vec2<f32>(-h, h), index, depth);
    sum = sum + textureSampleCompareLevel(shadow_maps, shadow_sampler, uv + vec2<f32>(h, h), index, depth);
    return sum * 0.25;
}

// The fragment stage in four steps, as Filament's shading_lit.fs: the material's inputs
// (sample_material: every texture read once), the surface they describe at this pixel
// (surface_at: tangent frame, normal map, occlusion), the light arriving from each source
// (evaluate_lights, evaluate_ibl, evaluate_emission into one Lighting), and the lab's selection
// of what to output (mode_radiance). A new lobe is a field of Lighting, one function filling it,
// and its mode's case; a material extension's layer is a file of its own, compiled in by its
// pipeline constant (clearcoat.wgsl: CLEARCOAT; anisotropy.wgsl: ANISOTROPY).

// The material's texels at this pixel, factors not yet applied; neutral where a slot is empty.
struct MaterialSamples {
    base_color: vec4<f32>,
    // Occlusion in R (when packed), roughness in G, metalness in B (glTF).
    metallic_roughness: vec4<f32>,
    // The tangent-space normal, in [-1, 1].
    normal: vec3<f32>,
    occlusion: f32,
    emissive: vec3<f32>,
    // KHR_materials_specular: strength (A) and colour (RGB).
    specular: f32,
    specular_color: vec3<f32>,
    // KHR_materials_clearcoat: factor (R), roughness (G), the coat's tangent-space normal.
    clearcoat: f32,
    clearcoat_roughness: f32,
    clearcoat_normal: vec3<f32>,
    // KHR_materials_anisotropy: direction (RG, in [0, 1]) and strength (B).
    anisotropy: vec3<f32>,
    // KHR_materials_iridescence: factor (R) and where the thickness lies in its range (G).
    iridescence: f32,
    iridescence_thickness: f32,
    // KHR_materials_sheen: colour (RGB, sRGB-decoded) and roughness (A).
    sheen_color: vec3<f32>,
    sheen_roughness: f32,
    // KHR_materials_transmission's factor (R) and KHR_materials_volume's thickness (G).
    transmission: f32,
    thickness: f32,
    // KHR_materials_diffuse_transmission: factor (A) and colour (RGB, sRGB-decoded).
    diffuse_transmission: f32,
    diffuse_transmission_color: vec3<f32>,
}

// Every texture is sampled here, before any discard: implicit-derivative sampling must stay in
// uniform control flow (llvmpipe samples mip 0 after a discard).
fn sample_material(in: VertexOutput) -> MaterialSamples {
    var m: MaterialSamples;
    m.base_color = base_color_texel(in.uv0, in.uv1);
    m.metallic_roughness = metallic_roughness_texel(in.uv0, in.uv1);
    m.normal = normal_texel(in.uv0, in.uv1).xyz * 2.0 - 1.0;
    m.occlusion = occlusion_texel(in.uv0, in.uv1).r;
    if ((TEXTURES & OCCLUSION_IN_METALLIC_ROUGHNESS) != 0u) {
        m.occlusion = m.metallic_roughness.r;
    }
    m.emissive = emissive_texel(in.uv0, in.uv1).rgb;
    m.specular = specular_texel(in.uv0, in.uv1).a;
    m.specular_color = specular_color_texel(in.uv0, in.uv1).rgb;
    m.clearcoat = clearcoat_texel(in.uv0, in.uv1).r;
    m.clearcoat_roughness = clearcoat_roughness_texel(in.uv0, in.uv1).g;
    m.clearcoat_normal = clearcoat_normal_texel(in.uv0, in.uv1).xyz * 2.0 - 1.0;
    m.anisotropy = anisotropy_texel(in.uv0, in.uv1).rgb;
    m.iridescence = iridescence_texel(in.uv0, in.uv1).r;
    m.iridescence_thickness = iridescence_thickness_texel(in.uv0, in.uv1).g;
    m.sheen_color = sheen_color_texel(in.uv0, in.uv1).rgb;
    m.sheen_roughness = sheen_roughness_texel(in.uv0, in.uv1).a;
    m.transmission = transmission_texel(in.uv0, in.uv1).r;
    m.thickness = thickness_texel(in.uv0, in.uv1).g;
    m.diffuse_transmission = diffuse_transmission_texel(in.uv0, in.uv1).a;
    m.diffuse_transmission_color = diffuse_transmission_color_texel(in.uv0, in.uv1).rgb;
    return m;
}

// The shading frame at this pixel: the interpolated normal and tangent, flipped on the back
// faces of double-sided materials.
struct TangentFrame {
    n: vec3<f32>,
    t: vec3<f32>,
    b: vec3<f32>,
    // The mesh has a tangent here (else t and b are placeholders).
    has_frame: bool,
}

fn tangent_frame(in: VertexOutput, front_facing: bool) -> TangentFrame {
    var f: TangentFrame;
    f.n = normalize(in.world_normal);
    let t_raw = in.world_tangent.xyz;
    f.has_frame = dot(t_raw, t_raw) > 1e-12;
    f.t = vec3<f32>(1.0, 0.0, 0.0);
    f.b = vec3<f32>(0.0, 1.0, 0.0);
    if (f.has_frame) {
        f.t = normalize(t_raw - f.n * dot(f.n, t_raw));
        // glTF: the bitangent's sign is tangent.w.
        f.b = cross(f.n, f.t) * in.world_tangent.w;
    }
    // Back faces of double-sided materials: the whole frame flips (as the glTF Sample Viewer does).
    if (DOUBLE_SIDED && !front_facing) {
        f.n = -f.n;
        f.t = -f.t;
        f.b = -f.b;
    }
    return f;
}

// What the lights see at this pixel: the material's values with their factors applied, and the
// shading frame.
struct Surface {
    // Linear base colour (factor x texel x vertex colour) and alpha.
    base_color: vec4<f32>,
    metallic: f32,
    roughness: f32,
    // The occlusion texture's attenuation of indirect light, with its strength.
    ao: f32,
    // Emissive colour (factor x texel), before the strength.
    emissive_color: vec3<f32>,
    // The shading normal (normal-mapped where a normal texture and a tangent exist).
    n: vec3<f32>,
    // The interpolated normal, before the normal map.
    geometric_normal: vec3<f32>,
    tbn: TangentFrame,
    // Unit vector towards the camera.
    v: vec3<f32>,
    position: vec3<f32>,
    // The core BRDF's F0 and F90 (KHR_materials_ior and KHR_materials_specular included), and
    // the specular strength and colour they are made from.
    reflect: Reflectance,
    specular: f32,
    specular_color: vec3<f32>,
    // KHR_materials_clearcoat: factor, perceptual roughness, normal, and the layering weight
    // factor x Fresnel (0 in the variant without a coat).
    clearcoat: f32,
    clearcoat_roughness: f32,
    clearcoat_normal: vec3<f32>,
    clearcoat_fresnel: f32,
    // KHR_materials_anisotropy: strength, the GGX alphas along and across the stretch
    // (alpha_t = mix(alpha, 1, strength^2), alpha_b = alpha) and the directions they are along
    // (0 in the variant without it).
    anisotropy: f32,
    anisotropic_alpha: vec2<f32>,
    anisotropic_t: vec3<f32>,
    anisotropic_b: vec3<f32>,
    // KHR_materials_iridescence: factor and film thickness in nm (0 in the variant without it;
    // the film's Fresnel is in `reflect`).
    iridescence: f32,
    iridescence_thickness: f32,
    // KHR_materials_sheen: colour, roughness, its albedo E_sheen(N.V), and what that leaves the
    // base of the environment's light, 1 - max(colour) E_sheen(N.V) (0, 0, 0 and 1 in the
    // variant without it).
    sheen_color: vec3<f32>,
    sheen_roughness: f32,
    sheen_albedo: f32,
    sheen_scaling: f32,
    // KHR_materials_transmission and KHR_materials_volume: the transmitted fraction and the
    // volume's thickness in world units (0 thin-walled; both 0 in the variants without it).
    transmission: f32,
    thickness: f32,
    // KHR_materials_diffuse_transmission: the diffusely transmitted fraction and its colour (0
    // and black in the variant without it).
    diffuse_transmission: f32,
    diffuse_transmission_color: vec3<f32>,
}

fn surface_at(in: VertexOutput, front_facing: bool, m: MaterialSamples, base: vec4<f32>) -> Surface {
    var s: Surface;
    s.base_color = base;
    // glTF packs roughness in G and metalness in B.
    s.metallic = clamp(material.metallic * m.metallic_roughness.b, 0.0, 1.0);
    s.roughness = clamp(material.roughness * m.metallic_roughness.g, 0.0, 1.0);
    // The occlusion texture (R, with strength) attenuates indirect light only (glTF 2.0 spec, 3.9.3).
    s.ao = 1.0 + material.occlusion_strength * (m.occlusion - 1.0);
    s.emissive_color = material.emissive * m.emissive;
    s.tbn = tangent_frame(in, front_facing);
    s.geometric_normal = s.tbn.n;
    s.n = s.tbn.n;
    // Tangent-space normal map (glTF: +Y up in the texture), applied only with a texture: 8-bit
    // encodings have no exact zero (128/255 tilts normals by 0.3 degrees).
    if ((TEXTURES & TEXTURE_NORMAL) != 0u && s.tbn.has_frame) {
        let mapped = mat3x3<f32>(s.tbn.t, s.tbn.b, s.tbn.n) * vec3<f32>(m.normal.xy * material.normal_scale, m.normal.z);
        if (dot(mapped, mapped) > 1e-12) {
            s.n = normalize(mapped);
        }
    }
    s.v = normalize(frame_data.camera_position - in.world_position);
    s.position = in.world_position;
    s.specular = clamp(material.specular * m.specular, 0.0, 1.0);
    s.specular_color = material.specular_color * m.specular_color;
    s.reflect = reflectance(s.base_color.rgb, s.metallic, material.ior, s.specular, s.specular_color);
    if (CLEARCOAT) {
        s = coat_at(m, s);
    }
    if (ANISOTROPY) {
        s = anisotropy_at(m, s);
    }
    if (IRIDESCENCE) {
        s = iridescence_at(m, s);
    }
    s.sheen_scaling = 1.0;
    if (SHEEN) {
        s = sheen_at(m, s);
    }
    if (TRANSMISSION || DIFFUSE_TRANSMISSION) {
        s.thickness = volume_thickness(m, in.volume_scale);
    }
    if (TRANSMISSION) {
        s = transmission_at(m, s);
    }
    if (DIFFUSE_TRANSMISSION) {
        s = diffuse_transmission_at(m, s);
    }
    return s;
}

// The light leaving the surface towards the camera, by source and lobe, and the factors the lab
// shows; the full image is their sum (mode_radiance).
struct Lighting {
    direct_diffuse: vec3<f32>,
    direct_specular: vec3<f32>,
    // The clear coat's light, from the lights and from the environment, weighted by its
    // Fresnel mix (the lobes under it are scaled by what the mix leaves them).
    direct_clearcoat: vec3<f32>,
    ibl_clearcoat: vec3<f32>,
    // The sheen's light, from the lights and from the environment (the lobes under it are
    // scaled by what its albedo leaves them).
    direct_sheen: vec3<f32>,
    ibl_sheen: vec3<f32>,
    // The light through the surface, from the lights behind it and from the scene behind it
    // (the diffuse lobes are scaled by what the transmission leaves them).
    direct_transmission: vec3<f32>,
    ibl_transmission: vec3<f32>,
    // The light diffusely through the surface, from the lights behind it and from the
    // environment behind it (the diffuse lobes are scaled by what it leaves them).
    direct_diffuse_transmission: vec3<f32>,
    ibl_diffuse_transmission: vec3<f32>,
    // The BRDF's factors for the first light, for the per-light term views.
    first: BrdfLobes,
    // The visibility past its shadow casters of the light MODE_SHADOW shows (the first, but in
    // a probe: FrameUniforms.shadow_light).
    shown_visibility: f32,
    indirect: IndirectLight,
    emitted: vec3<f32>,
}

// Punctual lights (Cook-Torrance, common/brdf.wgsl), with this pixel's side of the wipe's BRDF
// variants.
fn evaluate_lights(s: Surface, shading: ShadingSwitches) -> Lighting {
    var out: Lighting;
    var count = min(lights.count, MAX_LIGHTS);
    if (LIGHT_COUNT != DYNAMIC) {
        count = LIGHT_COUNT;
    }
    out.shown_visibility = 1.0;
    for (var i = 0u; i < count; i = i + 1u) {
        let l = sample_light(i, s.position);
        var lobes = brdf_lobes(s.n, s.v, l.l, s.base_color.rgb, s.metallic, s.roughness, s.reflect, shading.visibility, shading.diffuse);
        if (ANISOTROPY) {
            lobes = anisotropic_lobes(lobes, s, l.l);
        }
        var coat = 0.0;
        if (CLEARCOAT) {
            coat = clearcoat_direct(s.clearcoat_normal, s.v, l.l, s.clearcoat_roughness, shading.visibility);
        }
        // Where the light cannot reach the surface its visibility changes nothing, and is not
        // read (llvmpipe skips a branch no pixel of a block takes); but for the shadow mode.
        var visibility = 1.0;
        let through = TRANSMISSION || DIFFUSE_TRANSMISSION;
        if (lobes.n_dot_l > 0.0 || coat > 0.0 || through || MODE == MODE_SHADOW || MODE == DYNAMIC) {
            visibility = light_visibility(i, s.position, s.geometric_normal, l.l);
        }
        var irradiance = l.irradiance * (lobes.n_dot_l * visibility);
        if (SHEEN) {
            let sheen = sheen_direct(s, l.l);
            out.direct_sheen = out.direct_sheen + sheen.rgb * (l.irradiance * visibility);
            irradiance = irradiance * sheen.a;
        }
        out.direct_diffuse = out.direct_diffuse + lobes.diffuse * irradiance;
        out.direct_specular = out.direct_specular + lobes.specular * irradiance;
        if (CLEARCOAT) {
            out.direct_clearcoat = out.direct_clearcoat + l.irradiance * (coat * visibility);
        }
        if (through) {
            out = add_light_through(out, s, l, shading.visibility, visibility);
        }
        if (i == 0u) {
            out.first = lobes;
        }
        if ((MODE == MODE_SHADOW || MODE == DYNAMIC) && i == frame.shadow_light) {
            out.shown_visibility = visibility;
        }
    }
    return out;
}

// What light `l` (past its shadow casters, `visibility`) passes through the surface towards the
// view: through the specular BTDF (transmission.wgsl) and the Lambertian one
// (diffuse_transmission.wgsl), each in its variant; under a sheen, what it leaves the layer below,
// the smaller of its values towards the view and towards the light (|N.L|), as for a light in
// front (sheen_direct).
fn add_light_through(lit: Lighting, s: Surface, l: LightSample, visibility_variant: u32, visibility: f32) -> Lighting {
    var out = lit;
    var scaling = s.sheen_scaling;
    if (SHEEN) {
        scaling = min(scaling, 1.0 - max3(s.sheen_color) * sheen_albedo(-dot(s.n, l.l), s.sheen_roughness));
    }
    let light = l.irradiance * (visibility * scaling);
    if (TRANSMISSION) {
        out.direct_transmission = out.direct_transmission + transmission_direct(s, l.l, visibility_variant) * light;
    }
    if (DIFFUSE_TRANSMISSION) {
        out.direct_diffuse_transmission = out.direct_diffuse_transmission + diffuse_transmission_direct(s, l.l) * light;
    }
    return out;
}

// The environment (split sum, common/ibl.wgsl), or nothing in the variant without one.
fn evaluate_ibl(s: Surface, multiscatter: bool) -> IndirectLight {
    if (ENVIRONMENT) {
        let ind = indirect_light(s.n, s.v, s.base_color.rgb, s.metallic, s.roughness, s.reflect, s.ao, multiscatter);
        if (ANISOTROPY) {
            return anisotropic_indirect(ind, s);
        }
        return ind;
    }
    return no_indirect_light(s.n, s.v, s.roughness, s.ao);
}

// Emission, with KHR_materials_emissive_strength.
fn evaluate_emission(s: Surface) -> vec3<f32> {
    return s.emissive_color * material.emissive_strength;
}

// KHR_materials_unlit: the base colour is the radiance, counted as emission so the parts still
// add up to the image.
fn unlit(s: Surface, lit: Lighting) -> Lighting {
    var out = lit;
    out.direct_diffuse = vec3<f32>(0.0);
    out.direct_specular = vec3<f32>(0.0);
    out.indirect.diffuse = vec3<f32>(0.0);
    out.indirect.specular = vec3<f32>(0.0);
    out.direct_clearcoat = vec3<f32>(0.0);
    out.ibl_clearcoat = vec3<f32>(0.0);
    out.direct_sheen = vec3<f32>(0.0);
    out.ibl_sheen = vec3<f32>(0.0);
    out.direct_transmission = vec3<f32>(0.0);
    out.ibl_transmission = vec3<f32>(0.0);
    out.direct_diffuse_transmission = vec3<f32>(0.0);
    out.ibl_diffuse_transmission = vec3<f32>(0.0);
    out.emitted = s.base_color.rgb;
    return out;
}

// The punctual lights' parts and the environment's, each summed. The coat's and the sheen's parts
// exist only in their variants (0 + x is not x in IEEE arithmetic: without the branch on the
// constant every other variant would still add the zeros).
fn direct_sum(lit: Lighting) -> vec3<f32> {
    var sum = lit.direct_diffuse + lit.direct_specular;
    if (CLEARCOAT) {
        sum = sum + lit.direct_clearcoat;
    }
    if (SHEEN) {
        sum = sum + lit.direct_sheen;
    }
    if (TRANSMISSION) {
        sum = sum + lit.direct_transmission;
    }
    if (DIFFUSE_TRANSMISSION) {
        sum = sum + lit.direct_diffuse_transmission;
    }
    return sum;
}

fn indirect_sum(lit: Lighting) -> vec3<f32> {
    var sum = lit.indirect.diffuse + lit.indirect.specular;
    if (CLEARCOAT) {
        sum = sum + lit.ibl_clearcoat;
    }
    if (SHEEN) {
        sum = sum + lit.ibl_sheen;
    }
    if (TRANSMISSION) {
        sum = sum + lit.ibl_transmission;
    }
    if (DIFFUSE_TRANSMISSION) {
        sum = sum + lit.ibl_diffuse_transmission;
    }
    return sum;
}

// What the pixel shows: the lit image, one part of its sum or one factor (ShadingMode in
// engine/src/modes.rs). `mode` is the pipeline's MODE constant, or per pixel in the wipe's
// variant (shading_at), so a variant holds only the case it draws.
fn mode_radiance(mode: u32, s: Surface, lit: Lighting, uv0: vec2<f32>) -> vec3<f32> {
    let ind = lit.indirect;
    let direct = direct_sum(lit);
    let indirect = indirect_sum(lit);
    switch mode {
        case MODE_FULL: { return direct + indirect + lit.emitted; }
        case MODE_DIRECT: { return direct; }
        case MODE_INDIRECT: { return indirect; }
        case MODE_EMISSIVE: { return lit.emitted; }
        case MODE_DIRECT_DIFFUSE: { return lit.direct_diffuse; }
        case MODE_DIRECT_SPECULAR: { return lit.direct_specular; }
        case MODE_IBL_DIFFUSE: { return ind.diffuse; }
        case MODE_IBL_SPECULAR: { return ind.specular; }
        case MODE_D: { return vec3<f32>(lit.first.d); }
        case MODE_G: { return vec3<f32>(lit.first.g); }
        case MODE_F: { return lit.first.f; }
        case MODE_N_DOT_L: { return vec3<f32>(lit.first.n_dot_l); }
        case MODE_PREFILTERED: { return ind.prefiltered; }
        case MODE_SPLIT_SUM: { return ind.split_sum; }
        case MODE_ENERGY_COMPENSATION: { return ind.energy_compensation; }
        case MODE_SPECULAR_OCCLUSION: { return vec3<f32>(ind.specular_occlusion); }
        case MODE_SHADOW: { return vec3<f32>(lit.shown_visibility); }
        case MODE_BASE_COLOR: { return s.base_color.rgb; }
        case MODE_METALLIC: { return vec3<f32>(s.metallic); }
        case MODE_ROUGHNESS: { return vec3<f32>(s.roughness); }
        case MODE_OCCLUSION: { return vec3<f32>(s.ao); }
        case MODE_EMISSIVE_COLOR: { return s.emissive_color; }
        case MODE_ALPHA: { return vec3<f32>(s.base_color.a); }
        case MODE_UV0: { return vec3<f32>(fract(uv0), 0.0); }
        case MODE_GEOMETRIC_NORMAL: { return s.geometric_normal * 0.5 + 0.5; }
        case MODE_TANGENT: { return select(vec3<f32>(0.0), s.tbn.t * 0.5 + 0.5, s.tbn.has_frame); }
        case MODE_SHADING_NORMAL: { return s.n * 0.5 + 0.5; }
        default: { return extension_mode_radiance(mode, s, lit); }
    }
}

// The material extensions' modes (mode_radiance's other cases): their lobes, terms and inputs.
fn extension_mode_radiance(mode: u32, s: Surface, lit: Lighting) -> vec3<f32> {
    switch mode {
        case MODE_CLEARCOAT: { return lit.direct_clearcoat + lit.ibl_clearcoat; }
        case MODE_DIRECT_CLEARCOAT: { return lit.direct_clearcoat; }
        case MODE_IBL_CLEARCOAT: { return lit.ibl_clearcoat; }
        case MODE_CLEARCOAT_FRESNEL: { return vec3<f32>(s.clearcoat_fresnel); }
        case MODE_CLEARCOAT_FACTOR: { return vec3<f32>(s.clearcoat); }
        case MODE_CLEARCOAT_ROUGHNESS: { return vec3<f32>(s.clearcoat_roughness); }
        case MODE_CLEARCOAT_NORMAL: { return select(vec3<f32>(0.0), s.clearcoat_normal * 0.5 + 0.5, CLEARCOAT); }
        case MODE_SPECULAR_WEIGHT: { return vec3<f32>(s.specular); }
        case MODE_SPECULAR_COLOR: { return s.specular_color; }
        case MODE_IOR: { return vec3<f32>(clamp((material.ior - 1.0) * 0.5, 0.0, 1.0)); }
        case MODE_ANISOTROPY_STRENGTH: { return vec3<f32>(s.anisotropy); }
        case MODE_ANISOTROPY_DIRECTION: { return select(vec3<f32>(0.0), s.anisotropic_t * 0.5 + 0.5, ANISOTROPY); }
        case MODE_IRIDESCENCE_FRESNEL: { return select(vec3<f32>(0.0), s.reflect.film, IRIDESCENCE); }
        case MODE_IRIDESCENCE_FACTOR: { return vec3<f32>(s.iridescence); }
        case MODE_IRIDESCENCE_THICKNESS: { return vec3<f32>(s.iridescence_thickness / 1000.0); }
        case MODE_SHEEN: { return lit.direct_sheen + lit.ibl_sheen; }
        case MODE_DIRECT_SHEEN: { return lit.direct_sheen; }
        case MODE_IBL_SHEEN: { return lit.ibl_sheen; }
        case MODE_SHEEN_SCALING: { return vec3<f32>(s.sheen_scaling); }
        case MODE_SHEEN_COLOR: { return s.sheen_color; }
        case MODE_SHEEN_ROUGHNESS: { return vec3<f32>(s.sheen_roughness); }
        case MODE_TRANSMISSION: { return lit.direct_transmission + lit.ibl_transmission; }
        case MODE_DIRECT_TRANSMISSION: { return lit.direct_transmission; }
        case MODE_IBL_TRANSMISSION: { return lit.ibl_transmission; }
        case MODE_TRANSMISSION_FACTOR: { return vec3<f32>(s.transmission); }
        case MODE_THICKNESS: { return vec3<f32>(s.thickness); }
        case MODE_DIFFUSE_TRANSMISSION: { return lit.direct_diffuse_transmission + lit.ibl_diffuse_transmission; }
        case MODE_DIRECT_DIFFUSE_TRANSMISSION: { return lit.direct_diffuse_transmission; }
        case MODE_IBL_DIFFUSE_TRANSMISSION: { return lit.ibl_diffuse_transmission; }
        case MODE_DIFFUSE_TRANSMISSION_FACTOR: { return vec3<f32>(s.diffuse_transmission); }
        case MODE_DIFFUSE_TRANSMISSION_COLOR: { return s.diffuse_transmission_color; }
        default: { return vec3<f32>(0.0); }
    }
}

@fragment
fn fs_main(in: VertexOutput, @builtin(front_facing) front_facing: bool) -> @location(0) vec4<f32> {
    let samples = sample_material(in);
    let base = material.base_color * samples.base_color * in.color;
    if (ALPHA_TEST && base.a < material.alpha_cutoff) {
        discard;
    }
    let surface = surface_at(in, front_facing, samples, base);
    // This pixel's side of the wipe.
    let shading = shading_at(in.clip_position.x);
    var lit = evaluate_lights(surface, shading);
    lit.indirect = evaluate_ibl(surface, shading.multiscatter == 1u);
    if (DIFFUSE_TRANSMISSION) {
        lit = diffuse_transmission_lighting(surface, lit);
    }
    if (TRANSMISSION) {
        lit = transmission_lighting(surface, lit);
    }
    if (SHEEN) {
        lit = sheen_lighting(surface, lit);
    }
    lit.emitted = evaluate_emission(surface);
    if (CLEARCOAT) {
        lit = coat_lighting(surface, lit);
    }
    if (UNLIT) {
        lit = unlit(surface, lit);
    }
    let radiance = mode_radiance(shading.mode, surface, lit, in.uv0);
    var alpha = 1.0;
    if (BLEND) {
        alpha = base.a;
    }
    // Rgba16Float saturates to +inf above 65504; keep highlights finite so tone curves stay defined.
    return vec4<f32>(min(radiance, vec3<f32>(HALF_MAX)), alpha);
}
