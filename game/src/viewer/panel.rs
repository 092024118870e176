//! The side panel: the values it edits ([`Panel`]), drawn with egui and applied to the world and
//! the renderer each frame.

use engine::{
    AlphaMode, Gpu, Light, LightKind, ModeGroup, PbrMaterial, Renderer, ShadingMode, Tonemap, Transform, Visibility,
};

use super::Viewer;
use crate::lights::LightSpec;
use crate::scene;

/// The layer over the 3D view, under the panel: the reference image, then the figure's labels.
pub(super) fn view_layer() -> egui::LayerId {
    egui::LayerId::new(egui::Order::Background, egui::Id::unique("view_overlay"))
}

/// Values the side panel edits, applied to the world and renderer each frame.
#[derive(Clone, Copy)]
pub(super) struct Panel {
    pub(super) light_azimuth: f32,
    pub(super) light_elevation: f32,
    pub(super) light_color: [f32; 3],
    pub(super) light_intensity: f32,
    /// The sun casts shadows.
    pub(super) light_shadows: bool,
    /// A floor under the figure ([`engine::systems::spawn_floor`]).
    pub(super) floor: bool,
    pub(super) base_color: [f32; 3],
    pub(super) metallic: f32,
    pub(super) roughness: f32,
    /// True when the figure is the built-in sphere (a material the panel owns).
    pub(super) editable_material: bool,
    /// The sphere material last written to the world (written again only when the panel's
    /// values change, so an edit of the picked sphere stays).
    pub(super) applied_sphere: Option<PbrMaterial>,
    /// MSAA samples the panel asks for (1 or 4).
    pub(super) msaa: u32,
    /// Set by the buttons: the next frame is also rendered offscreen and saved (`Some(true)`:
    /// a tone-mapped PNG, `Some(false)`: a linear EXR).
    pub(super) save_image: Option<bool>,
    /// Set by the diagnostics button: the device is destroyed before the next frame, which then
    /// takes the same path as a real device loss.
    pub(super) simulate_device_loss: bool,
    /// The CPU reference of the view is shown right of the wipe's line.
    pub(super) reference: bool,
    /// The light the reference view follows.
    pub(super) reference_transport: engine::reference::Transport,
}

/// The picked primitive's material as the editor changes it.
pub(super) struct MaterialEdit {
    /// What was picked: its node's name (or its parent's) and the figure's.
    pub(super) name: String,
    pub(super) material: PbrMaterial,
    /// The file's values, for the reset button.
    pub(super) original: PbrMaterial,
}

/// What the panel edits: its own values, the renderer's settings, the notice (dismissed), the
/// figure selection, the picked material and the added lights.
pub(super) struct Edits<'a> {
    pub(super) panel: &'a mut Panel,
    pub(super) renderer: &'a mut Renderer,
    pub(super) notice: &'a mut Option<String>,
    pub(super) selection: &'a mut usize,
    pub(super) material: Option<&'a mut MaterialEdit>,
    pub(super) lights: &'a mut LightsEdit,
    pub(super) animation: Option<&'a mut AnimationEdit>,
    pub(super) variant: Option<&'a mut VariantEdit>,
}

/// The shown figure's material variants (`KHR_materials_variants`) and the one it is drawn with.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct VariantEdit {
    pub(super) names: Vec<String>,
    /// `None`: every primitive's own material.
    pub(super) selected: Option<usize>,
}

impl VariantEdit {
    fn ui(&mut self, ui: &mut egui::Ui) {
        let label =
            |v: Option<usize>| v.and_then(|i| self.names.get(i)).map_or("(the file's materials)", String::as_str);
        let current = label(self.selected).to_string();
        let mut selected = self.selected;
        egui::ComboBox::from_label("material variant").selected_text(current).show_ui(ui, |ui| {
            ui.selectable_value(&mut selected, None, label(None));
            for (i, name) in self.names.iter().enumerate() {
                ui.selectable_value(&mut selected, Some(i), name);
            }
        });
        self.selected = selected;
    }
}

/// The figure's animation player as the panel edits it: its clips, the one playing, its clock.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct AnimationEdit {
    pub(super) clips: Vec<String>,
    pub(super) clip: usize,
    pub(super) time: f32,
    pub(super) duration: f32,
    pub(super) speed: f32,
    pub(super) looping: bool,
    pub(super) playing: bool,
}

impl AnimationEdit {
    /// What `player` holds.
    pub(super) fn of(player: &engine::AnimationPlayer) -> Self {
        Self {
            clips: player.clips.iter().enumerate().map(|(i, c)| c.label(i)).collect(),
            clip: player.clip,
            time: player.time,
            duration: player.duration(),
            speed: player.speed,
            looping: player.looping,
            playing: player.playing,
        }
    }

    /// Writes the panel's edits back into `player`.
    pub(super) fn apply(&self, player: &mut engine::AnimationPlayer) {
        if player.clip != self.clip && self.clip < player.clips.len() {
            player.clip = self.clip;
            player.time = 0.0;
        } else {
            player.time = self.time;
        }
        player.speed = self.speed;
        player.looping = self.looping;
        player.playing = self.playing;
    }

    fn ui(&mut self, ui: &mut egui::Ui) {
        ui.strong("Animation");
        let current = self.clips.get(self.clip).cloned().unwrap_or_default();
        egui::ComboBox::from_label("clip").selected_text(current).show_ui(ui, |ui| {
            for (i, name) in self.clips.iter().enumerate() {
                ui.selectable_value(&mut self.clip, i, name);
            }
        });
        ui.horizontal(|ui| {
            if ui.button(if self.playing { "pause" } else { "play" }).clicked() {
                if !self.playing && !self.looping && self.time >= self.duration {
                    self.time = 0.0;
                }
                self.playing = !self.playing;
            }
            ui.checkbox(&mut self.looping, "loop");
        });
        ui.add(egui::Slider::new(&mut self.time, 0.0..=self.duration.max(1e-3)).text("time (s)").fixed_decimals(2));
        ui.add(egui::Slider::new(&mut self.speed, -2.0..=2.0).text("speed"));
        ui.separator();
    }
}

/// The added lights as the panel edits them, and what it asks to add or remove.
pub(super) struct LightsEdit {
    pub(super) specs: Vec<LightSpec>,
    pub(super) remove: Option<usize>,
    pub(super) add: Option<&'static str>,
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
    /// The last pixel probe and what it hit.
    pub(super) probe: Option<&'a (engine::Probe, Option<String>)>,
    /// The reference view's progress and FLIP, when it is on.
    pub(super) reference: Option<String>,
}

impl Viewer {
    /// Copies the panel's values into the world and the renderer's settings.
    pub(super) fn apply_panel(&mut self) {
        let p = &self.panel;
        if let Ok(mut light) = self.world.get::<&mut Light>(self.entities.light) {
            light.color = p.light_color;
            light.intensity = p.light_intensity;
            light.shadows = p.light_shadows;
        }
        if p.floor != engine::systems::has_floor(&self.world) {
            if p.floor {
                if let Err(e) = engine::systems::spawn_floor(&mut self.world, &mut self.renderer) {
                    self.panel.floor = false;
                    self.report(&e.into());
                }
            } else {
                engine::systems::despawn_floor(&mut self.world, &mut self.renderer);
            }
        }
        let p = &self.panel;
        if let Ok(mut t) = self.world.get::<&mut Transform>(self.entities.light) {
            *t = Transform::looking_along(scene::light_direction(p.light_azimuth, p.light_elevation));
        }
        // The built-in sphere's material is the panel's (kept for the next time it is built).
        let new = PbrMaterial::with_factors(p.base_color, p.metallic, p.roughness);
        if self.sphere_shown() && self.panel.applied_sphere != Some(new) {
            self.panel.applied_sphere = Some(new);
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
        if self.panel.msaa != self.renderer.msaa_samples() {
            match self.renderer.set_msaa(self.panel.msaa) {
                Ok(samples) => self.panel.msaa = samples,
                Err(e) => {
                    self.panel.msaa = self.renderer.msaa_samples();
                    self.report(&e.into());
                }
            }
        }
    }

    /// Draws the side panel (and the figure's labels over the view); what it edits lands in
    /// `panel`, the renderer's settings, `notice` (dismissed) and `selection` (a figure index).
    /// Returns the panel's rectangle, in points.
    pub(super) fn ui(ui: &mut egui::Ui, edits: Edits<'_>, view: &PanelView<'_>) -> egui::Rect {
        let painter = ui.ctx().layer_painter(view_layer());
        for (at, text) in &view.labels {
            painter.text(
                *at,
                egui::Align2::CENTER_CENTER,
                text,
                egui::FontId::proportional(12.0),
                egui::Color32::WHITE,
            );
        }
        egui::Panel::left("lab_panel")
            .resizable(false)
            .default_size(260.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| Self::panel_contents(ui, edits, view));
            })
            .response
            .rect
    }

    fn panel_contents(ui: &mut egui::Ui, edits: Edits<'_>, view: &PanelView<'_>) {
        let Edits { panel, renderer, notice, selection, material: editor, lights, animation, variant } = edits;
        let PanelView { gpu, frame_ms, status, environment, .. } = *view;
        ui.heading("PBR material lab");
        ui.label(format!("frame: {frame_ms:.1} ms ({:.0} fps)", 1000.0 / frame_ms.max(0.01)));
        ui.label(format!("adapter: {}", gpu.info.name));
        ui.label(format!("backend: {}", gpu.info.backend));
        let (w, h) = renderer.size();
        ui.horizontal(|ui| {
            ui.label(format!("{w}x{h}, MSAA"));
            for samples in [1, 4] {
                ui.selectable_value(&mut panel.msaa, samples, format!("{samples}x"));
            }
        });
        ui.separator();

        ui.strong("Figure");
        let current = view.figures.get(*selection).map(String::as_str).unwrap_or("none");
        egui::ComboBox::from_label("figure").selected_text(current).show_ui(ui, |ui| {
            for (i, name) in view.figures.iter().enumerate() {
                ui.selectable_value(selection, i, name);
            }
        });
        if let Some(variant) = variant {
            variant.ui(ui);
        }
        ui.separator();
        if let Some(animation) = animation {
            animation.ui(ui);
        }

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
        ui.checkbox(&mut panel.light_shadows, "casts shadows");
        lights_editor(ui, lights);
        ui.separator();

        ui.strong("Shadows");
        shadow_settings(ui, &mut settings.shadows);
        ui.checkbox(&mut panel.floor, "floor (catches the figure's shadows)");
        ui.separator();

        if let Some(edit) = editor {
            material_editor(ui, edit);
            ui.separator();
        }
        // The built-in sphere's material is the panel's (a click on a figure edits any).
        if panel.editable_material {
            ui.strong("Sphere material");
            ui.horizontal(|ui| {
                ui.color_edit_button_rgb(&mut panel.base_color);
                ui.label("base colour");
            });
            ui.add(slider(&mut panel.metallic, 0.0..=1.0).text("metallic"));
            ui.add(slider(&mut panel.roughness, 0.0..=1.0).text("roughness"));
            ui.separator();
        }
        ui.strong("BRDF");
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

        ui.strong("Compare");
        let mut wiping = settings.wipe.is_some();
        ui.checkbox(&mut wiping, "A/B wipe (drag the line)");
        match (wiping, settings.wipe.is_some()) {
            (true, false) => settings.wipe = Some(engine::Wipe::like(settings)),
            (false, true) => settings.wipe = None,
            _ => {}
        }
        ui.checkbox(&mut panel.reference, "reference (CPU) right of the line").on_hover_text(
            "the CPU reference renderer's image of this view (Monte Carlo on worker threads; a change of the view starts it again), with its FLIP against the raster frame",
        );
        if panel.reference && settings.wipe.is_none() {
            settings.wipe = Some(engine::Wipe::like(settings));
        }
        if panel.reference {
            transport_choice(ui, &mut panel.reference_transport);
        }
        if let Some(status) = &view.reference {
            ui.label(status);
        }
        if let Some(wipe) = settings.wipe.as_mut().filter(|_| !panel.reference) {
            ui.label(egui::RichText::new("right of the line:").small());
            egui::ComboBox::from_label("mode B").selected_text(wipe.mode.name()).height(600.0).show_ui(ui, |ui| {
                for mode in ShadingMode::ALL {
                    ui.selectable_value(&mut wipe.mode, mode, mode.name()).on_hover_text(mode.description());
                }
            });
            egui::ComboBox::from_label("tone B").selected_text(wipe.tonemap.name()).show_ui(ui, |ui| {
                for t in Tonemap::ALL {
                    ui.selectable_value(&mut wipe.tonemap, t, t.name()).on_hover_text(t.description());
                }
            });
            egui::ComboBox::from_label("visibility B").selected_text(wipe.visibility.name()).show_ui(ui, |ui| {
                for v in Visibility::ALL {
                    ui.selectable_value(&mut wipe.visibility, v, v.name()).on_hover_text(v.description());
                }
            });
            egui::ComboBox::from_label("diffuse B").selected_text(wipe.diffuse.name()).show_ui(ui, |ui| {
                for d in engine::Diffuse::ALL {
                    ui.selectable_value(&mut wipe.diffuse, d, d.name()).on_hover_text(d.description());
                }
            });
            ui.checkbox(&mut wipe.multiscatter, "multiple scattering B");
        }
        ui.horizontal(|ui| {
            if ui
                .button("screenshot (PNG)")
                .on_hover_text("the image as shown, tone-mapped, without the panel")
                .clicked()
            {
                panel.save_image = Some(true);
            }
            if ui
                .button("dump (EXR)")
                .on_hover_text("linear radiance (or the mode's values), before exposure and the tone curve")
                .clicked()
            {
                panel.save_image = Some(false);
            }
        });
        ui.separator();
        if let Some((probe, what)) = view.probe {
            egui::CollapsingHeader::new("Pixel probe")
                .default_open(true)
                .show(ui, |ui| probe_table(ui, probe, what.as_deref()));
            ui.separator();
        }
        ui.collapsing("Diagnostics", |ui| {
            let stats = renderer.stats();
            ui.label(format!("meshes {}, textures {}, materials {}", stats.meshes, stats.textures, stats.materials));
            ui.label(format!("GPU bytes: {:.1} MiB", stats.buffer_bytes as f64 / 1048576.0));
            ui.label(format!("CPU copies: {:.1} MiB", stats.cpu_copy_bytes as f64 / 1048576.0));
            ui.label(format!("frames {}, device recoveries {}", stats.frames, stats.recoveries));
            ui.label(format!("frames with a scene copy (transmission) {}", stats.scene_copies));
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
    }
}

/// A slider whose range guides dragging but never rewrites a value set on the command line.
fn slider(value: &mut f32, range: std::ops::RangeInclusive<f32>) -> egui::Slider<'_> {
    egui::Slider::new(value, range).clamping(egui::SliderClamping::Edits)
}

/// The picked primitive's factors, edited live (the material upload system rewrites only this
/// material), and a reset to the file's values.
fn material_editor(ui: &mut egui::Ui, edit: &mut MaterialEdit) {
    ui.strong("Picked material");
    ui.label(egui::RichText::new(&edit.name).small());
    let m = &mut edit.material;
    ui.horizontal(|ui| {
        ui.color_edit_button_rgba_unmultiplied(&mut m.base_color);
        ui.label("base colour, alpha");
    });
    ui.add(slider(&mut m.metallic, 0.0..=1.0).text("metallic"));
    ui.add(slider(&mut m.roughness, 0.0..=1.0).text("roughness"));
    ui.horizontal(|ui| {
        ui.color_edit_button_rgb(&mut m.emissive);
        ui.label("emissive");
    });
    ui.add(slider(&mut m.emissive_strength, 0.0..=100.0).logarithmic(true).text("emissive strength"));
    ui.add(slider(&mut m.normal_scale, 0.0..=2.0).text("normal scale"));
    ui.add(slider(&mut m.occlusion_strength, 0.0..=1.0).text("occlusion strength"));
    let name = |a: &AlphaMode| match a {
        AlphaMode::Opaque => "opaque",
        AlphaMode::Mask { .. } => "mask",
        AlphaMode::Blend => "blend",
    };
    let cutoff = match m.alpha_mode {
        AlphaMode::Mask { cutoff } => cutoff,
        _ => 0.5,
    };
    egui::ComboBox::from_label("alpha mode").selected_text(name(&m.alpha_mode)).show_ui(ui, |ui| {
        for mode in [AlphaMode::Opaque, AlphaMode::Mask { cutoff }, AlphaMode::Blend] {
            let selected = name(&m.alpha_mode) == name(&mode);
            if ui.selectable_label(selected, name(&mode)).clicked() {
                m.alpha_mode = mode;
            }
        }
    });
    if let AlphaMode::Mask { cutoff } = &mut m.alpha_mode {
        ui.add(slider(cutoff, 0.0..=1.0).text("alpha cutoff"));
    }
    ui.label(egui::RichText::new("KHR_materials_ior, _specular").weak().size(10.0));
    ui.add(slider(&mut m.ior, 1.0..=3.0).text("ior"));
    ui.add(slider(&mut m.specular, 0.0..=1.0).text("specular"));
    ui.horizontal(|ui| {
        ui.color_edit_button_rgb(&mut m.specular_color);
        ui.label("specular colour");
    });
    ui.label(egui::RichText::new("KHR_materials_clearcoat").weak().size(10.0));
    ui.add(slider(&mut m.clearcoat, 0.0..=1.0).text("clear coat"));
    ui.add(slider(&mut m.clearcoat_roughness, 0.0..=1.0).text("clear coat roughness"));
    ui.add(slider(&mut m.clearcoat_normal_scale, 0.0..=2.0).text("clear coat normal scale"));
    ui.label(egui::RichText::new("KHR_materials_anisotropy").weak().size(10.0));
    ui.add(slider(&mut m.anisotropy_strength, 0.0..=1.0).text("anisotropy"));
    ui.add(
        slider(&mut m.anisotropy_rotation, -std::f32::consts::PI..=std::f32::consts::PI)
            .text("anisotropy rotation (rad)"),
    );
    ui.label(egui::RichText::new("KHR_materials_iridescence").weak().size(10.0));
    ui.add(slider(&mut m.iridescence, 0.0..=1.0).text("iridescence"));
    ui.add(slider(&mut m.iridescence_ior, 1.0..=2.5).text("iridescence ior"));
    ui.add(slider(&mut m.iridescence_thickness_min, 0.0..=1200.0).text("film thickness min (nm)"));
    ui.add(slider(&mut m.iridescence_thickness_max, 0.0..=1200.0).text("film thickness max (nm)"));
    ui.label(egui::RichText::new("KHR_materials_sheen").weak().size(10.0));
    ui.horizontal(|ui| {
        ui.color_edit_button_rgb(&mut m.sheen_color);
        ui.label("sheen colour");
    });
    ui.add(slider(&mut m.sheen_roughness, 0.0..=1.0).text("sheen roughness"));
    ui.label(egui::RichText::new("KHR_materials_transmission, _volume, _dispersion").weak().size(10.0));
    ui.add(slider(&mut m.transmission, 0.0..=1.0).text("transmission"));
    ui.add(slider(&mut m.thickness, 0.0..=4.0).text("thickness (0: thin-walled)"));
    let mut absorbs = m.attenuation_distance.is_finite();
    if ui.checkbox(&mut absorbs, "the volume absorbs").changed() {
        m.attenuation_distance = if absorbs { 1.0 } else { f32::INFINITY };
    }
    if absorbs {
        ui.add(slider(&mut m.attenuation_distance, 0.001..=10.0).logarithmic(true).text("attenuation distance"));
        ui.horizontal(|ui| {
            ui.color_edit_button_rgb(&mut m.attenuation_color);
            ui.label("attenuation colour");
        });
    }
    ui.add(slider(&mut m.dispersion, 0.0..=5.0).text("dispersion (20 / Abbe number)"));
    ui.label(egui::RichText::new("KHR_materials_diffuse_transmission").weak().size(10.0));
    ui.add(slider(&mut m.diffuse_transmission, 0.0..=1.0).text("diffuse transmission"));
    ui.horizontal(|ui| {
        ui.color_edit_button_rgb(&mut m.diffuse_transmission_color);
        ui.label("diffuse transmission colour");
    });
    if ui.add_enabled(*m != edit.original, egui::Button::new("reset to the file's values")).clicked() {
        *m = edit.original;
    }
}

/// The probed pixel's radiance and its breakdown: each mode's linear value, by group.
fn probe_table(ui: &mut egui::Ui, probe: &engine::Probe, what: Option<&str>) {
    let mono = |text: String| egui::RichText::new(text).monospace().size(10.0);
    let Some(what) = what else {
        // Behind the figure there is only the background's radiance.
        let v = probe.value(ShadingMode::Full);
        ui.label(egui::RichText::new(format!("pixel ({}, {}): background", probe.x, probe.y)).small());
        ui.label(mono(format!("radiance {:8.4} {:8.4} {:8.4}", v[0], v[1], v[2])));
        return;
    };
    ui.label(egui::RichText::new(format!("pixel ({}, {}): {what}", probe.x, probe.y)).small());
    let sum: [f32; 3] = std::array::from_fn(|c| {
        [
            ShadingMode::DirectDiffuse,
            ShadingMode::DirectSpecular,
            ShadingMode::DirectClearcoat,
            ShadingMode::DirectSheen,
            ShadingMode::DirectTransmission,
            ShadingMode::DirectDiffuseTransmission,
            ShadingMode::IblDiffuse,
            ShadingMode::IblSpecular,
            ShadingMode::IblClearcoat,
            ShadingMode::IblSheen,
            ShadingMode::IblTransmission,
            ShadingMode::IblDiffuseTransmission,
            ShadingMode::Emissive,
        ]
        .iter()
        .map(|&m| probe.value(m)[c])
        .sum()
    });
    egui::Grid::new("probe").num_columns(2).spacing([6.0, 0.0]).show(ui, |ui| {
        for (group, title) in [(ModeGroup::Light, "radiance"), (ModeGroup::Term, "terms"), (ModeGroup::Input, "inputs")]
        {
            ui.label(egui::RichText::new(title).weak().size(10.0));
            ui.end_row();
            for mode in ShadingMode::ALL.into_iter().filter(|m| m.group() == group) {
                let v = probe.value(mode);
                ui.label(mono(mode.name().to_string())).on_hover_text(mode.description());
                ui.label(mono(format!("{:8.4} {:8.4} {:8.4}", v[0], v[1], v[2])));
                ui.end_row();
            }
        }
        for (i, v) in probe.light_visibility.iter().enumerate() {
            ui.label(mono(format!("light {} visible", i + 1)))
                .on_hover_text("the fraction of this light its shadow map lets through here (1: lit)");
            ui.label(mono(format!("{v:8.4}")));
            ui.end_row();
        }
        ui.label(mono("sum of the lobes".into())).on_hover_text(
            "direct and ibl diffuse, specular, clear coat, sheen, transmission and diffuse transmission, plus emissive: equals full",
        );
        ui.label(mono(format!("{:8.4} {:8.4} {:8.4}", sum[0], sum[1], sum[2])));
        ui.end_row();
    });
}

/// The shadow maps' settings: on or off, filter, size, cascades and biases.
fn shadow_settings(ui: &mut egui::Ui, shadows: &mut engine::ShadowSettings) {
    ui.checkbox(&mut shadows.enabled, "lights cast shadows");
    egui::ComboBox::from_label("filter").selected_text(shadows.filter.name()).show_ui(ui, |ui| {
        for f in engine::ShadowFilter::ALL {
            ui.selectable_value(&mut shadows.filter, f, f.name()).on_hover_text(f.description());
        }
    });
    egui::ComboBox::from_label("map size").selected_text(format!("{}²", shadows.map_size)).show_ui(ui, |ui| {
        for size in [256, 512, 1024, 2048, 4096] {
            ui.selectable_value(&mut shadows.map_size, size, format!("{size}²"));
        }
    });
    ui.add(egui::Slider::new(&mut shadows.cascades, 1..=engine::ShadowSettings::MAX_CASCADES).text("sun cascades"));
    ui.add(slider(&mut shadows.depth_bias, 0.0..=8.0).text("depth bias (texels)"));
    ui.add(slider(&mut shadows.normal_bias, 0.0..=8.0).text("normal bias (texels)"));
}

/// The added lights, each editable and removable, and buttons that add one of each kind.
fn lights_editor(ui: &mut egui::Ui, lights: &mut LightsEdit) {
    for (i, spec) in lights.specs.iter_mut().enumerate() {
        egui::CollapsingHeader::new(format!("{} light {}", spec.kind_name(), i + 1)).id_salt(("light", i)).show(
            ui,
            |ui| {
                if spec.kind_name() != "directional" {
                    ui.horizontal(|ui| {
                        for v in [&mut spec.position.x, &mut spec.position.y, &mut spec.position.z] {
                            ui.add(egui::DragValue::new(v).speed(0.02));
                        }
                        ui.label("position");
                    });
                }
                if spec.kind_name() != "point" {
                    let (mut azimuth, mut elevation) = scene::light_angles(spec.direction);
                    let before = (azimuth, elevation);
                    ui.add(slider(&mut azimuth, -180.0..=180.0).text("azimuth (deg)"));
                    ui.add(slider(&mut elevation, -89.0..=89.0).text("elevation (deg)"));
                    if (azimuth, elevation) != before {
                        spec.direction = scene::light_direction(azimuth, elevation);
                    }
                }
                ui.horizontal(|ui| {
                    ui.color_edit_button_rgb(&mut spec.light.color);
                    ui.label("colour");
                });
                let unit = if spec.kind_name() == "directional" { "lux" } else { "cd" };
                ui.add(
                    slider(&mut spec.light.intensity, 0.0..=100.0)
                        .logarithmic(true)
                        .text(format!("intensity ({unit})")),
                );
                if let LightKind::Spot { inner_cone_angle, outer_cone_angle } = &mut spec.light.kind {
                    let (mut inner, mut outer) = (inner_cone_angle.to_degrees(), outer_cone_angle.to_degrees());
                    ui.add(slider(&mut inner, 0.0..=90.0).text("inner cone (deg)"));
                    ui.add(slider(&mut outer, 0.0..=90.0).text("outer cone (deg)"));
                    outer = outer.clamp(0.0, 90.0);
                    (*inner_cone_angle, *outer_cone_angle) = (inner.clamp(0.0, outer).to_radians(), outer.to_radians());
                }
                ui.checkbox(&mut spec.light.shadows, "casts shadows");
                if ui.small_button("remove").clicked() {
                    lights.remove = Some(i);
                }
            },
        );
    }
    ui.horizontal(|ui| {
        ui.label("add:");
        for kind in ["directional", "point", "spot"] {
            if ui.small_button(kind).clicked() {
                lights.add = Some(kind);
            }
        }
    });
}

/// The reference view's light paths: the raster path's own model, or paths of some bounces.
fn transport_choice(ui: &mut egui::Ui, transport: &mut engine::reference::Transport) {
    use engine::reference::{ALL_BOUNCES, Transport};
    let name = |t: Transport| match t {
        Transport::Unoccluded => "raster's model (unoccluded)".to_string(),
        Transport::Paths { bounces } if bounces >= ALL_BOUNCES => "all bounces".to_string(),
        Transport::Paths { bounces: 1 } => "1 bounce (occlusion)".to_string(),
        Transport::Paths { bounces } => format!("{bounces} bounces"),
    };
    let choices = [
        Transport::Paths { bounces: ALL_BOUNCES },
        Transport::Paths { bounces: 1 },
        Transport::Paths { bounces: 2 },
        Transport::Paths { bounces: 4 },
        Transport::Unoccluded,
    ];
    egui::ComboBox::from_label("light paths").selected_text(name(*transport)).show_ui(ui, |ui| {
        for choice in choices {
            ui.selectable_value(transport, choice, name(choice));
        }
    })
    .response
    .on_hover_text(
        "what the reference follows: every bounce (the ground truth), a few, or the raster path's own model (the first surface's light, nothing occluded, the occlusion texture applied), which measures the split-sum approximation alone",
    );
}
