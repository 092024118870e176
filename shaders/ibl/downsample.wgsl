// Bake step 2: one mip of the source cube from the one above it, a 2x2 box filter per face
// (each output texel covers exactly four input texels, so the average conserves radiance).

@group(0) @binding(1) var upper: texture_2d_array<f32>;
@group(0) @binding(2) var output: texture_storage_2d_array<rgba16float, write>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = params.sizes.x;
    if (id.x >= size || id.y >= size) {
        return;
    }
    let p = vec2<i32>(id.xy) * 2;
    let face = i32(id.z);
    let sum = textureLoad(upper, p, face, 0) + textureLoad(upper, p + vec2<i32>(1, 0), face, 0)
        + textureLoad(upper, p + vec2<i32>(0, 1), face, 0) + textureLoad(upper, p + vec2<i32>(1, 1), face, 0);
    textureStore(output, id.xy, id.z, vec4<f32>(sum.rgb * 0.25, 1.0));
}
