// Shadow pass: the casters' depth into one layer of the shadow maps, seen from one shadow view
// (engine/src/render/passes/shadow.rs). Opaque casters draw depth only (no fragment stage);
// masked ones discard below their cutoff, and blended ones by their coverage: a hashed alpha
// test (Wyman and McGuire 2017) keeps a fraction alpha of their texels, which the filter then
// averages, as the reference renderer lets a shadow ray through a blended surface with
// probability 1 - alpha.

// 0 opaque (no fragment stage), 1 masked, 2 blended (ShadowKey::alpha).
override CASTER_ALPHA: u32 = 0u;

struct CasterView {
    view_proj: mat4x4<f32>,
}

@group(0) @binding(0) var<uniform> caster_view: CasterView;

struct CasterOutput {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) uv0: vec2<f32>,
    @location(1) uv1: vec2<f32>,
    @location(2) alpha: f32,
}

@vertex
fn vs_main(in: VertexInput, object: InstanceInput) -> CasterOutput {
    let model = mat4x4<f32>(object.model_0, object.model_1, object.model_2, object.model_3);
    var out: CasterOutput;
    out.clip_position = caster_view.view_proj * (model * vec4<f32>(in.position, 1.0));
    out.uv0 = in.uv0;
    out.uv1 = in.uv1;
    out.alpha = in.color.a;
    return out;
}

// A hash of the texel in [0, 1) (interleaved gradient noise, Jimenez 2014).
fn texel_hash(p: vec2<f32>) -> f32 {
    return fract(52.9829189 * fract(dot(p, vec2<f32>(0.06711056, 0.00583715))));
}

@fragment
fn fs_main(in: CasterOutput) {
    let alpha = material.base_color.a * in.alpha * base_color_texel_top(in.uv0, in.uv1).a;
    if (CASTER_ALPHA == 1u && alpha < material.alpha_cutoff) {
        discard;
    }
    if (CASTER_ALPHA == 2u && alpha <= texel_hash(floor(in.clip_position.xy))) {
        discard;
    }
}

// The camera's view of the transmissive volumes' far sides (engine/src/render/passes/
// transmission.rs): the farthest surface a pixel (drawn with depth test Greater, whichever way
// it winds) and its world normal, which a refracted ray marches to and leaves through.
struct VolumeOutput {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) normal: vec3<f32>,
}

@vertex
fn vs_volume(in: VertexInput, object: InstanceInput) -> VolumeOutput {
    let model = mat4x4<f32>(object.model_0, object.model_1, object.model_2, object.model_3);
    let normal_matrix = mat3x3<f32>(object.normal_x.xyz, object.normal_y.xyz, object.normal_z.xyz);
    var out: VolumeOutput;
    out.clip_position = caster_view.view_proj * (model * vec4<f32>(in.position, 1.0));
    out.normal = normal_matrix * in.normal;
    return out;
}

// The far side's outward normal (its depth is the depth buffer's).
@fragment
fn fs_volume(in: VolumeOutput) -> @location(0) vec4<f32> {
    return vec4<f32>(normalize(in.normal), 1.0);
}
