//! Image-based lighting, checked against physics and brute force rather than goldens:
//! the white furnace, the BRDF LUT against a CPU quadrature, prefiltered mips against a CPU
//! brute-force integral over every source texel, irradiance against a brute-force cosine integral,
//! the orientation convention, the disk cache, and malformed panoramas.

use std::f64::consts::PI;

use engine::ibl::convention::{cube_direction, cube_texel_solid_angle};
use engine::ibl::{BakedIbl, IblSettings, LoadedSource, PreparedSource};
use engine::{
    Background, Camera, EnvironmentSource, HdrImage, Mesh, OrbitCamera, PbrMaterial, Renderer, ShadingMode, Tonemap,
    Transform, uv_sphere,
};
use glam::{DVec3, Vec3, Vec4};
use tests::{assets_dir, gpu, scratch_dir};

/// Bakes `source` with `settings` on a fresh renderer and reads the result back.
fn bake(renderer: &mut Renderer, source: PreparedSource, settings: IblSettings) -> BakedIbl {
    let maps = renderer.bake_environment(source, settings).expect("bake");
    renderer.download_environment(&maps).expect("download")
}

fn prepared(source: &EnvironmentSource, settings: &IblSettings) -> PreparedSource {
    match engine::ibl::read_source(source, settings, None, &mut Default::default()).expect("read source") {
        LoadedSource::Bake(p) => p,
        LoadedSource::Cached(_) => unreachable!("no cache folder was given"),
    }
}

/// A panorama filled from a function of direction, using the equirectangular mapping as
/// `engine::ibl::convention` documents it, written out here independently.
fn synthetic_panorama(width: u32, height: u32, radiance: impl Fn(DVec3) -> [f32; 3]) -> HdrImage {
    let mut rgba = Vec::with_capacity((width * height * 4) as usize);
    for j in 0..height {
        for i in 0..width {
            let phi = ((i as f64 + 0.5) / width as f64 - 0.5) * 2.0 * PI;
            let theta = (j as f64 + 0.5) / height as f64 * PI;
            let d = DVec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin());
            let [r, g, b] = radiance(d);
            rgba.extend_from_slice(&[r, g, b, 1.0]);
        }
    }
    HdrImage { width, height, layers: 1, rgba }
}

// ---- the BRDF LUT -------------------------------------------------------------------------

/// GGX D (Walter et al. 2007) in f64.
fn ggx_d(n_dot_h: f64, alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    let f = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
    a2 / (PI * f * f)
}

/// Height-correlated Smith visibility (Heitz 2014), f64.
fn smith_v(n_dot_v: f64, n_dot_l: f64, alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    let gv = n_dot_l * (n_dot_v * n_dot_v * (1.0 - a2) + a2).sqrt();
    let gl = n_dot_v * (n_dot_l * n_dot_l * (1.0 - a2) + a2).sqrt();
    0.5 / (gv + gl)
}

/// (A, B) of the split sum by a midpoint rule over the half-vector hemisphere, in the variables
/// (cos²θ_h through the GGX CDF, φ_h): ∫ D V F n·l dl with F = F0 (1 − Fc) + Fc.
fn lut_reference(n_dot_v: f64, roughness: f64) -> (f64, f64) {
    let alpha = roughness * roughness;
    let v = DVec3::new((1.0 - n_dot_v * n_dot_v).sqrt(), 0.0, n_dot_v);
    let (nt, np) = (2048, 96);
    let (mut a, mut b) = (0.0, 0.0);
    for i in 0..nt {
        // Cell i of the CDF P(θ_h) = (1 - cos²θ)/(1 + (α² - 1) cos²θ)... inverted for cos θ_h.
        let u = (i as f64 + 0.5) / nt as f64;
        let cos_h = ((1.0 - u) / (1.0 + (alpha * alpha - 1.0) * u)).sqrt();
        let sin_h = (1.0 - cos_h * cos_h).max(0.0).sqrt();
        for k in 0..np {
            let phi = (k as f64 + 0.5) / np as f64 * 2.0 * PI;
            let h = DVec3::new(sin_h * phi.cos(), sin_h * phi.sin(), cos_h);
            let v_dot_h = v.dot(h);
            let l = 2.0 * v_dot_h * h - v;
            if l.z <= 0.0 || v_dot_h <= 0.0 {
                continue;
            }
            // Each cell carries probability 1/(nt np) of the density D(h) n·h dω_h, and
            // dω_l = 4 v·h dω_h; so the cell's share of ∫ D V n·l dω_l is V n·l 4 v·h / n·h.
            let g = smith_v(n_dot_v, l.z, alpha) * l.z * 4.0 * v_dot_h / cos_h;
            let fc = (1.0 - v_dot_h).powi(5);
            a += (1.0 - fc) * g;
            b += fc * g;
        }
    }
    let n = (nt * np) as f64;
    (a / n, b / n)
}

#[test]
fn brdf_lut_matches_a_cpu_quadrature_on_a_16x16_grid() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 16, 16).unwrap();
    let settings =
        IblSettings { specular_size: 16, specular_mips: 2, irradiance_source_size: 16, ..Default::default() };
    let baked = bake(&mut renderer, prepared(&EnvironmentSource::Uniform([1.0; 3]), &settings), settings);
    let n = settings.lut_size;
    let mut worst: (f64, u32, u32) = (0.0, 0, 0);
    for gy in 0..16 {
        for gx in 0..16 {
            let (x, y) = (gx * n / 16 + n / 32, gy * n / 16 + n / 32);
            let n_dot_v = (x as f64 + 0.5) / n as f64;
            let roughness = (y as f64 + 0.5) / n as f64;
            let (a, b) = lut_reference(n_dot_v, roughness);
            let t = baked.lut_texel(x, y);
            for (got, want) in [(t[0] as f64, a), (t[1] as f64, b), (t[2] as f64, a + b)] {
                let e = (got - want).abs();
                if e > worst.0 {
                    worst = (e, x, y);
                }
            }
        }
    }
    eprintln!("LUT worst absolute error {:.5} at texel {:?}", worst.0, (worst.1, worst.2));
    assert!(worst.0 <= 0.005, "LUT error {:.5} at texel ({}, {})", worst.0, worst.1, worst.2);
}

// ---- the white furnace -----------------------------------------------------------------------

const FURNACE: u32 = 96;

/// Mean, min and max of the HDR radiance of sphere pixels with N·V ≥ 0.15 (the rim excluded).
fn furnace_stats(renderer: &mut Renderer, metallic: f32, roughness: f32) -> (f32, f32, f32) {
    let mut world = hecs::World::new();
    let mesh = renderer.add_mesh(&uv_sphere(1.0, 128, 64)).unwrap();
    world.spawn((Mesh(mesh), PbrMaterial::with_factors([1.0; 3], metallic, roughness), Transform::IDENTITY));
    let orbit = OrbitCamera { theta: 30.0, phi: 70.0, radius: 3.0, target: Vec3::ZERO };
    let camera = Camera { fov_y: 50f32.to_radians(), ..Camera::default() };
    world.spawn((camera, orbit.transform()));
    let image = engine::render_image(&mut world, renderer).unwrap();
    renderer.remove_mesh(mesh).unwrap();
    let inv = (camera.projection(1.0) * orbit.transform().matrix().inverse()).inverse();
    let eye = orbit.eye();
    let (mut sum, mut count, mut lo, mut hi) = (0.0f64, 0u32, f32::MAX, f32::MIN);
    for y in 0..FURNACE {
        for x in 0..FURNACE {
            let ndc = [(x as f32 + 0.5) / FURNACE as f32 * 2.0 - 1.0, 1.0 - (y as f32 + 0.5) / FURNACE as f32 * 2.0];
            let p = inv * Vec4::new(ndc[0], ndc[1], 0.5, 1.0);
            let d = (p.truncate() / p.w - eye).normalize();
            let b = eye.dot(d);
            let disc = b * b - (eye.length_squared() - 1.0);
            if disc < 0.0 {
                continue;
            }
            let hit = eye + d * (-b - disc.sqrt());
            if hit.dot(-d) < 0.15 {
                continue;
            }
            let [r, g, bl, _] = image.hdr_pixel(x, y);
            for c in [r, g, bl] {
                lo = lo.min(c);
                hi = hi.max(c);
                sum += c as f64;
                count += 1;
            }
        }
    }
    ((sum / count as f64) as f32, lo, hi)
}

#[test]
fn white_furnace_returns_all_energy_with_compensation() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, FURNACE, FURNACE).unwrap();
    renderer.settings.tonemap = Tonemap::None;
    renderer.settings.mode = ShadingMode::Indirect;
    renderer.settings.background = Background::Color([1.0; 3]);
    let settings = IblSettings::default();
    renderer.load_environment(&EnvironmentSource::Uniform([1.0; 3]), &settings, None).unwrap();
    let mut failures = Vec::new();
    let mut report = String::new();
    for metallic in [0.0, 1.0] {
        for roughness in [0.0, 0.25, 0.5, 0.75, 1.0] {
            renderer.settings.environment.multiscatter = true;
            let (mean, lo, hi) = furnace_stats(&mut renderer, metallic, roughness);
            if (lo - 1.0).abs() > 0.02 || (hi - 1.0).abs() > 0.02 {
                failures.push(format!("metallic {metallic} roughness {roughness}: {lo:.4}..{hi:.4}"));
            }
            renderer.settings.environment.multiscatter = false;
            let (off, _, _) = furnace_stats(&mut renderer, metallic, roughness);
            report += &format!(
                "metallic {metallic} roughness {roughness:4}: compensated mean {mean:.4} ({lo:.4}..{hi:.4}), \
                 single-scattering mean {off:.4} (loss {:.1}%)\n",
                (1.0 - off) * 100.0
            );
        }
    }
    eprintln!("white furnace (radiance 1.0 everywhere):\n{report}");
    assert!(failures.is_empty(), "furnace pixels outside 1.0 ± 2%:\n{}", failures.join("\n"));
}

// ---- prefiltered specular and irradiance against brute force ---------------------------------

/// Radiance of texel (x, y) of `face` of specular mip `mip`.
fn specular(baked: &BakedIbl, mip: u32, face: usize, x: u32, y: u32) -> DVec3 {
    let [r, g, b, _] = baked.specular_texel(mip, face, x, y);
    DVec3::new(r as f64, g as f64, b as f64)
}

/// Every texel of the sharp environment (specular mip 0) as (direction, solid angle, radiance).
fn cube_samples(baked: &BakedIbl) -> Vec<(DVec3, f64, DVec3)> {
    let size = baked.settings.specular_size;
    let mut out = Vec::with_capacity((6 * size * size) as usize);
    for face in 0..6 {
        for y in 0..size {
            for x in 0..size {
                let d = cube_direction(face, x, y, size).as_dvec3();
                out.push((d, cube_texel_solid_angle(x, y, size) as f64, specular(baked, 0, face, x, y)));
            }
        }
    }
    out
}

/// The GGX-prefiltered radiance at n = v = r over the whole source (no sampling):
/// Σ L D(h) n·l dω / Σ D(h) n·l dω.
fn prefilter_reference(source: &[(DVec3, f64, DVec3)], n: DVec3, roughness: f64) -> DVec3 {
    let alpha = (roughness * roughness).max(1e-4);
    let (mut sum, mut weight) = (DVec3::ZERO, 0.0);
    for &(l, dw, radiance) in source {
        let n_dot_l = n.dot(l);
        if n_dot_l <= 0.0 {
            continue;
        }
        let h = (n + l).normalize();
        let w = ggx_d(n.dot(h), alpha) * n_dot_l * dw;
        sum += radiance * w;
        weight += w;
    }
    sum / weight
}

/// Irradiance / π by the cosine integral over every source texel.
fn irradiance_reference(source: &[(DVec3, f64, DVec3)], n: DVec3) -> DVec3 {
    let mut sum = DVec3::ZERO;
    for &(l, dw, radiance) in source {
        sum += radiance * (n.dot(l).max(0.0) * dw);
    }
    sum / PI
}

/// A small deterministic generator (SplitMix64) for test directions.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: u32) -> u32 {
        (self.next() % n as u64) as u32
    }
}

fn relative(got: DVec3, want: DVec3) -> f64 {
    (got - want).length() / want.length().max(1e-9)
}

/// Runs `f` over `items` on every core and collects the results in order.
fn parallel_map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(2);
    let chunk = items.len().div_ceil(threads).max(1);
    std::thread::scope(|scope| {
        let handles: Vec<_> =
            items.chunks(chunk).map(|c| scope.spawn(|| c.iter().map(&f).collect::<Vec<R>>())).collect();
        handles.into_iter().flat_map(|h| h.join().expect("worker")).collect()
    })
}

/// Environments for the brute-force checks: two real panoramas and a synthetic bright spot.
fn brute_force_environments() -> Vec<(String, EnvironmentSource)> {
    let Some(assets) = assets_dir() else { return Vec::new() };
    let mut out = Vec::new();
    for name in ["chinese_garden_1k.hdr", "spiaggia_di_mondello_1k.hdr", "qwantani_afternoon_puresky_1k.hdr"] {
        out.push((name.to_string(), EnvironmentSource::Panorama(assets.join("env").join(name))));
    }
    out
}

/// A dim grey panorama with one small spot (2° radius) 500 times brighter, off every axis.
fn bright_spot() -> PreparedSource {
    let spot = DVec3::new(0.3, 0.6, -0.74).normalize();
    let cos_radius = 2f64.to_radians().cos();
    let image = synthetic_panorama(1024, 512, |d| if d.dot(spot) >= cos_radius { [50.0; 3] } else { [0.1, 0.1, 0.1] });
    PreparedSource::panorama(image, "bright spot")
}

/// The mean radiance of a cube's texels: a bake that wrote nothing cannot pass as exact.
fn assert_lit(name: &str, source: &[(DVec3, f64, DVec3)]) {
    let mean = source.iter().map(|s| s.2.length()).sum::<f64>() / source.len() as f64;
    assert!(mean > 1e-3 && mean.is_finite(), "{name}: the baked environment is black or broken (mean {mean})");
}

fn check_prefilter(name: &str, baked: &BakedIbl, failures: &mut Vec<String>) {
    let s = baked.settings;
    let source = cube_samples(baked);
    assert_lit(name, &source);
    let mut rng = Rng(0x5eed);
    for mip in 1..s.specular_mips {
        let size = s.specular_mip_size(mip);
        let texels: Vec<(usize, u32, u32)> =
            (0..200).map(|_| (rng.below(6) as usize, rng.below(size), rng.below(size))).collect();
        let pairs = parallel_map(&texels, |&(face, x, y)| {
            let n = cube_direction(face, x, y, size).as_dvec3();
            let want = prefilter_reference(&source, n, s.roughness(mip) as f64);
            (relative(specular(baked, mip, face, x, y), want), want.length())
        });
        let errors: Vec<f64> = pairs.iter().map(|p| p.0).collect();
        let mean_level = pairs.iter().map(|p| p.1).sum::<f64>() / pairs.len() as f64;
        let mut sorted = pairs.clone();
        sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
        let p90 = sorted[sorted.len() * 9 / 10].0;
        let darkest_worst = sorted.last().map_or(0.0, |w| w.1 / mean_level);
        let worst = errors.iter().cloned().fold(0.0, f64::max);
        let mean = errors.iter().sum::<f64>() / errors.len() as f64;
        eprintln!(
            "{name}: specular mip {mip} (roughness {:.2}): relative error mean {mean:.4}, p90 {p90:.4}, \
             worst {worst:.4} (at a texel {darkest_worst:.2}x the mean radiance)",
            s.roughness(mip)
        );
        if worst > 0.03 {
            failures.push(format!("{name} mip {mip}: worst relative error {worst:.4}"));
        }
    }
}

fn check_irradiance(name: &str, baked: &BakedIbl, failures: &mut Vec<String>) {
    let s = baked.settings;
    let source = cube_samples(baked);
    let size = s.irradiance_size;
    let texels: Vec<(usize, u32, u32)> = (0..6)
        .flat_map(|f| (0..size).step_by(3).flat_map(move |y| (0..size).step_by(3).map(move |x| (f, x, y))))
        .collect();
    let results = parallel_map(&texels, |&(face, x, y)| {
        let n = cube_direction(face, x, y, size).as_dvec3();
        let [r, g, b, _] = baked.irradiance_texel(face, x, y);
        (DVec3::new(r as f64, g as f64, b as f64), irradiance_reference(&source, n))
    });
    let peak = results.iter().map(|(_, want)| want.max_element()).fold(0.0, f64::max);
    assert!(peak > 1e-3, "{name}: irradiance reference is black");
    // Relative error where the irradiance is at least 5% of its peak; below that (the side a
    // bright spot does not reach) 1% of the peak.
    let mut worst = 0.0f64;
    for (got, want) in &results {
        let e = if want.max_element() >= 0.05 * peak {
            relative(*got, *want)
        } else {
            (*got - *want).abs().max_element() / peak
        };
        worst = worst.max(e);
    }
    eprintln!("{name}: irradiance worst error {worst:.4} over {} texels", results.len());
    if worst > 0.01 {
        failures.push(format!("{name}: irradiance worst error {worst:.4}"));
    }
}

#[test]
fn prefiltered_mips_and_irradiance_match_brute_force_integrals() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 16, 16).unwrap();
    let settings = IblSettings::default();
    let mut sources: Vec<(String, PreparedSource)> =
        brute_force_environments().into_iter().map(|(name, s)| (name, prepared(&s, &settings))).collect();
    sources.push(("bright spot".into(), bright_spot()));
    sources.push(("smooth".into(), PreparedSource::panorama(synthetic_panorama(512, 256, direction_colour), "smooth")));
    let mut failures = Vec::new();
    for (name, source) in sources {
        let baked = bake(&mut renderer, source, settings);
        check_prefilter(&name, &baked, &mut failures);
        check_irradiance(&name, &baked, &mut failures);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

// ---- orientation -----------------------------------------------------------------------------

/// Radiance 0.5 + 0.5 d: every direction has its own colour.
fn direction_colour(d: DVec3) -> [f32; 3] {
    let c = DVec3::splat(0.5) + 0.5 * d;
    [c.x as f32, c.y as f32, c.z as f32]
}

#[test]
fn cube_faces_and_renders_follow_the_documented_orientation() {
    let Some(gpu) = gpu() else { return };
    const SIZE: u32 = 64;
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    renderer.settings.tonemap = Tonemap::None;
    let settings = IblSettings { specular_size: 64, ..IblSettings::default() };
    let source = PreparedSource::panorama(synthetic_panorama(512, 256, direction_colour), "direction colours");
    let maps = renderer.bake_environment(source, settings).unwrap();
    let baked = renderer.download_environment(&maps).unwrap();
    // Faces: layer order +X -X +Y -Y +Z -Z, row 0 at the top, per the Vulkan face table.
    let expected_centre = [DVec3::X, DVec3::NEG_X, DVec3::Y, DVec3::NEG_Y, DVec3::Z, DVec3::NEG_Z];
    // Top-left texel of each face: the direction (s, t) = (-1, -1) leans towards.
    let expected_corner = [
        DVec3::new(1.0, 1.0, 1.0),
        DVec3::new(-1.0, 1.0, -1.0),
        DVec3::new(-1.0, 1.0, -1.0),
        DVec3::new(-1.0, -1.0, 1.0),
        DVec3::new(-1.0, 1.0, 1.0),
        DVec3::new(1.0, 1.0, -1.0),
    ];
    for face in 0..6 {
        let mid = specular(&baked, 0, face, SIZE / 2, SIZE / 2);
        let centre = DVec3::from(direction_colour(expected_centre[face]).map(f64::from));
        assert!((mid - centre).abs().max_element() < 0.03, "face {face} centre {mid} expected {centre}");
        let corner = specular(&baked, 0, face, 0, 0);
        let want = DVec3::from(direction_colour(expected_corner[face].normalize()).map(f64::from));
        assert!((corner - want).abs().max_element() < 0.03, "face {face} corner {corner} expected {want}");
    }
    renderer.set_environment(maps);
    // Renders: the skybox along a camera's view axis, with and without a yaw.
    let mut world = hecs::World::new();
    let camera = Camera { fov_y: 20f32.to_radians(), ..Camera::default() };
    let cam = world.spawn((camera, Transform::IDENTITY));
    let cases = [
        (Vec3::NEG_Z, 0.0, DVec3::NEG_Z),
        (Vec3::X, 0.0, DVec3::X),
        (Vec3::Y, 0.0, DVec3::Y),
        // A 90° yaw turns +Z towards +X: what the panorama has at +X is now seen along -Z.
        (Vec3::NEG_Z, 90.0, DVec3::X),
        // Looking along +X with that yaw sees the panorama's +Z.
        (Vec3::X, 90.0, DVec3::Z),
    ];
    for (look, yaw, env_dir) in cases {
        *world.get::<&mut Transform>(cam).unwrap() = Transform::looking_along(look);
        renderer.settings.environment.rotation_deg = yaw;
        let image = engine::render_image(&mut world, &mut renderer).unwrap();
        let [r, g, b, _] = image.hdr_pixel(SIZE / 2, SIZE / 2);
        let want = DVec3::from(direction_colour(env_dir).map(f64::from));
        let got = DVec3::new(r as f64, g as f64, b as f64);
        assert!((got - want).abs().max_element() < 0.03, "looking along {look} with yaw {yaw}: {got}, expected {want}");
    }
}

/// The CPU side of the mapping (what tools and tests use to place texels) agrees with the GPU
/// test below: centre +X, u = 0.75 at +Z, u = 0.25 at -Z, top row +Y; and it inverts itself.
#[test]
fn equirect_mapping_on_the_cpu_puts_the_centre_along_plus_x() {
    use engine::ibl::convention::{equirect_direction, equirect_uv};
    use glam::Vec2;
    let at = |d: Vec3| equirect_uv(d);
    assert!((at(Vec3::X) - Vec2::new(0.5, 0.5)).length() < 1e-6, "{}", at(Vec3::X));
    assert!((at(Vec3::Z) - Vec2::new(0.75, 0.5)).length() < 1e-6, "{}", at(Vec3::Z));
    assert!((at(Vec3::NEG_Z) - Vec2::new(0.25, 0.5)).length() < 1e-6, "{}", at(Vec3::NEG_Z));
    assert!(at(Vec3::Y).y.abs() < 1e-6 && (at(Vec3::NEG_Y).y - 1.0).abs() < 1e-6);
    for j in 1..16 {
        for i in 0..32 {
            let uv = Vec2::new((i as f32 + 0.5) / 32.0, j as f32 / 16.0);
            let back = equirect_uv(equirect_direction(uv));
            assert!((back - uv).length() < 1e-5, "{uv} -> {back}");
        }
    }
}

/// At yaw 0 the panorama's centre lies along +X, u = 0.75 along +Z and u = 0.25 along -Z (the
/// mapping of the Khronos Sample Viewer, three.js and model-viewer), read from a panorama whose
/// colour is its own pixel position, so no direction formula is involved.
#[test]
fn the_panorama_centre_is_seen_along_plus_x_at_zero_rotation() {
    let Some(gpu) = gpu() else { return };
    const SIZE: u32 = 32;
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    renderer.settings.tonemap = Tonemap::None;
    let (width, height) = (512u32, 256u32);
    let mut rgba = Vec::with_capacity((width * height * 4) as usize);
    for j in 0..height {
        for i in 0..width {
            let (u, v) = ((i as f32 + 0.5) / width as f32, (j as f32 + 0.5) / height as f32);
            rgba.extend_from_slice(&[u, v, 0.25, 1.0]);
        }
    }
    let source = PreparedSource::panorama(HdrImage { width, height, layers: 1, rgba }, "pixel positions");
    let settings = IblSettings { specular_size: 64, ..IblSettings::default() };
    let maps = renderer.bake_environment(source, settings).unwrap();
    renderer.set_environment(maps);
    let mut world = hecs::World::new();
    let camera = Camera { fov_y: 10f32.to_radians(), ..Camera::default() };
    let cam = world.spawn((camera, Transform::IDENTITY));
    // (view direction, yaw, expected (u, v) at the image centre)
    let cases = [
        (Vec3::X, 0.0, (0.5, 0.5)),
        (Vec3::Z, 0.0, (0.75, 0.5)),
        (Vec3::NEG_Z, 0.0, (0.25, 0.5)),
        // Up is the top row whatever the azimuth.
        (Vec3::new(0.0, 1.0, 0.0001), 0.0, (0.75, 0.0)),
        // A 90° yaw turns +Z towards +X: looking along +X now sees the panorama's +Z (u = 0.75).
        (Vec3::X, 90.0, (0.75, 0.5)),
        (Vec3::NEG_Z, 90.0, (0.5, 0.5)),
    ];
    for (look, yaw, (u, v)) in cases {
        *world.get::<&mut Transform>(cam).unwrap() = Transform::looking_along(look);
        renderer.settings.environment.rotation_deg = yaw;
        let image = engine::render_image(&mut world, &mut renderer).unwrap();
        let [r, g, _, _] = image.hdr_pixel(SIZE / 2, SIZE / 2);
        // Near the pole u is undefined; only v is checked there.
        let u_err = if v > 0.01 { (r - u).abs() } else { 0.0 };
        assert!(
            u_err < 0.02 && (g - v).abs() < 0.02,
            "looking along {look} with yaw {yaw}: (u, v) = ({r}, {g}), expected ({u}, {v})"
        );
    }
}

/// The skybox shows a panorama source at its own resolution: with a 64² specular cube (far
/// coarser than the 1024-wide panorama of per-texel noise), every background pixel still equals
/// the panorama's bilinear value along its view ray (the reference renderer's CPU lookup), and the
/// same at a yaw. A skybox drawn from the cube would be the noise averaged over 16 texels.
#[test]
fn the_skybox_shows_the_panorama_at_its_own_resolution() {
    let Some(gpu) = gpu() else { return };
    const SIZE: u32 = 48;
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    renderer.settings.tonemap = Tonemap::None;
    let (width, height) = (1024u32, 512u32);
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut noise = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    let rgba: Vec<f32> =
        (0..width * height).flat_map(|_| [0.1 + 0.8 * noise(), 0.1 + 0.8 * noise(), 0.5, 1.0]).collect();
    let image = HdrImage { width, height, layers: 1, rgba };
    let cpu = engine::reference::Environment::panorama(&image);
    let source = PreparedSource::panorama(image, "noise");
    let settings = IblSettings { specular_size: 64, ..IblSettings::default() };
    let maps = renderer.bake_environment(source, settings).unwrap();
    renderer.set_environment(maps);
    let mut world = hecs::World::new();
    // 4° over 48 pixels: a pixel is a quarter of a texel (0.35°), so the finest mip is read.
    let camera = Camera { fov_y: 4f32.to_radians(), ..Camera::default() };
    world.spawn((camera, Transform::looking_along(Vec3::new(0.3, 0.2, -1.0))));
    for yaw in [0.0f32, 37.0] {
        renderer.settings.environment.rotation_deg = yaw;
        let look = engine::EnvironmentLook { rotation_deg: yaw, ..engine::EnvironmentLook::default() };
        let expected_env = cpu.with_look(&look);
        let rendered = engine::render_image(&mut world, &mut renderer).unwrap();
        let mut worst = 0.0f32;
        for y in (2..SIZE - 2).step_by(3) {
            for x in (2..SIZE - 2).step_by(3) {
                let (_, direction) = engine::pixel_ray(&world, SIZE, SIZE, x as f32, y as f32);
                let want = expected_env.radiance(direction.as_dvec3());
                let got = rendered.hdr_pixel(x, y);
                for c in 0..2 {
                    worst = worst.max((got[c] - want[c] as f32).abs());
                }
            }
        }
        // f16 storage and the sampler's fixed-point weights: well under the noise's spread (0.8).
        assert!(worst < 0.03, "yaw {yaw}: largest difference from the panorama {worst}");
    }
}

// ---- cache -----------------------------------------------------------------------------------

#[test]
fn a_second_load_comes_from_the_cache_and_a_corrupt_entry_is_rebuilt() {
    let Some(gpu) = gpu() else { return };
    let Some(assets) = assets_dir() else { return };
    let dir = scratch_dir("ibl-cache");
    for entry in std::fs::read_dir(&dir).unwrap() {
        std::fs::remove_file(entry.unwrap().path()).unwrap();
    }
    let source = EnvironmentSource::Panorama(assets.join("env/qwantani_afternoon_puresky_1k.hdr"));
    let settings = IblSettings { specular_size: 64, ..IblSettings::default() };
    let mut renderer = Renderer::new(gpu, 16, 16).unwrap();
    let first = renderer.load_environment(&source, &settings, Some(&dir)).unwrap();
    assert!(!first.cached && first.bake > 0.0);
    let baked = renderer.download_environment(&renderer.environment().clone()).unwrap();
    let second = renderer.load_environment(&source, &settings, Some(&dir)).unwrap();
    assert!(second.cached, "second load was not cached");
    assert_eq!(
        renderer.download_environment(&renderer.environment().clone()).unwrap(),
        baked,
        "cached maps differ from the bake"
    );
    // Other settings miss the cache.
    let other = IblSettings { specular_samples: 32, ..settings };
    assert!(!renderer.load_environment(&source, &other, Some(&dir)).unwrap().cached);
    // Flip one byte in every entry: each is refused and rebuilt, never trusted.
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let mut bytes = std::fs::read(&path).unwrap();
        let middle = bytes.len() / 2;
        bytes[middle] ^= 0x40;
        std::fs::write(&path, bytes).unwrap();
    }
    let third = renderer.load_environment(&source, &settings, Some(&dir)).unwrap();
    assert!(!third.cached, "a corrupt entry was trusted");
    // A fresh bake matches up to summation order (the bright list fills in atomic order).
    let rebuilt = renderer.download_environment(&renderer.environment().clone()).unwrap();
    assert_eq!((rebuilt.settings, rebuilt.radiance_scale), (baked.settings, baked.radiance_scale));
    let halves = |b: &BakedIbl| -> Vec<f32> {
        b.specular
            .iter()
            .flatten()
            .chain(&b.irradiance)
            .chain(&b.lut)
            .map(|&h| half::f16::from_bits(h).to_f32())
            .collect()
    };
    let worst =
        halves(&rebuilt).iter().zip(halves(&baked)).map(|(a, b)| (a - b).abs() / b.abs().max(1e-3)).fold(0.0, f32::max);
    assert!(worst < 2e-3, "a rebuilt bake differs from the first by {worst}");
    // Truncated entry: rebuilt too; afterwards the rewritten entry is valid again.
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() / 3]).unwrap();
    }
    assert!(!renderer.load_environment(&source, &settings, Some(&dir)).unwrap().cached);
    assert!(renderer.load_environment(&source, &settings, Some(&dir)).unwrap().cached);
}

#[test]
fn sh_coefficients_reconstruct_uniform_light() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 16, 16).unwrap();
    let settings = IblSettings { specular_size: 32, ..IblSettings::default() };
    let baked = bake(&mut renderer, prepared(&EnvironmentSource::Uniform([0.25, 0.5, 1.0]), &settings), settings);
    // Only the constant term survives: c_00 Y_00 = E/π = L, with Y_00 = 0.282095.
    for (k, c) in baked.sh.iter().enumerate() {
        let want = if k == 0 { [0.25, 0.5, 1.0].map(|v| v / 0.282095) } else { [0.0; 3] };
        for i in 0..3 {
            assert!((c[i] - want[i]).abs() < 0.01 * want[0].max(1.0), "SH {k}: {c:?}, expected {want:?}");
        }
    }
    let texel = baked.irradiance_texel(2, 5, 5);
    assert!((texel[2] - 1.0).abs() < 0.005 && (texel[0] - 0.25).abs() < 0.005, "irradiance {texel:?}");
}

// ---- bad files -------------------------------------------------------------------------------

fn valid_exr(width: usize, height: usize) -> Vec<u8> {
    let dir = scratch_dir("ibl-bad");
    let path = dir.join(format!("valid-{width}x{height}.exr"));
    exr::prelude::write_rgb_file(&path, width, height, |x, y| (x as f32, y as f32, 1.0)).unwrap();
    std::fs::read(path).unwrap()
}

fn radiance_header(dims: &str) -> Vec<u8> {
    format!("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n{dims}\n").into_bytes()
}

/// The data window attribute of an EXR header, overwritten with (0, 0)-(xmax, ymax).
fn with_data_window(mut bytes: Vec<u8>, xmax: i32, ymax: i32) -> Vec<u8> {
    let name = b"dataWindow\0box2i\0";
    let at = bytes.windows(name.len()).position(|w| w == name).expect("dataWindow attribute") + name.len() + 4;
    for (i, v) in [0i32, 0, xmax, ymax].iter().enumerate() {
        bytes[at + i * 4..at + i * 4 + 4].copy_from_slice(&v.to_le_bytes());
    }
    bytes
}

#[test]
fn malformed_panoramas_give_clear_errors() {
    let dir = scratch_dir("ibl-bad");
    let exr = valid_exr(64, 32);
    let mut rle_bad = radiance_header("-Y 4 +X 64");
    rle_bad.extend_from_slice(&[2, 2, 0, 80]); // new-RLE scanline header claiming width 80
    rle_bad.extend_from_slice(&[0; 64]);
    let mut flat_short = radiance_header("-Y 8 +X 4");
    flat_short.extend_from_slice(&[128; 20]);
    let cases: Vec<(&str, &str, Vec<u8>)> = vec![
        ("empty", "hdr", Vec::new()),
        ("garbage", "hdr", b"this is not an image at all, just words".repeat(20)),
        ("signature only", "hdr", b"#?RADIANCE\n".to_vec()),
        ("no dimensions", "hdr", b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n".to_vec()),
        ("bad dimensions", "hdr", radiance_header("-Y many +X lots")),
        ("absurd dimensions", "hdr", radiance_header("-Y 1000000 +X 2000000")),
        ("dimensions the file cannot hold", "hdr", radiance_header("-Y 4000 +X 8000")),
        ("zero size", "hdr", radiance_header("-Y 0 +X 0")),
        ("truncated pixels", "hdr", flat_short),
        ("bad run length", "hdr", rle_bad),
        ("exr garbage", "exr", b"v/1\x01garbage garbage garbage".to_vec()),
        ("exr header only", "exr", exr[..40.min(exr.len())].to_vec()),
        ("exr truncated in the middle", "exr", exr[..exr.len() / 2].to_vec()),
        ("exr truncated at the end", "exr", exr[..exr.len() - 3].to_vec()),
        ("exr absurd data window", "exr", with_data_window(exr.clone(), 1_000_000, 500_000)),
        ("exr data window the file cannot hold", "exr", with_data_window(exr.clone(), 8000, 4000)),
        ("exr negative data window", "exr", with_data_window(exr.clone(), -50, -50)),
        ("wrong extension", "jpg", exr.clone()),
    ];
    assert!(cases.len() >= 15);
    let settings = IblSettings::default();
    for (i, (what, ext, bytes)) in cases.iter().enumerate() {
        let path = dir.join(format!("bad-{i}.{ext}"));
        std::fs::write(&path, bytes).unwrap();
        let source = EnvironmentSource::Panorama(path.clone());
        let result =
            std::panic::catch_unwind(|| engine::ibl::read_source(&source, &settings, None, &mut Default::default()));
        let result = result.unwrap_or_else(|_| panic!("{what}: panicked"));
        let Err(error) = result else { panic!("{what}: accepted") };
        let message = error.to_string();
        assert!(message.contains(&format!("bad-{i}.{ext}")), "{what}: error does not name the file: {message}");
        eprintln!("{what}: {message}");
    }
    // A path that does not exist, and a folder.
    for path in [dir.join("missing.hdr"), dir.clone()] {
        let source = EnvironmentSource::Panorama(path.clone());
        let error = engine::ibl::read_source(&source, &settings, None, &mut Default::default()).unwrap_err();
        assert!(error.to_string().contains(&*path.to_string_lossy()), "{error}");
    }
}

#[test]
fn environment_sources_parse_from_the_command_line_form() {
    assert_eq!(EnvironmentSource::parse("white"), Ok(EnvironmentSource::Uniform([1.0; 3])));
    assert_eq!(EnvironmentSource::parse("0.5, 1,2"), Ok(EnvironmentSource::Uniform([0.5, 1.0, 2.0])));
    assert!(matches!(EnvironmentSource::parse("sky"), Ok(EnvironmentSource::Sky(_))));
    assert!(EnvironmentSource::parse("1,-1,0").is_err());
    assert!(EnvironmentSource::parse("").is_err());
    assert_eq!(EnvironmentSource::parse("a/b.hdr"), Ok(EnvironmentSource::Panorama("a/b.hdr".into())));
    assert_eq!(EnvironmentSource::parse("c/{face}.exr"), Ok(EnvironmentSource::Faces("c/{face}.exr".into())));
}

#[test]
fn invalid_bake_settings_are_errors() {
    let base = IblSettings::default();
    for bad in [
        IblSettings { specular_size: 100, ..base },
        IblSettings { specular_mips: 1, ..base },
        IblSettings { specular_mips: 12, ..base },
        IblSettings { specular_samples: 0, ..base },
        IblSettings { irradiance_source_size: 512, ..base },
        IblSettings { clamp: f32::NAN, ..base },
    ] {
        assert!(bad.validate().is_err(), "{bad:?} accepted");
    }
    assert!(base.validate().is_ok());
}

#[test]
fn exr_panoramas_in_half_and_float_bake_to_their_radiance() {
    let Some(gpu) = gpu() else { return };
    let dir = scratch_dir("ibl-exr");
    let (w, h) = (64usize, 32usize);
    let half_path = dir.join("half-rgb.exr");
    exr::prelude::write_rgb_file(&half_path, w, h, |_, _| {
        (half::f16::from_f32(0.25), half::f16::from_f32(0.5), half::f16::from_f32(2.0))
    })
    .unwrap();
    let float_path = dir.join("float-rgba.exr");
    exr::prelude::write_rgba_file(&float_path, w, h, |_, _| (0.25f32, 0.5f32, 2.0f32, 1.0f32)).unwrap();
    let settings =
        IblSettings { specular_size: 16, specular_mips: 3, irradiance_source_size: 16, ..Default::default() };
    let mut renderer = Renderer::new(gpu, 16, 16).unwrap();
    for path in [half_path, float_path] {
        let baked = bake(&mut renderer, prepared(&EnvironmentSource::Panorama(path.clone()), &settings), settings);
        for (mip, face) in [(0, 0), (1, 3), (2, 5)] {
            let [r, g, b, _] = baked.specular_texel(mip, face, 1, 1);
            assert!(
                (r - 0.25).abs() < 0.003 && (g - 0.5).abs() < 0.005 && (b - 2.0).abs() < 0.02,
                "{path:?}: {r} {g} {b}"
            );
        }
    }
}

#[test]
fn oversized_panoramas_are_downscaled_and_bad_texels_zeroed() {
    // 16384 x 2 flat (uncompressed) RGBE: twice the 8192 width limit, so halved to 8192 x 1.
    let dir = scratch_dir("ibl-large");
    let path = dir.join("wide.hdr");
    let mut bytes = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 2 +X 16384\n".to_vec();
    for y in 0..2u32 {
        for x in 0..16384u32 {
            // RGBE (128, 128, 128, 129) = 1.0; odd columns of row 1 are (128, 0, 0, 130) = (2, 0, 0).
            bytes.extend_from_slice(if y == 1 && x % 2 == 1 { &[128, 0, 0, 130] } else { &[128, 128, 128, 129] });
        }
    }
    std::fs::write(&path, &bytes).unwrap();
    let image = engine::assets::environment::decode_hdr_image(&path, &bytes).unwrap();
    assert_eq!((image.width, image.height), (8192, 1));
    // Each output texel averages 2x2: (1 + 1 + 1 + 2) / 4 red, (1 + 1 + 1 + 0) / 4 green.
    assert!((image.rgba[0] - 1.25).abs() < 1e-4 && (image.rgba[1] - 0.75).abs() < 1e-4, "{:?}", &image.rgba[..4]);

    let mut bad =
        HdrImage { width: 2, height: 1, layers: 1, rgba: vec![f32::NAN, -1.0, 0.5, 1.0, f32::INFINITY, 2.0, 3.0, 1.0] };
    assert_eq!(bad.sanitize(), 3);
    assert_eq!(bad.rgba, vec![0.0, 0.0, 0.5, 1.0, 0.0, 2.0, 3.0, 1.0]);
}

#[test]
fn the_clamp_setting_caps_the_source() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 16, 16).unwrap();
    let settings = IblSettings { specular_size: 64, clamp: 5.0, ..IblSettings::default() };
    let baked = bake(&mut renderer, bright_spot(), settings);
    let size = settings.specular_size;
    let brightest = (0..6)
        .flat_map(|f| (0..size).flat_map(move |y| (0..size).map(move |x| (f, x, y))))
        .map(|(f, x, y)| baked.specular_texel(0, f, x, y)[0])
        .fold(0.0f32, f32::max);
    // The spot (50) is capped at 5; without the clamp it stays at 50.
    assert!((brightest - 5.0).abs() < 0.05, "brightest texel {brightest}");
    let unclamped = bake(&mut renderer, bright_spot(), IblSettings { clamp: 0.0, ..settings });
    let peak = (0..6)
        .flat_map(|f| (0..size).flat_map(move |y| (0..size).map(move |x| (f, x, y))))
        .map(|(f, x, y)| unclamped.specular_texel(0, f, x, y)[0])
        .fold(0.0f32, f32::max);
    assert!(peak > 45.0, "unclamped peak {peak}");
}

#[test]
fn bad_cube_face_sets_are_errors_naming_the_pattern_or_the_face() {
    let dir = scratch_dir("ibl-bad-faces");
    let face = |name: &str, w: u32, h: u32| {
        image::RgbaImage::from_pixel(w, h, image::Rgba([120, 130, 140, 255])).save(dir.join(name)).unwrap();
    };
    let read = |pattern: &str| {
        let source = engine::EnvironmentSource::Faces(dir.join(pattern).display().to_string());
        engine::ibl::read_source(&source, &IblSettings::default(), None, &mut engine::IblTimings::default())
            .map(|_| ())
            .map_err(|e| e.to_string())
    };
    for name in ["px", "nx", "py", "ny", "pz", "nz"] {
        face(&format!("ok-{name}.png"), 8, 8);
    }
    assert_eq!(read("ok-{face}.png"), Ok(()), "six square faces of one size read");

    // A face missing.
    for name in ["px", "nx", "py", "ny", "pz"] {
        face(&format!("five-{name}.png"), 8, 8);
    }
    let e = read("five-{face}.png").unwrap_err();
    assert!(
        e.ends_with(
            "five-{face}.png: needs six face files, {face} = px nx py ny pz nz or right left top bottom front back"
        ),
        "{e}"
    );
    // Not square, or not one size.
    for name in ["px", "nx", "py", "ny", "pz", "nz"] {
        face(&format!("wide-{name}.png"), if name == "pz" { 16 } else { 8 }, 8);
    }
    let e = read("wide-{face}.png").unwrap_err();
    assert!(e.ends_with("wide-{face}.png: cube faces must be six square images of one size"), "{e}");
    // A face that does not decode: the error names that face.
    for name in ["px", "nx", "py", "ny", "pz", "nz"] {
        face(&format!("broken-{name}.png"), 8, 8);
    }
    let broken = dir.join("broken-ny.png");
    let bytes = std::fs::read(&broken).unwrap();
    std::fs::write(&broken, &bytes[..bytes.len() / 2]).unwrap();
    let e = read("broken-{face}.png").unwrap_err();
    assert!(e.starts_with(&format!("{}: PNG: ", broken.display())), "{e}");
}
