//! A bounded mutation smoke test of every parser of user data: valid seed files generated here
//! (a glTF model as JSON and as GLB, the PNG and JPEG images inside it, Radiance `.hdr`, OpenEXR,
//! an IBL cache entry, the viewer's settings file) are mutated with a fixed seed, a few thousand times per parser, and each
//! input must end in a value or a clean error: no panic, no input slower than a bound, no
//! allocation beyond the loaders' documented budgets. An input that fails is written to
//! `target/test-scratch/fuzz-smoke/` to become a regression test: the inputs in
//! `tests/fuzz-regressions/` (named `TARGET-what.bin` after the `cargo fuzz` target that found
//! them) run first, under the same bounds.

use std::ops::Range;
use std::path::Path;
use std::time::{Duration, Instant};

use engine::RenderSettings;
use engine::assets::environment::decode_hdr_image;
use engine::assets::gltf::parse_gltf;
use engine::ibl::cache;
use engine::settings_file::SettingsFile;
use serde_json::{Value, json};
use tests::counting::{Counting, peak_of};
use tests::samples::{bin, glb, small_bake, small_bake_settings, valid, valid_glb};
use tests::scratch_dir;

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// The most one input may allocate at once: the loaders allow a small file up to 2 GiB of
/// decoded images (`MIN_IMAGE_BUDGET`) or one 16384×8192 float panorama, plus their own working
/// memory.
const ALLOCATION_BOUND: usize = 5 << 30;
/// The longest one input may take. The slowest valid seed takes milliseconds; the slowest input
/// found so far (`fuzz-regressions/texture-large-jpeg-header.bin`, 687 bytes declaring an
/// 11280×9484 JPEG, which the budget allows) decodes in about 2 s.
const TIME_BOUND: Duration = Duration::from_secs(10);

/// xorshift64*: a fixed sequence for a fixed seed.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const INTERESTING: [u32; 10] = [0, 1, 2, 0x7F, 0x80, 0xFF, 0xFFFF, 0x7FFF_FFFF, 0x8000_0000, u32::MAX];

/// One to four byte-level mutations of `seed`, at positions inside `region`.
fn mutate(rng: &mut Rng, seed: &[u8], region: &Range<usize>) -> Vec<u8> {
    let mut out = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        let span = region.end.min(out.len()).saturating_sub(region.start);
        if span == 0 {
            break;
        }
        let at = region.start + rng.below(span);
        match rng.below(7) {
            0 => out[at] ^= 1 << rng.below(8),
            1 => out[at] = INTERESTING[rng.below(INTERESTING.len())] as u8,
            2 => out[at] = rng.next() as u8,
            3 => {
                let value = INTERESTING[rng.below(INTERESTING.len())].to_le_bytes();
                let end = (at + 4).min(out.len());
                out[at..end].copy_from_slice(&value[..end - at]);
            }
            4 => {
                let len = (1 + rng.below(16)).min(out.len() - at);
                out.drain(at..at + len);
            }
            5 => {
                let len = (1 + rng.below(16)).min(out.len() - at);
                let copy: Vec<u8> = out[at..at + len].to_vec();
                out.splice(at..at, copy);
            }
            _ => out.truncate(at),
        }
    }
    out
}

/// One to three structural mutations of a JSON document: a value somewhere replaced by an
/// interesting one, or removed.
fn mutate_json(rng: &mut Rng, seed: &Value) -> Value {
    fn paths(value: &Value, at: String, out: &mut Vec<String>) {
        match value {
            Value::Object(map) => map.iter().for_each(|(k, v)| paths(v, format!("{at}/{k}"), out)),
            Value::Array(items) => items.iter().enumerate().for_each(|(i, v)| paths(v, format!("{at}/{i}"), out)),
            _ => {}
        }
        out.push(at);
    }
    let mut doc = seed.clone();
    for _ in 0..1 + rng.below(3) {
        let mut all = Vec::new();
        paths(&doc, String::new(), &mut all);
        let pointer = all[rng.below(all.len())].clone();
        let replacement = match rng.below(12) {
            0 => json!(0),
            1 => json!(-1),
            2 => json!(u32::MAX),
            3 => json!(u64::MAX),
            4 => json!(1e300),
            5 => json!(2.5),
            6 => json!("x"),
            7 => json!([]),
            8 => json!({}),
            9 => json!(null),
            10 => json!(rng.below(8)),
            _ => Value::Bool(true),
        };
        if pointer.is_empty() {
            continue;
        }
        let (parent, key) = pointer.rsplit_once('/').unwrap_or(("", &pointer));
        let Some(container) = doc.pointer_mut(parent) else { continue };
        match container {
            Value::Object(map) if rng.below(4) == 0 => {
                map.remove(key);
            }
            Value::Object(map) => {
                map.insert(key.to_string(), replacement);
            }
            Value::Array(items) => {
                if let Ok(i) = key.parse::<usize>()
                    && i < items.len()
                {
                    items[i] = replacement;
                }
            }
            _ => {}
        }
    }
    doc
}

/// Feeds `count` inputs from `next` to `parse`; returns how many parsed and how many were errors,
/// and the failures (panics, slow or oversized inputs), each written to the scratch folder.
fn campaign(
    name: &str,
    count: usize,
    mut next: impl FnMut(&mut Rng) -> Vec<u8>,
    parse: impl Fn(&[u8]) -> bool,
) -> Vec<String> {
    let dir = scratch_dir("fuzz-smoke");
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15 ^ name.len() as u64);
    let (mut ok, mut errors, mut failures) = (0, 0, Vec::new());
    let mut slowest = Duration::ZERO;
    for i in 0..count {
        let input = next(&mut rng);
        let start = Instant::now();
        let (result, peak) = peak_of(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| parse(&input))));
        let took = start.elapsed();
        slowest = slowest.max(took);
        let failure = match result {
            Err(_) => Some("panicked"),
            Ok(_) if took > TIME_BOUND => Some("was too slow"),
            Ok(_) if peak > ALLOCATION_BOUND => Some("allocated too much"),
            Ok(true) => {
                ok += 1;
                None
            }
            Ok(false) => {
                errors += 1;
                None
            }
        };
        if let Some(what) = failure {
            let saved = dir.join(format!("{name}-{i}.bin"));
            std::fs::write(&saved, &input).unwrap();
            failures.push(format!("{name} input {i} {what} ({took:?}, {peak} bytes): {}", saved.display()));
        }
    }
    eprintln!("{name}: {count} inputs, {ok} parsed, {errors} errors, slowest {slowest:?}");
    failures
}

/// Writes `bytes` to the campaign's scratch file and loads it as a model.
fn load_model_file(path: &Path, bytes: &[u8]) -> bool {
    std::fs::write(path, bytes).unwrap();
    parse_gltf(path, None).is_ok()
}

/// The valid model as a GLB whose image sits in the BIN chunk (a bufferView): returns the file
/// and where the image's bytes are in it.
fn glb_with_image(image: &[u8], mime: &str) -> (Vec<u8>, Range<usize>) {
    let mut payload = bin();
    let offset = payload.len();
    payload.extend_from_slice(image);
    let mut model = valid();
    model["buffers"][0] = json!({"byteLength": payload.len()});
    model["bufferViews"]
        .as_array_mut()
        .unwrap()
        .push(json!({"buffer": 0, "byteOffset": offset, "byteLength": image.len()}));
    model["images"][0] = json!({"bufferView": 4, "mimeType": mime});
    let file = glb(&model, &payload);
    // The BIN chunk's data is the file's last bytes (padded to 4).
    let padded = payload.len().div_ceil(4) * 4;
    let start = file.len() - padded + offset;
    (file, start..start + image.len())
}

fn encoded(image: &image::RgbaImage, format: image::ImageFormat) -> Vec<u8> {
    let mut out = Vec::new();
    let rgb = image::DynamicImage::ImageRgba8(image.clone()).to_rgb8();
    match format {
        image::ImageFormat::Jpeg => rgb.write_to(&mut std::io::Cursor::new(&mut out), format).unwrap(),
        _ => image.write_to(&mut std::io::Cursor::new(&mut out), format).unwrap(),
    }
    out
}

fn gradient(width: u32, height: u32) -> image::RgbaImage {
    image::RgbaImage::from_fn(width, height, |x, y| image::Rgba([(x * 16) as u8, (y * 16) as u8, 128, 255]))
}

/// Runs `input` through the parser of `target` (a `cargo fuzz` target's name).
fn parse_as(target: &str, input: &[u8], dir: &Path) -> bool {
    match target {
        "gltf_json" => load_model_file(&dir.join("regression.gltf"), input),
        "glb" => load_model_file(&dir.join("regression.glb"), input),
        "texture" => load_model_file(&dir.join("regression.glb"), &glb_with_image(input, "image/png").0),
        "hdr" => decode_hdr_image(&dir.join("regression.hdr"), input).is_ok(),
        "exr" => decode_hdr_image(&dir.join("regression.exr"), input).is_ok(),
        "settings" => SettingsFile::parse(input).is_ok_and(|f| RenderSettings::default().read_settings(&f).is_ok()),
        other => panic!("no parser for regression target {other}"),
    }
}

#[test]
fn every_parser_survives_mutated_inputs() {
    let dir = scratch_dir("fuzz-smoke");
    let mut failures = Vec::new();

    // What the fuzzers found, each under the same bounds as the mutated inputs.
    let regressions = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz-regressions");
    let mut found: Vec<_> = std::fs::read_dir(&regressions)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "bin"))
        .collect();
    found.sort();
    assert!(!found.is_empty(), "no regression inputs in {}", regressions.display());
    for path in found {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let target = name.split('-').next().unwrap().to_string();
        let input = std::fs::read(&path).unwrap();
        failures.extend(campaign(&format!("regression {name}"), 1, |_| input.clone(), |b| parse_as(&target, b, &dir)));
    }

    // glTF JSON: bytes, and values in the document's structure.
    let model_path = dir.join("input.gltf");
    let json_seed = serde_json::to_vec(&valid()).unwrap();
    failures.extend(campaign(
        "gltf-json-bytes",
        1500,
        |rng| mutate(rng, &json_seed, &(0..json_seed.len())),
        |b| load_model_file(&model_path, b),
    ));
    let document = valid();
    failures.extend(campaign(
        "gltf-json-values",
        3000,
        |rng| serde_json::to_vec(&mutate_json(rng, &document)).unwrap(),
        |b| load_model_file(&model_path, b),
    ));

    // Animated, skinned and morphed files: the animation, skin and morph-target readers.
    for (name, seed) in [
        ("skin", engine::assets::samples::simple_skin(true)),
        ("morph", engine::assets::samples::simple_morph()),
        ("tentacle", engine::assets::samples::tentacle()),
    ] {
        assert!(load_model_file(&model_path, &seed), "the {name} seed loads");
        let document: Value = serde_json::from_slice(&seed).unwrap();
        failures.extend(campaign(
            &format!("gltf-animated-{name}"),
            1000,
            |rng| serde_json::to_vec(&mutate_json(rng, &document)).unwrap(),
            |b| load_model_file(&model_path, b),
        ));
    }

    // The GLB container, anywhere in the file.
    let glb_path = dir.join("input.glb");
    let glb_seed = valid_glb();
    failures.extend(campaign(
        "glb",
        3000,
        |rng| mutate(rng, &glb_seed, &(0..glb_seed.len())),
        |b| load_model_file(&glb_path, b),
    ));

    // PNG and JPEG through the texture path: only the image's bytes inside the GLB change.
    for (name, format, mime) in
        [("png", image::ImageFormat::Png, "image/png"), ("jpeg", image::ImageFormat::Jpeg, "image/jpeg")]
    {
        let (seed, region) = glb_with_image(&encoded(&gradient(16, 12), format), mime);
        assert!(load_model_file(&glb_path, &seed), "the {name} seed loads");
        failures.extend(campaign(
            &format!("texture-{name}"),
            2000,
            |rng| mutate(rng, &seed, &region),
            |b| load_model_file(&glb_path, b),
        ));
    }

    // Radiance .hdr and OpenEXR panoramas.
    let pixels: Vec<image::Rgb<f32>> =
        (0..32 * 16).map(|i| image::Rgb([(i % 32) as f32 / 8.0, (i / 32) as f32 / 4.0, 0.5])).collect();
    let mut hdr_seed = Vec::new();
    image::codecs::hdr::HdrEncoder::new(&mut hdr_seed).encode(&pixels, 32, 16).unwrap();
    let hdr_path = dir.join("input.hdr");
    assert!(decode_hdr_image(&hdr_path, &hdr_seed).is_ok(), "the .hdr seed decodes");
    failures.extend(campaign(
        "hdr",
        2500,
        |rng| mutate(rng, &hdr_seed, &(0..hdr_seed.len())),
        |b| decode_hdr_image(&hdr_path, b).is_ok(),
    ));
    let exr_path = dir.join("input.exr");
    exr::prelude::write_rgba_file(&exr_path, 32, 16, |x, y| (x as f32 / 8.0, y as f32 / 4.0, 0.5, 1.0)).unwrap();
    let exr_seed = std::fs::read(&exr_path).unwrap();
    assert!(decode_hdr_image(&exr_path, &exr_seed).is_ok(), "the .exr seed decodes");
    failures.extend(campaign(
        "exr",
        2500,
        |rng| mutate(rng, &exr_seed, &(0..exr_seed.len())),
        |b| decode_hdr_image(&exr_path, b).is_ok(),
    ));

    // IBL cache entries: as they come (the checksum catches most), and with the checksum made
    // right again so that the parser behind it is reached.
    let (settings, baked) = (small_bake_settings(), small_bake());
    let key = 0x1234_5678_9ABC_DEF0;
    let entry = cache::encode(key, &baked);
    assert_eq!(cache::decode(&entry, key, &settings).as_ref(), Ok(&baked), "the cache seed decodes");
    failures.extend(campaign(
        "ibl-cache",
        1500,
        |rng| mutate(rng, &entry, &(0..entry.len())),
        |b| cache::decode(b, key, &settings).is_ok(),
    ));
    let body = entry.len() - 8;
    failures.extend(campaign(
        "ibl-cache-checksummed",
        2500,
        |rng| {
            let mut input = mutate(rng, &entry[..body], &(0..body));
            let mut hasher = cache::Hasher::new();
            hasher.write(&input);
            input.extend_from_slice(&hasher.finish().to_le_bytes());
            input
        },
        |b| cache::decode(b, key, &settings).is_ok(),
    ));

    // The viewer's settings file: parsed and read into the render settings, and what the
    // settings write must read back the same.
    let mut file = SettingsFile::default();
    let settings = RenderSettings { exposure_ev: -1.5, ..Default::default() };
    settings.write_settings(&mut file);
    file.set("light.color", "1,0.9,0.8");
    let seed = file.to_text("viewer settings").into_bytes();
    failures.extend(campaign(
        "settings",
        2500,
        |rng| mutate(rng, &seed, &(0..seed.len())),
        |b| {
            let Ok(file) = SettingsFile::parse(b) else { return false };
            let mut settings = RenderSettings::default();
            if settings.read_settings(&file).is_err() {
                return false;
            }
            let mut written = SettingsFile::default();
            settings.write_settings(&mut written);
            let again = SettingsFile::parse(written.to_text("again").as_bytes()).expect("own output parses");
            let mut read = RenderSettings::default();
            read.read_settings(&again).expect("own output reads");
            assert_eq!(read, settings, "a round trip changed the settings");
            true
        },
    ));

    assert!(failures.is_empty(), "{} failing inputs:\n{}", failures.len(), failures.join("\n"));
}
