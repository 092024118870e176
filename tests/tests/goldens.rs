//! FLIP itself, then golden images of the built-in content (regressions of the whole frame).

use engine::{Background, Camera, Light, Mesh, OrbitCamera, PbrMaterial, Renderer, Transform, uv_sphere};
use glam::Vec3;
use tests::flip;
use tests::{assert_matches_golden, gpu};

fn flip(reference: &[u8], test: &[u8], w: u32, h: u32) -> Vec<f32> {
    flip::flip(reference, test, w, h).expect("equal sizes")
}

fn flat(w: u32, h: u32, rgb: [u8; 3]) -> Vec<u8> {
    (0..w * h).flat_map(|_| [rgb[0], rgb[1], rgb[2], 255]).collect()
}

#[test]
fn flip_is_zero_for_equal_images_one_for_green_against_blue_and_grows_with_noise() {
    let (w, h) = (48, 40);
    let a = flat(w, h, [120, 80, 200]);
    assert!(flip(&a, &a, w, h).iter().all(|&e| e.abs() < 1e-6));
    // The paper normalises the colour error so that pure green vs pure blue is exactly 1.
    let map = flip(&flat(w, h, [0, 255, 0]), &flat(w, h, [0, 0, 255]), w, h);
    assert!((map[(20 * w + 24) as usize] - 1.0).abs() < 1e-3, "{}", map[(20 * w + 24) as usize]);
    // Small noise gives a small error; larger noise a larger one; black vs white is near 1.
    let noisy = |amp: i32| -> Vec<u8> {
        a.iter()
            .enumerate()
            .map(|(i, &v)| {
                if i % 4 == 3 {
                    v
                } else {
                    (v as i32 + ((i * 7919) % (2 * amp as usize + 1)) as i32 - amp).clamp(0, 255) as u8
                }
            })
            .collect()
    };
    let (small, large) = (flip::mean(&flip(&a, &noisy(2), w, h)), flip::mean(&flip(&a, &noisy(40), w, h)));
    assert!(small < 0.05 && large > 2.0 * small, "small {small}, large {large}");
    let bw = flip::mean(&flip(&flat(w, h, [0; 3]), &flat(w, h, [255; 3]), w, h));
    assert!(bw > 0.9, "black vs white {bw}");
    assert!(flip::flip(&a, &a[4..], w, h).is_none(), "a size mismatch is refused, not a panic");
}

#[test]
fn flip_matches_the_papers_constants_on_uniform_images() {
    // Uniform images have no edges or points, so FLIP is the paper's colour error alone:
    // HyAB distance in Hunt-adjusted CIELAB, raised to qc = 0.7 and mapped so that pc = 0.4 of
    // the green-blue distance gives pt = 0.95 and the green-blue distance gives 1 (Andersson et
    // al. 2020, eq. 3-5). CIELAB of sRGB green and blue and of black and white from the CIE
    // formulas (D65): green (87.737, -86.185, 83.181), blue (32.303, 79.197, -107.864).
    let hunt = |[l, a, b]: [f64; 3]| [l, 0.01 * l * a, 0.01 * l * b];
    let hyab = |p: [f64; 3], q: [f64; 3]| (p[0] - q[0]).abs() + ((p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
    let c_max = hyab(hunt([87.737, -86.185, 83.181]), hunt([32.303, 79.197, -107.864])).powf(0.7);
    let mapped = |d: f64| {
        if d < 0.4 * c_max { d * 0.95 / (0.4 * c_max) } else { 0.95 + (d - 0.4 * c_max) / (c_max - 0.4 * c_max) * 0.05 }
    };
    let (w, h) = (40, 32);
    let centre = (16 * w + 20) as usize;
    // Black against white: L* 0 against 100.
    let bw = flip(&flat(w, h, [0; 3]), &flat(w, h, [255; 3]), w, h)[centre] as f64;
    let expected = mapped(100f64.powf(0.7));
    assert!((bw - expected).abs() < 2e-3, "black vs white {bw}, paper's formula {expected}");
    // Mid grey (sRGB 119, L* 50.0) against black lies below the knee: pt / (pc c_max) x 50^0.7.
    let grey = flip(&flat(w, h, [0; 3]), &flat(w, h, [119; 3]), w, h)[centre] as f64;
    let expected = mapped(50.0f64.powf(0.7));
    assert!((grey - expected).abs() < 5e-3, "black vs grey {grey}, paper's formula {expected}");
}

/// The lab's default picture (as `game render` draws it): a grey dielectric sphere under the sky.
fn sphere_scene(renderer: &mut Renderer, spheres: &[(Vec3, PbrMaterial)]) -> hecs::World {
    let mut world = hecs::World::new();
    let mesh = renderer.add_mesh(&uv_sphere(1.0, 64, 32)).unwrap();
    for &(at, material) in spheres {
        world.spawn((Mesh(mesh), material, Transform::from_translation(at)));
    }
    world.spawn((Light::directional([1.0; 3], 3.0), Transform::looking_along(Vec3::new(-1.0, -1.0, -1.0))));
    world
}

#[test]
fn golden_default_sphere() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 256, 256).unwrap();
    let mut world = sphere_scene(&mut renderer, &[(Vec3::ZERO, PbrMaterial::with_factors([0.8; 3], 0.0, 0.5))]);
    world
        .spawn((Camera::default(), OrbitCamera { theta: 0.0, phi: 90.0, radius: 3.0, target: Vec3::ZERO }.transform()));
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_matches_golden("default-sphere", &image, 0.01, 0.1);
}

#[test]
fn golden_metal_roughness_grid() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 256, 256).unwrap();
    renderer.settings.background = Background::Color([0.05, 0.05, 0.05]);
    renderer.settings.tonemap = engine::Tonemap::AcesFitted;
    let mut spheres = Vec::new();
    for (row, metallic) in [0.0, 0.5, 1.0].into_iter().enumerate() {
        for (col, roughness) in [0.1, 0.5, 0.9].into_iter().enumerate() {
            let at = Vec3::new(col as f32 * 2.2 - 2.2, 2.2 - row as f32 * 2.2, 0.0);
            spheres.push((at, PbrMaterial::with_factors([0.9, 0.6, 0.3], metallic, roughness)));
        }
    }
    let mut world = sphere_scene(&mut renderer, &spheres);
    world
        .spawn((Camera::default(), OrbitCamera { theta: 0.0, phi: 90.0, radius: 9.5, target: Vec3::ZERO }.transform()));
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_matches_golden("metal-roughness-grid", &image, 0.01, 0.1);
}

// ---- the shared models (renders derived from third-party assets: tests/goldens/ATTRIBUTION.md) --

/// The environment every model golden is lit by: `spiaggia_di_mondello_1k.hdr`, baked once per
/// test binary (the maps are shared by every renderer on the one device).
fn beach(renderer: &mut Renderer, assets: &std::path::Path) -> engine::IblMaps {
    static MAPS: std::sync::OnceLock<engine::IblMaps> = std::sync::OnceLock::new();
    MAPS.get_or_init(|| {
        let source = engine::EnvironmentSource::Panorama(assets.join("env/spiaggia_di_mondello_1k.hdr"));
        renderer.load_environment(&source, &engine::IblSettings::default(), None).unwrap();
        renderer.environment().clone()
    })
    .clone()
}

/// A 256² renderer lit by the beach ([`beach`]), ACES: what every golden under it starts from.
fn beach_renderer(gpu: &'static engine::Gpu, assets: &std::path::Path) -> Renderer {
    let mut renderer = Renderer::new(gpu, 256, 256).unwrap();
    let maps = beach(&mut renderer, assets);
    renderer.set_environment(maps);
    renderer.settings.tonemap = engine::Tonemap::AcesFitted;
    renderer
}

/// Renders `model` (a path under the shared assets' `models/`) at 256², framed from its bounds
/// as `game render` frames it, seen from `theta` / `phi` (degrees), under the beach panorama and
/// a sun, ACES, and compares it with its golden. `packed` is how many metallic-roughness
/// textures the renderer packs an occlusion texture into for it (the file's materials name the
/// two apart, read alike; where one texture holds both, nothing is packed).
fn model_golden(name: &str, model: &str, theta: f32, phi: f32, packed: usize) {
    let Some(gpu) = gpu() else { return };
    let Some(assets) = tests::assets_dir() else { return };
    let mut renderer = beach_renderer(gpu, &assets);
    let mut world = hecs::World::new();
    let loaded = engine::load_model(&mut renderer, &mut world, &assets.join("models").join(model)).unwrap();
    let (lo, hi) = loaded.bounds.expect("the model has geometry");
    let (centre, radius) = ((lo + hi) * 0.5, (hi - lo).length() * 0.5);
    let camera = Camera::default();
    let distance = radius / (camera.fov_y * 0.5).sin() * 1.1;
    world.spawn((camera, OrbitCamera { theta, phi, radius: distance, target: centre }.transform()));
    world.spawn((Light::directional([1.0, 0.96, 0.9], 2.0), Transform::looking_along(Vec3::new(-0.5, -1.0, -0.6))));
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(renderer.stats().packed_textures, packed, "{model}: packed textures");
    assert_matches_golden(name, &image, 0.01, 0.1);
}

#[test]
fn golden_damaged_helmet() {
    model_golden("model-damaged-helmet", "DamagedHelmet/glTF/DamagedHelmet.gltf", 0.0, 90.0, 1);
}

#[test]
fn golden_flight_helmet() {
    model_golden("model-flight-helmet", "FlightHelmet/glTF-512px/FlightHelmet.gltf", 30.0, 80.0, 0);
}

// The two AGI test models face -Z (their "Front" label reads from there), so they are seen from
// theta 180.
#[test]
fn golden_normal_tangent_test() {
    model_golden("model-normal-tangent-test", "NormalTangentTest/glTF/NormalTangentTest.gltf", 180.0, 90.0, 0);
}

#[test]
fn golden_texture_settings_test() {
    model_golden("model-texture-settings-test", "TextureSettingsTest/glTF/TextureSettingsTest.gltf", 180.0, 90.0, 0);
}

#[test]
fn golden_water_bottle() {
    model_golden("model-water-bottle", "WaterBottle/glTF/WaterBottle.gltf", 20.0, 85.0, 0);
}

#[test]
fn golden_box_glb() {
    model_golden("model-box-glb", "Box/glTF-Binary/Box.glb", 35.0, 60.0, 0);
}

/// `figure` (scaled into the unit sphere, as the viewer shows it) on the floor, under the beach
/// panorama and a low sun whose shadow falls on the floor and across the figure, ACES, 256².
fn floor_golden(name: &str, figure: engine::FigureSource, assets: &std::path::Path) {
    let Some(gpu) = gpu() else { return };
    let mut renderer = beach_renderer(gpu, assets);
    let mut world = hecs::World::new();
    let mut figures = engine::Figures::new(vec![figure], engine::systems::DEFAULT_FIGURE_BUDGET);
    figures.show_now(&mut world, &mut renderer, 0, None).unwrap();
    engine::systems::spawn_floor(&mut world, &mut renderer).unwrap();
    world.spawn((Light::directional([1.0, 0.96, 0.9], 8.0), Transform::looking_along(Vec3::new(-0.3, -0.6, 0.7))));
    let orbit = OrbitCamera { theta: 25.0, phi: 65.0, radius: 3.4, target: Vec3::new(0.0, -0.2, 0.0) };
    world.spawn((Camera::default(), orbit.transform()));
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_matches_golden(name, &image, 0.01, 0.1);
}

#[test]
fn golden_damaged_helmet_on_the_floor() {
    let Some(assets) = tests::assets_dir() else { return };
    let helmet = engine::FigureSource::File(assets.join("models/DamagedHelmet/glTF/DamagedHelmet.gltf"));
    floor_golden("model-damaged-helmet-floor", helmet, &assets);
}

#[test]
fn golden_sphere_grid_on_the_floor() {
    let Some(assets) = tests::assets_dir() else { return };
    floor_golden("grid-floor", engine::FigureSource::Grid, &assets);
}

/// A built-in extension grid at 256², head-on, under the beach panorama and a sun, ACES.
fn extension_grid_golden(name: &str, figure: engine::FigureSource) {
    let Some(gpu) = gpu() else { return };
    let Some(assets) = tests::assets_dir() else { return };
    let mut renderer = beach_renderer(gpu, &assets);
    renderer.settings.background = Background::Color([0.05, 0.05, 0.05]);
    let mut world = hecs::World::new();
    let mut figures = engine::Figures::new(vec![figure], engine::systems::DEFAULT_FIGURE_BUDGET);
    figures.show_now(&mut world, &mut renderer, 0, None).unwrap();
    world.spawn((Light::directional([1.0, 0.96, 0.9], 3.0), Transform::looking_along(Vec3::new(-0.5, -0.6, -1.0))));
    let camera = Camera::default();
    let orbit = OrbitCamera { theta: 0.0, phi: 90.0, radius: 1.1 / (camera.fov_y * 0.5).sin(), target: Vec3::ZERO };
    world.spawn((camera, orbit.transform()));
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_matches_golden(name, &image, 0.01, 0.1);
}

#[test]
fn golden_clearcoat_grid() {
    extension_grid_golden("clearcoat-grid", engine::FigureSource::ClearcoatGrid);
}

#[test]
fn golden_specular_grid() {
    extension_grid_golden("specular-grid", engine::FigureSource::SpecularGrid);
}

#[test]
fn golden_anisotropy_grid() {
    extension_grid_golden("anisotropy-grid", engine::FigureSource::AnisotropyGrid);
}

#[test]
fn golden_iridescence_grid() {
    extension_grid_golden("iridescence-grid", engine::FigureSource::IridescenceGrid);
}

#[test]
fn golden_sheen_grid() {
    extension_grid_golden("sheen-grid", engine::FigureSource::SheenGrid);
}

#[test]
fn golden_transmission_grid() {
    extension_grid_golden("transmission-grid", engine::FigureSource::TransmissionGrid);
}

#[test]
fn golden_diffuse_transmission_grid() {
    extension_grid_golden("diffuse-transmission-grid", engine::FigureSource::DiffuseTransmissionGrid);
}
