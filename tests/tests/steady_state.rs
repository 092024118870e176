//! Steady-state allocations of a frame, counted by a counting global allocator (this binary has
//! one test, so nothing else allocates while it counts): once the scene has been drawn, the
//! engine's own per-frame work (the systems, culling and batching) allocates nothing, and the
//! whole frame (wgpu's command encoding and submission included) allocates as much with 2,000
//! entities as with 20: nothing per entity.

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
}
