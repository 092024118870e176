// Skybox (drawn inside the scene pass, after opaque geometry): the environment's radiance along each pixel's view ray, in linear HDR: the baked
// environment cube (sharp, or a blurred mip), or the procedural sky with its sun disc.

// At the far plane (depth 1): the depth test keeps the sky where no geometry was drawn.
@vertex
fn vs_main(@builtin(vertex_index) vertex_index: u32) -> FullscreenOutput {
    var out = fullscreen_vertex(vertex_index);
    out.position.z = 1.0;
    return out;
}

@fragment
fn fs_main(in: FullscreenOutput) -> @location(0) vec4<f32> {
    // A side of the wipe that shows values, not radiance, has black behind the figure.
    if (select(frame.wipe.y, frame.wipe.z, in.position.x >= frame.wipe.x) > 0.5) {
        return vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
    // Unproject a point between the near and far planes (the far plane is at infinity with an
    // infinite projection); the ray from the camera through it is the view direction.
    let p = frame.inv_view_proj * vec4<f32>(in.ndc, 0.5, 1.0);
    let d = normalize(p.xyz / p.w - frame.camera_position.xyz);
    if (environment.mode.z == SKYBOX_CUBE) {
        let radiance = textureSampleLevel(specular_cube, environment_sampler, environment_direction(d), environment.skybox.x).rgb;
        return vec4<f32>(radiance * environment.ibl.x, 1.0);
    }
    var radiance = sky_gradient(d, environment.zenith.rgb, environment.horizon.rgb, environment.ground.rgb) * environment.skybox.y;
    if (environment.mode.y == 1u && dot(d, environment.sun_direction.xyz) >= environment.sun_direction.w) {
        radiance = radiance + environment.sun_radiance.rgb;
    }
    return vec4<f32>(radiance, 1.0);
}
