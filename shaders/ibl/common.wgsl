// What the environment-bake shaders share. Each bake shader declares its own parameter struct
// (mirrored in engine/src/ibl/params.rs) and binds it at group 0, binding 0 as `params`.

// The parameters of a dispatch that only needs the size of the faces it writes (bright.wgsl,
// downsample.wgsl; FaceParams in engine/src/ibl/params.rs).
struct FaceParams {
    // Face size of the output (or of the cube read), in texels.
    face_size: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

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
