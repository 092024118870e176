//! `game bench --scene NAME`: what a frame costs, driven through the public API as an embedding
//! app drives it (systems, then the render graph; offscreen, or presented to a window).
//!
//! Each run builds its scene, draws [`WARM_UP_FRAMES`] frames that are not timed (software
//! drivers compile pipelines on first use), then times `--frames` frames: each frame's wall time
//! (systems, encoding and submission, and the wait for the GPU), and the CPU part alone (up to the
//! submission). One JSON line per run.

use std::time::Instant;

use engine::{Camera, Light, Mesh, OrbitCamera, PbrMaterial, Renderer, Transform};
use glam::{Quat, Vec3};

use super::assets_dir;

/// Frames drawn before timing starts.
pub const WARM_UP_FRAMES: usize = 30;

/// The benchmark scenes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SceneName {
    /// DamagedHelmet at distance 3, one directional light, IBL from spiaggia_di_mondello_1k.hdr, ACES.
    Helmet,
    /// The 7x7 metallic x roughness sphere grid, the same lighting.
    Spheres,
    /// N cubes in a grid, one shared mesh and material, each its own Transform entity, all in
    /// view, one directional light, no IBL.
    Many,
    /// `many` with every cube rotating every frame.
    ManyDynamic,
    /// N copies of the built-in tentacle (skinned to 8 joints, one morph target), all in view,
    /// each playing its `sway` clip at its own time; one directional light, no IBL.
    Skinned,
}

impl SceneName {
    pub fn name(self) -> &'static str {
        match self {
            SceneName::Helmet => "helmet",
            SceneName::Spheres => "spheres",
            SceneName::Many => "many",
            SceneName::ManyDynamic => "many-dynamic",
            SceneName::Skinned => "skinned",
        }
    }
}

/// A built scene: the world (in many-dynamic, every cube also has a [`Spin`]).
pub struct BenchScene {
    pub world: hecs::World,
}

/// A cube that turns every frame; its phase offset.
pub struct Spin(f32);

/// The files `scene` reads: the helmet's model and the panorama of the lit scenes.
pub fn asset_files(scene: SceneName) -> Vec<std::path::PathBuf> {
    let assets = assets_dir();
    let panorama = assets.join("env/spiaggia_di_mondello_1k.hdr");
    match scene {
        SceneName::Helmet => vec![assets.join("models/DamagedHelmet/glTF/DamagedHelmet.gltf"), panorama],
        SceneName::Spheres => vec![panorama],
        SceneName::Many | SceneName::ManyDynamic | SceneName::Skinned => Vec::new(),
    }
}

/// Fails, naming the file, when a file `scene` reads is missing: before any device or window is
/// made, so the offscreen and the windowed runs give the same error.
pub fn check_assets(scene: SceneName) -> anyhow::Result<()> {
    for path in asset_files(scene) {
        match std::fs::metadata(&path) {
            Ok(meta) if meta.is_file() => {}
            Ok(_) => anyhow::bail!("{}: not a file (scene {} reads it)", path.display(), scene.name()),
            Err(e) => anyhow::bail!(
                "{}: {e} (scene {} reads it from $PBR_ASSETS, else ../shared/assets from the working directory)",
                path.display(),
                scene.name()
            ),
        }
    }
    Ok(())
}

/// What a run starts before it has a device: the helmet's file read on a worker thread (parsed,
/// its images decoded), as an embedding app loads a model while it makes its window and device.
pub fn start(scene: SceneName) -> Option<engine::ModelLoad> {
    (scene == SceneName::Helmet)
        .then(|| engine::ModelLoad::start(&assets_dir().join("models/DamagedHelmet/glTF/DamagedHelmet.gltf"), None))
}

/// Builds `scene` (with `n` cubes for many and many-dynamic) into a new world on `renderer`, for
/// frames into `format`, its sun casting shadows filtered by `shadows` (`None`: no shadows);
/// `load` is what [`start`] started.
/// While the model loads, the pipelines of its frames are compiled ([`engine::warm_up_for`]).
pub fn build(
    renderer: &mut Renderer,
    scene: SceneName,
    (n, shadows): (u32, Option<engine::ShadowFilter>),
    format: wgpu::TextureFormat,
    load: Option<engine::ModelLoad>,
) -> anyhow::Result<BenchScene> {
    renderer.settings.shadows.enabled = shadows.is_some();
    renderer.settings.shadows.filter = shadows.unwrap_or_default();
    let mut world = hecs::World::new();
    let sun = (Light::directional([1.0, 0.96, 0.9], 3.0), Transform::looking_along(Vec3::new(-0.5, -1.0, -0.6)));
    let camera = Camera { fov_y: 45f32.to_radians(), ..Camera::default() };
    match scene {
        SceneName::Helmet | SceneName::Spheres => {
            let beach = engine::EnvironmentSource::Panorama(assets_dir().join("env/spiaggia_di_mondello_1k.hdr"));
            renderer.load_environment(
                &beach,
                &engine::IblSettings::default(),
                engine::ibl::cache::default_dir().as_deref(),
            )?;
            renderer.settings.tonemap = engine::Tonemap::AcesFitted;
            let (target, radius) = if let Some(load) = load {
                engine::warm_up_for(renderer, format)?;
                let model = load.wait(renderer, &mut world)?;
                let (lo, hi) = model.bounds.unwrap_or((Vec3::splat(-1.0), Vec3::ONE));
                ((lo + hi) * 0.5, 3.0)
            } else {
                let grid = engine::systems::grid_prefab(renderer, [0.9, 0.6, 0.3])?;
                grid.spawn(&mut world, Transform::IDENTITY);
                // The grid is 17 units across; this distance fills a 45° view with it.
                (Vec3::ZERO, 24.0)
            };
            world.spawn((camera, OrbitCamera { theta: 0.0, phi: 90.0, radius, target }.transform()));
        }
        SceneName::Many | SceneName::ManyDynamic => {
            let mesh = renderer.add_mesh(&engine::cube(0.6))?;
            let material = PbrMaterial::with_factors([0.8, 0.5, 0.3], 0.0, 0.5);
            // A cube of side k = ceil(cbrt(n)) cells, spacing 1, seen whole from its front.
            let k = (n as f64).cbrt().ceil().max(1.0) as u32;
            let half = (k as f32 - 1.0) * 0.5;
            for i in 0..n {
                let (x, y, z) = (i % k, (i / k) % k, i / (k * k));
                let at = Vec3::new(x as f32 - half, y as f32 - half, z as f32 - half);
                let entity = world.spawn((Mesh(mesh), material, Transform::from_translation(at)));
                if scene == SceneName::ManyDynamic {
                    let _ = world.insert_one(entity, Spin(i as f32 * 0.001));
                }
            }
            let radius = (half + 1.0) * 3f32.sqrt() / (22.5f32.to_radians()).sin() * 1.05;
            world.spawn((camera, OrbitCamera { theta: 30.0, phi: 70.0, radius, target: Vec3::ZERO }.transform()));
        }
        SceneName::Skinned => {
            let prefab = engine::systems::figures::tentacle_prefab(renderer)?;
            // A square of side k = ceil(sqrt(n)) in the XZ plane, spacing 1, seen from above the front.
            let k = (n as f64).sqrt().ceil().max(1.0) as u32;
            let half = (k as f32 - 1.0) * 0.5;
            for i in 0..n {
                let at = Vec3::new((i % k) as f32 - half, 0.0, (i / k) as f32 - half);
                let spawned = prefab.spawn(&mut world, Transform::from_translation(at));
                if let Ok(mut player) = world.get::<&mut engine::AnimationPlayer>(spawned.root) {
                    // Each at its own time (an irrational step, so no two share a pose).
                    player.time = (i as f32 * 0.618_034).rem_euclid(player.duration().max(1e-3));
                }
            }
            let radius = (half + 1.5) * 2f32.sqrt() / (22.5f32.to_radians()).sin() * 1.05;
            let target = Vec3::new(0.0, 1.0, 0.0);
            world.spawn((camera, OrbitCamera { theta: 20.0, phi: 60.0, radius, target }.transform()));
        }
    }
    world.spawn(sun);
    Ok(BenchScene { world })
}

/// Turns every spinning cube a little about its own axis (frame `frame`) and moves every
/// animation's clock by a 60 Hz frame: the app's work, done before the timed part of a frame.
pub fn animate(scene: &mut BenchScene, frame: usize) {
    engine::advance_animations(&mut scene.world, 1.0 / 60.0);
    for (t, spin) in scene.world.query_mut::<(&mut Transform, &Spin)>() {
        let angle = (frame as f32 * 0.02 + spin.0) % std::f32::consts::TAU;
        t.rotation = Quat::from_rotation_y(angle) * Quat::from_rotation_x(angle * 0.5);
    }
}

/// Frame times of one run, in milliseconds.
#[derive(Clone, Debug, Default)]
pub struct FrameTimes {
    pub wall: Vec<f64>,
    pub cpu: Vec<f64>,
    /// The systems' part of `cpu` ([`engine::systems::update_scene`]; offscreen runs).
    pub systems: Vec<f64>,
    /// Per frame, the GPU time of each pass (where the adapter has timestamp queries).
    pub gpu: Vec<engine::render::timing::PassTimings>,
}

/// The `q` quantile (0..1) of `values`, nearest rank.
pub fn quantile(values: &[f64], q: f64) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// Draws `frames` timed frames offscreen after the warm-up; `first_frame` is called after the
/// first one (startup ends there).
pub fn run_offscreen(
    renderer: &mut Renderer,
    scene: &mut BenchScene,
    frames: usize,
    mut first_frame: impl FnMut(),
) -> anyhow::Result<FrameTimes> {
    let view = renderer.offscreen_view();
    let gpu = renderer.gpu().clone();
    renderer.enable_gpu_timing();
    let mut times = FrameTimes::default();
    for frame in 0..WARM_UP_FRAMES + frames {
        animate(scene, frame);
        let start = Instant::now();
        let output = engine::FrameOutput { view: &view, format: engine::OFFSCREEN_FORMAT, ui: None };
        // run_frame in its two halves, so the systems' share is known.
        engine::systems::update_scene(&mut scene.world, renderer)?;
        let systems = start.elapsed().as_secs_f64() * 1e3;
        engine::render::graph::render_frame(&scene.world, renderer, output)?;
        let cpu = start.elapsed().as_secs_f64() * 1e3;
        gpu.wait_idle()?;
        let wall = start.elapsed().as_secs_f64() * 1e3;
        if frame == 0 {
            first_frame();
        }
        let passes = renderer.gpu_timings()?;
        if frame >= WARM_UP_FRAMES {
            times.wall.push(wall);
            times.cpu.push(cpu);
            times.systems.push(systems);
            times.gpu.extend(passes);
        }
    }
    Ok(times)
}

/// Draws `frames` timed frames presented to a new `width` x `height` window with vsync off,
/// after the warm-up. Returns the times and the adapter.
pub fn run_windowed(
    scene_name: SceneName,
    (n, shadows): (u32, Option<engine::ShadowFilter>),
    (width, height): (u32, u32),
    frames: usize,
    mut first_frame: impl FnMut(),
) -> anyhow::Result<(FrameTimes, engine::Gpu, u32)> {
    use winit::application::ApplicationHandler;
    use winit::event::WindowEvent;
    use winit::event_loop::{ActiveEventLoop, EventLoop};
    use winit::window::{Window, WindowId};

    struct Bench<'a> {
        scene_name: SceneName,
        n: u32,
        shadows: Option<engine::ShadowFilter>,
        size: (u32, u32),
        frames: usize,
        first_frame: &'a mut dyn FnMut(),
        load: Option<engine::ModelLoad>,
        state: Option<(std::sync::Arc<Window>, engine::Gpu, engine::WindowSurface, Renderer, BenchScene)>,
        frame: usize,
        times: FrameTimes,
        result: Option<anyhow::Result<()>>,
    }

    impl Bench<'_> {
        fn start(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<()> {
            let (w, h) = self.size;
            let attributes = Window::default_attributes()
                .with_title("game bench")
                .with_resizable(false)
                .with_inner_size(winit::dpi::PhysicalSize::new(w, h));
            let window = std::sync::Arc::new(event_loop.create_window(attributes)?);
            let (gpu, surface) = engine::Gpu::for_window(window.clone(), event_loop.owned_display_handle())?;
            let size = window.inner_size();
            let mut surface = engine::WindowSurface::new(&gpu, surface, window.clone(), size.width, size.height)?;
            surface.set_vsync(&gpu, false)?;
            let (sw, sh) = surface.size();
            let mut renderer = Renderer::new(&gpu, sw, sh)?;
            renderer.enable_gpu_timing();
            let scene =
                build(&mut renderer, self.scene_name, (self.n, self.shadows), surface.format(), self.load.take())?;
            window.request_redraw();
            self.state = Some((window, gpu, surface, renderer, scene));
            Ok(())
        }

        /// One frame; true when the run is over.
        fn frame(&mut self) -> anyhow::Result<bool> {
            let Some((window, gpu, surface, renderer, scene)) = self.state.as_mut() else { return Ok(true) };
            animate(scene, self.frame);
            let start = Instant::now();
            let size = window.inner_size();
            let Some(frame) = surface.acquire(gpu, size.width, size.height)? else {
                window.request_redraw();
                return Ok(false);
            };
            let (w, h) = surface.size();
            renderer.resize(w, h)?;
            let view = frame.texture.create_view(&Default::default());
            let output = engine::FrameOutput { view: &view, format: surface.format(), ui: None };
            engine::run_frame(&mut scene.world, renderer, output)?;
            let cpu = start.elapsed().as_secs_f64() * 1e3;
            window.pre_present_notify();
            gpu.queue.present(frame);
            gpu.wait_idle()?;
            let wall = start.elapsed().as_secs_f64() * 1e3;
            if self.frame == 0 {
                (self.first_frame)();
            }
            let passes = renderer.gpu_timings()?;
            if self.frame >= WARM_UP_FRAMES {
                self.times.wall.push(wall);
                self.times.cpu.push(cpu);
                self.times.gpu.extend(passes);
            }
            self.frame += 1;
            window.request_redraw();
            Ok(self.frame >= WARM_UP_FRAMES + self.frames)
        }
    }

    impl ApplicationHandler for Bench<'_> {
        fn resumed(&mut self, event_loop: &ActiveEventLoop) {
            if self.state.is_none()
                && self.result.is_none()
                && let Err(e) = self.start(event_loop)
            {
                self.result = Some(Err(e));
                event_loop.exit();
            }
        }

        fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
            // Events still arrive after a failed start or the last frame (the window made before
            // the scene failed to build redraws): the first outcome stands, an error above all.
            if self.result.is_some() {
                return;
            }
            let done = match event {
                WindowEvent::RedrawRequested => self.frame(),
                WindowEvent::CloseRequested => Err(anyhow::anyhow!("the window was closed during the benchmark")),
                _ => Ok(false),
            };
            match done {
                Ok(false) => {}
                Ok(true) => {
                    self.result = Some(Ok(()));
                    event_loop.exit();
                }
                Err(e) => {
                    self.result = Some(Err(e));
                    event_loop.exit();
                }
            }
        }
    }

    let event_loop =
        EventLoop::new().map_err(|e| anyhow::anyhow!("cannot open a window (no display? drop --window): {e}"))?;
    let mut bench = Bench {
        scene_name,
        n,
        shadows,
        size: (width, height),
        frames,
        first_frame: &mut first_frame,
        load: start(scene_name),
        state: None,
        frame: 0,
        times: FrameTimes::default(),
        result: None,
    };
    event_loop.run_app(&mut bench)?;
    bench.result.unwrap_or_else(|| Err(anyhow::anyhow!("the event loop ended before the benchmark")))?;
    let (_, gpu, _, renderer, _) = bench.state.take().ok_or_else(|| anyhow::anyhow!("no window was made"))?;
    let samples = renderer.msaa_samples();
    Ok((bench.times, gpu, samples))
}
