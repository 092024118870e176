//! `KHR_materials_transmission`, `_volume` and `_dispersion` on the render path and in the
//! reference: what a thin wall and a volume let through of the scene behind them, hand-computed
//! at a head-on pixel in both renderers; the lab's parts adding up with the transmitted light in
//! them; the copy of the opaque scene holding its full light in every mode, and taken only by a
//! frame with something transmissive; a wipe seeing through glass what a plain frame sees; a
//! glass ball showing what is behind it mirrored, as the reference does. (The reference's volumes
//! against closed forms are in `path_tracing.rs`.)

use engine::{
    Background, Camera, EnvironmentSource, IblSettings, Mesh, OrbitCamera, PbrMaterial, Renderer, ShadingMode,
    Transform,
};
use glam::Vec3;
use tests::{close, gpu};

const SIZE: u32 = 64;

/// The backdrop's radiance: an unlit quad's base colour.
const BEHIND: [f32; 3] = [0.8, 0.3, 0.1];

/// A clear quad of `material` facing the camera head-on, an unlit quad of colour [`BEHIND`]
/// filling the view 1 behind it, a black environment and no lights.
fn in_front_of_a_backdrop(renderer: &mut Renderer, material: PbrMaterial) -> hecs::World {
    renderer.load_environment(&EnvironmentSource::Uniform([0.0; 3]), &IblSettings::default(), None).unwrap();
    renderer.settings.background = Background::Color([0.0; 3]);
    renderer.settings.shadows.enabled = false;
    let mut world = hecs::World::new();
    let quad = renderer.add_mesh(&tests::quad()).unwrap();
    world.spawn((Mesh(quad), material, Transform::IDENTITY));
    let backdrop = PbrMaterial { unlit: true, ..PbrMaterial::with_factors(BEHIND, 0.0, 1.0) };
    let behind = Transform { translation: Vec3::new(0.0, 0.0, -1.0), scale: Vec3::splat(4.0), ..Transform::IDENTITY };
    world.spawn((Mesh(quad), backdrop, behind));
    world.spawn((
        Camera { fov_y: 30f32.to_radians(), ..Camera::default() },
        OrbitCamera { theta: 0.0, phi: 90.0, radius: 2.0, target: Vec3::ZERO }.transform(),
    ));
    world
}

/// The centre pixels' mean (16 x 16, all on the front quad) of `mode` in the raster frame and in
/// a 16-sample unoccluded reference of `world`: the reference's samples of them are many enough
/// that its noise is well under the tolerances.
fn both(renderer: &mut Renderer, world: &mut hecs::World, mode: ShadingMode) -> ([f32; 3], [f32; 3]) {
    let (raster, truth) = tests::raster_and_unoccluded_reference(world, renderer, (mode, [0.0; 3]), 16);
    (tests::centre_mean(&raster, 16), tests::centre_mean(&truth, 16))
}

#[test]
fn a_thin_wall_lets_through_what_its_specular_layer_does_not_reflect_in_both_renderers() {
    // Head-on through a smooth thin wall of index 1.5 tinted (1, 0.8, 0.6), transmission 0.75:
    // the mirrored specular lobe passes (1 - F0) of the light behind, F0 = 0.04, tinted; the
    // diffuse quarter is black (no light reaches the wall's front). So the pixel is 0.75 x 0.96
    // x tint x the backdrop.
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    let tint = [1.0, 0.8, 0.6];
    let material = PbrMaterial { transmission: 0.75, ..PbrMaterial::with_factors(tint, 0.0, 0.0) };
    let mut world = in_front_of_a_backdrop(&mut renderer, material);
    let expected: [f32; 3] = std::array::from_fn(|c| 0.75 * 0.96 * tint[c] * BEHIND[c]);
    let (raster, reference) = both(&mut renderer, &mut world, ShadingMode::Full);
    close("raster through a thin wall", raster, expected, 0.03);
    close("reference through a thin wall", reference, expected, 0.03);
    // All of it is the transmitted part, in every mode: the scene copy holds the full light.
    let (through, truth) = both(&mut renderer, &mut world, ShadingMode::IblTransmission);
    close("raster ibl-transmission", through, raster, 0.005);
    close("reference ibl-transmission", truth, reference, 0.03);
    let (factor, _) = both(&mut renderer, &mut world, ShadingMode::TransmissionFactor);
    close("transmission factor", factor, [0.75; 3], 0.001);
    // Opaque (no transmission), the same wall hides the backdrop.
    let opaque = PbrMaterial { transmission: 0.0, ..material };
    let mut world = in_front_of_a_backdrop(&mut renderer, opaque);
    let (raster, _) = both(&mut renderer, &mut world, ShadingMode::Full);
    assert!(raster.iter().all(|&c| c < 1e-3), "an opaque wall shows nothing of what is behind it: {raster:?}");
}

#[test]
fn a_volume_absorbs_along_its_thickness() {
    // The same wall as a volume's surface of thickness 0.5 (a head-on ray does not bend), its
    // medium keeping (0.5, 0.7, 0.9) of the light over 0.25: over 0.5 it keeps the square. The
    // wall is open (its far side is its own surface), so the raster path takes the slab its
    // thickness describes, and both of the slab's interfaces pass 0.96.
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    let color = [0.5, 0.7, 0.9];
    let material = PbrMaterial {
        transmission: 1.0,
        thickness: 0.5,
        attenuation_distance: 0.25,
        attenuation_color: color,
        ..PbrMaterial::with_factors([1.0; 3], 0.0, 0.0)
    };
    let mut world = in_front_of_a_backdrop(&mut renderer, material);
    renderer.settings.mode = ShadingMode::Full;
    let raster = tests::centre_mean(&engine::render_image(&mut world, &mut renderer).unwrap(), 16);
    let expected: [f32; 3] = std::array::from_fn(|c| 0.96 * 0.96 * color[c] * color[c] * BEHIND[c]);
    close("raster through an absorbing volume", raster, expected, 0.03);
    renderer.settings.mode = ShadingMode::Thickness;
    let thickness = tests::centre_mean(&engine::render_image(&mut world, &mut renderer).unwrap(), 16);
    close("thickness", thickness, [0.5; 3], 0.001);
}

#[test]
fn with_transmission_the_parts_still_add_up_to_the_image() {
    let Some(gpu) = gpu() else { return };
    let Some(assets) = tests::assets_dir() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    for (name, material) in [
        (
            "a rough thin wall",
            PbrMaterial { transmission: 0.8, ..PbrMaterial::with_factors([0.9, 0.8, 0.6], 0.0, 0.3) },
        ),
        (
            "a coated, dispersive, absorbing volume",
            PbrMaterial {
                transmission: 1.0,
                thickness: 2.0,
                attenuation_distance: 3.0,
                attenuation_color: [0.9, 0.6, 0.4],
                dispersion: 1.0,
                clearcoat: 0.5,
                ior: 1.6,
                ..PbrMaterial::with_factors([1.0; 3], 0.0, 0.1)
            },
        ),
    ] {
        let mut world = tests::sphere_before_a_wall(&mut renderer, &assets, material);
        let images = tests::every_mode(&mut world, &mut renderer, name);
        use ShadingMode::*;
        tests::assert_mode_sums(
            &images,
            name,
            &[
                ("full = direct + indirect + emissive", Full, &[Direct, Indirect, Emissive]),
                (
                    "direct = its diffuse, specular, coat and transmission",
                    Direct,
                    &[DirectDiffuse, DirectSpecular, DirectClearcoat, DirectTransmission],
                ),
                (
                    "indirect = its diffuse, specular, coat and transmission",
                    Indirect,
                    &[IblDiffuse, IblSpecular, IblClearcoat, IblTransmission],
                ),
                (
                    "transmission = direct-transmission + ibl-transmission",
                    Transmission,
                    &[DirectTransmission, IblTransmission],
                ),
            ],
        );
        tests::assert_not_black(&images, name, &[DirectTransmission, IblTransmission, TransmissionFactor]);
    }
}

#[test]
fn a_frame_without_transmission_takes_no_copy_of_the_scene() {
    // The copy (and its pass) exist only for frames that draw something transmissive.
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    let mut world = in_front_of_a_backdrop(&mut renderer, PbrMaterial::with_factors([0.5; 3], 0.0, 0.5));
    engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(renderer.stats().scene_copies, 0, "an opaque scene made a scene copy");
    let glass = PbrMaterial { transmission: 1.0, ..PbrMaterial::with_factors([1.0; 3], 0.0, 0.0) };
    let mut world = in_front_of_a_backdrop(&mut renderer, glass);
    engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(renderer.stats().scene_copies, 1, "a transmissive draw made no scene copy");
}

#[test]
fn a_wipe_sees_through_glass_what_a_frame_without_one_sees() {
    // A wipe's variant reads the shading settings per pixel, and its scene copy fixes the mode
    // alone (to full): the opaque scene behind the glass keeps the frame's visibility, diffuse
    // and multiscatter settings. With both sides alike the wiped frame is the plain one, but for
    // the split's one-pixel line.
    let Some(gpu) = gpu() else { return };
    let Some(assets) = tests::assets_dir() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    let glass = PbrMaterial { transmission: 1.0, ..PbrMaterial::with_factors([0.9, 0.8, 0.6], 0.0, 0.2) };
    let mut world = tests::sphere_before_a_wall(&mut renderer, &assets, glass);
    renderer.settings.mode = ShadingMode::Full;
    renderer.settings.diffuse = engine::Diffuse::Burley;
    renderer.settings.visibility = engine::Visibility::SchlickGgx;
    renderer.settings.environment.multiscatter = true;
    let plain = engine::render_image(&mut world, &mut renderer).unwrap();
    renderer.settings.wipe = Some(engine::Wipe::like(&renderer.settings));
    let wiped = engine::render_image(&mut world, &mut renderer).unwrap();
    let split = SIZE / 2;
    let mut worst = 0.0f32;
    for y in 0..SIZE {
        for x in (0..SIZE).filter(|&x| x != split) {
            let (a, b) = (plain.hdr_pixel(x, y), wiped.hdr_pixel(x, y));
            for c in 0..3 {
                worst = worst.max((a[c] - b[c]).abs() / a[c].abs().max(0.02));
            }
        }
    }
    assert!(worst < 0.01, "the wiped frame departs from the plain one by {worst}");
}

/// The mean HDR colour's luminance (Rec. 709) of the `side` x `side` pixels centred at (x, y).
fn patch_luminance(image: &engine::RenderedImage, (x, y): (u32, u32), side: u32) -> f32 {
    let mut sum = 0.0;
    for py in y - side / 2..y - side / 2 + side {
        for px in x - side / 2..x - side / 2 + side {
            let p = image.hdr_pixel(px, py);
            sum += 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
        }
    }
    sum / (side * side) as f32
}

#[test]
fn a_glass_ball_shows_what_is_behind_it_upside_down_in_both_renderers() {
    // A clear ball of index 1.5 (a closed volume) before a backdrop bright on the left, dark on
    // the right, two radii behind it: past its focus (1.5 radii from its centre), so the ball
    // shows it mirrored. The raster path refracts at the ball's far side (drawn from the camera
    // for the march); a model with one refraction, or the exit read straight behind, shows it
    // the right way round.
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    renderer.load_environment(&EnvironmentSource::Uniform([0.0; 3]), &IblSettings::default(), None).unwrap();
    renderer.settings.background = Background::Color([0.0; 3]);
    renderer.settings.shadows.enabled = false;
    let mut world = hecs::World::new();
    let ball = renderer.add_mesh(&engine::uv_sphere(1.0, 64, 32)).unwrap();
    let glass =
        PbrMaterial { transmission: 1.0, ior: 1.5, thickness: 2.0, ..PbrMaterial::with_factors([1.0; 3], 0.0, 0.0) };
    world.spawn((Mesh(ball), glass, Transform::IDENTITY));
    let quad = renderer.add_mesh(&tests::quad()).unwrap();
    for (x, brightness) in [(-2.0, 1.0), (2.0, 0.02)] {
        let half =
            Transform { translation: Vec3::new(x, 0.0, -3.0), scale: Vec3::new(2.0, 4.0, 1.0), ..Transform::IDENTITY };
        let unlit = PbrMaterial { unlit: true, ..PbrMaterial::with_factors([brightness; 3], 0.0, 1.0) };
        world.spawn((Mesh(quad), unlit, half));
    }
    world.spawn((
        Camera { fov_y: 30f32.to_radians(), ..Camera::default() },
        OrbitCamera { theta: 0.0, phi: 90.0, radius: 5.0, target: Vec3::ZERO }.transform(),
    ));
    let (raster, reference) =
        tests::raster_and_unoccluded_reference(&mut world, &mut renderer, (ShadingMode::Full, [0.0; 3]), 16);
    // Half way from the ball's centre to its rim (its image's radius is about 24 pixels).
    let (left, right) = ((SIZE / 2 - 12, SIZE / 2), (SIZE / 2 + 12, SIZE / 2));
    for (name, image) in [("raster", &raster), ("reference", &reference)] {
        let (l, r) = (patch_luminance(image, left, 6), patch_luminance(image, right, 6));
        assert!(
            r > 0.5 && l < 0.2 * r,
            "{name}: the ball's left shows the dark right half ({l}), its right the bright left ({r})"
        );
    }
    for at in [left, right] {
        let (a, b) = (patch_luminance(&raster, at, 6), patch_luminance(&reference, at, 6));
        assert!((a - b).abs() < 0.1, "at {at:?} the raster path sees {a} through the ball, the reference {b}");
    }
}
