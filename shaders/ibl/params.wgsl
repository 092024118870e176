// Parameters of one image-based-lighting bake dispatch (mirrors `IblParams` in
// engine/src/ibl/params.rs). Every bake shader binds it at group 0, binding 0.

// Sources of `to_cube.wgsl` (IblParams.source.x).
const SOURCE_EQUIRECT: u32 = 0u;
const SOURCE_FACES: u32 = 1u;
const SOURCE_SKY: u32 = 2u;
const SOURCE_UNIFORM: u32 = 3u;

struct IblParams {
    // x = source kind (SOURCE_*), y = taps per axis per texel, zw = source image size in texels.
    source: vec4<u32>,
    // x = face size of the output mip, y = samples, z = face size of the source cube's mip 0,
    // w = mip levels of the source cube.
    sizes: vec4<u32>,
    // x = roughness of the output mip, y = clamp (max channel value, 0 = off), z = factor the
    // source is stored with (a power of two keeping it inside f16), w unused.
    shape: vec4<f32>,
    // Uniform source colour, or the sky's zenith / horizon / ground (rgb).
    color: vec4<f32>,
    zenith: vec4<f32>,
    horizon: vec4<f32>,
    ground: vec4<f32>,
}

@group(0) @binding(0) var<uniform> params: IblParams;

// The brightest texels of the source (a sun, say), taken out of the filtered cube and added back
// exactly by the prefilter and the irradiance, so a tiny source 10^5 times brighter than the
// sky is integrated without sampling noise. At most BRIGHT_CAPACITY texels, chosen by
// bright.wgsl from a luminance histogram and merged per small block of texels (energy-weighted
// centroids keep the first moment exact).
const BRIGHT_CAPACITY: u32 = 1024u;
const HISTOGRAM_BINS: u32 = 64u;
// Side, in mip-0 texels, of the blocks whose bright texels share one list entry.
const BRIGHT_BLOCK: u32 = 4u;

struct BrightTexel {
    // xyz = unit direction, w = solid angle the radiance is spread over (1 when `radiance`
    // already is radiance x solid angle).
    direction: vec4<f32>,
    // rgb = radiance above the threshold (what the filtered cube does not hold).
    radiance: vec4<f32>,
}

// Bin of luminance y in the log2 histogram: bin b holds [2^(b-32), 2^(b-31)).
fn histogram_bin(y: f32) -> u32 {
    return u32(clamp(floor(log2(max(y, 1e-30))) + 32.0, 0.0, f32(HISTOGRAM_BINS - 1u)));
}

fn luminance(c: vec3<f32>) -> f32 {
    return dot(c, vec3<f32>(0.2126, 0.7152, 0.0722));
}
