//! GPU tests on the real render path (lavapipe or llvmpipe in CI), one device per binary:
//! radiance against the CPU BRDF, tone curves against their formulas, upload counting, output files.

use engine::gpu::readback::read_texture;
use engine::reference::{brdf, sky};
use engine::{
    Background, Camera, Diffuse, Light, Mesh, OrbitCamera, PbrMaterial, Renderer, Tonemap, Transform, Visibility,
    uv_sphere,
};
use glam::{DVec3, Vec3, Vec4};
use tests::{gpu, relative_error, scratch_dir};

const SIZE: u32 = 256;

/// The lab scene: a unit sphere at the origin, one directional light, an orbit camera.
struct SphereScene {
    world: hecs::World,
    sphere: hecs::Entity,
    light: hecs::Entity,
    orbit: OrbitCamera,
    camera: Camera,
    light_dir: Vec3,
    light_irradiance: Vec3,
}

/// The grey dielectric of the point and spot light tests, as the CPU BRDF reads it.
const GREY_SIDE: brdf::BrdfMaterial = brdf::BrdfMaterial {
    base_color: DVec3::splat(0.7),
    metallic: 0.0,
    perceptual_roughness: 0.6,
    specular: 1.0,
    ior: 1.5,
    specular_color: DVec3::ONE,
    anisotropy: None,
    thin_film: None,
};
/// The default BRDF variants.
const LAMBERT_SMITH: brdf::BrdfVariants =
    brdf::BrdfVariants { visibility: Visibility::SmithCorrelated, diffuse: Diffuse::Lambert };

fn sphere_scene(renderer: &mut Renderer, material: PbrMaterial) -> SphereScene {
    let mut world = hecs::World::new();
    // Fine enough that the facets' offset from the true sphere (the sagitta) stays far below 2%.
    let mesh = renderer.add_mesh(&uv_sphere(1.0, 256, 128)).unwrap();
    let sphere = world.spawn((Mesh(mesh), material, Transform::IDENTITY));
    let light_dir = Vec3::new(-1.0, -0.6, -0.8).normalize();
    let (color, illuminance) = ([1.0, 0.9, 0.8], 3.0);
    let light = world.spawn((Light::directional(color, illuminance), Transform::looking_along(light_dir)));
    let orbit = OrbitCamera { theta: 20.0, phi: 80.0, radius: 3.2, target: Vec3::ZERO };
    let camera = Camera { fov_y: 40f32.to_radians(), ..Camera::default() };
    world.spawn((camera, orbit.transform()));
    SphereScene { world, sphere, light, orbit, camera, light_dir, light_irradiance: Vec3::from(color) * illuminance }
}

/// The world-space ray through the centre of pixel (x, y).
fn pixel_ray(scene: &SphereScene, x: u32, y: u32) -> (Vec3, Vec3) {
    let view = scene.orbit.transform().matrix().inverse();
    let inv = (scene.camera.projection(1.0) * view).inverse();
    let ndc_x = (x as f32 + 0.5) / SIZE as f32 * 2.0 - 1.0;
    let ndc_y = 1.0 - (y as f32 + 0.5) / SIZE as f32 * 2.0;
    let p = inv * Vec4::new(ndc_x, ndc_y, 0.5, 1.0);
    let eye = scene.orbit.eye();
    (eye, (p.truncate() / p.w - eye).normalize())
}

/// Where the ray through pixel (x, y) meets the unit sphere, and N.V there.
fn hit_unit_sphere(scene: &SphereScene, x: u32, y: u32) -> Option<(Vec3, f32)> {
    let (o, d) = pixel_ray(scene, x, y);
    let b = o.dot(d);
    let disc = b * b - (o.length_squared() - 1.0);
    if disc < 0.0 {
        return None;
    }
    let p = o + d * (-b - disc.sqrt());
    Some((p, p.dot(-d)))
}

/// Radiance the CPU BRDF gives for the pixel's hit point.
fn expected_radiance(
    scene: &SphereScene,
    material: &PbrMaterial,
    (visibility, diffuse): (Visibility, Diffuse),
    hit: Vec3,
) -> [f32; 3] {
    let n = hit.as_dvec3().normalize();
    let v = (scene.orbit.eye() - hit).as_dvec3();
    let base = DVec3::new(material.base_color[0] as f64, material.base_color[1] as f64, material.base_color[2] as f64);
    let l = -scene.light_dir.as_dvec3();
    let radiance = brdf::cook_torrance(
        n,
        v,
        l,
        brdf::BrdfMaterial::new(base, material.metallic as f64, material.roughness as f64),
        scene.light_irradiance.as_dvec3(),
        brdf::BrdfVariants { visibility, diffuse },
    );
    radiance.as_vec3().to_array()
}

fn rgb(p: [f32; 4]) -> [f32; 3] {
    [p[0], p[1], p[2]]
}

#[test]
fn sphere_radiance_matches_the_cpu_brdf() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    renderer.settings.tonemap = Tonemap::None;
    renderer.settings.background = Background::Color([0.25, 0.5, 0.75]);
    let (smith, schlick) = (Visibility::SmithCorrelated, Visibility::SchlickGgx);
    let cases = [
        (PbrMaterial::with_factors([0.8, 0.3, 0.2], 0.0, 0.5), (smith, Diffuse::Lambert)),
        (PbrMaterial::with_factors([0.95, 0.64, 0.54], 1.0, 0.3), (smith, Diffuse::Lambert)),
        (PbrMaterial::with_factors([0.2, 0.6, 0.9], 0.0, 0.25), (schlick, Diffuse::Lambert)),
        (PbrMaterial::with_factors([0.9, 0.9, 0.9], 0.5, 0.8), (schlick, Diffuse::Lambert)),
        // Burley's diffuse: rough (brighter at the rim) and smooth (darker at the rim).
        (PbrMaterial::with_factors([0.8, 0.3, 0.2], 0.0, 0.9), (smith, Diffuse::Burley)),
        (PbrMaterial::with_factors([0.3, 0.7, 0.4], 0.0, 0.1), (schlick, Diffuse::Burley)),
    ];
    let mut scene = sphere_scene(&mut renderer, cases[0].0);
    for (material, variant) in cases {
        *scene.world.get::<&mut PbrMaterial>(scene.sphere).unwrap() = material;
        (renderer.settings.visibility, renderer.settings.diffuse) = variant;
        let image = engine::render_image(&mut scene.world, &mut renderer).unwrap();
        let label = format!("{material:?} {variant:?}");

        // Chosen pixels: the centre, a point near the terminator (N.L about 0.1), the background.
        let centre = (SIZE / 2, SIZE / 2);
        let mut terminator = None;
        let mut best = f32::MAX;
        for x in 0..SIZE {
            let y = SIZE / 2;
            if let Some((hit, n_dot_v)) = hit_unit_sphere(&scene, x, y) {
                let n_dot_l = hit.dot(-scene.light_dir);
                if n_dot_v > 0.3 && (n_dot_l - 0.1).abs() < best {
                    best = (n_dot_l - 0.1).abs();
                    terminator = Some((x, y));
                }
            }
        }
        let terminator = terminator.expect("a terminator pixel on the centre row");
        assert!(best < 0.02, "{label}: no pixel with N.L near 0.1 ({best})");
        for (name, (x, y)) in [("centre", centre), ("terminator", terminator)] {
            let (hit, _) = hit_unit_sphere(&scene, x, y).unwrap();
            let expected = expected_radiance(&scene, &material, variant, hit);
            let actual = rgb(image.hdr_pixel(x, y));
            let err = relative_error(actual, expected, 1e-3);
            assert!(err < 0.02, "{label} {name} ({x},{y}): GPU {actual:?} vs CPU {expected:?} ({:.2}%)", err * 100.0);
        }
        let corner = image.hdr_pixel(3, 3);
        assert_eq!(corner, [0.25, 0.5, 0.75, 1.0], "{label}: background");

        // Every pixel well inside the silhouette agrees, too.
        let (mut checked, mut worst, mut worst_at) = (0, 0.0f32, String::new());
        for y in (0..SIZE).step_by(3) {
            for x in (0..SIZE).step_by(3) {
                let Some((hit, n_dot_v)) = hit_unit_sphere(&scene, x, y) else { continue };
                if n_dot_v < 0.3 {
                    continue;
                }
                let expected = expected_radiance(&scene, &material, variant, hit);
                let actual = rgb(image.hdr_pixel(x, y));
                // Absolute floor: unlit pixels are 0 on both sides.
                let err = relative_error(actual, expected, 0.01);
                if err > worst {
                    worst = err;
                    worst_at = format!(
                        "({x},{y}) N.V {n_dot_v:.3} N.L {:.3}: GPU {actual:?} CPU {expected:?}",
                        hit.dot(-scene.light_dir)
                    );
                }
                checked += 1;
            }
        }
        assert!(checked > 2000, "{label}: only {checked} pixels checked");
        assert!(worst < 0.02, "{label}: worst pixel differs by {:.2}% at {worst_at}", worst * 100.0);
    }
}

#[test]
fn procedural_sky_matches_its_cpu_mirror_and_follows_the_light() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    renderer.settings.tonemap = Tonemap::None;
    let mut scene = sphere_scene(&mut renderer, PbrMaterial::default());
    // Look from below the horizon so the view holds sky and ground.
    scene.orbit.phi = 95.0;
    let camera = scene.world.query::<(hecs::Entity, &Camera)>().iter().next().unwrap().0;
    *scene.world.get::<&mut Transform>(camera).unwrap() = scene.orbit.transform();
    // Put the sun in view: the light travels from a point of the sky towards the camera.
    let (eye, sun_ray) = pixel_ray(&scene, 40, 30);
    let _ = eye;
    scene.light_dir = -sun_ray;
    *scene.world.get::<&mut Transform>(scene.light).unwrap() = Transform::looking_along(scene.light_dir);
    let image = engine::render_image(&mut scene.world, &mut renderer).unwrap();
    let sky = renderer.settings.sky;
    let mut checked = 0;
    for (x, y) in [(40, 30), (5, 5), (250, 10), (5, 250), (128, 250), (250, 200)] {
        if hit_unit_sphere(&scene, x, y).is_some() {
            continue;
        }
        let (_, dir) = pixel_ray(&scene, x, y);
        let expected = sky::sky_radiance(&sky, Some(sun_ray), dir).to_array();
        let actual = rgb(image.hdr_pixel(x, y));
        assert!(relative_error(actual, expected, 1e-3) < 0.02, "sky at ({x},{y}): {actual:?} vs {expected:?}");
        checked += 1;
    }
    assert!(checked >= 5);
    // The sun disc is drawn where the light comes from: far brighter than the sky around it.
    assert!(image.hdr_pixel(40, 30)[0] > 10.0, "sun disc at (40,30): {:?}", image.hdr_pixel(40, 30));
}

#[test]
fn tonemap_pass_matches_the_operator_formulas() {
    let Some(gpu) = gpu() else { return };
    let device = &gpu.device;
    // Test colours, each shown as the background of an empty scene (the tonemap pass composites
    // it under the uncovered scene): greys from 0 to 16 and saturated colours.
    let colours: Vec<Vec3> = (0..12)
        .flat_map(|i| {
            let v = (i as f32 / 11.0).powi(2) * 16.0;
            [Vec3::splat(v), Vec3::new(v, 0.4 * v, 0.05 + 0.1 * v)]
        })
        .collect();
    let mut renderer = Renderer::new(gpu, 1, 1).unwrap();
    let mut world = hecs::World::new();
    for format in [wgpu::TextureFormat::Rgba8UnormSrgb, wgpu::TextureFormat::Rgba8Unorm] {
        let output = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("test::ldr"),
            size: wgpu::Extent3d { width: 1, height: 1, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = output.create_view(&Default::default());
        for op in Tonemap::ALL {
            for ev in [0.0f32, -1.0, 1.5] {
                for (i, &colour) in colours.iter().enumerate() {
                    renderer.settings.tonemap = op;
                    renderer.settings.exposure_ev = ev;
                    renderer.settings.background = Background::Color(colour.to_array());
                    engine::run_frame(&mut world, &mut renderer, engine::FrameOutput { view: &view, format, ui: None })
                        .unwrap();
                    let bytes = read_texture(gpu, &output, 4).unwrap();
                    // The background went through f16 like any radiance.
                    let c = colour.to_array().map(|v| half::f16::from_f32(v).to_f32());
                    let expected = engine::tonemap::tone_curve(op, Vec3::from(c) * ev.exp2())
                        .to_array()
                        .map(engine::color::linear_to_srgb);
                    for ch in 0..3 {
                        let actual = bytes[ch] as f32 / 255.0;
                        assert!(
                            (actual - expected[ch]).abs() <= 1.5 / 255.0,
                            "{op:?} EV {ev} {format:?} colour {i} channel {ch}: {actual} vs {}",
                            expected[ch]
                        );
                    }
                    assert_eq!(bytes[3], 255, "an opaque background is opaque");
                }
            }
        }
    }
}

#[test]
fn only_added_or_changed_materials_are_uploaded() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 32, 32).unwrap();
    let mut scene = sphere_scene(&mut renderer, PbrMaterial::with_factors([0.5; 3], 0.0, 0.5));
    let mesh = *scene.world.get::<&Mesh>(scene.sphere).unwrap();
    let others: Vec<hecs::Entity> = (0..2)
        .map(|i| {
            let m = PbrMaterial::with_factors([0.1 * i as f32; 3], 1.0, 0.2);
            scene.world.spawn((mesh, m, Transform::from_translation(Vec3::X * (i as f32 + 2.0))))
        })
        .collect();
    let frame = |renderer: &mut Renderer, world: &mut hecs::World| {
        engine::render_image(world, renderer).unwrap();
        renderer.stats()
    };
    let first = frame(&mut renderer, &mut scene.world);
    assert_eq!((first.materials, first.material_writes), (3, 3), "one write per new material");
    // The sphere at x = 3 is out of the view: culled, but its material is uploaded all the same.
    assert_eq!((first.draws, first.culled), (2, 1));
    let bytes = first.buffer_bytes;

    let same = frame(&mut renderer, &mut scene.world);
    assert_eq!(same.material_writes, 3, "an unchanged frame writes nothing");
    assert_eq!(same.light_writes, first.light_writes, "unchanged lights are not rewritten");

    scene.world.get::<&mut PbrMaterial>(others[0]).unwrap().roughness = 0.9;
    let changed = frame(&mut renderer, &mut scene.world);
    assert_eq!(changed.material_writes, 4, "one write for the one changed material");
    assert_eq!(renderer.uploaded_material(others[0]).unwrap().roughness, 0.9);

    scene.world.despawn(others[1]).unwrap();
    let removed = frame(&mut renderer, &mut scene.world);
    assert_eq!((removed.materials, removed.material_writes, removed.draws), (2, 4, 2));

    // The freed slot is reused: a new material costs one write and no buffer growth.
    scene.world.spawn((mesh, PbrMaterial::default(), Transform::IDENTITY));
    let added = frame(&mut renderer, &mut scene.world);
    assert_eq!((added.materials, added.material_writes), (3, 5));
    assert_eq!(added.buffer_bytes, bytes);

    scene.world.get::<&mut Light>(scene.light).unwrap().intensity = 1.0;
    let relit = frame(&mut renderer, &mut scene.world);
    assert_eq!(relit.light_writes, added.light_writes + 1, "a changed light is written once");
}

#[test]
fn outputs_write_png_with_alpha_and_linear_exr() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 64, 48).unwrap();
    renderer.settings.background = Background::Transparent;
    let mut scene = sphere_scene(&mut renderer, PbrMaterial::with_factors([0.8, 0.2, 0.1], 0.0, 0.4));
    let image = engine::render_image(&mut scene.world, &mut renderer).unwrap();
    let dir = scratch_dir("outputs");

    let png_path = dir.join("sphere.png");
    image.save(&png_path).unwrap();
    let png = image::open(&png_path).unwrap().to_rgba8();
    assert_eq!(png.dimensions(), (64, 48));
    assert_eq!(png.get_pixel(0, 0)[3], 0, "transparent background");
    assert_eq!(png.get_pixel(32, 24)[3], 255, "opaque sphere");
    assert_eq!(png.as_raw(), &image.ldr);

    let exr_path = dir.join("sphere.exr");
    image.save(&exr_path).unwrap();
    let exr = exr::prelude::read_first_rgba_layer_from_file(
        &exr_path,
        |res, _| vec![[0f32; 4]; res.width() * res.height()],
        |px: &mut Vec<[f32; 4]>, pos, (r, g, b, a): (f32, f32, f32, f32)| px[pos.y() * 64 + pos.x()] = [r, g, b, a],
    )
    .unwrap();
    let pixels = &exr.layer_data.channel_data.pixels;
    assert_eq!(pixels.len(), 64 * 48);
    assert_eq!(pixels[24 * 64 + 32], image.hdr_pixel(32, 24), "EXR holds the linear radiance");
    assert!(pixels[24 * 64 + 32][0] > pixels[24 * 64 + 32][2], "a red sphere");

    let bad = dir.join("no-such-folder").join("x.png");
    let err = image.save(&bad).unwrap_err().to_string();
    assert!(err.contains("no-such-folder"), "{err}");
    let err = image.save(&dir.join("x.bmp")).unwrap_err().to_string();
    assert!(err.contains("unsupported output format"), "{err}");
}

#[test]
fn bad_sizes_and_meshes_are_errors_that_keep_the_renderer_usable() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 16, 16).unwrap();
    assert!(matches!(renderer.resize(0, 10), Err(engine::EngineError::InvalidSize { .. })));
    assert!(matches!(renderer.resize(1 << 20, 4), Err(engine::EngineError::InvalidSize { .. })));
    assert!(Renderer::new(gpu, 0, 0).is_err());
    assert_eq!(renderer.size(), (16, 16));

    let mut bad = uv_sphere(1.0, 8, 4);
    bad.indices[0] = bad.vertices.len() as u32;
    assert!(renderer.add_mesh(&bad).is_err());
    assert!(renderer.add_mesh(&engine::MeshData::default()).is_err());
    let sphere = renderer.add_mesh(&uv_sphere(1.0, 8, 4)).unwrap();
    renderer.remove_mesh(sphere).unwrap();
    assert!(renderer.remove_mesh(sphere).is_err(), "a stale handle is refused");

    let mut world = hecs::World::new();
    // An entity naming a freed mesh is skipped, not a crash.
    world.spawn((Mesh(sphere), PbrMaterial::default(), Transform::IDENTITY));
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!((image.width, image.height), (16, 16));
    assert_eq!(renderer.stats().meshes, 0);

    // Textures: no texels, over the device's limit, or the wrong number of bytes.
    let max = gpu.max_texture_size();
    let e = renderer.add_texture(&engine::TextureData::new(0, 4, Vec::new(), true)).unwrap_err();
    assert_eq!(e.to_string(), format!("invalid render size 0x4 (must be 1..={max} in each dimension)"));
    let e = renderer.add_texture(&engine::TextureData::new(max + 1, 1, Vec::new(), true)).unwrap_err();
    assert!(matches!(e, engine::EngineError::InvalidSize { .. }), "{e}");
    let e = renderer.add_texture(&engine::TextureData::new(2, 2, vec![0; 15], false)).unwrap_err();
    assert_eq!(e.to_string(), "texture data is 15 bytes, 2x2 RGBA8 needs 16");
    assert_eq!(renderer.stats().textures, 0, "nothing was kept");
    engine::render_image(&mut world, &mut renderer).unwrap();
}

#[test]
fn point_and_spot_lights_follow_the_inverse_square_law_and_their_cone() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, SIZE, SIZE).unwrap();
    renderer.settings.tonemap = Tonemap::None;
    renderer.settings.background = Background::Color([0.0; 3]);
    let material = PbrMaterial::with_factors([0.7, 0.7, 0.7], 0.0, 0.6);
    let mut scene = sphere_scene(&mut renderer, material);
    scene.world.despawn(scene.light).unwrap();
    let position = Vec3::new(1.5, 1.0, 2.5);
    let (candela, range) = (20.0f32, 8.0f32);
    let point =
        scene.world.spawn((Light::point([1.0; 3], candela, Some(range)), Transform::from_translation(position)));
    let image = engine::render_image(&mut scene.world, &mut renderer).unwrap();
    // KHR_lights_punctual: E = I / d² × clamp(1 − (d / range)⁴, 0, 1).
    let irradiance_at = |hit: Vec3| {
        let d2 = position.distance_squared(hit);
        candela / d2 * (1.0 - (d2 / (range * range)).powi(2)).clamp(0.0, 1.0)
    };
    let mut checked = 0;
    for (x, y) in [(128, 128), (170, 90), (100, 150), (200, 128)] {
        let (hit, _) = hit_unit_sphere(&scene, x, y).unwrap();
        let l = (position - hit).as_dvec3();
        let v = (scene.orbit.eye() - hit).as_dvec3();
        let expected = brdf::cook_torrance(
            hit.as_dvec3(),
            v,
            l,
            GREY_SIDE,
            DVec3::splat(irradiance_at(hit) as f64),
            LAMBERT_SMITH,
        )
        .as_vec3()
        .to_array();
        let actual = rgb(image.hdr_pixel(x, y));
        assert!(relative_error(actual, expected, 1e-3) < 0.02, "point light at ({x},{y}): {actual:?} vs {expected:?}");
        checked += 1;
    }
    assert_eq!(checked, 4);

    // A narrow spot aimed at the sphere's centre lights the middle and leaves the rim dark.
    scene.world.despawn(point).unwrap();
    let eye = scene.orbit.eye();
    let spot = Light {
        kind: engine::LightKind::Spot { inner_cone_angle: 0.05, outer_cone_angle: 0.1 },
        color: [1.0; 3],
        intensity: 50.0,
        range: None,
        shadows: true,
    };
    scene.world.spawn((spot, Transform { translation: eye, ..Transform::looking_along(-eye) }));
    let image = engine::render_image(&mut scene.world, &mut renderer).unwrap();
    let centre = image.hdr_pixel(SIZE / 2, SIZE / 2)[0];
    // The centre is on the axis: full intensity, no cone attenuation.
    let (hit, _) = hit_unit_sphere(&scene, SIZE / 2, SIZE / 2).unwrap();
    let d2 = eye.distance_squared(hit);
    let expected = brdf::cook_torrance(
        hit.as_dvec3(),
        (eye - hit).as_dvec3(),
        (eye - hit).as_dvec3(),
        GREY_SIDE,
        DVec3::splat((50.0 / d2) as f64),
        LAMBERT_SMITH,
    )
    .x as f32;
    assert!((centre - expected).abs() / expected < 0.02, "spot centre {centre} vs {expected}");
    // 0.5 rad off-axis is far outside the 0.1 rad cone.
    let (hit_edge, _) = hit_unit_sphere(&scene, 40, SIZE / 2).unwrap();
    assert!((hit_edge - eye).normalize().angle_between(-eye.normalize()) > 0.2);
    assert_eq!(image.hdr_pixel(40, SIZE / 2)[0], 0.0, "outside the cone");
}

#[test]
fn mirrored_transforms_keep_front_faces_and_edges_keep_straight_alpha() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 64, 64).unwrap();
    renderer.settings.tonemap = Tonemap::None;
    let material = PbrMaterial::with_factors([0.6, 0.5, 0.4], 0.0, 0.5);
    let mut scene = sphere_scene(&mut renderer, material);
    let plain = engine::render_image(&mut scene.world, &mut renderer).unwrap();
    // Mirroring in X flips the winding; the pipeline's front face flips with it, so the same
    // (symmetric) sphere is seen from outside, lit identically apart from the mirror.
    scene.world.get::<&mut Transform>(scene.sphere).unwrap().scale = Vec3::new(-1.0, 1.0, 1.0);
    let mirrored = engine::render_image(&mut scene.world, &mut renderer).unwrap();
    assert_eq!(renderer.stats().pbr_pipelines, 2, "a mirrored pipeline variant was built");
    let (a, b) = (rgb(plain.hdr_pixel(32, 32)), rgb(mirrored.hdr_pixel(32, 32)));
    assert!(relative_error(b, a, 1e-3) < 0.01, "mirrored centre {b:?} vs plain {a:?}");

    // An emissive-only sphere has one colour everywhere; over a transparent background its
    // antialiased rim must keep that colour with partial alpha (straight, not premultiplied).
    scene.world.get::<&mut Transform>(scene.sphere).unwrap().scale = Vec3::ONE;
    *scene.world.get::<&mut PbrMaterial>(scene.sphere).unwrap() =
        PbrMaterial { base_color: [0.0, 0.0, 0.0, 1.0], emissive: [0.5, 0.25, 0.0], ..PbrMaterial::default() };
    renderer.settings.background = Background::Transparent;
    let image = engine::render_image(&mut scene.world, &mut renderer).unwrap();
    let inside = image.ldr_pixel(32, 32);
    assert_eq!(inside[3], 255);
    let mut rim = 0;
    for y in 0..64 {
        for x in 0..64 {
            let p = image.ldr_pixel(x, y);
            if p[3] > 0 && p[3] < 255 {
                rim += 1;
                for c in 0..3 {
                    assert!(p[c].abs_diff(inside[c]) <= 2, "rim pixel ({x},{y}) {p:?} vs inside {inside:?}");
                }
            }
        }
    }
    assert!(rim > 20, "only {rim} partially covered rim pixels");
}

#[test]
fn unlit_textured_quads_apply_texture_transforms_and_samplers() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 32, 32).unwrap();
    renderer.settings.tonemap = Tonemap::None;
    renderer.settings.background = Background::Color([0.0; 3]);
    // A unit quad facing +Z with UV (0,0) at the top left, and a 2x1 texture: red | green.
    let quad = tests::quad();
    let mesh = renderer.add_mesh(&quad).unwrap();
    let texture =
        renderer.add_texture(&engine::TextureData::new(2, 1, vec![255, 0, 0, 255, 0, 255, 0, 255], true)).unwrap();
    let nearest = tests::NEAREST;
    let slot =
        engine::TextureSlot { texture: Some(texture), uv_set: 0, sampler: nearest, transform: Default::default() };
    let material = PbrMaterial { unlit: true, base_color_texture: slot, ..PbrMaterial::default() };
    let mut world = hecs::World::new();
    let quad_entity = world.spawn((Mesh(mesh), material, Transform::IDENTITY));
    world.spawn((
        Camera { fov_y: 60f32.to_radians(), ..Camera::default() },
        OrbitCamera { theta: 0.0, phi: 90.0, radius: 1.5, target: Vec3::ZERO }.transform(),
    ));

    // Unlit: the radiance is the decoded texel exactly — red on the left, green on the right.
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(rgb(image.hdr_pixel(8, 16)), [1.0, 0.0, 0.0]);
    assert_eq!(rgb(image.hdr_pixel(24, 16)), [0.0, 1.0, 0.0]);

    // KHR_texture_transform: scale 0 and offset (0.75, 0.5) read the green texel everywhere.
    world.get::<&mut PbrMaterial>(quad_entity).unwrap().base_color_texture.transform =
        engine::UvTransform { offset: [0.75, 0.5], rotation: 0.0, scale: [0.0, 0.0] };
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(rgb(image.hdr_pixel(8, 16)), [0.0, 1.0, 0.0]);
    // A half turn (π) about the UV origin maps u to -u: clamped to the left (red) texel everywhere.
    world.get::<&mut PbrMaterial>(quad_entity).unwrap().base_color_texture.transform =
        engine::UvTransform { offset: [0.0, 0.0], rotation: std::f32::consts::PI, scale: [1.0, 1.0] };
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(rgb(image.hdr_pixel(24, 16)), [1.0, 0.0, 0.0]);

    // TEXCOORD_1 (a variant constant, as the transform's presence is): on a quad whose second
    // UV set is mirrored in u, a slot reading it shows green on the left, red on the right.
    let mut mirrored = tests::quad();
    for v in &mut mirrored.vertices {
        v.uv1 = [1.0 - v.uv0[0], v.uv0[1]];
    }
    let mirrored = renderer.add_mesh(&mirrored).unwrap();
    *world.get::<&mut Mesh>(quad_entity).unwrap() = Mesh(mirrored);
    let second = engine::TextureSlot { uv_set: 1, ..slot };
    world.get::<&mut PbrMaterial>(quad_entity).unwrap().base_color_texture = second;
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(rgb(image.hdr_pixel(8, 16)), [0.0, 1.0, 0.0]);
    assert_eq!(rgb(image.hdr_pixel(24, 16)), [1.0, 0.0, 0.0]);
    // The same slot with a transform: scale 0 and offset (0.25, 0.5) read the red texel everywhere.
    world.get::<&mut PbrMaterial>(quad_entity).unwrap().base_color_texture.transform =
        engine::UvTransform { offset: [0.25, 0.5], rotation: 0.0, scale: [0.0, 0.0] };
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(rgb(image.hdr_pixel(24, 16)), [1.0, 0.0, 0.0]);
    // And back on the first set without a transform: red | green again.
    world.get::<&mut PbrMaterial>(quad_entity).unwrap().base_color_texture = slot;
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(rgb(image.hdr_pixel(8, 16)), [1.0, 0.0, 0.0]);
    assert_eq!(rgb(image.hdr_pixel(24, 16)), [0.0, 1.0, 0.0]);
}

#[test]
fn double_sided_back_faces_are_lit_and_blended_materials_keep_their_alpha() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 32, 32).unwrap();
    renderer.settings.tonemap = Tonemap::None;
    renderer.settings.background = Background::Transparent;
    let mesh = renderer.add_mesh(&tests::quad()).unwrap();
    let material = PbrMaterial { double_sided: true, ..PbrMaterial::with_factors([0.8; 3], 0.0, 0.6) };
    let mut world = hecs::World::new();
    let quad = world.spawn((Mesh(mesh), material, Transform::IDENTITY));
    // Seen from behind (the quad faces +Z), a sun shining from the camera's side.
    world.spawn((
        Camera { fov_y: 60f32.to_radians(), ..Camera::default() },
        OrbitCamera { theta: 180.0, phi: 90.0, radius: 1.5, target: Vec3::ZERO }.transform(),
    ));
    let sun = world.spawn((Light::directional([1.0; 3], 3.0), Transform::looking_along(Vec3::Z)));
    let lit = engine::render_image(&mut world, &mut renderer).unwrap().hdr_pixel(16, 16);
    world.get::<&mut Light>(sun).unwrap().intensity = 0.0;
    let unlit = engine::render_image(&mut world, &mut renderer).unwrap().hdr_pixel(16, 16);
    // The back face's normal is flipped towards the camera and the sun: it gets direct light
    // (about albedo / pi * 3 lux; unflipped, n.l < 0 and the sun adds nothing).
    assert_eq!(unlit[3], 1.0, "the back face was not drawn");
    let direct = lit[1] - unlit[1];
    assert!(direct > 0.3, "back face direct light {direct} (lit {lit:?}, sun off {unlit:?})");

    // Blended: the output's alpha is the base colour's, over the transparent background.
    world.get::<&mut Light>(sun).unwrap().intensity = 3.0;
    let mut glass = material;
    glass.alpha_mode = engine::AlphaMode::Blend;
    glass.base_color[3] = 0.25;
    *world.get::<&mut PbrMaterial>(quad).unwrap() = glass;
    let blended = engine::render_image(&mut world, &mut renderer).unwrap().hdr_pixel(16, 16);
    assert!((blended[3] - 0.25).abs() < 0.01, "blended coverage {blended:?}");
    assert!((blended[1] / blended[3] - lit[1]).abs() < 0.05 * lit[1], "blended {blended:?} against opaque {lit:?}");
}

#[test]
fn msaa_can_be_switched_between_1_and_4_samples() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 64, 64).unwrap();
    renderer.settings.background = Background::Transparent;
    let mut world = hecs::World::new();
    let mesh = renderer.add_mesh(&uv_sphere(1.0, 32, 16)).unwrap();
    world.spawn((Mesh(mesh), PbrMaterial::with_factors([0.8; 3], 0.0, 0.5), Transform::IDENTITY));
    world
        .spawn((Camera::default(), OrbitCamera { theta: 0.0, phi: 90.0, radius: 3.0, target: Vec3::ZERO }.transform()));
    world.spawn((Light::directional([1.0; 3], 3.0), Transform::looking_along(Vec3::NEG_Z)));
    // Edge pixels: coverage between 0 and 1 exists only with more than one sample.
    let partial = |renderer: &mut Renderer, world: &mut hecs::World| {
        let image = engine::render_image(world, renderer).unwrap();
        (0..64 * 64).filter(|i| (0.01..0.99).contains(&image.hdr[i * 4 + 3])).count()
    };
    let samples = renderer.msaa_samples();
    assert_eq!(renderer.set_msaa(1).unwrap(), 1);
    assert_eq!(renderer.msaa_samples(), 1);
    assert_eq!(partial(&mut renderer, &mut world), 0, "no partial coverage without MSAA");
    assert_eq!(renderer.set_msaa(4).unwrap(), samples, "4 where the adapter has it");
    if samples == 4 {
        assert!(partial(&mut renderer, &mut world) > 20, "MSAA 4x blends the silhouette");
    }
    assert!(renderer.set_msaa(2).is_err(), "only 1 and 4 are offered");
    assert_eq!(renderer.msaa_samples(), samples, "a refused count changes nothing");
}

#[test]
fn gpu_pass_timings_come_from_timestamp_queries() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 64, 64).unwrap();
    let mut scene = sphere_scene(&mut renderer, PbrMaterial::with_factors([0.8; 3], 0.0, 0.5));
    engine::render_image(&mut scene.world, &mut renderer).unwrap();
    assert_eq!(renderer.gpu_timings().unwrap(), None, "off until enabled");
    let supported = gpu.adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY);
    assert_eq!(renderer.enable_gpu_timing(), supported);
    if !supported {
        eprintln!("no timestamp queries on {}", gpu.describe());
        return;
    }
    let image = engine::render_image(&mut scene.world, &mut renderer).unwrap();
    let t = renderer.gpu_timings().unwrap().expect("the frame's timings");
    for (name, ms) in [("instances", t.instances_ms), ("scene", t.scene_ms), ("tonemap", t.tonemap_ms)] {
        assert!(ms.is_finite() && (0.0..10_000.0).contains(&ms), "{name}: {ms} ms");
    }
    assert!(t.total_ms + 1e-6 >= t.instances_ms + t.scene_ms + t.tonemap_ms - 1e-3, "{t:?}");
    assert_eq!(renderer.gpu_timings().unwrap(), None, "read once per frame");
    // Timing changes nothing in the image.
    assert_eq!(engine::render_image(&mut scene.world, &mut renderer).unwrap().hdr, image.hdr);
}
