// Bake step 2: one mip of the source cube from the one above it, a 2x2 box filter per face
// (each output texel covers exactly four input texels, so the average conserves radiance);
// and `copy_faces`, which reads a cube mip out into a 2D array.

// The mip above, as a one-mip cube view.
@group(0) @binding(0) var<uniform> params: FaceParams;
@group(0) @binding(1) var upper: texture_cube<f32>;
@group(0) @binding(2) var output: texture_storage_2d_array<rgba16float, write>;
@group(0) @binding(3) var nearest: sampler;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = params.face_size;
    if (id.x >= size || id.y >= size) {
        return;
    }
    let p = id.xy * 2u;
    let upper_size = size * 2u;
    let sum = cube_texel(upper, nearest, id.z, p, upper_size) + cube_texel(upper, nearest, id.z, p + vec2<u32>(1u, 0u), upper_size)
        + cube_texel(upper, nearest, id.z, p + vec2<u32>(0u, 1u), upper_size) + cube_texel(upper, nearest, id.z, p + vec2<u32>(1u, 1u), upper_size);
    textureStore(output, id.xy, id.z, vec4<f32>(sum.rgb * 0.25, 1.0));
}

// One cube mip copied into a 2D array, texel for texel (`upper` is then the same size as the
// output): the read-back path, since GL backends cannot copy out of a cube map.
@compute @workgroup_size(8, 8, 1)
fn copy_faces(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = params.face_size;
    if (id.x >= size || id.y >= size) {
        return;
    }
    textureStore(output, id.xy, id.z, cube_texel(upper, nearest, id.z, id.xy, size));
}
