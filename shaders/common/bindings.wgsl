// Bind groups shared by every scene pass, numbered by how often they change
// (mirrors engine/src/render/bindings.rs and engine/src/render/uniforms.rs):
//   group 0 = frame (camera, lights), group 1 = environment, group 2 = object, group 3 = material.

const LIGHT_DIRECTIONAL: u32 = 0u;
const LIGHT_POINT: u32 = 1u;
const LIGHT_SPOT: u32 = 2u;
const MAX_LIGHTS: u32 = 16u;

// Visibility term selection (FrameUniforms.shading.x).
const VISIBILITY_SMITH_CORRELATED: u32 = 0u;
const VISIBILITY_SCHLICK_GGX: u32 = 1u;

struct FrameUniforms {
    view: mat4x4<f32>,
    proj: mat4x4<f32>,
    view_proj: mat4x4<f32>,
    inv_view_proj: mat4x4<f32>,
    // xyz = camera position in world space.
    camera_position: vec4<f32>,
    // (width, height, 1 / width, 1 / height) of the render target in pixels.
    viewport: vec4<f32>,
    // x = visibility term (VISIBILITY_*), yzw reserved for further BRDF switches.
    shading: vec4<u32>,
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
    _pad: vec2<f32>,
}

struct LightsUniform {
    // x = number of lights in use.
    count: vec4<u32>,
    lights: array<GpuLight, 16>,
}

// Background modes (EnvironmentUniforms.mode.x).
const BACKGROUND_SKY: u32 = 0u;
const BACKGROUND_COLOR: u32 = 1u;
const BACKGROUND_TRANSPARENT: u32 = 2u;

struct EnvironmentUniforms {
    zenith: vec4<f32>,
    horizon: vec4<f32>,
    ground: vec4<f32>,
    // xyz = unit direction towards the sun, w = cosine of the sun disc's angular radius.
    sun_direction: vec4<f32>,
    // rgb = radiance of the sun disc.
    sun_radiance: vec4<f32>,
    // rgba = background when mode is BACKGROUND_COLOR.
    background: vec4<f32>,
    // x = background mode, y = 1 when a sun disc is drawn.
    mode: vec4<u32>,
}

@group(0) @binding(0) var<uniform> frame: FrameUniforms;
@group(0) @binding(1) var<uniform> lights: LightsUniform;
@group(1) @binding(0) var<uniform> environment: EnvironmentUniforms;
