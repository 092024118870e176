//! The smallest app embedding the engine (`cargo run -p engine --example embed`): its own winit loop.

use std::sync::Arc;

use engine::{Camera, FrameOutput, Gpu, Light, Mesh, OrbitCamera, PbrMaterial, Renderer, Transform, WindowSurface};
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::window::{Window, WindowId};

struct App {
    state: Option<(Arc<Window>, Gpu, WindowSurface, Renderer, hecs::World)>,
}

impl App {
    fn start(event_loop: &ActiveEventLoop) -> anyhow::Result<(Arc<Window>, Gpu, WindowSurface, Renderer, hecs::World)> {
        let window = Arc::new(event_loop.create_window(Window::default_attributes().with_title("embed"))?);
        let (gpu, surface) = Gpu::for_window(window.clone(), event_loop.owned_display_handle())?;
        let size = window.inner_size();
        let surface = WindowSurface::new(&gpu, surface, window.clone(), size.width, size.height)?;
        let mut renderer = Renderer::new(&gpu, surface.size().0, surface.size().1)?;
        let mut world = hecs::World::new();
        let sphere = renderer.add_mesh(&engine::uv_sphere(1.0, 64, 32))?;
        world.spawn((Mesh(sphere), PbrMaterial::with_factors([0.9, 0.5, 0.1], 0.0, 0.4), Transform::IDENTITY));
        world.spawn((Light::directional([1.0; 3], 3.0), Transform::looking_along(glam::Vec3::new(-1.0, -1.0, -1.0))));
        world.spawn((Camera::default(), OrbitCamera::default().transform()));
        Ok((window, gpu, surface, renderer, world))
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        match Self::start(event_loop) {
            Ok(state) => self.state = Some(state),
            Err(e) => {
                eprintln!("error: {e:#}");
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let Some((window, gpu, surface, renderer, world)) = self.state.as_mut() else { return };
        let result: anyhow::Result<()> = (|| {
            match event {
                WindowEvent::CloseRequested => event_loop.exit(),
                WindowEvent::Resized(size) => {
                    surface.resize(gpu, size.width, size.height)?;
                    if surface.is_visible() {
                        renderer.resize(surface.size().0, surface.size().1)?;
                    }
                }
                WindowEvent::RedrawRequested => {
                    let size = window.inner_size();
                    if let Some(frame) = surface.acquire(gpu, size.width, size.height)? {
                        renderer.resize(surface.size().0, surface.size().1)?;
                        let view = frame.texture.create_view(&Default::default());
                        engine::run_frame(
                            world,
                            renderer,
                            FrameOutput { view: &view, format: surface.format(), ui: None },
                        )?;
                        gpu.queue.present(frame);
                    }
                    window.request_redraw();
                }
                _ => {}
            }
            Ok(())
        })();
        if let Err(e) = result {
            eprintln!("error: {e:#}");
            event_loop.exit();
        }
    }
}

fn main() -> anyhow::Result<()> {
    let event_loop = EventLoop::new()?;
    event_loop.run_app(&mut App { state: None })?;
    Ok(())
}
