//! The viewer's settings file: where it is, which keys each command-line option owns, and how
//! the saved values reach the renderer and the panel.

use std::collections::HashSet;
use std::path::PathBuf;

use engine::settings_file::{SettingsFile, SettingsFileError};
use engine::{EnvironmentSource, Renderer};

use super::Viewer;
use super::panel::Panel;

impl Viewer {
    /// Writes the session's settings back to the settings file (keys this version does not know
    /// are kept); a failure is logged.
    pub(super) fn save_settings(&self) {
        let Some(path) = &self.settings_path else { return };
        let mut file = self.saved.clone();
        self.renderer.settings.write_settings(&mut file);
        let p = &self.panel;
        file.set("light.azimuth", p.light_azimuth);
        file.set("light.elevation", p.light_elevation);
        file.set("light.color", format!("{},{},{}", p.light_color[0], p.light_color[1], p.light_color[2]));
        file.set("light.intensity", p.light_intensity);
        file.set("sphere.base_color", format!("{},{},{}", p.base_color[0], p.base_color[1], p.base_color[2]));
        file.set("sphere.metallic", p.metallic);
        file.set("sphere.roughness", p.roughness);
        file.set("msaa", self.renderer.msaa_samples());
        let source = match &self.environment_source {
            // Saved as an absolute path, so the next run finds it from any folder.
            EnvironmentSource::Panorama(path) => {
                std::fs::canonicalize(path).unwrap_or_else(|_| path.clone()).display().to_string()
            }
            other => other.to_text(),
        };
        file.set("environment.source", source);
        let header = "PBR material lab viewer settings, written when the viewer closes.\nDelete this file to start from the defaults; options on the command line win over it.";
        match engine::settings_file::save(path, &file.to_text(header)) {
            Ok(()) => log::info!("settings saved to {}", path.display()),
            Err(e) => log::warn!("settings not saved: {e}"),
        }
    }
}

/// The viewer's settings file: `$PBR_LAB_SETTINGS` when set (empty: none), else `viewer.conf`
/// in the user's configuration folder.
pub(super) fn settings_path() -> Option<PathBuf> {
    match std::env::var_os("PBR_LAB_SETTINGS") {
        Some(p) if p.is_empty() => None,
        Some(p) => Some(PathBuf::from(p)),
        None => engine::settings_file::default_path("viewer.conf"),
    }
}

/// The settings-file keys each command-line option sets (an option given wins over them).
const OPTION_KEYS: &[(&str, &[&str])] = &[
    ("tonemap", &["tonemap"]),
    ("exposure", &["exposure_ev"]),
    ("visibility", &["visibility"]),
    ("mode", &["mode", "output"]),
    ("diffuse", &["diffuse"]),
    ("env", &["environment.source"]),
    ("env_rotation", &["environment.rotation_deg"]),
    ("env_intensity", &["environment.intensity"]),
    ("skybox_blur", &["environment.skybox_blur"]),
    ("no_multiscatter", &["environment.multiscatter"]),
    ("light_dir", &["light.azimuth", "light.elevation"]),
    ("light_color", &["light.color"]),
    ("light_intensity", &["light.intensity"]),
    ("base_color", &["sphere.base_color"]),
    ("metallic", &["sphere.metallic"]),
    ("roughness", &["sphere.roughness"]),
    ("msaa", &["msaa"]),
];

/// Takes the saved values into the renderer, the panel and the environment to load, except those
/// of options `given` on the command line. All or nothing: the first bad value is the error and
/// nothing is changed.
pub(super) fn apply_saved(
    saved: &SettingsFile,
    given: &HashSet<String>,
    renderer: &mut Renderer,
    panel: &mut Panel,
    environment: &mut EnvironmentSource,
) -> Result<(), SettingsFileError> {
    let mut file = saved.clone();
    for (option, keys) in OPTION_KEYS {
        if given.contains(*option) {
            keys.iter().for_each(|k| file.remove(k));
        }
    }
    let mut settings = renderer.settings;
    settings.read_settings(&file)?;
    let mut p = *panel;
    p.light_azimuth = file.number("light.azimuth", -180.0..=180.0)?.unwrap_or(p.light_azimuth);
    p.light_elevation = file.number("light.elevation", -89.0..=89.0)?.unwrap_or(p.light_elevation);
    p.light_color = file.triple("light.color", 0.0..=1e6)?.unwrap_or(p.light_color);
    p.light_intensity = file.number("light.intensity", 0.0..=1e6)?.unwrap_or(p.light_intensity);
    p.base_color = file.triple("sphere.base_color", 0.0..=1.0)?.unwrap_or(p.base_color);
    p.metallic = file.number("sphere.metallic", 0.0..=1.0)?.unwrap_or(p.metallic);
    p.roughness = file.number("sphere.roughness", 0.0..=1.0)?.unwrap_or(p.roughness);
    p.msaa = file.choice("msaa", &["1", "4"])?.map(|i| [1, 4][i]).unwrap_or(p.msaa);
    let source = match file.get("environment.source") {
        Some(text) => EnvironmentSource::parse(text).map_err(|message| SettingsFileError {
            line: file.line("environment.source"),
            message: format!("environment.source: {message}"),
        })?,
        None => environment.clone(),
    };
    renderer.settings = settings;
    *panel = p;
    *environment = source;
    Ok(())
}
