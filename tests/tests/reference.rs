//! The reference renderer validated against what is known without it: the white furnace, a
//! diffuse sphere under a constant environment and under one directional light, a mirror
//! sphere reflecting a synthetic panorama's texels; its hierarchy against brute force; and its
//! determinism and progressive accumulation. CPU only.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64};

use engine::reference::bvh::{Bvh, Ray};
use engine::reference::{
    Environment, Reference, ReferenceImage, ReferenceOptions, SceneBuilder, SceneCamera, SceneLight, SceneMaterial,
    brdf,
};
use engine::{Camera, HdrImage, Light, PbrMaterial, RenderSettings, ShadingMode, Transform, uv_sphere};
use glam::{DVec3, Mat4, Vec3};

const SIZE: u32 = 48;
const EYE: Vec3 = Vec3::new(0.0, 0.0, 3.0);

fn camera() -> SceneCamera {
    let camera = Camera { fov_y: 50f32.to_radians(), ..Camera::default() };
    SceneCamera::new(&camera, Transform::looking_at(EYE, Vec3::ZERO, Vec3::Y).matrix(), SIZE, SIZE)
}

/// A unit sphere at the origin with `material`, lit by `environment` and `lights`.
fn sphere_scene(
    material: PbrMaterial,
    environment: Environment,
    lights: &[SceneLight],
    settings: RenderSettings,
) -> Arc<engine::reference::ReferenceScene> {
    let mut builder = SceneBuilder::new(SIZE, SIZE, camera(), Arc::new(environment), settings);
    builder.add_mesh(&uv_sphere(1.0, 192, 96), Mat4::IDENTITY, SceneMaterial::untextured(material));
    for light in lights {
        builder.add_light(*light);
    }
    Arc::new(builder.build())
}

fn render(
    scene: Arc<engine::reference::ReferenceScene>,
    options: ReferenceOptions,
    spp: u32,
    seed: u64,
) -> ReferenceImage {
    let mut reference = Reference::new(scene, options, seed).unwrap();
    assert!(reference.add_samples(spp, &AtomicBool::new(false), &AtomicU64::new(0)));
    reference.image()
}

/// The analytic sphere's normal where the centre ray of pixel (x, y) meets it, if it does.
fn sphere_normal(x: u32, y: u32) -> Option<DVec3> {
    let d = camera().ray(x as f64 + 0.5, y as f64 + 0.5, SIZE, SIZE).as_dvec3();
    let o = EYE.as_dvec3();
    let b = o.dot(d);
    let disc = b * b - (o.length_squared() - 1.0);
    (disc > 0.0).then(|| (o + d * (-b - disc.sqrt())).normalize())
}

/// Pixels well inside the sphere's silhouette (N.V above `min_cos`, where the tessellation's
/// normals match the analytic ones and the values vary slowly across a pixel), every `step`-th.
fn interior(step: u32, min_cos: f64) -> Vec<(u32, u32, DVec3)> {
    let mut out = Vec::new();
    for y in (0..SIZE).step_by(step as usize) {
        for x in (0..SIZE).step_by(step as usize) {
            if let Some(n) = sphere_normal(x, y)
                && n.dot((EYE.as_dvec3() - n).normalize()) > min_cos
            {
                out.push((x, y, n));
            }
        }
    }
    assert!(out.len() > 20);
    out
}

/// The directional albedo of the BRDF at `n`, `v` by a 2D midpoint quadrature over the
/// hemisphere (independent of the renderer's sampling and weights).
fn albedo(n: DVec3, v: DVec3, material: &PbrMaterial, settings: &RenderSettings) -> DVec3 {
    let (t, b) = engine::reference::sampling::basis(n);
    let (nt, np) = (400, 200);
    let mut sum = DVec3::ZERO;
    for i in 0..nt {
        let theta = (i as f64 + 0.5) / nt as f64 * std::f64::consts::FRAC_PI_2;
        for j in 0..np {
            let phi = (j as f64 + 0.5) / np as f64 * 2.0 * std::f64::consts::PI;
            let l = t * (theta.sin() * phi.cos()) + b * (theta.sin() * phi.sin()) + n * theta.cos();
            let m = brdf::BrdfMaterial::new(
                DVec3::from(Vec3::from_slice(&material.base_color[..3])),
                material.metallic as f64,
                material.roughness as f64,
            );
            let f = brdf::lobes(
                n,
                v,
                l,
                m,
                brdf::BrdfVariants { visibility: settings.visibility, diffuse: settings.diffuse },
            );
            let d_omega =
                theta.sin() * (std::f64::consts::FRAC_PI_2 / nt as f64) * (2.0 * std::f64::consts::PI / np as f64);
            sum += (f.diffuse + f.specular) * f.n_dot_l * d_omega;
        }
    }
    sum
}

fn luminance(c: [f32; 4]) -> f64 {
    0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64
}

#[test]
fn white_furnace_a_white_mirror_returns_the_environment_within_its_noise() {
    // F0 = 1 and the smallest roughness: single scattering loses nothing, so every pixel of the
    // sphere is the environment's radiance 1, in the raster path's model, with one bounce and
    // with all of them (a convex sphere does not occlude itself).
    let material = PbrMaterial::with_factors([1.0; 3], 1.0, 0.0);
    for options in [ReferenceOptions::unoccluded(), ReferenceOptions::bounces(1), ReferenceOptions::default()] {
        let occlusion = options.transport;
        let scene = sphere_scene(material, Environment::uniform([1.0; 3]), &[], RenderSettings::default());
        let spp = 16;
        let image = render(scene, options, spp, 1);
        for (x, y, _) in interior(3, 0.3) {
            let value = luminance(image.pixel(x, y));
            let sigma = image.standard_error(x, y) as f64;
            assert!(
                (value - 1.0).abs() <= 4.0 * sigma + 2e-3,
                "furnace pixel ({x},{y}) {occlusion:?}: {value} (standard error {sigma} at {spp} spp)"
            );
        }
    }
}

#[test]
fn rough_spheres_under_a_constant_environment_match_the_brdf_integral_within_one_percent() {
    // Radiance under a constant environment L is L times the BRDF's directional albedo; the
    // albedo here comes from quadrature, not from the renderer's importance sampling and MIS
    // (single scattering: the multiple-scattering lobe has its own furnace test).
    let settings = RenderSettings {
        environment: engine::EnvironmentLook { multiscatter: false, ..Default::default() },
        ..RenderSettings::default()
    };
    for (base, metallic, roughness) in
        [([0.8, 0.8, 0.8], 0.0, 1.0), ([0.5, 0.7, 0.3], 0.0, 0.5), ([0.9, 0.6, 0.3], 1.0, 0.6)]
    {
        let material = PbrMaterial::with_factors(base, metallic, roughness);
        let scene = sphere_scene(material, Environment::uniform([2.0; 3]), &[], settings);
        let image = render(scene, ReferenceOptions::unoccluded(), 256, 7);
        let (mut actual, mut expected) = (DVec3::ZERO, DVec3::ZERO);
        for (x, y, n) in interior(4, 0.6) {
            let p = image.pixel(x, y);
            actual += DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64);
            expected += 2.0 * albedo(n, (EYE.as_dvec3() - n).normalize(), &material, &settings);
        }
        let error = ((actual - expected).abs() / expected).max_element();
        assert!(error < 0.01, "{base:?} metallic {metallic} roughness {roughness}: {actual} vs {expected} ({error})");
    }
}

#[test]
fn a_diffuse_sphere_under_one_directional_light_matches_the_closed_form() {
    // One directional light, no environment: radiance = f(n, v, l) E N.L exactly (no Monte
    // Carlo); the only error is the tessellation's normals against the analytic sphere.
    let material = PbrMaterial::with_factors([0.8, 0.5, 0.3], 0.0, 0.7);
    let direction = Vec3::new(-1.0, -0.6, -0.8).normalize();
    let light = Light::directional([1.0, 0.9, 0.8], 3.0);
    let lights = [SceneLight::new(&light, Vec3::ZERO, direction)];
    let settings = RenderSettings { mode: ShadingMode::Direct, ..RenderSettings::default() };
    let scene = sphere_scene(material, Environment::uniform([0.0; 3]), &lights, settings);
    let image = render(scene, ReferenceOptions::unoccluded(), 64, 3);
    let (mut checked, mut actual_sum, mut expected_sum) = (0, DVec3::ZERO, DVec3::ZERO);
    for (x, y, n) in interior(2, 0.5) {
        let l = -direction.as_dvec3();
        if n.dot(l) < 0.4 {
            continue;
        }
        let expected = brdf::cook_torrance(
            n,
            (EYE.as_dvec3() - n).normalize(),
            l,
            brdf::BrdfMaterial::new(DVec3::new(0.8, 0.5, 0.3), 0.0, 0.7),
            DVec3::new(3.0, 2.7, 2.4),
            brdf::BrdfVariants { visibility: settings.visibility, diffuse: settings.diffuse },
        );
        let p = image.pixel(x, y);
        let actual = DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64);
        // Per pixel the jittered samples span the pixel's footprint, the closed form is its centre.
        let error = ((actual - expected).abs() / expected.max(DVec3::splat(1e-3))).max_element();
        assert!(error < 0.03, "pixel ({x},{y}): {actual} vs {expected}");
        actual_sum += actual;
        expected_sum += expected;
        checked += 1;
    }
    assert!(checked > 20);
    let error = ((actual_sum - expected_sum).abs() / expected_sum).max_element();
    assert!(error < 0.01, "over {checked} pixels: {actual_sum} vs {expected_sum}");
}

/// A synthetic panorama of 8 x 4 blocks, each its own colour.
fn block_colour(bx: usize, by: usize) -> [f32; 3] {
    [(bx as f32 + 1.0) / 8.0, (by as f32 + 1.0) / 4.0, ((bx * 3 + by * 5) % 7) as f32 / 7.0 + 0.1]
}

fn blocks() -> HdrImage {
    let (w, h) = (256u32, 128u32);
    let mut rgba = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h {
        for x in 0..w {
            let c = block_colour(x as usize * 8 / w as usize, y as usize * 4 / h as usize);
            rgba.extend_from_slice(&[c[0], c[1], c[2], 1.0]);
        }
    }
    HdrImage { width: w, height: h, layers: 1, rgba }
}

#[test]
fn a_mirror_sphere_reflects_the_panoramas_texels() {
    let material = PbrMaterial::with_factors([1.0; 3], 1.0, 0.0);
    let scene = sphere_scene(material, Environment::panorama(&blocks()), &[], RenderSettings::default());
    // The power heuristic gives the environment's samples some weight in GGX's long tails, so a
    // single sample can be 30% off; 64 average that out.
    let image = render(scene, ReferenceOptions::default(), 64, 5);
    let mut checked = 0;
    for (x, y, n) in interior(2, 0.5) {
        let v = (EYE.as_dvec3() - n).normalize();
        let r = (2.0 * n.dot(v) * n - v).as_vec3();
        let uv = engine::ibl::convention::equirect_uv(r);
        let (fx, fy) = (uv.x * 8.0, uv.y * 4.0);
        // Skip reflections near a block's border (the pixel's footprint spans both).
        let near = |f: f32| (f - f.round()).abs() < 0.2;
        // and near the poles, where the panorama's u turns fast.
        if near(fx) || near(fy) || r.y.abs() > 0.7 {
            continue;
        }
        let expected = block_colour(fx as usize % 8, (fy as usize).min(3));
        let p = image.pixel(x, y);
        for c in 0..3 {
            assert!(
                (p[c] - expected[c]).abs() <= 0.02 * expected[c] + 2e-3,
                "pixel ({x},{y}) reflects {r:?} (uv {uv:?}): {p:?} vs {expected:?}"
            );
        }
        checked += 1;
    }
    assert!(checked > 20, "{checked}");
}

#[test]
fn the_environment_sampler_draws_in_proportion_to_radiance_and_reports_its_density() {
    // One bright block: the sampler's density integrates the panorama and puts most samples there.
    let mut image = blocks();
    for p in image.rgba.chunks_exact_mut(4) {
        p[..3].copy_from_slice(&[0.01; 3]);
    }
    for y in 32..64 {
        for x in 64..96 {
            let i = ((y * 256 + x) * 4) as usize;
            image.rgba[i..i + 3].copy_from_slice(&[50.0; 3]);
        }
    }
    let env = Environment::panorama(&image);
    let mut rng = engine::reference::sampling::Rng::for_sample(3, 0, 0);
    let (mut inside, mut estimate) = (0, 0.0);
    let n = 20000;
    for _ in 0..n {
        let s = env.sample(rng.next_2d());
        let uv = engine::ibl::convention::equirect_uv(s.direction.as_vec3());
        // The block and the one-texel ring the density spreads it over (the bilinear lookup
        // reads the block's light there too).
        if (63.0 / 256.0..97.0 / 256.0).contains(&uv.x) && (31.0 / 128.0..65.0 / 128.0).contains(&uv.y) {
            inside += 1;
        }
        assert!((env.pdf(s.direction) - s.pdf).abs() <= 1e-6 * s.pdf + 1e-9, "pdf of a drawn direction");
        // E[L / pdf] is the integral of L over the sphere.
        estimate += s.radiance.x / s.pdf / n as f64;
    }
    assert!(inside as f64 > 0.9 * n as f64, "{inside} of {n} in the bright block");
    // The integral by quadrature over texels (solid angle of each row).
    let mut integral = 0.0;
    for y in 0..128 {
        let (t0, t1) = (std::f64::consts::PI * y as f64 / 128.0, std::f64::consts::PI * (y + 1) as f64 / 128.0);
        let omega = 2.0 * std::f64::consts::PI / 256.0 * (t0.cos() - t1.cos());
        for x in 0..256 {
            integral += image.rgba[((y * 256 + x) * 4) as usize] as f64 * omega;
        }
    }
    assert!((estimate - integral).abs() < 0.03 * integral, "{estimate} vs {integral}");
}

#[test]
fn the_hierarchy_finds_what_brute_force_finds() {
    let mut rng = engine::reference::sampling::Rng::for_sample(11, 0, 0);
    let mut r = || rng.next_f64() as f32;
    let triangles: Vec<[Vec3; 3]> = (0..3000)
        .map(|_| {
            let c = Vec3::new(r(), r(), r()) * 10.0 - 5.0;
            let e = |r: &mut dyn FnMut() -> f32| Vec3::new(r(), r(), r()) - 0.5;
            [c, c + e(&mut r), c + e(&mut r)]
        })
        .collect();
    let bvh = Bvh::build(&triangles);
    assert_eq!(bvh.len(), triangles.len());
    for _ in 0..2000 {
        let origin = Vec3::new(r(), r(), r()) * 14.0 - 7.0;
        let direction = (Vec3::new(r(), r(), r()) - 0.5).normalize();
        let hit = bvh.intersect(&Ray::new(origin, direction, 0.0, f32::INFINITY), false, &mut |_| true);
        let mut best: Option<(u32, f32)> = None;
        for (i, &[a, b, c]) in triangles.iter().enumerate() {
            let single = Bvh::build(&[[a, b, c]]);
            if let Some(h) = single.intersect(&Ray::new(origin, direction, 0.0, f32::INFINITY), false, &mut |_| true)
                && best.is_none_or(|(_, t)| h.t < t)
            {
                best = Some((i as u32, h.t));
            }
        }
        assert_eq!(hit.map(|h| (h.triangle, h.t)), best, "ray from {origin} along {direction}");
    }
}

#[test]
fn samples_are_deterministic_for_a_seed_and_accumulate_progressively() {
    let material = PbrMaterial::with_factors([0.7, 0.4, 0.2], 0.3, 0.4);
    let scene = sphere_scene(material, Environment::panorama(&blocks()), &[], RenderSettings::default());
    let once = render(scene.clone(), ReferenceOptions::default(), 6, 42);
    let again = render(scene.clone(), ReferenceOptions::default(), 6, 42);
    assert_eq!(once, again, "the same seed gives the same image");
    let other = render(scene.clone(), ReferenceOptions::default(), 6, 43);
    assert_ne!(once.rgba, other.rgba, "another seed gives other samples");
    // Six samples in two calls are the same six samples.
    let mut reference = Reference::new(scene, ReferenceOptions::default(), 42).unwrap();
    let (cancel, progress) = (AtomicBool::new(false), AtomicU64::new(0));
    assert!(reference.add_samples(2, &cancel, &progress));
    assert!(reference.add_samples(4, &cancel, &progress));
    assert_eq!(progress.into_inner(), 6 * SIZE as u64);
    assert_eq!(reference.image(), once);
    // A cancelled call leaves the image as it was.
    let cancelled = AtomicBool::new(true);
    assert!(!reference.add_samples(3, &cancelled, &AtomicU64::new(0)));
    assert_eq!(reference.spp(), 6);
}

#[test]
fn absurd_sizes_are_refused_before_allocating() {
    let camera = SceneCamera::new(&Camera::default(), Mat4::IDENTITY, 16384, 16384);
    let builder =
        SceneBuilder::new(16384, 16384, camera, Arc::new(Environment::uniform([1.0; 3])), RenderSettings::default());
    let error = Reference::new(Arc::new(builder.build()), ReferenceOptions::default(), 0).err().expect("refused");
    assert!(error.to_string().contains("16384x16384"), "{error}");
}

#[test]
fn modes_without_a_counterpart_are_refused() {
    let settings = RenderSettings { mode: ShadingMode::Prefiltered, ..RenderSettings::default() };
    let scene = sphere_scene(PbrMaterial::default(), Environment::uniform([1.0; 3]), &[], settings);
    let error = Reference::new(scene, ReferenceOptions::default(), 0).err().expect("refused");
    assert!(error.to_string().contains("prefiltered"), "{error}");
}
