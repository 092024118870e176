// Cube-map and panorama conventions, written down once (mirrored on the CPU in
// engine/src/ibl/convention.rs, which documents them in full).
//
// Cube faces are array layers 0-5 = +X, -X, +Y, -Y, +Z, -Z, each seen from the centre with the
// Vulkan/D3D face orientation (Vulkan spec, "Cube Map Face Selection"): texel row 0 is the top.
// Equirectangular panoramas: u = 0.5 + atan2(z, x) / (2 pi), v = acos(y) / pi (the Khronos
// Sample Viewer's and three.js's mapping), so the image centre looks along +X, u = 0.75 along
// +Z, u = 0.25 along -Z, and the top row is +Y.

const CUBE_PI: f32 = 3.14159265358979;

// Unit direction through texel centre `texel` of face `face` on a cube of `size` texels per side.
fn cube_direction(face: u32, texel: vec2<u32>, size: u32) -> vec3<f32> {
    let st = (vec2<f32>(texel) + 0.5) / f32(size) * 2.0 - 1.0;
    return cube_direction_st(face, st);
}

// Direction for face coordinates st in [-1, 1]^2 (s right, t down).
fn cube_direction_st(face: u32, st: vec2<f32>) -> vec3<f32> {
    let s = st.x;
    let t = st.y;
    var d: vec3<f32>;
    switch face {
        case 0u: { d = vec3<f32>(1.0, -t, -s); }
        case 1u: { d = vec3<f32>(-1.0, -t, s); }
        case 2u: { d = vec3<f32>(s, 1.0, t); }
        case 3u: { d = vec3<f32>(s, -1.0, -t); }
        case 4u: { d = vec3<f32>(s, -t, 1.0); }
        default: { d = vec3<f32>(-s, -t, -1.0); }
    }
    return normalize(d);
}

// Panorama coordinates (u right, v down, both in [0, 1]) of direction d.
fn equirect_uv(d: vec3<f32>) -> vec2<f32> {
    let n = normalize(d);
    return vec2<f32>(0.5 + atan2(n.z, n.x) / (2.0 * CUBE_PI), acos(clamp(n.y, -1.0, 1.0)) / CUBE_PI);
}

// Solid angle of the face region [0, x] x [0, y] seen from the cube's centre, up to sign
// (the area element integrated over a face; Driscoll's / Öhrström's texel solid angle).
fn cube_area_element(x: f32, y: f32) -> f32 {
    return atan2(x * y, sqrt(x * x + y * y + 1.0));
}

// Exact solid angle of texel `texel` of a face with `size` texels per side.
fn cube_texel_solid_angle(texel: vec2<u32>, size: u32) -> f32 {
    let inv = 1.0 / f32(size);
    let x0 = f32(texel.x) * 2.0 * inv - 1.0;
    let y0 = f32(texel.y) * 2.0 * inv - 1.0;
    let x1 = x0 + 2.0 * inv;
    let y1 = y0 + 2.0 * inv;
    return cube_area_element(x0, y0) - cube_area_element(x0, y1) - cube_area_element(x1, y0) + cube_area_element(x1, y1);
}

// Texel `texel` of `face` of a one-mip cube view with `size` texels per side, read exactly: a
// nearest-filtered lookup at the texel's centre. (WGSL has no textureLoad for cubes, and GL
// backends make every square 6-layer texture a cube map, so 2D-array views of it read nothing.)
fn cube_texel(cube: texture_cube<f32>, nearest: sampler, face: u32, texel: vec2<u32>, size: u32) -> vec4<f32> {
    return textureSampleLevel(cube, nearest, cube_direction(face, texel, size), 0.0);
}
