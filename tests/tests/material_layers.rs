//! The layers past the core on the render path and in the reference: `KHR_materials_ior` and
//! `KHR_materials_specular` in the dielectric's F0 and F90, `KHR_materials_clearcoat`'s coat
//! over everything, `KHR_materials_anisotropy`'s stretch and `KHR_materials_iridescence`'s thin
//! film and `KHR_materials_sheen`'s layer. Hand-computed values at a head-on pixel in both
//! renderers, the parts adding up with the coat's and the sheen's lobes and the film in them,
//! their data views, the coat's and the sheen's white furnaces, and the film's reflectance
//! against the physics it models.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64};

use engine::reference::thin_film::ThinFilm;
use engine::reference::{Environment, Reference, ReferenceOptions};
use engine::{
    Background, Camera, EnvironmentSource, IblSettings, Light, Mesh, OrbitCamera, PbrMaterial, RenderedImage, Renderer,
    ShadingMode, TextureSlot, Tonemap, Transform,
};
use glam::Vec3;
use tests::{close, gpu};

const SIZE: u32 = 64;
const PI: f32 = std::f32::consts::PI;

/// The quad's material: a dielectric of index 2 with half its specular strength, tinted, under
/// a coat of factor 0.6 and roughness 0.3.
fn layered() -> PbrMaterial {
    PbrMaterial {
        ior: 2.0,
        specular: 0.5,
        specular_color: [0.2, 0.4, 0.8],
        clearcoat: 0.6,
        clearcoat_roughness: 0.3,
        ..PbrMaterial::with_factors([0.5, 0.25, 0.1], 0.0, 0.5)
    }
}

/// The quad facing the camera head-on, lit along the view by a sun of irradiance 3, in a black
/// environment.
fn head_on(renderer: &mut Renderer, material: PbrMaterial) -> hecs::World {
    renderer.load_environment(&EnvironmentSource::Uniform([0.0; 3]), &IblSettings::default(), None).unwrap();
    renderer.settings.background = Background::Color([0.0; 3]);
    renderer.settings.shadows.enabled = false;
    let mut world = hecs::World::new();
    let mut quad = tests::quad();
    // A tangent along +U (+X), so that a normal map has a frame.
    quad.vertices.iter_mut().for_each(|v| v.tangent = [1.0, 0.0, 0.0, 1.0]);
    world.spawn((Mesh(renderer.add_mesh(&quad).unwrap()), material, Transform::IDENTITY));
    world.spawn((
        Camera { fov_y: 40f32.to_radians(), ..Camera::default() },
        OrbitCamera { theta: 0.0, phi: 90.0, radius: 2.0, target: Vec3::ZERO }.transform(),
    ));
    world.spawn((Light::directional([1.0; 3], 3.0), Transform::looking_along(Vec3::new(0.0, 0.0, -1.0))));
    world
}

/// The centre pixel of `mode` in the raster frame and in a reference of the same world.
fn both(renderer: &mut Renderer, world: &mut hecs::World, mode: ShadingMode) -> ([f32; 3], [f32; 3]) {
    renderer.settings.mode = mode;
    let raster = engine::render_image(world, renderer).unwrap();
    let environment = Environment::load(&EnvironmentSource::Uniform([0.0; 3])).unwrap();
    let scene = engine::systems::reference_scene(world, renderer, &environment, SIZE, SIZE);
    let mut reference = Reference::new(Arc::new(scene), ReferenceOptions::unoccluded(), 1).unwrap();
    assert!(reference.add_samples(4, &AtomicBool::new(false), &AtomicU64::new(0)));
    let truth = reference.image().to_rendered(&renderer.settings);
    let centre = |image: &RenderedImage| {
        let p = image.hdr_pixel(SIZE / 2, SIZE / 2);
        [p[0], p[1], p[2]]
    };
    (centre(&raster), centre(&truth))
}

#[test]
fn a_head_on_pixel_has_the_hand_computed_lobes_in_both_renderers() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    renderer.settings.tonemap = Tonemap::None;
    let m = layered();
    let mut world = head_on(&mut renderer, m);
    // Head-on, N.L = N.V = N.H = V.H = 1: every Fresnel term is its F0, D = 1 / (pi alpha^2),
    // and height-correlated Smith V = 1 / 4.
    let r = (m.ior - 1.0) / (m.ior + 1.0);
    let f0 = m.specular_color.map(|c| (r * r * c).min(1.0) * m.specular);
    let d = |roughness: f32| 1.0 / (PI * roughness.powi(4));
    let coat = m.clearcoat * 0.04;
    let e = 3.0;
    let under = 1.0 - coat;
    let expected_specular = f0.map(|f| f * d(m.roughness) * 0.25 * e * under);
    let expected_diffuse: [f32; 3] = std::array::from_fn(|c| (1.0 - f0[c]) * m.base_color[c] / PI * e * under);
    let expected_coat = [coat * d(m.clearcoat_roughness) * 0.25 * e; 3];
    for (mode, expected) in [
        (ShadingMode::DirectSpecular, expected_specular),
        (ShadingMode::DirectDiffuse, expected_diffuse),
        (ShadingMode::DirectClearcoat, expected_coat),
        (ShadingMode::ClearcoatFresnel, [coat; 3]),
        (ShadingMode::ClearcoatFactor, [m.clearcoat; 3]),
        (ShadingMode::ClearcoatRoughness, [m.clearcoat_roughness; 3]),
        (ShadingMode::SpecularWeight, [m.specular; 3]),
        (ShadingMode::SpecularColor, m.specular_color),
        (ShadingMode::Ior, [(m.ior - 1.0) / 2.0; 3]),
        (ShadingMode::ClearcoatNormal, [0.5, 0.5, 1.0]),
    ] {
        let (raster, reference) = both(&mut renderer, &mut world, mode);
        close(&format!("raster {}", mode.name()), raster, expected, 0.01);
        close(&format!("reference {}", mode.name()), reference, expected, 0.01);
    }
    // Without the coat the lobes under it keep all of their light.
    let bare = PbrMaterial { clearcoat: 0.0, ..m };
    let mut world = head_on(&mut renderer, bare);
    let (raster, reference) = both(&mut renderer, &mut world, ShadingMode::DirectSpecular);
    close("uncoated specular", raster, expected_specular.map(|v| v / under), 0.01);
    close("uncoated reference specular", reference, expected_specular.map(|v| v / under), 0.01);
    let (raster, _) = both(&mut renderer, &mut world, ShadingMode::DirectClearcoat);
    assert_eq!(raster, [0.0; 3], "no coat, no coat lobe");
}

#[test]
fn the_coat_has_its_own_normal_map_and_not_the_bases() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    // A 1x1 normal map tilted towards +U: tangent space (1, 0, 0) (G = B = 128 is 0.004).
    let tilted = renderer.add_texture(&engine::TextureData::solid([255, 128, 128, 255], false)).unwrap();
    let slot = TextureSlot { texture: Some(tilted), ..Default::default() };
    let material = PbrMaterial { clearcoat_normal_texture: slot, ..layered() };
    let mut world = head_on(&mut renderer, material);
    let (raster, reference) = both(&mut renderer, &mut world, ShadingMode::ClearcoatNormal);
    // (1, 0.004, 0.004) normalised, stored as n / 2 + 1/2: +X.
    close("raster coat normal", raster, [1.0, 0.502, 0.502], 0.01);
    close("reference coat normal", reference, [1.0, 0.502, 0.502], 0.01);
    let (raster, reference) = both(&mut renderer, &mut world, ShadingMode::ShadingNormal);
    close("raster base normal", raster, [0.5, 0.5, 1.0], 0.01);
    close("reference base normal", reference, [0.5, 0.5, 1.0], 0.01);
    // A base normal map does not tilt the coat.
    let material = PbrMaterial { normal_texture: slot, ..layered() };
    let mut world = head_on(&mut renderer, material);
    let (raster, reference) = both(&mut renderer, &mut world, ShadingMode::ClearcoatNormal);
    close("raster coat normal under a base map", raster, [0.5, 0.5, 1.0], 0.01);
    close("reference coat normal under a base map", reference, [0.5, 0.5, 1.0], 0.01);
}

/// A coated, iridescent, sheen-covered, emissive, tinted sphere under the beach and two lights:
/// the scene of the sums.
fn coated_sphere(renderer: &mut Renderer, assets: &std::path::Path) -> hecs::World {
    let source = EnvironmentSource::Panorama(assets.join("env/spiaggia_di_mondello_1k.hdr"));
    renderer.load_environment(&source, &IblSettings::default(), None).unwrap();
    renderer.settings.background = Background::Transparent;
    let mut world = hecs::World::new();
    let material = PbrMaterial {
        emissive: [0.2, 0.1, 0.05],
        clearcoat_roughness: 0.2,
        clearcoat: 0.9,
        iridescence: 0.8,
        iridescence_thickness_max: 500.0,
        sheen_color: [0.6, 0.7, 0.9],
        sheen_roughness: 0.4,
        ..layered()
    };
    world.spawn((Mesh(renderer.add_mesh(&engine::uv_sphere(1.0, 64, 32)).unwrap()), material, Transform::IDENTITY));
    world.spawn((
        Camera::default(),
        OrbitCamera { theta: 20.0, phi: 75.0, radius: 3.2, target: Vec3::ZERO }.transform(),
    ));
    world.spawn((Light::directional([1.0, 0.95, 0.9], 3.0), Transform::looking_along(Vec3::new(-0.5, -1.0, -0.6))));
    world.spawn((Light::point([0.6, 0.8, 1.0], 4.0, None), Transform::from_translation(Vec3::new(1.5, 0.5, 2.0))));
    world
}

#[test]
fn with_a_coat_a_film_and_a_sheen_the_parts_still_add_up_to_the_image() {
    let Some(gpu) = gpu() else { return };
    let Some(assets) = tests::assets_dir() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    let mut world = coated_sphere(&mut renderer, &assets);
    let images = tests::every_mode(&mut world, &mut renderer, "the coated sphere");
    use ShadingMode::*;
    let full = [
        DirectDiffuse,
        DirectSpecular,
        DirectClearcoat,
        DirectSheen,
        IblDiffuse,
        IblSpecular,
        IblClearcoat,
        IblSheen,
        Emissive,
    ];
    tests::assert_mode_sums(
        &images,
        "the coated sphere",
        &[
            ("full = direct + indirect + emissive", Full, &[Direct, Indirect, Emissive]),
            (
                "direct = its diffuse, specular, coat and sheen",
                Direct,
                &[DirectDiffuse, DirectSpecular, DirectClearcoat, DirectSheen],
            ),
            (
                "indirect = its diffuse, specular, coat and sheen",
                Indirect,
                &[IblDiffuse, IblSpecular, IblClearcoat, IblSheen],
            ),
            ("clearcoat = direct-clearcoat + ibl-clearcoat", Clearcoat, &[DirectClearcoat, IblClearcoat]),
            ("sheen = direct-sheen + ibl-sheen", Sheen, &[DirectSheen, IblSheen]),
            ("full = the eight lobes + emissive", Full, &full),
        ],
    );
    tests::assert_not_black(
        &images,
        "the coated sphere",
        &[
            DirectClearcoat,
            IblClearcoat,
            ClearcoatFresnel,
            ClearcoatFactor,
            IridescenceFresnel,
            IridescenceFactor,
            DirectSheen,
            IblSheen,
            SheenColor,
        ],
    );
}

/// A sphere of `material` under a uniform white environment, seen whole, untonemapped, on a
/// transparent background, no shadows: the white furnace. Also the environment's source.
fn white_furnace(renderer: &mut Renderer, material: PbrMaterial) -> (hecs::World, EnvironmentSource) {
    renderer.settings.tonemap = Tonemap::None;
    renderer.settings.background = Background::Transparent;
    renderer.settings.shadows.enabled = false;
    let white = EnvironmentSource::Uniform([1.0; 3]);
    renderer.load_environment(&white, &IblSettings::default(), None).unwrap();
    let mut world = hecs::World::new();
    world.spawn((Mesh(renderer.add_mesh(&engine::uv_sphere(1.0, 96, 48)).unwrap()), material, Transform::IDENTITY));
    world
        .spawn((Camera::default(), OrbitCamera { theta: 0.0, phi: 90.0, radius: 3.0, target: Vec3::ZERO }.transform()));
    (world, white)
}

#[test]
fn a_coated_white_metal_in_the_white_furnace_loses_only_what_the_coat_lobe_does() {
    // Under a uniform white environment a white metal with multiple scattering returns 1. A coat
    // of weight c (clearcoat-fresnel) keeps (1 - c) of it and reflects c E_c itself
    // (ibl-clearcoat, E_c its lobe's albedo): full = 1 - c + ibl-clearcoat at every pixel, which
    // is the specification's bound (it loses c (1 - E_c), the coat's own single-scattering
    // loss, and gains nothing). Checked within 2% in the raster frame and, on the mean, in the
    // reference.
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    let material =
        PbrMaterial { clearcoat: 1.0, clearcoat_roughness: 0.5, ..PbrMaterial::with_factors([1.0; 3], 1.0, 0.4) };
    let (mut world, white) = white_furnace(&mut renderer, material);
    let mut raster = std::collections::HashMap::new();
    let mut reference = std::collections::HashMap::new();
    let environment = Environment::load(&white).unwrap();
    for mode in [ShadingMode::Full, ShadingMode::ClearcoatFresnel, ShadingMode::IblClearcoat, ShadingMode::Clearcoat] {
        renderer.settings.mode = mode;
        raster.insert(mode, engine::render_image(&mut world, &mut renderer).unwrap());
        let scene = engine::systems::reference_scene(&mut world, &renderer, &environment, SIZE, SIZE);
        let mut r = Reference::new(Arc::new(scene), ReferenceOptions::unoccluded(), 7).unwrap();
        assert!(r.add_samples(16, &AtomicBool::new(false), &AtomicU64::new(0)));
        reference.insert(mode, r.image().to_rendered(&renderer.settings));
    }
    let (mut worst, mut lost, mut count) = (0.0f32, 0.0f32, 0);
    let (mut ref_sum, mut ref_expected) = (0.0f64, 0.0f64);
    for y in 0..SIZE {
        for x in 0..SIZE {
            let full = raster[&ShadingMode::Full].hdr_pixel(x, y);
            if full[3] < 1.0 {
                continue;
            }
            let c = raster[&ShadingMode::ClearcoatFresnel].hdr_pixel(x, y)[0];
            let coat = raster[&ShadingMode::IblClearcoat].hdr_pixel(x, y)[0];
            worst = worst.max((full[0] - (1.0 - c + coat)).abs());
            assert!(full[0] <= 1.02, "({x},{y}): {} gains energy", full[0]);
            lost = lost.max(1.0 - full[0]);
            count += 1;
            let rc = reference[&ShadingMode::ClearcoatFresnel].hdr_pixel(x, y)[0] as f64;
            ref_sum += reference[&ShadingMode::Full].hdr_pixel(x, y)[0] as f64;
            ref_expected += 1.0 - rc + reference[&ShadingMode::Clearcoat].hdr_pixel(x, y)[0] as f64;
        }
    }
    eprintln!(
        "coated white metal: largest loss {lost:.4}, largest departure from 1 - c + c E_c {worst:.4} over {count} pixels"
    );
    assert!(count > 500 && worst <= 0.02, "raster: {worst}");
    let (mean, expected) = (ref_sum / count as f64, ref_expected / count as f64);
    eprintln!("reference: mean {mean:.4}, 1 - c + c E_c {expected:.4}");
    assert!((mean - expected).abs() < 0.01 && mean <= 1.005, "reference: {mean} vs {expected}");
}

/// A white metal quad of roughness 0.5, anisotropic with `strength` along its tangent (+X)
/// turned by `rotation`, lit by a sun from `light` (towards the light).
fn brushed(renderer: &mut Renderer, (strength, rotation): (f32, f32), light: Vec3) -> hecs::World {
    let material = PbrMaterial {
        anisotropy_strength: strength,
        anisotropy_rotation: rotation,
        ..PbrMaterial::with_factors([1.0; 3], 1.0, 0.5)
    };
    let mut world = head_on(renderer, material);
    let sun: Vec<hecs::Entity> = world.query::<(hecs::Entity, &Light)>().iter().map(|(e, _)| e).collect();
    for e in sun {
        world.despawn(e).unwrap();
    }
    world.spawn((Light::directional([1.0; 3], 3.0), Transform::looking_along(-light)));
    world
}

#[test]
fn the_anisotropic_lobe_is_stretched_along_its_direction_in_both_renderers() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    renderer.settings.tonemap = Tonemap::None;
    // Single scattering: the reference's multiple-scattering lobe reflects a metal's lights too,
    // where the raster path's compensation is the environment's.
    renderer.settings.environment.multiscatter = false;
    // Head-on (H = N): D = 1 / (pi alpha_t alpha_b), alpha_b = 0.5^2, alpha_t = mix(alpha_b, 1,
    // 0.8^2); V = 1/4; F = 1 (a white metal).
    let (ab, strength) = (0.25f32, 0.8f32);
    let at = ab + (1.0 - ab) * strength * strength;
    let d = 1.0 / (PI * at * ab);
    let mut world = brushed(&mut renderer, (strength, 0.0), Vec3::Z);
    for (mode, expected) in [
        (ShadingMode::Distribution, [d; 3]),
        (ShadingMode::DirectSpecular, [d * 0.25 * 3.0; 3]),
        (ShadingMode::AnisotropyStrength, [strength; 3]),
        (ShadingMode::AnisotropyDirection, [1.0, 0.5, 0.5]),
    ] {
        let (raster, reference) = both(&mut renderer, &mut world, mode);
        close(&format!("raster {}", mode.name()), raster, expected, 0.01);
        close(&format!("reference {}", mode.name()), reference, expected, 0.01);
    }
    // A quarter turn puts the direction along the bitangent (+Y).
    let mut world = brushed(&mut renderer, (strength, PI / 2.0), Vec3::Z);
    let (raster, reference) = both(&mut renderer, &mut world, ShadingMode::AnisotropyDirection);
    close("raster turned direction", raster, [0.5, 1.0, 0.5], 0.01);
    close("reference turned direction", reference, [0.5, 1.0, 0.5], 0.01);
    // A light tilted along the direction keeps more of its highlight than one tilted across it,
    // by the same D in both renderers.
    let tilt = 25f32.to_radians();
    let mut along = brushed(&mut renderer, (strength, 0.0), Vec3::new(tilt.sin(), 0.0, tilt.cos()));
    let (d_along, ref_along) = both(&mut renderer, &mut along, ShadingMode::Distribution);
    let mut across = brushed(&mut renderer, (strength, 0.0), Vec3::new(0.0, tilt.sin(), tilt.cos()));
    let (d_across, ref_across) = both(&mut renderer, &mut across, ShadingMode::Distribution);
    close("D tilted along", d_along, ref_along, 0.02);
    close("D tilted across", d_across, ref_across, 0.02);
    assert!(d_along[0] > 2.0 * d_across[0], "stretched along t: {d_along:?} vs {d_across:?}");
    // Isotropic (strength 0) the two tilts are alike: within 6%, since the centre pixel's view
    // is half a pixel off the axis in both directions, which moves H by 0.15 degrees where D
    // falls 7% a degree.
    let mut iso_along = brushed(&mut renderer, (0.0, 0.0), Vec3::new(tilt.sin(), 0.0, tilt.cos()));
    let mut iso_across = brushed(&mut renderer, (0.0, 0.0), Vec3::new(0.0, tilt.sin(), tilt.cos()));
    let (a, _) = both(&mut renderer, &mut iso_along, ShadingMode::Distribution);
    let (b, _) = both(&mut renderer, &mut iso_across, ShadingMode::Distribution);
    close("isotropic tilts", a, b, 0.06);
}

/// A film of factor 0.7, index 1.35 and 420 nm over a half-metallic base.
fn filmed() -> PbrMaterial {
    PbrMaterial {
        iridescence: 0.7,
        iridescence_ior: 1.35,
        iridescence_thickness_max: 420.0,
        ..PbrMaterial::with_factors([0.5, 0.25, 0.1], 0.5, 0.5)
    }
}

/// The film's reflectance the reference computes (f64, `reference::thin_film`), at `cos`.
fn film_reflectance(m: &PbrMaterial, thickness: f32, cos: f64) -> [f32; 3] {
    let f0 = glam::DVec3::from(m.base_color[..3].try_into().map(|c: [f32; 3]| c.map(f64::from)).unwrap())
        .lerp(glam::DVec3::splat(0.04), 1.0 - m.metallic as f64);
    let film = ThinFilm { factor: m.iridescence as f64, ior: m.iridescence_ior as f64, thickness: thickness as f64 };
    film.reflectance(cos, f0).as_vec3().to_array()
}

#[test]
fn a_head_on_pixel_has_the_films_fresnel_in_both_renderers() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    renderer.settings.tonemap = Tonemap::None;
    let m = filmed();
    let mut world = head_on(&mut renderer, m);
    // Head-on, V.H = N.V = 1: the raster path's film (at N.V) and the reference's (at V.H) are
    // the same, F = mix(F0, film, factor), D = 1 / (pi alpha^2), V = 1/4, under a sun of 3.
    let film = film_reflectance(&m, m.iridescence_thickness_max, 1.0);
    let f0: [f32; 3] = std::array::from_fn(|c| 0.04 + (m.base_color[c] - 0.04) * m.metallic);
    let f: [f32; 3] = std::array::from_fn(|c| f0[c] + (film[c] - f0[c]) * m.iridescence);
    assert!((0..3).any(|c| (film[c] - f0[c]).abs() > 0.05), "the film changes the Fresnel term: {film:?}");
    let d = 1.0 / (PI * m.roughness.powi(4));
    let expected_diffuse: [f32; 3] =
        std::array::from_fn(|c| (1.0 - f[c]) * (1.0 - m.metallic) * m.base_color[c] / PI * 3.0);
    for (mode, expected) in [
        (ShadingMode::IridescenceFresnel, film),
        (ShadingMode::Fresnel, f),
        (ShadingMode::DirectSpecular, f.map(|f| f * d * 0.25 * 3.0)),
        (ShadingMode::DirectDiffuse, expected_diffuse),
        (ShadingMode::IridescenceFactor, [m.iridescence; 3]),
        (ShadingMode::IridescenceThickness, [m.iridescence_thickness_max / 1000.0; 3]),
    ] {
        let (raster, reference) = both(&mut renderer, &mut world, mode);
        close(&format!("raster {}", mode.name()), raster, expected, 0.01);
        close(&format!("reference {}", mode.name()), reference, expected, 0.01);
    }
    // The textures: the factor times R, the thickness from the minimum to the maximum by G.
    let texel = renderer.add_texture(&engine::TextureData::solid([128, 64, 0, 255], false)).unwrap();
    let slot = TextureSlot { texture: Some(texel), ..Default::default() };
    let textured = PbrMaterial {
        iridescence_texture: slot,
        iridescence_thickness_texture: slot,
        iridescence_thickness_min: 200.0,
        ..m
    };
    let mut world = head_on(&mut renderer, textured);
    let thickness = 200.0 + (m.iridescence_thickness_max - 200.0) * 64.0 / 255.0;
    for (mode, expected) in [
        (ShadingMode::IridescenceFactor, [m.iridescence * 128.0 / 255.0; 3]),
        (ShadingMode::IridescenceThickness, [thickness / 1000.0; 3]),
        (ShadingMode::IridescenceFresnel, film_reflectance(&m, thickness, 1.0)),
    ] {
        let (raster, reference) = both(&mut renderer, &mut world, mode);
        close(&format!("raster textured {}", mode.name()), raster, expected, 0.01);
        close(&format!("reference textured {}", mode.name()), reference, expected, 0.01);
    }
}

#[test]
fn the_films_reflectance_has_the_physics_of_thin_film_interference() {
    let base = glam::DVec3::splat(0.0963); // ((1.9 - 1) / (1.9 + 1))^2: a glass of index 1.9.
    let film = |ior: f64, thickness: f64| ThinFilm { factor: 1.0, ior, thickness };
    // Thinning to nothing, the film leaves the base's own reflectance. (Head-on only: off it, the
    // interfaces' Schlick reflectances keep a grazing term even between equal indices, so the
    // specification's formula does not quite reach the base's Fresnel; and it clamps R12 R23 to
    // at least 1e-5, whose square root leaves a 0.3% interference amplitude. The renderers mix
    // the film out where its thickness is 0.)
    let thin = film(1.4, 1e-4).reflectance(1.0, base);
    assert!((thin - base).abs().max_element() < 0.01, "{thin} vs {base}");
    // Far thicker than the light's coherence length, the interference averages out: what is
    // left is the two interfaces' incoherent sum, R12 + T^2 R23 / (1 - R12 R23).
    let (n1, n2) = (1.4f64, 1.9f64);
    let r12 = ((n1 - 1.0) / (n1 + 1.0)).powi(2);
    let r23 = ((n2 - n1) / (n2 + n1)).powi(2);
    let incoherent = r12 + (1.0 - r12).powi(2) * r23 / (1.0 - r12 * r23);
    let thick = film(n1, 50_000.0).reflectance(1.0, base);
    assert!((thick - glam::DVec3::splat(incoherent)).abs().max_element() < 1e-4, "{thick} vs {incoherent}");
    // A quarter-wave anti-reflection coating for green (index sqrt(1.9), 550 nm / 4n thick)
    // cancels the glass's reflection at the middle of the spectrum and leaves its ends: dark, and
    // blue-violet, as coated lenses are (measured: (0, 0.002, 0.017); the red end's residue is
    // outside the sRGB gamut beside the blue and clamps to 0).
    let n = 1.9f64.sqrt();
    let coated = film(n, 550.0 / (4.0 * n)).reflectance(1.0, base);
    assert!(coated.y < 0.01 && coated.z > 2.0 * coated.y, "{coated}");
    assert!(coated.max_element() < base.x, "{coated} reflects less than the bare glass");
    // No thickness, no film: the Fresnel term is the material's own.
    let f = glam::DVec3::new(0.2, 0.3, 0.4);
    assert_eq!(film(1.3, 0.0).mix(f, 0.8, base), f);
}

/// A sheen of colour (0.8, 0.5, 0.3) and roughness 1 over a dark red dielectric, seen head-on
/// and lit by a sun 60 degrees from the normal.
fn velvet(renderer: &mut Renderer) -> (PbrMaterial, hecs::World) {
    let material = PbrMaterial {
        sheen_color: [0.8, 0.5, 0.3],
        sheen_roughness: 1.0,
        ..PbrMaterial::with_factors([0.3, 0.05, 0.05], 0.0, 0.7)
    };
    let mut world = head_on(renderer, material);
    let sun: Vec<hecs::Entity> = world.query::<(hecs::Entity, &Light)>().iter().map(|(e, _)| e).collect();
    for e in sun {
        world.despawn(e).unwrap();
    }
    let towards = Vec3::new(60f32.to_radians().sin(), 0.0, 60f32.to_radians().cos());
    world.spawn((Light::directional([1.0; 3], 3.0), Transform::looking_along(-towards)));
    (material, world)
}

#[test]
fn a_sheen_has_its_charlie_lobe_and_scales_the_base_in_both_renderers() {
    use engine::reference::sheen;
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    renderer.settings.tonemap = Tonemap::None;
    let (m, mut world) = velvet(&mut renderer);
    // V = N, L 60 degrees off: N.L = 1/2, H 30 degrees off N. At roughness 1 (alpha 1) the
    // Charlie D is (2 + 1) sin(30 deg) / 2pi; V is the specification's fit at (1, 1/2).
    let d = 3.0 * 0.5 / (2.0 * PI);
    let v = sheen::v_sheen(1.0, 0.5, 1.0) as f32;
    let (e, n_dot_l) = (3.0, 0.5);
    let expected_sheen = m.sheen_color.map(|c| c * d * v * n_dot_l * e);
    // The base keeps min(1 - max(colour) E(N.V), 1 - max(colour) E(N.L)) of the light's.
    let albedo = |cos: f64| sheen::albedo(cos, 1.0) as f32;
    let scaling = (1.0 - 0.8 * albedo(1.0)).min(1.0 - 0.8 * albedo(0.5));
    assert!(scaling < 0.85, "the sheen takes a visible share: {scaling}");
    // Lambert under the dielectric's Schlick F at V.H = cos 30 degrees.
    let f = 0.04 + 0.96 * (1.0 - 30f32.to_radians().cos()).powi(5);
    let expected_diffuse = m.base_color.map(|b| (1.0 - f) * b / PI * n_dot_l * e * scaling);
    for (mode, expected, tolerance) in [
        (ShadingMode::DirectSheen, expected_sheen, 0.01),
        (ShadingMode::DirectDiffuse, [expected_diffuse[0], expected_diffuse[1], expected_diffuse[2]], 0.02),
        (ShadingMode::SheenScaling, [1.0 - 0.8 * albedo(1.0); 3], 0.02),
        (ShadingMode::SheenColor, m.sheen_color, 0.01),
        (ShadingMode::SheenRoughness, [1.0; 3], 0.01),
    ] {
        let (raster, reference) = both(&mut renderer, &mut world, mode);
        close(&format!("raster {}", mode.name()), raster, expected, tolerance);
        close(&format!("reference {}", mode.name()), reference, expected, tolerance);
    }
    // Without a sheen the base keeps all of its light, and there is no sheen lobe.
    let bare = PbrMaterial { sheen_color: [0.0; 3], ..m };
    let mut world = head_on(&mut renderer, bare);
    let (raster, _) = both(&mut renderer, &mut world, ShadingMode::DirectSheen);
    assert_eq!(raster, [0.0; 3], "no sheen, no sheen lobe");
    let (raster, _) = both(&mut renderer, &mut world, ShadingMode::SheenScaling);
    assert_eq!(raster, [1.0; 3], "no sheen, nothing taken");
}

#[test]
fn a_white_sheen_over_a_white_metal_in_the_white_furnace_gains_nothing() {
    // A white metal with multiple scattering returns all of a white environment's light. Under a
    // white sheen, the raster path's environment light is E(v) (the sheen's) + (1 - E(v)) (what
    // it leaves the metal): 1 at every pixel, the same E in both terms. The specification's
    // scaling, min(1 - E(v), 1 - E(l)) per direction, which the reference takes, can only lose:
    // at most 1, less by what the light's side takes beyond the view's.
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    let material =
        PbrMaterial { sheen_color: [1.0; 3], sheen_roughness: 0.5, ..PbrMaterial::with_factors([1.0; 3], 1.0, 0.4) };
    let (mut world, white) = white_furnace(&mut renderer, material);
    renderer.settings.mode = ShadingMode::Full;
    let raster = engine::render_image(&mut world, &mut renderer).unwrap();
    let environment = Environment::load(&white).unwrap();
    let scene = engine::systems::reference_scene(&mut world, &renderer, &environment, SIZE, SIZE);
    let mut r = Reference::new(Arc::new(scene), ReferenceOptions::unoccluded(), 7).unwrap();
    assert!(r.add_samples(16, &AtomicBool::new(false), &AtomicU64::new(0)));
    let reference = r.image().to_rendered(&renderer.settings);
    let (mut worst, mut count, mut ref_sum) = (0.0f32, 0, 0.0f64);
    for y in 0..SIZE {
        for x in 0..SIZE {
            let full = raster.hdr_pixel(x, y);
            if full[3] < 1.0 {
                continue;
            }
            worst = worst.max((full[0] - 1.0).abs());
            count += 1;
            ref_sum += reference.hdr_pixel(x, y)[0] as f64;
        }
    }
    let mean = ref_sum / count as f64;
    eprintln!("white sheen over a white metal: raster departs from 1 by at most {worst:.4}; reference mean {mean:.4}");
    assert!(count > 500 && worst <= 0.02, "raster: {worst}");
    assert!(mean <= 1.005 && mean > 0.9, "reference: {mean}");
}
