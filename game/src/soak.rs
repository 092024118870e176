//! `game soak`: a long session in one process, to show that memory stays flat. Two phases, each
//! measured after a warm-up that visits every figure and environment `--warm-up` times:
//! - swaps: the figure (model files, or the built-in sphere, opaque or of glass) and the environment are replaced
//!   `--swaps` times, cycling through all of them, one frame drawn after each;
//! - orbit: `--frames` frames with the camera circling the figure.
//!
//! Each phase ends in the state it started in (the first figure and environment), and reports
//! the renderer's counters (meshes, textures, materials, GPU bytes, CPU copies) and the process's
//! own resident memory (anonymous pages, after the allocator returns its free pages) at its start, its end and its
//! peak, and the median resident memory over its first and last tenth, as one JSON line.
//! `--check` exits non-zero unless the counters end where they started, the bytes within 5%, and
//! the last tenth's median memory within 5% of the first's.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context as _;
use clap::Args;
use engine::{
    Camera, EnvironmentSource, Gpu, IblSettings, Light, OrbitCamera, PbrMaterial, ProceduralSky, Renderer, Transform,
};
use glam::Vec3;
use serde_json::{Value, json};

use crate::bench::rounded;

#[derive(Debug, Args)]
pub struct SoakArgs {
    /// A figure to swap through: `sphere` (the built-in sphere), `glass` (the same sphere of
    /// clear glass, a volume: its frames take the scene copy) or a glTF file; repeatable.
    /// Default: the sphere and every model of $PBR_ASSETS (or ../shared/assets) that is present
    /// among DamagedHelmet, Avocado, Box, Cube and WaterBottle.
    #[arg(long = "model", value_name = "sphere|glass|FILE")]
    pub models: Vec<String>,
    /// An environment to swap through (as `game render --env`); repeatable. Default: the
    /// procedural sky and the panoramas in the assets' env folder.
    #[arg(long = "env", value_name = "SOURCE", value_parser = EnvironmentSource::parse)]
    pub envs: Vec<EnvironmentSource>,
    /// Figure and environment swaps (each replaces both, then draws a frame).
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub swaps: u32,
    /// Frames of orbiting.
    #[arg(long, default_value_t = 10_000, value_parser = clap::value_parser!(u32).range(1..=10_000_000))]
    pub frames: u32,
    /// Frame width in pixels.
    #[arg(long, default_value_t = 320, value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub width: u32,
    /// Frame height in pixels.
    #[arg(long, default_value_t = 240, value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub height: u32,
    /// Rounds of the warm-up before the first measurement: each shows every figure once. Memory
    /// takes a step over the first few loads of a large model (the allocator's and the driver's
    /// pools), then stays flat.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub warm_up: u32,
    /// Print a sample (resident memory and counters) on stderr every N swaps and every N frames.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub trace: Option<u32>,
    /// Exit with status 1 unless each phase's counters end where they started and its memory
    /// (the median of its last tenth against its first) within 5%.
    #[arg(long)]
    pub check: bool,
    /// Folder of baked environments (as `game render --ibl-cache`; default: the user's cache).
    #[arg(long, value_name = "DIR")]
    pub ibl_cache: Option<PathBuf>,
}

/// One sample of what the session holds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Sample {
    rss_bytes: u64,
    meshes: usize,
    textures: usize,
    materials: usize,
    gpu_bytes: u64,
    cpu_copy_bytes: u64,
}

impl Sample {
    fn take(renderer: &Renderer) -> Self {
        let stats = renderer.stats();
        Self {
            rss_bytes: resident_bytes().unwrap_or(0),
            meshes: stats.meshes,
            textures: stats.textures,
            materials: stats.materials,
            gpu_bytes: stats.buffer_bytes,
            cpu_copy_bytes: stats.cpu_copy_bytes,
        }
    }

    fn max(self, o: Self) -> Self {
        Self {
            rss_bytes: self.rss_bytes.max(o.rss_bytes),
            meshes: self.meshes.max(o.meshes),
            textures: self.textures.max(o.textures),
            materials: self.materials.max(o.materials),
            gpu_bytes: self.gpu_bytes.max(o.gpu_bytes),
            cpu_copy_bytes: self.cpu_copy_bytes.max(o.cpu_copy_bytes),
        }
    }

    fn json(&self) -> Value {
        json!({
            "rss_mib": mib(self.rss_bytes, 1),
            "meshes": self.meshes,
            "textures": self.textures,
            "materials": self.materials,
            "gpu_mib": mib(self.gpu_bytes, 2),
            "cpu_copy_mib": mib(self.cpu_copy_bytes, 2),
        })
    }

    /// What grew from this sample to `end`, taken in the same state: counts of resources must be
    /// equal, bytes within 5% (resident memory is judged on many samples: [`Phase::problems`]).
    fn holds(&self, end: &Self) -> Vec<String> {
        let mut problems = Vec::new();
        let within = |a: u64, b: u64| (b as f64) <= a as f64 * 1.05;
        if (self.meshes, self.textures, self.materials) != (end.meshes, end.textures, end.materials) {
            problems.push(format!(
                "resources went from {} meshes, {} textures, {} materials to {}, {}, {}",
                self.meshes, self.textures, self.materials, end.meshes, end.textures, end.materials
            ));
        }
        for (name, a, b) in
            [("GPU bytes", self.gpu_bytes, end.gpu_bytes), ("CPU copy bytes", self.cpu_copy_bytes, end.cpu_copy_bytes)]
        {
            if !within(a, b) {
                problems.push(format!("{name} grew from {a} to {b} bytes, more than 5%"));
            }
        }
        problems
    }
}

/// The process's resident memory that is its own (Linux `/proc/self/statm`: resident less
/// shared, which is anonymous memory; `None` elsewhere), after the C allocator has given its free
/// pages back (glibc's `malloc_trim`): otherwise the free memory it keeps after a large model is
/// freed reads as growth, by a different amount each time (up to +30 MiB over 30 swaps, +10 MiB
/// over 150, in runs here). Live memory cannot be trimmed, so a leak still shows. The shared
/// (file-backed) pages are left out: the binary's and the driver's code (about 80 MiB of a debug
/// build) are evicted and faulted in again as the page cache pleases, which read as a 15 MiB step
/// in one soak of three.
fn resident_bytes() -> Option<u64> {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    #[allow(unsafe_code, reason = "one call into glibc, which has no safe binding here")]
    {
        unsafe extern "C" {
            fn malloc_trim(pad: usize) -> i32;
        }
        // SAFETY: malloc_trim only returns free memory to the system; it takes no pointers.
        unsafe { malloc_trim(0) };
    }
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let mut fields = statm.split_whitespace().skip(1);
    let resident: u64 = fields.next()?.parse().ok()?;
    let shared: u64 = fields.next()?.parse().ok()?;
    Some(resident.saturating_sub(shared) * 4096)
}

/// Pins glibc's mmap threshold at 1 MiB (`mallopt(M_MMAP_THRESHOLD)`), which also turns off
/// its dynamic adjustment: by default the threshold rises to the size of each large block freed
/// (up to 32 MiB), after which blocks of that size (an environment's maps, a mesh's vertices) come
/// from the heap instead of their own mapping, and memory the soak measures moves by their size
/// depending on when that happened. Pinned, every large block is mapped and unmapped alike.
fn fixed_mmap_threshold() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    #[allow(unsafe_code, reason = "one call into glibc, which has no safe binding here")]
    {
        unsafe extern "C" {
            fn mallopt(param: i32, value: i32) -> i32;
        }
        // glibc's M_MMAP_THRESHOLD.
        const M_MMAP_THRESHOLD: i32 = -3;
        // SAFETY: mallopt sets an allocator parameter; it takes no pointers.
        unsafe { mallopt(M_MMAP_THRESHOLD, 1 << 20) };
    }
}

/// A figure on screen: its entities, for despawning.
enum Shown {
    Sphere { entity: hecs::Entity, mesh: engine::MeshHandle },
    Model(engine::Model),
}

struct Session {
    renderer: Renderer,
    world: hecs::World,
    camera: hecs::Entity,
    shown: Option<Shown>,
    orbit: OrbitCamera,
    cache: Option<PathBuf>,
}

impl Session {
    fn show_figure(&mut self, figure: &str) -> anyhow::Result<()> {
        match self.shown.take() {
            Some(Shown::Sphere { entity, mesh }) => {
                let _ = self.world.despawn(entity);
                self.renderer.remove_mesh(mesh)?;
            }
            Some(Shown::Model(model)) => engine::despawn_model(&mut self.world, &mut self.renderer, &model),
            None => {}
        }
        let radius = if figure == "sphere" || figure == "glass" {
            let mesh = self.renderer.add_mesh(&engine::uv_sphere(1.0, 128, 64))?;
            let material = match figure {
                "glass" => engine::systems::prefab::glass_material(),
                _ => PbrMaterial::with_factors([0.8, 0.3, 0.2], 0.5, 0.4),
            };
            let entity = self.world.spawn((engine::Mesh(mesh), material, Transform::IDENTITY));
            self.shown = Some(Shown::Sphere { entity, mesh });
            // At the origin, whatever model was shown before: the orbit keeps it in view.
            self.orbit.target = Vec3::ZERO;
            1.0
        } else {
            let model = engine::load_model(&mut self.renderer, &mut self.world, std::path::Path::new(figure))?;
            let radius = model.bounds.map_or(1.0, |(min, max)| (max - min).length() * 0.5);
            let centre = model.bounds.map_or(Vec3::ZERO, |(min, max)| (min + max) * 0.5);
            self.orbit.target = centre;
            self.shown = Some(Shown::Model(model));
            radius
        };
        self.orbit.radius = 3.0 * radius.max(1e-3);
        Ok(())
    }

    fn show_environment(&mut self, env: &EnvironmentSource) -> anyhow::Result<()> {
        self.renderer.load_environment(env, &IblSettings::default(), self.cache.as_deref())?;
        Ok(())
    }

    fn frame(&mut self) -> anyhow::Result<()> {
        if let Ok(mut t) = self.world.get::<&mut Transform>(self.camera) {
            *t = self.orbit.transform();
        }
        // As the viewer draws (into a target instead of a window), waiting for each frame as
        // presentation would.
        let view = self.renderer.offscreen_view();
        engine::run_frame(
            &mut self.world,
            &mut self.renderer,
            engine::FrameOutput { view: &view, format: engine::OFFSCREEN_FORMAT, ui: None },
        )?;
        self.renderer.gpu().wait_idle()?;
        Ok(())
    }
}

fn default_figures() -> Vec<String> {
    let mut figures = vec!["sphere".to_string()];
    let assets = crate::bench::assets_dir();
    for name in ["DamagedHelmet", "Avocado", "Box", "Cube", "WaterBottle"] {
        let path = assets.join(format!("models/{name}/glTF/{name}.gltf"));
        if path.is_file() {
            figures.push(path.display().to_string());
        }
    }
    figures
}

fn default_envs() -> Vec<EnvironmentSource> {
    let mut envs = vec![EnvironmentSource::Sky(ProceduralSky::default())];
    if let Ok(dir) = std::fs::read_dir(crate::bench::assets_dir().join("env")) {
        let mut panoramas: Vec<PathBuf> = dir
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "hdr" || e == "exr"))
            .collect();
        panoramas.sort();
        envs.extend(panoramas.into_iter().map(EnvironmentSource::Panorama));
    }
    envs
}

/// The phase's figures at its start, end and peak, as one JSON line; and what broke the 5%.
struct Phase {
    /// Before the phase and after it, in the same state (the first figure and environment).
    start: Sample,
    end: Sample,
    peak: Sample,
    /// Resident memory of each sample taken during the phase, in order.
    rss: Vec<u64>,
    /// Samples per window of [`Phase::rss_window`] (whole cycles of figures for the swaps).
    window: usize,
    seconds: f64,
}

impl Phase {
    /// The median resident memory of the first and of the last `window` samples: one sample
    /// varies by about ±6% with what the allocator and the driver hold at that moment (a band of
    /// 297–333 MiB at the same figure over 360 swaps here), so a single start and end would judge
    /// noise; a leak moves the medians.
    fn rss_window(&self) -> (u64, u64) {
        let median = |v: &[u64]| {
            let mut v = v.to_vec();
            v.sort_unstable();
            v.get(v.len() / 2).copied().unwrap_or(0)
        };
        let w = self.window.min(self.rss.len());
        (median(&self.rss[..w]), median(&self.rss[self.rss.len() - w..]))
    }

    fn problems(&self) -> Vec<String> {
        let mut problems = self.start.holds(&self.end);
        let (first, last) = self.rss_window();
        if last as f64 > first as f64 * 1.05 {
            problems.push(format!(
                "resident memory grew from a median of {:.1} MiB over the first {} samples to {:.1} MiB over the last, more than 5%",
                first as f64 / 1048576.0,
                self.window,
                last as f64 / 1048576.0
            ));
        }
        problems
    }

    fn json(&self, count: u32) -> Value {
        let (first, last) = self.rss_window();
        json!({
            "count": count,
            "seconds": rounded(self.seconds, 1),
            "start": self.start.json(),
            "end": self.end.json(),
            "peak": self.peak.json(),
            "samples": self.rss.len(),
            "window": self.window,
            "rss_first_window_mib": mib(first, 1),
            "rss_last_window_mib": mib(last, 1),
            "within_5_percent": self.problems().is_empty(),
        })
    }
}

/// `bytes` in MiB, to `decimals` decimals, as a JSON number.
fn mib(bytes: u64, decimals: i32) -> Value {
    rounded(bytes as f64 / 1048576.0, decimals)
}

pub fn run(args: &SoakArgs) -> anyhow::Result<bool> {
    fixed_mmap_threshold();
    let figures = if args.models.is_empty() { default_figures() } else { args.models.clone() };
    let envs = if args.envs.is_empty() { default_envs() } else { args.envs.clone() };
    for figure in figures.iter().filter(|f| *f != "sphere" && *f != "glass") {
        anyhow::ensure!(std::path::Path::new(figure).is_file(), "{figure}: no such model file");
    }
    let gpu = Gpu::headless()?;
    let mut renderer = Renderer::new(&gpu, args.width, args.height)?;
    let mut world = hecs::World::new();
    world.spawn((Light::directional([1.0, 0.97, 0.92], 3.0), Transform::looking_along(Vec3::new(-1.0, -0.8, -0.6))));
    let camera = world.spawn((Camera::default(), Transform::IDENTITY));
    renderer.settings.tonemap = engine::Tonemap::AcesFitted;
    let cache = args.ibl_cache.clone().or_else(engine::ibl::cache::default_dir);
    let mut s = Session { renderer, world, camera, shown: None, orbit: OrbitCamera::default(), cache };

    // Warm-up: every figure and environment, `--warm-up` rounds (caches baked, pipelines built,
    // the allocator's and the driver's pools grown), then back to the first of each.
    let start = Instant::now();
    for round in 0..args.warm_up {
        for (i, figure) in figures.iter().enumerate() {
            s.show_figure(figure).with_context(|| format!("figure {figure}"))?;
            s.show_environment(&envs[(i + round as usize) % envs.len()])?;
            s.frame()?;
        }
    }
    for env in &envs {
        s.show_environment(env)?;
        s.frame()?;
    }
    s.show_figure(&figures[0])?;
    s.show_environment(&envs[0])?;
    s.frame()?;
    eprintln!(
        "soak: {} figures, {} environments, warm-up {:.1} s on {}",
        figures.len(),
        envs.len(),
        start.elapsed().as_secs_f64(),
        gpu.describe()
    );

    // Swaps, then back to the first figure and environment.
    let started = Instant::now();
    let first = Sample::take(&s.renderer);
    let mut peak = first;
    let mut rss = Vec::with_capacity(args.swaps as usize);
    for i in 1..=args.swaps as usize {
        s.show_figure(&figures[i % figures.len()])?;
        s.show_environment(&envs[(i / figures.len() + i) % envs.len()])?;
        s.frame()?;
        let sample = Sample::take(&s.renderer);
        if args.trace.is_some_and(|n| i % n as usize == 0) {
            eprintln!("soak: swap {i}: {}", sample.json());
        }
        rss.push(sample.rss_bytes);
        peak = peak.max(sample);
    }
    s.show_figure(&figures[0])?;
    s.show_environment(&envs[0])?;
    s.frame()?;
    // A tenth of the swaps, in whole cycles of the figures (at least one).
    let n = figures.len();
    let window = ((args.swaps as usize / 10) / n * n).max(n);
    let end = Sample::take(&s.renderer);
    let swaps = Phase { start: first, end, peak, rss, window, seconds: started.elapsed().as_secs_f64() };
    eprintln!("soak: {} swaps in {:.1} s", args.swaps, swaps.seconds);

    // Orbiting: one turn over the frames.
    let started = Instant::now();
    let first = Sample::take(&s.renderer);
    let mut peak = first;
    let mut rss = Vec::new();
    let theta0 = s.orbit.theta;
    for i in 0..args.frames {
        s.orbit.theta = theta0 + 360.0 * i as f32 / args.frames as f32;
        s.orbit.phi = 70.0 + 15.0 * (i as f32 * 0.01).sin();
        s.frame()?;
        if i % 50 == 0 {
            let sample = Sample::take(&s.renderer);
            if args.trace.is_some_and(|n| i % n == 0) {
                eprintln!("soak: frame {i}: {}", sample.json());
            }
            rss.push(sample.rss_bytes);
            peak = peak.max(sample);
        }
    }
    let window = (rss.len() / 10).max(1);
    let end = Sample::take(&s.renderer);
    let orbit = Phase { start: first, end, peak, rss, window, seconds: started.elapsed().as_secs_f64() };
    eprintln!("soak: {} frames in {:.1} s", args.frames, orbit.seconds);

    let report = json!({
        "adapter": gpu.describe(),
        "width": args.width,
        "height": args.height,
        "figures": figures.len(),
        "environments": envs.len(),
        "swaps": swaps.json(args.swaps),
        "orbit": orbit.json(args.frames),
    });
    println!("{report}");
    let mut ok = true;
    for (name, phase) in [("swaps", &swaps), ("orbit", &orbit)] {
        for problem in phase.problems() {
            eprintln!("soak: {name}: {problem}");
            ok = false;
        }
    }
    Ok(ok || !args.check)
}
