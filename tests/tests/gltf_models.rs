//! Real glTF models: every model in the shared assets loads and renders; loading and despawning
//! DamagedHelmet returns the renderer to where it started.

use engine::assets::gltf::parse_gltf;
use engine::{Background, Renderer, Tonemap};
use tests::{assets_dir, gpu, model_files};

#[test]
fn every_shared_model_parses_with_geometry_and_bounds() {
    let Some(assets) = assets_dir() else { return };
    let files = model_files(&assets.join("models"));
    assert!(files.len() >= 9, "expected the shared models, found {files:?}");
    for file in files {
        let data = parse_gltf(&file, None).unwrap_or_else(|e| panic!("{e}"));
        assert!(!data.primitives.is_empty(), "{}: no primitives", file.display());
        let (lo, hi) = data.bounds.expect("bounds");
        assert!(
            lo.is_finite() && hi.is_finite() && (hi - lo).max_element() > 0.0,
            "{}: bounds {lo} {hi}",
            file.display()
        );
        for p in &data.primitives {
            assert_eq!(p.mesh.indices.len() % 3, 0);
            assert!(p.mesh.indices.iter().all(|&i| (i as usize) < p.mesh.vertices.len()));
            for v in &p.mesh.vertices {
                let n = glam::Vec3::from(v.normal);
                assert!((n.length() - 1.0).abs() < 1e-3, "{}: normal {n}", file.display());
            }
        }
    }
}

#[test]
fn damaged_helmet_has_its_five_textures_and_generated_tangents() {
    let Some(assets) = assets_dir() else { return };
    let data = parse_gltf(&assets.join("models/DamagedHelmet/glTF/DamagedHelmet.gltf"), None).unwrap();
    assert_eq!(data.images.len(), 5, "one texture per glTF image");
    let m = &data.materials[0];
    let (core, extensions) = m.textures.split_at(5);
    assert!(core.iter().all(Option::is_some), "all five core slots textured: {:?}", m.textures);
    assert!(extensions.iter().all(Option::is_none), "no extension's: {:?}", m.textures);
    // Base colour and emissive are sRGB, the rest linear.
    let srgb: Vec<bool> = core.iter().map(|t| data.images[t.unwrap().image].srgb).collect();
    assert_eq!(srgb, [true, false, false, false, true]);
    // JPEGs decode straight to RGBA: the same texels as the `image` crate's RGB path, alpha opaque.
    let albedo = image::open(assets.join("models/DamagedHelmet/glTF/Default_albedo.jpg")).unwrap().to_rgba8();
    let ours = &data.images[m.textures[0].unwrap().image];
    assert_eq!((ours.width, ours.height), albedo.dimensions());
    assert!(ours.rgba8 == albedo.as_raw()[..], "base colour texels differ from the image crate's decode");
    assert_eq!(ours.mips.len() as u32 + 1, ours.full_mip_count(), "the mip chain is built on the decode threads");
    // The file has no TANGENT attribute; MikkTSpace fills one per vertex, orthogonal to the normal.
    let p = &data.primitives[0];
    let bad: Vec<&engine::Vertex> = p
        .mesh
        .vertices
        .iter()
        .filter(|v| {
            let t = glam::Vec3::from_slice(&v.tangent[..3]);
            !((t.length() - 1.0).abs() < 1e-2
                && t.dot(glam::Vec3::from(v.normal)).abs() < 1e-2
                && v.tangent[3].abs() == 1.0)
        })
        .collect();
    assert!(
        bad.is_empty(),
        "{} of {} tangents are not unit and orthogonal, e.g. {:?}",
        bad.len(),
        p.mesh.vertices.len(),
        &bad[..bad.len().min(3)]
    );
}

#[test]
fn every_shared_model_renders_something_over_the_background() {
    let Some(assets) = assets_dir() else { return };
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 96, 96).unwrap();
    renderer.settings.background = Background::Color([0.0, 0.0, 1.0]);
    renderer.settings.tonemap = Tonemap::None;
    for file in model_files(&assets.join("models")) {
        let mut world = hecs::World::new();
        let model = engine::load_model(&mut renderer, &mut world, &file).unwrap_or_else(|e| panic!("{e}"));
        let (lo, hi) = model.bounds.unwrap();
        let centre = (lo + hi) * 0.5;
        let radius = (hi - lo).length() * 0.5;
        // Look from both sides: some models face -Z.
        let mut covered = 0;
        for theta in [0.0f32, 180.0] {
            let orbit = engine::OrbitCamera { theta, phi: 80.0, radius: radius * 2.8, target: centre };
            world.spawn((engine::Camera::default(), orbit.transform()));
            world.spawn((
                engine::Light::directional([1.0; 3], 3.0),
                engine::Transform::looking_along(-orbit.eye() + centre),
            ));
            let image = engine::render_image(&mut world, &mut renderer).unwrap();
            covered += image.hdr.chunks_exact(4).filter(|p| p[2] < 0.99 || p[0] > 0.01 || p[1] > 0.01).count();
            let cams: Vec<hecs::Entity> =
                world.query::<(hecs::Entity, &engine::Camera)>().iter().map(|(e, _)| e).collect();
            let lights: Vec<hecs::Entity> = world
                .query::<(hecs::Entity, &engine::Light)>()
                .iter()
                .map(|(e, _)| e)
                .filter(|e| !model.entities.contains(e))
                .collect();
            for e in cams.into_iter().chain(lights).filter(|e| !model.entities.contains(e)) {
                world.despawn(e).unwrap();
            }
        }
        assert!(covered > 200, "{}: only {covered} pixels show the model", file.display());
        engine::despawn_model(&mut world, &mut renderer, &model);
    }
}

#[test]
fn loading_and_despawning_damaged_helmet_50_times_frees_everything() {
    let Some(assets) = assets_dir() else { return };
    let Some(gpu) = gpu() else { return };
    let path = assets.join("models/DamagedHelmet/glTF/DamagedHelmet.gltf");
    let mut renderer = Renderer::new(gpu, 32, 32).unwrap();
    let mut world = hecs::World::new();
    engine::render_image(&mut world, &mut renderer).unwrap();
    let start = renderer.stats();
    let data = parse_gltf(&path, None).unwrap();
    for i in 0..50 {
        let model = engine::systems::spawn_model(&mut renderer, &mut world, data.clone()).unwrap();
        if i % 10 == 0 {
            engine::render_image(&mut world, &mut renderer).unwrap();
            assert!(renderer.stats().textures == start.textures + 5 && renderer.stats().draws >= 1);
        }
        engine::despawn_model(&mut world, &mut renderer, &model);
    }
    engine::render_image(&mut world, &mut renderer).unwrap();
    let end = renderer.stats();
    assert_eq!((end.meshes, end.textures, end.materials), (start.meshes, start.textures, start.materials));
    assert_eq!(end.buffer_bytes, start.buffer_bytes, "buffer bytes back to the start");
    assert_eq!(world.len(), 0, "every entity despawned");
}

#[test]
fn generated_tangent_frames_follow_gltf_uv_conventions() {
    // NormalTangentTest has no TANGENT attribute: MikkTSpace builds the frames. glTF's normal maps
    // store +Y towards the top of the image (decreasing V), so cross(N, T) * w must point along
    // -dP/dV and T along +dP/dU, on every tile whatever its UV rotation or mirroring.
    let Some(assets) = assets_dir() else { return };
    let data = parse_gltf(&assets.join("models/NormalTangentTest/glTF/NormalTangentTest.gltf"), None).unwrap();
    let (mut good, mut total) = (0, 0);
    for p in &data.primitives {
        let v = &p.mesh.vertices;
        for tri in p.mesh.indices.chunks_exact(3) {
            let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| v[i as usize]);
            let (e1, e2) = (
                glam::Vec3::from(b.position) - glam::Vec3::from(a.position),
                glam::Vec3::from(c.position) - glam::Vec3::from(a.position),
            );
            let (d1, d2) =
                (glam::Vec2::from(b.uv0) - glam::Vec2::from(a.uv0), glam::Vec2::from(c.uv0) - glam::Vec2::from(a.uv0));
            let det = d1.x * d2.y - d2.x * d1.y;
            if det.abs() < 1e-12 {
                continue;
            }
            let dp_du = (e1 * d2.y - e2 * d1.y) / det;
            let dp_dv = (e2 * d1.x - e1 * d2.x) / det;
            let n = glam::Vec3::from(a.normal);
            let t = glam::Vec3::from_slice(&a.tangent[..3]);
            let bitangent = n.cross(t) * a.tangent[3];
            total += 1;
            if t.dot(dp_du) > 0.0 && bitangent.dot(-dp_dv) > 0.0 {
                good += 1;
            }
        }
    }
    assert!(total > 1000, "{total} triangles");
    assert!(good as f64 >= 0.99 * total as f64, "{good} of {total} triangles have glTF-handed tangent frames");
}

/// Polls a [`engine::ModelLoad`] as the viewer does (one call per frame), noting the most images
/// it saw uploaded before the end.
fn poll_to_end(
    load: &mut engine::ModelLoad,
    renderer: &mut Renderer,
    world: &mut hecs::World,
) -> (engine::Result<engine::Model>, usize) {
    let start = std::time::Instant::now();
    let mut most = 0;
    loop {
        if let Some(done) = load.poll(renderer, world) {
            return (done, most);
        }
        most = most.max(load.progress().0);
        assert!(start.elapsed().as_secs() < 120, "{}: the load never ended", load.path().display());
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
}

#[test]
fn streamed_loads_match_parsed_ones_and_leave_nothing_when_they_fail_or_are_cancelled() {
    let Some(assets) = assets_dir() else { return };
    let Some(gpu) = gpu() else { return };
    let folder = assets.join("models/DamagedHelmet/glTF");
    let path = folder.join("DamagedHelmet.gltf");
    let mut renderer = Renderer::new(gpu, 48, 48).unwrap();
    let mut world = hecs::World::new();
    let orbit = engine::OrbitCamera { theta: 20.0, phi: 80.0, radius: 4.0, target: glam::Vec3::ZERO };
    world.spawn((engine::Camera::default(), orbit.transform()));
    world.spawn((engine::Light::directional([1.0; 3], 3.0), engine::Transform::looking_along(-glam::Vec3::ONE)));
    engine::render_image(&mut world, &mut renderer).unwrap();
    let start = renderer.stats();
    let back_to_start = |renderer: &Renderer, what: &str| {
        let now = renderer.stats();
        assert_eq!(
            (now.meshes, now.textures, now.buffer_bytes),
            (start.meshes, start.textures, start.buffer_bytes),
            "{what}"
        );
    };

    // Uploading images as they decode gives the same model as parsing everything first.
    let parsed = engine::systems::spawn_model(&mut renderer, &mut world, parse_gltf(&path, None).unwrap()).unwrap();
    let expected = engine::render_image(&mut world, &mut renderer).unwrap();
    engine::despawn_model(&mut world, &mut renderer, &parsed);
    let mut load = engine::ModelLoad::start(&path, None);
    let (streamed, _) = poll_to_end(&mut load, &mut renderer, &mut world);
    let streamed = streamed.unwrap();
    assert_eq!((streamed.textures.len(), streamed.meshes.len()), (5, parsed.meshes.len()));
    assert_eq!(streamed.entities.len(), parsed.entities.len());
    let image = engine::render_image(&mut world, &mut renderer).unwrap();
    assert!(expected.hdr.iter().any(|&v| v > 0.05), "the helmet is lit");
    assert_eq!(image.hdr, expected.hdr, "a streamed load renders exactly as a parsed one");
    engine::despawn_model(&mut world, &mut renderer, &streamed);
    // The helmet's occlusion was packed into its metallic-roughness texture; that copy goes with
    // the material, which the next frame releases.
    assert_eq!(renderer.stats().packed_textures, 1);
    engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(renderer.stats().packed_textures, 0);
    back_to_start(&renderer, "after despawning");

    // A bad image after good ones: the error names it, and the textures uploaded before it go.
    let dir = tests::scratch_dir("streamed-bad-image");
    for entry in std::fs::read_dir(&folder).unwrap() {
        let file = entry.unwrap().path();
        std::fs::copy(&file, dir.join(file.file_name().unwrap())).unwrap();
    }
    // A PNG whose header is sound (so the load gets as far as decoding it, after the other
    // images) and whose pixel data fails its checksum. (A JPEG cut short still decodes: the
    // decoder fills in the missing scan, as browsers do.)
    let mut png = Vec::new();
    image::RgbaImage::from_pixel(64, 64, image::Rgba([9, 99, 199, 255]))
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    let idat = png.windows(4).position(|w| w == b"IDAT").expect("a PNG has an IDAT chunk");
    png[idat + 6] ^= 0xFF;
    std::fs::write(dir.join("Default_AO.jpg"), &png).unwrap();
    let mut load = engine::ModelLoad::start(&dir.join("DamagedHelmet.gltf"), None);
    let (failed, _) = poll_to_end(&mut load, &mut renderer, &mut world);
    let message = failed.expect_err("a PNG failing its checksum is an error").to_string();
    assert!(message.contains("images[3]") && message.contains("cannot decode image"), "{message}");
    assert!(!message.contains("header"), "the header was readable: {message}");
    // An ended load stays ended: polling gives nothing more, waiting is an error (not a hang).
    assert!(load.poll(&mut renderer, &mut world).is_none());
    let ended = load.wait(&mut renderer, &mut world).expect_err("the load had ended").to_string();
    assert!(ended.contains("already ended"), "{ended}");
    assert_eq!(world.len(), 2, "only the camera and the light are left");
    back_to_start(&renderer, "after a failed load");
    // Through the blocking form too.
    let blocked = engine::load_model(&mut renderer, &mut world, &dir.join("DamagedHelmet.gltf"));
    assert!(blocked.is_err());
    back_to_start(&renderer, "after a failed blocking load");

    // Given up half way: what was uploaded is freed.
    let mut load = engine::ModelLoad::start(&path, None);
    let begun = std::time::Instant::now();
    while load.progress().0 == 0 {
        assert!(load.poll(&mut renderer, &mut world).is_none(), "the load ended before any image arrived");
        assert!(begun.elapsed().as_secs() < 120, "no image arrived");
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    assert!(renderer.stats().textures > start.textures);
    load.cancel(&mut renderer);
    back_to_start(&renderer, "after a cancelled load");
    assert_eq!(world.len(), 2);
}
