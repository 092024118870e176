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

    // The cache target's settings (see fuzz/fuzz_targets/ibl_cache.rs): 4² specular with 2 mips,
    // 2² irradiance, 2² LUT.
    let settings = engine::IblSettings {
        specular_size: 4,
        specular_mips: 2,
        irradiance_size: 2,
        irradiance_source_size: 2,
        lut_size: 2,
        ..engine::IblSettings::default()
    };
    let texels = |n: usize| vec![0x3C00u16; n];
    let baked = engine::ibl::BakedIbl {
        settings,
        specular: vec![texels(6 * 4 * 16), texels(6 * 4 * 4)],
        irradiance: texels(6 * 4 * 4),
        lut: texels(4 * 4),
        sh: [[0.1; 3]; 9],
        procedural_sky: false,
        radiance_scale: 1.0,
    };
    write(&corpus, "ibl_cache", "entry.bin", &engine::ibl::cache::encode(0x1234_5678_9ABC_DEF0, &baked))?;
    println!("wrote seeds under {}", corpus.display());
    Ok(())
}
