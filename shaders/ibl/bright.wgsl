// Bake step 1b: split the brightest texels of the source cube's mip 0 off into a list.
// `histogram` counts mip-0 texels per log2-luminance bin; `threshold` (one invocation) picks the
// lowest bin edge with at most BRIGHT_CAPACITY texels above it; `extract` writes each texel back
// clamped to that luminance and appends the rest of its radiance to the list, one entry per
// block of BRIGHT_BLOCK x BRIGHT_BLOCK texels.

struct BrightStats {
    count: atomic<u32>,
    threshold: f32,
    _pad: vec2<u32>,
    histogram: array<atomic<u32>, 64>,
}

// The sharp source (mip 0, unclamped), as a one-mip cube view, read with `nearest`.
@group(0) @binding(0) var<uniform> params: FaceParams;
@group(0) @binding(1) var full: texture_cube<f32>;
@group(0) @binding(5) var nearest: sampler;
@group(0) @binding(2) var smooth_out: texture_storage_2d_array<rgba16float, write>;
@group(0) @binding(3) var<storage, read_write> stats: BrightStats;
@group(0) @binding(4) var<storage, read_write> bright: array<BrightTexel>;

@compute @workgroup_size(8, 8, 1)
fn histogram(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = params.face_size;
    if (id.x >= size || id.y >= size) {
        return;
    }
    let y = luminance(cube_texel(full, nearest, id.z, id.xy, size).rgb);
    if (y > 0.0) {
        atomicAdd(&stats.histogram[histogram_bin(y)], 1u);
    }
}

@compute @workgroup_size(1, 1, 1)
fn threshold() {
    // Every bake dispatch binds its parameters at binding 0; this one only needs them bound.
    _ = params.face_size;
    var above = 0u;
    // No bin crosses the capacity: everything is listed (tiny cubes).
    var edge = -32.0;
    for (var b = i32(HISTOGRAM_BINS) - 1; b >= 0; b = b - 1) {
        let n = atomicLoad(&stats.histogram[b]);
        if (above + n > BRIGHT_CAPACITY) {
            edge = f32(b + 1) - 32.0;
            break;
        }
        above = above + n;
    }
    stats.threshold = exp2(edge);
    atomicStore(&stats.count, 0u);
}

// One invocation per BRIGHT_BLOCK x BRIGHT_BLOCK block of mip-0 texels: every texel is
// written back (the bright ones clamped to the threshold luminance), and the block's clipped
// radiance becomes one list entry at its energy-weighted centroid, which keeps the first moment
// exact (the block is far narrower than the narrowest lobe).
@compute @workgroup_size(8, 8, 1)
fn extract(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = params.face_size;
    let blocks = max(size / BRIGHT_BLOCK, 1u);
    if (id.x >= blocks || id.y >= blocks) {
        return;
    }
    var energy = vec3<f32>(0.0);
    var centroid = vec3<f32>(0.0);
    for (var j = 0u; j < BRIGHT_BLOCK; j = j + 1u) {
        for (var i = 0u; i < BRIGHT_BLOCK; i = i + 1u) {
            let texel = id.xy * BRIGHT_BLOCK + vec2<u32>(i, j);
            if (texel.x >= size || texel.y >= size) {
                continue;
            }
            let c = cube_texel(full, nearest, id.z, texel, size).rgb;
            let y = luminance(c);
            var kept = c;
            if (y >= stats.threshold) {
                kept = c * (stats.threshold / y);
                let e = (c - kept) * cube_texel_solid_angle(texel, size);
                energy = energy + e;
                centroid = centroid + cube_direction(id.z, texel, size) * luminance(e);
            }
            textureStore(smooth_out, texel, id.z, vec4<f32>(kept, 1.0));
        }
    }
    if (luminance(energy) > 0.0) {
        let k = atomicAdd(&stats.count, 1u);
        if (k < BRIGHT_CAPACITY) {
            // w = 1: the entry's radiance is already radiance x solid angle.
            bright[k] = BrightTexel(vec4<f32>(normalize(centroid), 1.0), vec4<f32>(energy, 0.0));
        }
    }
}
