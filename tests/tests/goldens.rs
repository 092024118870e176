//! FLIP itself, then golden images of the built-in content (regressions of the whole frame).

use engine::{Background, Camera, Light, Mesh, OrbitCamera, PbrMaterial, Renderer, Transform, uv_sphere};
use glam::Vec3;
use tests::flip::{self, flip};
use tests::{assert_matches_golden, gpu};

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
