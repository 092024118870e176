//! Instancing and culling on the real render path: one draw per batch of entities sharing a
//! mesh, a material and a pipeline variant, whatever their number; none for culled entities;
//! transforms written only where they changed; each instance drawn with its own matrices.

use engine::{Camera, Light, Mesh, OrbitCamera, PbrMaterial, Renderer, Transform, uv_sphere};
use glam::{Quat, Vec3};
use tests::gpu;

const SIZE: u32 = 96;

/// A world with a camera looking at the origin from +Z and one sun.
fn world_with_camera(radius: f32) -> hecs::World {
    let mut world = hecs::World::new();
    let camera = OrbitCamera { theta: 0.0, phi: 90.0, radius, target: Vec3::ZERO };
    world.spawn((Camera::default(), camera.transform()));
    world.spawn((Light::directional([1.0; 3], 3.0), Transform::looking_along(Vec3::new(-0.3, -0.5, -1.0))));
    world
}

/// `n` cube positions on a square grid in the z = 0 plane, spacing 1.
fn grid(n: u32) -> Vec<Vec3> {
    let k = (n as f32).sqrt().ceil() as u32;
    let half = (k as f32 - 1.0) * 0.5;
    (0..n).map(|i| Vec3::new((i % k) as f32 - half, (i / k) as f32 - half, 0.0)).collect()
}

/// A `SIZE`-square renderer over black, and a cube of half-size `half` to draw: what the tests
/// of where instances land render with.
fn cube_renderer(gpu: &engine::Gpu, half: f32) -> (Renderer, engine::MeshHandle) {
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    renderer.settings.background = engine::Background::Color([0.0; 3]);
    let mesh = renderer.add_mesh(&engine::cube(half)).unwrap();
    (renderer, mesh)
}

/// The light grey dielectric those cubes are drawn in.
fn grey() -> PbrMaterial {
    PbrMaterial::with_factors([0.9, 0.9, 0.9], 0.0, 0.6)
}

#[test]
fn the_draw_count_does_not_grow_with_the_entity_count() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    let mesh = renderer.add_mesh(&engine::cube(0.4)).unwrap();
    let material = PbrMaterial::with_factors([0.8, 0.5, 0.3], 0.0, 0.5);
    for n in [1, 10, 400, 2500] {
        let mut world = world_with_camera(2.0 * (n as f32).sqrt() + 2.0);
        for at in grid(n) {
            world.spawn((Mesh(mesh), material, Transform::from_translation(at)));
        }
        engine::render_image(&mut world, &mut renderer).unwrap();
        let stats = renderer.stats();
        assert_eq!((stats.draws, stats.drawn, stats.culled), (1, n, 0), "{n} cubes in view");
        assert_eq!(stats.materials, 1, "{n} equal materials share one slot");

        // The camera turned away: every cube is culled and nothing is drawn.
        let turned = OrbitCamera { theta: 180.0, phi: 90.0, radius: 0.5, target: Vec3::new(0.0, 0.0, 1000.0) };
        let camera = world.query::<(hecs::Entity, &Camera)>().iter().map(|(e, _)| e).next().unwrap();
        *world.get::<&mut Transform>(camera).unwrap() = turned.transform();
        engine::render_image(&mut world, &mut renderer).unwrap();
        let stats = renderer.stats();
        assert_eq!((stats.draws, stats.drawn, stats.culled), (0, 0, n), "{n} cubes behind the camera");
    }
    // A second material, a mirrored transform and a blended material each need a batch of
    // their own; blended entities are drawn one by one (back to front), not instanced.
    let mut world = world_with_camera(6.0);
    for at in grid(16) {
        world.spawn((Mesh(mesh), material, Transform::from_translation(at)));
    }
    let other = PbrMaterial::with_factors([0.2, 0.5, 0.9], 1.0, 0.3);
    world.spawn((Mesh(mesh), other, Transform::from_translation(Vec3::new(0.0, 0.0, 1.0))));
    let mirrored = Transform { scale: Vec3::new(-1.0, 1.0, 1.0), ..Transform::from_translation(Vec3::Y) };
    world.spawn((Mesh(mesh), material, mirrored));
    let glass = PbrMaterial { alpha_mode: engine::AlphaMode::Blend, ..material };
    for x in [-1.0, 1.0] {
        world.spawn((Mesh(mesh), glass, Transform::from_translation(Vec3::new(x, 0.0, 1.5))));
    }
    engine::render_image(&mut world, &mut renderer).unwrap();
    let stats = renderer.stats();
    assert_eq!((stats.draws, stats.drawn, stats.materials), (5, 20, 3));
}

#[test]
fn entities_outside_the_view_are_culled_and_issue_no_draw() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 64, 64).unwrap();
    // Shadows off: an entity out of view may cast a shadow into it (and its bounds widen the
    // shadow maps' depth range), which is not what this test measures.
    renderer.settings.shadows.enabled = false;
    let mut world = world_with_camera(4.0);
    let mesh = renderer.add_mesh(&uv_sphere(1.0, 24, 12)).unwrap();
    let material = PbrMaterial::with_factors([0.8; 3], 0.0, 0.5);
    world.spawn((Mesh(mesh), material, Transform::IDENTITY));
    let alone = engine::render_image(&mut world, &mut renderer).unwrap();
    let counts = |r: &Renderer| (r.stats().draws, r.stats().drawn, r.stats().culled);
    assert_eq!(counts(&renderer), (1, 1, 0));
    // Behind the camera, far to the left, and far above: culled. A sphere whose centre is out of
    // view but whose edge reaches in: drawn (in the same draw as the first: same mesh, material).
    for at in [Vec3::new(0.0, 0.0, 10.0), Vec3::new(-30.0, 0.0, 0.0), Vec3::new(0.0, 40.0, -5.0)] {
        world.spawn((Mesh(mesh), material, Transform::from_translation(at)));
    }
    let edge = world.spawn((Mesh(mesh), material, Transform::from_translation(Vec3::new(2.4, 0.0, 0.0))));
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(counts(&renderer), (1, 2, 3));
    world.despawn(edge).unwrap();
    let culled_only = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(counts(&renderer), (1, 1, 3));
    assert_eq!(culled_only.hdr, alone.hdr, "culled entities change nothing");
    assert_ne!(image.hdr, alone.hdr, "the sphere at the edge shows");
    // A scaled-up sphere far off axis still reaches into the view: its bounds scale with it.
    world.spawn((
        Mesh(mesh),
        material,
        Transform { scale: Vec3::splat(20.0), ..Transform::from_translation(Vec3::new(-21.5, 0.0, 0.0)) },
    ));
    engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(counts(&renderer), (1, 2, 3));
}

#[test]
fn transforms_are_written_only_where_they_changed_and_each_instance_keeps_its_own() {
    let Some(gpu) = gpu() else { return };
    let (mut renderer, mesh) = cube_renderer(gpu, 0.5);
    let material = grey();
    let positions = grid(9);
    let spawn_all = |world: &mut hecs::World, order: &[usize]| -> Vec<hecs::Entity> {
        order.iter().map(|&i| world.spawn((Mesh(mesh), material, Transform::from_translation(positions[i])))).collect()
    };

    let mut world = world_with_camera(5.0);
    let cubes = spawn_all(&mut world, &(0..9).collect::<Vec<_>>());
    let first = engine::render_image(&mut world, &mut renderer).unwrap();
    let written = renderer.stats().transform_writes;
    engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(renderer.stats().transform_writes, written, "a static frame writes no transform");
    world.get::<&mut Transform>(cubes[4]).unwrap().rotation = Quat::from_rotation_y(0.5);
    let turned = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(renderer.stats().transform_writes, written + 1, "one moved entity, one slot written");
    assert_ne!(turned.hdr, first.hdr, "the turned cube shows turned");
    world.get::<&mut Transform>(cubes[4]).unwrap().rotation = Quat::IDENTITY;
    assert_eq!(engine::render_image(&mut world, &mut renderer).unwrap().hdr, first.hdr);

    // Every cube lands where its own transform puts it: the pixel at each cube's centre is lit,
    // the pixel between two cubes is the background.
    let background = vec![0.0; 3];
    let pixel = |image: &engine::RenderedImage, p: Vec3| pixel_at(image, 5.0, p);
    for &p in &positions {
        assert_ne!(pixel(&first, p + Vec3::Z * 0.25), background, "a cube at {p}");
        assert_eq!(pixel(&first, p + Vec3::new(0.5, 0.5, 0.0)), background, "a gap beside {p}");
    }

    // The same cubes spawned in another order, after other entities came and went (so the
    // slots and the visible list are in another order): the same image.
    let mut shuffled = world_with_camera(5.0);
    let filler = spawn_all(&mut shuffled, &[0, 1, 2]);
    engine::render_image(&mut shuffled, &mut renderer).unwrap();
    spawn_all(&mut shuffled, &[8, 3, 6, 1, 7, 0, 5, 2, 4]);
    for e in filler {
        shuffled.despawn(e).unwrap();
    }
    assert_eq!(engine::render_image(&mut shuffled, &mut renderer).unwrap().hdr, first.hdr);
    assert_eq!(renderer.stats().instances, 9);
}

/// The pixel of `image` (`SIZE` square, camera of [`world_with_camera`] at `radius`) where the
/// world point `p` lands.
fn pixel_at(image: &engine::RenderedImage, radius: f32, p: Vec3) -> Vec<f32> {
    let camera = OrbitCamera { theta: 0.0, phi: 90.0, radius, target: Vec3::ZERO };
    let clip = Camera::default().projection(1.0) * camera.transform().matrix().inverse() * p.extend(1.0);
    let ndc = clip.truncate() / clip.w;
    let (x, y) = (((ndc.x * 0.5 + 0.5) * SIZE as f32) as usize, ((0.5 - ndc.y * 0.5) * SIZE as f32) as usize);
    image.hdr[(y * SIZE as usize + x) * 4..][..3].to_vec()
}

#[test]
fn every_instance_keeps_its_matrices_when_the_instance_buffers_grow() {
    // The draws read the visible instances' matrices from a buffer a compute pass gathers them
    // into; it and the buffers it reads from are replaced by larger ones as entities come (64
    // slots at first). After each growth every cube must still be drawn where its own
    // transform puts it, in a frame that grew the buffers and in the static frame after it.
    let Some(gpu) = gpu() else { return };
    let (mut renderer, mesh) = cube_renderer(gpu, 0.3);
    let material = grey();
    let radius = 22.0;
    let mut world = world_with_camera(radius);
    let positions = grid(300);
    let background = vec![0.0; 3];
    let mut spawned = 0;
    for n in [50, 100, 300] {
        for &p in &positions[spawned..n] {
            world.spawn((Mesh(mesh), material, Transform::from_translation(p)));
        }
        spawned = n;
        for frame in ["the growing frame", "a static frame"] {
            let image = engine::render_image(&mut world, &mut renderer).unwrap();
            assert_eq!(renderer.stats().drawn, n as u32);
            for &p in &positions[..n] {
                assert_ne!(pixel_at(&image, radius, p + Vec3::Z * 0.15), background, "{frame} of {n}: a cube at {p}");
            }
            for &p in &positions[n..] {
                assert_eq!(pixel_at(&image, radius, p + Vec3::Z * 0.15), background, "{frame} of {n}: no cube at {p}");
            }
        }
    }
}

#[test]
fn matrices_written_ahead_of_a_full_sync_still_reach_the_gpu() {
    // The frame's first pass writes moved entities' matrices on two threads, each owning half of
    // the slots, and hands over to the full sync where anything else changed. A frame that moves
    // some entities and also changes a material, mirrors one, spawns or despawns must show the
    // same image as a renderer that sees the world for the first time.
    let Some(gpu) = gpu() else { return };
    let (mut renderer, mesh) = cube_renderer(gpu, 0.5);
    let material = grey();
    let positions = grid(9);
    let mut world = world_with_camera(5.0);
    let cubes: Vec<_> =
        positions.iter().map(|&p| world.spawn((Mesh(mesh), material, Transform::from_translation(p)))).collect();
    engine::render_image(&mut world, &mut renderer).unwrap();
    let fresh = |world: &mut hecs::World| {
        let (mut renderer, again) = cube_renderer(gpu, 0.5);
        assert_eq!(again, mesh, "the same handle in a new renderer");
        engine::render_image(world, &mut renderer).unwrap().hdr
    };
    let nudge = |world: &mut hecs::World, e: hecs::Entity| {
        world.get::<&mut Transform>(e).unwrap().translation += Vec3::new(0.1, 0.15, 0.0);
    };
    // A move in the first half of the slots, a material change in the second.
    nudge(&mut world, cubes[0]);
    *world.get::<&mut PbrMaterial>(cubes[8]).unwrap() = PbrMaterial::with_factors([0.9, 0.2, 0.1], 1.0, 0.3);
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(image.hdr, fresh(&mut world), "a move and a material change");
    assert_eq!(renderer.uploaded_material(cubes[8]).map(|m| m.metallic), Some(1.0));
    // A move in the second half, a mirroring scale in the first (another batch).
    nudge(&mut world, cubes[7]);
    world.get::<&mut Transform>(cubes[1]).unwrap().scale = Vec3::new(-1.0, 1.0, 1.0);
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(image.hdr, fresh(&mut world), "a move and a mirroring");
    assert_eq!(renderer.stats().draws, 3, "mirrored, plain and the other material: three batches");
    // Moves with a spawn and a despawn.
    nudge(&mut world, cubes[2]);
    nudge(&mut world, cubes[6]);
    world.despawn(cubes[3]).unwrap();
    world.spawn((Mesh(mesh), material, Transform::from_translation(Vec3::new(0.0, 0.0, 1.0))));
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(image.hdr, fresh(&mut world), "moves, a despawn and a spawn");
    // Only moves: written by the first pass alone, each moved slot once.
    let written = renderer.stats().transform_writes;
    for &e in &cubes[4..] {
        nudge(&mut world, e);
    }
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(image.hdr, fresh(&mut world), "only moves");
    assert!(renderer.stats().transform_writes > written, "the moved slots were written");
    assert_eq!(renderer.stats().instances, 9);
}

#[test]
fn only_masked_materials_get_the_pipeline_that_discards() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 32, 32).unwrap();
    renderer.settings.tonemap = engine::Tonemap::None;
    renderer.settings.background = engine::Background::Color([0.0; 3]);
    // A quad with a 2x1 texture: opaque red | transparent green, read nearest.
    let mesh = renderer.add_mesh(&tests::quad()).unwrap();
    let texture =
        renderer.add_texture(&engine::TextureData::new(2, 1, vec![255, 0, 0, 255, 0, 255, 0, 0], true)).unwrap();
    let slot = engine::TextureSlot { texture: Some(texture), sampler: tests::NEAREST, ..Default::default() };
    let opaque = PbrMaterial { unlit: true, base_color_texture: slot, ..PbrMaterial::default() };
    let mut world = hecs::World::new();
    let quad = world.spawn((Mesh(mesh), opaque, Transform::IDENTITY));
    world.spawn((
        Camera { fov_y: 60f32.to_radians(), ..Camera::default() },
        OrbitCamera { theta: 0.0, phi: 90.0, radius: 1.5, target: Vec3::ZERO }.transform(),
    ));
    let rgb = |image: &engine::RenderedImage, x| {
        let p = image.hdr_pixel(x, 16);
        [p[0], p[1], p[2]]
    };
    // Opaque: alpha is ignored, both texels show.
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!((rgb(&image, 8), rgb(&image, 24)), ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]));
    let pipelines = renderer.stats().pbr_pipelines;
    // Masked at 0.5: the transparent texel is discarded (the background shows), in a variant of
    // its own; opaque materials keep the variant without the discard.
    world.get::<&mut PbrMaterial>(quad).unwrap().alpha_mode = engine::AlphaMode::Mask { cutoff: 0.5 };
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!((rgb(&image, 8), rgb(&image, 24)), ([1.0, 0.0, 0.0], [0.0, 0.0, 0.0]));
    assert_eq!(renderer.stats().pbr_pipelines, pipelines + 1);
}

#[test]
fn an_entity_spawned_into_a_reused_id_replaces_the_despawned_one() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 32, 32).unwrap();
    let mesh = renderer.add_mesh(&engine::cube(0.5)).unwrap();
    let material = PbrMaterial::with_factors([0.5; 3], 0.0, 0.5);
    let mut world = world_with_camera(4.0);
    let keep = world.spawn((Mesh(mesh), material, Transform::from_translation(Vec3::X)));
    let old = world.spawn((Mesh(mesh), material, Transform::IDENTITY));
    engine::render_image(&mut world, &mut renderer).unwrap();
    world.despawn(old).unwrap();
    let new = world.spawn((Mesh(mesh), PbrMaterial::with_factors([0.9; 3], 1.0, 0.2), Transform::IDENTITY));
    assert_eq!(new.id(), old.id(), "hecs reuses the freed id (what this test is about)");
    for _ in 0..3 {
        engine::render_image(&mut world, &mut renderer).unwrap();
        let stats = renderer.stats();
        assert_eq!((stats.instances, stats.drawn, stats.materials), (2, 2, 2));
        assert_eq!(renderer.uploaded_material(new).map(|m| m.metallic), Some(1.0));
        assert_eq!(renderer.uploaded_material(keep).map(|m| m.metallic), Some(0.0));
        assert_eq!(renderer.uploaded_material(old), None);
    }
}

/// The largest difference between two renders' linear values.
fn max_difference(a: &engine::RenderedImage, b: &engine::RenderedImage) -> f32 {
    a.hdr.iter().zip(&b.hdr).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max)
}

/// A 48x48 renderer with linear output (no tone curve) over black, and a sphere of radius 0.8
/// to draw: what the shader-variant tests compare images of.
fn sphere_renderer(gpu: &engine::Gpu) -> (Renderer, engine::MeshHandle) {
    let mut renderer = Renderer::new(gpu, 48, 48).unwrap();
    renderer.settings.tonemap = engine::Tonemap::None;
    renderer.settings.background = engine::Background::Color([0.0; 3]);
    let mesh = renderer.add_mesh(&uv_sphere(0.8, 24, 12)).unwrap();
    (renderer, mesh)
}

#[test]
fn shader_variants_leave_out_only_what_gives_nothing() {
    let Some(gpu) = gpu() else { return };
    let (mut renderer, mesh) = sphere_renderer(gpu);
    let mut world = world_with_camera(2.5);
    let plain = PbrMaterial { emissive: [0.2, 0.1, 0.0], ..PbrMaterial::with_factors([0.8, 0.5, 0.3], 0.3, 0.4) };
    let sphere = world.spawn((Mesh(mesh), plain, Transform::IDENTITY));
    let without = engine::render_image(&mut world, &mut renderer).unwrap();
    let pipelines = renderer.stats().pbr_pipelines;

    // The same material with a texture in four slots holding the value an empty slot reads
    // (white): a variant that samples them, and the same image.
    let mut texture = |rgba: [u8; 4], srgb| {
        let slot = engine::TextureData::new(1, 1, rgba.to_vec(), srgb);
        engine::TextureSlot { texture: Some(renderer.add_texture(&slot).unwrap()), ..Default::default() }
    };
    let textured = PbrMaterial {
        base_color_texture: texture([255; 4], true),
        metallic_roughness_texture: texture([255; 4], false),
        occlusion_texture: texture([255; 4], false),
        emissive_texture: texture([255; 4], true),
        ..plain
    };
    let tilted_normals = texture([255, 128, 255, 255], false);
    *world.get::<&mut PbrMaterial>(sphere).unwrap() = textured;
    let with = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(renderer.stats().pbr_pipelines, pipelines + 1, "a variant that samples the four textures");
    let difference = max_difference(&without, &with);
    assert!(difference < 1e-3, "untextured and neutral-textured renders differ by {difference}");
    assert!(without.hdr.iter().any(|&v| v > 0.1), "the sphere is lit");
    // A normal map (no 8-bit texel is exactly flat, so it is not compared with none): its
    // variant bends the normals. Tilted 45° about the tangent, the shading moves.
    let bent = PbrMaterial { normal_texture: tilted_normals, ..textured };
    *world.get::<&mut PbrMaterial>(sphere).unwrap() = bent;
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(renderer.stats().pbr_pipelines, pipelines + 2, "a variant that samples all five");
    let difference = max_difference(&with, &image);
    assert!(difference > 0.1, "the normal map changes the shading by only {difference}");

    // No environment yet: the maps are black and the variant without environment lookups draws.
    // A baked black environment (its BRDF LUT is real) uses the full variant: the same image, in
    // every mode whose value does not depend on the LUT.
    *world.get::<&mut PbrMaterial>(sphere).unwrap() = plain;
    assert!(!renderer.environment().lights, "the renderer starts with black maps");
    let mut black_maps = Vec::new();
    for mode in [engine::ShadingMode::Full, engine::ShadingMode::Indirect, engine::ShadingMode::SpecularOcclusion] {
        renderer.settings.mode = mode;
        black_maps.push(engine::render_image(&mut world, &mut renderer).unwrap());
    }
    renderer
        .load_environment(&engine::EnvironmentSource::Uniform([0.0; 3]), &tests::samples::small_bake_settings(), None)
        .unwrap();
    assert!(renderer.environment().lights, "a baked environment lights the scene");
    let pipelines = renderer.stats().pbr_pipelines;
    for (mode, expected) in
        [engine::ShadingMode::Full, engine::ShadingMode::Indirect, engine::ShadingMode::SpecularOcclusion]
            .into_iter()
            .zip(&black_maps)
    {
        renderer.settings.mode = mode;
        let baked = engine::render_image(&mut world, &mut renderer).unwrap();
        let difference = max_difference(expected, &baked);
        assert!(difference < 1e-3, "{mode:?}: black maps and a black bake differ by {difference}");
    }
    assert_eq!(renderer.stats().pbr_pipelines, pipelines + 3, "the three modes' variants for a lit environment");
    // The split sum reads the LUT, which the bake filled: so it is not black, and not skipped.
    renderer.settings.mode = engine::ShadingMode::SplitSum;
    let split_sum = engine::render_image(&mut world, &mut renderer).unwrap();
    assert!(split_sum.hdr.iter().any(|&v| v > 0.01), "the split sum of a baked LUT shows");
}

#[test]
fn warm_up_builds_the_next_frames_variants_and_leaves_the_renderer_as_it_was() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 40, 30).unwrap();
    renderer.settings.tonemap = engine::Tonemap::AcesFitted;
    renderer.settings.background = engine::Background::Color([0.1, 0.2, 0.3]);
    let before = renderer.stats();
    engine::warm_up(&mut renderer).unwrap();
    let warmed = renderer.stats();
    assert_eq!(renderer.size(), (40, 30), "the size is restored");
    assert_eq!((warmed.meshes, warmed.textures), (before.meshes, before.textures), "nothing is left behind");
    assert_eq!((warmed.pbr_pipelines, warmed.tonemap_pipelines), (1, 1));
    // A frame of a material with all five textures under the same settings builds nothing new.
    let mesh = renderer.add_mesh(&uv_sphere(0.8, 16, 8)).unwrap();
    let mut slot = |srgb| {
        let texture = renderer.add_texture(&engine::TextureData::new(2, 2, vec![180; 16], srgb)).unwrap();
        engine::TextureSlot { texture: Some(texture), ..Default::default() }
    };
    let material = PbrMaterial {
        base_color_texture: slot(true),
        metallic_roughness_texture: slot(false),
        normal_texture: slot(false),
        occlusion_texture: slot(false),
        emissive_texture: slot(true),
        ..PbrMaterial::default()
    };
    let mut world = world_with_camera(3.0);
    world.spawn((Mesh(mesh), material, Transform::IDENTITY));
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    let after = renderer.stats();
    assert_eq!((after.pbr_pipelines, after.tonemap_pipelines), (1, 1), "the frame needed other variants");
    assert_eq!((image.width, image.height), (40, 30));
    // Another output format builds its own tonemap variant.
    engine::warm_up_for(&mut renderer, wgpu::TextureFormat::Rgba8Unorm).unwrap();
    assert_eq!(renderer.stats().tonemap_pipelines, 2);
}

#[test]
fn an_unchanged_world_matrix_is_not_written_again_even_with_a_nan() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 16, 16).unwrap();
    let mesh = renderer.add_mesh(&engine::cube(0.5)).unwrap();
    let mut world = world_with_camera(3.0);
    let material = PbrMaterial::with_factors([0.5; 3], 0.0, 0.5);
    // A NaN matrix is not equal to itself as floats; as bits it is. The other cube is in view.
    let odd = Transform { translation: Vec3::new(f32::NAN, 0.0, 0.0), ..Transform::IDENTITY };
    world.spawn((Mesh(mesh), material, odd));
    let cube = world.spawn((Mesh(mesh), material, Transform::IDENTITY));
    engine::render_image(&mut world, &mut renderer).unwrap();
    let first = renderer.stats();
    for _ in 0..3 {
        engine::render_image(&mut world, &mut renderer).unwrap();
    }
    let later = renderer.stats();
    assert_eq!(later.transform_writes, first.transform_writes, "the unchanged NaN matrix was written again");
    assert_eq!(later.draw_builds, first.draw_builds, "an unchanged frame rebuilt its draws");
    // A real move is seen at once, and only the moved slot is written.
    world.get::<&mut Transform>(cube).unwrap().translation.y = 0.25;
    engine::render_image(&mut world, &mut renderer).unwrap();
    let moved = renderer.stats();
    assert_eq!(moved.transform_writes, later.transform_writes + 1, "the moved cube's slot alone was not written");
    assert_eq!(moved.draw_builds, later.draw_builds + 1, "the move did not rebuild the draws");
}

#[test]
fn an_unchanged_material_is_not_taken_again_even_with_a_nan_factor() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 16, 16).unwrap();
    let mesh = renderer.add_mesh(&engine::cube(0.5)).unwrap();
    let mut world = world_with_camera(3.0);
    // NaN is not equal to itself as a float; as bits it is.
    let odd = PbrMaterial { normal_scale: f32::NAN, ..PbrMaterial::with_factors([0.5; 3], 0.0, 0.5) };
    let entity = world.spawn((Mesh(mesh), odd, Transform::IDENTITY));
    engine::render_image(&mut world, &mut renderer).unwrap();
    let first = renderer.stats();
    for _ in 0..3 {
        engine::render_image(&mut world, &mut renderer).unwrap();
    }
    let later = renderer.stats();
    assert_eq!(later.material_writes, first.material_writes, "the material was written again");
    assert_eq!(later.draw_builds, first.draw_builds, "the unchanged entity moved batches: the draws were rebuilt");
    assert_eq!(later.draws, 1);
    // A real change is seen at once.
    world.get::<&mut PbrMaterial>(entity).unwrap().roughness = 0.9;
    engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(renderer.stats().material_writes, later.material_writes + 1, "the changed material was not written");
}

#[test]
fn occlusion_shares_the_metallic_roughness_sample_where_a_material_reads_both_alike() {
    let Some(gpu) = gpu() else { return };
    let (mut renderer, mesh) = sphere_renderer(gpu);
    let mut world = world_with_camera(2.5);
    // 16x16 metallic-roughness texels with a pattern in R, the channel glTF leaves unused (which
    // must not show as occlusion), and an occlusion texture with another pattern.
    let texels = |f: &dyn Fn(u32, u32) -> [u8; 4]| (0..16 * 16).flat_map(|i| f(i % 16, i / 16)).collect::<Vec<u8>>();
    let mr = engine::TextureData::new(
        16,
        16,
        texels(&|x, y| [255 - 15 * x as u8, 10 + 15 * y as u8, 15 * x as u8, 255]),
        false,
    );
    let ao = engine::TextureData::new(16, 16, texels(&|x, y| [40 + 6 * (x + y) as u8, 0, 0, 255]), false);
    let orm = mr.with_occlusion(&ao).expect("two linear 16x16 images pack");
    assert!(mr.with_occlusion(&engine::TextureData::new(8, 8, vec![0; 256], false)).is_none(), "sizes differ");
    let (mr, ao, orm) =
        (renderer.add_texture(&mr).unwrap(), renderer.add_texture(&ao).unwrap(), renderer.add_texture(&orm).unwrap());
    let slot = |texture| engine::TextureSlot { texture: Some(texture), ..Default::default() };
    let base = PbrMaterial::with_factors([0.8, 0.5, 0.3], 1.0, 1.0);
    // Two textures read alike: the renderer packs them into one. One ORM texture in both slots:
    // one sample, nothing packed. The occlusion slot moved by a whole repeat (the same texels
    // under a Repeat sampler, but a transform of its own): its own sample.
    let separate = PbrMaterial { metallic_roughness_texture: slot(mr), occlusion_texture: slot(ao), ..base };
    let shared = PbrMaterial { metallic_roughness_texture: slot(orm), occlusion_texture: slot(orm), ..base };
    let mut moved = slot(ao);
    moved.transform.offset = [1.0, 0.0];
    let own = PbrMaterial { occlusion_texture: moved, ..separate };
    let sphere = world.spawn((Mesh(mesh), separate, Transform::IDENTITY));
    let modes = [engine::ShadingMode::Occlusion, engine::ShadingMode::Roughness, engine::ShadingMode::Metallic];
    let render = |world: &mut hecs::World, renderer: &mut Renderer, material| {
        *world.get::<&mut PbrMaterial>(sphere).unwrap() = material;
        let images = modes.map(|mode| {
            renderer.settings.mode = mode;
            engine::render_image(world, renderer).unwrap()
        });
        (images, renderer.stats())
    };
    let (packed, stats) = render(&mut world, &mut renderer, separate);
    assert_eq!(stats.packed_textures, 1, "the two textures were not packed");
    let (pipelines, bytes) = (stats.pbr_pipelines, stats.buffer_bytes);
    let (one, stats) = render(&mut world, &mut renderer, shared);
    assert_eq!(stats.pbr_pipelines, pipelines, "a shared ORM texture has the packed variant");
    let (apart, stats) = render(&mut world, &mut renderer, own);
    assert!(stats.pbr_pipelines > pipelines, "the occlusion's own sample is a variant of its own");
    // No material binds the packed texture now, but its sources are there: it is kept for the
    // material's return, which makes no other.
    assert_eq!(stats.packed_textures, 1, "the packed texture went with its sources still there");
    let (again, stats) = render(&mut world, &mut renderer, separate);
    assert_eq!((stats.packed_textures, stats.buffer_bytes), (1, bytes), "the packed texture was made again");
    assert_eq!(max_difference(&packed[0], &again[0]), 0.0);
    for (i, mode) in modes.iter().enumerate() {
        for (name, image) in [("one ORM texture", &one[i]), ("separate samples", &apart[i])] {
            let difference = max_difference(&packed[i], image);
            assert!(difference < 1e-3, "{mode:?}: packed and {name} differ by {difference}");
        }
    }
    // The occlusion shows, and it is the occlusion texture's (40/255 up to 220/255), not the
    // metallic-roughness texture's R (which is 1 - metalness here), on the middle of the sphere.
    let middle = |image: &engine::RenderedImage| -> Vec<f32> {
        (16..32).flat_map(|y| (16..32).map(move |x| (y * 48 + x) * 4)).map(|i| image.hdr[i]).collect()
    };
    let (occlusion, metallic) = (middle(&packed[0]), middle(&packed[2]));
    let (lo, hi) = occlusion.iter().fold((f32::MAX, 0f32), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    assert!(lo > 0.15 && hi < 0.87 && hi - lo > 0.05, "occlusion from {lo} to {hi}");
    let unused_channel = occlusion.iter().zip(&metallic).map(|(o, m)| (o + m - 1.0).abs()).fold(0.0, f32::max);
    assert!(unused_channel > 0.1, "the occlusion is the metallic-roughness texture's R");
    // Removing a source while a material binds the packed texture: the material keeps it until
    // it is released; then it goes, as its source has.
    renderer.remove_texture(ao).unwrap();
    assert_eq!(renderer.stats().packed_textures, 1, "the bound packed texture went with its source");
    world.despawn(sphere).unwrap();
    engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(renderer.stats().packed_textures, 0, "the packed texture outlived its source and its material");
    // Unbound, it goes with the first source removed.
    let sphere =
        world.spawn((Mesh(mesh), PbrMaterial { occlusion_texture: slot(orm), ..separate }, Transform::IDENTITY));
    engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(renderer.stats().packed_textures, 1);
    world.despawn(sphere).unwrap();
    engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(renderer.stats().packed_textures, 1);
    renderer.remove_texture(mr).unwrap();
    assert_eq!(renderer.stats().packed_textures, 0, "an unbound packed texture outlived its source");
}

#[test]
fn light_variants_agree_with_the_loop_that_reads_the_light_count() {
    let Some(gpu) = gpu() else { return };
    let (mut renderer, mesh) = sphere_renderer(gpu);
    let mut scene = |lights: &[(Light, Transform)]| {
        let mut world = hecs::World::new();
        let camera = OrbitCamera { theta: 0.0, phi: 90.0, radius: 2.5, target: Vec3::ZERO };
        world.spawn((engine::Camera::default(), camera.transform()));
        world.spawn((Mesh(mesh), PbrMaterial::with_factors([0.8, 0.5, 0.3], 0.2, 0.4), Transform::IDENTITY));
        for light in lights {
            world.spawn(*light);
        }
        let pipelines = renderer.stats().pbr_pipelines;
        let image = engine::render_image(&mut world, &mut renderer).unwrap();
        (image, renderer.stats().pbr_pipelines - pipelines)
    };
    let lit = |image: &engine::RenderedImage| image.hdr.iter().any(|&v| v > 0.05);
    let sun = (Light::directional([1.0, 0.9, 0.8], 2.0), Transform::looking_along(Vec3::new(-0.3, -0.5, -1.0)));
    let point = (Light::point([0.2, 0.6, 1.0], 4.0, Some(6.0)), Transform::from_translation(Vec3::new(1.5, 0.5, 1.5)));
    let spot_light = Light {
        kind: engine::LightKind::Spot { inner_cone_angle: 0.2, outer_cone_angle: 0.5 },
        ..Light::point([1.0, 0.3, 0.2], 8.0, None)
    };
    let spot = (spot_light, Transform::looking_at(Vec3::new(-1.0, 1.0, 2.0), Vec3::ZERO, Vec3::Y));
    // Lights that add nothing, to change the set's count and kinds and not the image.
    let dark = |(light, transform): (Light, Transform)| (Light { intensity: 0.0, ..light }, transform);
    // Each set is drawn by its own variant (count and kinds as constants, or past four lights the
    // variant that reads the count), and each agrees with a set that adds dark lights.
    let cases: [(&str, Vec<_>, Vec<_>); 4] = [
        ("a sun", vec![sun], vec![sun, dark(point)]),
        ("a point light", vec![point], vec![dark(sun), point]),
        ("a spot", vec![spot], vec![spot, dark(point)]),
        ("all three kinds", vec![sun, point, spot], vec![sun, point, spot, dark(sun), dark(spot), dark(point)]),
    ];
    for (name, lights, with_dark) in cases {
        let (expected, built) = scene(&lights);
        assert_eq!(built, 1, "{name}: a variant of its own");
        assert!(lit(&expected), "{name}: the sphere is lit");
        let (image, _) = scene(&with_dark);
        let difference = max_difference(&expected, &image);
        assert!(difference < 1e-4, "{name}: {difference} from the same lights with dark ones beside them");
    }
    // No light at all: only what the environment gives (black maps: nothing).
    let (dark_scene, built) = scene(&[]);
    assert_eq!(built, 1);
    assert!(dark_scene.hdr.chunks_exact(4).all(|p| p[..3].iter().all(|&v| v.abs() < 1e-6)), "unlit is black");
}
