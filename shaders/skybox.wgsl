// Skybox pass: the environment's radiance along each pixel's view ray, in linear HDR.

@vertex
fn vs_main(@builtin(vertex_index) vertex_index: u32) -> FullscreenOutput {
    return fullscreen_vertex(vertex_index);
}

@fragment
fn fs_main(in: FullscreenOutput) -> @location(0) vec4<f32> {
    // Unproject a point between the near and far planes (the far plane is at infinity with an
    // infinite projection); the ray from the camera through it is the view direction.
    let p = frame.inv_view_proj * vec4<f32>(in.ndc, 0.5, 1.0);
    let direction = p.xyz / p.w - frame.camera_position.xyz;
    return vec4<f32>(sky_radiance(direction), 1.0);
}
