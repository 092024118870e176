//! A corpus of malformed glTF files, generated here from one small valid model: each must give a
//! clear error naming the file and the place in it, never a panic, a hang or a huge allocation.
//! And the files the specification allows that a strict reader refuses: each must load.
//! Runs in the debug profile, where the `gltf` crate's own debug assertions are live.

use std::path::{Path, PathBuf};

use engine::assets::gltf::parse_gltf;
use serde_json::{Value, json};
use tests::samples::{bin, data_uri, glb, png_2x2, valid, valid_glb};
use tests::scratch_dir;

/// Sets `pointer` (a JSON pointer; the last key may be new) in a copy of the valid model.
fn with(pointer: &str, value: Value) -> Value {
    let mut model = valid();
    let (parent, key) = pointer.rsplit_once('/').unwrap();
    let target = if parent.is_empty() { &mut model } else { model.pointer_mut(parent).unwrap() };
    match target {
        Value::Object(map) => {
            map.insert(key.to_string(), value);
        }
        Value::Array(items) => items[key.parse::<usize>().unwrap()] = value,
        _ => panic!("{pointer}: parent is not a container"),
    }
    model
}

enum Case {
    Json(Value),
    Bytes(&'static str, Vec<u8>),
}

fn check(dir: &Path, name: &str, case: Case, expect: &str) {
    let path: PathBuf = match case {
        Case::Json(v) => {
            let p = dir.join(format!("{name}.gltf"));
            std::fs::write(&p, serde_json::to_vec(&v).unwrap()).unwrap();
            p
        }
        Case::Bytes(ext, bytes) => {
            let p = dir.join(format!("{name}.{ext}"));
            std::fs::write(&p, bytes).unwrap();
            p
        }
    };
    let result = std::panic::catch_unwind(|| parse_gltf(&path, None));
    match result {
        Err(_) => panic!("{name}: the loader panicked"),
        Ok(Ok(_)) => panic!("{name}: loaded without an error"),
        Ok(Err(e)) => {
            assert_eq!(e.file, path, "{name}: error names the file");
            let text = e.to_string();
            assert!(text.contains(expect), "{name}: expected '{expect}' in: {text}");
            assert!(text.starts_with(&path.display().to_string()), "{name}: {text}");
        }
    }
}

#[test]
fn the_valid_base_models_load() {
    let dir = scratch_dir("gltf-valid");
    let p = dir.join("valid.gltf");
    std::fs::write(&p, serde_json::to_vec(&valid()).unwrap()).unwrap();
    let data = parse_gltf(&p, None).unwrap();
    assert_eq!((data.nodes.len(), data.primitives.len(), data.images.len()), (2, 1, 1));
    assert_eq!(data.primitives[0].mesh.indices, vec![0, 1, 2]);
    assert_eq!(data.images[0].rgba8[..4], [200, 100, 50, 255]);
    let g = dir.join("valid.glb");
    std::fs::write(&g, valid_glb()).unwrap();
    assert_eq!(parse_gltf(&g, None).unwrap().primitives.len(), 1);
}

#[test]
fn jpeg_images_decode_to_the_same_texels_as_the_image_crate() {
    // Colour (YCbCr) and grey JPEGs take the decoder's direct RGBA path: same texels as the
    // `image` crate's decode, opaque alpha.
    let dir = scratch_dir("gltf-jpeg");
    let colour = image::RgbImage::from_fn(24, 16, |x, y| image::Rgb([(x * 10) as u8, (y * 15) as u8, 128]));
    let grey = image::GrayImage::from_fn(24, 16, |x, y| image::Luma([(x * 5 + y * 7) as u8]));
    for (name, image) in [("colour", image::DynamicImage::from(colour)), ("grey", image::DynamicImage::from(grey))] {
        let mut jpeg = Vec::new();
        image.write_to(&mut std::io::Cursor::new(&mut jpeg), image::ImageFormat::Jpeg).unwrap();
        let p = dir.join(format!("{name}.gltf"));
        let model = with("/images/0", json!({"uri": data_uri("image/jpeg", &jpeg)}));
        std::fs::write(&p, serde_json::to_vec(&model).unwrap()).unwrap();
        let data = parse_gltf(&p, None).unwrap_or_else(|e| panic!("{name}: {e}"));
        let expected = image::load_from_memory(&jpeg).unwrap().to_rgba8();
        assert_eq!((data.images[0].width, data.images[0].height), (24, 16), "{name}");
        assert!(data.images[0].rgba8 == expected.as_raw()[..], "{name}: texels differ from the image crate's");
    }
}

#[test]
fn truncated_and_corrupt_glb_files_are_errors() {
    let dir = scratch_dir("gltf-malformed-glb");
    let good = valid_glb();
    let mut n = 0;
    for cut in
        [0, 3, 4, 8, 11, 12, 15, 19, 20, 21, 40, good.len() / 2, good.len() - 108, good.len() - 100, good.len() - 1]
    {
        check(&dir, &format!("truncated-{cut}"), Case::Bytes("glb", good[..cut].to_vec()), "");
        n += 1;
    }
    let patch = |offset: usize, bytes: &[u8]| {
        let mut g = good.clone();
        g[offset..offset + bytes.len()].copy_from_slice(bytes);
        g
    };
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("bad-magic", patch(0, b"glTX"), "JSON"),
        ("version-1", patch(4, &1u32.to_le_bytes()), "version 1"),
        ("length-past-end", patch(8, &(good.len() as u32 + 100).to_le_bytes()), "declares"),
        ("chunk-length-overflow", patch(12, &u32::MAX.to_le_bytes()), "runs past the end"),
        ("first-chunk-not-json", patch(16, &0x004E4942u32.to_le_bytes()), "not JSON"),
        ("json-garbage", patch(20, b"#!garbage"), "JSON"),
        ("bin-chunk-truncated-length", patch(good.len() - 112, &200u32.to_le_bytes()), "GLB chunk 1"),
    ];
    for (name, bytes, expect) in cases {
        check(&dir, name, Case::Bytes("glb", bytes), expect);
        n += 1;
    }
    // A GLB whose buffer has no BIN chunk to point at.
    let mut model = valid();
    model["buffers"][0] = json!({"byteLength": 104});
    let mut json_only = glb(&model, &[]);
    json_only.truncate(json_only.len() - 8);
    let len = json_only.len() as u32;
    json_only[8..12].copy_from_slice(&len.to_le_bytes());
    check(&dir, "no-bin-chunk", Case::Bytes("glb", json_only), "no GLB BIN chunk");
    n += 1;
    assert!(n >= 20);
}

#[test]
fn malformed_json_models_are_errors_naming_the_place() {
    let dir = scratch_dir("gltf-malformed-json");
    std::fs::write(dir.join("real.bin"), bin()).unwrap();
    let png = png_2x2();
    // A PNG whose header declares 100000 x 100000 pixels.
    let mut huge_png = png.clone();
    huge_png[16..20].copy_from_slice(&100_000u32.to_be_bytes());
    huge_png[20..24].copy_from_slice(&100_000u32.to_be_bytes());
    let mut sparse = valid();
    sparse["accessors"][0]["sparse"] =
        json!({"count": 5, "indices": {"bufferView": 3, "componentType": 5123}, "values": {"bufferView": 0}});
    let mut sparse_index = valid();
    sparse_index["accessors"][0]["sparse"] = json!({"count": 1, "indices": {"bufferView": 3, "byteOffset": 4, "componentType": 5123}, "values": {"bufferView": 0}});
    let mut sparse_index_data = bin();
    sparse_index_data[100..102].copy_from_slice(&7u16.to_le_bytes());
    sparse_index["buffers"][0]["uri"] = json!(data_uri("application/octet-stream", &sparse_index_data));
    let mut nan = bin();
    nan[4..8].copy_from_slice(&f32::NAN.to_le_bytes());
    let mut inf = bin();
    inf[12..16].copy_from_slice(&f32::INFINITY.to_le_bytes());
    let mut bad_index = bin();
    bad_index[98..100].copy_from_slice(&3u16.to_le_bytes());
    let with_bin = |data: &[u8]| with("/buffers/0/uri", json!(data_uri("application/octet-stream", data)));
    let mut cycle = valid();
    cycle["nodes"][1]["children"] = json!([0]);
    let mut two_parents = valid();
    two_parents["nodes"] = json!([{"mesh": 0, "children": [2]}, {"children": [2]}, {}]);
    two_parents["scenes"][0]["nodes"] = json!([0, 1]);
    let mut no_position = valid();
    no_position["meshes"][0]["primitives"][0]["attributes"] = json!({"NORMAL": 1});
    let mut light = valid();
    light["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    light["nodes"][1]["extensions"] = json!({"KHR_lights_punctual": {"light": 3}});

    // 1000 primitives re-reading one 87k-vertex accessor of a 1 MiB buffer: gigabytes if unchecked.
    let mut explode = valid();
    let big = vec![0u8; 1 << 20];
    explode["buffers"] = json!([{"byteLength": big.len(), "uri": data_uri("application/octet-stream", &big)}]);
    explode["bufferViews"] = json!([{"buffer": 0, "byteLength": big.len()}]);
    explode["accessors"] = json!([{"bufferView": 0, "componentType": 5126, "count": big.len() / 12, "type": "VEC3"}]);
    explode["meshes"] = json!([{"primitives": vec![json!({"attributes": {"POSITION": 0}}); 1000]}]);
    // A second buffer without a URI that the UVs are read from (one nothing reads is valid).
    let mut second_bin = valid();
    second_bin["buffers"] =
        json!([{"byteLength": 104, "uri": data_uri("application/octet-stream", &bin())}, {"byteLength": 4}]);
    second_bin["bufferViews"][2]["buffer"] = json!(1);

    let cases: Vec<(&str, Case, &str)> = vec![
        ("empty", Case::Bytes("gltf", vec![]), "JSON"),
        ("geometry-explosion", Case::Json(explode), "more memory than the file's size justifies"),
        ("second-buffer-without-uri", Case::Json(second_bin), "only buffers[0]"),
        (
            "image-zero-width",
            Case::Json(with(
                "/images/0/uri",
                json!(data_uri("image/vnd.radiance", b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 2 +X 0\n")),
            )),
            "cannot decode image",
        ),
        ("not-json", Case::Bytes("gltf", b"hello, world".to_vec()), "JSON"),
        ("json-array", Case::Bytes("gltf", b"[1, 2, 3]".to_vec()), "JSON"),
        ("truncated-json", Case::Bytes("gltf", serde_json::to_vec(&valid()).unwrap()[..200].to_vec()), "JSON"),
        ("count-zero", Case::Json(with("/accessors/0/count", json!(0))), "accessors[0]: count is 0"),
        ("count-huge", Case::Json(with("/accessors/0/count", json!(u64::MAX))), "accessors[0]"),
        ("count-overflowing-stride", Case::Json(with("/accessors/1/count", json!(1u64 << 62))), "accessors[1]"),
        ("count-past-view", Case::Json(with("/accessors/0/count", json!(4))), "exceeds bufferViews[0]"),
        ("accessor-offset-past-view", Case::Json(with("/accessors/0/byteOffset", json!(32))), "exceeds bufferViews[0]"),
        (
            "accessor-missing-view",
            Case::Json(with("/accessors/0/bufferView", json!(99))),
            "bufferView 99 does not exist",
        ),
        (
            "accessor-no-data",
            Case::Json(with("/accessors/0", json!({"componentType": 5126, "count": 3, "type": "VEC3"}))),
            "no data",
        ),
        ("component-type-invalid", Case::Json(with("/accessors/0/componentType", json!(5000))), ""),
        ("type-invalid", Case::Json(with("/accessors/0/type", json!("VEC7"))), ""),
        ("position-wrong-type", Case::Json(with("/accessors/0/type", json!("VEC2"))), "POSITION needs"),
        ("indices-float", Case::Json(with("/accessors/3/componentType", json!(5126))), "unsigned"),
        ("view-past-buffer", Case::Json(with("/bufferViews/0/byteLength", json!(1000))), "exceeds buffers[0]"),
        ("view-offset-huge", Case::Json(with("/bufferViews/1/byteOffset", json!(u64::MAX - 4))), "bufferViews[1]"),
        ("view-missing-buffer", Case::Json(with("/bufferViews/0/buffer", json!(5))), "buffer 5 does not exist"),
        ("stride-too-small", Case::Json(with("/bufferViews/0/byteStride", json!(4))), "smaller than"),
        ("stride-not-multiple-of-4", Case::Json(with("/bufferViews/0/byteStride", json!(14))), "multiple of 4"),
        ("stride-too-large", Case::Json(with("/bufferViews/0/byteStride", json!(256))), ""),
        ("buffer-shorter-than-declared", Case::Json(with("/buffers/0/byteLength", json!(100000))), "byteLength 100000"),
        ("buffer-missing-file", Case::Json(with("/buffers/0/uri", json!("missing.bin"))), "missing.bin"),
        ("buffer-parent-dir", Case::Json(with("/buffers/0/uri", json!("../real.bin"))), "leaves the model's folder"),
        (
            "buffer-nested-parent-dir",
            Case::Json(with("/buffers/0/uri", json!("a/../../real.bin"))),
            "leaves the model's folder",
        ),
        ("buffer-absolute", Case::Json(with("/buffers/0/uri", json!("/etc/passwd"))), "leaves the model's folder"),
        ("buffer-file-scheme", Case::Json(with("/buffers/0/uri", json!("file:///etc/passwd"))), "scheme"),
        ("buffer-http", Case::Json(with("/buffers/0/uri", json!("http://example.com/a.bin"))), "scheme"),
        ("buffer-percent-garbage", Case::Json(with("/buffers/0/uri", json!("%FF%FE.bin"))), "UTF-8"),
        (
            "buffer-percent-escape",
            Case::Json(with("/buffers/0/uri", json!("%2E%2E/real.bin"))),
            "leaves the model's folder",
        ),
        ("buffer-empty-uri", Case::Json(with("/buffers/0/uri", json!(""))), "empty URI"),
        ("buffer-folder", Case::Json(with("/buffers/0/uri", json!("."))), "not a file"),
        (
            "data-uri-bad-base64",
            Case::Json(with("/buffers/0/uri", json!("data:application/octet-stream;base64,@@@@"))),
            "base64",
        ),
        ("data-uri-not-base64", Case::Json(with("/buffers/0/uri", json!("data:text/plain,hello"))), "not base64"),
        ("data-uri-no-comma", Case::Json(with("/buffers/0/uri", json!("data:application/octet-stream;base64"))), "','"),
        ("node-cycle", Case::Json(cycle), "reached twice"),
        ("node-two-parents", Case::Json(two_parents), "reached twice"),
        ("node-self-child", Case::Json(with("/nodes/1/children", json!([1]))), "reached twice"),
        ("scene-missing-node", Case::Json(with("/scenes/0/nodes", json!([7]))), "node 7 does not exist"),
        ("scene-missing", Case::Json(with("/scene", json!(3))), "scene 3 does not exist"),
        ("node-missing-mesh", Case::Json(with("/nodes/0/mesh", json!(4))), "mesh 4 does not exist"),
        ("node-missing-camera", Case::Json(with("/nodes/1/camera", json!(2))), "camera 2 does not exist"),
        ("node-missing-light", Case::Json(light), "light 3 does not exist"),
        ("primitive-no-position", Case::Json(no_position), "no POSITION"),
        ("index-past-vertices", Case::Json(with_bin(&bad_index)), "index 3 is past the 3 vertices"),
        ("nan-position", Case::Json(with_bin(&nan)), "non-finite position"),
        ("inf-position", Case::Json(with_bin(&inf)), "non-finite position"),
        ("indices-not-triangles", Case::Json(with("/accessors/3/count", json!(2))), "multiple of 3"),
        ("normal-count-mismatch", Case::Json(with("/accessors/1/count", json!(2))), "POSITION has 3"),
        ("primitive-mode-invalid", Case::Json(with("/meshes/0/primitives/0/mode", json!(9))), ""),
        (
            "material-missing",
            Case::Json(with("/meshes/0/primitives/0/material", json!(8))),
            "material 8 does not exist",
        ),
        (
            "texture-missing",
            Case::Json(with("/materials/0/pbrMetallicRoughness/baseColorTexture/index", json!(6))),
            "texture 6 does not exist",
        ),
        ("image-missing", Case::Json(with("/textures/0/source", json!(9))), "image 9 does not exist"),
        ("image-file-missing", Case::Json(with("/images/0/uri", json!("nope.png"))), "nope.png"),
        (
            "image-garbage",
            Case::Json(with("/images/0/uri", json!(data_uri("image/png", b"not an image at all")))),
            "cannot decode image",
        ),
        (
            "image-huge-dimensions",
            Case::Json(with("/images/0/uri", json!(data_uri("image/png", &huge_png)))),
            "cannot decode image",
        ),
        (
            "image-truncated",
            Case::Json(with("/images/0/uri", json!(data_uri("image/png", &png[..png.len() / 2])))),
            "cannot decode image",
        ),
        (
            "image-view-missing",
            Case::Json(with("/images/0", json!({"bufferView": 40, "mimeType": "image/png"}))),
            "bufferView 40",
        ),
        ("image-no-source", Case::Json(with("/images/0", json!({}))), "neither uri nor bufferView"),
        (
            "required-extension",
            Case::Json(with("/extensionsRequired", json!(["KHR_draco_mesh_compression"]))),
            "KHR_draco_mesh_compression",
        ),
        ("sparse-count-too-large", Case::Json(sparse), "sparse: count 5"),
        ("sparse-index-past-count", Case::Json(sparse_index), "index 7 is past count 3"),
    ];
    let n = cases.len();
    for (name, case, expect) in cases {
        check(&dir, name, case, expect);
    }
    assert!(n >= 60, "{n} cases");
}

#[test]
fn adversarial_but_valid_meshes_load_with_bounded_work() {
    // A fan of 20000 triangles around one vertex, normal-mapped without tangents: MikkTSpace's
    // recursion per shared corner would overflow the stack, so these get per-face tangents.
    let dir = scratch_dir("gltf-adversarial");
    let n = 20_000usize;
    let mut data = Vec::new();
    let mut positions = vec![[0.0f32, 0.0, 0.0]];
    for i in 0..=n {
        let a = i as f32 / n as f32 * std::f32::consts::TAU;
        positions.push([a.cos(), a.sin(), 0.0]);
    }
    for p in &positions {
        p.iter().for_each(|v| data.extend(v.to_le_bytes()));
    }
    let uv_offset = data.len();
    for p in &positions {
        [p[0] * 0.5 + 0.5, 0.5 - p[1] * 0.5].iter().for_each(|v| data.extend(v.to_le_bytes()));
    }
    let count = positions.len();
    let mut model = valid();
    model["buffers"] = json!([{"byteLength": data.len(), "uri": data_uri("application/octet-stream", &data)}]);
    model["bufferViews"] = json!([
        {"buffer": 0, "byteOffset": 0, "byteLength": uv_offset},
        {"buffer": 0, "byteOffset": uv_offset, "byteLength": data.len() - uv_offset}
    ]);
    model["accessors"] = json!([
        {"bufferView": 0, "componentType": 5126, "count": count, "type": "VEC3"},
        {"bufferView": 1, "componentType": 5126, "count": count, "type": "VEC2"}
    ]);
    model["meshes"] =
        json!([{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "mode": 6, "material": 0}]}]);
    model["materials"] = json!([{"normalTexture": {"index": 0}}]);
    let path = dir.join("fan.gltf");
    std::fs::write(&path, serde_json::to_vec(&model).unwrap()).unwrap();
    let parsed = parse_gltf(&path, None).unwrap_or_else(|e| panic!("{e}"));
    let mesh = &parsed.primitives[0].mesh;
    assert_eq!(mesh.indices.len(), n * 3);
    assert!(mesh.vertices.iter().all(|v| {
        let t = glam::Vec3::from_slice(&v.tangent[..3]);
        (t.length() - 1.0).abs() < 1e-3 && v.tangent[3].abs() == 1.0
    }));
}

// ---- valid files a strict reader refuses ------------------------------------------------------

/// Warnings logged while the tests run, so that each case can find the ones naming its file.
struct Capture;

static LOGGED: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());

impl log::Log for Capture {
    fn enabled(&self, metadata: &log::Metadata) -> bool {
        metadata.level() <= log::Level::Warn
    }
    fn log(&self, record: &log::Record) {
        if self.enabled(record.metadata()) {
            LOGGED.lock().unwrap().push(record.args().to_string());
        }
    }
    fn flush(&self) {}
}

fn warnings_about(file: &Path) -> Vec<String> {
    let name = file.display().to_string();
    LOGGED.lock().unwrap().iter().filter(|w| w.contains(&name)).cloned().collect()
}

/// Rewrites every number of `value` that is an integer as a float (`3` becomes `3.0`).
fn integers_as_floats(value: &mut Value) {
    match value {
        Value::Number(n) if n.is_u64() || n.is_i64() => *value = json!(n.as_f64().unwrap()),
        Value::Array(items) => items.iter_mut().for_each(integers_as_floats),
        Value::Object(map) => map.values_mut().for_each(integers_as_floats),
        _ => {}
    }
}

#[test]
fn files_the_specification_allows_load_with_a_warning_where_something_is_left_out() {
    static CAPTURE: Capture = Capture;
    if log::set_logger(&CAPTURE).is_ok() {
        log::set_max_level(log::LevelFilter::Warn);
    }
    let dir = scratch_dir("gltf-valid-but-strict");

    let mut sourceless = valid();
    sourceless["textures"][0] = json!({"sampler": 0});
    let mut scene_without_nodes = valid();
    scene_without_nodes["scenes"][0] = json!({"name": "empty"});
    let mut no_scene = valid();
    no_scene.as_object_mut().unwrap().remove("scene");
    no_scene.as_object_mut().unwrap().remove("scenes");
    // A KHR_animation_pointer channel: its target has no node.
    let mut pointer_animation = valid();
    pointer_animation["extensionsUsed"] = json!(["KHR_animation_pointer"]);
    pointer_animation["animations"] = json!([{
        "channels": [{"sampler": 0, "target": {"path": "pointer",
            "extensions": {"KHR_animation_pointer": {"pointer": "/nodes/1/translation"}}}}],
        "samplers": [{"input": 0, "output": 0}]
    }]);
    let mut odd_extras = valid();
    odd_extras["extras"] = json!(5);
    odd_extras["nodes"][0]["extras"] = json!("a string");
    odd_extras["materials"][0]["extras"] = json!([1, 2, 3]);
    odd_extras["meshes"][0]["primitives"][0]["extras"] = json!(null);
    let mut float_integers = valid();
    integers_as_floats(&mut float_integers);
    // Buffers nothing reads, each without usable data, and a material nothing draws whose
    // texture's image cannot be fetched.
    let mut unused_data = valid();
    unused_data["buffers"].as_array_mut().unwrap().extend([
        json!({"byteLength": 4}),
        json!({"byteLength": 4, "uri": "data:text/plain,not base64"}),
        json!({"byteLength": 4, "uri": "http://example.com/a.bin"}),
    ]);
    unused_data["bufferViews"].as_array_mut().unwrap().push(json!({"buffer": 2, "byteLength": 4}));
    unused_data["images"].as_array_mut().unwrap().push(json!({"uri": "http://example.com/a.png"}));
    unused_data["textures"].as_array_mut().unwrap().push(json!({"source": 1}));
    unused_data["materials"].as_array_mut().unwrap().push(json!({"emissiveTexture": {"index": 1}}));

    // (name, file, nodes and primitives expected, base colour texture expected, warning expected)
    let cases = [
        ("texture-without-source", sourceless, (2, 1), false, Some("has no source")),
        ("scene-without-nodes", scene_without_nodes, (0, 0), true, Some("has no nodes")),
        ("no-scene", no_scene, (0, 0), true, Some("has no scene")),
        ("animation-pointer-channel", pointer_animation, (2, 1), true, Some("the animation is dropped")),
        ("extras-not-objects", odd_extras, (2, 1), true, None),
        ("integers-as-floats", float_integers, (2, 1), true, None),
        ("unused-buffers-without-data", unused_data, (2, 1), true, None),
    ];
    for (name, model, (nodes, primitives), textured, warning) in cases {
        let path = dir.join(format!("{name}.gltf"));
        std::fs::write(&path, serde_json::to_vec(&model).unwrap()).unwrap();
        let data = parse_gltf(&path, None).unwrap_or_else(|e| panic!("{name}: a valid file is refused: {e}"));
        assert_eq!((data.nodes.len(), data.primitives.len()), (nodes, primitives), "{name}");
        if primitives > 0 {
            assert_eq!(data.primitives[0].mesh.vertices.len(), 3, "{name}: the triangle");
            let material = &data.materials[data.primitives[0].material.unwrap()];
            assert_eq!(material.textures[0].is_some(), textured, "{name}: base colour texture");
            assert_eq!(data.images.len(), textured as usize, "{name}: only the drawn images are decoded");
        }
        let warnings = warnings_about(&path);
        match warning {
            Some(w) => assert!(warnings.iter().any(|m| m.contains(w)), "{name}: no warning with {w:?}: {warnings:?}"),
            None => assert!(warnings.is_empty(), "{name}: unexpected warnings {warnings:?}"),
        }
    }
}

#[test]
fn parts_this_loader_leaves_out_load_with_a_warning_naming_them() {
    static CAPTURE: Capture = Capture;
    if log::set_logger(&CAPTURE).is_ok() {
        log::set_max_level(log::LevelFilter::Warn);
    }
    let dir = scratch_dir("gltf-left-out");

    let mut optional_extension = valid();
    optional_extension["extensionsUsed"] = json!(["EXT_foo"]);
    let mut points = valid();
    points["meshes"][0]["primitives"][0]["mode"] = json!(0);
    let mut orthographic = valid();
    orthographic["cameras"] = json!([{"type": "orthographic",
        "orthographic": {"xmag": 1.0, "ymag": 1.0, "zfar": 10.0, "znear": 0.1}}]);
    orthographic["nodes"][1]["camera"] = json!(0);
    let mut texcoord_2 = valid();
    texcoord_2["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"] = json!(2);
    let mut degenerate = valid();
    degenerate["nodes"][0]["rotation"] = json!([0.0, 0.0, 0.0, 0.0]);
    degenerate["materials"][0]["pbrMetallicRoughness"]["metallicFactor"] = json!(2.0);
    degenerate["materials"][0]["pbrMetallicRoughness"]["roughnessFactor"] = json!(-1.0);
    // A skin (the child node its one joint) on the triangle's node, whose mesh has no joints or
    // weights to skin it by; and a morph target with weight 0.5, which is read and drawn (no
    // warning: `tests/tests/animation.rs` poses such files).
    let mut skinned = valid();
    skinned["skins"] = json!([{"joints": [1]}]);
    skinned["nodes"][0]["skin"] = json!(0);
    let mut morphed = valid();
    morphed["meshes"][0]["primitives"][0]["targets"] = json!([{"POSITION": 1}]);
    morphed["meshes"][0]["weights"] = json!([0.5]);

    // (name, file, primitives expected, warning expected)
    let cases = [
        ("optional-extension", optional_extension, 1, Some("extension EXT_foo is not supported and is ignored")),
        ("points", points, 0, Some("meshes[0].primitives[0]: mode Points is not drawn (only triangles)")),
        ("orthographic-camera", orthographic, 1, Some("cameras[0]: only valid perspective cameras are used")),
        (
            "texcoord-2",
            texcoord_2,
            1,
            Some("materials[0].pbrMetallicRoughness.baseColorTexture: TEXCOORD_2 is not supported; using TEXCOORD_0"),
        ),
        ("degenerate-values", degenerate, 1, None),
        (
            "skin-without-joints",
            skinned,
            1,
            Some("nodes[0] has a skin but its mesh has no JOINTS_0 and WEIGHTS_0; drawn unskinned"),
        ),
        ("morph-targets", morphed, 1, None),
    ];
    for (name, model, primitives, warning) in cases {
        let path = dir.join(format!("{name}.gltf"));
        std::fs::write(&path, serde_json::to_vec(&model).unwrap()).unwrap();
        let data = parse_gltf(&path, None).unwrap_or_else(|e| panic!("{name}: refused: {e}"));
        assert_eq!(data.primitives.len(), primitives, "{name}");
        let warnings = warnings_about(&path);
        match warning {
            Some(w) => assert!(
                warnings.iter().any(|m| m == &format!("{}: {w}", path.display())),
                "{name}: no warning '{w}': {warnings:?}"
            ),
            None => assert!(warnings.is_empty(), "{name}: unexpected warnings {warnings:?}"),
        }
        if name == "orthographic-camera" {
            assert!(data.nodes.iter().all(|n| n.camera.is_none()), "{name}: the node has no camera");
        }
        if name == "skin-without-joints" || name == "morph-targets" {
            // The mesh's own vertices are the base shape (a pose is drawn from them).
            let positions: Vec<[f32; 3]> = data.primitives[0].mesh.vertices.iter().map(|v| v.position).collect();
            assert_eq!(positions, [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], "{name}");
        }
        if name == "skin-without-joints" {
            assert!(data.skins.is_empty() && data.nodes[0].skin.is_none(), "{name}: drawn unskinned");
        }
        if name == "morph-targets" {
            let deformation = data.primitives[0].deformation.as_ref().expect("the morph target is read");
            assert_eq!((deformation.targets.len(), data.primitives[0].weights.clone()), (1, vec![0.5]), "{name}");
        }
        if name == "degenerate-values" {
            let m = &data.materials[0];
            assert_eq!((m.material.metallic, m.material.roughness), (1.0, 0.0), "{name}: factors clamped");
            let rotation = data.nodes[0].transform.rotation;
            assert_eq!(rotation, glam::Quat::IDENTITY, "{name}: the unusable rotation is the identity");
        }
    }
}
