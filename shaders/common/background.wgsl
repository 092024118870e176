// What lies behind the scene along a direction, by the kind of background (the tonemap pass's
// background under the scene, skybox.wgsl; and what a transmitted ray that reaches nothing in
// the scene copy sees, transmission.wgsl): the environment's radiance (a panorama source itself
// at its own resolution, the baked cube (faces, or a blurred mip), or the procedural sky with its
// sun disc), the background colour, black or nothing (transparent).

const SKYBOX_PI: f32 = 3.14159265358979;

// The panorama texel of environment direction e (engine/src/ibl/convention.rs: u = 0.5 +
// atan2(z, x) / 2 pi, v = acos(y) / pi), at the mip whose texels are as wide as `footprint`,
// the angle the pixel spans (radians).
fn sky_panorama_at(e: vec3<f32>, footprint: f32) -> vec3<f32> {
    let uv = vec2<f32>(0.5 + atan2(e.z, e.x) / (2.0 * SKYBOX_PI), acos(clamp(e.y, -1.0, 1.0)) / SKYBOX_PI);
    let lod = clamp(log2(max(footprint * environment_data.panorama_texels_per_radian, 1e-6)), 0.0, environment_data.panorama_max_mip);
    return textureSampleLevel(sky_panorama, panorama_sampler, uv, lod).rgb;
}

// What a pixel's background is (BackgroundKind in engine/src/render/passes/tonemap.rs).
const BACKGROUND_KIND_TRANSPARENT: u32 = 0u;
// Black: the side of the wipe that shows values, not radiance.
const BACKGROUND_KIND_BLACK: u32 = 1u;
const BACKGROUND_KIND_COLOR: u32 = 2u;
const BACKGROUND_KIND_PANORAMA: u32 = 3u;
const BACKGROUND_KIND_CUBE: u32 = 4u;
const BACKGROUND_KIND_SKY: u32 = 5u;

// The background kind of radiance, whatever the mode shows (as the transmission's copy of the
// opaque scene holds it: BackgroundKind::of(.., false)).
fn radiance_background_kind() -> u32 {
    if (environment.background_mode == BACKGROUND_TRANSPARENT) {
        return BACKGROUND_KIND_TRANSPARENT;
    }
    if (environment.background_mode == BACKGROUND_COLOR) {
        return BACKGROUND_KIND_COLOR;
    }
    if (environment.skybox_panorama == 1u) {
        return BACKGROUND_KIND_PANORAMA;
    }
    if (environment.skybox_source == SKYBOX_CUBE) {
        return BACKGROUND_KIND_CUBE;
    }
    return BACKGROUND_KIND_SKY;
}

// The background of kind `kind` along the unit direction `d`, over `footprint` radians.
fn background_along(kind: u32, d: vec3<f32>, footprint: f32) -> vec4<f32> {
    switch kind {
        case BACKGROUND_KIND_TRANSPARENT: {
            return vec4<f32>(0.0);
        }
        case BACKGROUND_KIND_BLACK: {
            return vec4<f32>(0.0, 0.0, 0.0, 1.0);
        }
        case BACKGROUND_KIND_COLOR: {
            return vec4<f32>(environment_data.background.rgb, 1.0);
        }
        case BACKGROUND_KIND_PANORAMA: {
            return vec4<f32>(sky_panorama_at(environment_direction(d), footprint) * environment_data.ibl_scale, 1.0);
        }
        case BACKGROUND_KIND_CUBE: {
            let radiance = textureSampleLevel(specular_cube, environment_sampler, environment_direction(d), environment_data.skybox_mip).rgb;
            return vec4<f32>(radiance * environment_data.ibl_scale, 1.0);
        }
        default: {}
    }
    var radiance = sky_gradient(d, environment_data.zenith, environment_data.horizon, environment_data.ground)
        * environment_data.sky_intensity;
    if (environment.sun_disc == 1u && dot(d, environment_data.sun_direction) >= environment_data.sun_cos_radius) {
        radiance = radiance + environment_data.sun_radiance;
    }
    return vec4<f32>(radiance, 1.0);
}
