//! The viewer's settings file (`engine::settings_file`): what it reads and writes, and every way a
//! file can be bad, each an error naming the line, never a panic; a bad file on disk is kept
//! aside and the defaults used.

use engine::settings_file::{SettingsFile, bad_path, load_or_default, save};
use engine::{Diffuse, RenderSettings, ShadingMode, ShadowFilter, ShadowSettings, Tonemap, Visibility};
use tests::scratch_dir;

fn non_default() -> RenderSettings {
    let mut s = RenderSettings {
        tonemap: Tonemap::AcesFitted,
        exposure_ev: -1.25,
        visibility: Visibility::SchlickGgx,
        diffuse: Diffuse::Burley,
        mode: ShadingMode::SplitSum,
        ..Default::default()
    };
    s.environment.intensity = 2.5;
    s.environment.rotation_deg = -90.0;
    s.environment.skybox_blur = 0.3;
    s.environment.multiscatter = false;
    s.shadows = ShadowSettings {
        enabled: false,
        map_size: 1024,
        filter: ShadowFilter::Tent,
        depth_bias: 0.5,
        normal_bias: 3.0,
        cascades: 2,
    };
    s
}

#[test]
fn render_settings_survive_a_round_trip_through_the_file() {
    let settings = non_default();
    assert_ne!(settings, RenderSettings::default());
    let mut file = SettingsFile::default();
    settings.write_settings(&mut file);
    file.set("app.own_key", "kept as it is");
    let text = file.to_text("a header\nof two lines");
    assert!(text.starts_with("# a header\n# of two lines\n"), "{text}");
    assert!(text.contains("tonemap = aces\n") && text.contains("environment.multiscatter = false\n"), "{text}");

    let parsed = SettingsFile::parse(text.as_bytes()).unwrap();
    let mut read = RenderSettings::default();
    read.read_settings(&parsed).unwrap();
    assert_eq!(read, settings);
    assert_eq!(parsed.get("app.own_key"), Some("kept as it is"));
    assert_eq!(parsed.line("tonemap"), 3, "lines are counted from 1, comments included");
    // Keys a file lacks keep their value.
    let mut partial = non_default();
    partial.read_settings(&SettingsFile::parse(b"exposure_ev = 2\n").unwrap()).unwrap();
    assert_eq!(partial, RenderSettings { exposure_ev: 2.0, ..non_default() });
    // A file from before the modes were named keeps its `output`; `mode` wins over it.
    let mut legacy = RenderSettings::default();
    legacy.read_settings(&SettingsFile::parse(b"output = direct\n").unwrap()).unwrap();
    assert_eq!(legacy.mode, ShadingMode::Direct);
    legacy.read_settings(&SettingsFile::parse(b"output = direct\nmode = d\n").unwrap()).unwrap();
    assert_eq!(legacy.mode, ShadingMode::Distribution);
}

#[test]
fn malformed_files_are_errors_naming_the_line() {
    let cases: &[(&[u8], &str)] = &[
        (b"tonemap aces\n", "line 1: 'tonemap aces' is not `key = value`"),
        (b"# fine\n\nTone Map = aces\n", "line 3: 'Tone Map' is not a key (a-z, 0-9, _ and .)"),
        (b" = aces\n", "line 1: '' is not a key (a-z, 0-9, _ and .)"),
        (b"tonemap = aces\ntonemap = none\n", "line 2: tonemap is given twice (first at line 1)"),
        (b"tonemap = aces\n\xff\xfe = 1\n", "line 2: not UTF-8 text"),
    ];
    for (bytes, expected) in cases {
        let e = SettingsFile::parse(bytes).expect_err(expected);
        assert_eq!(e.to_string(), *expected);
    }
    let huge = vec![b'#'; 64 * 1024 + 1];
    assert_eq!(SettingsFile::parse(&huge).unwrap_err().to_string(), "65537 bytes, over the 65536-byte limit");
    let long = format!("key = {}\n", "x".repeat(5000));
    assert!(SettingsFile::parse(long.as_bytes()).unwrap_err().to_string().contains("over 4096 characters"));
}

#[test]
fn bad_values_are_errors_naming_the_key_and_leave_the_settings_as_they_were() {
    let cases = [
        ("tonemap = filmic", "line 1: tonemap = filmic: not one of none, reinhard, aces, aces-narkowicz, agx, neutral"),
        ("exposure_ev = banana", "line 1: exposure_ev = banana: not a number in -64..=64"),
        ("exposure_ev = inf", "line 1: exposure_ev = inf: not a number in -64..=64"),
        ("exposure_ev = 100", "line 1: exposure_ev = 100: not a number in -64..=64"),
        ("\nenvironment.multiscatter = yes", "line 2: environment.multiscatter = yes: not true or false"),
        ("environment.skybox_blur = -0.5", "line 1: environment.skybox_blur = -0.5: not a number in 0..=1"),
        ("visibility = beckmann", "line 1: visibility = beckmann: not one of smith, schlick"),
        ("output = sideways", "line 1: output = sideways: not one of full, direct, indirect"),
        ("shadows.filter = pcss", "line 1: shadows.filter = pcss: not one of bilinear, tent"),
        ("shadows.cascades = 9", "line 1: shadows.cascades = 9: not a number in 1..=4"),
        ("shadows.enabled = maybe", "line 1: shadows.enabled = maybe: not true or false"),
    ];
    for (text, expected) in cases {
        // Each bad line sits below a good one, so the line number must be the bad line's.
        let file = SettingsFile::parse(format!("exposure_ev = 0.5\n{text}\n").as_bytes())
            .or_else(|_| SettingsFile::parse(format!("{text}\n").as_bytes()))
            .unwrap_or_else(|e| panic!("{text}: {e}"));
        let mut settings = non_default();
        let e = settings.read_settings(&file).expect_err(text);
        let expected = if text.starts_with("exposure_ev") { expected.to_string() } else { bump_line(expected) };
        assert_eq!(e.to_string(), expected, "{text}");
        assert_eq!(settings, non_default(), "{text}: nothing applied");
    }
    let file = SettingsFile::parse(b"light.color = 1,2\n").unwrap();
    assert_eq!(
        file.triple("light.color", 0.0..=10.0).unwrap_err().to_string(),
        "line 1: light.color = 1,2: not three comma-separated numbers in 0..=10"
    );
    assert_eq!(file.triple("absent", 0.0..=1.0), Ok(None));
}

/// "line N: …" as "line N+1: …" (the cases above sit below a first line).
fn bump_line(message: &str) -> String {
    let rest = message.strip_prefix("line ").unwrap();
    let (n, tail) = rest.split_once(':').unwrap();
    format!("line {}:{tail}", n.parse::<usize>().unwrap() + 1)
}

#[test]
fn a_file_on_disk_loads_and_a_bad_one_is_kept_aside_for_the_defaults() {
    let dir = scratch_dir("settings-file");
    let path = dir.join("nested/folder/viewer.conf");
    let _ = std::fs::remove_dir_all(dir.join("nested"));

    // None yet: the defaults, silently.
    let (file, warning) = load_or_default(&path);
    assert_eq!((file, warning), (SettingsFile::default(), None));

    // Saved (folders made), then read back.
    let mut file = SettingsFile::default();
    non_default().write_settings(&mut file);
    save(&path, &file.to_text("test")).unwrap();
    assert!(!path.with_file_name("viewer.conf.tmp").exists(), "the temporary file is renamed over");
    let (loaded, warning) = load_or_default(&path);
    assert_eq!(warning, None);
    let mut settings = RenderSettings::default();
    settings.read_settings(&loaded).unwrap();
    assert_eq!(settings, non_default());

    // Corrupt: the defaults, a warning naming the file and the line, the file kept beside it.
    std::fs::write(&path, b"tonemap = aces\nthis is not a setting\n").unwrap();
    let (loaded, warning) = load_or_default(&path);
    assert_eq!(loaded, SettingsFile::default());
    let warning = warning.expect("a warning");
    let kept = bad_path(&path);
    assert_eq!(
        warning,
        format!(
            "{}: line 2: 'this is not a setting' is not `key = value`; using the defaults (the file was kept as {})",
            path.display(),
            kept.display()
        )
    );
    assert!(!path.exists(), "moved aside, so the defaults written later do not overwrite it");
    assert_eq!(std::fs::read(&kept).unwrap(), b"tonemap = aces\nthis is not a setting\n");

    // Not a file, or too large: the defaults and a warning.
    std::fs::create_dir_all(&path).unwrap();
    let (_, warning) = load_or_default(&path);
    assert!(warning.unwrap().ends_with("is not a file; using the defaults"));
    std::fs::remove_dir(&path).unwrap();
    std::fs::write(&path, vec![b'#'; 100_000]).unwrap();
    let (_, warning) = load_or_default(&path);
    assert!(warning.unwrap().contains("100000 bytes, over the 65536-byte limit"));

    // A folder that cannot hold the file: save is an error naming it.
    let blocked = dir.join("blocked");
    std::fs::write(&blocked, b"a file, not a folder").unwrap();
    let e = save(&blocked.join("viewer.conf"), "x = 1\n").unwrap_err().to_string();
    assert!(e.starts_with(&blocked.display().to_string()), "{e}");
}
