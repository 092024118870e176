//! Window faults on the software driver, under a virtual X display (Xvfb, started here when no
//! display is set): a minimised (0x0) window draws nothing and resumes on restore, an outdated
//! or lost surface is rebuilt, a storm of window sizes (1x1 and the device's largest side among
//! them) passes, and a lost device is replaced with the scene drawn as before.
//!
//! A plain `main` (`harness = false`): winit's event loop must run on the main thread. Without
//! Xvfb or a GPU adapter the test is skipped with a message, and fails when `CI` is set.

use std::process::{Child, Command, ExitCode};
use std::sync::Arc;
use std::time::{Duration, Instant};

use engine::{
    Camera, EngineError, FrameOutput, Gpu, Light, Mesh, OrbitCamera, PbrMaterial, Renderer, Transform, WindowSurface,
    uv_sphere,
};
use glam::Vec3;
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::platform::x11::EventLoopBuilderExtX11;
use winit::window::{Window, WindowId};

/// An Xvfb server this test started, stopped when dropped.
struct Xvfb(Child);

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// A display to open windows on: the one set, else a new Xvfb. `Err` says why there is none.
fn display() -> Result<Option<Xvfb>, String> {
    if std::env::var_os("DISPLAY").is_some() {
        return Ok(None);
    }
    for n in 0..20 {
        let number = 90 + (std::process::id() + n) % 400;
        let socket = format!("/tmp/.X11-unix/X{number}");
        if std::path::Path::new(&socket).exists() {
            continue;
        }
        let child = Command::new("Xvfb")
            .args([format!(":{number}").as_str(), "-screen", "0", "1280x1024x24", "-nolisten", "tcp"])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .map_err(|e| format!("no display and Xvfb cannot be started ({e}); install xvfb"))?;
        let server = Xvfb(child);
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(10) {
            if std::path::Path::new(&socket).exists() {
                // SAFETY: set before any thread that reads the environment is started.
                #[allow(unsafe_code, reason = "set_var, before the test's threads start")]
                unsafe {
                    std::env::set_var("DISPLAY", format!(":{number}"))
                };
                return Ok(Some(server));
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        return Err("Xvfb started but its socket did not appear within 10 s".into());
    }
    Err("no free X display number".into())
}

/// What the checks draw with.
struct Session {
    window: Arc<Window>,
    gpu: Gpu,
    surface: Option<WindowSurface>,
    renderer: Renderer,
    world: hecs::World,
}

impl Session {
    fn new(event_loop: &ActiveEventLoop) -> Result<Self, String> {
        let attributes =
            Window::default_attributes().with_title("window faults").with_inner_size(PhysicalSize::new(200, 150));
        let window = Arc::new(event_loop.create_window(attributes).map_err(|e| e.to_string())?);
        let (gpu, surface) =
            Gpu::for_window(window.clone(), event_loop.owned_display_handle()).map_err(|e| e.to_string())?;
        eprintln!("window tests on {}", gpu.describe());
        let size = window.inner_size();
        let surface =
            WindowSurface::new(&gpu, surface, window.clone(), size.width, size.height).map_err(|e| e.to_string())?;
        let (w, h) = surface.size();
        let mut renderer = Renderer::new(&gpu, w, h).map_err(|e| e.to_string())?;
        let mut world = hecs::World::new();
        let sphere = renderer.add_mesh(&uv_sphere(1.0, 32, 16)).map_err(|e| e.to_string())?;
        world.spawn((Mesh(sphere), PbrMaterial::with_factors([0.9, 0.4, 0.1], 0.0, 0.5), Transform::IDENTITY));
        world.spawn((Light::directional([1.0; 3], 3.0), Transform::looking_along(Vec3::new(-1.0, -1.0, -1.0))));
        world.spawn((Camera::default(), OrbitCamera::default().transform()));
        Ok(Self { window, gpu, surface: Some(surface), renderer, world })
    }

    fn surface(&mut self) -> &mut WindowSurface {
        self.surface.as_mut().expect("a surface outside recovery")
    }

    /// One frame at the window's current size, as the viewer draws it: true when presented.
    fn frame(&mut self) -> engine::Result<bool> {
        let size = self.window.inner_size();
        self.frame_at(size.width, size.height)
    }

    /// One frame for a window reported as `width` x `height` (0x0 while minimised).
    fn frame_at(&mut self, width: u32, height: u32) -> engine::Result<bool> {
        let gpu = self.gpu.clone();
        let surface = self.surface.as_mut().expect("a surface outside recovery");
        let Some(frame) = surface.acquire(&gpu, width, height)? else { return Ok(false) };
        let (w, h) = surface.size();
        let format = surface.format();
        self.renderer.resize(w, h)?;
        let view = frame.texture.create_view(&Default::default());
        engine::run_frame(&mut self.world, &mut self.renderer, FrameOutput { view: &view, format, ui: None })?;
        gpu.queue.present(frame);
        Ok(true)
    }

    /// Asks for a window size and waits (up to 2 s) until the X server reports it.
    fn resize_window(&mut self, width: u32, height: u32) -> Result<(), String> {
        let _ = self.window.request_inner_size(PhysicalSize::new(width, height));
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(2) {
            if self.window.inner_size() == PhysicalSize::new(width, height) {
                return Ok(());
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        Err(format!("the window did not become {width}x{height} (it is {:?})", self.window.inner_size()))
    }
}

type Check = fn(&mut Session, &ActiveEventLoop) -> Result<(), String>;

fn first_frames_present(s: &mut Session, _: &ActiveEventLoop) -> Result<(), String> {
    for i in 0..3 {
        if !s.frame().map_err(|e| e.to_string())? {
            return Err(format!("frame {i} of a visible window was not presented"));
        }
    }
    Ok(())
}

fn a_minimised_window_draws_nothing_and_resumes_on_restore(s: &mut Session, _: &ActiveEventLoop) -> Result<(), String> {
    let gpu = s.gpu.clone();
    // What winit reports for a minimised window, and what the viewer passes on.
    s.surface().resize(&gpu, 0, 0).map_err(|e| e.to_string())?;
    let frames_before = s.renderer.stats().frames;
    for _ in 0..10 {
        if s.frame_at(0, 0).map_err(|e| e.to_string())? {
            return Err("a frame was presented while the window was 0x0".into());
        }
    }
    if s.surface().is_visible() || s.renderer.stats().frames != frames_before {
        return Err("a 0x0 window still counts as visible, or frames were rendered".into());
    }
    let size = s.window.inner_size();
    if !s.frame_at(size.width, size.height).map_err(|e| e.to_string())? {
        return Err("no frame after the window was restored".into());
    }
    Ok(())
}

fn an_outdated_surface_is_reconfigured(s: &mut Session, _: &ActiveEventLoop) -> Result<(), String> {
    // For real: the window changes size and no resize reaches the surface before the next frame.
    s.resize_window(260, 170)?;
    if !s.frame().map_err(|e| e.to_string())? && !s.frame().map_err(|e| e.to_string())? {
        return Err("no frame after the window changed size".into());
    }
    if s.surface().size() != (260, 170) || s.renderer.size() != (260, 170) {
        return Err(format!(
            "surface {:?} and renderer {:?} did not follow 260x170",
            s.surface().size(),
            s.renderer.size()
        ));
    }
    // The status drivers return for it.
    let gpu = s.gpu.clone();
    if s.surface().handle(&gpu, wgpu::CurrentSurfaceTexture::Outdated).map_err(|e| e.to_string())?.is_some() {
        return Err("an outdated surface gave a frame".into());
    }
    if !s.frame().map_err(|e| e.to_string())? {
        return Err("no frame after the outdated surface was reconfigured".into());
    }
    Ok(())
}

fn a_lost_surface_is_made_anew(s: &mut Session, _: &ActiveEventLoop) -> Result<(), String> {
    let gpu = s.gpu.clone();
    if s.surface().handle(&gpu, wgpu::CurrentSurfaceTexture::Lost).map_err(|e| e.to_string())?.is_some() {
        return Err("a lost surface gave a frame".into());
    }
    if s.surface().recreated() != 1 {
        return Err("the lost surface was not made anew".into());
    }
    for i in 0..3 {
        if !s.frame().map_err(|e| e.to_string())? {
            return Err(format!("frame {i} on the new surface was not presented"));
        }
    }
    Ok(())
}

fn a_storm_of_window_sizes_passes(s: &mut Session, _: &ActiveEventLoop) -> Result<(), String> {
    let max = s.gpu.max_texture_size();
    let mut sizes = vec![(1, 1), (max, 1), (1, max), (1, 1), (2, 1)];
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    while sizes.len() < 200 {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        sizes.push((1 + (state % 640) as u32, 1 + ((state >> 20) % 480) as u32));
    }
    let mut presented = 0;
    for (w, h) in sizes {
        // No waiting: the frame sees whatever size the server has applied by then.
        let _ = s.window.request_inner_size(PhysicalSize::new(w, h));
        presented += s.frame().map_err(|e| format!("frame after asking for {w}x{h}: {e}"))? as u32;
    }
    s.resize_window(320, 200)?;
    let settled = s.frame().map_err(|e| e.to_string())? || s.frame().map_err(|e| e.to_string())?;
    if !settled || s.surface().size() != (320, 200) || s.renderer.size() != (320, 200) {
        return Err(format!("after the storm: surface {:?}, renderer {:?}", s.surface().size(), s.renderer.size()));
    }
    eprintln!("window: {presented} of 200 storm frames presented");
    Ok(())
}

fn a_lost_device_is_replaced_and_drawing_goes_on(s: &mut Session, event_loop: &ActiveEventLoop) -> Result<(), String> {
    let before = engine::render_image(&mut s.world, &mut s.renderer).map_err(|e| e.to_string())?;
    s.gpu.device.destroy();
    match s.frame() {
        Err(EngineError::DeviceLost(_)) => {}
        other => return Err(format!("a frame on a destroyed device gave {other:?}, not DeviceLost")),
    }
    let size = s.window.inner_size();
    let surface = s.surface.take().expect("a surface");
    let (gpu, surface) = engine::recover_window(
        s.window.clone(),
        event_loop.owned_display_handle(),
        surface,
        &mut s.renderer,
        size.width,
        size.height,
    )
    .map_err(|e| format!("recovery: {e}"))?;
    s.gpu = gpu;
    s.surface = Some(surface);
    for i in 0..3 {
        if !s.frame().map_err(|e| e.to_string())? {
            return Err(format!("frame {i} on the new device was not presented"));
        }
    }
    let after = engine::render_image(&mut s.world, &mut s.renderer).map_err(|e| e.to_string())?;
    if before.ldr != after.ldr {
        return Err("the scene renders differently on the new device".into());
    }
    Ok(())
}

const CHECKS: &[(&str, Check)] = &[
    ("first_frames_present", first_frames_present),
    (
        "a_minimised_window_draws_nothing_and_resumes_on_restore",
        a_minimised_window_draws_nothing_and_resumes_on_restore,
    ),
    ("an_outdated_surface_is_reconfigured", an_outdated_surface_is_reconfigured),
    ("a_lost_surface_is_made_anew", a_lost_surface_is_made_anew),
    ("a_storm_of_window_sizes_passes", a_storm_of_window_sizes_passes),
    ("a_lost_device_is_replaced_and_drawing_goes_on", a_lost_device_is_replaced_and_drawing_goes_on),
];

struct App {
    failures: Vec<String>,
    skipped: Option<String>,
    done: bool,
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.done {
            return;
        }
        self.done = true;
        match Session::new(event_loop) {
            Err(e) if e.contains("no GPU adapter") => self.skipped = Some(e),
            Err(e) => self.failures.push(format!("setting up the window: {e}")),
            Ok(mut session) => {
                for (name, check) in CHECKS {
                    let start = Instant::now();
                    match check(&mut session, event_loop) {
                        Ok(()) => eprintln!("window: {name} ... ok ({:.2} s)", start.elapsed().as_secs_f32()),
                        Err(e) => {
                            eprintln!("window: {name} ... FAILED: {e}");
                            self.failures.push(format!("{name}: {e}"));
                        }
                    }
                }
            }
        }
        event_loop.exit();
    }

    fn window_event(&mut self, _: &ActiveEventLoop, _: WindowId, _: WindowEvent) {}
}

fn skip_or_fail(reason: &str) -> ExitCode {
    if std::env::var_os("CI").is_some() {
        eprintln!("window tests: CI is set but {reason}");
        return ExitCode::FAILURE;
    }
    eprintln!("skipping the window tests: {reason}");
    ExitCode::SUCCESS
}

fn main() -> ExitCode {
    // `cargo test -- --list` and filters from other tests' runs: nothing to list or filter here.
    if std::env::args().any(|a| a == "--list") {
        return ExitCode::SUCCESS;
    }
    let _server = match display() {
        Ok(server) => server,
        Err(reason) => return skip_or_fail(&reason),
    };
    let event_loop = match EventLoop::builder().with_x11().build() {
        Ok(event_loop) => event_loop,
        Err(e) => return skip_or_fail(&format!("no event loop: {e}")),
    };
    let mut app = App { failures: Vec::new(), skipped: None, done: false };
    if let Err(e) = event_loop.run_app(&mut app) {
        app.failures.push(format!("event loop: {e}"));
    }
    if let Some(reason) = app.skipped {
        return skip_or_fail(&reason);
    }
    if app.failures.is_empty() {
        eprintln!("window tests: {} passed", CHECKS.len());
        ExitCode::SUCCESS
    } else {
        eprintln!("window tests: {} of {} failed:\n  {}", app.failures.len(), CHECKS.len(), app.failures.join("\n  "));
        ExitCode::FAILURE
    }
}
