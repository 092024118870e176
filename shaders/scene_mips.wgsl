// The scene copy's mip chain (engine/src/render/passes/transmission.rs): each mip the mean of
// the 2x2 texels under it in the mip above, as one bilinear sample at their shared corner.

@group(0) @binding(0) var source: texture_2d<f32>;
@group(0) @binding(1) var source_sampler: sampler;

@vertex
fn vs_main(@builtin(vertex_index) vertex_index: u32) -> @builtin(position) vec4<f32> {
    return fullscreen_vertex(vertex_index).position;
}

@fragment
fn fs_main(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    // Texel (x + 0.5, y + 0.5) of this mip covers texels 2x to 2x + 1 of the source, whose
    // shared corner is at 2x + 1: uv = (position * 2) / source size.
    let uv = position.xy * 2.0 / vec2<f32>(textureDimensions(source));
    return textureSampleLevel(source, source_sampler, uv, 0.0);
}
