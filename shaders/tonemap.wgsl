// Tonemap pass, fused with the MSAA resolve and the background: the scene's samples averaged,
// the background composited under what they leave uncovered (skybox.wgsl), then
// exposure, a tone curve and sRGB encoding (by the target format, or here when it is linear).

const TONEMAP_NONE: u32 = 0u;
const TONEMAP_REINHARD: u32 = 1u;
const TONEMAP_ACES: u32 = 2u;
const TONEMAP_NEUTRAL: u32 = 3u;
const TONEMAP_ACES_NARKOWICZ: u32 = 4u;
const TONEMAP_AGX: u32 = 5u;

// How values become colours (the shading mode's Display, engine/src/modes.rs).
const DISPLAY_RADIANCE: u32 = 0u;
const DISPLAY_COLOR: u32 = 1u;
const DISPLAY_RAW: u32 = 2u;

// Per pipeline variant (TonemapKey in engine/src/render/passes/tonemap.rs). Without a wipe the
// curve and the display are constants, so the variant holds only the curve in use (a software
// rasteriser runs every case of a switch); DYNAMIC (skybox.wgsl), in the wipe's variant: read
// per pixel from the uniforms.
override CURVE: u32 = 255u;
override DISPLAY: u32 = 255u;
// True when the output format stores encoded values (not an *Srgb format), so the shader encodes.
override ENCODE_SRGB: bool = false;

struct TonemapUniforms {
    // Linear scale 2^EV applied before the curve.
    exposure: f32,
    curve: u32,
    _pad0: u32,
    // DISPLAY_*: radiance gets exposure and the curve; colours only the sRGB encoding; raw values neither.
    display: u32,
    // Right of the wipe's split (in pixels from the left; past the width: no wipe).
    curve_b: u32,
    display_b: u32,
    split: f32,
    _pad1: u32,
}

// group 2, binding 0: the scene colour (tonemap/scene_multisampled.wgsl or scene_single.wgsl).
@group(2) @binding(1) var<storage, read> params: TonemapUniforms;
// The same buffer as a uniform, for the values no branch reads (bindings.wgsl, frame_data).
@group(2) @binding(2) var<uniform> params_data: TonemapUniforms;

// Reinhard et al. 2002, "Photographic Tone Reproduction for Digital Images", simple operator per channel.
fn tonemap_reinhard(c: vec3<f32>) -> vec3<f32> {
    return c / (vec3<f32>(1.0) + c);
}

// ACES filmic fit by Stephen Hill (BakingLab, ACES.hlsl): sRGB -> AP1 -> RRT+ODT fit -> sRGB.
fn tonemap_aces_fitted(c: vec3<f32>) -> vec3<f32> {
    let aces_input = mat3x3<f32>(
        vec3<f32>(0.59719, 0.07600, 0.02840),
        vec3<f32>(0.35458, 0.90834, 0.13383),
        vec3<f32>(0.04823, 0.01566, 0.83777),
    );
    let aces_output = mat3x3<f32>(
        vec3<f32>(1.60475, -0.10208, -0.00327),
        vec3<f32>(-0.53108, 1.10813, -0.07276),
        vec3<f32>(-0.07367, -0.00605, 1.07602),
    );
    let v = aces_input * c;
    let a = v * (v + 0.0245786) - 0.000090537;
    let b = v * (0.983729 * v + 0.4329510) + 0.238081;
    return clamp(aces_output * (a / b), vec3<f32>(0.0), vec3<f32>(1.0));
}

// Krzysztof Narkowicz, "ACES Filmic Tone Mapping Curve" (2016): one rational fit per channel.
fn tonemap_aces_narkowicz(x: vec3<f32>) -> vec3<f32> {
    return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), vec3<f32>(0.0), vec3<f32>(1.0));
}

// AgX (Troy Sobotka) in Benjamin Wrensch's minimal form ("Minimal AgX Implementation", 2023):
// inset gamut, log2 encoding over [-12.47393, 4.026069] EV, a 6th-order fit of the default
// contrast sigmoid, the inverse inset, then the 2.2 display EOTF back to linear (the output
// stage encodes sRGB).
fn tonemap_agx(color: vec3<f32>) -> vec3<f32> {
    let inset = mat3x3<f32>(
        vec3<f32>(0.842479062253094, 0.0423282422610123, 0.0423756549057051),
        vec3<f32>(0.0784335999999992, 0.878468636469772, 0.0784336),
        vec3<f32>(0.0792237451477643, 0.0791661274605434, 0.879142973793104),
    );
    let outset = mat3x3<f32>(
        vec3<f32>(1.19687900512017, -0.0528968517574562, -0.0529716355144438),
        vec3<f32>(-0.0980208811401368, 1.15190312990417, -0.0980434501171241),
        vec3<f32>(-0.0990297440797205, -0.0989611768448433, 1.15107367264116),
    );
    let min_ev = -12.47393;
    let max_ev = 4.026069;
    // log2(0) is -inf; the clamp takes it to the curve's foot.
    var x = clamp(log2(max(inset * color, vec3<f32>(1e-10))), vec3<f32>(min_ev), vec3<f32>(max_ev));
    x = (x - min_ev) / (max_ev - min_ev);
    let x2 = x * x;
    let x4 = x2 * x2;
    let curve = 15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2 + 0.1191 * x - 0.00232;
    return pow(max(outset * curve, vec3<f32>(0.0)), vec3<f32>(2.2));
}

// Khronos PBR Neutral tone mapper (Khronos 3D Commerce, 2024).
fn tonemap_pbr_neutral(color: vec3<f32>) -> vec3<f32> {
    let start_compression = 0.8 - 0.04;
    let desaturation = 0.15;
    let x = min(color.r, min(color.g, color.b));
    let offset = select(0.04, x - 6.25 * x * x, x < 0.08);
    var c = color - offset;
    let peak = max(c.r, max(c.g, c.b));
    if (peak < start_compression) {
        return c;
    }
    let d = 1.0 - start_compression;
    let new_peak = 1.0 - d * d / (peak + d - start_compression);
    c = c * (new_peak / peak);
    let g = 1.0 - 1.0 / (desaturation * (peak - new_peak) + 1.0);
    return mix(c, vec3<f32>(new_peak), g);
}

fn tonemap(c: vec3<f32>, curve: u32) -> vec3<f32> {
    switch curve {
        case TONEMAP_REINHARD: { return tonemap_reinhard(c); }
        case TONEMAP_ACES: { return tonemap_aces_fitted(c); }
        case TONEMAP_NEUTRAL: { return tonemap_pbr_neutral(c); }
        case TONEMAP_ACES_NARKOWICZ: { return tonemap_aces_narkowicz(c); }
        case TONEMAP_AGX: { return tonemap_agx(c); }
        default: { return c; }
    }
}

struct TonemapVertex {
    @builtin(position) position: vec4<f32>,
    // The view ray through the pixel (skybox_ray in skybox.wgsl), interpolated.
    @location(0) ray: vec3<f32>,
}

@vertex
fn vs_main(@builtin(vertex_index) vertex_index: u32) -> TonemapVertex {
    let v = fullscreen_vertex(vertex_index);
    return TonemapVertex(v.position, skybox_ray(v.ndc));
}

struct TonemapOutput {
    @location(0) display: vec4<f32>,
    // The resolved linear HDR over the background, premultiplied by coverage (what EXR output
    // and the pixel probe read).
    @location(1) linear: vec4<f32>,
}

// The pixel's linear HDR: the mean of the scene's samples (premultiplied radiance and coverage,
// over transparent black) with the background under it. Compositing is linear in the samples,
// so compositing their mean equals the mean of each sample composited; the background is
// shaded once, and only where some sample is not fully covered.
fn resolve(in: TonemapVertex, footprint: f32) -> vec4<f32> {
    let scene = scene_mean(vec2<i32>(in.position.xy));
    if (scene.a >= 1.0) {
        return scene;
    }
    let under = skybox_at(in.position.x, in.ray, footprint);
    return scene + (1.0 - scene.a) * under;
}

@fragment
fn fs_main(in: TonemapVertex) -> TonemapOutput {
    // The angle one pixel spans, from the view ray's change to the next pixels (taken here, in
    // uniform control flow, for the panorama's mip).
    let d = normalize(in.ray);
    let footprint = max(length(dpdx(d)), length(dpdy(d)));
    let hdr = resolve(in, footprint);
    let coverage = clamp(hdr.a, 0.0, 1.0);
    let straight = select(vec3<f32>(0.0), hdr.rgb / coverage, coverage > 0.0);
    // Negative radiance never reaches the curve.
    let scene = clamp(straight, vec3<f32>(0.0), vec3<f32>(65504.0));
    let right = in.position.x >= params_data.split;
    var curve = CURVE;
    if (CURVE == DYNAMIC) {
        curve = select(params.curve, params.curve_b, right);
    }
    var display = DISPLAY;
    if (DISPLAY == DYNAMIC) {
        display = select(params.display, params.display_b, right);
    }
    var mapped = clamp(scene, vec3<f32>(0.0), vec3<f32>(1.0));
    if (display == DISPLAY_RADIANCE) {
        mapped = clamp(tonemap(scene * params_data.exposure, curve), vec3<f32>(0.0), vec3<f32>(1.0));
    }
    if (display == DISPLAY_RAW) {
        // Raw values are display values already: undo the encoding the output applies.
        if (!ENCODE_SRGB) {
            mapped = srgb_to_linear(mapped);
        }
    } else if (ENCODE_SRGB) {
        mapped = linear_to_srgb(mapped);
    }
    // The split itself: a one-pixel white line.
    var out: TonemapOutput;
    out.linear = hdr;
    out.display = vec4<f32>(mapped, coverage);
    if (CURVE == DYNAMIC && floor(in.position.x) == floor(params_data.split)) {
        out.display = vec4<f32>(1.0);
    }
    return out;
}

// The opaque scene over its background in linear HDR, resolved, for the transmissive surfaces
// drawn after it to see through (engine/src/render/passes/transmission.rs): what fs_main's
// `linear` output holds, with no curve.
@fragment
fn fs_scene_copy(in: TonemapVertex) -> @location(0) vec4<f32> {
    let d = normalize(in.ray);
    let footprint = max(length(dpdx(d)), length(dpdy(d)));
    let hdr = resolve(in, footprint);
    return vec4<f32>(min(hdr.rgb, vec3<f32>(65504.0)), 1.0);
}
