//! A Radiance `.hdr` panorama through the environment reader.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = engine::assets::environment::decode_hdr_image(std::path::Path::new("input.hdr"), data);
});
