//! Writes the seed corpora of the `cargo fuzz` targets (`fuzz/`), generated from the same small
//! valid files the tests use: `cargo run -p tests --example fuzz_seeds`, then
//! `cd fuzz && cargo fuzz run TARGET corpus/TARGET`.

use std::path::Path;

fn write(dir: &Path, target: &str, name: &str, bytes: &[u8]) -> std::io::Result<()> {
    let folder = dir.join(target);
    std::fs::create_dir_all(&folder)?;
    std::fs::write(folder.join(name), bytes)
}

fn main() -> std::io::Result<()> {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/corpus");
    let model = tests::samples::valid();
    write(&corpus, "gltf_json", "valid.gltf", &serde_json::to_vec_pretty(&model).unwrap())?;
    write(&corpus, "glb", "valid.glb", &tests::samples::valid_glb())?;

    let image = image::RgbaImage::from_fn(16, 12, |x, y| image::Rgba([(x * 16) as u8, (y * 16) as u8, 128, 255]));
    let mut png = Vec::new();
    image.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).unwrap();
    write(&corpus, "texture", "gradient.png", &png)?;
    let mut jpeg = Vec::new();
    image::DynamicImage::ImageRgba8(image)
        .to_rgb8()
        .write_to(&mut std::io::Cursor::new(&mut jpeg), image::ImageFormat::Jpeg)
        .unwrap();
    write(&corpus, "texture", "gradient.jpg", &jpeg)?;

    let pixels: Vec<image::Rgb<f32>> =
        (0..32 * 16).map(|i| image::Rgb([(i % 32) as f32 / 8.0, (i / 32) as f32 / 4.0, 0.5])).collect();
    let mut hdr = Vec::new();
    image::codecs::hdr::HdrEncoder::new(&mut hdr).encode(&pixels, 32, 16).unwrap();
    write(&corpus, "hdr", "gradient.hdr", &hdr)?;
    let exr_path = std::env::temp_dir().join("fuzz-seed.exr");
    exr::prelude::write_rgba_file(&exr_path, 32, 16, |x, y| (x as f32 / 8.0, y as f32 / 4.0, 0.5, 1.0))
        .map_err(std::io::Error::other)?;
    write(&corpus, "exr", "gradient.exr", &std::fs::read(&exr_path)?)?;

    // The cache target uses the same small settings (fuzz/fuzz_targets/ibl_cache.rs).
    let baked = tests::samples::small_bake();
    write(&corpus, "ibl_cache", "entry.bin", &engine::ibl::cache::encode(0x1234_5678_9ABC_DEF0, &baked))?;
    let mut settings = engine::settings_file::SettingsFile::default();
    engine::RenderSettings::default().write_settings(&mut settings);
    settings.set("light.color", "1,0.9,0.8");
    write(&corpus, "settings", "viewer.conf", settings.to_text("seed").as_bytes())?;
    println!("wrote seeds under {}", corpus.display());
    Ok(())
}
