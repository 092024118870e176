//! Shared test harness: one GPU device per test binary, and the CPU-side helpers the pixel tests
//! compare renders with.

use std::sync::OnceLock;

use engine::Gpu;

/// The test binary's device, created once. Without an adapter the GPU tests are skipped locally
/// with a message; when `CI` is set that is a failure.
pub fn gpu() -> Option<&'static Gpu> {
    static GPU: OnceLock<Option<Gpu>> = OnceLock::new();
    let gpu = GPU.get_or_init(|| match Gpu::headless() {
        Ok(gpu) => {
            eprintln!("GPU tests on {}", gpu.describe());
            Some(gpu)
        }
        Err(e) => {
            if std::env::var_os("CI").is_some() {
                panic!("CI is set but no GPU adapter is available: {e}");
            }
            eprintln!("skipping GPU test: {e}");
            None
        }
    });
    gpu.as_ref()
}

/// Relative difference |a - b| / max(|b|, floor), per component, the largest of three.
pub fn relative_error(actual: [f32; 3], expected: [f32; 3], floor: f32) -> f32 {
    (0..3).map(|i| (actual[i] - expected[i]).abs() / expected[i].abs().max(floor)).fold(0.0, f32::max)
}

/// A scratch folder for files a test writes (under `target/`, so `cargo clean` removes it).
pub fn scratch_dir(name: &str) -> std::path::PathBuf {
    let workspace = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("workspace root");
    let dir = workspace.join("target/test-scratch").join(name);
    std::fs::create_dir_all(&dir).expect("create scratch dir");
    dir
}

/// The third-party test assets (`PBR_ASSETS`, else `../shared/assets` beside the project).
/// Missing assets skip locally with a message and fail when `CI` is set.
pub fn assets_dir() -> Option<std::path::PathBuf> {
    let dir = std::env::var_os("PBR_ASSETS").map(std::path::PathBuf::from).unwrap_or_else(|| {
        let workspace = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("workspace root");
        workspace.parent().unwrap_or(workspace).join("shared/assets")
    });
    if dir.join("models").is_dir() {
        return Some(dir);
    }
    if std::env::var_os("CI").is_some() {
        panic!("CI is set but the test assets are missing at {} (set PBR_ASSETS)", dir.display());
    }
    eprintln!("skipping: no test assets at {}", dir.display());
    None
}

/// Every `.gltf` and `.glb` file under `dir`, sorted.
pub fn model_files(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else { continue };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "gltf" || e == "glb") {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

/// A 2x2 quad in the XY plane facing +Z, with UV (0, 0) at the top left and (1, 1) at the bottom
/// right.
pub fn quad() -> engine::MeshData {
    let corners = [(-1.0, 1.0, 0.0, 0.0), (-1.0, -1.0, 0.0, 1.0), (1.0, -1.0, 1.0, 1.0), (1.0, 1.0, 1.0, 0.0)];
    engine::MeshData {
        vertices: corners
            .iter()
            .map(|&(x, y, u, v)| engine::Vertex::new(glam::Vec3::new(x, y, 0.0), glam::Vec3::Z, [u, v]))
            .collect(),
        indices: vec![0, 1, 2, 0, 2, 3],
    }
}

/// Nearest filtering without mips, clamped: each texel reads exactly.
pub const NEAREST: engine::SamplerSettings = engine::SamplerSettings {
    wrap_u: engine::WrapMode::ClampToEdge,
    wrap_v: engine::WrapMode::ClampToEdge,
    mag_filter: engine::Filter::Nearest,
    min_filter: engine::Filter::Nearest,
    mipmap_filter: None,
};

pub mod counting;
/// The engine's FLIP, under the name the tests have always used.
pub use engine::compare::flip;
pub mod samples;

/// Compares a render with `tests/goldens/NAME.png` by FLIP: mean ≤ `mean_max` and 99th percentile
/// ≤ `p99_max`. A missing golden fails (set `GOLDEN_UPDATE=1` to write it); a failure writes
/// `NAME-actual.png` and `NAME-diff.png` (the FLIP heat map) to the scratch folder.
pub fn assert_matches_golden(name: &str, image: &engine::RenderedImage, mean_max: f32, p99_max: f32) {
    let workspace = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("workspace root");
    let golden_path = workspace.join("tests/goldens").join(format!("{name}.png"));
    let scratch = scratch_dir("goldens");
    let save = |path: &std::path::Path, rgba: &[u8]| {
        image::save_buffer(path, rgba, image.width, image.height, image::ExtendedColorType::Rgba8).expect("write png")
    };
    if std::env::var_os("GOLDEN_UPDATE").is_some() {
        std::fs::create_dir_all(golden_path.parent().unwrap()).unwrap();
        save(&golden_path, &image.ldr);
        eprintln!("wrote golden {}", golden_path.display());
        return;
    }
    let actual_path = scratch.join(format!("{name}-actual.png"));
    let Ok(golden) = image::open(&golden_path) else {
        save(&actual_path, &image.ldr);
        panic!(
            "missing golden {} (actual image: {}; GOLDEN_UPDATE=1 writes it)",
            golden_path.display(),
            actual_path.display()
        );
    };
    let golden = golden.to_rgba8();
    assert_eq!(golden.dimensions(), (image.width, image.height), "{name}: golden size");
    let map = flip::flip(golden.as_raw(), &image.ldr, image.width, image.height).expect("golden and image sizes match");
    let (mean, p99) = (flip::mean(&map), flip::percentile(&map, 0.99));
    eprintln!("{name}: FLIP mean {mean:.4}, p99 {p99:.4}");
    if mean > mean_max || p99 > p99_max {
        save(&actual_path, &image.ldr);
        let diff_path = scratch.join(format!("{name}-diff.png"));
        save(&diff_path, &flip::heat_image(&map));
        panic!(
            "{name}: FLIP mean {mean:.4} (max {mean_max}), p99 {p99:.4} (max {p99_max}) against {}; actual {}, diff {}",
            golden_path.display(),
            actual_path.display(),
            diff_path.display()
        );
    }
}

/// Every pixel the figure covers fully in all of `images` (their background transparent).
pub fn covered(images: &[&engine::RenderedImage]) -> Vec<(u32, u32)> {
    let Some(first) = images.first() else { return Vec::new() };
    let mut out = Vec::new();
    for y in 0..first.height {
        for x in 0..first.width {
            if images.iter().all(|i| i.hdr_pixel(x, y)[3] >= 0.999) {
                out.push((x, y));
            }
        }
    }
    out
}

/// Asserts `whole` = the sum of `parts` at every pixel all of them cover (more than 1000),
/// within `tolerance` of the whole (with a small absolute floor for near-black pixels), and
/// returns how many pixels were checked: how the shading modes' parts are checked to add up.
pub fn assert_sums(
    label: &str,
    whole: &engine::RenderedImage,
    parts: &[&engine::RenderedImage],
    tolerance: f32,
) -> usize {
    let mut all = vec![whole];
    all.extend_from_slice(parts);
    let pixels = covered(&all);
    let mut worst = (0.0f32, String::new());
    for &(x, y) in &pixels {
        let w = whole.hdr_pixel(x, y);
        for (c, &wc) in w.iter().take(3).enumerate() {
            let sum: f32 = parts.iter().map(|p| p.hdr_pixel(x, y)[c]).sum();
            let err = (sum - wc).abs() / wc.abs().max(0.02);
            if err > worst.0 {
                worst = (err, format!("({x},{y}) channel {c}: whole {wc} vs parts {sum}"));
            }
        }
    }
    assert!(pixels.len() > 1000, "{label}: only {} covered pixels", pixels.len());
    assert!(worst.0 <= tolerance, "{label}: {:.3}% at {}", worst.0 * 100.0, worst.1);
    pixels.len()
}

/// `world` rendered in every shading mode, each checked to hold no negative or undefined value
/// (`what` names the scene in a failure): what the modes' sums are checked on.
pub fn every_mode(
    world: &mut hecs::World,
    renderer: &mut engine::Renderer,
    what: &str,
) -> std::collections::HashMap<engine::ShadingMode, engine::RenderedImage> {
    let mut images = std::collections::HashMap::new();
    for mode in engine::ShadingMode::ALL {
        renderer.settings.mode = mode;
        let image =
            engine::render_image(world, renderer).unwrap_or_else(|e| panic!("{what}, mode {}: {e}", mode.name()));
        assert!(
            image.hdr.iter().all(|v| v.is_finite() && *v >= 0.0),
            "{what}, mode {}: a negative or NaN value",
            mode.name()
        );
        images.insert(mode, image);
    }
    images
}

/// Asserts each channel of `got` is within `tolerance` of `expected`'s, relatively (with a floor
/// of 1e-3 for near-black channels); `what` names the value in a failure.
pub fn close(what: &str, got: [f32; 3], expected: [f32; 3], tolerance: f32) {
    for c in 0..3 {
        let err = (got[c] - expected[c]).abs() / expected[c].abs().max(1e-3);
        assert!(err <= tolerance, "{what} channel {c}: {got:?} vs expected {expected:?}");
    }
}

/// Asserts, for each (label, whole, parts) of `sums`, that the mode `whole` of `images` is the
/// sum of the modes `parts` within 0.5% ([`assert_sums`]); `what` names the scene in a failure.
pub fn assert_mode_sums(
    images: &std::collections::HashMap<engine::ShadingMode, engine::RenderedImage>,
    what: &str,
    sums: &[(&str, engine::ShadingMode, &[engine::ShadingMode])],
) {
    for &(label, whole, parts) in sums {
        let parts: Vec<&engine::RenderedImage> = parts.iter().map(|m| &images[m]).collect();
        assert_sums(&format!("{what}: {label}"), &images[&whole], &parts, 0.005);
    }
}

/// Asserts that each of `modes` shows something in `images` (a channel above 0.01 somewhere):
/// no sum holds because a part of it is zero.
pub fn assert_not_black(
    images: &std::collections::HashMap<engine::ShadingMode, engine::RenderedImage>,
    what: &str,
    modes: &[engine::ShadingMode],
) {
    for mode in modes {
        let peak = images[mode].hdr.iter().fold(0.0f32, |a, &b| a.max(b));
        assert!(peak > 0.01, "{what}: mode {} is black", mode.name());
    }
}

/// `world` in `mode` from the raster path and from a `spp`-sample reference in the raster path's
/// own light model (`ReferenceOptions::unoccluded`) under the uniform environment `environment`,
/// both at the renderer's size: the pair a hand-computed pixel is checked in.
pub fn raster_and_unoccluded_reference(
    world: &mut hecs::World,
    renderer: &mut engine::Renderer,
    (mode, environment): (engine::ShadingMode, [f32; 3]),
    spp: u32,
) -> (engine::RenderedImage, engine::RenderedImage) {
    use engine::reference::{Environment, Reference, ReferenceOptions};
    use std::sync::atomic::{AtomicBool, AtomicU64};
    renderer.settings.mode = mode;
    let raster = engine::render_image(world, renderer).unwrap();
    let environment = Environment::load(&engine::EnvironmentSource::Uniform(environment)).unwrap();
    let (width, height) = renderer.size();
    let scene = engine::systems::reference_scene(world, renderer, &environment, width, height);
    let mut reference = Reference::new(std::sync::Arc::new(scene), ReferenceOptions::unoccluded(), 1).unwrap();
    assert!(reference.add_samples(spp, &AtomicBool::new(false), &AtomicU64::new(0)));
    (raster, reference.image().to_rendered(&renderer.settings))
}

/// The mean HDR colour of the central `side` x `side` pixels of `image`.
pub fn centre_mean(image: &engine::RenderedImage, side: u32) -> [f32; 3] {
    let (x0, y0) = ((image.width - side) / 2, (image.height - side) / 2);
    let mut sum = [0.0f32; 3];
    for y in y0..y0 + side {
        for x in x0..x0 + side {
            let p = image.hdr_pixel(x, y);
            (0..3).for_each(|c| sum[c] += p[c]);
        }
    }
    sum.map(|s| s / (side * side) as f32)
}

/// A unit sphere of `material` lit by the beach panorama (`assets`' spiaggia), a sun from the
/// front and a point light behind it (whose light passes through a transmissive sphere), in front
/// of a lit grey wall, with no sky: the scene the modes' sums are checked in with the
/// transmitted parts.
pub fn sphere_before_a_wall(
    renderer: &mut engine::Renderer,
    assets: &std::path::Path,
    material: engine::PbrMaterial,
) -> hecs::World {
    use engine::{Camera, Light, Mesh, OrbitCamera, PbrMaterial, Transform};
    use glam::Vec3;
    let source = engine::EnvironmentSource::Panorama(assets.join("env/spiaggia_di_mondello_1k.hdr"));
    renderer.load_environment(&source, &engine::IblSettings::default(), None).unwrap();
    // No sky: the parts of a radiance view each show it, so they would sum to thrice it.
    renderer.settings.background = engine::Background::Transparent;
    let mut world = hecs::World::new();
    world.spawn((Mesh(renderer.add_mesh(&engine::uv_sphere(1.0, 64, 32)).unwrap()), material, Transform::IDENTITY));
    let wall = Transform { translation: Vec3::new(0.0, 0.0, -2.0), scale: Vec3::splat(3.0), ..Transform::IDENTITY };
    world.spawn((Mesh(renderer.add_mesh(&quad()).unwrap()), PbrMaterial::with_factors([0.5; 3], 0.0, 0.8), wall));
    world.spawn((
        Camera::default(),
        OrbitCamera { theta: 20.0, phi: 80.0, radius: 3.5, target: Vec3::ZERO }.transform(),
    ));
    world.spawn((Light::directional([1.0, 0.95, 0.9], 3.0), Transform::looking_along(Vec3::new(-0.3, -0.5, -1.0))));
    world.spawn((Light::point([0.6, 0.8, 1.0], 6.0, None), Transform::from_translation(Vec3::new(0.3, 0.2, -1.5))));
    world
}
