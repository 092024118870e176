// What lies behind the scene at a pixel, in linear HDR with its alpha: the background of the
// pixel's kind (the variant's, or the uniforms') along its view ray (common/background.wgsl). A
// side of the wipe that shows values, not radiance, has black behind the figure. Composited under
// the scene by the tonemap pass, so it is shaded once per pixel and only where the scene leaves
// something uncovered.

// The ray through a point between the near and far planes at `ndc` (the far plane is at infinity
// with an infinite projection), from the camera, in homogeneous form: p.xyz - eye * p.w for the
// unprojected p. It is linear in ndc, so the vertex shader computes it and the rasteriser
// interpolates it exactly; normalised, it is the view direction (p.w > 0 in front of the eye).
fn skybox_ray(ndc: vec2<f32>) -> vec3<f32> {
    let p = frame_data.inv_view_proj * vec4<f32>(ndc, 0.5, 1.0);
    return p.xyz - frame_data.camera_position * p.w;
}

// The background kind for the whole frame, set per pipeline variant; DYNAMIC: chosen per pixel.
// A software rasteriser runs every branch, so a variant holds only its own background.
override BACKGROUND: u32 = 255u;

// The background kind at pixel x `position_x`: the variant's, or (DYNAMIC) from the uniforms.
fn background_kind(position_x: f32) -> u32 {
    if (BACKGROUND != DYNAMIC) {
        return BACKGROUND;
    }
    if (environment.background_mode == BACKGROUND_TRANSPARENT) {
        return BACKGROUND_KIND_TRANSPARENT;
    }
    if (select(frame.left_is_data, frame.right_is_data, position_x >= frame.wipe_split) == 1u) {
        return BACKGROUND_KIND_BLACK;
    }
    return radiance_background_kind();
}

// The background at pixel x `position_x`, seen along `ray` (skybox_ray, interpolated), for a
// pixel spanning `footprint` radians.
fn skybox_at(position_x: f32, ray: vec3<f32>, footprint: f32) -> vec4<f32> {
    return background_along(background_kind(position_x), normalize(ray), footprint);
}

