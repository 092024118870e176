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
        file.set(keys::LIGHT_AZIMUTH, p.light_azimuth);
        file.set(keys::LIGHT_ELEVATION, p.light_elevation);
        file.set(keys::LIGHT_COLOR, format!("{},{},{}", p.light_color[0], p.light_color[1], p.light_color[2]));
        file.set(keys::LIGHT_INTENSITY, p.light_intensity);
        file.set(keys::SPHERE_BASE_COLOR, format!("{},{},{}", p.base_color[0], p.base_color[1], p.base_color[2]));
        file.set(keys::SPHERE_METALLIC, p.metallic);
        file.set(keys::SPHERE_ROUGHNESS, p.roughness);
        file.set(keys::MSAA, self.renderer.msaa_samples());
        file.set(keys::FLOOR, p.floor);
        file.set(keys::LIGHT_SHADOWS, p.light_shadows);
        let source = match &self.environment_source {
            // Saved as an absolute path, so the next run finds it from any folder.
            EnvironmentSource::Panorama(path) => {
                std::fs::canonicalize(path).unwrap_or_else(|_| path.clone()).display().to_string()
            }
            other => other.to_text(),
        };
        file.set(keys::ENVIRONMENT_SOURCE, source);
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

/// The keys the viewer writes beside the render settings' own (`RenderSettings::write_settings`),
/// named once for the writer ([`Viewer::save_settings`]), the reader ([`apply_saved`]) and
/// [`OPTION_KEYS`].
pub(super) mod keys {
    /// The sun's azimuth in degrees.
    pub const LIGHT_AZIMUTH: &str = "light.azimuth";
    /// The sun's elevation in degrees.
    pub const LIGHT_ELEVATION: &str = "light.elevation";
    /// The sun's linear RGB colour.
    pub const LIGHT_COLOR: &str = "light.color";
    /// The sun's illuminance in lux.
    pub const LIGHT_INTENSITY: &str = "light.intensity";
    /// The built-in sphere's base colour.
    pub const SPHERE_BASE_COLOR: &str = "sphere.base_color";
    /// The built-in sphere's metalness.
    pub const SPHERE_METALLIC: &str = "sphere.metallic";
    /// The built-in sphere's roughness.
    pub const SPHERE_ROUGHNESS: &str = "sphere.roughness";
    /// MSAA samples, 1 or 4.
    pub const MSAA: &str = "msaa";
    /// The environment's source, as `--env` takes it.
    pub const ENVIRONMENT_SOURCE: &str = "environment.source";
    /// Whether a floor is under the figure.
    pub const FLOOR: &str = "floor";
    /// Whether the sun casts shadows.
    pub const LIGHT_SHADOWS: &str = "light.shadows";
    /// Every one of them (what the tests tie to the options).
    #[cfg(test)]
    pub const ALL: [&str; 11] = [
        FLOOR,
        LIGHT_SHADOWS,
        LIGHT_AZIMUTH,
        LIGHT_ELEVATION,
        LIGHT_COLOR,
        LIGHT_INTENSITY,
        SPHERE_BASE_COLOR,
        SPHERE_METALLIC,
        SPHERE_ROUGHNESS,
        MSAA,
        ENVIRONMENT_SOURCE,
    ];
}

/// The settings-file keys each command-line option sets (an option given wins over them).
const OPTION_KEYS: &[(&str, &[&str])] = &[
    ("tonemap", &["tonemap"]),
    ("exposure", &["exposure_ev"]),
    ("visibility", &["visibility"]),
    ("mode", &["mode", "output"]),
    ("diffuse", &["diffuse"]),
    ("env", &[keys::ENVIRONMENT_SOURCE]),
    ("env_rotation", &["environment.rotation_deg"]),
    ("env_intensity", &["environment.intensity"]),
    ("skybox_blur", &["environment.skybox_blur"]),
    ("no_multiscatter", &["environment.multiscatter"]),
    ("light_dir", &[keys::LIGHT_AZIMUTH, keys::LIGHT_ELEVATION]),
    ("light_color", &[keys::LIGHT_COLOR]),
    ("light_intensity", &[keys::LIGHT_INTENSITY]),
    ("base_color", &[keys::SPHERE_BASE_COLOR]),
    ("metallic", &[keys::SPHERE_METALLIC]),
    ("roughness", &[keys::SPHERE_ROUGHNESS]),
    ("msaa", &[keys::MSAA]),
    ("floor", &[keys::FLOOR]),
    ("no_shadows", &["shadows.enabled", keys::LIGHT_SHADOWS]),
    ("shadow_map_size", &["shadows.map_size"]),
    ("shadow_filter", &["shadows.filter"]),
    ("shadow_cascades", &["shadows.cascades"]),
    ("shadow_depth_bias", &["shadows.depth_bias"]),
    ("shadow_normal_bias", &["shadows.normal_bias"]),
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
    p.light_azimuth = file.number(keys::LIGHT_AZIMUTH, -180.0..=180.0)?.unwrap_or(p.light_azimuth);
    p.light_elevation = file.number(keys::LIGHT_ELEVATION, -89.0..=89.0)?.unwrap_or(p.light_elevation);
    p.light_color = file.triple(keys::LIGHT_COLOR, 0.0..=1e6)?.unwrap_or(p.light_color);
    p.light_intensity = file.number(keys::LIGHT_INTENSITY, 0.0..=1e6)?.unwrap_or(p.light_intensity);
    p.base_color = file.triple(keys::SPHERE_BASE_COLOR, 0.0..=1.0)?.unwrap_or(p.base_color);
    p.metallic = file.number(keys::SPHERE_METALLIC, 0.0..=1.0)?.unwrap_or(p.metallic);
    p.roughness = file.number(keys::SPHERE_ROUGHNESS, 0.0..=1.0)?.unwrap_or(p.roughness);
    p.msaa = file.choice(keys::MSAA, &["1", "4"])?.map(|i| [1, 4][i]).unwrap_or(p.msaa);
    p.floor = file.boolean(keys::FLOOR)?.unwrap_or(p.floor);
    p.light_shadows = file.boolean(keys::LIGHT_SHADOWS)?.unwrap_or(p.light_shadows);
    let source = match file.get(keys::ENVIRONMENT_SOURCE) {
        Some(text) => EnvironmentSource::parse(text).map_err(|message| SettingsFileError {
            line: file.line(keys::ENVIRONMENT_SOURCE),
            message: format!("environment.source: {message}"),
        })?,
        None => environment.clone(),
    };
    renderer.settings = settings;
    *panel = p;
    *environment = source;
    Ok(())
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory as _;

    use super::*;

    #[test]
    fn every_option_key_names_a_command_line_option_and_a_key_the_viewer_writes() {
        let command = crate::cli::Cli::command();
        let ids: HashSet<&str> = command.get_arguments().map(|a| a.get_id().as_str()).collect();
        let mut written = SettingsFile::default();
        engine::RenderSettings::default().write_settings(&mut written);
        let written: HashSet<&str> = written.keys().chain(keys::ALL).collect();
        for (option, option_keys) in OPTION_KEYS {
            assert!(ids.contains(option), "{option} is no option of the viewer's command line");
            for key in *option_keys {
                // "output" is the key an older version wrote for the mode; it is still read
                // (tests/tests/settings_file.rs) and removed when the file is written back.
                assert!(written.contains(key) || *key == "output", "{option}: the viewer writes no {key}");
            }
        }
        // Every key the viewer writes is owned by an option (a saved value the command line could
        // not override would stick).
        let owned: HashSet<&str> = OPTION_KEYS.iter().flat_map(|(_, k)| k.iter().copied()).collect();
        for key in &written {
            assert!(owned.contains(key), "no command-line option overrides the saved {key}");
        }
    }
}
