//! The path tracer against closed forms that hold for every bounce: a closed room's radiance
//! Le / (1 - rho), the white furnace around concave geometry, a glass sphere that returns the
//! light it lets in, a glass slab's Fresnel transmission; the BSDF's sampling against its own
//! evaluation; the diffuse transmission moving light and adding none; determinism across thread
//! counts and batches. CPU only.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64};

use engine::reference::anisotropic::Anisotropy;
use engine::reference::bsdf::{Bsdf, BsdfInputs, Clearcoat, DiffuseTransmission, Sheen};
use engine::reference::dielectric::{Dielectric, fresnel, refract};
use engine::reference::sampling::Rng;
use engine::reference::thin_film::ThinFilm;
use engine::reference::{
    Environment, Reference, ReferenceImage, ReferenceOptions, ReferenceScene, SceneBuilder, SceneCamera, SceneMaterial,
    brdf,
};
use engine::{Camera, Diffuse, HdrImage, MeshData, PbrMaterial, RenderSettings, Transform, cube, uv_sphere};
use glam::{DVec3, Mat4, Vec3};

const SIZE: u32 = 24;

fn camera(eye: Vec3, target: Vec3, fov_deg: f32) -> SceneCamera {
    let camera = Camera { fov_y: fov_deg.to_radians(), ..Camera::default() };
    SceneCamera::new(&camera, Transform::looking_at(eye, target, Vec3::Y).matrix(), SIZE, SIZE)
}

/// `mesh` with every triangle's corners its own and the face's normal, so that the shading
/// normal is the geometric one (the closed forms are for the surfaces as modelled).
fn flat(mesh: &MeshData) -> MeshData {
    let mut out = MeshData { vertices: Vec::new(), indices: Vec::new() };
    for t in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [0, 1, 2].map(|k| mesh.vertices[t[k] as usize]);
        let (pa, pb, pc) = (Vec3::from(a.position), Vec3::from(b.position), Vec3::from(c.position));
        let n = (pb - pa).cross(pc - pa).normalize_or_zero();
        if n == Vec3::ZERO {
            continue;
        }
        for mut v in [a, b, c] {
            v.normal = n.into();
            out.indices.push(out.vertices.len() as u32);
            out.vertices.push(v);
        }
    }
    out
}

fn settings() -> RenderSettings {
    RenderSettings { diffuse: Diffuse::Lambert, ..RenderSettings::default() }
}

fn render(scene: ReferenceScene, options: ReferenceOptions, spp: u32, seed: u64) -> ReferenceImage {
    let mut reference = Reference::new(Arc::new(scene), options, seed).unwrap();
    assert!(reference.add_samples(spp, &AtomicBool::new(false), &AtomicU64::new(0)));
    reference.image()
}

fn luminance(p: [f32; 4]) -> f64 {
    0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64
}

/// The mean luminance over `pixels` and its standard error.
fn mean_of(image: &ReferenceImage, pixels: &[(u32, u32)]) -> (f64, f64) {
    let n = pixels.len() as f64;
    let mean = pixels.iter().map(|&(x, y)| luminance(image.pixel(x, y))).sum::<f64>() / n;
    let variance = pixels.iter().map(|&(x, y)| (image.standard_error(x, y) as f64).powi(2)).sum::<f64>() / (n * n);
    (mean, variance.sqrt())
}

fn all_pixels() -> Vec<(u32, u32)> {
    (0..SIZE).flat_map(|y| (0..SIZE).map(move |x| (x, y))).collect()
}

/// A pure Lambertian of albedo `rho` (`KHR_materials_specular` 0: no specular layer).
fn lambertian(rho: f32) -> PbrMaterial {
    PbrMaterial { specular: 0.0, ..PbrMaterial::with_factors([rho; 3], 0.0, 1.0) }
}

#[test]
fn a_closed_room_glows_with_its_emission_over_one_minus_its_albedo() {
    // Inside a closed sphere of albedo rho emitting Le, the radiance is Le (1 + rho + rho^2 +
    // ...) = Le / (1 - rho) everywhere: every bounce counts, 10 on average at rho = 0.9.
    for (rho, spp) in [(0.5f32, 32), (0.9, 48)] {
        let material = PbrMaterial { emissive: [0.25; 3], double_sided: true, ..lambertian(rho) };
        let room = || {
            let cam = camera(Vec3::ZERO, Vec3::NEG_Z, 60.0);
            let mut b = SceneBuilder::new(SIZE, SIZE, cam, Arc::new(Environment::uniform([0.0; 3])), settings());
            b.add_mesh(&flat(&uv_sphere(1.0, 48, 24)), Mat4::IDENTITY, SceneMaterial::untextured(material));
            b.build()
        };
        let image = render(room(), ReferenceOptions::default(), spp, 1);
        let expected = 0.25 / (1.0 - rho as f64);
        let (mean, sigma) = mean_of(&image, &all_pixels());
        assert!(
            (mean - expected).abs() <= 4.0 * sigma,
            "rho {rho}: mean radiance {mean} (standard error {sigma}) vs Le / (1 - rho) = {expected}"
        );
        // One bounce is Le (1 + rho): the other bounces are what the closed form needs.
        let one = render(room(), ReferenceOptions::bounces(1), 4, 1);
        let (one_mean, _) = mean_of(&one, &all_pixels());
        assert!((one_mean - 0.25 * (1.0 + rho as f64)).abs() < 0.01, "rho {rho}: one bounce gives {one_mean}");
    }
}

/// Two overlapping spheres (a concave crease where they meet) and a cube beside them.
fn concave_scene(material: PbrMaterial, environment: Environment, settings: RenderSettings) -> ReferenceScene {
    let cam = camera(Vec3::new(0.0, 0.6, 4.0), Vec3::ZERO, 55.0);
    let mut builder = SceneBuilder::new(SIZE, SIZE, cam, Arc::new(environment), settings);
    let sphere = flat(&uv_sphere(0.8, 40, 20));
    for x in [-0.55f32, 0.55] {
        builder.add_mesh(&sphere, Mat4::from_translation(Vec3::new(x, 0.0, 0.0)), SceneMaterial::untextured(material));
    }
    builder.add_mesh(
        &flat(&cube(0.7)),
        Mat4::from_translation(Vec3::new(0.0, -0.9, 0.4)),
        SceneMaterial::untextured(material),
    );
    builder.build()
}

/// The pixels that see the concave scene's surfaces (not the environment), found with a
/// one-bounce image in the normal-vector mode.
fn covered_pixels(material: PbrMaterial) -> Vec<(u32, u32)> {
    let settings = RenderSettings { mode: engine::ShadingMode::GeometricNormal, ..settings() };
    let scene = concave_scene(material, Environment::uniform([0.0; 3]), settings);
    let image = render(scene, ReferenceOptions::bounces(1), 1, 0);
    let pixels: Vec<(u32, u32)> =
        all_pixels().into_iter().filter(|&(x, y)| image.pixel(x, y)[..3] != [0.0; 3]).collect();
    assert!(pixels.len() > (SIZE * SIZE / 4) as usize, "{} pixels covered", pixels.len());
    pixels
}

#[test]
fn the_white_furnace_holds_around_concave_geometry_for_every_bounce() {
    // Surfaces that absorb nothing under a uniform environment of radiance 1 are at radiance 1
    // everywhere, however light bounces between them: a white Lambertian, and a white rough
    // metal (single scattering loses up to a fifth at roughness 1; the multiple-scattering lobe
    // returns it); a grey sphere returns its albedo.
    let white_metal = PbrMaterial::with_factors([1.0; 3], 1.0, 1.0);
    for (name, material, tolerance) in
        [("white Lambertian", lambertian(1.0), 1e-3), ("white rough metal", white_metal, 5e-3)]
    {
        let pixels = covered_pixels(material);
        let image = render(
            concave_scene(material, Environment::uniform([1.0; 3]), settings()),
            ReferenceOptions::default(),
            32,
            2,
        );
        let (mean, sigma) = mean_of(&image, &pixels);
        assert!((mean - 1.0).abs() <= 4.0 * sigma + tolerance, "{name}: {mean} (standard error {sigma})");
        for &(x, y) in &pixels {
            let (v, s) = (luminance(image.pixel(x, y)), image.standard_error(x, y) as f64);
            assert!((v - 1.0).abs() <= 6.0 * s + 0.02, "{name} pixel ({x},{y}): {v} (standard error {s})");
        }
    }
    // Without the multiple-scattering lobe the rough metal is measurably darker.
    let single = RenderSettings {
        environment: engine::EnvironmentLook { multiscatter: false, ..Default::default() },
        ..settings()
    };
    let pixels = covered_pixels(white_metal);
    let scene = concave_scene(white_metal, Environment::uniform([1.0; 3]), single);
    let (mean, _) = mean_of(&render(scene, ReferenceOptions::default(), 8, 2), &pixels);
    assert!(mean < 0.95, "single scattering: {mean}");
    // A grey sphere alone (convex: nothing to bounce between) returns its albedo exactly.
    let cam = camera(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, 40.0);
    let mut builder = SceneBuilder::new(SIZE, SIZE, cam, Arc::new(Environment::uniform([1.0; 3])), settings());
    builder.add_mesh(&flat(&uv_sphere(1.0, 40, 20)), Mat4::IDENTITY, SceneMaterial::untextured(lambertian(0.5)));
    let image = render(builder.build(), ReferenceOptions::default(), 16, 3);
    let centre: Vec<(u32, u32)> = (8..16).flat_map(|y| (8..16).map(move |x| (x, y))).collect();
    let (mean, sigma) = mean_of(&image, &centre);
    assert!((mean - 0.5).abs() <= 4.0 * sigma + 1e-3, "grey sphere: {mean} (standard error {sigma})");
}

/// A clear glass volume (`KHR_materials_volume`) `thickness` thick.
fn glass(thickness: f32) -> PbrMaterial {
    PbrMaterial { transmission: 1.0, ior: 1.5, thickness, ..PbrMaterial::with_factors([1.0; 3], 0.0, 0.0) }
}

#[test]
fn a_glass_sphere_returns_the_light_of_a_uniform_environment() {
    // A clear dielectric absorbs nothing: every path through it leaves again, so under a
    // uniform environment the sphere vanishes into it (the radiance scaling of refraction
    // cancels between entering and leaving).
    let cam = camera(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, 45.0);
    let mut builder = SceneBuilder::new(SIZE, SIZE, cam, Arc::new(Environment::uniform([0.7; 3])), settings());
    builder.add_mesh(&flat(&uv_sphere(1.0, 48, 24)), Mat4::IDENTITY, SceneMaterial::untextured(glass(2.0)));
    let image = render(builder.build(), ReferenceOptions::default(), 8, 4);
    for (x, y) in all_pixels() {
        let v = luminance(image.pixel(x, y));
        assert!((v - 0.7).abs() < 1e-3, "pixel ({x},{y}): {v}");
    }
}

#[test]
fn a_dispersive_glass_sphere_returns_the_light_of_a_uniform_environment_in_every_channel() {
    // With KHR_materials_dispersion each path through the sphere carries one channel (three
    // times it: an unbiased estimate of each), refracted by that channel's index: under a
    // uniform environment every channel still returns the environment's, on the mean.
    let cam = camera(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, 45.0);
    let mut builder = SceneBuilder::new(SIZE, SIZE, cam, Arc::new(Environment::uniform([0.7; 3])), settings());
    let material = PbrMaterial { dispersion: 2.0, ..glass(2.0) };
    builder.add_mesh(&flat(&uv_sphere(1.0, 48, 24)), Mat4::IDENTITY, SceneMaterial::untextured(material));
    let image = render(builder.build(), ReferenceOptions::default(), 64, 4);
    let pixels = all_pixels();
    for c in 0..3 {
        let values: Vec<f64> = pixels.iter().map(|&(x, y)| image.pixel(x, y)[c] as f64).collect();
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (values.len() - 1) as f64;
        let sigma = (var / values.len() as f64).sqrt();
        assert!((mean - 0.7).abs() <= 4.0 * sigma + 2e-3, "channel {c}: {mean} (standard error {sigma})");
        // Each channel alone is noisy: the paths that carry the others add nothing to it.
        assert!(sigma > 0.0 || c == 1, "channel {c} has no spread at all");
    }
}

#[test]
fn a_thin_walled_glass_sphere_loses_only_its_single_scattering_in_a_uniform_environment() {
    // Without a volume the sphere is two thin walls: light passes straight through each (its
    // specular lobe mirrored), no refraction on the whole, so under a uniform environment it
    // all but vanishes: at roughness 0 (GGX alpha 0.045^2) each wall's lobes lose nothing
    // measurable, so every pixel returns the environment's 0.7 within 1%.
    let cam = camera(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, 45.0);
    let mut builder = SceneBuilder::new(SIZE, SIZE, cam, Arc::new(Environment::uniform([0.7; 3])), settings());
    builder.add_mesh(&flat(&uv_sphere(1.0, 48, 24)), Mat4::IDENTITY, SceneMaterial::untextured(glass(0.0)));
    let image = render(builder.build(), ReferenceOptions::default(), 16, 4);
    let (mean, sigma) = mean_of(&image, &all_pixels());
    assert!((mean - 0.7).abs() <= 4.0 * sigma + 7e-3, "thin-walled sphere: {mean} (standard error {sigma})");
}

#[test]
fn a_white_diffusely_transmitting_volume_vanishes_into_a_uniform_environment() {
    // A white Lambertian surface with no specular layer (KHR_materials_specular 0) that passes
    // half its diffuse light through (KHR_materials_diffuse_transmission, white) absorbs
    // nothing: light that enters its volume (single-sided, not absorbing) is reflected about
    // inside and leaves through the same BTDF, so with every bounce the sphere returns the
    // environment's radiance.
    let cam = camera(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, 45.0);
    let mut builder = SceneBuilder::new(SIZE, SIZE, cam, Arc::new(Environment::uniform([0.7; 3])), settings());
    let material = PbrMaterial {
        specular: 0.0,
        diffuse_transmission: 0.5,
        thickness: 2.0,
        ..PbrMaterial::with_factors([1.0; 3], 0.0, 0.5)
    };
    builder.add_mesh(&flat(&uv_sphere(1.0, 48, 24)), Mat4::IDENTITY, SceneMaterial::untextured(material));
    let image = render(builder.build(), ReferenceOptions::default(), 16, 4);
    let (mean, sigma) = mean_of(&image, &all_pixels());
    assert!((mean - 0.7).abs() <= 4.0 * sigma + 5e-3, "diffusely transmitting sphere: {mean} (standard error {sigma})");
}

#[test]
fn a_glass_slab_transmits_the_fresnel_fraction_at_normal_incidence() {
    // Light behind the slab (directions towards -Z), darkness in front: the camera sees what the
    // slab transmits, (1 - R)^2 (1 + R^2 + R^4 + ...) = (1 - R) / (1 + R) with R = ((n - 1) /
    // (n + 1))^2 = 0.04 at n = 1.5, after every internal reflection.
    let (w, h) = (64u32, 32u32);
    let rgba: Vec<f32> = (0..h)
        .flat_map(|_| (0..w).flat_map(|x| if x < w / 2 { [1.0, 1.0, 1.0, 1.0] } else { [0.0, 0.0, 0.0, 1.0] }))
        .collect();
    let environment = Arc::new(Environment::panorama(&HdrImage { width: w, height: h, layers: 1, rgba }));
    let cam = camera(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, 6.0);
    let mut builder = SceneBuilder::new(SIZE, SIZE, cam, environment.clone(), settings());
    let slab = Mat4::from_scale(Vec3::new(4.0, 4.0, 0.25));
    builder.add_mesh(&flat(&cube(1.0)), slab, SceneMaterial::untextured(glass(0.25)));
    let image = render(builder.build(), ReferenceOptions::default(), 64, 5);
    let r = 0.04f64;
    let expected = (1.0 - r) / (1.0 + r);
    let (mean, sigma) = mean_of(&image, &all_pixels());
    assert!((mean - expected).abs() <= 4.0 * sigma + 1e-3, "{mean} (standard error {sigma}) vs {expected}");
    // An absorbing slab (KHR_materials_volume: half the light left after its 0.25 thickness,
    // Beer-Lambert) keeps a = 0.5 a crossing: (1 - R)^2 a (1 + R^2 a^2 + ...) = (1 - R)^2 a /
    // (1 - R^2 a^2).
    let mut builder = SceneBuilder::new(SIZE, SIZE, cam, environment.clone(), settings());
    let absorbing = PbrMaterial { attenuation_distance: 0.25, attenuation_color: [0.5; 3], ..glass(0.25) };
    builder.add_mesh(&flat(&cube(1.0)), slab, SceneMaterial::untextured(absorbing));
    let image = render(builder.build(), ReferenceOptions::default(), 64, 5);
    let a = 0.5f64;
    let expected = (1.0 - r).powi(2) * a / (1.0 - r * r * a * a);
    let (mean, sigma) = mean_of(&image, &all_pixels());
    assert!((mean - expected).abs() <= 4.0 * sigma + 1e-3, "absorbing: {mean} (standard error {sigma}) vs {expected}");
    // One bounce sees only the first interface's transmission into the slab's inside.
    assert!(((1.0 - fresnel(1.0, 1.5)) - 0.96).abs() < 1e-12);
}

#[test]
fn the_interface_reflects_totally_past_the_critical_angle() {
    let eta = 1.5f64;
    let critical = (1.0 / eta).asin();
    let n = DVec3::Z;
    for angle in [critical + 0.01, critical + 0.3, 1.5] {
        // From inside (the outside normal faces away from the viewer).
        let v = DVec3::new(angle.sin(), 0.0, -angle.cos());
        assert_eq!(fresnel(n.dot(v), eta), 1.0, "at {angle} rad from the normal inside");
        assert!(refract(v, n, eta).is_none());
        let interface = Dielectric { n, eta, alpha: 0.0, tint: DVec3::ONE };
        let mut rng = Rng::for_sample(1, 2, 3);
        for _ in 0..100 {
            let (uc, u) = (rng.next_f64(), rng.next_2d());
            let s = interface.sample(v, uc, u).expect("always reflects");
            assert!(!s.transmitted && s.l.z < 0.0 && (s.weight - DVec3::ONE).length() < 1e-12);
        }
    }
    // Below the critical angle it refracts by Snell's law.
    let angle = critical - 0.1;
    let v = DVec3::new(angle.sin(), 0.0, -angle.cos());
    let (t, _) = refract(v, n, eta).expect("refracts");
    assert!((t.x.abs() - eta * angle.sin()).abs() < 1e-12 && t.z > 0.0);
}

#[test]
fn every_bsdf_samples_what_it_evaluates() {
    // E[f |cos| / pdf] over the BSDF's own samples equals the integral of f |cos| by quadrature
    // over the whole sphere, and its pdf integrates to at most 1: sample, pdf and eval agree,
    // for the core lobes, multiple scattering, a rough interface (both sides), their mixture, the
    // coat, anisotropy and the thin film.
    let n = DVec3::Z;
    // Name, metallic, roughness, transmission, multiscatter, N.V, and the clear coat's factor
    // and roughness (0: no coat).
    type Case = (&'static str, f64, f64, f64, bool, f64, (f64, f64));
    let cases: [Case; 23] = [
        ("plastic", 0.0, 0.5, 0.0, true, 0.7, (0.0, 0.0)),
        ("rough metal", 1.0, 0.9, 0.0, true, 0.4, (0.0, 0.0)),
        ("rough glass from outside", 0.0, 0.4, 1.0, false, 0.8, (0.0, 0.0)),
        ("rough glass from inside", 0.0, 0.4, 1.0, false, -0.9, (0.0, 0.0)),
        ("half transmissive", 0.0, 0.6, 0.5, true, 0.5, (0.0, 0.0)),
        ("glossy glass", 0.0, 0.15, 1.0, true, 0.6, (0.0, 0.0)),
        ("coated plastic", 0.0, 0.6, 0.0, true, 0.7, (1.0, 0.3)),
        ("coated rough metal at grazing", 1.0, 0.9, 0.0, true, 0.25, (0.7, 0.5)),
        ("coated rough glass", 0.0, 0.5, 1.0, false, 0.8, (1.0, 0.35)),
        // Anisotropic (strength 0.9 along +X): the lobe's own sampler and density.
        ("anisotropic metal", 1.0, 0.4, 0.0, false, 0.6, (0.0, 0.0)),
        ("anisotropic plastic at grazing", 0.0, 0.5, 0.0, true, 0.3, (0.0, 0.0)),
        // Under a thin film (factor 0.8, 450 nm): the Fresnel term at each sample's V.H.
        ("iridescent metal", 1.0, 0.35, 0.0, false, 0.6, (0.0, 0.0)),
        ("iridescent plastic at grazing", 0.0, 0.5, 0.0, true, 0.3, (0.0, 0.0)),
        // Under a sheen: its Charlie lobe, sampled by the cosine, over what it scales.
        ("sheen over plastic", 0.0, 0.6, 0.0, true, 0.7, (0.0, 0.0)),
        ("sheen over rough metal at grazing", 1.0, 0.8, 0.0, true, 0.2, (0.0, 0.0)),
        ("sheen over rough glass, coated", 0.0, 0.5, 1.0, false, 0.8, (0.6, 0.3)),
        ("sheen under a coat", 0.0, 0.7, 0.0, false, 0.5, (1.0, 0.2)),
        // Thin walls (no volume): the specular lobe mirrored through the surface.
        ("thin wall, rough", 0.0, 0.5, 1.0, true, 0.7, (0.0, 0.0)),
        ("thin wall, half transmissive, glossy, coated", 0.0, 0.2, 0.5, false, 0.6, (0.8, 0.3)),
        ("thin wall at grazing", 0.0, 0.4, 0.9, false, 0.25, (0.0, 0.0)),
        // A Lambertian BTDF (factor 0.6, colour (0.9, 0.5, 0.2)) beside the diffuse lobe.
        ("diffuse transmission, plastic", 0.0, 0.5, 0.0, true, 0.7, (0.0, 0.0)),
        ("diffuse transmission at grazing, coated", 0.0, 0.3, 0.0, false, 0.2, (0.8, 0.2)),
        ("thin wall with diffuse transmission", 0.0, 0.4, 0.5, false, 0.6, (0.0, 0.0)),
    ];
    for (name, metallic, roughness, transmission, multiscatter, cos_v, (coat, coat_roughness)) in cases {
        let v = DVec3::new((1.0 - cos_v * cos_v).sqrt(), 0.0, cos_v);
        let side = if cos_v > 0.0 { n } else { -n };
        let inputs = BsdfInputs {
            normal: side,
            face_normal: side,
            outward_normal: n,
            material: brdf::BrdfMaterial {
                anisotropy: name.starts_with("anisotropic").then_some(Anisotropy {
                    t: DVec3::X,
                    b: DVec3::Y,
                    strength: 0.9,
                }),
                thin_film: name.starts_with("iridescent").then_some(ThinFilm {
                    factor: 0.8,
                    ior: 1.3,
                    thickness: 450.0,
                }),
                ..brdf::BrdfMaterial::new(DVec3::new(0.9, 0.7, 0.5), metallic, roughness)
            },
            variants: brdf::BrdfVariants::default(),
            multiscatter,
            transmission,
            thin_walled: name.starts_with("thin"),
            ior: 1.5,
            clearcoat: Clearcoat { factor: coat, roughness: coat_roughness, normal: side },
            // A velvet sheen (0.9, 0.6, 0.8) of roughness 0.5 over the named ones.
            sheen: if name.starts_with("sheen") {
                Sheen { color: DVec3::new(0.9, 0.6, 0.8), roughness: 0.5 }
            } else {
                Sheen::NONE
            },
            diffuse_transmission: if name.contains("diffuse transmission") {
                DiffuseTransmission { factor: 0.6, color: DVec3::new(0.9, 0.5, 0.2) }
            } else {
                DiffuseTransmission::NONE
            },
        };
        let bsdf = Bsdf::new(&inputs, v);
        let (nt, np) = (600, 300);
        let (mut integral, mut pdf_integral) = (DVec3::ZERO, 0.0);
        for i in 0..nt {
            let theta = (i as f64 + 0.5) / nt as f64 * std::f64::consts::PI;
            for j in 0..np {
                let phi = (j as f64 + 0.5) / np as f64 * 2.0 * std::f64::consts::PI;
                let l = DVec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
                let d_omega =
                    theta.sin() * (std::f64::consts::PI / nt as f64) * (2.0 * std::f64::consts::PI / np as f64);
                integral += bsdf.eval(l).total() * d_omega;
                pdf_integral += bsdf.pdf(l) * d_omega;
            }
        }
        let mut rng = Rng::for_sample(9, 0, 0);
        let count = 400_000;
        let mut estimate = DVec3::ZERO;
        for _ in 0..count {
            if let Some(s) = bsdf.sample(&mut rng) {
                estimate += s.weight.total() / count as f64;
            }
        }
        let error = ((estimate - integral).abs() / integral.max(DVec3::splat(1e-3))).max_element();
        assert!(error < 0.02, "{name}: samples {estimate} vs quadrature {integral}");
        assert!(pdf_integral <= 1.0 + 0.01 && pdf_integral > 0.5, "{name}: the pdf integrates to {pdf_integral}");
    }
}

#[test]
fn paths_are_the_same_for_a_seed_whatever_the_threads_and_batches() {
    let scene = || {
        concave_scene(
            PbrMaterial::with_factors([0.8, 0.5, 0.3], 0.2, 0.4),
            Environment::uniform([1.0, 0.9, 0.8]),
            settings(),
        )
    };
    let many = render(scene(), ReferenceOptions::default(), 4, 42);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let one_thread = pool.install(|| render(scene(), ReferenceOptions::default(), 4, 42));
    assert_eq!(many, one_thread, "one thread and all of them");
    let mut batched = Reference::new(Arc::new(scene()), ReferenceOptions::default(), 42).unwrap();
    let (cancel, progress) = (AtomicBool::new(false), AtomicU64::new(0));
    for _ in 0..4 {
        assert!(batched.add_samples(1, &cancel, &progress));
    }
    assert_eq!(batched.image(), many, "four calls of one and one of four");
    assert!(batched.counts().rays > batched.counts().vertices && batched.counts().covered > 0);
}

#[test]
fn a_white_metal_with_multiple_scattering_reflects_all_it_receives() {
    // Kulla-Conty's lobe returns exactly what single scattering loses when F = 1, at every
    // roughness and view angle (the albedo table is integrated from the single-scattering lobe
    // itself); without it the loss reaches about 60% at roughness 1.
    for roughness in [0.2, 0.5, 0.8, 1.0] {
        for cos_v in [0.2, 0.5, 0.9] {
            let v = DVec3::new((1.0f64 - cos_v * cos_v).sqrt(), 0.0, cos_v);
            let metal = |multiscatter| Bsdf::new(&white_metal(roughness, multiscatter, Clearcoat::NONE), v);
            let (with, without) = (albedo(&metal(true), 5), albedo(&metal(false), 5));
            assert!((with - 1.0).abs() < 0.006, "roughness {roughness}, N.V {cos_v}: {with}");
            if roughness >= 0.8 {
                assert!(without < 0.85, "roughness {roughness}, N.V {cos_v}: single scattering keeps {without}");
            }
        }
    }
}

#[test]
fn a_viewer_below_the_shading_normal_sees_no_reflection() {
    // A normal map can turn the shading normal away from a viewer the surface faces. The
    // shaders clamp N.V to 1e-4 there, where a glossy lobe's value reaches 1e7 per steradian;
    // paths through such points would be fireflies that add energy no surface has, so the
    // reference's BSDF reflects nothing of its core lobes towards such a viewer.
    let face = DVec3::Z;
    let normal = DVec3::new(0.8, 0.0, 0.6);
    let v = DVec3::new(-0.8, 0.0, 0.6);
    assert!(normal.dot(v) < 0.0 && face.dot(v) > 0.0);
    let inputs = BsdfInputs {
        normal,
        face_normal: face,
        outward_normal: normal,
        material: brdf::BrdfMaterial::new(DVec3::ONE, 1.0, 0.05),
        variants: brdf::BrdfVariants::default(),
        multiscatter: true,
        transmission: 0.0,
        thin_walled: false,
        ior: 1.5,
        clearcoat: Clearcoat::NONE,
        sheen: Sheen::NONE,
        diffuse_transmission: DiffuseTransmission::NONE,
    };
    let bsdf = Bsdf::new(&inputs, v);
    // Towards the mirror direction about the shading normal, where the clamped lobe peaks.
    let l = (2.0 * v.dot(normal) * normal - v).normalize();
    assert_eq!(bsdf.eval(l).total(), DVec3::ZERO);
    assert_eq!(bsdf.eval((face + normal).normalize()).total(), DVec3::ZERO);
    let mut rng = Rng::for_sample(0, 0, 0);
    assert!((0..100).all(|_| bsdf.sample(&mut rng).is_none()));
    // Seen from above its horizon the same surface reflects.
    let above = Bsdf::new(&inputs, DVec3::new(0.6, 0.0, 0.8));
    assert!(above.eval((face + normal).normalize()).total().x > 0.0);
}

/// A white metal's BSDF inputs about +Z, of `roughness`, with or without multiple scattering,
/// under `clearcoat`.
fn white_metal(roughness: f64, multiscatter: bool, clearcoat: Clearcoat) -> BsdfInputs {
    let n = DVec3::Z;
    BsdfInputs {
        normal: n,
        face_normal: n,
        outward_normal: n,
        material: brdf::BrdfMaterial::new(DVec3::ONE, 1.0, roughness),
        variants: brdf::BrdfVariants::default(),
        multiscatter,
        transmission: 0.0,
        thin_walled: false,
        ior: 1.5,
        clearcoat,
        sheen: Sheen::NONE,
        diffuse_transmission: DiffuseTransmission::NONE,
    }
}

/// The directional albedo of `bsdf` for its view direction: the mean of f |cos| / pdf over its
/// own samples.
fn albedo(bsdf: &Bsdf, seed: u64) -> f64 {
    let mut rng = Rng::for_sample(seed, 0, 0);
    let count = 200_000;
    (0..count).filter_map(|_| bsdf.sample(&mut rng)).map(|s| s.weight.total().x).sum::<f64>() / count as f64
}

#[test]
fn a_clear_coat_over_a_white_metal_loses_only_what_its_own_lobe_does() {
    // White furnace of the layering. A white metal with multiple scattering reflects everything
    // (the test above). Under a coat of weight c = factor x Fresnel(N.V), the specification's
    // mix keeps (1 - c) of it and adds c times the coat lobe's albedo E_c (GGX D V, no Fresnel,
    // single scattering: E_c < 1 for a rough coat): the coated albedo is 1 - c (1 - E_c),
    // never above 1, and E_c is a white metal's single-scattering albedo at the coat's roughness.
    let (n, inputs) = (DVec3::Z, white_metal);
    let mut report = String::new();
    for (factor, coat_roughness) in [(1.0, 0.1), (1.0, 0.6), (0.5, 1.0)] {
        for cos_v in [0.2, 0.6, 0.95] {
            let v = DVec3::new((1.0f64 - cos_v * cos_v).sqrt(), 0.0, cos_v);
            let coat = Clearcoat { factor, roughness: coat_roughness, normal: n };
            let c = coat.weight(v);
            let e_coat = albedo(&Bsdf::new(&inputs(coat_roughness, false, Clearcoat::NONE), v), 3);
            let coated = albedo(&Bsdf::new(&inputs(0.5, true, coat), v), 4);
            let expected = 1.0 - c * (1.0 - e_coat);
            report += &format!(
                "factor {factor} roughness {coat_roughness} N.V {cos_v}: c {c:.4}, E_c {e_coat:.4}, albedo {coated:.4} (expected {expected:.4})\n"
            );
            assert!((coated - expected).abs() < 0.01, "{report}");
            assert!(coated < 1.0 + 0.01, "{report}");
        }
    }
    eprintln!("{report}");
}

#[test]
fn a_sheen_reflects_its_albedo_and_over_a_white_metal_gains_nothing() {
    use engine::reference::sheen;
    // Over a base that reflects nothing (black, no specular layer) the BSDF is the sheen's lobe
    // alone: its albedo by the BSDF's own samples is the quadrature table's E.
    for (roughness, cos_v) in [(0.3f64, 0.25f64), (0.6, 0.5), (1.0, 0.9)] {
        let mut inputs = white_metal(0.5, false, Clearcoat::NONE);
        inputs.material = brdf::BrdfMaterial { specular: 0.0, ..brdf::BrdfMaterial::new(DVec3::ZERO, 0.0, 0.5) };
        inputs.sheen = Sheen { color: DVec3::ONE, roughness };
        let v = DVec3::new((1.0 - cos_v * cos_v).sqrt(), 0.0, cos_v);
        let measured = albedo(&Bsdf::new(&inputs, v), 11);
        let expected = sheen::albedo(cos_v, roughness);
        eprintln!("sheen roughness {roughness}, N.V {cos_v}: albedo {measured:.4}, E {expected:.4}");
        assert!((measured - expected).abs() < 0.01 + 0.02 * expected, "{measured} vs {expected}");
    }
    // Over a white metal with multiple scattering (albedo 1), the specification's scaling,
    // min(1 - E(v), 1 - E(l)), can only lose: E(v) + (1 - E(v)) is the most it reflects.
    for (roughness, cos_v) in [(0.3f64, 0.3f64), (0.7, 0.6), (1.0, 0.95)] {
        let mut inputs = white_metal(0.4, true, Clearcoat::NONE);
        inputs.sheen = Sheen { color: DVec3::ONE, roughness };
        let v = DVec3::new((1.0 - cos_v * cos_v).sqrt(), 0.0, cos_v);
        let measured = albedo(&Bsdf::new(&inputs, v), 12);
        eprintln!("white metal under sheen roughness {roughness}, N.V {cos_v}: albedo {measured:.4}");
        assert!(measured <= 1.01 && measured > 0.85, "{measured}");
    }
}

#[test]
fn diffuse_transmission_moves_diffuse_light_to_the_other_side_and_adds_none() {
    // KHR_materials_diffuse_transmission's mix takes the factor's share of the diffuse BRDF and
    // gives it to a Lambertian BTDF of the transmission's colour, each under the same Fresnel
    // weight (the BTDF's at the mirrored light): with the colour the base colour's, the BSDF's
    // albedo over the whole sphere is the opaque material's for every factor, and what goes
    // behind is the factor's share of its diffuse albedo (base x what the Fresnel leaves).
    let base = DVec3::new(0.8, 0.6, 0.4);
    for (roughness, cos_v) in [(0.3f64, 0.3f64), (0.7, 0.8)] {
        let v = DVec3::new((1.0 - cos_v * cos_v).sqrt(), 0.0, cos_v);
        let mut inputs = white_metal(roughness, false, Clearcoat::NONE);
        inputs.material = brdf::BrdfMaterial::new(base, 0.0, roughness);
        let opaque = albedo(&Bsdf::new(&inputs, v), 21);
        for factor in [0.4, 1.0] {
            inputs.diffuse_transmission = DiffuseTransmission { factor, color: base };
            let bsdf = Bsdf::new(&inputs, v);
            let whole = albedo(&bsdf, 23);
            // What leaves behind: the samples below the surface.
            let mut rng = Rng::for_sample(24, 0, 0);
            let count = 200_000;
            let behind = (0..count)
                .filter_map(|_| bsdf.sample(&mut rng))
                .filter(|s| s.l.z < 0.0)
                .map(|s| s.weight.diffuse_transmission.x)
                .sum::<f64>()
                / count as f64;
            eprintln!(
                "roughness {roughness}, N.V {cos_v}, factor {factor}: albedo {whole:.4} (opaque {opaque:.4}), behind {behind:.4}"
            );
            assert!((whole - opaque).abs() < 0.01, "factor {factor}: {whole} vs opaque {opaque}");
            assert!(behind > 0.5 * factor * base.x && behind < factor * base.x + 0.01, "{behind}");
        }
    }
}
