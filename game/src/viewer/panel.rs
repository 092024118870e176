//! The side panel: the values it edits ([`Panel`]), drawn with egui and applied to the world and
//! the renderer each frame.

use engine::{Gpu, Light, ModeGroup, PbrMaterial, Renderer, ShadingMode, Tonemap, Transform, Visibility};

use super::Viewer;
use crate::scene;

/// Values the side panel edits, applied to the world and renderer each frame.
#[derive(Clone, Copy)]
pub(super) struct Panel {
    pub(super) light_azimuth: f32,
    pub(super) light_elevation: f32,
    pub(super) light_color: [f32; 3],
    pub(super) light_intensity: f32,
    pub(super) base_color: [f32; 3],
    pub(super) metallic: f32,
    pub(super) roughness: f32,
    /// True when the figure is the built-in sphere (a material the panel owns).
    pub(super) editable_material: bool,
    /// Set by the diagnostics button: the device is destroyed before the next frame, which then
    /// takes the same path as a real device loss.
    pub(super) simulate_device_loss: bool,
}

/// What the panel shows but does not edit.
pub(super) struct PanelView<'a> {
    pub(super) gpu: &'a Gpu,
    pub(super) frame_ms: f32,
    pub(super) status: Option<&'a str>,
    /// What lights the scene, and an environment being baked with its progress.
    pub(super) environment: (&'a str, Option<(&'a str, f32)>),
    /// The figure list's names.
    pub(super) figures: Vec<String>,
    /// Labels over the view (the grid's), in egui points.
    pub(super) labels: Vec<(egui::Pos2, String)>,
}

impl Viewer {
    /// Copies the panel's values into the world and the renderer's settings.
    pub(super) fn apply_panel(&mut self) {
        let p = &self.panel;
        if let Ok(mut light) = self.world.get::<&mut Light>(self.entities.light) {
            light.color = p.light_color;
            light.intensity = p.light_intensity;
        }
        if let Ok(mut t) = self.world.get::<&mut Transform>(self.entities.light) {
            *t = Transform::looking_along(scene::light_direction(p.light_azimuth, p.light_elevation));
        }
        // The built-in sphere's material is the panel's (kept for the next time it is built).
        if self.sphere_shown() {
            let new = PbrMaterial::with_factors(p.base_color, p.metallic, p.roughness);
            self.figures.sphere_material = new;
            let drawn = self.figures.shown().map(|(_, s)| s.entities.clone()).unwrap_or_default();
            for entity in drawn {
                if let Ok(mut m) = self.world.get::<&mut PbrMaterial>(entity)
                    && *m != new
                {
                    *m = new;
                }
            }
        }
        if let Ok(mut t) = self.world.get::<&mut Transform>(self.entities.camera) {
            *t = self.orbit.transform();
        }
    }

    /// Draws the side panel (and the figure's labels over the view); what it edits lands in
    /// `panel`, the renderer's settings, `notice` (dismissed) and `selection` (a figure index).
    pub(super) fn ui(
        ui: &mut egui::Ui,
        panel: &mut Panel,
        renderer: &mut Renderer,
        notice: &mut Option<String>,
        selection: &mut usize,
        view: &PanelView<'_>,
    ) {
        let PanelView { gpu, frame_ms, status, environment, .. } = *view;
        let painter =
            ui.ctx().layer_painter(egui::LayerId::new(egui::Order::Background, egui::Id::unique("figure_labels")));
        for (at, text) in &view.labels {
            painter.text(
                *at,
                egui::Align2::CENTER_CENTER,
                text,
                egui::FontId::proportional(12.0),
                egui::Color32::WHITE,
            );
        }
        egui::Panel::left("lab_panel").resizable(false).default_size(260.0).show(ui, |ui| {
            ui.heading("PBR material lab");
            ui.label(format!("frame: {frame_ms:.1} ms ({:.0} fps)", 1000.0 / frame_ms.max(0.01)));
            ui.label(format!("adapter: {}", gpu.info.name));
            ui.label(format!("backend: {}", gpu.info.backend));
            let (w, h) = renderer.size();
            ui.label(format!("{w}x{h}, MSAA {}x", renderer.msaa_samples()));
            ui.separator();

            ui.strong("Figure");
            let current = view.figures.get(*selection).map(String::as_str).unwrap_or("none");
            egui::ComboBox::from_label("figure").selected_text(current).show_ui(ui, |ui| {
                for (i, name) in view.figures.iter().enumerate() {
                    ui.selectable_value(selection, i, name);
                }
            });
            ui.separator();

            let settings = &mut renderer.settings;
            ui.strong("Shown");
            egui::ComboBox::from_label("mode").selected_text(settings.mode.name()).height(600.0).show_ui(ui, |ui| {
                for (group, title) in
                    [(ModeGroup::Light, "light"), (ModeGroup::Term, "terms"), (ModeGroup::Input, "material inputs")]
                {
                    ui.label(egui::RichText::new(title).weak());
                    for mode in ShadingMode::ALL.into_iter().filter(|m| m.group() == group) {
                        ui.selectable_value(&mut settings.mode, mode, mode.name()).on_hover_text(mode.description());
                    }
                }
            });
            ui.label(egui::RichText::new(settings.mode.description()).small());
            ui.separator();

            ui.strong("Tone mapping");
            egui::ComboBox::from_label("operator").selected_text(settings.tonemap.name()).show_ui(ui, |ui| {
                for t in Tonemap::ALL {
                    ui.selectable_value(&mut settings.tonemap, t, t.name()).on_hover_text(t.description());
                }
            });
            ui.add(slider(&mut settings.exposure_ev, -8.0..=8.0).text("exposure (EV)"));
            ui.separator();

            ui.strong("Environment");
            ui.label(format!("lit by: {}", environment.0));
            if let Some((name, progress)) = environment.1 {
                ui.add(egui::ProgressBar::new(progress).text(format!("baking {name}")));
            }
            let look = &mut settings.environment;
            ui.add(slider(&mut look.intensity, 0.0..=4.0).text("intensity"));
            ui.add(slider(&mut look.rotation_deg, -180.0..=180.0).text("rotation (deg)"));
            ui.add(slider(&mut look.skybox_blur, 0.0..=1.0).text("skybox blur"));
            ui.checkbox(&mut look.multiscatter, "multiple-scattering compensation");
            ui.separator();

            ui.strong("Directional light");
            ui.add(slider(&mut panel.light_azimuth, -180.0..=180.0).text("azimuth (deg)"));
            ui.add(slider(&mut panel.light_elevation, -89.0..=89.0).text("elevation (deg)"));
            ui.horizontal(|ui| {
                ui.color_edit_button_rgb(&mut panel.light_color);
                ui.label("colour");
            });
            ui.add(slider(&mut panel.light_intensity, 0.0..=20.0).text("intensity (lux)"));
            ui.separator();

            // The built-in sphere's material is editable; a loaded model keeps its own.
            if panel.editable_material {
                ui.strong("Material");
                ui.horizontal(|ui| {
                    ui.color_edit_button_rgb(&mut panel.base_color);
                    ui.label("base colour");
                });
                ui.add(slider(&mut panel.metallic, 0.0..=1.0).text("metallic"));
                ui.add(slider(&mut panel.roughness, 0.0..=1.0).text("roughness"));
            } else {
                ui.strong("BRDF");
            }
            egui::ComboBox::from_label("visibility").selected_text(settings.visibility.name()).show_ui(ui, |ui| {
                for v in Visibility::ALL {
                    ui.selectable_value(&mut settings.visibility, v, v.name()).on_hover_text(v.description());
                }
            });
            egui::ComboBox::from_label("diffuse").selected_text(settings.diffuse.name()).show_ui(ui, |ui| {
                for d in engine::Diffuse::ALL {
                    ui.selectable_value(&mut settings.diffuse, d, d.name()).on_hover_text(d.description());
                }
            });
            ui.separator();
            ui.collapsing("Diagnostics", |ui| {
                let stats = renderer.stats();
                ui.label(format!("meshes {}, textures {}, materials {}", stats.meshes, stats.textures, stats.materials));
                ui.label(format!("GPU bytes: {:.1} MiB", stats.buffer_bytes as f64 / 1048576.0));
                ui.label(format!("CPU copies: {:.1} MiB", stats.cpu_copy_bytes as f64 / 1048576.0));
                ui.label(format!("frames {}, device recoveries {}", stats.frames, stats.recoveries));
                if ui.button("simulate device loss").clicked() {
                    panel.simulate_device_loss = true;
                }
            });
            ui.separator();
            ui.small("left-drag: rotate, right-drag: pan, wheel: zoom; drop a .gltf/.glb to load it, or a .hdr/.exr to light with it");
            if let Some(text) = notice.clone() {
                ui.separator();
                ui.colored_label(egui::Color32::YELLOW, format!("warning: {text}"));
                if ui.small_button("dismiss").clicked() {
                    *notice = None;
                }
            }
            if let Some(status) = status {
                ui.separator();
                let color = if status.starts_with("error") {
                    egui::Color32::LIGHT_RED
                } else if status.starts_with("warning") {
                    egui::Color32::YELLOW
                } else {
                    egui::Color32::LIGHT_GREEN
                };
                ui.colored_label(color, status);
            }
        });
    }
}

/// A slider whose range guides dragging but never rewrites a value set on the command line.
fn slider(value: &mut f32, range: std::ops::RangeInclusive<f32>) -> egui::Slider<'_> {
    egui::Slider::new(value, range).clamping(egui::SliderClamping::Edits)
}
