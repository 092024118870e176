//! GPU faults on the software driver, headless: a lost device replaced and the scene restored
//! from the renderer's CPU copies, wgpu errors made outside any scope reported instead of
//! panicking, and a storm of render sizes from 1x1 to the device's largest. (The window's side,
//! minimising and surface loss, is `tests/tests/window.rs`.)
//!
//! Each test makes its own device: destroying one must not take the other tests' with it.

use engine::render::targets::{TARGET_BUDGET_BYTES, target_bytes};
use engine::{
    Camera, EngineError, EnvironmentSource, Gpu, Light, Mesh, OrbitCamera, PbrMaterial, ProceduralSky, Renderer,
    TextureData, TextureSlot, Transform, uv_sphere,
};
use glam::Vec3;
use tests::{samples, scratch_dir};

/// A device of its own, or `None` (skipped locally, a failure under `CI`) without an adapter.
fn own_gpu() -> Option<Gpu> {
    // The shared device proves an adapter exists, or reports the skip or the CI failure.
    tests::gpu()?;
    Some(Gpu::headless().expect("a second device on the same adapter"))
}

/// A checkerboard, so that a texture restored wrongly (another handle's, or a default) shows.
fn checker(size: u32) -> TextureData {
    let mut rgba = Vec::with_capacity((size * size * 4) as usize);
    for y in 0..size {
        for x in 0..size {
            let on = ((x / 8) + (y / 8)) % 2 == 0;
            rgba.extend(if on { [230, 40, 30, 255] } else { [20, 60, 220, 255] });
        }
    }
    TextureData::new(size, size, rgba, true)
}

/// A textured sphere, a glTF model with its own texture beside it, a light, a camera and a baked
/// sky: every kind of resource the renderer keeps.
fn scene(renderer: &mut Renderer) -> hecs::World {
    let mut world = hecs::World::new();
    let sphere = renderer.add_mesh(&uv_sphere(1.0, 48, 24)).unwrap();
    let texture = renderer.add_texture(&checker(64)).unwrap();
    let material = PbrMaterial {
        base_color_texture: TextureSlot { texture: Some(texture), ..Default::default() },
        ..PbrMaterial::with_factors([1.0; 3], 0.2, 0.4)
    };
    world.spawn((Mesh(sphere), material, Transform::IDENTITY));
    // One file per scene: the tests run in parallel.
    static SCENES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = SCENES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let path = scratch_dir("faults-model").join(format!("triangle-{n}.gltf"));
    std::fs::write(&path, serde_json::to_vec(&samples::valid()).unwrap()).unwrap();
    let model = engine::load_model(renderer, &mut world, &path).expect("the sample model loads");
    if let Ok(mut t) = world.get::<&mut Transform>(model.root) {
        *t = Transform { translation: Vec3::new(-0.6, -0.4, 1.1), ..Transform::IDENTITY };
    }
    world.spawn((Light::directional([1.0, 0.95, 0.9], 3.0), Transform::looking_along(Vec3::new(-1.0, -0.7, -0.6))));
    let orbit = OrbitCamera { theta: 15.0, phi: 75.0, radius: 3.5, target: Vec3::ZERO };
    world.spawn((Camera::default(), orbit.transform()));
    renderer
        .load_environment(&EnvironmentSource::Sky(ProceduralSky::default()), &samples::small_bake_settings(), None)
        .expect("the sky bakes");
    world
}

#[test]
fn a_lost_device_is_replaced_and_the_scene_drawn_as_before() {
    let Some(gpu) = own_gpu() else { return };
    let mut renderer = Renderer::new(&gpu, 96, 64).unwrap();
    renderer.settings.exposure_ev = 0.5;
    let mut world = scene(&mut renderer);
    let before = engine::render_image(&mut world, &mut renderer).unwrap();
    let stats = renderer.stats();
    assert!(stats.cpu_copy_bytes > 0, "the renderer keeps CPU copies: {stats:?}");

    gpu.device.destroy();
    match engine::render_image(&mut world, &mut renderer) {
        Err(EngineError::DeviceLost(message)) => eprintln!("after destroy: the GPU device was lost: {message}"),
        other => panic!("a frame on a destroyed device must report the loss, got {:?}", other.map(|_| ())),
    }
    // Still lost, however often it is asked: nothing panics.
    assert!(matches!(renderer.add_mesh(&uv_sphere(1.0, 8, 4)), Err(EngineError::DeviceLost(_))));

    let new_gpu = engine::recover_headless(&mut renderer).expect("a new device and the scene restored onto it");
    let after = engine::render_image(&mut world, &mut renderer).unwrap();
    let restored = renderer.stats();
    assert_eq!(
        (restored.meshes, restored.textures, restored.materials, restored.recoveries),
        (stats.meshes, stats.textures, stats.materials, 1),
        "the same resources, once recovered"
    );
    assert_eq!(restored.cpu_copy_bytes, stats.cpu_copy_bytes);
    assert_eq!(renderer.settings.exposure_ev, 0.5, "settings survive");
    assert_eq!(renderer.size(), (96, 64));
    // Same device type, same shaders, same data: the same picture, texel for texel.
    let differing = before.ldr.iter().zip(&after.ldr).filter(|(a, b)| a != b).count();
    assert_eq!(differing, 0, "{differing} of {} bytes differ after recovery", before.ldr.len());
    let background = |image: &engine::RenderedImage| image.hdr_pixel(1, 1);
    assert!(background(&after)[2] > 0.0, "the sky is restored, not black: {:?}", background(&after));
    drop(new_gpu);
}

#[test]
fn wgpu_errors_outside_any_scope_are_reported_and_the_renderer_goes_on() {
    let Some(gpu) = own_gpu() else { return };
    let mut renderer = Renderer::new(&gpu, 32, 32).unwrap();
    let mut world = scene(&mut renderer);
    let good = engine::render_image(&mut world, &mut renderer).unwrap();

    // Invalid on every device: MAP_READ may only be combined with COPY_DST. Made straight on the
    // device, outside the engine's error scopes, as an embedding app might.
    let _bad = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("faults::invalid"),
        size: 16,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::VERTEX,
        mapped_at_creation: false,
    });
    let error = gpu.take_uncaptured("checking").expect_err("the handler kept the error");
    let text = error.to_string();
    assert!(text.starts_with("GPU error while checking:") && text.contains("faults::invalid"), "{text}");
    assert!(gpu.take_uncaptured("checking again").is_ok(), "an error is reported once");

    // The next engine call after another such error returns it, and the one after renders.
    let _bad = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("faults::invalid-again"),
        size: 16,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::VERTEX,
        mapped_at_creation: false,
    });
    let builds = renderer.stats().draw_builds;
    let error = engine::render_image(&mut world, &mut renderer).map(|_| ()).expect_err("reported by the next call");
    assert!(matches!(error, EngineError::Gpu { .. }), "{error}");
    assert_eq!(renderer.stats().draw_builds, builds, "a still scene reuses its draws");
    let again = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(again.ldr, good.ldr, "the renderer is unharmed");
    // The failed frame's commands may not have run (the instance gather among them): the frame
    // after it builds the draws again, and the one after that reuses them.
    assert_eq!(renderer.stats().draw_builds, builds + 1, "draws built again after a failed frame");
    engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(renderer.stats().draw_builds, builds + 1);
}

#[test]
fn a_storm_of_render_sizes_from_1x1_to_the_device_maximum_passes() {
    let Some(gpu) = own_gpu() else { return };
    let max = gpu.max_texture_size();
    let mut renderer = Renderer::new(&gpu, 64, 48).unwrap();
    let mut world = scene(&mut renderer);

    // 300 sizes: the corners of the range, thin strips at the device's largest side, then
    // pseudo-random sizes (fixed seed) up to 1024 a side.
    let mut sizes = vec![(1, 1), (max, 1), (1, max), (2, 2), (1, 3), (max, 2), (3, max), (max, max), (max - 1, max)];
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = |n: u32| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        1 + (state % n as u64) as u32
    };
    while sizes.len() < 300 {
        sizes.push((next(1024), next(1024)));
    }
    let mut refused = 0;
    for (i, &(w, h)) in sizes.iter().enumerate() {
        let old = renderer.size();
        match renderer.resize(w, h) {
            Ok(()) => assert_eq!(renderer.size(), (w, h)),
            Err(e @ EngineError::TargetsTooLarge { .. }) => {
                assert!(target_bytes(w, h, renderer.msaa_samples()) > TARGET_BUDGET_BYTES, "{w}x{h}: {e}");
                assert_eq!(renderer.size(), old, "a refused size keeps the old targets");
                refused += 1;
                if refused == 1 {
                    eprintln!("{e}");
                }
            }
            Err(e) => panic!("resize to {w}x{h}: {e}"),
        }
        // Draw at every tenth size (and at each thin strip) so the targets are used, not only made.
        let (rw, rh) = renderer.size();
        if i % 10 == 0 || (rw as u64 * rh as u64) < 4 * max as u64 {
            engine::render_image(&mut world, &mut renderer).unwrap_or_else(|e| panic!("frame at {rw}x{rh}: {e}"));
        }
    }
    let over = sizes.iter().filter(|&&(w, h)| target_bytes(w, h, renderer.msaa_samples()) > TARGET_BUDGET_BYTES);
    assert_eq!(refused, over.count(), "exactly the sizes over the target budget are refused");
    if renderer.msaa_samples() == 4 && max >= 16384 {
        assert_eq!(refused, 2, "{max}x{max} and {}x{max} are over the budget at MSAA 4x", max - 1);
    }

    // After the storm the renderer draws exactly what a fresh one draws at the same size.
    renderer.resize(80, 60).unwrap();
    let stormed = engine::render_image(&mut world, &mut renderer).unwrap();
    let mut fresh = Renderer::new(&gpu, 80, 60).unwrap();
    let mut fresh_world = scene(&mut fresh);
    let expected = engine::render_image(&mut fresh_world, &mut fresh).unwrap();
    assert_eq!(stormed.ldr, expected.ldr);
}
