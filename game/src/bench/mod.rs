//! `game bench`: file-to-first-frame timing of a model, split into phases, or (with --env) the
//! environment bake and a cached start, median of several runs, printed as JSON; or (with
//! --scene) what a frame costs ([`frames`]), one JSON line per run.

pub mod frames;

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use serde_json::{Value, json};

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// glTF model to load (default: models/DamagedHelmet/glTF/DamagedHelmet.gltf under
    /// $PBR_ASSETS, or under ../shared/assets from the working directory).
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// Number of runs; each makes a new device, renderer and world, as a fresh start would
    /// (default 5, and 1 with --scene).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub runs: Option<u32>,
    /// Size of the first frame.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..=8192))]
    pub size: u32,
    /// Time an environment instead (.hdr/.exr, `{face}` pattern, sky, white or R,G,B): per run a
    /// fresh device and renderer, the first bake (pipelines compiled on the way), a full bake
    /// with warm pipelines, and a start from the disk cache; default settings.
    #[arg(long, value_name = "SOURCE", value_parser = engine::EnvironmentSource::parse, conflicts_with = "model")]
    pub env: Option<engine::EnvironmentSource>,
    /// Time frames of a scene instead: helmet, spheres, many, many-dynamic or skinned (`frames` below);
    /// prints one JSON line per run.
    #[arg(long, value_enum, conflicts_with_all = ["model", "env"])]
    pub scene: Option<frames::SceneName>,
    /// Cubes in the many scenes; tentacles in the skinned scene.
    #[arg(long, default_value_t = 1000, requires = "scene", value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub n: u32,
    /// Frames timed per run, after 30 untimed ones.
    #[arg(long, default_value_t = 100, requires = "scene", value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub frames: u32,
    /// Frame width with --scene.
    #[arg(long, default_value_t = 1280, requires = "scene", value_parser = clap::value_parser!(u32).range(1..=8192))]
    pub width: u32,
    /// Frame height with --scene.
    #[arg(long, default_value_t = 720, requires = "scene", value_parser = clap::value_parser!(u32).range(1..=8192))]
    pub height: u32,
    /// Present to a real window (vsync off) instead of offscreen; one run per process.
    #[arg(long, requires = "scene")]
    pub window: bool,
    /// Also append each run's JSON line to FILE.
    #[arg(long, value_name = "FILE", requires = "scene")]
    pub json_out: Option<PathBuf>,
    /// The scene's sun casts no shadow (the frame as it was before shadow maps).
    #[arg(long, requires = "scene")]
    pub no_shadows: bool,
    /// How the sun's shadow map is filtered.
    #[arg(long, value_name = "FILTER", default_value = "bilinear", requires = "scene", value_parser = crate::cli::shadow_filter())]
    pub shadow_filter: engine::ShadowFilter,
}

/// Seconds per phase of one run.
#[derive(Clone, Copy, Debug, Default)]
struct Run {
    device: f64,
    pipelines: f64,
    parse: f64,
    decode: f64,
    mips_cpu: f64,
    upload: f64,
    first_frame: f64,
    /// From the start (device creation included: the load overlaps it) to the first frame.
    total: f64,
    /// A second frame of the same scene: what a frame costs once everything is resident.
    next_frame: f64,
}

/// The third-party assets: $PBR_ASSETS, else ../shared/assets from the working directory.
pub fn assets_dir() -> PathBuf {
    std::env::var_os("PBR_ASSETS").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("../shared/assets"))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    if let Some(scene) = args.scene {
        return run_scene(args, scene);
    }
    let count = args.runs.unwrap_or(5);
    if let Some(env) = &args.env {
        return run_environment(env, count);
    }
    let model = match &args.model {
        Some(m) => m.clone(),
        None => assets_dir().join("models/DamagedHelmet/glTF/DamagedHelmet.gltf"),
    };
    let mut runs = Vec::new();
    let mut adapter = String::new();
    for i in 0..count {
        let start = Instant::now();
        // The file is parsed and its images decoded while the device and pipelines are made.
        let load = engine::ModelLoad::start(&model, None);
        let gpu = engine::Gpu::headless()?;
        adapter = gpu.describe();
        let device = start.elapsed().as_secs_f64();
        let t = Instant::now();
        let mut renderer = engine::Renderer::new(&gpu, args.size, args.size)?;
        engine::warm_up(&mut renderer)?;
        let pipelines = t.elapsed().as_secs_f64();
        let mut world = hecs::World::new();
        let loaded = load.wait(&mut renderer, &mut world)?;
        let (lo, hi) = loaded.bounds.unwrap_or((glam::Vec3::splat(-1.0), glam::Vec3::ONE));
        let orbit =
            engine::OrbitCamera { theta: 0.0, phi: 90.0, radius: (hi - lo).length() * 1.3, target: (lo + hi) * 0.5 };
        world.spawn((engine::Camera::default(), orbit.transform()));
        world.spawn((
            engine::Light::directional([1.0; 3], 3.0),
            engine::Transform::looking_along(glam::Vec3::new(-1.0, -1.0, -1.0)),
        ));
        let t = Instant::now();
        engine::render_image(&mut world, &mut renderer)?;
        let first_frame = t.elapsed().as_secs_f64();
        let total = start.elapsed().as_secs_f64();
        let t = Instant::now();
        engine::render_image(&mut world, &mut renderer)?;
        let next_frame = t.elapsed().as_secs_f64();
        let r = Run {
            device,
            pipelines,
            parse: loaded.timings.parse,
            decode: loaded.timings.decode,
            mips_cpu: loaded.timings.mips_cpu,
            upload: loaded.timings.upload,
            first_frame,
            next_frame,
            total,
        };
        eprintln!(
            "run {i}: total {:.3}s (device {:.3}, pipelines+warm-up {:.3} || parse {:.3} + decode {:.3} [mips {:.3} CPU-s]; upload {:.3} (overlapped); first frame {:.3}; next frame {:.3})",
            r.total, r.device, r.pipelines, r.parse, r.decode, r.mips_cpu, r.upload, r.first_frame, r.next_frame
        );
        runs.push(r);
    }
    let m = |f: fn(&Run) -> f64| rounded(median(runs.iter().map(f).collect()), 4);
    let summary = json!({
        "bench": "load",
        "model": model.to_string_lossy(),
        "adapter": adapter,
        "runs": runs.len(),
        "median_s": {
            "file_to_first_frame": m(|r| r.total),
            "device": m(|r| r.device),
            "pipelines": m(|r| r.pipelines),
            "parse": m(|r| r.parse),
            "decode": m(|r| r.decode),
            "mips_cpu_in_decode": m(|r| r.mips_cpu),
            "upload": m(|r| r.upload),
            "first_frame": m(|r| r.first_frame),
            "next_frame": m(|r| r.next_frame),
        },
    });
    println!("{summary}");
    Ok(())
}

/// Seconds per phase of one environment run.
#[derive(Clone, Copy, Debug, Default)]
struct EnvRun {
    read: f64,
    decode: f64,
    first_bake: f64,
    warm_bake: f64,
    cached_start: f64,
}

fn run_environment(source: &engine::EnvironmentSource, runs: u32) -> anyhow::Result<()> {
    use engine::ibl::{LoadedSource, read_source};
    let settings = engine::IblSettings::default();
    let cache = std::env::temp_dir().join(format!("pbr-lab-bench-{}", std::process::id()));
    let mut results = Vec::new();
    let mut adapter = String::new();
    for i in 0..runs {
        let gpu = engine::Gpu::headless()?;
        adapter = gpu.describe();
        let mut renderer = engine::Renderer::new(&gpu, 64, 64)?;
        let mut timings = engine::IblTimings::default();
        let bake_once = |renderer: &mut engine::Renderer, timings: &mut engine::IblTimings| -> anyhow::Result<f64> {
            let LoadedSource::Bake(prepared) = read_source(source, &settings, None, timings)? else {
                anyhow::bail!("a read without a cache folder came from the cache");
            };
            let t = Instant::now();
            // A fresh LUT every time: the "full bake" includes it.
            let maps = renderer.bake_environment(prepared, settings)?;
            gpu.wait_idle()?;
            let seconds = t.elapsed().as_secs_f64();
            drop(maps);
            Ok(seconds)
        };
        let first_bake = bake_once(&mut renderer, &mut timings)?;
        let warm_bake = bake_once(&mut renderer, &mut timings)?;
        // Fill the cache, then time a start from it: read + hash + check + upload.
        renderer.load_environment(source, &settings, Some(&cache))?;
        let t = Instant::now();
        let cached = renderer.load_environment(source, &settings, Some(&cache))?;
        gpu.wait_idle()?;
        let cached_start = t.elapsed().as_secs_f64();
        if !cached.cached {
            anyhow::bail!("the second load did not come from the cache");
        }
        let r = EnvRun { read: timings.read, decode: timings.decode, first_bake, warm_bake, cached_start };
        eprintln!(
            "run {i}: read {:.3}s, decode {:.3}s, first bake {:.3}s, warm bake {:.3}s, cached start {:.4}s",
            r.read, r.decode, r.first_bake, r.warm_bake, r.cached_start
        );
        results.push(r);
    }
    let _ = std::fs::remove_dir_all(&cache);
    let m = |f: fn(&EnvRun) -> f64| rounded(median(results.iter().map(f).collect()), 4);
    let summary = json!({
        "bench": "ibl",
        "env": source.describe(),
        "adapter": adapter,
        "runs": results.len(),
        "settings": format!("{settings:?}"),
        "median_s": {
            "read": m(|r| r.read),
            "decode": m(|r| r.decode),
            "first_bake": m(|r| r.first_bake),
            "warm_bake": m(|r| r.warm_bake),
            "cached_start": m(|r| r.cached_start),
        },
    });
    println!("{summary}");
    Ok(())
}

/// `game bench --scene`: per run a fresh device, renderer and scene, the warm-up, then the timed
/// frames; one JSON line per run (and appended to --json-out).
fn run_scene(args: &BenchArgs, scene: frames::SceneName) -> anyhow::Result<()> {
    let runs = args.runs.unwrap_or(1);
    if args.window && runs > 1 {
        anyhow::bail!("--window runs once per process (a window system allows one event loop); run it again");
    }
    frames::check_assets(scene)?;
    for _ in 0..runs {
        // Startup of the first run counts from the process start, later ones from their own.
        let start = if args.runs.is_none() || runs == 1 { crate::process_start() } else { Instant::now() };
        let mut startup = None;
        let mark = || Some(start.elapsed().as_secs_f64() * 1e3);
        let (times, gpu, msaa) = if args.window {
            frames::run_windowed(
                scene,
                (args.n, (!args.no_shadows).then_some(args.shadow_filter)),
                (args.width, args.height),
                args.frames as usize,
                || startup = mark(),
            )?
        } else {
            let load = frames::start(scene);
            let gpu = engine::Gpu::headless()?;
            let mut renderer = engine::Renderer::new(&gpu, args.width, args.height)?;
            let mut built = frames::build(
                &mut renderer,
                scene,
                (args.n, (!args.no_shadows).then_some(args.shadow_filter)),
                engine::OFFSCREEN_FORMAT,
                load,
            )?;
            let times = frames::run_offscreen(&mut renderer, &mut built, args.frames as usize, || startup = mark())?;
            let msaa = renderer.msaa_samples();
            (times, gpu, msaa)
        };
        let n = matches!(scene, frames::SceneName::Many | frames::SceneName::ManyDynamic | frames::SceneName::Skinned)
            .then_some(args.n);
        let systems_ms = (!times.systems.is_empty()).then(|| median(times.systems.clone()));
        // Per skinned entity and vertex: the CPU's frame (systems, encoding, submission), its
        // systems alone, and the wall time.
        let skinned = (scene == frames::SceneName::Skinned).then(|| {
            let entities = f64::from(args.n);
            let vertices = entities * engine::assets::samples::TENTACLE_VERTICES as f64;
            json!({
                "entities": args.n,
                "vertices": vertices,
                "cpu_us_per_entity": rounded(median(times.cpu.clone()) * 1e3 / entities, 3),
                "systems_us_per_entity": systems_ms.map(|ms| rounded(ms * 1e3 / entities, 3)),
                "wall_ns_per_vertex": rounded(median(times.wall.clone()) * 1e6 / vertices, 3),
                // The whole frame's GPU time (where the adapter has timestamps) per posed vertex.
                "gpu_ns_per_vertex": (!times.gpu.is_empty())
                    .then(|| rounded(median(times.gpu.iter().map(|t| t.total_ms).collect()) * 1e6 / vertices, 3)),
            })
        });
        let gpu_pass_ms = if times.gpu.is_empty() {
            Value::Null
        } else {
            json!({
                "instances": gpu_median(&times, |t| t.instances_ms),
                "scene": gpu_median(&times, |t| t.scene_ms),
                "tonemap": gpu_median(&times, |t| t.tonemap_ms),
            })
        };
        let line = json!({
            "bench": "frame",
            "scene": scene.name(),
            "n": n,
            "frames": times.wall.len(),
            "width": args.width,
            "height": args.height,
            "msaa": msaa,
            "window": args.window,
            "shadows": (!args.no_shadows).then(|| args.shadow_filter.name()),
            "adapter": gpu.info.name,
            "backend": gpu.info.backend.to_string(),
            "median_frame_ms": rounded(median(times.wall.clone()), 3),
            "p90_frame_ms": rounded(frames::quantile(&times.wall, 0.9), 3),
            "cpu_frame_ms": rounded(median(times.cpu.clone()), 3),
            "systems_ms": systems_ms.map(|ms| rounded(ms, 3)),
            "skinned": skinned,
            "gpu_frame_ms": gpu_median(&times, |t| t.total_ms),
            "gpu_pass_ms": gpu_pass_ms,
            "startup_ms": startup.map(|ms| rounded(ms, 1)),
        });
        println!("{line}");
        if let Some(path) = &args.json_out {
            use std::io::Write as _;
            let mut file = std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(path)
                .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
            writeln!(file, "{line}").map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        }
    }
    Ok(())
}

/// The median of one GPU time over the run's frames, to 3 decimals (`null` without timestamps).
fn gpu_median(times: &frames::FrameTimes, f: fn(&engine::render::timing::PassTimings) -> f64) -> Value {
    if times.gpu.is_empty() {
        return Value::Null;
    }
    rounded(median(times.gpu.iter().map(f).collect()), 3)
}

/// `x` rounded to `decimals` decimals as a JSON number (as `{:.N}` wrote it); `null` when it is
/// not finite, which JSON cannot hold.
pub fn rounded(x: f64, decimals: i32) -> Value {
    let scale = 10f64.powi(decimals);
    serde_json::Number::from_f64((x * scale).round() / scale).map_or(Value::Null, Value::Number)
}
