//! The figure list on the GPU ([`engine::Figures::update`]): built-ins and streamed files, the
//! renderer's meshes and textures bounded by the cache budget over many swaps, a failed load
//! that leaves the figure on show.

use engine::{FigureSource, FigureStatus, Figures, Renderer, Selection};
use tests::gpu;

/// Updates until the selected figure is on show, counting the updates that reported it loading
/// and checking the figure shown before stays on show meanwhile.
fn show(figures: &mut Figures, world: &mut hecs::World, renderer: &mut Renderer, index: usize) -> usize {
    let before = figures.shown().map(|(i, s)| (i, s.root));
    let mut loading = 0;
    for _ in 0..10_000 {
        match figures.update(world, renderer, Selection(index)).unwrap() {
            FigureStatus::Shown { index: shown, .. } => {
                assert_eq!(shown, index);
                return loading;
            }
            FigureStatus::Loading { index: i, .. } => {
                assert_eq!(i, index);
                assert_eq!(figures.shown().map(|(i, s)| (i, s.root)), before, "the old figure stays while one loads");
                loading += 1;
                std::thread::sleep(std::time::Duration::from_millis(1));
            }
            FigureStatus::Failed { .. } => panic!("figure {index} failed"),
        }
    }
    panic!("figure {index} never arrived");
}

#[test]
fn swaps_across_five_figures_keep_the_gpu_caches_bounded() {
    let Some(gpu) = gpu() else { return };
    let Some(assets) = tests::assets_dir() else { return };
    let mut renderer = Renderer::new(gpu, 64, 64).unwrap();
    let models = assets.join("models");
    let list = vec![
        FigureSource::Sphere,
        FigureSource::Grid,
        FigureSource::File(models.join("Avocado/glTF/Avocado.gltf")),
        FigureSource::File(models.join("Box/glTF-Binary/Box.glb")),
        FigureSource::File(models.join("WaterBottle/glTF/WaterBottle.gltf")),
    ];
    // A budget below any textured figure: only the one on show and the small ones stay.
    let mut figures = Figures::new(list, 4 << 20);
    let mut world = hecs::World::new();
    let base = renderer.stats();
    // The first load of a textured file streams over several updates.
    assert!(show(&mut figures, &mut world, &mut renderer, 4) > 1, "WaterBottle arrived in one update");
    let (mut most_meshes, mut most_textures) = (0, 0);
    let mut seed = 99u32;
    for step in 0..100 {
        seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
        let index = (seed >> 16) as usize % 5;
        show(&mut figures, &mut world, &mut renderer, index);
        engine::render_image(&mut world, &mut renderer).unwrap();
        let stats = renderer.stats();
        most_meshes = most_meshes.max(stats.meshes - base.meshes);
        most_textures = most_textures.max(stats.textures - base.textures);
        // Every mesh and texture the renderer holds belongs to a cached figure.
        let cached_meshes: usize = (0..5).filter_map(|i| figures.prefab(i)).map(|p| p.meshes.len()).sum();
        let cached_textures: usize = (0..5).filter_map(|i| figures.prefab(i)).map(|p| p.textures.len()).sum();
        assert_eq!(stats.meshes - base.meshes, cached_meshes, "step {step}: meshes");
        assert_eq!(stats.textures - base.textures, cached_textures, "step {step}: textures");
        assert!(figures.cached().1 <= (4 << 20) + figures.prefab(index).unwrap().gpu_bytes, "step {step}: over budget");
    }
    // All five never fit: the textured models (Avocado, WaterBottle: 3 and 4 textures) never
    // stay cached together.
    assert!(most_textures <= 4, "{most_textures} textures at once");
    eprintln!("at most {most_meshes} meshes and {most_textures} textures over 100 swaps");
    figures.clear(&mut world, &mut renderer);
    assert_eq!(renderer.stats().meshes, base.meshes);
    assert_eq!(renderer.stats().textures, base.textures);
    assert_eq!(world.len(), 0);
}

#[test]
fn a_failed_load_is_reported_once_and_the_figure_on_show_stays() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 32, 32).unwrap();
    let dir = tests::scratch_dir("figures");
    let broken = dir.join("broken.glb");
    std::fs::write(&broken, b"glTF not really").unwrap();
    let mut figures = Figures::new(vec![FigureSource::Grid, FigureSource::File(broken)], u64::MAX);
    let mut world = hecs::World::new();
    show(&mut figures, &mut world, &mut renderer, 0);
    let entities = world.len();
    let mut errors = 0;
    for _ in 0..2000 {
        match figures.update(&mut world, &mut renderer, Selection(1)) {
            Err(e) => {
                assert!(e.to_string().contains("broken.glb"), "{e}");
                errors += 1;
            }
            Ok(FigureStatus::Failed { index }) => {
                assert_eq!(index, 1);
                break;
            }
            Ok(FigureStatus::Loading { .. }) => std::thread::sleep(std::time::Duration::from_millis(1)),
            Ok(other) => panic!("{other:?}"),
        }
    }
    assert_eq!(errors, 1, "the error is returned once, not retried every frame");
    assert_eq!(figures.shown().map(|(i, _)| i), Some(0));
    assert_eq!(world.len(), entities);
    // Selecting the grid again clears the failure.
    assert_eq!(
        figures.update(&mut world, &mut renderer, Selection(0)).unwrap(),
        FigureStatus::Shown { index: 0, swapped: false }
    );
    // The grid: 49 spheres sharing one mesh, labelled by row and column.
    let (_, spawned) = figures.shown().unwrap();
    assert_eq!(spawned.entities.len(), 49);
    let labels = figures.labels(&world);
    assert_eq!(labels.len(), 16, "{labels:?}");
    assert!(
        labels.iter().any(|(_, t)| t.starts_with("metallic")) && labels.iter().any(|(_, t)| t.starts_with("roughness"))
    );
    // Row labels sit left of the grid, top to bottom from metallic 0 to 1, in the unit sphere.
    let rows: Vec<&(glam::Vec3, String)> = labels.iter().take(7).collect();
    let texts: Vec<&str> = rows.iter().map(|(_, t)| t.as_str()).collect();
    assert_eq!(texts, ["0.00", "0.17", "0.33", "0.50", "0.67", "0.83", "1.00"]);
    assert!(
        rows.windows(2).all(|w| w[0].0.y > w[1].0.y) && rows.iter().all(|(at, _)| at.x < -0.5 && at.length() < 1.0)
    );
}

#[test]
fn a_click_picks_the_primitive_under_the_cursor_and_its_file_values() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 96, 96).unwrap();
    let mut figures = Figures::new(vec![FigureSource::Grid], u64::MAX);
    let mut world = hecs::World::new();
    figures.show_now(&mut world, &mut renderer, 0, None).unwrap();
    let camera = engine::OrbitCamera { theta: 0.0, phi: 90.0, radius: 3.0, target: glam::Vec3::ZERO };
    world.spawn((engine::Camera::default(), camera.transform()));
    engine::systems::propagate_transforms(&mut world);
    // The centre pixel sees the middle sphere: row 3, column 3, metallic and roughness 0.5.
    let (origin, direction) = engine::pixel_ray(&world, 96, 96, 47.5, 47.5);
    let hit = engine::pick(&world, &renderer, origin, direction).expect("the middle sphere");
    let original = figures.original_material(hit.entity).unwrap();
    assert_eq!((original.metallic, original.roughness), (0.5, 0.5));
    // Its front, about 1/r of the unit sphere's radius in front of the origin (the grid is
    // scaled so that its corners touch the unit sphere).
    assert!(hit.point.z > 0.0 && hit.point.x.abs() < 0.02 && hit.point.y.abs() < 0.02, "{:?}", hit.point);
    assert!((hit.distance - (3.0 - hit.point.z)).abs() < 1e-3);
    // The top-left sphere is metallic 0, roughness 0; an edit changes the world, not the prefab.
    let half = 3.0 * 2.5;
    let scale = 1.0 / glam::Vec3::new(half + 1.0, half + 1.0, 1.0).length();
    let corner = glam::Vec3::new(-half, half, 1.0) * scale;
    let hit =
        engine::pick(&world, &renderer, corner + glam::Vec3::Z * 2.0, glam::Vec3::NEG_Z).expect("the corner sphere");
    assert_eq!(figures.original_material(hit.entity).map(|m| (m.metallic, m.roughness)), Some((0.0, 0.0)));
    world.get::<&mut engine::PbrMaterial>(hit.entity).unwrap().roughness = 0.9;
    assert_eq!(figures.original_material(hit.entity).unwrap().roughness, 0.0);
    // Between the spheres and past the grid, nothing.
    let gap = glam::Vec3::new(1.25, 1.25, 0.0) * scale;
    assert_eq!(engine::pick(&world, &renderer, gap + glam::Vec3::Z * 2.0, glam::Vec3::NEG_Z), None);
    let (origin, direction) = engine::pixel_ray(&world, 96, 96, 0.5, 0.5);
    assert_eq!(engine::pick(&world, &renderer, origin, direction), None);
}
