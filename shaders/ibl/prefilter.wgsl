// Bake step 3: one mip of the GGX-prefiltered specular cube. With n = v = r (Karis 2013), the
// texel holds sum(L(l) n.l) / sum(n.l) over GGX-sampled half vectors. The same pass makes each
// mip of the Charlie-prefiltered cube (KHR_materials_sheen), from a table of uniformly spread l
// weighted by the Charlie lobe, D_Charlie(h) n.l: the texel is then sum(L w) / sum(w). Each sample reads the
// source cube at the mip whose texel solid angle matches the sample's share of the lobe
// (filtered importance sampling, Krivanek & Colbert 2008, GPU Gems 3 ch. 20), so a few hundred
// samples give a smooth result. Every texel uses the same samples in its own frame, so their
// directions, mips and the weight sum are a table made once per mip (`prefilter_samples` in
// engine/src/ibl/settings.rs). The source's brightest texels are not in the filtered cube: they
// are added exactly from the list bright.wgsl made.

// xyz = sampled l in the texel's frame (z = n), scaled so that z is the sample's weight (n.l for
// GGX's table, D_Charlie n.l for the sheen's; a cube is read by direction alone), w = source mip.
struct PrefilterSample {
    l: vec4<f32>,
}

// PrefilterParams in engine/src/ibl/params.rs.
struct PrefilterParams {
    // Face size of the cube written: the lobe's evaluation size in `main`, the mip's in `upsample`.
    face_size: u32,
    // `main`: table entries (samples with n.l > 0); `upsample`: the coarse cube's face size.
    count: u32,
    // 1 when `main` adds the bright texels itself (0 when `upsample` adds them at full resolution).
    add_bright: u32,
    _pad0: u32,
    // Perceptual roughness of the mip.
    roughness: f32,
    // Samples drawn (the table keeps those with n.l > 0).
    samples_drawn: f32,
    // Sum of the table's weights.
    weight_sum: f32,
    // The bright texels' factor: what the table's weight is of the sample's share, w / pdf (1/4
    // for GGX, whose l has pdf D / 4 with v = n; 1 / 2pi for the uniform table).
    bright_scale: f32,
}

// The sheen cube's pipeline: the bright texels weighted by the Charlie lobe instead of GGX's (a
// constant: llvmpipe would evaluate both lobes for every texel of a runtime choice).
override CHARLIE: bool = false;

@group(0) @binding(0) var<uniform> params: PrefilterParams;
@group(0) @binding(1) var source_cube: texture_cube<f32>;
@group(0) @binding(2) var source_sampler: sampler;
@group(0) @binding(3) var output: texture_storage_2d_array<rgba16float, write>;
@group(0) @binding(6) var<storage, read> samples: array<PrefilterSample>;

// The bright texels' share of texel n, exactly. sum / drawn estimates the integral of
// L n.l D x bright_scale (D / 4 is GGX's pdf of l), so each texel adds drawn R n.l D(h) dw x
// bright_scale to the weighted sum, which is then divided by the table's weight sum like the
// samples.
fn bright_light(n: vec3<f32>) -> vec3<f32> {
    let alpha = max(params.roughness * params.roughness, 1e-4);
    let scale = params.bright_scale * params.samples_drawn / params.weight_sum;
    let listed = min(bright_count.x, BRIGHT_CAPACITY);
    var sum = vec3<f32>(0.0);
    for (var t = 0u; t < listed; t = t + 1u) {
        let l = bright[t].direction.xyz;
        let n_dot_l = dot(n, l);
        if (n_dot_l > 0.0) {
            let h = normalize(n + l);
            var d: f32;
            if (CHARLIE) {
                d = D_Charlie(dot(n, h), alpha);
            } else {
                d = D_GGX(dot(n, h), alpha);
            }
            sum = sum + bright[t].radiance.rgb * (d * n_dot_l * bright[t].direction.w);
        }
    }
    return sum * scale;
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = params.face_size;
    if (id.x >= size || id.y >= size) {
        return;
    }
    let n = cube_direction(id.z, id.xy, size);
    let frame = basis_around(n);
    var sum = vec3<f32>(0.0);
    for (var i = 0u; i < params.count; i = i + 1u) {
        let s = samples[i].l;
        sum = sum + textureSampleLevel(source_cube, source_sampler, frame * s.xyz, s.w).rgb * s.z;
    }
    var radiance = sum / params.weight_sum;
    if (params.add_bright == 1u) {
        radiance = radiance + bright_light(n);
    }
    textureStore(output, id.xy, id.z, vec4<f32>(radiance, 1.0));
}

// The smooth part of a wide lobe varies slowly, so it is evaluated on a coarser cube; this pass
// fills the mip from it by bilinear interpolation and adds the bright texels per texel. The
// four coarse texels are fetched (source_sampler is nearest here) at their centres' directions,
// extended past the face edge into the neighbouring face: seamless on every backend (GL
// drivers may filter cube maps per face).
@compute @workgroup_size(8, 8, 1)
fn upsample(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = params.face_size;
    if (id.x >= size || id.y >= size) {
        return;
    }
    let n = cube_direction(id.z, id.xy, size);
    let coarse = f32(params.count);
    let st = (vec2<f32>(id.xy) + 0.5) / f32(size) * 2.0 - 1.0;
    let p = (st * 0.5 + 0.5) * coarse - 0.5;
    let base = floor(p);
    let f = p - base;
    var filtered = vec3<f32>(0.0);
    for (var j = 0; j < 2; j = j + 1) {
        for (var i = 0; i < 2; i = i + 1) {
            let q = base + vec2<f32>(f32(i), f32(j));
            let d = cube_direction_st(id.z, (q + 0.5) / coarse * 2.0 - 1.0);
            let w = select(1.0 - f.x, f.x, i == 1) * select(1.0 - f.y, f.y, j == 1);
            filtered = filtered + w * textureSampleLevel(source_cube, source_sampler, d, 0.0).rgb;
        }
    }
    textureStore(output, id.xy, id.z, vec4<f32>(filtered + bright_light(n), 1.0));
}
