// One triangle that covers the viewport: no vertex buffer, three invocations.

struct FullscreenOutput {
    @builtin(position) position: vec4<f32>,
    // Normalised device coordinates of the fragment (x right, y up).
    @location(0) ndc: vec2<f32>,
    // Texture coordinates (0,0 top left).
    @location(1) uv: vec2<f32>,
}

fn fullscreen_vertex(vertex_index: u32) -> FullscreenOutput {
    let uv = vec2<f32>(f32((vertex_index << 1u) & 2u), f32(vertex_index & 2u));
    let ndc = vec2<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0);
    var out: FullscreenOutput;
    out.position = vec4<f32>(ndc, 0.0, 1.0);
    out.ndc = ndc;
    out.uv = uv;
    return out;
}
