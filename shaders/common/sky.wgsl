// Procedural sky gradient: zenith / horizon / ground, with most of the change near the horizon.
// Mirrored on the CPU in engine/src/reference/sky.rs. The skybox adds the sun disc on top; the
// baked sky environment leaves it out, since the directional light already is the sun.

fn sky_gradient(direction: vec3<f32>, zenith: vec3<f32>, horizon: vec3<f32>, ground: vec3<f32>) -> vec3<f32> {
    let d = normalize(direction);
    // sqrt, not pow(x, 0.5): the same value, one instruction instead of a log and an exp (the
    // skybox evaluates this at every uncovered pixel).
    let t = sqrt(abs(d.y));
    if (d.y >= 0.0) {
        return mix(horizon, zenith, t);
    }
    return mix(horizon, ground, min(t * 4.0, 1.0));
}
