// The scene colour as the tonemap pass reads it with MSAA on: every sample, unresolved.
@group(2) @binding(0) var scene: texture_multisampled_2d<f32>;

// The mean of the pixel's samples (the renderer's MSAA is 4x: targets::MSAA_SAMPLES), read
// without a loop so the compiler sees four independent fetches.
fn scene_mean(p: vec2<i32>) -> vec4<f32> {
    return 0.25 * (textureLoad(scene, p, 0) + textureLoad(scene, p, 1) + textureLoad(scene, p, 2) + textureLoad(scene, p, 3));
}
