// The scene colour as the tonemap pass reads it with MSAA off: one sample a pixel.
@group(2) @binding(0) var scene: texture_2d<f32>;

fn scene_mean(p: vec2<i32>) -> vec4<f32> {
    return textureLoad(scene, p, 0);
}
