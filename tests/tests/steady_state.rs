//! Steady-state allocations of a frame, counted by a counting global allocator (this binary has
//! one test, so nothing else allocates while it counts): once the scene has been drawn, the
//! engine's own per-frame work (the systems, culling and batching) allocates nothing, and the
//! whole frame (wgpu's command encoding and submission included) allocates as much with 2,000
//! entities as with 20: nothing per entity; playing skinned figures, the systems allocate alike at
//! any count and the frame only as wgpu's command lists double with the draws.

use engine::systems::{propagate_transforms, upload_instances, upload_lights};
use engine::{Camera, Light, Mesh, OrbitCamera, PbrMaterial, Renderer, Transform};
use glam::{Quat, Vec3};
use tests::counting::{Counting, allocations_of};

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Cubes on a k x k grid, every one in view; the returned entities are the cubes.
fn scene(renderer: &mut Renderer, n: u32) -> (hecs::World, Vec<hecs::Entity>) {
    let mut world = hecs::World::new();
    let mesh = renderer.add_mesh(&engine::cube(0.4)).unwrap();
    let material = PbrMaterial::with_factors([0.8, 0.5, 0.3], 0.0, 0.5);
    let k = (n as f32).sqrt().ceil() as u32;
    let half = (k as f32 - 1.0) * 0.5;
    let cubes = (0..n)
        .map(|i| {
            let at = Vec3::new((i % k) as f32 - half, (i / k) as f32 - half, 0.0);
            world.spawn((Mesh(mesh), material, Transform::from_translation(at)))
        })
        .collect();
    let camera = OrbitCamera { theta: 0.0, phi: 90.0, radius: 2.5 * k as f32 + 2.0, target: Vec3::ZERO };
    world.spawn((Camera::default(), camera.transform()));
    world.spawn((Light::directional([1.0; 3], 3.0), Transform::looking_along(Vec3::new(-0.3, -0.5, -1.0))));
    (world, cubes)
}

/// Allocation calls of the systems and of a whole frame, the fewest over `frames` frames (wgpu
/// recycles its own pools at its own pace), with every cube turned each frame when `moving`.
fn allocations(renderer: &mut Renderer, n: u32, moving: bool, frames: usize) -> (usize, usize) {
    let (mut world, cubes) = scene(renderer, n);
    let view = renderer.offscreen_view();
    let gpu = renderer.gpu().clone();
    let turn = |world: &mut hecs::World, i: usize| {
        for &cube in cubes.iter().filter(|_| moving) {
            world.get::<&mut Transform>(cube).unwrap().rotation = Quat::from_rotation_y(i as f32 * 0.1);
        }
    };
    let frame = |world: &mut hecs::World, renderer: &mut Renderer| {
        let output = engine::FrameOutput { view: &view, format: engine::OFFSCREEN_FORMAT, ui: None };
        engine::run_frame(world, renderer, output).unwrap();
        gpu.device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    };
    for i in 0..5 {
        turn(&mut world, i);
        frame(&mut world, renderer);
    }
    let (mut systems, mut whole) = (usize::MAX, usize::MAX);
    for i in 5..5 + frames {
        turn(&mut world, i);
        let ((), count) = allocations_of(|| {
            propagate_transforms(&mut world);
            upload_instances(&mut world, renderer).unwrap();
            upload_lights(&mut world, renderer);
        });
        systems = systems.min(count);
        let ((), count) = allocations_of(|| frame(&mut world, renderer));
        whole = whole.min(count);
    }
    (systems, whole)
}

/// Allocation calls of the systems and of a whole frame with `n` tentacles (skinned and
/// morphed) playing their clip, the fewest over `frames` frames.
fn skinned_allocations(renderer: &mut Renderer, n: u32, frames: usize) -> (usize, usize) {
    let mut world = hecs::World::new();
    let prefab = engine::systems::figures::tentacle_prefab(renderer).unwrap();
    for i in 0..n {
        let spawned = prefab.spawn(&mut world, Transform::from_translation(Vec3::new(i as f32, 0.0, 0.0)));
        world.get::<&mut engine::AnimationPlayer>(spawned.root).unwrap().time = i as f32 * 0.3;
    }
    let camera = OrbitCamera {
        theta: 0.0,
        phi: 80.0,
        radius: 2.0 * n as f32 + 4.0,
        target: Vec3::new(n as f32 * 0.5, 1.0, 0.0),
    };
    world.spawn((Camera::default(), camera.transform()));
    world.spawn((Light::directional([1.0; 3], 3.0), Transform::looking_along(Vec3::new(-0.3, -0.5, -1.0))));
    let view = renderer.offscreen_view();
    let gpu = renderer.gpu().clone();
    let frame = |world: &mut hecs::World, renderer: &mut Renderer| {
        let output = engine::FrameOutput { view: &view, format: engine::OFFSCREEN_FORMAT, ui: None };
        engine::render::graph::render_frame(world, renderer, output).unwrap();
        gpu.device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    };
    for _ in 0..5 {
        engine::advance_animations(&mut world, 1.0 / 60.0);
        engine::systems::update_scene(&mut world, renderer).unwrap();
        frame(&mut world, renderer);
    }
    let (mut systems, mut whole) = (usize::MAX, usize::MAX);
    for _ in 0..frames {
        let ((), count) = allocations_of(|| {
            engine::advance_animations(&mut world, 1.0 / 60.0);
            engine::systems::update_scene(&mut world, renderer).unwrap();
        });
        systems = systems.min(count);
        let ((), count) = allocations_of(|| frame(&mut world, renderer));
        whole = whole.min(count);
    }
    prefab.free(renderer);
    (systems, whole)
}

#[test]
fn a_steady_frame_allocates_nothing_per_entity() {
    let Some(gpu) = tests::gpu() else { return };
    let mut renderer = Renderer::new(gpu, 64, 64).unwrap();
    for moving in [false, true] {
        let (systems_small, whole_small) = allocations(&mut renderer, 20, moving, 10);
        let (systems_large, whole_large) = allocations(&mut renderer, 2000, moving, 10);
        eprintln!(
            "moving {moving}: systems {systems_small} / {systems_large}, frame {whole_small} / {whole_large} allocations (20 / 2000 cubes)"
        );
        if !moving {
            assert_eq!((systems_small, systems_large), (0, 0), "static systems allocate nothing");
        }
        assert!(
            systems_large <= systems_small,
            "systems: {systems_large} allocations at 2000 vs {systems_small} at 20"
        );
        assert!(whole_large <= whole_small, "frame: {whole_large} allocations at 2000 vs {whole_small} at 20");
    }
    // Skinned and morphed figures playing: posing, its upload and the deform pass are no
    // exception.
    // Each tentacle is a draw of its own (its posed copy), and wgpu's command lists grow by
    // doubling as draws are recorded: a frame may allocate a few times more per doubling of the
    // figures (per pass: the scene and each shadow cascade), never once per figure.
    let counts: Vec<(usize, usize)> = [4, 16, 64].iter().map(|&n| skinned_allocations(&mut renderer, n, 10)).collect();
    eprintln!("playing tentacles: (systems, frame) allocations at 4 / 16 / 64: {counts:?}");
    for &(systems, _) in &counts {
        assert_eq!(systems, counts[0].0, "skinned systems allocate alike at every count: {counts:?}");
    }
    // Linear growth would make the second quadrupling add four times what the first did.
    let first = counts[1].1.saturating_sub(counts[0].1);
    let second = counts[2].1.saturating_sub(counts[1].1);
    assert!(second <= first + 4, "each quadrupling of the figures adds about as many allocations: {counts:?}");
    assert!(first + second < 48, "60 more figures cost {} allocations: {counts:?}", first + second);
}
