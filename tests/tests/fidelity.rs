//! How far the raster path is from the reference renderer on the same scene: the 7x7 sphere grid
//! under two panoramas, DamagedHelmet under one and the material extensions' grids (clear coat;
//! specular and IOR; anisotropy; iridescence; sheen; transmission; diffuse transmission) under the
//! beach, small images, each asserting mean FLIP <= 0.05 (the transmission grid: its measured
//! 0.097, bounded at 0.105) and printing its numbers. The raster side has multiple-scattering compensation off:
//! the reference computes single scattering, which is what the split sum approximates (the
//! compensation adds energy on purpose; docs/fidelity.md measures it too). The background is a
//! uniform grey, so the threshold measures the figure's shading under the panorama's light; the
//! skybox's own error (the sky read at the pixel's centre, where the reference averages its area)
//! is measured apart in docs/fidelity.md.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64};

use engine::compare::{CompareImage, compare};
use engine::reference::{Environment, Reference, ReferenceOptions};
use engine::{Camera, EnvironmentSource, FigureSource, Figures, IblSettings, Light, OrbitCamera, Renderer, Transform};
use glam::Vec3;
use tests::{assets_dir, gpu, scratch_dir};

const SIZE: u32 = 160;
/// The transmission grid's bound: its measured mean FLIP at this size and sample count (0.097),
/// and a margin. (At the 512² it is 0.069, within its 0.08: at this size the checkered
/// wall's edges, which no transmission crosses, weigh more; docs/fidelity.md.)
const TRANSMISSION_BOUND: f32 = 0.105;

/// Mean FLIP of the raster frame against a `spp`-sample reference of `figure` under `panorama`.
fn fidelity(name: &str, figure: FigureSource, panorama: &str, spp: u32) -> Option<f32> {
    let gpu = gpu()?;
    let assets = assets_dir()?;
    let source = EnvironmentSource::Panorama(assets.join("env").join(panorama));
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    renderer.load_environment(&source, &IblSettings::default(), None).unwrap();
    renderer.settings.environment.multiscatter = false;
    // The reference's unoccluded model has no shadows: neither has the raster side here, so that
    // the difference is the split sum's alone (tests/tests/shadows.rs measures the shadows).
    renderer.settings.shadows.enabled = false;
    renderer.settings.background = engine::Background::Color([0.2; 3]);
    let mut world = hecs::World::new();
    let mut figures = Figures::new(vec![figure], engine::systems::DEFAULT_FIGURE_BUDGET);
    figures.show_now(&mut world, &mut renderer, 0, None).unwrap();
    world.spawn((Light::directional([1.0; 3], 3.0), Transform::looking_along(Vec3::new(-1.0, -1.0, -1.0))));
    let half_fov = 22.5f32.to_radians();
    let orbit = OrbitCamera { theta: 0.0, phi: 90.0, radius: 1.1 / half_fov.sin(), target: Vec3::ZERO };
    world.spawn((Camera { fov_y: 2.0 * half_fov, ..Camera::default() }, orbit.transform()));

    let raster = engine::render_image(&mut world, &mut renderer).unwrap();
    let environment = Environment::load(&source).unwrap();
    let scene = engine::systems::reference_scene(&mut world, &renderer, &environment, SIZE, SIZE);
    let mut reference = Reference::new(Arc::new(scene), ReferenceOptions::unoccluded(), 1).unwrap();
    assert!(reference.add_samples(spp, &AtomicBool::new(false), &AtomicU64::new(0)));
    let truth = reference.image().to_rendered(&renderer.settings);
    let result = compare(&CompareImage::from_rendered(&truth), &CompareImage::from_rendered(&raster)).unwrap();
    eprintln!(
        "{name}: {SIZE}x{SIZE}, reference {spp} spp: mean FLIP {:.4}, p99 FLIP {:.4}, RMSE {:.4}, PSNR {:.1} dB",
        result.mean_flip, result.p99_flip, result.rmse, result.psnr
    );
    if result.mean_flip > 0.05 {
        let dir = scratch_dir("fidelity");
        raster.save_png(&dir.join(format!("{name}-raster.png"))).unwrap();
        truth.save_png(&dir.join(format!("{name}-reference.png"))).unwrap();
        result.save_heat_image(&dir.join(format!("{name}-flip.png"))).unwrap();
        eprintln!("images in {}", dir.display());
    }
    Some(result.mean_flip)
}

#[test]
fn sphere_grid_under_the_beach_is_close_to_the_reference() {
    if let Some(flip) = fidelity("grid-spiaggia", FigureSource::Grid, "spiaggia_di_mondello_1k.hdr", 64) {
        assert!(flip <= 0.05, "mean FLIP {flip}");
    }
}

#[test]
fn sphere_grid_under_the_garden_is_close_to_the_reference() {
    if let Some(flip) = fidelity("grid-garden", FigureSource::Grid, "chinese_garden_1k.hdr", 64) {
        assert!(flip <= 0.05, "mean FLIP {flip}");
    }
}

#[test]
fn damaged_helmet_is_close_to_the_reference() {
    let Some(assets) = assets_dir() else { return };
    let helmet = FigureSource::File(assets.join("models/DamagedHelmet/glTF/DamagedHelmet.gltf"));
    if let Some(flip) = fidelity("helmet-spiaggia", helmet, "spiaggia_di_mondello_1k.hdr", 48) {
        assert!(flip <= 0.05, "mean FLIP {flip}");
    }
}

#[test]
fn clearcoat_grid_is_close_to_the_reference() {
    if let Some(flip) = fidelity("clearcoat-grid", FigureSource::ClearcoatGrid, "spiaggia_di_mondello_1k.hdr", 64) {
        assert!(flip <= 0.05, "mean FLIP {flip}");
    }
}

#[test]
fn specular_grid_is_close_to_the_reference() {
    if let Some(flip) = fidelity("specular-grid", FigureSource::SpecularGrid, "spiaggia_di_mondello_1k.hdr", 64) {
        assert!(flip <= 0.05, "mean FLIP {flip}");
    }
}

#[test]
fn anisotropy_grid_is_close_to_the_reference() {
    // The lights are exact; the environment's light through a stretched lobe is taps of the
    // isotropic prefiltered map along the stretch, under the albedo of the isotropic lobe with
    // the same mean squared slope (docs/fidelity.md, "Anisotropy"): 0.049 here.
    if let Some(flip) = fidelity("anisotropy-grid", FigureSource::AnisotropyGrid, "spiaggia_di_mondello_1k.hdr", 64) {
        assert!(flip <= 0.05, "mean FLIP {flip}");
    }
}

#[test]
fn iridescence_grid_is_close_to_the_reference() {
    // The raster path takes the film's reflectance at N.V per pixel, the reference at each
    // microfacet's V.H (docs/fidelity.md, "Iridescence").
    if let Some(flip) = fidelity("iridescence-grid", FigureSource::IridescenceGrid, "spiaggia_di_mondello_1k.hdr", 64) {
        assert!(flip <= 0.05, "mean FLIP {flip}");
    }
}

#[test]
fn sheen_grid_is_close_to_the_reference() {
    // The sheen's environment light is the split sum over the Charlie-prefiltered cube, and its
    // albedo scaling the view's alone (docs/fidelity.md, "Sheen").
    if let Some(flip) = fidelity("sheen-grid", FigureSource::SheenGrid, "spiaggia_di_mondello_1k.hdr", 64) {
        assert!(flip <= 0.05, "mean FLIP {flip}");
    }
}

#[test]
fn transmission_grid_stays_within_its_measured_error() {
    // Through the panes the raster path marches the refracted ray to the pane's far side and
    // on to the wall, and reads the opaque scene's copy there at a mip as wide as the glass's
    // roughness spreads the ray over that distance, where the reference follows the light
    // through both rough interfaces and its bounces inside (docs/fidelity.md, "Transmission and
    // volume"). This bounds it where it is measured, so that it can only improve.
    if let Some(flip) = fidelity("transmission-grid", FigureSource::TransmissionGrid, "spiaggia_di_mondello_1k.hdr", 64)
    {
        assert!(flip <= TRANSMISSION_BOUND, "mean FLIP {flip}");
    }
}

#[test]
fn diffuse_transmission_grid_is_close_to_the_reference() {
    // The lights behind the sheets are exact; the environment behind is its irradiance about -N
    // under the diffuse lobe's split-sum weight, where the reference weights each direction by
    // its own Fresnel (docs/fidelity.md, "Diffuse transmission").
    let figure = FigureSource::DiffuseTransmissionGrid;
    if let Some(flip) = fidelity("diffuse-transmission-grid", figure, "spiaggia_di_mondello_1k.hdr", 64) {
        assert!(flip <= 0.05, "mean FLIP {flip}");
    }
}
