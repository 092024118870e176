// Bind groups shared by every scene pass, numbered by how often they change
// (mirrors engine/src/render/bindings.rs and engine/src/render/uniforms.rs):
//   group 0 = frame (camera, lights), group 1 = environment, group 2 = material. The instances'
//   matrices come as per-instance vertex attributes (pbr.wgsl, InstanceInput).

const LIGHT_DIRECTIONAL: u32 = 0u;
const LIGHT_POINT: u32 = 1u;
const LIGHT_SPOT: u32 = 2u;
const MAX_LIGHTS: u32 = 16u;

// The BRDF variants and the output of one side of the wipe.
struct ShadingSwitches {
    // VISIBILITY_* (common/brdf.wgsl).
    visibility: u32,
    // MODE_* (pbr.wgsl).
    mode: u32,
    // DIFFUSE_* (common/brdf.wgsl).
    diffuse: u32,
    // 1 for multiple-scattering energy compensation.
    multiscatter: u32,
}

struct FrameUniforms {
    view: mat4x4<f32>,
    proj: mat4x4<f32>,
    view_proj: mat4x4<f32>,
    inv_view_proj: mat4x4<f32>,
    // In world space.
    camera_position: vec3<f32>,
    _pad0: f32,
    // The render target's size in pixels, and its inverse.
    viewport_size: vec2<f32>,
    inverse_viewport_size: vec2<f32>,
    // Left of the wipe, or everywhere.
    shading: ShadingSwitches,
    // Right of the wipe.
    shading_b: ShadingSwitches,
    // The wipe's split in pixels from the left (past the width: no wipe).
    wipe_split: f32,
    // 1 when the left, right side has no sky behind the figure (a view of values that are not
    // radiance).
    left_is_data: u32,
    right_is_data: u32,
    // The light whose visibility MODE_SHADOW shows (0 but while a probe reads each light's).
    shadow_light: u32,
}

struct GpuLight {
    position: vec3<f32>,
    // Distance at which a point or spot light's attenuation reaches zero; 0 = infinite.
    range: f32,
    // Direction the light travels (world space, unit length).
    direction: vec3<f32>,
    kind: u32,
    color: vec3<f32>,
    // Directional: illuminance (lux); point and spot: luminous intensity (candela).
    intensity: f32,
    cos_inner: f32,
    cos_outer: f32,
    // The first of the light's shadow views (ShadowUniforms.views, shadow_maps' layers), or
    // NO_SHADOW; and how many it has (cascades; 1 for a spot light; 6 for a point light's faces
    // +X, -X, +Y, -Y, +Z, -Z).
    shadow_view: u32,
    shadow_views: u32,
}

const NO_SHADOW: u32 = 0xffffffffu;
const MAX_SHADOW_VIEWS: u32 = 24u;

// One shadow map as the PBR pass reads it (engine/src/render/shadows.rs plans them).
struct ShadowView {
    // World to the map's clip space (depth 0 to 1).
    view_proj: mat4x4<f32>,
    // A texel's width in world units: as is (orthographic), or per unit of clip w (perspective).
    texel: f32,
    // A cascade's far end, in view depth from the camera.
    split: f32,
    // 1 for a perspective map.
    perspective: u32,
    _pad0: u32,
}

struct ShadowUniforms {
    // The receiver's offsets before the depth comparison, in texels: towards the light, and
    // along its normal (scaled by the sine of the angle of incidence).
    depth_bias: f32,
    normal_bias: f32,
    // One texel in uv.
    texel_uv: f32,
    _pad0: f32,
    // Per light, the view depths where its first three cascades end (a fourth ends nowhere).
    splits: array<vec4<f32>, 16>,
    views: array<ShadowView, 24>,
}

struct LightsUniform {
    // Lights in use.
    count: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
    lights: array<GpuLight, 16>,
}

// Background modes (EnvironmentUniforms.background_mode).
const BACKGROUND_SKY: u32 = 0u;
const BACKGROUND_COLOR: u32 = 1u;
const BACKGROUND_TRANSPARENT: u32 = 2u;

// What the skybox shows (EnvironmentUniforms.skybox_source).
const SKYBOX_PROCEDURAL: u32 = 0u;
const SKYBOX_CUBE: u32 = 1u;

struct EnvironmentUniforms {
    // The procedural sky's radiance straight up, at the horizon and below it.
    zenith: vec3<f32>,
    _pad0: f32,
    horizon: vec3<f32>,
    _pad1: f32,
    ground: vec3<f32>,
    _pad2: f32,
    // Unit direction towards the sun, and the cosine of the sun disc's angular radius.
    sun_direction: vec3<f32>,
    sun_cos_radius: f32,
    // Radiance of the sun disc.
    sun_radiance: vec3<f32>,
    _pad3: f32,
    // The background when background_mode is BACKGROUND_COLOR.
    background: vec4<f32>,
    // BACKGROUND_*.
    background_mode: u32,
    // 1 when a sun disc is drawn.
    sun_disc: u32,
    // SKYBOX_*.
    skybox_source: u32,
    // 1 when the skybox shows sky_panorama (a panorama source, unblurred) instead of the cube.
    skybox_panorama: u32,
    // Intensity times the maps' radiance scale (what cube texels are multiplied by).
    ibl_scale: f32,
    // cos(yaw), sin(yaw) of the environment's rotation about +Y.
    yaw_cos: f32,
    yaw_sin: f32,
    // Mip level of roughness 1 in the specular cube.
    specular_max_mip: f32,
    // Mip level of the specular cube the skybox shows (0 = sharp).
    skybox_mip: f32,
    // The environment's intensity (the procedural sky's scale).
    sky_intensity: f32,
    // sky_panorama's last mip level, and its texels per radian along u (width / 2 pi).
    panorama_max_mip: f32,
    panorama_texels_per_radian: f32,
}

// Read-only storage, not uniform: lavapipe leaks a shader copy per pass for branches on uniforms
// (engine/src/render/bindings.rs, storage_entry).
@group(0) @binding(0) var<storage, read> frame: FrameUniforms;
@group(0) @binding(1) var<storage, read> lights: LightsUniform;
@group(1) @binding(0) var<storage, read> environment: EnvironmentUniforms;
// GGX-prefiltered radiance, mip = roughness * environment.specular_max_mip; mip 0 is the sharp environment.
@group(1) @binding(1) var specular_cube: texture_cube<f32>;
// Irradiance / pi (the diffuse radiance of a white Lambertian surface).
@group(1) @binding(2) var irradiance_cube: texture_cube<f32>;
// Split-sum BRDF LUT at (n.v, roughness): r = A, g = B, b = A + B; a = E_sheen, the sheen's
// Charlie lobe's albedo at (n.v, sheen roughness).
@group(1) @binding(3) var brdf_lut: texture_2d<f32>;
// The Charlie-prefiltered radiance (KHR_materials_sheen), sheen roughness x specular_max_mip.
@group(1) @binding(8) var sheen_cube: texture_cube<f32>;
@group(1) @binding(4) var environment_sampler: sampler;
// The panorama source at its own resolution (with mips), for the skybox; values scaled like the
// cubes. A 1x1 stand-in when environment.skybox_panorama is 0.
@group(1) @binding(5) var sky_panorama: texture_2d<f32>;
// Repeats in u, clamps in v.
@group(1) @binding(6) var panorama_sampler: sampler;
// The same three buffers bound as uniforms, for the values no branch reads (data, not control):
// llvmpipe (Mesa 22.3) loads a storage value lane by lane, a uniform once for all lanes
// (engine/src/render/bindings.rs, storage_entry).
@group(0) @binding(2) var<uniform> frame_data: FrameUniforms;
@group(0) @binding(3) var<uniform> lights_data: LightsUniform;
// The shadow views (data only: which view a light reads is in the light buffer), the maps, one
// layer a view, and their comparison sampler (less-equal, bilinear: 2x2 percentage-closer).
@group(0) @binding(4) var<uniform> shadows_data: ShadowUniforms;
@group(0) @binding(5) var shadow_maps: texture_depth_2d_array;
@group(0) @binding(6) var shadow_sampler: sampler_comparison;
@group(1) @binding(7) var<uniform> environment_data: EnvironmentUniforms;

// The value of a pipeline variant's constant (WGSL `override`) that means "read it from the
// uniforms, per pixel": the wipe's variant, whose two sides differ. Other values are the setting
// itself, the same for the whole frame, so that the shader holds only the branch in use (a
// software rasteriser runs every branch, taken or not).
const DYNAMIC: u32 = 255u;

// The frame's shading settings (FrameUniforms.shading: visibility, mode, diffuse, multiscatter)
// in the PBR pipeline variant, or DYNAMIC (PbrPass, FrameVariant in engine/src/render/passes/pbr.rs).
override VISIBILITY: u32 = 255u;
override MODE: u32 = 255u;
override DIFFUSE: u32 = 255u;
override MULTISCATTER: u32 = 255u;

// The shading settings of the pixel at x: each the variant's, or where that is DYNAMIC,
// FrameUniforms.shading's or shading_b's, by the wipe (the scene copy of a per-pixel frame fixes
// the mode alone: engine/src/render/graph.rs).
fn shading_at(x: f32) -> ShadingSwitches {
    if (VISIBILITY != DYNAMIC && MODE != DYNAMIC && DIFFUSE != DYNAMIC && MULTISCATTER != DYNAMIC) {
        return ShadingSwitches(VISIBILITY, MODE, DIFFUSE, MULTISCATTER);
    }
    var out = frame.shading;
    if (x >= frame.wipe_split) {
        out = frame.shading_b;
    }
    if (VISIBILITY != DYNAMIC) {
        out.visibility = VISIBILITY;
    }
    if (MODE != DYNAMIC) {
        out.mode = MODE;
    }
    if (DIFFUSE != DYNAMIC) {
        out.diffuse = DIFFUSE;
    }
    if (MULTISCATTER != DYNAMIC) {
        out.multiscatter = MULTISCATTER;
    }
    return out;
}

// The environment-space direction of world direction d: the environment is turned by the yaw
// about +Y (positive turns +Z towards +X), so lookups turn the other way.
fn environment_direction(d: vec3<f32>) -> vec3<f32> {
    let c = environment_data.yaw_cos;
    let s = environment_data.yaw_sin;
    return vec3<f32>(c * d.x - s * d.z, d.y, s * d.x + c * d.z);
}
