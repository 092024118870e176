//! The shading modes on the real render path: every mode renders without a validation error, the
//! additive parts add up to the image in linear HDR, and the data views show the values they name.

use engine::{
    Background, Camera, Display, Light, Mesh, OrbitCamera, PbrMaterial, RenderedImage, Renderer, ShadingMode, Transform,
};
use glam::Vec3;
use tests::{assert_sums, covered, gpu};

const SIZE: u32 = 128;

/// The largest channel over the covered pixels.
fn peak(image: &RenderedImage) -> f32 {
    covered(&[image])
        .iter()
        .map(|&(x, y)| image.hdr_pixel(x, y)[..3].iter().copied().fold(0.0, f32::max))
        .fold(0.0, f32::max)
}

/// DamagedHelmet (every texture slot, a normal map, emission) under the beach panorama, a sun
/// and a point light, on a transparent background.
fn helmet_scene(renderer: &mut Renderer, assets: &std::path::Path) -> hecs::World {
    let source = engine::EnvironmentSource::Panorama(assets.join("env/spiaggia_di_mondello_1k.hdr"));
    renderer.load_environment(&source, &engine::IblSettings::default(), None).unwrap();
    renderer.settings.background = Background::Transparent;
    let mut world = hecs::World::new();
    let model =
        engine::load_model(renderer, &mut world, &assets.join("models/DamagedHelmet/glTF/DamagedHelmet.gltf")).unwrap();
    let (lo, hi) = model.bounds.unwrap();
    let (centre, radius) = ((lo + hi) * 0.5, (hi - lo).length() * 0.5);
    world.spawn((
        Camera::default(),
        OrbitCamera { theta: 30.0, phi: 80.0, radius: radius * 2.6, target: centre }.transform(),
    ));
    // Two lights, so that the direct parts sum over more than one.
    world.spawn((Light::directional([1.0, 0.95, 0.9], 3.0), Transform::looking_along(Vec3::new(-0.5, -1.0, -0.6))));
    world.spawn((
        Light::point([0.6, 0.8, 1.0], 4.0, None),
        Transform::from_translation(centre + Vec3::new(1.5, 0.5, 2.0)),
    ));
    world
}

#[test]
fn every_mode_renders_and_the_parts_add_up_to_the_image() {
    let Some(gpu) = gpu() else { return };
    let Some(assets) = tests::assets_dir() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    let mut world = helmet_scene(&mut renderer, &assets);

    // Nothing a mode shows is negative or undefined.
    let images = tests::every_mode(&mut world, &mut renderer, "the helmet");
    let get = |m: ShadingMode| &images[&m];
    use ShadingMode::*;
    let n = assert_sums(
        "full = direct + indirect + emissive",
        get(Full),
        &[get(Direct), get(Indirect), get(Emissive)],
        0.005,
    );
    assert_sums(
        "direct = direct-diffuse + direct-specular",
        get(Direct),
        &[get(DirectDiffuse), get(DirectSpecular)],
        0.005,
    );
    assert_sums("indirect = ibl-diffuse + ibl-specular", get(Indirect), &[get(IblDiffuse), get(IblSpecular)], 0.005);
    assert_sums(
        "full = the four lobes + emissive",
        get(Full),
        &[get(DirectDiffuse), get(DirectSpecular), get(IblDiffuse), get(IblSpecular), get(Emissive)],
        0.005,
    );
    eprintln!("sums hold at {n} covered pixels");
    // Each part is there: none of the sums above holds because a term is zero.
    for mode in
        [Direct, Indirect, Emissive, DirectDiffuse, DirectSpecular, IblDiffuse, IblSpecular, Distribution, Prefiltered]
    {
        assert!(peak(get(mode)) > 0.01, "mode {} is black", mode.name());
    }
    // Factors in [0, 1] stay there.
    for mode in ShadingMode::ALL.into_iter().filter(|m| m.display() == Display::Raw) {
        assert!(peak(get(mode)) <= 1.0 + 1e-3, "mode {} exceeds 1: {}", mode.name(), peak(get(mode)));
    }
    // Unit vectors stored as v / 2 + 1/2 have length 1 once decoded. Each fragment's is; MSAA's
    // resolve averages the samples of a pixel, and at 128² the helmet puts several triangles
    // (with hard edges) into many pixels, so only most pixels keep length 1.
    for mode in [GeometricNormal, ShadingNormal, Tangent] {
        let image = get(mode);
        let mut lengths: Vec<f32> = covered(&[image])
            .iter()
            .map(|&(x, y)| {
                let p = image.hdr_pixel(x, y);
                (Vec3::new(p[0], p[1], p[2]) * 2.0 - Vec3::ONE).length()
            })
            .collect();
        lengths.sort_by(f32::total_cmp);
        let (median, top) = (lengths[lengths.len() / 2], lengths[lengths.len() - 1]);
        assert!(median > 0.99 && top < 1.01, "mode {}: median length {median}, largest {top}", mode.name());
    }
}

#[test]
fn data_views_show_the_material_values() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    renderer.settings.background = Background::Color([0.3, 0.6, 0.9]);
    // A quad facing +Z, UV (0,0) at the top left, with a 2x2 base colour texture read nearest.
    let quad = tests::quad();
    let texels: [[u8; 4]; 4] = [[200, 30, 60, 255], [20, 180, 90, 255], [90, 90, 220, 255], [250, 240, 10, 255]];
    let texture = renderer.add_texture(&engine::TextureData::new(2, 2, texels.concat(), true)).unwrap();
    let nearest = tests::NEAREST;
    let material = PbrMaterial {
        metallic: 0.25,
        roughness: 0.75,
        base_color_texture: engine::TextureSlot { texture: Some(texture), sampler: nearest, ..Default::default() },
        ..PbrMaterial::default()
    };
    let mut world = hecs::World::new();
    world.spawn((Mesh(renderer.add_mesh(&quad).unwrap()), material, Transform::IDENTITY));
    world.spawn((
        Camera { fov_y: 60f32.to_radians(), ..Camera::default() },
        OrbitCamera { theta: 0.0, phi: 90.0, radius: 2.0, target: Vec3::ZERO }.transform(),
    ));
    world.spawn((Light::directional([1.0; 3], 3.0), Transform::looking_along(Vec3::new(0.0, 0.0, -1.0))));
    // Probe pixels, one in each quadrant of the texture.
    let probes = [(32, 32, 0), (96, 32, 1), (32, 96, 2), (96, 96, 3)];

    renderer.settings.mode = ShadingMode::BaseColor;
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    for (x, y, t) in probes {
        let expected = texels[t].map(|c| engine::color::srgb_to_linear(c as f32 / 255.0));
        let hdr = image.hdr_pixel(x, y);
        for c in 0..3 {
            assert!(
                (hdr[c] - expected[c]).abs() < 2e-3,
                "base colour at ({x},{y}) channel {c}: {} vs {}",
                hdr[c],
                expected[c]
            );
        }
        // Shown as a texture is: the PNG holds the texel's own bytes.
        let ldr = image.ldr_pixel(x, y);
        for c in 0..3 {
            assert!(
                (ldr[c] as i32 - texels[t][c] as i32).abs() <= 1,
                "base colour PNG at ({x},{y}): {ldr:?} vs {:?}",
                texels[t]
            );
        }
    }
    // Behind a data view the background is black, not the sky.
    assert_eq!(image.ldr_pixel(1, 1), [0, 0, 0, 255]);

    // Raw values: the PNG holds value x 255, whatever the tone curve and exposure.
    renderer.settings.exposure_ev = 2.0;
    renderer.settings.tonemap = engine::Tonemap::Agx;
    for (mode, value) in [
        (ShadingMode::Metallic, 0.25),
        (ShadingMode::Roughness, 0.75),
        (ShadingMode::Alpha, 1.0),
        (ShadingMode::NDotL, 1.0),
    ] {
        renderer.settings.mode = mode;
        let image = engine::render_image(&mut world, &mut renderer).unwrap();
        let expected = (value * 255.0f32).round() as i32;
        for (x, y, _) in probes {
            let ldr = image.ldr_pixel(x, y);
            assert!((ldr[0] as i32 - expected).abs() <= 1, "{} PNG at ({x},{y}): {ldr:?} vs {expected}", mode.name());
            assert!((image.hdr_pixel(x, y)[0] - value).abs() < 2e-3, "{} EXR at ({x},{y})", mode.name());
        }
    }
    // The shading normal of a flat quad facing the camera is +Z: (0.5, 0.5, 1) stored.
    renderer.settings.mode = ShadingMode::ShadingNormal;
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    let p = image.hdr_pixel(64, 64);
    assert!((p[0] - 0.5).abs() < 2e-3 && (p[1] - 0.5).abs() < 2e-3 && (p[2] - 1.0).abs() < 2e-3, "{p:?}");
}

#[test]
fn mode_names_are_unique_and_listed_one_per_line() {
    let names: std::collections::BTreeSet<&str> = ShadingMode::ALL.iter().map(|m| m.name()).collect();
    assert_eq!(names.len(), ShadingMode::ALL.len());
    let listing = ShadingMode::listing();
    assert_eq!(listing.lines().count(), ShadingMode::ALL.len());
    for mode in ShadingMode::ALL {
        assert_eq!(ShadingMode::from_name(mode.name()), Some(mode));
        assert!(
            listing.lines().any(|l| l.split_whitespace().next() == Some(mode.name()) && l.contains(mode.description()))
        );
    }
}

#[test]
fn a_wipe_shows_each_side_as_its_own_settings_would() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    let mut world = hecs::World::new();
    let mesh = renderer.add_mesh(&engine::uv_sphere(1.0, 48, 24)).unwrap();
    world.spawn((Mesh(mesh), PbrMaterial::with_factors([0.9, 0.5, 0.2], 0.3, 0.4), Transform::IDENTITY));
    world
        .spawn((Camera::default(), OrbitCamera { theta: 0.0, phi: 90.0, radius: 3.0, target: Vec3::ZERO }.transform()));
    world.spawn((Light::directional([1.0; 3], 3.0), Transform::looking_along(Vec3::new(-1.0, -0.5, -1.0))));
    let mut render = |settings: engine::RenderSettings| {
        renderer.settings = settings;
        engine::render_image(&mut world, &mut renderer).unwrap()
    };
    let base = engine::RenderSettings::default();
    let other = engine::RenderSettings {
        mode: ShadingMode::DirectSpecular,
        visibility: engine::Visibility::SchlickGgx,
        diffuse: engine::Diffuse::Burley,
        tonemap: engine::Tonemap::Agx,
        ..base
    };
    let left = render(base);
    let right = render(other);
    let wipe = engine::Wipe { split: 0.25, ..engine::Wipe::like(&other) };
    let wiped = render(engine::RenderSettings { wipe: Some(wipe), ..base });
    let split = (0.25 * SIZE as f32) as u32;
    let (mut differ, mut checked) = (0, 0);
    for y in 0..SIZE {
        for x in (0..SIZE).filter(|&x| x != split) {
            let expected = if x < split { &left } else { &right };
            assert_eq!(wiped.hdr_pixel(x, y), expected.hdr_pixel(x, y), "HDR at ({x},{y})");
            assert_eq!(wiped.ldr_pixel(x, y), expected.ldr_pixel(x, y), "PNG at ({x},{y})");
            differ += usize::from(left.ldr_pixel(x, y) != right.ldr_pixel(x, y));
            checked += 1;
        }
        // The split is drawn as a white line.
        assert_eq!(wiped.ldr_pixel(split, y), [255; 4], "split at row {y}");
    }
    assert!(differ > checked / 10, "the two sides hardly differ ({differ} of {checked} pixels)");
    // A data view on one side has black behind the figure there; the other side keeps its sky.
    let data = engine::Wipe { split: 0.5, mode: ShadingMode::BaseColor, ..engine::Wipe::like(&base) };
    let wiped = render(engine::RenderSettings { wipe: Some(data), ..base });
    assert_eq!(wiped.ldr_pixel(SIZE - 2, 1), [0, 0, 0, 255], "no sky behind the base-colour side");
    assert_eq!(wiped.ldr_pixel(1, 1), left.ldr_pixel(1, 1), "the sky on the full side");
    // And the other way round.
    let data_left =
        engine::RenderSettings { mode: ShadingMode::BaseColor, wipe: Some(engine::Wipe::like(&base)), ..base };
    let wiped = render(data_left);
    assert_eq!(wiped.ldr_pixel(1, 1), [0, 0, 0, 255]);
    assert_eq!(wiped.ldr_pixel(SIZE - 2, 1), left.ldr_pixel(SIZE - 2, 1));
}

/// Without a wipe the passes run variants whose settings are constants (the PBR pass: the mode,
/// the visibility term, the diffuse lobe, multiscatter; the tonemap pass: the curve, the display,
/// the background); with one, variants that read them per pixel. A wipe whose split is past the
/// right edge, with the same settings on both sides, must give the image of no wipe, for every
/// background, every curve, every way of displaying values and each shading setting.
#[test]
fn the_frame_variants_agree_with_the_per_pixel_ones() {
    let Some(gpu) = gpu() else { return };
    let Some(assets) = tests::assets_dir() else { return };
    let mut renderer = Renderer::new(gpu, 64, 64).unwrap();
    let mut world = hecs::World::new();
    let mesh = renderer.add_mesh(&engine::uv_sphere(0.6, 32, 16)).unwrap();
    world.spawn((Mesh(mesh), PbrMaterial::with_factors([0.9, 0.5, 0.2], 0.3, 0.4), Transform::IDENTITY));
    world
        .spawn((Camera::default(), OrbitCamera { theta: 0.0, phi: 90.0, radius: 3.0, target: Vec3::ZERO }.transform()));
    world.spawn((Light::directional([1.0; 3], 3.0), Transform::looking_along(Vec3::new(-1.0, -0.5, -1.0))));
    let mut compare = |renderer: &mut Renderer, settings: engine::RenderSettings, label: &str| {
        renderer.settings = settings;
        let plain = engine::render_image(&mut world, renderer).unwrap();
        let wipe = engine::Wipe { split: 1.0, ..engine::Wipe::like(&settings) };
        renderer.settings = engine::RenderSettings { wipe: Some(wipe), ..settings };
        let wiped = engine::render_image(&mut world, renderer).unwrap();
        let hdr = plain.hdr.iter().zip(&wiped.hdr).position(|(a, b)| a != b);
        assert_eq!(hdr, None, "{label}: the HDR differs first at value {hdr:?}");
        let ldr = plain.ldr.iter().zip(&wiped.ldr).position(|(a, b)| a != b);
        assert_eq!(ldr, None, "{label}: the PNG differs first at byte {ldr:?}");
        plain
    };
    let base = engine::RenderSettings::default();
    // The procedural sky (the renderer's maps before any environment), every curve.
    for tonemap in engine::Tonemap::ALL {
        compare(&mut renderer, engine::RenderSettings { tonemap, ..base }, &format!("sky, {tonemap:?}"));
    }
    // Every display: values (black behind the figure) and colours.
    for mode in [ShadingMode::BaseColor, ShadingMode::ShadingNormal, ShadingMode::Distribution] {
        compare(&mut renderer, engine::RenderSettings { mode, ..base }, &format!("{mode:?}"));
    }
    let colour = compare(
        &mut renderer,
        engine::RenderSettings { background: Background::Color([0.2, 0.4, 0.8]), ..base },
        "colour",
    );
    let transparent =
        compare(&mut renderer, engine::RenderSettings { background: Background::Transparent, ..base }, "transparent");
    assert_eq!((colour.hdr_pixel(1, 1)[3], transparent.hdr_pixel(1, 1)[3]), (1.0, 0.0), "the backgrounds drew");
    // A panorama source: the panorama itself, and the cube once the skybox is blurred.
    let source = engine::EnvironmentSource::Panorama(assets.join("env/spiaggia_di_mondello_1k.hdr"));
    renderer.load_environment(&source, &engine::IblSettings { specular_size: 32, ..Default::default() }, None).unwrap();
    let panorama = compare(&mut renderer, base, "panorama");
    let mut blurred = base;
    blurred.environment.skybox_blur = 0.5;
    let cube = compare(&mut renderer, blurred, "blurred cube");
    assert_ne!(panorama.ldr_pixel(1, 1), cube.ldr_pixel(1, 1), "the blur changed the background");
    // The shading settings, lit by the panorama.
    for mode in ShadingMode::ALL {
        compare(&mut renderer, engine::RenderSettings { mode, ..base }, &format!("{mode:?}"));
    }
    let mut other =
        engine::RenderSettings { visibility: engine::Visibility::SchlickGgx, diffuse: engine::Diffuse::Burley, ..base };
    other.environment.multiscatter = !base.environment.multiscatter;
    compare(&mut renderer, other, "Schlick-GGX, Burley, multiscatter toggled");
}

#[test]
fn the_probe_breakdown_sums_to_its_radiance_and_matches_the_frame() {
    let Some(gpu) = gpu() else { return };
    let Some(assets) = tests::assets_dir() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    let mut world = helmet_scene(&mut renderer, &assets);
    let full = engine::render_image(&mut world, &mut renderer).unwrap();
    renderer.settings.mode = ShadingMode::BaseColor;
    let base = engine::render_image(&mut world, &mut renderer).unwrap();
    renderer.settings.mode = ShadingMode::Full;
    let close = |a: f32, b: f32, rel: f32| (a - b).abs() <= rel * b.abs().max(0.02);
    let pipelines = |r: &Renderer| (r.stats().pbr_pipelines, r.stats().tonemap_pipelines);
    let before = pipelines(&renderer);
    let mut probed = 0;
    for (x, y) in [(64, 64), (50, 40), (80, 90), (70, 30), (40, 80), (90, 60)] {
        if full.hdr_pixel(x, y)[3] < 0.999 {
            continue;
        }
        let probe = engine::probe_pixel(&mut world, &mut renderer, x, y).unwrap();
        assert_eq!(probe.values.len(), ShadingMode::ALL.len());
        let whole = probe.value(ShadingMode::Full);
        use ShadingMode::*;
        for c in 0..3 {
            let parts: f32 = [DirectDiffuse, DirectSpecular, IblDiffuse, IblSpecular, Emissive]
                .iter()
                .map(|&m| probe.value(m)[c])
                .sum();
            assert!(close(parts, whole[c], 0.005), "({x},{y}) channel {c}: parts {parts} vs radiance {}", whole[c]);
            // The probe sees what the frame drew there (the same MSAA samples of the same pixel).
            assert!(
                close(whole[c], full.hdr_pixel(x, y)[c], 0.02),
                "({x},{y}): probe {whole:?} vs frame {:?}",
                full.hdr_pixel(x, y)
            );
            assert!(close(probe.value(BaseColor)[c], base.hdr_pixel(x, y)[c], 0.02), "({x},{y}) base colour");
        }
        probed += 1;
    }
    assert!(probed >= 4, "only {probed} probe pixels on the helmet");
    // Every mode through one per-pixel variant of each pass, not one variant a mode.
    let (pbr, tonemap) = pipelines(&renderer);
    assert!(pbr <= before.0 + 1 && tonemap <= before.1 + 1, "the probe built {pbr} PBR, {tonemap} tonemap pipelines");
    // The frame's own targets and settings are untouched: the next frame is the same image.
    assert_eq!(engine::render_image(&mut world, &mut renderer).unwrap().hdr, full.hdr);
    assert!(engine::probe_pixel(&mut world, &mut renderer, SIZE, 0).is_err(), "a pixel outside the view");
}
