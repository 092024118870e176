//! An IBL cache entry (the settings of `tests::samples::small_bake_settings`). The last 8 bytes are replaced by the checksum of the rest, so that inputs
//! reach the parser behind the checksum (a corrupt checksum is tested by the smoke test).
#![no_main]

use engine::ibl::IblSettings;
use engine::ibl::cache;

const KEY: u64 = 0x1234_5678_9ABC_DEF0;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let settings = IblSettings {
        specular_size: 4,
        specular_mips: 2,
        irradiance_size: 2,
        irradiance_source_size: 2,
        lut_size: 2,
        ..IblSettings::default()
    };
    let mut entry = data.to_vec();
    let body = entry.len().saturating_sub(8);
    let mut hasher = cache::Hasher::new();
    hasher.write(&entry[..body]);
    entry.truncate(body);
    entry.extend_from_slice(&hasher.finish().to_le_bytes());
    let _ = cache::decode(&entry, KEY, &settings);
});
