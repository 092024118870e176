//! Shadow maps against the reference renderer's shadow rays: a box on a floor lit by each light
//! kind (the raster's `shadow` mode, the first light's visibility, against the reference's exact
//! one, pixel by pixel: no acne where the truth is lit, no peter-panning gap where it is
//! shadowed), a plane under grazing sun (fully lit), cascades that hold still as the camera
//! moves, the direct light of the helmet and the grid on the floor within the fidelity bound, and
//! the shadow code compiled out where no light casts.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64};

use engine::compare::{CompareImage, compare};
use engine::reference::{Environment, Reference, ReferenceOptions};
use engine::{
    AlphaMode, Background, Camera, FigureSource, Figures, Light, LightKind, Mesh, OrbitCamera, PbrMaterial,
    RenderedImage, Renderer, ShadingMode, Transform, cube,
};
use glam::Vec3;
use tests::{assets_dir, gpu};

const SIZE: u32 = 128;

fn renderer(mode: ShadingMode) -> Option<Renderer> {
    let mut renderer = Renderer::new(gpu()?, SIZE, SIZE).unwrap();
    renderer.settings.mode = mode;
    // Transparent: a pixel's alpha says whether geometry covers it (the background's value in a
    // data mode is 0, which would read as shadow).
    renderer.settings.background = Background::Transparent;
    Some(renderer)
}

/// A 6 x 6 floor (a flat box whose top is y = 0) and, with `box_on`, a unit box standing on it.
fn floor_and_box(world: &mut hecs::World, renderer: &mut Renderer, box_on: bool) {
    let mesh = renderer.add_mesh(&cube(1.0)).unwrap();
    let grey = PbrMaterial::with_factors([0.5; 3], 0.0, 0.8);
    let floor =
        Transform { translation: Vec3::new(0.0, -0.01, 0.0), scale: Vec3::new(6.0, 0.02, 6.0), ..Transform::IDENTITY };
    world.spawn((Mesh(mesh), grey, floor));
    if box_on {
        world.spawn((Mesh(mesh), grey, Transform::from_translation(Vec3::new(0.0, 0.5, 0.0))));
    }
}

fn camera(world: &mut hecs::World, theta: f32, phi: f32, radius: f32) -> hecs::Entity {
    let orbit = OrbitCamera { theta, phi, radius, target: Vec3::new(0.0, 0.3, 0.0) };
    world.spawn((Camera::default(), orbit.transform()))
}

/// The reference's image of the scene `renderer` would draw, with shadow rays (one bounce).
fn reference(world: &mut hecs::World, renderer: &Renderer, spp: u32) -> RenderedImage {
    let environment = Environment::load(&engine::EnvironmentSource::Uniform([0.0; 3])).unwrap();
    let (width, height) = renderer.size();
    let scene = engine::systems::reference_scene(world, renderer, &environment, width, height);
    let mut reference = Reference::new(Arc::new(scene), ReferenceOptions::bounces(1), 0).unwrap();
    assert!(reference.add_samples(spp, &AtomicBool::new(false), &AtomicU64::new(0)));
    reference.image().to_rendered(&renderer.settings)
}

/// Pixels where the raster's visibility and the truth's disagree by more than half: lit where
/// the truth is shadowed (peter-panning, light leaks) and shadowed where it is lit (acne).
fn disagreements(raster: &RenderedImage, truth: &RenderedImage) -> (usize, usize) {
    let (mut leaks, mut acne) = (0, 0);
    for y in 0..SIZE {
        for x in 0..SIZE {
            let (r, t) = (raster.hdr_pixel(x, y)[0], truth.hdr_pixel(x, y)[0]);
            if r > t + 0.5 {
                leaks += 1;
            } else if r < t - 0.5 {
                acne += 1;
            }
        }
    }
    (leaks, acne)
}

fn shadow_of_the_box_matches_the_reference(light: Light, transform: Transform) {
    let Some(mut renderer) = renderer(ShadingMode::Shadow) else { return };
    let mut world = hecs::World::new();
    floor_and_box(&mut world, &mut renderer, true);
    world.spawn((light, transform));
    camera(&mut world, 35.0, 55.0, 5.0);
    let raster = engine::render_image(&mut world, &mut renderer).unwrap();
    let truth = reference(&mut world, &renderer, 4);
    // Some of the floor is in the box's shadow, and some of it lit.
    let shadowed = (0..SIZE * SIZE).filter(|i| truth.hdr_pixel(i % SIZE, i / SIZE)[0] < 0.1).count();
    assert!(shadowed > 200, "{:?}: only {shadowed} shadowed pixels", light.kind);
    let (leaks, acne) = disagreements(&raster, &truth);
    let dir = tests::scratch_dir("shadows");
    raster.save_png(&dir.join(format!("{:?}-raster.png", light.kind).replace(' ', ""))).unwrap();
    truth.save_png(&dir.join(format!("{:?}-reference.png", light.kind).replace(' ', ""))).unwrap();
    // Edge pixels may differ by their coverage; 0.3% of the image is a few edge pixels.
    let allowed = (SIZE * SIZE) as usize * 3 / 1000;
    assert!(
        leaks <= allowed && acne <= allowed,
        "{:?}: {leaks} pixels lit in the truth's shadow, {acne} shadowed where it is lit",
        light.kind
    );
}

#[test]
fn a_sun_shadows_the_floor_as_the_reference_does() {
    shadow_of_the_box_matches_the_reference(
        Light::directional([1.0; 3], 3.0),
        Transform::looking_along(Vec3::new(-0.6, -1.0, -0.3)),
    );
}

#[test]
fn a_spot_light_shadows_the_floor_as_the_reference_does() {
    let spot = Light {
        kind: LightKind::Spot { inner_cone_angle: 0.4, outer_cone_angle: 0.7 },
        ..Light::point([1.0; 3], 20.0, None)
    };
    shadow_of_the_box_matches_the_reference(spot, Transform::looking_at(Vec3::new(1.5, 3.0, 1.0), Vec3::ZERO, Vec3::Y));
}

#[test]
fn a_point_light_shadows_the_floor_as_the_reference_does() {
    // Near the box, so its shadow spans several of the cube's faces.
    shadow_of_the_box_matches_the_reference(
        Light::point([1.0; 3], 20.0, None),
        Transform::from_translation(Vec3::new(1.0, 1.6, 0.7)),
    );
}

#[test]
fn a_plane_under_grazing_sun_is_lit_everywhere() {
    let Some(mut renderer) = renderer(ShadingMode::Shadow) else { return };
    let mut world = hecs::World::new();
    floor_and_box(&mut world, &mut renderer, false);
    let sun = world.spawn((Light::directional([1.0; 3], 3.0), Transform::IDENTITY));
    camera(&mut world, 20.0, 50.0, 6.0);
    for elevation in [10.0f32, 20.0, 45.0, 80.0] {
        let e = elevation.to_radians();
        *world.get::<&mut Transform>(sun).unwrap() = Transform::looking_along(Vec3::new(e.cos(), -e.sin(), 0.3));
        let image = engine::render_image(&mut world, &mut renderer).unwrap();
        let mut covered = 0;
        for y in 0..SIZE {
            for x in 0..SIZE {
                let [v, _, _, a] = image.hdr_pixel(x, y);
                if a == 1.0 {
                    covered += 1;
                    assert!(v >= 0.99, "sun at {elevation}°: visibility {v} at ({x}, {y})");
                }
            }
        }
        assert!(covered > (SIZE * SIZE / 4) as usize, "the plane covers {covered} pixels");
    }
}

/// The fraction of covered pixels a light's shadow darkens.
fn shadowed_fraction(image: &RenderedImage) -> f32 {
    let (mut covered, mut dark) = (0, 0);
    for y in 0..SIZE {
        for x in 0..SIZE {
            let [v, _, _, a] = image.hdr_pixel(x, y);
            if a == 1.0 {
                covered += 1;
                dark += (v < 0.5) as u32;
            }
        }
    }
    dark as f32 / covered.max(1) as f32
}

#[test]
fn cascades_hold_still_when_the_camera_moves_a_little() {
    let Some(mut renderer) = renderer(ShadingMode::Shadow) else { return };
    let mut world = hecs::World::new();
    floor_and_box(&mut world, &mut renderer, true);
    world.spawn((Light::directional([1.0; 3], 3.0), Transform::looking_along(Vec3::new(0.5, -0.7, 0.4))));
    let camera = camera(&mut world, 30.0, 60.0, 6.0);
    let mut fractions = Vec::new();
    for step in 0..4 {
        let orbit =
            OrbitCamera { theta: 30.0 + 0.1 * step as f32, phi: 60.0, radius: 6.0, target: Vec3::new(0.0, 0.3, 0.0) };
        *world.get::<&mut Transform>(camera).unwrap() = orbit.transform();
        fractions.push(shadowed_fraction(&engine::render_image(&mut world, &mut renderer).unwrap()));
    }
    assert!(fractions[0] > 0.05, "{fractions:?}");
    for pair in fractions.windows(2) {
        assert!((pair[0] - pair[1]).abs() < 0.003, "the shadowed fraction jumps: {fractions:?}");
    }
}

#[test]
fn no_caster_means_no_shadow_pass_and_the_image_of_before() {
    let Some(mut renderer) = renderer(ShadingMode::Direct) else { return };
    let mut world = hecs::World::new();
    floor_and_box(&mut world, &mut renderer, true);
    let sun = world.spawn((Light::directional([1.0; 3], 3.0), Transform::looking_along(Vec3::new(0.6, -1.0, 0.5))));
    camera(&mut world, 35.0, 55.0, 5.0);
    let shadowed = engine::render_image(&mut world, &mut renderer).unwrap();
    world.get::<&mut Light>(sun).unwrap().shadows = false;
    let per_light_off = engine::render_image(&mut world, &mut renderer).unwrap();
    world.get::<&mut Light>(sun).unwrap().shadows = true;
    renderer.settings.shadows.enabled = false;
    let all_off = engine::render_image(&mut world, &mut renderer).unwrap();
    // Off either way, the same image; on, darker where the box hides the floor.
    assert_eq!(per_light_off.ldr, all_off.ldr);
    let darker = (0..SIZE * SIZE)
        .filter(|i| shadowed.hdr_pixel(i % SIZE, i / SIZE)[0] < 0.5 * all_off.hdr_pixel(i % SIZE, i / SIZE)[0])
        .count();
    assert!(darker > 300, "{darker} pixels in the box's shadow");
    // And nowhere brighter.
    assert!(
        (0..SIZE * SIZE)
            .all(|i| shadowed.hdr_pixel(i % SIZE, i / SIZE)[0] <= all_off.hdr_pixel(i % SIZE, i / SIZE)[0] + 1e-3)
    );
}

/// Mean FLIP of the raster's direct light (shadows on or off) against the reference's, for
/// `figure` on the floor under a low sun.
fn direct_light_flip(figure: FigureSource, shadows: bool, size: u32) -> Option<f32> {
    let mut renderer = renderer(ShadingMode::Direct)?;
    renderer.resize(size, size).unwrap();
    // Single scattering on both sides: the raster's direct light has no multiple-scattering
    // term, so with it on the reference's rough metals would differ for a reason not a shadow's.
    renderer.settings.environment.multiscatter = false;
    renderer.settings.background = Background::Color([0.2; 3]);
    renderer.settings.shadows.enabled = shadows;
    let mut world = hecs::World::new();
    let name = figure.name();
    let mut figures = Figures::new(vec![figure], engine::systems::DEFAULT_FIGURE_BUDGET);
    figures.show_now(&mut world, &mut renderer, 0, None).unwrap();
    engine::systems::spawn_floor(&mut world, &mut renderer).unwrap();
    world.spawn((Light::directional([1.0; 3], 3.0), Transform::looking_along(Vec3::new(-0.8, -0.45, -0.5))));
    let orbit = OrbitCamera { theta: 20.0, phi: 70.0, radius: 3.2, target: Vec3::new(0.0, -0.2, 0.0) };
    world.spawn((Camera::default(), orbit.transform()));
    let raster = engine::render_image(&mut world, &mut renderer).unwrap();
    let truth = reference(&mut world, &renderer, 16);
    let result = compare(&CompareImage::from_rendered(&truth), &CompareImage::from_rendered(&raster)).unwrap();
    eprintln!("{name}, shadows {shadows}: mean FLIP {:.4}", result.mean_flip);
    let dir = tests::scratch_dir("shadows");
    raster.save_png(&dir.join(format!("{name}-shadows-{shadows}-raster.png"))).unwrap();
    truth.save_png(&dir.join(format!("{name}-shadows-{shadows}-reference.png"))).unwrap();
    Some(result.mean_flip)
}

#[test]
fn the_helmets_direct_light_on_the_floor_is_within_the_bound_with_shadows() {
    let Some(assets) = assets_dir() else { return };
    let helmet = FigureSource::File(assets.join("models/DamagedHelmet/glTF/DamagedHelmet.gltf"));
    let (Some(with), Some(without)) =
        (direct_light_flip(helmet.clone(), true, SIZE), direct_light_flip(helmet, false, SIZE))
    else {
        return;
    };
    assert!(with <= 0.03, "mean FLIP {with} with shadows");
    assert!(with < without, "shadows should bring the raster closer: {with} with, {without} without");
}

#[test]
fn the_grids_direct_light_on_the_floor_is_within_the_bound_with_shadows() {
    let (Some(with), Some(without)) =
        (direct_light_flip(FigureSource::Grid, true, 2 * SIZE), direct_light_flip(FigureSource::Grid, false, 2 * SIZE))
    else {
        return;
    };
    assert!(with <= 0.03, "mean FLIP {with} with shadows");
    assert!(with < without, "shadows should bring the raster closer: {with} with, {without} without");
}

#[test]
fn masked_casters_cast_through_their_cutoff_and_blended_ones_by_their_coverage() {
    let Some(mut renderer) = renderer(ShadingMode::Shadow) else { return };
    let mut world = hecs::World::new();
    floor_and_box(&mut world, &mut renderer, false);
    // A plate above the floor, straight under a sun from overhead.
    let mesh = renderer.add_mesh(&cube(1.0)).unwrap();
    let plate =
        Transform { translation: Vec3::new(0.0, 1.0, 0.0), scale: Vec3::new(1.5, 0.02, 1.5), ..Transform::IDENTITY };
    let caster = world.spawn((Mesh(mesh), PbrMaterial::with_factors([0.5; 3], 0.0, 0.8), plate));
    world.spawn((Light::directional([1.0; 3], 3.0), Transform::looking_along(Vec3::new(0.0, -1.0, 0.0))));
    // Seen from just above the floor, below the plate, so that the floor under it shows.
    let orbit = OrbitCamera { theta: 0.0, phi: 88.0, radius: 4.0, target: Vec3::new(0.0, 0.3, 0.0) };
    world.spawn((Camera::default(), orbit.transform()));
    // The floor's pixels under the plate: those the opaque plate shadows.
    let opaque = engine::render_image(&mut world, &mut renderer).unwrap();
    let under: Vec<(u32, u32)> = (0..SIZE * SIZE)
        .map(|i| (i % SIZE, i / SIZE))
        .filter(|&(x, y)| y > SIZE / 2 && opaque.hdr_pixel(x, y)[3] == 1.0 && opaque.hdr_pixel(x, y)[0] < 0.01)
        .collect();
    assert!(under.len() > 200, "{} pixels under the plate", under.len());
    let mean =
        |image: &RenderedImage| under.iter().map(|&(x, y)| image.hdr_pixel(x, y)[0]).sum::<f32>() / under.len() as f32;
    let mut with = |material: PbrMaterial| {
        *world.get::<&mut PbrMaterial>(caster).unwrap() = material;
        mean(&engine::render_image(&mut world, &mut renderer).unwrap())
    };
    let base = PbrMaterial::with_factors([0.5; 3], 0.0, 0.8);
    let seen_through = PbrMaterial { base_color: [0.5, 0.5, 0.5, 0.3], ..base };
    // Masked below its cutoff: no shadow; above it: full shadow.
    assert!(with(PbrMaterial { alpha_mode: AlphaMode::Mask { cutoff: 0.5 }, ..seen_through }) > 0.99);
    assert!(with(PbrMaterial { alpha_mode: AlphaMode::Mask { cutoff: 0.2 }, ..seen_through }) < 0.01);
    // Blended with alpha 0.3: 70% of the light passes, on average, as the reference lets it.
    let blended = with(PbrMaterial { alpha_mode: AlphaMode::Blend, ..seen_through });
    assert!((blended - 0.7).abs() < 0.05, "mean visibility {blended} under a plate of alpha 0.3");
}
