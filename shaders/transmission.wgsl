// KHR_materials_transmission and KHR_materials_volume (and KHR_materials_dispersion): of the
// light the dielectric's specular layer does not reflect, the fraction `transmission` passes
// through instead of scattering diffusely (the specification's
// mix(diffuse_brdf, specular_btdf * baseColor, transmission) under the Fresnel mix).
// - Thin-walled (thickness 0): no refraction on the whole; the BTDF is the specular lobe
//   mirrored through the surface (KHR_materials_transmission, "Transmission BTDF": H_T =
//   normalize(V + L - 2 (N.L) N)), and the environment's light through it is the opaque scene
//   straight behind the pixel.
// - A volume: the view ray refracts into it (index `ior`), is marched on the screen to the
//   volume's far side (drawn from the camera), refracts out through that side's normal and goes
//   on to what it reaches in the opaque scene (marched against its depth); absorbed on the way
//   by Beer-Lambert's law, attenuation_color^(distance / attenuation_distance)
//   (KHR_materials_volume). An open mesh, whose far side is its own surface, is the slab its
//   thickness describes (in the mesh's units, scaled by the instance). With dispersion each
//   channel refracts by its own index (KHR_materials_dispersion: a spread of (ior - 1) / V_d over
//   F to C, V_d = 20 / dispersion).
// The opaque scene behind is the frame's copy (scene_behind, group 3: render/passes/
// transmission.rs), blurred by reading a mip as wide as the roughness spreads the ray over the
// distance it goes (the Khronos Sample Viewer reads the copy where the refracted ray leaves the
// thickness, at a mip as rough as the surface). Compiled in by TRANSMISSION
// (PipelineKey::transmission).

override TRANSMISSION: bool = false;

// The material's transmission factor, from the factor and the texel (R).
fn transmission_at(m: MaterialSamples, s: Surface) -> Surface {
    var out = s;
    out.transmission = clamp(material.transmission * m.transmission, 0.0, 1.0);
    return out;
}

// The volume's thickness in world units (0: thin-walled), from the factor, the texel (G) and the
// instance's scale: what the transmission refracts through and both transmissions are absorbed
// over.
fn volume_thickness(m: MaterialSamples, scale: f32) -> f32 {
    return max(material.thickness * m.thickness, 0.0) * scale;
}

// What the volume leaves of light that travels `distance` through it (1 without absorption).
fn volume_attenuation(distance: f32) -> vec3<f32> {
    // A select, not a branch, on the material's values: lavapipe compiles a shader again for
    // every pass whose branches read a uniform (bindings.rs, storage_entry).
    let d = material.attenuation_distance;
    let ratio = select(0.0, max(distance, 0.0) / max(d, 1e-6), d > 0.0);
    return pow(max(material.attenuation_color, vec3<f32>(1e-6)), vec3<f32>(ratio));
}

// The specular BTDF towards a light at `l` behind the surface, times |N.L|, tinted by the base
// colour and by what the Fresnel term leaves, weighted by the transmission (zero for a light in
// front): the specular lobe at the mirrored direction l - 2 (N.L) N.
fn transmission_direct(s: Surface, l: vec3<f32>, visibility_variant: u32) -> vec3<f32> {
    let n_dot_l = -dot(s.n, l);
    if (n_dot_l <= 0.0) {
        return vec3<f32>(0.0);
    }
    let mirrored = l + 2.0 * n_dot_l * s.n;
    let h = normalize(s.v + mirrored);
    let n_dot_v = max(dot(s.n, s.v), 1e-4);
    let roughness = clamp(s.roughness, MIN_ROUGHNESS, 1.0);
    let alpha = roughness * roughness;
    var f = F_Schlick(s.reflect.f0, s.reflect.f90, clamp(dot(s.v, h), 0.0, 1.0));
    if (IRIDESCENCE) {
        f = mix(f, s.reflect.film, s.reflect.film_weight);
    }
    let d = D_GGX(clamp(dot(s.n, h), 0.0, 1.0), alpha);
    let vis = visibility(n_dot_v, n_dot_l, roughness, alpha, visibility_variant);
    let weight = s.transmission * (1.0 - s.metallic);
    return (vec3<f32>(1.0) - f) * s.base_color.rgb * (d * vis * n_dot_l * weight) * volume_attenuation(s.thickness);
}

// Where the view ray through this pixel leaves the volume for an index `ior`, the direction it
// leaves in, how far it went inside, and what the exit interface lets through (a thin wall: the
// pixel's own point, along the view, everything).
struct Exit {
    position: vec3<f32>,
    direction: vec3<f32>,
    distance: f32,
    transmits: vec3<f32>,
}

// The ray refracts into the volume and is marched to its far side (scene_volumes, the farthest
// volume's surface at each pixel), where it refracts out through that side's normal and loses
// its Fresnel reflection (Schlick's, at the angle outside). On total internal reflection it
// goes on along its reflection, absorbed over the path so far (through a pane's side the light
// goes on reflecting along the pane; the far side holds one surface a pixel, so the reflected
// ray is not followed to another). Where the far side drawn at this pixel is the surface itself
// (an open mesh), or faces the ray, the volume is the slab that the thickness describes under
// the surface (KHR_materials_volume): the ray crosses it and leaves parallel to the view, as
// through a pane. Where none is drawn at this pixel (a silhouette's pixel that MSAA covers in
// part), the chord is taken as nothing: the ray leaves where it enters.
fn exit_at(s: Surface, ior: f32) -> Exit {
    var out = Exit(s.position, -s.v, 0.0, vec3<f32>(1.0));
    if (s.thickness <= 0.0) {
        return out;
    }
    let eta = max(ior, 1.0);
    let inside = normalize(refract(-s.v, s.n, 1.0 / eta));
    // Through a slab the exit's angle outside is the entry's.
    out.transmits = fresnel_passes(s, dot(s.n, s.v));
    let here = far_side_at(s.position);
    if (here < 0) {
        return out;
    }
    if (here > 0) {
        let far = march(s.position, inside, true);
        if (far.found && dot(inside, far.normal) > 0.0) {
            return leave_through(s, far, inside, eta, out.transmits);
        }
    }
    out.distance = s.thickness / max(-dot(inside, s.n), 0.1);
    out.position = s.position + inside * out.distance;
    return out;
}

// Whether the volumes' far side at the pixel of `p` is behind it (1), is its own surface (0:
// within a thousandth of its view depth) or is not drawn there (-1).
fn far_side_at(p: vec3<f32>) -> i32 {
    let ndc = world_ndc(p);
    let depth = volume_far_depth(ndc_pixel(ndc.xy));
    if (depth <= 0.0) {
        return -1;
    }
    let far = view_depth(depth);
    return select(0, 1, far - view_depth(ndc.z) > 1e-3 * far);
}

// The view depth (distance along the view axis) of NDC depth z: z = proj[3][2] / w - proj[2][2]
// for a perspective projection, finite or infinite (and cropped to the probe's pixel).
fn view_depth(z: f32) -> f32 {
    return frame_data.proj[3][2] / (z + frame_data.proj[2][2]);
}

// What an interface of the surface's dielectric lets through at `cos_theta` outside (1 minus
// Schlick's Fresnel).
fn fresnel_passes(s: Surface, cos_theta: f32) -> vec3<f32> {
    return vec3<f32>(1.0) - F_Schlick(s.reflect.f0, s.reflect.f90, clamp(cos_theta, 0.0, 1.0));
}

// The ray `inside` leaving through the far side `far` it reached (see exit_at); `entry`, what
// the entry lets through, is what a ray reflected back towards it leaves with. An opaque
// surface in front of the far side (inside the volume, or one that hides it) stops it there:
// seen through the entry alone.
fn leave_through(s: Surface, far: March, inside: vec3<f32>, eta: f32, entry: vec3<f32>) -> Exit {
    let reach = distance(far.position, s.position);
    let pixel = ndc_pixel(far.ndc.xy);
    if (opaque_depth(pixel) < volume_far_depth(pixel)) {
        return Exit(far.position, inside, reach, vec3<f32>(1.0));
    }
    let leaving = refract(inside, -far.normal, eta);
    if (dot(leaving, leaving) <= 0.0) {
        return Exit(far.position, reflect(inside, far.normal), reach, entry);
    }
    let direction = normalize(leaving);
    return Exit(far.position, direction, reach, fresnel_passes(s, abs(dot(direction, far.normal))));
}

// Where a ray first passes behind a depth: its world and NDC positions, the far side's normal
// there (a march against the volumes), its texture coordinates, and u, where it is on the ray's
// image from its origin (0) to its vanishing point (1).
struct March {
    position: vec3<f32>,
    ndc: vec3<f32>,
    normal: vec3<f32>,
    uv: vec2<f32>,
    u: f32,
    found: bool,
}

// The ray from `origin` along `direction`, marched on its image on the screen (a projective map
// keeps lines straight, and NDC depth affine along them) from the origin to its vanishing point
// or the screen's edge: 24 steps, and a bisection of the one that passes behind the volumes' far
// sides (`far_side`) or the opaque scene's depth (whose background, depth 1, is reached at the
// vanishing point with an infinite projection, and where the ray crosses the far plane with a
// finite one). A ray that turns back towards the camera stops where it starts, not found; so
// does one that leaves the screen first.
fn march(origin: vec3<f32>, direction: vec3<f32>, far_side: bool) -> March {
    let toward = frame_data.view_proj * vec4<f32>(direction, 0.0);
    let a = world_ndc(origin);
    var out = March(origin, a, vec3<f32>(0.0), ndc_uv(a.xy), 0.0, false);
    if (toward.w <= 1e-4 * length(toward)) {
        return out;
    }
    let b = toward.xyz / toward.w;
    let end = on_screen(a.xy, b.xy);
    var lo = 0.0;
    var hi = 0.0;
    var found = behind(a, far_side);
    for (var i = 1; i <= 24 && !found; i = i + 1) {
        hi = end * f32(i) / 24.0;
        found = behind(mix(a, b, hi), far_side);
        if (!found) {
            lo = hi;
        }
    }
    if (found && hi > 0.0) {
        hi = bisect(a, b, vec2<f32>(lo, hi), far_side);
    }
    let p = mix(a, b, hi);
    out.position = ndc_world(p);
    out.ndc = p;
    out.uv = ndc_uv(p.xy);
    out.u = hi;
    out.found = found;
    if (far_side) {
        out.normal = volume_far_normal(ndc_pixel(p.xy));
        out.found = found && volume_far_depth(ndc_pixel(p.xy)) > 0.0;
    }
    return out;
}

// The first u of [lo, hi] (hi behind, lo not) whose point is behind, to 1/32 of the step.
fn bisect(a: vec3<f32>, b: vec3<f32>, range: vec2<f32>, far_side: bool) -> f32 {
    var lo = range.x;
    var hi = range.y;
    for (var i = 0; i < 5; i = i + 1) {
        let u = 0.5 * (lo + hi);
        if (behind(mix(a, b, u), far_side)) {
            hi = u;
        } else {
            lo = u;
        }
    }
    return hi;
}

// How far (u) along the segment from `a` to `b` (NDC) it stays on the screen.
fn on_screen(a: vec2<f32>, b: vec2<f32>) -> f32 {
    let d = b - a;
    let safe = select(d, vec2<f32>(1e-6), abs(d) < vec2<f32>(1e-6));
    let edge = select(vec2<f32>(-1.0), vec2<f32>(1.0), safe > vec2<f32>(0.0));
    let t = max((edge - a) / safe, vec2<f32>(0.0));
    return min(1.0, min(t.x, t.y));
}

// Whether a point (NDC) is at or behind the volumes' far side or the opaque scene at its pixel.
fn behind(p: vec3<f32>, far_side: bool) -> bool {
    let pixel = ndc_pixel(p.xy);
    if (far_side) {
        return p.z >= volume_far_depth(pixel);
    }
    return p.z >= opaque_depth(pixel);
}

// An NDC position's texture coordinates in the frame (and in the scene copy), its pixel; a
// world position's NDC one, and back.
fn ndc_uv(ndc: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
}

fn ndc_pixel(ndc: vec2<f32>) -> vec2<i32> {
    return vec2<i32>(floor(ndc_uv(ndc) * frame_data.viewport_size));
}

fn world_ndc(p: vec3<f32>) -> vec3<f32> {
    let clip = frame_data.view_proj * vec4<f32>(p, 1.0);
    return clip.xyz / max(clip.w, 1e-6);
}

fn ndc_world(p: vec3<f32>) -> vec3<f32> {
    let world = frame_data.inv_view_proj * vec4<f32>(p, 1.0);
    return world.xyz / world.w;
}

// The opaque scene seen along the ray leaving at `exit`: read where the ray reaches it, at a
// mip as wide as the roughness spreads the ray by then (a box of TRANSMISSION_BLUR times the
// spread's pixels). The spread grows by `spread.x` radians a unit inside the volume and by
// `spread.y` outside; at depth w a world unit is focal / w pixels, so with the march's u the
// spread's pixels are focal ((1 - u) distance inside spread.x / w0 + u spread.y / w'), w0 the
// exit's depth and w' the direction's (finite up to the background, u = 1).
// A ray that leaves the screen (or turns back) reaching nothing there sees the background along
// it, over the lobe's spread, as the reference's unoccluded model does.
fn seen_through(exit: Exit, spread: vec2<f32>) -> vec3<f32> {
    let hit = march(exit.position, exit.direction, false);
    let focal = frame_data.proj[1][1] * 0.5 * frame_data.viewport_size.y;
    if (!hit.found) {
        let footprint = max(spread.y * TRANSMISSION_BLUR, 1.0 / focal);
        return background_along(radiance_background_kind(), normalize(exit.direction), footprint).rgb;
    }
    let w0 = max(-(frame_data.view * vec4<f32>(exit.position, 1.0)).z, 1e-4);
    let w_direction = max(-(frame_data.view * vec4<f32>(exit.direction, 0.0)).z, 1e-4);
    let pixels = focal * ((1.0 - hit.u) * exit.distance * spread.x / w0 + hit.u * spread.y / w_direction);
    return scene_behind(hit.uv, log2(max(pixels * TRANSMISSION_BLUR, 1.0)));
}

// The radians a unit distance a rough interface spreads the transmitted ray by, inside the
// volume (x) and after it (y): a facet tilted by the GGX slope alpha turns the refracted ray by
// alpha (1 - 1 / ior) inside, which the exit multiplies by ior, and the exit's own facets turn
// it by alpha (ior - 1) more (the two added in quadrature); a thin wall's mirrored specular lobe
// turns it by 2 alpha (KHR_materials_transmission).
fn transmission_spread(s: Surface, ior: f32) -> vec2<f32> {
    let roughness = clamp(s.roughness, MIN_ROUGHNESS, 1.0);
    let alpha = roughness * roughness;
    if (s.thickness > 0.0) {
        let eta = max(ior, 1.0);
        return vec2<f32>(alpha * (1.0 - 1.0 / eta), alpha * (eta - 1.0) * sqrt(2.0));
    }
    return vec2<f32>(0.0, 2.0 * alpha);
}

// The width of the copy's box filter (its mip's texel) for a spread of one pixel: the GGX
// lobe's heavy tail reaches past its slope alpha (measured against the reference on the
// transmission grid: docs/fidelity.md).
const TRANSMISSION_BLUR: f32 = 3.0;

// The light of the opaque scene behind the surface, through it: along the ray that leaves the
// volume (each channel's with dispersion), blurred by the roughness, through the exit
// interface, absorbed in the volume along the ray; and what the exit interface reflects back.
fn transmitted_scene(s: Surface) -> vec3<f32> {
    // A frame of one pixel (the probe's: its view cropped to it) has nothing to march across:
    // its copy is that pixel, through the slab the thickness describes.
    if (all(frame.viewport_size <= vec2<f32>(1.0))) {
        let volume = s.thickness > 0.0;
        let slab = Exit(s.position, -s.v, s.thickness, select(vec3<f32>(1.0), fresnel_passes(s, dot(s.n, s.v)), volume));
        let through = scene_behind(vec2<f32>(0.5), 0.0) * slab.transmits * volume_attenuation(slab.distance);
        return through + reflected_inside(s, slab, transmission_spread(s, material.ior));
    }
    // The material's dispersion and the surface's thickness in one test: a branch on the
    // material's uniform alone would have lavapipe compile the shader again for every pass.
    if (material.dispersion * s.thickness > 0.0) {
        let spread = (material.ior - 1.0) * 0.025 * material.dispersion;
        let r = exit_at(s, material.ior - spread);
        let g = exit_at(s, material.ior);
        let b = exit_at(s, material.ior + spread);
        let red = seen_through(r, transmission_spread(s, material.ior - spread)).r * r.transmits.r;
        let green = seen_through(g, transmission_spread(s, material.ior)).g * g.transmits.g;
        let blue = seen_through(b, transmission_spread(s, material.ior + spread)).b * b.transmits.b;
        let absorbed = vec3<f32>(volume_attenuation(r.distance).r, volume_attenuation(g.distance).g, volume_attenuation(b.distance).b);
        return vec3<f32>(red, green, blue) * absorbed + reflected_inside(s, g, transmission_spread(s, material.ior));
    }
    let exit = exit_at(s, material.ior);
    let spread = transmission_spread(s, material.ior);
    return seen_through(exit, spread) * exit.transmits * volume_attenuation(exit.distance) + reflected_inside(s, exit, spread);
}

// What the exit interface reflects is not lost: it crosses the volume back and leaves through
// the entry (as a slab returns it, along the surface's mirror direction), where it sees the
// background along that direction, as a ray that turns back does (the copy holds nothing
// behind the camera). Absorbed over both crossings; nothing for a thin wall.
fn reflected_inside(s: Surface, exit: Exit, spread: vec2<f32>) -> vec3<f32> {
    let footprint = max(spread.y * TRANSMISSION_BLUR, 1e-3);
    let back = background_along(radiance_background_kind(), reflect(-s.v, s.n), footprint).rgb;
    return (vec3<f32>(1.0) - exit.transmits) * exit.transmits * back * volume_attenuation(2.0 * exit.distance);
}

// The environment's share (the light from the scene copy) and the diffuse lobes' shrinking:
// the transmitted part of the base takes the place of as much of the diffuse. What passes is
// the BTDF's single-scattering albedo, as the reference's microfacet interfaces have it: the
// mirrored specular lobe's, E_ss - (F0 A + F90 B) (E_ss = A + B from the split-sum LUT); a
// volume's exit interface takes its Fresnel reflection (Exit::transmits), not its rough
// single-scattering loss, which the light's bounces inside the volume mostly return (measured
// against the reference: docs/fidelity.md).
fn transmission_lighting(s: Surface, lit: Lighting) -> Lighting {
    var out = lit;
    let t = s.transmission;
    let n_dot_v = clamp(dot(s.n, s.v), 1e-4, 1.0);
    let lut = textureSampleLevel(brdf_lut, environment_sampler, vec2<f32>(n_dot_v, s.roughness), 0.0).rg;
    let e_ss = lut.r + lut.g;
    var passes = vec3<f32>(e_ss) - (s.reflect.f0 * lut.r + s.reflect.f90 * lut.g);
    if (IRIDESCENCE) {
        passes = mix(passes, vec3<f32>(e_ss) - s.reflect.film * e_ss, s.reflect.film_weight);
    }
    let weight = t * (1.0 - s.metallic);
    out.ibl_transmission = max(passes, vec3<f32>(0.0)) * s.base_color.rgb * transmitted_scene(s) * weight;
    out.direct_diffuse = lit.direct_diffuse * (1.0 - t);
    out.indirect.diffuse = lit.indirect.diffuse * (1.0 - t);
    // The transmission takes precedence over a diffuse transmission, which is part of the
    // diffuse (KHR_materials_diffuse_transmission, "Combining").
    if (DIFFUSE_TRANSMISSION) {
        out.direct_diffuse_transmission = lit.direct_diffuse_transmission * (1.0 - t);
        out.ibl_diffuse_transmission = lit.ibl_diffuse_transmission * (1.0 - t);
    }
    return out;
}
