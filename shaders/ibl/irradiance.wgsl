// Bake step 4: diffuse irradiance, E(n) / pi, as a small cube map. Each output texel integrates
// the cosine lobe over every texel of a small mip of the source cube, weighted by its exact
// solid angle, plus the source's brightest texels (bright.wgsl) at their own directions:
// a deterministic quadrature with no noise and no ringing (a 9-term spherical-
// harmonic fit rings by up to ~9% of the peak around a small bright source; Ramamoorthi &
// Hanrahan 2001). `project_sh` also projects the same mip onto 9 SH coefficients for export.

// IrradianceParams in engine/src/ibl/params.rs.
struct IrradianceParams {
    // Face size of the irradiance cube.
    face_size: u32,
    // Face size of the source mip integrated.
    source_size: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: IrradianceParams;

// A small mip of the filtered source, as a one-mip cube view, read with `nearest`.
@group(0) @binding(1) var source_mip: texture_cube<f32>;
@group(0) @binding(6) var nearest: sampler;
@group(0) @binding(2) var output: texture_storage_2d_array<rgba16float, write>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = params.face_size;
    if (id.x >= size || id.y >= size) {
        return;
    }
    let n = cube_direction(id.z, id.xy, size);
    let m = params.source_size;
    var sum = vec3<f32>(0.0);
    for (var face = 0u; face < 6u; face = face + 1u) {
        for (var y = 0u; y < m; y = y + 1u) {
            for (var x = 0u; x < m; x = x + 1u) {
                let texel = vec2<u32>(x, y);
                let c = max(dot(n, cube_direction(face, texel, m)), 0.0);
                if (c > 0.0) {
                    let radiance = cube_texel(source_mip, nearest, face, texel, m).rgb;
                    sum = sum + radiance * (c * cube_texel_solid_angle(texel, m));
                }
            }
        }
    }
    let listed = min(bright_count.x, BRIGHT_CAPACITY);
    for (var t = 0u; t < listed; t = t + 1u) {
        let c = max(dot(n, bright[t].direction.xyz), 0.0);
        sum = sum + bright[t].radiance.rgb * (c * bright[t].direction.w);
    }
    textureStore(output, id.xy, id.z, vec4<f32>(sum / CUBE_PI, 1.0));
}

@group(0) @binding(3) var<storage, read_write> sh_out: array<vec4<f32>, 9>;

var<workgroup> partial: array<array<vec3<f32>, 9>, 64>;

// Real spherical harmonics up to l = 2 (Ramamoorthi & Hanrahan 2001, eq. 3).
fn sh_basis(d: vec3<f32>) -> array<f32, 9> {
    return array<f32, 9>(
        0.282095,
        0.488603 * d.y, 0.488603 * d.z, 0.488603 * d.x,
        1.092548 * d.x * d.y, 1.092548 * d.y * d.z, 0.315392 * (3.0 * d.z * d.z - 1.0),
        1.092548 * d.x * d.z, 0.546274 * (d.x * d.x - d.y * d.y),
    );
}

// One workgroup: radiance SH coefficients L_lm, convolved with the clamped cosine and divided by
// pi (A0 = pi, A1 = 2 pi / 3, A2 = pi / 4), so sum(c_lm Y_lm(n)) = E(n) / pi.
@compute @workgroup_size(64, 1, 1)
fn project_sh(@builtin(local_invocation_index) lane: u32) {
    let m = params.source_size;
    let total = 6u * m * m;
    var acc: array<vec3<f32>, 9>;
    for (var k = 0u; k < 9u; k = k + 1u) {
        acc[k] = vec3<f32>(0.0);
    }
    for (var t = lane; t < total; t = t + 64u) {
        let face = t / (m * m);
        let texel = vec2<u32>(t % m, (t / m) % m);
        let d = cube_direction(face, texel, m);
        let weight = cube_texel_solid_angle(texel, m);
        let radiance = cube_texel(source_mip, nearest, face, texel, m).rgb * weight;
        let y = sh_basis(d);
        for (var k = 0u; k < 9u; k = k + 1u) {
            acc[k] = acc[k] + radiance * y[k];
        }
    }
    let listed = min(bright_count.x, BRIGHT_CAPACITY);
    for (var t = lane; t < listed; t = t + 64u) {
        let y = sh_basis(bright[t].direction.xyz);
        let radiance = bright[t].radiance.rgb * bright[t].direction.w;
        for (var k = 0u; k < 9u; k = k + 1u) {
            acc[k] = acc[k] + radiance * y[k];
        }
    }
    partial[lane] = acc;
    workgroupBarrier();
    for (var stride = 32u; stride > 0u; stride = stride / 2u) {
        if (lane < stride) {
            for (var k = 0u; k < 9u; k = k + 1u) {
                partial[lane][k] = partial[lane][k] + partial[lane + stride][k];
            }
        }
        workgroupBarrier();
    }
    if (lane == 0u) {
        let band = array<f32, 9>(1.0, 2.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0, 0.25, 0.25, 0.25, 0.25, 0.25);
        for (var k = 0u; k < 9u; k = k + 1u) {
            sh_out[k] = vec4<f32>(partial[0][k] * band[k], 0.0);
        }
    }
}
