// Procedural sky: a zenith/horizon/ground gradient plus a sun disc. The same function
// is mirrored on the CPU in engine/src/reference/sky.rs.

fn sky_radiance(direction: vec3<f32>) -> vec3<f32> {
    let d = normalize(direction);
    var color: vec3<f32>;
    if (d.y >= 0.0) {
        // Horizon to zenith, with most of the change near the horizon.
        let t = pow(d.y, 0.5);
        color = mix(environment.horizon.rgb, environment.zenith.rgb, t);
    } else {
        let t = pow(-d.y, 0.5);
        color = mix(environment.horizon.rgb, environment.ground.rgb, min(t * 4.0, 1.0));
    }
    if (environment.mode.y == 1u && dot(d, environment.sun_direction.xyz) >= environment.sun_direction.w) {
        color = color + environment.sun_radiance.rgb;
    }
    return color;
}
