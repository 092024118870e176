//! `KHR_materials_diffuse_transmission` on the render path and in the reference: a sheet lit from
//! behind passes its Lambertian share of the light, hand-computed at a head-on pixel in both
//! renderers; the transmission takes precedence over it; a volume absorbs it over its thickness;
//! a white sheet under a white environment stays white whatever it transmits (no energy gained
//! or lost beyond the specular layer's own); and the lab's parts add up with it in them.

use engine::{
    Background, Camera, EnvironmentSource, IblSettings, Light, Mesh, OrbitCamera, PbrMaterial, Renderer, ShadingMode,
    Transform,
};
use glam::Vec3;
use tests::{close, gpu};

const SIZE: u32 = 48;

/// The backlight's illuminance (lux), travelling head-on towards the camera.
const BACKLIGHT: f32 = 3.0;

/// A double-sided quad of `material` facing the camera head-on, under a uniform environment of
/// radiance `environment` and, when `backlit`, a sun straight behind it shining towards the
/// camera; no shadows.
fn sheet(renderer: &mut Renderer, material: PbrMaterial, environment: [f32; 3], backlit: bool) -> hecs::World {
    renderer.load_environment(&EnvironmentSource::Uniform(environment), &IblSettings::default(), None).unwrap();
    renderer.settings.background = Background::Color([0.0; 3]);
    renderer.settings.shadows.enabled = false;
    let mut world = hecs::World::new();
    let quad = renderer.add_mesh(&tests::quad()).unwrap();
    world.spawn((Mesh(quad), PbrMaterial { double_sided: true, ..material }, Transform::IDENTITY));
    world.spawn((
        Camera { fov_y: 20f32.to_radians(), ..Camera::default() },
        OrbitCamera { theta: 0.0, phi: 90.0, radius: 2.0, target: Vec3::ZERO }.transform(),
    ));
    if backlit {
        world.spawn((Light::directional([1.0; 3], BACKLIGHT), Transform::looking_along(Vec3::Z)));
    }
    world
}

/// The centre pixels' mean (12 x 12, all on the quad) of `mode` in the raster frame and in a
/// 32-sample unoccluded reference of `world` under the uniform `environment`.
fn both(
    renderer: &mut Renderer,
    world: &mut hecs::World,
    mode: ShadingMode,
    environment: [f32; 3],
) -> ([f32; 3], [f32; 3]) {
    let (raster, truth) = tests::raster_and_unoccluded_reference(world, renderer, (mode, environment), 32);
    (tests::centre_mean(&raster, 12), tests::centre_mean(&truth, 12))
}

#[test]
fn a_sheet_lit_from_behind_passes_its_lambertian_share_in_both_renderers() {
    // Head-on, the light behind mirrored through the sheet is the view itself: its half vector
    // is N, the Fresnel weight 1 - F0 = 0.96. The BTDF passes 0.96 x factor x colour / pi of
    // the light's illuminance; nothing is reflected (the front is unlit).
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    let color = [1.0, 0.6, 0.2];
    let material = PbrMaterial {
        diffuse_transmission: 0.7,
        diffuse_transmission_color: color,
        ..PbrMaterial::with_factors([0.2, 0.5, 0.1], 0.0, 0.5)
    };
    let mut world = sheet(&mut renderer, material, [0.0; 3], true);
    let pi = std::f32::consts::PI;
    let expected: [f32; 3] = std::array::from_fn(|c| 0.96 * 0.7 * color[c] / pi * BACKLIGHT);
    let (raster, reference) = both(&mut renderer, &mut world, ShadingMode::Full, [0.0; 3]);
    close("raster through the sheet", raster, expected, 0.02);
    close("reference through the sheet", reference, expected, 0.03);
    // All of it is the lights' diffuse transmission.
    let (part, truth) = both(&mut renderer, &mut world, ShadingMode::DirectDiffuseTransmission, [0.0; 3]);
    close("raster direct-diffuse-transmission", part, raster, 0.005);
    close("reference direct-diffuse-transmission", truth, reference, 0.03);
    let (factor, truth) = both(&mut renderer, &mut world, ShadingMode::DiffuseTransmissionFactor, [0.0; 3]);
    close("raster diffuse-transmission-factor", factor, [0.7; 3], 0.001);
    close("reference diffuse-transmission-factor", truth, [0.7; 3], 0.001);
    let (tint, truth) = both(&mut renderer, &mut world, ShadingMode::DiffuseTransmissionColor, [0.0; 3]);
    close("raster diffuse-transmission-color", tint, color, 0.001);
    close("reference diffuse-transmission-color", truth, color, 0.001);

    // The transmission takes precedence: a sheet that transmits wholly (specularly) passes
    // nothing diffusely.
    let glass = PbrMaterial { transmission: 1.0, ..material };
    let mut world = sheet(&mut renderer, glass, [0.0; 3], true);
    let (raster, reference) = both(&mut renderer, &mut world, ShadingMode::DiffuseTransmission, [0.0; 3]);
    close("raster under the transmission", raster, [0.0; 3], 1e-4);
    close("reference under the transmission", reference, [0.0; 3], 1e-4);

    // A volume absorbs it over its thickness (the raster path's estimate: the material's
    // thickness, 0.5; its medium keeps (0.5, 0.7, 0.9) over 0.25, so the square over 0.5).
    let attenuation = [0.5, 0.7, 0.9];
    let volume = PbrMaterial { thickness: 0.5, attenuation_distance: 0.25, attenuation_color: attenuation, ..material };
    let mut world = sheet(&mut renderer, volume, [0.0; 3], true);
    renderer.settings.mode = ShadingMode::Full;
    let raster = tests::centre_mean(&engine::render_image(&mut world, &mut renderer).unwrap(), 12);
    let absorbed: [f32; 3] = std::array::from_fn(|c| expected[c] * attenuation[c] * attenuation[c]);
    close("raster through an absorbing volume", raster, absorbed, 0.02);
}

#[test]
fn a_white_sheet_under_a_white_sky_stays_white_whatever_it_transmits() {
    // White furnace: a white dielectric sheet (base and transmission colour white, no metal)
    // under a uniform environment of radiance 1 reflects and transmits towards the viewer, from
    // both of its sides, all the light its lobes do not lose. The diffuse transmission only moves
    // diffuse light from one side to the other, so every factor gives the opaque sheet's
    // radiance: 1 less what the GGX lobe's single scattering loses. The bound: within 1% in
    // the raster path (its split sum gives the diffuse lobes what the specular reflects not, so
    // it loses nothing), within 3% and never above 1.01 in the reference (measured at roughness
    // 0.5, head-on, 32 samples: 0.991, 0.997 and 1.001 for the three factors).
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    let mut report = String::new();
    for factor in [0.0, 0.5, 1.0] {
        let material = PbrMaterial { diffuse_transmission: factor, ..PbrMaterial::with_factors([1.0; 3], 0.0, 0.5) };
        let mut world = sheet(&mut renderer, material, [1.0; 3], false);
        let (raster, reference) = both(&mut renderer, &mut world, ShadingMode::Full, [1.0; 3]);
        report += &format!("factor {factor}: raster {raster:?}, reference {reference:?}\n");
        close(&format!("raster, factor {factor}\n{report}"), raster, [1.0; 3], 0.01);
        close(&format!("reference, factor {factor}\n{report}"), reference, [1.0; 3], 0.03);
        assert!(reference.iter().all(|&c| c <= 1.0 + 0.01), "the reference gains energy:\n{report}");
    }
    eprintln!("{report}");
}

#[test]
fn with_diffuse_transmission_the_parts_still_add_up_to_the_image() {
    let Some(gpu) = gpu() else { return };
    let Some(assets) = tests::assets_dir() else { return };
    // Enough pixels on the sphere for the sums' check (over a thousand).
    let mut renderer = Renderer::new(gpu, 64, 64).unwrap();
    let leaf = PbrMaterial {
        diffuse_transmission: 0.8,
        diffuse_transmission_color: [0.9, 0.7, 0.2],
        ..PbrMaterial::with_factors([0.1, 0.4, 0.05], 0.0, 0.5)
    };
    for (name, material) in [
        ("a thin leaf", leaf),
        (
            "a coated, sheened, partly transmissive wax volume",
            PbrMaterial {
                transmission: 0.3,
                thickness: 1.0,
                attenuation_distance: 2.0,
                attenuation_color: [0.9, 0.6, 0.4],
                clearcoat: 0.5,
                sheen_color: [0.3; 3],
                ..leaf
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
                    "direct = its diffuse, specular, coat, sheen and both transmissions",
                    Direct,
                    &[
                        DirectDiffuse,
                        DirectSpecular,
                        DirectClearcoat,
                        DirectSheen,
                        DirectTransmission,
                        DirectDiffuseTransmission,
                    ],
                ),
                (
                    "indirect = its diffuse, specular, coat, sheen and both transmissions",
                    Indirect,
                    &[IblDiffuse, IblSpecular, IblClearcoat, IblSheen, IblTransmission, IblDiffuseTransmission],
                ),
                (
                    "diffuse-transmission = direct-diffuse-transmission + ibl-diffuse-transmission",
                    DiffuseTransmission,
                    &[DirectDiffuseTransmission, IblDiffuseTransmission],
                ),
            ],
        );
        tests::assert_not_black(
            &images,
            name,
            &[DirectDiffuseTransmission, IblDiffuseTransmission, DiffuseTransmissionFactor, DiffuseTransmissionColor],
        );
    }
}

#[test]
fn beside_a_transmission_the_environment_behind_lights_the_diffuse_transmission_in_both_renderers() {
    // Half transmissive (a thin wall seeing the black background behind) and diffusely
    // transmitting, under a white environment: the diffuse transmission's part is the
    // environment's irradiance about -N in the raster path, and in the reference's unoccluded
    // model the environment sampled behind (not the background the transmission sees).
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    let material = PbrMaterial {
        transmission: 0.5,
        diffuse_transmission: 0.6,
        diffuse_transmission_color: [1.0, 0.6, 0.2],
        ..PbrMaterial::with_factors([0.2, 0.5, 0.1], 0.0, 0.5)
    };
    let mut world = sheet(&mut renderer, material, [1.0; 3], false);
    let (raster, reference) = both(&mut renderer, &mut world, ShadingMode::IblDiffuseTransmission, [1.0; 3]);
    // (1 - transmission) x factor x colour x what the specular leaves (about 0.95 here).
    assert!(raster[0] > 0.5 * 0.6 * 0.9 && raster[0] < 0.5 * 0.6, "raster {raster:?}");
    close("the reference's diffuse transmission beside a transmission", reference, raster, 0.05);
}
