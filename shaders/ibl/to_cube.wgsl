// Bake step 1: fill mip 0 of the source cube from the environment source: an equirectangular
// panorama (supersampled with bilinear taps), six face images, the procedural sky's gradient
// or a uniform colour. Optional clamp against fireflies. One invocation per output texel.

// Sources (ToCubeParams.source_kind; SourceKind in engine/src/ibl/bake.rs).
const SOURCE_EQUIRECT: u32 = 0u;
const SOURCE_FACES: u32 = 1u;
const SOURCE_SKY: u32 = 2u;
const SOURCE_UNIFORM: u32 = 3u;

struct ToCubeParams {
    // SOURCE_*.
    source_kind: u32,
    // Bilinear taps per axis per output texel.
    taps: u32,
    // The source image's size in texels.
    source_width: u32,
    source_height: u32,
    // Face size of the output mip.
    face_size: u32,
    _pad0: u32,
    // Largest channel value kept (0 = no clamp).
    clamp_max: f32,
    // The factor the cube stores radiance with (a power of two keeping it inside f16).
    store_scale: f32,
    // SOURCE_UNIFORM's colour.
    color: vec3<f32>,
    _pad1: f32,
    // SOURCE_SKY's radiance straight up, at the horizon and below it.
    zenith: vec3<f32>,
    _pad2: f32,
    horizon: vec3<f32>,
    _pad3: f32,
    ground: vec3<f32>,
    _pad4: f32,
}

@group(0) @binding(0) var<uniform> params: ToCubeParams;

// The equirectangular panorama, or the six faces (layers 0-5 of a 7-layer array: GL backends
// would make a square 6-layer texture a cube map). The unused one is a 1x1 placeholder.
@group(0) @binding(1) var panorama: texture_2d<f32>;
@group(0) @binding(3) var faces: texture_2d_array<f32>;
@group(0) @binding(2) var output: texture_storage_2d_array<rgba16float, write>;

fn fetch(p: vec2<i32>, layer: u32) -> vec3<f32> {
    if (params.source_kind == SOURCE_FACES) {
        return textureLoad(faces, p, i32(layer), 0).rgb;
    }
    return textureLoad(panorama, p, 0).rgb;
}

// Bilinear fetch from layer `layer` at continuous texel coordinates p (texel centres at +0.5);
// wraps horizontally when `wrap_u` (panoramas), clamps otherwise.
fn fetch_bilinear(p: vec2<f32>, layer: u32, wrap_u: bool) -> vec3<f32> {
    let dims = vec2<i32>(i32(params.source_width), i32(params.source_height));
    let q = p - 0.5;
    let base = vec2<i32>(floor(q));
    let f = q - floor(q);
    var sum = vec3<f32>(0.0);
    for (var j = 0; j < 2; j = j + 1) {
        for (var i = 0; i < 2; i = i + 1) {
            var x = base.x + i;
            if (wrap_u) {
                x = ((x % dims.x) + dims.x) % dims.x;
            } else {
                x = clamp(x, 0, dims.x - 1);
            }
            let y = clamp(base.y + j, 0, dims.y - 1);
            let w = select(1.0 - f.x, f.x, i == 1) * select(1.0 - f.y, f.y, j == 1);
            sum = sum + w * fetch(vec2<i32>(x, y), layer);
        }
    }
    return sum;
}

fn source_radiance(d: vec3<f32>, face: u32, st: vec2<f32>) -> vec3<f32> {
    switch params.source_kind {
        case SOURCE_EQUIRECT: {
            let uv = equirect_uv(d);
            return fetch_bilinear(uv * vec2<f32>(f32(params.source_width), f32(params.source_height)), 0u, true);
        }
        case SOURCE_FACES: {
            return fetch_bilinear((st * 0.5 + 0.5) * vec2<f32>(f32(params.source_width), f32(params.source_height)), face, false);
        }
        case SOURCE_SKY: {
            return sky_gradient(d, params.zenith, params.horizon, params.ground);
        }
        default: {
            return params.color;
        }
    }
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = params.face_size;
    if (id.x >= size || id.y >= size) {
        return;
    }
    let face = id.z;
    let taps = max(params.taps, 1u);
    var sum = vec3<f32>(0.0);
    for (var j = 0u; j < taps; j = j + 1u) {
        for (var i = 0u; i < taps; i = i + 1u) {
            let sub = (vec2<f32>(id.xy) + (vec2<f32>(f32(i), f32(j)) + 0.5) / f32(taps)) / f32(size);
            let st = sub * 2.0 - 1.0;
            sum = sum + source_radiance(cube_direction_st(face, st), face, st);
        }
    }
    var radiance = sum / f32(taps * taps);
    if (params.clamp_max > 0.0) {
        radiance = min(radiance, vec3<f32>(params.clamp_max));
    }
    // Stored scaled by a power of two (IblMaps::radiance_scale undoes it) to stay inside f16.
    textureStore(output, id.xy, face, vec4<f32>(radiance * params.store_scale, 1.0));
}
