//! The viewer's settings file: parsed, read into the render settings, written and parsed again;
//! what was written must read back the same.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Ok(file) = engine::settings_file::SettingsFile::parse(data) else { return };
    let mut settings = engine::RenderSettings::default();
    if settings.read_settings(&file).is_err() {
        return;
    }
    let mut written = engine::settings_file::SettingsFile::default();
    settings.write_settings(&mut written);
    let again = engine::settings_file::SettingsFile::parse(written.to_text("fuzz").as_bytes()).expect("own output parses");
    let mut read = engine::RenderSettings::default();
    read.read_settings(&again).expect("own output reads");
    assert_eq!(read, settings);
});
