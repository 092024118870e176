//! The viewer window: winit event loop, orbit camera input and the egui side panel, drawing
//! through the engine's frame ([`engine::render::graph::render_frame`]: instance gather -> PBR ->
//! tonemap with the background -> UI).

use std::collections::HashSet;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context as _;
use engine::settings_file::SettingsFile;
use engine::{
    EnvironmentSource, FigureSource, FigureStatus, Figures, FrameOutput, Gpu, OrbitCamera, PbrMaterial, Renderer,
    Selection, UiFrame, WindowSurface,
};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalPosition;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::window::{Window, WindowId};

mod environment;
mod panel;
mod reference;
mod settings;

use environment::EnvironmentLoad;
use panel::{AnimationEdit, Edits, LightsEdit, MaterialEdit, Panel, PanelView, VariantEdit};

use crate::lights::LightSpec;
use settings::{apply_saved, settings_path};

use crate::cli::SceneArgs;
use crate::scene::{self, SceneEntities};

/// Opens the viewer and runs until the window closes. `given` names the options set on the
/// command line: those win over the saved settings.
pub fn run(args: SceneArgs, given: HashSet<String>) -> anyhow::Result<()> {
    let event_loop = EventLoop::new().context("cannot open a window (no display? try `game render --out FILE.png`)")?;
    let mut app = App { args, given, viewer: None, error: None };
    event_loop.run_app(&mut app).context("event loop")?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

struct App {
    args: SceneArgs,
    given: HashSet<String>,
    viewer: Option<Viewer>,
    error: Option<anyhow::Error>,
}

struct Viewer {
    window: Arc<Window>,
    gpu: Gpu,
    /// The window's swapchain; `None` only while a lost device is being replaced.
    surface: Option<WindowSurface>,
    renderer: Renderer,
    world: hecs::World,
    entities: SceneEntities,
    orbit: OrbitCamera,
    panel: Panel,
    egui_ctx: egui::Context,
    egui_state: egui_winit::State,
    drag: Option<Drag>,
    cursor: Option<PhysicalPosition<f64>>,
    last_frame: Instant,
    /// Exponentially smoothed frame time in milliseconds.
    frame_ms: f32,
    /// egui texture changes not yet given to the GPU (frames can be skipped while minimised).
    pending_textures: egui::TexturesDelta,
    /// The outcome of the last model or environment load, shown in the panel.
    status: Option<String>,
    /// A warning kept in the panel until dismissed (a settings file that could not be used).
    notice: Option<String>,
    environment: Option<EnvironmentLoad>,
    /// The figure list, the figure on show and the uploaded ones (the engine's swap system).
    figures: Figures,
    /// The figure the panel (or a dropped file) asks for; the figure system follows it.
    selection: Selection,
    /// The primitive picked by a click, whose material the panel edits, with the file's values.
    picked: Option<(hecs::Entity, PbrMaterial)>,
    /// The shown figure's material variant (`KHR_materials_variants`; `None`: its own materials).
    variant: Option<usize>,
    /// The pixel probe under the cursor and what it hit, once the cursor has rested on the
    /// view; `probe_at` is where and since when it rests, until probed.
    probe: Option<(engine::Probe, Option<String>)>,
    /// The side panel's rectangle in points (last frame's): the view is what lies outside it.
    panel_rect: egui::Rect,
    probe_at: Option<(PhysicalPosition<f64>, Instant)>,
    /// The figure streaming in since when, and the longest frame meanwhile (ms).
    streaming: Option<(usize, Instant, f32)>,
    /// What lights the scene now.
    environment_name: String,
    /// The environment as the command line writes it (saved with the settings).
    environment_source: EnvironmentSource,
    /// The settings file (`PBR_LAB_SETTINGS`, else the user's config folder) and what it held:
    /// saved back, with the session's values, when the viewer closes.
    settings_path: Option<PathBuf>,
    saved: SettingsFile,
    cache_dir: Option<std::path::PathBuf>,
    /// The CPU reference of the view, when the panel shows it.
    reference: reference::ReferenceView,
}

/// What a mouse drag in the view does.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Drag {
    /// Left: rotate, right: pan; `moved` once the cursor has moved (a click that did not move
    /// picks what is under it).
    Orbit { button: MouseButton, moved: bool },
    /// Moves the A/B wipe's split.
    Split,
}

impl Drop for Viewer {
    fn drop(&mut self) {
        // The textures die with the renderer; nothing is left to apply them to.
        self.pending_textures.clear();
    }
}

impl Viewer {
    fn new(event_loop: &ActiveEventLoop, args: &SceneArgs, given: &HashSet<String>) -> anyhow::Result<Self> {
        // The model file decodes while the window, device and pipelines are made.
        let load = scene::start_model(args);
        let attributes = Window::default_attributes()
            .with_title("PBR material lab")
            .with_inner_size(winit::dpi::LogicalSize::new(1280.0, 800.0));
        let window = Arc::new(event_loop.create_window(attributes).context("cannot create the window")?);
        let (gpu, surface) = Gpu::for_window(window.clone(), event_loop.owned_display_handle())?;
        let size = window.inner_size();
        let surface = WindowSurface::new(&gpu, surface, window.clone(), size.width, size.height)?;
        let (width, height) = surface.size();
        let mut renderer = Renderer::new(&gpu, width, height)?;
        let (world, figures, entities, orbit) =
            scene::build(&mut renderer, args, scene::figure_list(args, true), load)?;
        let selection = Selection(figures.shown().map(|(i, _)| i).unwrap_or(0));
        // scene::build drew the figure with --variant (an error there if it has none of that name).
        let variant = args.variant.as_ref().and_then(|name| figures.variants().iter().position(|v| v == name));
        let (light_azimuth, light_elevation) = scene::light_angles(args.light_dir);
        let mut panel = Panel {
            light_azimuth,
            light_elevation,
            light_color: args.light_color.to_array(),
            light_intensity: args.light_intensity,
            light_shadows: true,
            floor: args.floor,
            base_color: args.base_color.to_array(),
            metallic: args.metallic,
            roughness: args.roughness,
            editable_material: false,
            applied_sphere: None,
            save_image: None,
            msaa: renderer.msaa_samples(),
            simulate_device_loss: false,
            reference: false,
            reference_transport: engine::reference::Transport::default(),
        };
        let (egui_ctx, egui_state) = new_egui(&window, &gpu);
        log::info!("viewer on {}", gpu.describe());
        let settings_path = settings_path();
        let (saved, mut warning) =
            settings_path.as_deref().map(engine::settings_file::load_or_default).unwrap_or_default();
        let mut environment_source = args.env.clone();
        let applied = apply_saved(&saved, given, &mut renderer, &mut panel, &mut environment_source);
        if let (Err(e), Some(path)) = (applied, settings_path.as_deref()) {
            warning = Some(engine::settings_file::set_aside(path, &e));
        }
        if let Some(w) = &warning {
            log::warn!("{w}");
        }
        let notice = warning;
        Ok(Self {
            window,
            gpu,
            surface: Some(surface),
            renderer,
            world,
            entities,
            orbit,
            panel,
            egui_ctx,
            egui_state,
            drag: None,
            cursor: None,
            last_frame: Instant::now(),
            frame_ms: 0.0,
            pending_textures: egui::TexturesDelta::default(),
            status: None,
            notice,
            environment: None,
            figures,
            selection,
            picked: None,
            variant,
            probe: None,
            probe_at: None,
            panel_rect: egui::Rect::NOTHING,
            streaming: None,
            environment_name: "none".into(),
            environment_source: environment_source.clone(),
            settings_path,
            saved,
            cache_dir: args.cache_dir(),
            reference: reference::ReferenceView::default(),
        }
        .loading_environment(environment_source))
    }

    /// Shows `error` in the panel and logs it (once while it repeats, as a frame's error may).
    fn report(&mut self, error: &anyhow::Error) {
        let line = format!("error: {error:#}");
        if self.status.as_deref() != Some(line.as_str()) {
            log::error!("{error:#}");
            self.status = Some(line);
        }
    }

    /// After the device was lost: a new device and surface, the renderer restored onto it from
    /// its CPU copies (models, textures, environment, settings), and the UI's textures sent
    /// again. A bake that was running starts over on the new device.
    fn recover_device(&mut self, event_loop: &ActiveEventLoop, cause: &str) -> anyhow::Result<()> {
        log::error!("{cause}; recreating the device");
        let Some(surface) = self.surface.take() else { anyhow::bail!("no window surface to recover") };
        let size = self.window.inner_size();
        let (gpu, surface) = engine::recover_window(
            self.window.clone(),
            event_loop.owned_display_handle(),
            surface,
            &mut self.renderer,
            size.width,
            size.height,
        )?;
        self.gpu = gpu;
        self.surface = Some(surface);
        (self.egui_ctx, self.egui_state) = new_egui(&self.window, &self.gpu);
        self.pending_textures.clear();
        if let Some(load) = self.environment.take() {
            self.load_environment(load.source().clone());
        }
        self.status = Some(format!("warning: {cause}; a new device was made and the scene restored"));
        Ok(())
    }

    /// Follows the window's size; a zero size (minimised) draws nothing until it is restored.
    fn resize(&mut self, width: u32, height: u32) -> anyhow::Result<()> {
        let Some(surface) = self.surface.as_mut() else { return Ok(()) };
        surface.resize(&self.gpu, width, height)?;
        if surface.is_visible() {
            let (w, h) = surface.size();
            self.renderer.resize(w, h)?;
        }
        Ok(())
    }

    /// A dropped panorama (.hdr, .exr) replaces the environment; anything else is taken for a model.
    fn dropped(&mut self, path: &std::path::Path) {
        let ext = path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).unwrap_or_default();
        if ext == "hdr" || ext == "exr" {
            self.load_environment(EnvironmentSource::Panorama(path.to_path_buf()));
        } else {
            self.load_dropped(path);
        }
    }

    /// A glTF file dropped on the window joins the figure list and is selected; it streams in
    /// over frames while the figure on show stays ([`Self::update_figures`]).
    fn load_dropped(&mut self, path: &std::path::Path) {
        self.selection = Selection(self.figures.add(FigureSource::File(path.to_path_buf())));
    }

    /// Runs the figure system for the selection: swaps to a figure already uploaded, streams in
    /// one that is not (one image per frame), and reports how it went. A figure that fails to
    /// load leaves the one on show, with the error in the panel.
    fn update_figures(&mut self) {
        let name = |figures: &Figures, index: usize| figures.list()[index].name();
        match self.figures.update(&mut self.world, &mut self.renderer, self.selection) {
            Ok(FigureStatus::Shown { index, swapped }) => {
                if swapped {
                    // A figure is spawned with its own materials.
                    self.picked = None;
                    self.variant = None;
                }
                if let Some((_, started, longest)) = self.streaming.take().filter(|(i, _, _)| *i == index) {
                    let line = format!(
                        "loaded {} in {:.2} s (longest frame while it streamed in: {longest:.0} ms)",
                        name(&self.figures, index),
                        started.elapsed().as_secs_f32()
                    );
                    log::info!("{line}");
                    self.status = Some(line);
                } else if swapped {
                    self.status = Some(format!("showing {}", name(&self.figures, index)));
                }
            }
            Ok(FigureStatus::Loading { index, uploaded, total }) => {
                if self.streaming.is_none_or(|(i, _, _)| i != index) {
                    self.streaming = Some((index, Instant::now(), 0.0));
                }
                let total = total.map(|t| format!("{uploaded}/{t} images")).unwrap_or_else(|| "reading".into());
                self.status = Some(format!("loading {}: {total}", name(&self.figures, index)));
            }
            Ok(FigureStatus::Failed { .. }) => {}
            Err(e) => {
                self.streaming = None;
                self.report(&e.into());
                // Back to the figure on show, so the list says what the view shows.
                if let Some((shown, _)) = self.figures.shown() {
                    self.selection = Selection(shown);
                }
            }
        }
    }

    /// The panel's edits of the added lights reach their entities; a light is removed or added.
    fn apply_lights(&mut self, edit: LightsEdit) {
        for (&entity, spec) in self.entities.lights.iter().zip(&edit.specs) {
            if let Ok(mut light) = self.world.get::<&mut engine::Light>(entity)
                && *light != spec.light
            {
                *light = spec.light;
            }
            if let Ok(mut t) = self.world.get::<&mut engine::Transform>(entity) {
                let placed = spec.transform();
                if *t != placed && LightSpec::from_entity(spec.light, &t) != *spec {
                    *t = placed;
                }
            }
        }
        if let Some(i) = edit.remove.filter(|&i| i < self.entities.lights.len()) {
            let _ = self.world.despawn(self.entities.lights.remove(i));
        }
        if let Some(kind) = edit.add
            && let Ok(spec) = LightSpec::new(kind)
        {
            self.entities.lights.push(scene::spawn_light(&mut self.world, &spec));
        }
    }

    /// True when the window position `at` (physical pixels) lies on the side panel or on an
    /// egui popup (a combo box's list). Judged from last frame's layout at the event's own
    /// position: egui's pointer state lags a frame behind the events.
    fn over_ui(&self, at: PhysicalPosition<f64>) -> bool {
        let ppp = self.egui_ctx.pixels_per_point() as f64;
        let at = egui::pos2((at.x / ppp) as f32, (at.y / ppp) as f32);
        self.panel_rect.contains(at)
            || self.egui_ctx.layer_id_at(at).is_some_and(|layer| layer.order != egui::Order::Background)
    }

    /// Picks the primitive under the window position `at` for the material editor (nothing
    /// under it clears the pick).
    fn pick(&mut self, at: PhysicalPosition<f64>) {
        let size = self.window.inner_size();
        let (origin, direction) = engine::pixel_ray(&self.world, size.width, size.height, at.x as f32, at.y as f32);
        self.picked = engine::pick(&self.world, &self.renderer, origin, direction).and_then(|hit| {
            let original = self.figures.original_material(hit.entity)?;
            Some((hit.entity, original))
        });
    }

    /// The picked entity's name for the editor: its own, or its parent node's (a glTF mesh's
    /// primitives are children of the node), with the figure's.
    fn picked_name(&self, entity: hecs::Entity) -> String {
        let name = |e: hecs::Entity| self.world.get::<&engine::Name>(e).ok().map(|n| n.0.clone());
        let parent = self.world.get::<&engine::Parent>(entity).ok().map(|p| p.0);
        let node = name(entity).or_else(|| parent.and_then(name)).unwrap_or_else(|| "unnamed primitive".into());
        let figure = self.figures.shown().map(|(i, _)| self.figures.list()[i].name()).unwrap_or_default();
        format!("{node} ({figure})")
    }

    /// True when the figure on show is the built-in sphere, whose material the panel edits.
    fn sphere_shown(&self) -> bool {
        self.figures.shown().is_some_and(|(i, _)| self.figures.list()[i] == FigureSource::Sphere)
    }

    /// The labels of the figure on show (the grid's rows and columns) where they fall in the
    /// window, in egui points.
    fn screen_labels(&self, pixels_per_point: f32) -> Vec<(egui::Pos2, String)> {
        let size = self.window.inner_size();
        let (w, h) = (size.width.max(1) as f32, size.height.max(1) as f32);
        let camera = self.world.get::<&engine::Camera>(self.entities.camera).map(|c| *c).unwrap_or_default();
        let view_proj = camera.projection(w / h) * self.orbit.transform().matrix().inverse();
        self.figures
            .labels(&self.world)
            .into_iter()
            .filter_map(|(at, text)| {
                let clip = view_proj * at.extend(1.0);
                (clip.w > 1e-6).then(|| {
                    let ndc = clip.truncate() / clip.w;
                    let x = (ndc.x + 1.0) * 0.5 * w / pixels_per_point;
                    let y = (1.0 - ndc.y) * 0.5 * h / pixels_per_point;
                    (egui::pos2(x, y), text)
                })
            })
            .collect()
    }

    /// A press in the view starts a drag: the wipe's split when the press is on it, else the
    /// camera; a left click that did not move picks the primitive under the cursor.
    fn mouse_button(&mut self, state: ElementState, button: MouseButton, in_view: bool) {
        let released = std::mem::take(&mut self.drag);
        if state == ElementState::Released {
            if let (Some(Drag::Orbit { button: MouseButton::Left, moved: false }), Some(at)) = (released, self.cursor) {
                self.pick(at);
            }
            return;
        }
        if !in_view {
            return;
        }
        let width = self.window.inner_size().width as f64;
        let on_split = match (self.renderer.settings.wipe, self.cursor) {
            (Some(wipe), Some(at)) => button == MouseButton::Left && (at.x - wipe.split as f64 * width).abs() < 6.0,
            _ => false,
        };
        self.drag = Some(if on_split { Drag::Split } else { Drag::Orbit { button, moved: false } });
    }

    fn mouse_moved(&mut self, position: PhysicalPosition<f64>) {
        if let (Some(drag), Some(last)) = (self.drag.as_mut(), self.cursor) {
            let (dx, dy) = ((position.x - last.x) as f32, (position.y - last.y) as f32);
            let size = self.window.inner_size();
            let height = size.height.max(1) as f32;
            match drag {
                Drag::Split => {
                    if let Some(wipe) = self.renderer.settings.wipe.as_mut() {
                        wipe.split = (position.x as f32 / size.width.max(1) as f32).clamp(0.0, 1.0);
                    }
                }
                Drag::Orbit { button, moved } => {
                    *moved |= dx != 0.0 || dy != 0.0;
                    match button {
                        MouseButton::Left => self.orbit.rotate(-dx * 0.3, -dy * 0.3),
                        MouseButton::Right => self.orbit.pan(-dx / height, dy / height),
                        _ => {}
                    }
                }
            }
        }
        self.cursor = Some(position);
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<()> {
        if self.surface.is_none() {
            // A recovery that failed: try again, at most once a second.
            if self.last_frame.elapsed().as_secs_f32() < 1.0 {
                return Ok(());
            }
            self.last_frame = Instant::now();
            let cause = engine::EngineError::DeviceLost("a new device could not be made".into());
            return self.recover_device(event_loop, &cause.to_string());
        }
        let result = self.draw();
        if let Err(e) = &result
            && let Some(lost @ engine::EngineError::DeviceLost(_)) = e.downcast_ref::<engine::EngineError>()
        {
            return self.recover_device(event_loop, &lost.to_string());
        }
        result
    }

    /// Draws one frame and presents it (nothing while minimised).
    fn draw(&mut self) -> anyhow::Result<()> {
        if std::mem::take(&mut self.panel.simulate_device_loss) {
            log::warn!("simulating a device loss (diagnostics button)");
            self.gpu.device.destroy();
        }
        let now = Instant::now();
        let dt = now.duration_since(self.last_frame).as_secs_f32() * 1000.0;
        self.last_frame = now;
        self.frame_ms = if self.frame_ms == 0.0 { dt } else { self.frame_ms * 0.9 + dt * 0.1 };

        self.poll_environment();
        self.update_figures();
        if let Some((_, _, longest)) = &mut self.streaming {
            *longest = longest.max(dt);
        }
        self.panel.editable_material = self.sphere_shown();
        let raw_input = self.egui_state.take_egui_input(&self.window);
        let labels = self.screen_labels(self.egui_ctx.pixels_per_point());
        let loading = self.environment.as_ref().map(|load| {
            let progress = match load {
                EnvironmentLoad::Reading { .. } => 0.0,
                EnvironmentLoad::Baking { job, .. } => job.progress(),
            };
            (load.source().describe(), progress)
        });
        let view = PanelView {
            gpu: &self.gpu,
            frame_ms: self.frame_ms,
            status: self.status.as_deref(),
            environment: (self.environment_name.as_str(), loading.as_ref().map(|(name, p)| (name.as_str(), *p))),
            figures: self.figures.list().iter().map(FigureSource::name).collect(),
            labels,
            probe: self.probe.as_ref(),
            reference: self.panel.reference.then(|| self.reference.status()),
        };
        let mut edit = self.picked.and_then(|(entity, original)| {
            let material = *self.world.get::<&PbrMaterial>(entity).ok()?;
            Some(MaterialEdit { name: self.picked_name(entity), material, original })
        });
        let (panel, renderer, notice) = (&mut self.panel, &mut self.renderer, &mut self.notice);
        let mut selection = self.selection.0;
        let specs = self
            .entities
            .lights
            .iter()
            .filter_map(|&e| {
                let light = *self.world.get::<&engine::Light>(e).ok()?;
                let transform = *self.world.get::<&engine::Transform>(e).ok()?;
                Some(LightSpec::from_entity(light, &transform))
            })
            .collect();
        let mut lights = LightsEdit { specs, remove: None, add: None };
        let player_entity = self.figures.shown().map(|(_, s)| s.root);
        let mut animation = player_entity
            .and_then(|root| self.world.get::<&engine::AnimationPlayer>(root).ok().map(|p| AnimationEdit::of(&p)));
        let names = self.figures.variants();
        let mut variant = (!names.is_empty()).then(|| VariantEdit { names: names.to_vec(), selected: self.variant });
        let mut panel_rect = self.panel_rect;
        let reference = &self.reference;
        let split = renderer.settings.wipe.map(|w| w.split).filter(|_| panel.reference);
        let output = self.egui_ctx.run_ui(raw_input, |ui| {
            if let Some(split) = split {
                reference.paint(ui.ctx(), split);
            }
            let edits = Edits {
                panel,
                renderer,
                notice,
                selection: &mut selection,
                material: edit.as_mut(),
                lights: &mut lights,
                animation: animation.as_mut(),
                variant: variant.as_mut(),
            };
            panel_rect = Self::ui(ui, edits, &view);
        });
        self.panel_rect = panel_rect;
        self.apply_lights(lights);
        // The panel's clip, clock and speed reach the player; then its clock moves by the frame.
        if let (Some(animation), Some(root)) = (&animation, player_entity)
            && let Ok(mut player) = self.world.get::<&mut engine::AnimationPlayer>(root)
        {
            animation.apply(&mut player);
        }
        engine::advance_animations(&mut self.world, dt / 1000.0);
        if let Some(edit) = variant.filter(|v| v.selected != self.variant) {
            self.figures.select_variant(&mut self.world, edit.selected);
            self.variant = edit.selected;
            self.picked = None;
        }
        self.selection = Selection(selection);
        // An edit reaches the world; the material system uploads just that material.
        if let (Some(edit), Some((entity, _))) = (edit, self.picked)
            && let Ok(mut material) = self.world.get::<&mut PbrMaterial>(entity)
            && *material != edit.material
        {
            *material = edit.material;
        }
        self.egui_state.handle_platform_output(&self.window, output.platform_output);
        let primitives = self.egui_ctx.tessellate(output.shapes, output.pixels_per_point);
        self.pending_textures.append(output.textures_delta);
        self.apply_panel();
        self.update_reference()?;

        let Some(surface) = self.surface.as_mut() else { return Ok(()) };
        let size = self.window.inner_size();
        let Some(frame) = surface.acquire(&self.gpu, size.width, size.height)? else {
            return Ok(());
        };
        let (w, h) = surface.size();
        let format = surface.format();
        // Follows a size change the surface found (a no-op when the size is the same).
        self.renderer.resize(w, h)?;
        let view = frame.texture.create_view(&Default::default());
        let ui = UiFrame {
            primitives: &primitives,
            textures_delta: &self.pending_textures,
            screen: engine::egui_wgpu::ScreenDescriptor {
                size_in_pixels: [w, h],
                pixels_per_point: output.pixels_per_point,
            },
        };
        engine::run_frame(&mut self.world, &mut self.renderer, FrameOutput { view: &view, format, ui: Some(ui) })?;
        self.pending_textures.clear();
        self.window.pre_present_notify();
        self.gpu.queue.present(frame);
        self.probe_if_rested();
        if let Some(png) = self.panel.save_image.take() {
            let line = match self.save_image(png) {
                Ok(path) => format!("saved {}", path.display()),
                Err(e) => format!("error: {e:#}"),
            };
            self.status = Some(line);
        }
        Ok(())
    }

    /// Probes the pixel under the cursor once it has rested there for 200 ms (a probe renders
    /// the pixel in every mode: tens of tiny frames, too many for every mouse move).
    fn probe_if_rested(&mut self) {
        let Some((at, since)) = self.probe_at else { return };
        if since.elapsed().as_millis() < 200 {
            return;
        }
        self.probe_at = None;
        let (x, y) = (at.x.max(0.0) as u32, at.y.max(0.0) as u32);
        let size = self.window.inner_size();
        let (origin, direction) = engine::pixel_ray(&self.world, size.width, size.height, x as f32, y as f32);
        let hit = engine::pick(&self.world, &self.renderer, origin, direction);
        let what = hit.map(|h| self.picked_name(h.entity));
        match engine::probe_pixel(&mut self.world, &mut self.renderer, x, y) {
            Ok(probe) => self.probe = Some((probe, what)),
            Err(e) => self.report(&e.into()),
        }
    }

    /// Renders the view again offscreen (without the panel) and saves it in the current folder
    /// as `pbr-lab-<seconds since 1970>.png` (tone-mapped) or `.exr` (linear).
    fn save_image(&mut self, png: bool) -> anyhow::Result<PathBuf> {
        let image = engine::render_image(&mut self.world, &mut self.renderer)?;
        let stamp =
            std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
        let path = PathBuf::from(format!("pbr-lab-{stamp}.{}", if png { "png" } else { "exr" }));
        image.save(&path)?;
        log::info!("saved {}", path.display());
        Ok(path)
    }
}

impl App {
    fn fail(&mut self, event_loop: &ActiveEventLoop, error: anyhow::Error) {
        self.error = Some(error);
        event_loop.exit();
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.viewer.is_some() {
            return;
        }
        match Viewer::new(event_loop, &self.args, &self.given) {
            Ok(viewer) => {
                viewer.window.request_redraw();
                self.viewer = Some(viewer);
            }
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(viewer) = self.viewer.as_mut() else {
            return;
        };
        let response = viewer.egui_state.on_window_event(&viewer.window, &event);
        // egui's own answer lags a frame behind the event; the panel's rectangle does not.
        let ui_has_pointer =
            viewer.egui_ctx.egui_is_using_pointer() || viewer.cursor.is_some_and(|at| viewer.over_ui(at));
        let result = match event {
            WindowEvent::CloseRequested => {
                viewer.save_settings();
                event_loop.exit();
                Ok(())
            }
            WindowEvent::Resized(size) => viewer.resize(size.width, size.height),
            WindowEvent::MouseInput { state, button, .. } => {
                viewer.mouse_button(state, button, !response.consumed && !ui_has_pointer);
                Ok(())
            }
            WindowEvent::CursorMoved { position, .. } => {
                viewer.mouse_moved(position);
                let in_view = !viewer.over_ui(position) && !viewer.egui_ctx.egui_is_using_pointer();
                viewer.probe_at = (in_view && viewer.drag.is_none()).then(|| (position, Instant::now()));
                Ok(())
            }
            WindowEvent::MouseWheel { delta, .. } if !response.consumed && !ui_has_pointer => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                viewer.orbit.zoom(0.9f32.powf(lines));
                Ok(())
            }
            WindowEvent::DroppedFile(path) => {
                viewer.dropped(&path);
                Ok(())
            }
            WindowEvent::RedrawRequested => {
                let r = viewer.redraw(event_loop);
                viewer.window.request_redraw();
                r
            }
            _ => Ok(()),
        };
        // Nothing a frame or an event meets ends the session: the error is shown in the panel
        // (a lost device has already been replaced) and the next frame tries again.
        if let Err(e) = result {
            viewer.report(&e);
        }
    }
}

/// A new egui context and winit state for `window` (at start, and after a device loss, so that
/// the fonts and other UI textures are sent to the new device).
fn new_egui(window: &Window, gpu: &Gpu) -> (egui::Context, egui_winit::State) {
    let ctx = egui::Context::default();
    let state = egui_winit::State::new(
        ctx.clone(),
        egui::ViewportId::ROOT,
        window,
        Some(window.scale_factor() as f32),
        None,
        Some(gpu.max_texture_size() as usize),
    );
    (ctx, state)
}
