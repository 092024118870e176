//! The viewer's reference view: the CPU reference of the current view, rendered on worker
//! threads (the window stays live), shown right of the A/B wipe's line over the raster frame,
//! with its FLIP against the raster frame. A change of the view (camera, settings, materials,
//! lights, figure or environment) cancels it and starts again.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use engine::compare::CompareImage;
use engine::reference::{Environment, Reference, ReferenceOptions};
use engine::{EnvironmentSource, PbrMaterial, RenderSettings};

/// Samples per pixel the view stops at.
const TARGET_SPP: u32 = 256;

/// What the worker publishes after each pass.
#[derive(Default)]
struct Latest {
    /// Display colours (RGBA8) of the estimate so far, and its samples per pixel.
    image: Option<(Vec<u8>, u32)>,
    /// Mean FLIP of the raster frame against the estimate.
    flip: Option<f32>,
    error: Option<String>,
}

struct Job {
    cancel: Arc<AtomicBool>,
    progress: Arc<AtomicU64>,
    latest: Arc<Mutex<Latest>>,
    handle: Option<JoinHandle<()>>,
    size: (u32, u32),
}

impl Drop for Job {
    fn drop(&mut self) {
        self.cancel.store(true, Ordering::Relaxed);
        if let Some(handle) = self.handle.take() {
            let _ = handle.join();
        }
    }
}

/// The reference view's state.
#[derive(Default)]
pub(super) struct ReferenceView {
    job: Option<Job>,
    /// What the running job was started for.
    key: Option<String>,
    environment: Option<(EnvironmentSource, Environment)>,
    texture: Option<egui::TextureHandle>,
    spp_shown: u32,
    flip: Option<f32>,
    error: Option<String>,
}

impl ReferenceView {
    /// Cancels the reference and forgets its image.
    pub(super) fn stop(&mut self) {
        self.job = None;
        self.key = None;
        self.texture = None;
        self.flip = None;
        self.spp_shown = 0;
    }

    /// One line for the panel: progress, samples per pixel, FLIP.
    pub(super) fn status(&self) -> String {
        if let Some(error) = &self.error {
            return format!("reference: {error}");
        }
        let Some(job) = &self.job else { return "reference: idle".into() };
        let rows = job.progress.load(Ordering::Relaxed);
        let done = (rows as f64 / (job.size.1.max(1) as f64 * TARGET_SPP as f64)).min(1.0);
        let flip = self.flip.map_or("FLIP …".into(), |f| format!("mean FLIP {f:.4}"));
        format!("reference {:.0}%: {} spp, {flip}", done * 100.0, self.spp_shown)
    }

    /// Starts a reference when `key` (a description of the view) differs from the running
    /// one's, and shows what the worker published since the last frame.
    pub(super) fn update(
        &mut self,
        ctx: &egui::Context,
        key: String,
        start: impl FnOnce(&Environment) -> anyhow::Result<(engine::reference::ReferenceScene, engine::RenderedImage)>,
        source: &EnvironmentSource,
        options: ReferenceOptions,
    ) {
        let key = format!("{key}|{options:?}");
        if self.key.as_deref() != Some(key.as_str()) {
            self.stop();
            self.error = None;
            self.key = Some(key);
            if let Err(e) = self.start(start, source, options) {
                self.error = Some(format!("{e:#}"));
            }
        }
        let Some(job) = &self.job else { return };
        let mut latest = job.latest.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(error) = latest.error.take() {
            self.error = Some(error);
        }
        if let Some(flip) = latest.flip {
            self.flip = Some(flip);
        }
        if let Some((pixels, spp)) = latest.image.take() {
            let (w, h) = job.size;
            let image = egui::ColorImage::from_rgba_unmultiplied([w as usize, h as usize], &pixels);
            match &mut self.texture {
                Some(texture) => texture.set(image, egui::TextureOptions::LINEAR),
                None => self.texture = Some(ctx.load_texture("reference", image, egui::TextureOptions::LINEAR)),
            }
            self.spp_shown = spp;
        }
        if self.spp_shown < TARGET_SPP {
            ctx.request_repaint();
        }
    }

    fn start(
        &mut self,
        start: impl FnOnce(&Environment) -> anyhow::Result<(engine::reference::ReferenceScene, engine::RenderedImage)>,
        source: &EnvironmentSource,
        options: ReferenceOptions,
    ) -> anyhow::Result<()> {
        if self.environment.as_ref().is_none_or(|(s, _)| s != source) {
            self.environment = Some((source.clone(), Environment::load(source)?));
        }
        let environment = &self.environment.as_ref().expect("loaded above").1;
        let (scene, raster) = start(environment)?;
        let settings: RenderSettings = *scene.settings();
        let size = (scene.width(), scene.height());
        let mut reference = Reference::new(Arc::new(scene), options, 0)?;
        let raster = CompareImage::from_rendered(&raster);
        let (cancel, progress, latest) =
            (Arc::new(AtomicBool::new(false)), Arc::new(AtomicU64::new(0)), Arc::new(Mutex::new(Latest::default())));
        let (c, p, l) = (cancel.clone(), progress.clone(), latest.clone());
        let handle = std::thread::Builder::new().name("reference".into()).spawn(move || {
            while reference.spp() < TARGET_SPP && reference.add_samples(1, &c, &p) {
                let rendered = reference.image().to_rendered(&settings);
                let spp = reference.spp();
                // FLIP at powers of two and at the end: it costs about a pass itself.
                let flip = (spp.is_power_of_two() || spp == TARGET_SPP)
                    .then(|| engine::compare::compare(&CompareImage::from_rendered(&rendered), &raster));
                let mut out = l.lock().unwrap_or_else(|e| e.into_inner());
                out.image = Some((rendered.ldr, spp));
                match flip {
                    Some(Ok(result)) => out.flip = Some(result.mean_flip),
                    Some(Err(e)) => out.error = Some(e.to_string()),
                    None => {}
                }
            }
        })?;
        self.job = Some(Job { cancel, progress, latest, handle: Some(handle), size });
        Ok(())
    }

    /// Paints the reference over the part of the view right of the wipe's `split` (a fraction
    /// of the width), under the panel and (painted before them) the figure's labels.
    pub(super) fn paint(&self, ctx: &egui::Context, split: f32) {
        let Some(texture) = &self.texture else { return };
        let screen = ctx.content_rect();
        let x = screen.left() + split.clamp(0.0, 1.0) * screen.width();
        let rect = egui::Rect::from_min_max(egui::pos2(x, screen.top()), screen.max);
        let uv = egui::Rect::from_min_max(egui::pos2(split.clamp(0.0, 1.0), 0.0), egui::pos2(1.0, 1.0));
        let painter = ctx.layer_painter(super::panel::view_layer());
        painter.image(texture.id(), rect, uv, egui::Color32::WHITE);
        // The wipe's line, which the image would otherwise cover.
        painter.vline(x, screen.y_range(), egui::Stroke::new(1.0, egui::Color32::WHITE));
    }
}

impl super::Viewer {
    /// Keeps the reference view in step with the view: started for a new view, cancelled when
    /// the panel turns it off (or while an environment loads).
    pub(super) fn update_reference(&mut self) -> anyhow::Result<()> {
        if !self.panel.reference || self.environment.is_some() {
            self.reference.stop();
            return Ok(());
        }
        let mut key = format!("{:?}|{:?}|{:?}", self.renderer.size(), self.selection.0, self.environment_source);
        let mut settings = self.renderer.settings;
        settings.wipe = None;
        key += &format!("{settings:?}");
        for (camera, transform) in self.world.query::<(&engine::Camera, &engine::Transform)>().iter() {
            key += &format!("{camera:?}{transform:?}");
        }
        for (mesh, material, transform) in
            self.world.query::<(&engine::Mesh, &PbrMaterial, &engine::Transform)>().iter()
        {
            key += &format!("{mesh:?}{material:?}{transform:?}");
        }
        for (light, transform) in self.world.query::<(&engine::Light, &engine::Transform)>().iter() {
            key += &format!("{light:?}{transform:?}");
        }
        let (world, renderer) = (&mut self.world, &mut self.renderer);
        let start = |environment: &engine::reference::Environment| {
            // The raster frame the reference is compared with: the same view without the wipe.
            let wipe = renderer.settings.wipe.take();
            let raster = engine::render_image(world, renderer);
            renderer.settings.wipe = wipe;
            let (w, h) = renderer.size();
            let scene = engine::systems::reference_scene(world, renderer, environment, w, h);
            Ok((scene, raster?))
        };
        let options = ReferenceOptions { transport: self.panel.reference_transport };
        self.reference.update(&self.egui_ctx, key, start, &self.environment_source, options);
        Ok(())
    }
}
