//! A small human-readable settings file, as the viewer keeps between runs: one `key = value` per
//! line, `#` starts a comment, blank lines are ignored. Keys are lowercase ASCII letters, digits,
//! `_` and `.`; values are the rest of the line, trimmed.
//!
//! [`RenderSettings`] reads and writes its own keys (`tonemap`, `exposure_ev`, `visibility`,
//! `output`, `environment.*`); an app adds its own beside them. [`load_or_default`] is the whole
//! policy for a file on disk: missing means defaults, unreadable or malformed means defaults plus
//! a warning naming the file and line, with the bad file kept beside it (never lost, never a
//! crash).

use std::path::{Path, PathBuf};

use crate::settings::{Diffuse, RenderSettings, ShadingMode, ShadowFilter, ShadowSettings, Tonemap, Visibility};

/// Largest settings file read (a real one is under 1 KiB).
pub const MAX_SETTINGS_FILE_BYTES: usize = 64 * 1024;
/// Longest value accepted.
const MAX_VALUE_CHARS: usize = 4096;

/// A problem at a line of a settings file (line 0: the file as a whole).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}", if *line == 0 { message.clone() } else { format!("line {line}: {message}") })]
pub struct SettingsFileError {
    /// 1-based line number, or 0 when the problem is with the file as a whole.
    pub line: usize,
    /// What is wrong, without the line number.
    pub message: String,
}

fn error(line: usize, message: impl Into<String>) -> SettingsFileError {
    SettingsFileError { line, message: message.into() }
}

/// The entries of a settings file, in file order, each with its line number.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SettingsFile {
    entries: Vec<(String, String, usize)>,
}

impl SettingsFile {
    /// Parses the file's bytes: UTF-8, at most [`MAX_SETTINGS_FILE_BYTES`], every non-blank,
    /// non-comment line `key = value` with a valid key given once.
    pub fn parse(bytes: &[u8]) -> Result<Self, SettingsFileError> {
        if bytes.len() > MAX_SETTINGS_FILE_BYTES {
            return Err(error(0, format!("{} bytes, over the {MAX_SETTINGS_FILE_BYTES}-byte limit", bytes.len())));
        }
        let text = std::str::from_utf8(bytes).map_err(|e| {
            let line = 1 + bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count();
            error(line, "not UTF-8 text")
        })?;
        let mut file = Self::default();
        for (i, raw) in text.lines().enumerate() {
            let line = i + 1;
            let content = raw.trim();
            if content.is_empty() || content.starts_with('#') {
                continue;
            }
            let Some((key, value)) = content.split_once('=') else {
                return Err(error(line, format!("'{}' is not `key = value`", shorten(content))));
            };
            let (key, value) = (key.trim(), value.trim());
            if key.is_empty()
                || !key.bytes().all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_' || b == b'.')
            {
                return Err(error(line, format!("'{}' is not a key (a-z, 0-9, _ and .)", shorten(key))));
            }
            if value.chars().count() > MAX_VALUE_CHARS {
                return Err(error(line, format!("the value of {key} is over {MAX_VALUE_CHARS} characters")));
            }
            if let Some((_, _, first)) = file.entries.iter().find(|(k, _, _)| k == key) {
                return Err(error(line, format!("{key} is given twice (first at line {first})")));
            }
            file.entries.push((key.to_string(), value.to_string(), line));
        }
        Ok(file)
    }

    /// The value of `key`, if the file has it.
    pub fn get(&self, key: &str) -> Option<&str> {
        self.entries.iter().find(|(k, _, _)| k == key).map(|(_, v, _)| v.as_str())
    }

    /// The line `key` is on (0 when it was set, not read).
    pub fn line(&self, key: &str) -> usize {
        self.entries.iter().find(|(k, _, _)| k == key).map_or(0, |(_, _, l)| *l)
    }

    /// Sets `key` (a valid key; values are kept on one line).
    pub fn set(&mut self, key: &str, value: impl std::fmt::Display) {
        let value = value.to_string().replace(['\n', '\r'], " ");
        match self.entries.iter_mut().find(|(k, _, _)| k == key) {
            Some(entry) => entry.1 = value,
            None => self.entries.push((key.to_string(), value, 0)),
        }
    }

    /// Removes `key` (nothing when absent).
    pub fn remove(&mut self, key: &str) {
        self.entries.retain(|(k, _, _)| k != key);
    }

    /// The keys, in order.
    pub fn keys(&self) -> impl Iterator<Item = &str> {
        self.entries.iter().map(|(k, _, _)| k.as_str())
    }

    /// The file's text: `header` as `#` comment lines, then the entries.
    pub fn to_text(&self, header: &str) -> String {
        let mut out: String = header.lines().map(|l| format!("# {l}\n")).collect();
        for (key, value, _) in &self.entries {
            out.push_str(&format!("{key} = {value}\n"));
        }
        out
    }

    /// `key` as a finite number in `range`, if present.
    pub fn number(&self, key: &str, range: std::ops::RangeInclusive<f32>) -> Result<Option<f32>, SettingsFileError> {
        let Some(text) = self.get(key) else { return Ok(None) };
        match text.parse::<f32>() {
            Ok(v) if v.is_finite() && range.contains(&v) => Ok(Some(v)),
            _ => Err(error(
                self.line(key),
                format!("{key} = {}: not a number in {}..={}", shorten(text), range.start(), range.end()),
            )),
        }
    }

    /// `key` as `true` or `false`, if present.
    pub fn boolean(&self, key: &str) -> Result<Option<bool>, SettingsFileError> {
        match self.get(key) {
            None => Ok(None),
            Some("true") => Ok(Some(true)),
            Some("false") => Ok(Some(false)),
            Some(other) => Err(error(self.line(key), format!("{key} = {}: not true or false", shorten(other)))),
        }
    }

    /// `key` as three comma-separated finite numbers in `range`, if present.
    pub fn triple(
        &self,
        key: &str,
        range: std::ops::RangeInclusive<f32>,
    ) -> Result<Option<[f32; 3]>, SettingsFileError> {
        let Some(text) = self.get(key) else { return Ok(None) };
        let values: Vec<Option<f32>> = text
            .split(',')
            .map(|p| p.trim().parse::<f32>().ok().filter(|v| v.is_finite() && range.contains(v)))
            .collect();
        match values.as_slice() {
            [Some(a), Some(b), Some(c)] => Ok(Some([*a, *b, *c])),
            _ => Err(error(
                self.line(key),
                format!(
                    "{key} = {}: not three comma-separated numbers in {}..={}",
                    shorten(text),
                    range.start(),
                    range.end()
                ),
            )),
        }
    }

    /// `key` as one of `names` (returning its index), if present.
    pub fn choice(&self, key: &str, names: &[&str]) -> Result<Option<usize>, SettingsFileError> {
        let Some(text) = self.get(key) else { return Ok(None) };
        names
            .iter()
            .position(|n| *n == text)
            .map(Some)
            .ok_or_else(|| error(self.line(key), format!("{key} = {}: not one of {}", shorten(text), names.join(", "))))
    }
}

/// At most 40 characters of `text`, for messages.
fn shorten(text: &str) -> String {
    if text.chars().count() <= 40 {
        text.to_string()
    } else {
        format!("{}…", text.chars().take(40).collect::<String>())
    }
}

/// `key` as one of `all` by its `name`, if present.
fn named<T: Copy>(
    file: &SettingsFile,
    key: &str,
    all: &[T],
    name: fn(T) -> &'static str,
) -> Result<Option<T>, SettingsFileError> {
    let names: Vec<&str> = all.iter().map(|&t| name(t)).collect();
    Ok(file.choice(key, &names)?.map(|i| all[i]))
}

impl RenderSettings {
    /// Takes the keys of `file` that these settings own (absent keys keep their value); the
    /// first bad value is an error and leaves the settings unchanged.
    pub fn read_settings(&mut self, file: &SettingsFile) -> Result<(), SettingsFileError> {
        let mut s = *self;
        s.tonemap = named(file, "tonemap", &Tonemap::ALL, Tonemap::name)?.unwrap_or(s.tonemap);
        if let Some(v) = file.number("exposure_ev", -64.0..=64.0)? {
            s.exposure_ev = v;
        }
        s.visibility = named(file, "visibility", &Visibility::ALL, Visibility::name)?.unwrap_or(s.visibility);
        s.diffuse = named(file, "diffuse", &Diffuse::ALL, Diffuse::name)?.unwrap_or(s.diffuse);
        // Files from before the modes were named `output` (full, direct or indirect).
        let mode = named(file, "mode", &ShadingMode::ALL, ShadingMode::name)?;
        let legacy = named(file, "output", &ShadingMode::ALL[..3], ShadingMode::name)?;
        s.mode = mode.or(legacy).unwrap_or(s.mode);
        let look = &mut s.environment;
        if let Some(v) = file.number("environment.intensity", 0.0..=1e6)? {
            look.intensity = v;
        }
        if let Some(v) = file.number("environment.rotation_deg", -360.0..=360.0)? {
            look.rotation_deg = v;
        }
        if let Some(v) = file.number("environment.skybox_blur", 0.0..=1.0)? {
            look.skybox_blur = v;
        }
        if let Some(v) = file.boolean("environment.multiscatter")? {
            look.multiscatter = v;
        }
        let shadows = &mut s.shadows;
        if let Some(v) = file.boolean("shadows.enabled")? {
            shadows.enabled = v;
        }
        if let Some(v) =
            file.number("shadows.map_size", ShadowSettings::MIN_MAP_SIZE as f32..=ShadowSettings::MAX_MAP_SIZE as f32)?
        {
            shadows.map_size = v as u32;
        }
        shadows.filter =
            named(file, "shadows.filter", &ShadowFilter::ALL, ShadowFilter::name)?.unwrap_or(shadows.filter);
        if let Some(v) = file.number("shadows.cascades", 1.0..=ShadowSettings::MAX_CASCADES as f32)? {
            shadows.cascades = v as u32;
        }
        if let Some(v) = file.number("shadows.depth_bias", 0.0..=64.0)? {
            shadows.depth_bias = v;
        }
        if let Some(v) = file.number("shadows.normal_bias", 0.0..=64.0)? {
            shadows.normal_bias = v;
        }
        *self = s;
        Ok(())
    }

    /// Writes the keys [`RenderSettings::read_settings`] reads.
    pub fn write_settings(&self, file: &mut SettingsFile) {
        file.set("tonemap", self.tonemap.name());
        file.set("exposure_ev", self.exposure_ev);
        file.set("visibility", self.visibility.name());
        file.set("diffuse", self.diffuse.name());
        file.set("mode", self.mode.name());
        file.remove("output");
        file.set("environment.intensity", self.environment.intensity);
        file.set("environment.rotation_deg", self.environment.rotation_deg);
        file.set("environment.skybox_blur", self.environment.skybox_blur);
        file.set("environment.multiscatter", self.environment.multiscatter);
        let shadows = &self.shadows;
        file.set("shadows.enabled", shadows.enabled);
        file.set("shadows.map_size", shadows.map_size);
        file.set("shadows.filter", shadows.filter.name());
        file.set("shadows.cascades", shadows.cascades);
        file.set("shadows.depth_bias", shadows.depth_bias);
        file.set("shadows.normal_bias", shadows.normal_bias);
    }
}

/// Reads the settings file at `path`: `(file, None)` when it parses, `(empty, None)` when there
/// is none, and `(empty, Some(warning))` when it cannot be read or parsed. A file that does not
/// parse is renamed to `<path>.bad` (replacing an older one), so that the defaults written later
/// do not overwrite what the user had; the warning names both.
pub fn load_or_default(path: &Path) -> (SettingsFile, Option<String>) {
    let bytes = match std::fs::metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return (SettingsFile::default(), None),
        Err(e) => return (SettingsFile::default(), Some(format!("{}: {e}; using the defaults", path.display()))),
        Ok(meta) if !meta.is_file() => {
            return (SettingsFile::default(), Some(format!("{} is not a file; using the defaults", path.display())));
        }
        Ok(meta) if meta.len() > MAX_SETTINGS_FILE_BYTES as u64 => {
            Err(error(0, format!("{} bytes, over the {MAX_SETTINGS_FILE_BYTES}-byte limit", meta.len())))
        }
        Ok(_) => std::fs::read(path).map_err(|e| error(0, e.to_string())),
    };
    match bytes.and_then(|b| SettingsFile::parse(&b)) {
        Ok(file) => (file, None),
        Err(e) => (SettingsFile::default(), Some(set_aside(path, &e))),
    }
}

/// Moves the settings file at `path`, which could not be used for `error`, to
/// [`bad_path`] (so the defaults written later do not overwrite it), and returns the warning
/// that says so: `<path>: <error>; using the defaults (the file was kept as <path>.bad)`.
pub fn set_aside(path: &Path, error: &SettingsFileError) -> String {
    let kept = bad_path(path);
    let note = match std::fs::rename(path, &kept) {
        Ok(()) => format!("the file was kept as {}", kept.display()),
        Err(r) => format!("it could not be moved aside ({r})"),
    };
    format!("{}: {error}; using the defaults ({note})", path.display())
}

/// `name` in the user's configuration folder for this program, `pbr-lab/` in the platform's
/// configuration folder ([`dirs::config_dir`]: `$XDG_CONFIG_HOME` when it is absolute, else
/// `~/.config` on Linux; `~/Library/Application Support` on macOS; `%APPDATA%` on Windows); `None`
/// when the platform has none.
pub fn default_path(name: &str) -> Option<PathBuf> {
    Some(dirs::config_dir()?.join("pbr-lab").join(name))
}

/// Where a settings file that does not parse is kept.
pub fn bad_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(".bad");
    path.with_file_name(name)
}

/// Writes `text` to `path` (its folder made if needed) through a temporary file renamed over it,
/// so a crash mid-write never leaves half a file.
pub fn save(path: &Path, text: &str) -> crate::Result<()> {
    let io = |e: std::io::Error| crate::EngineError::Io { path: path.to_path_buf(), error: e };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    let mut name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(".tmp");
    let temporary = path.with_file_name(name);
    std::fs::write(&temporary, text).map_err(io)?;
    std::fs::rename(&temporary, path).map_err(io)
}
