//! Small valid files the tests generate and then break: one glTF model (as `.gltf` with data
//! URIs and as `.glb`), the images inside it, and a tiny IBL cache entry's bake.

use base64::Engine as _;
use serde_json::{Value, json};

/// Binary payload of the valid model: positions, normals, UVs of one triangle, then u16 indices.
pub fn bin() -> Vec<u8> {
    let mut b = Vec::new();
    for p in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        p.iter().for_each(|v| b.extend(v.to_le_bytes()));
    }
    for _ in 0..3 {
        [0.0f32, 0.0, 1.0].iter().for_each(|v| b.extend(v.to_le_bytes()));
    }
    for uv in [[0.0f32, 0.0], [1.0, 0.0], [0.0, 1.0]] {
        uv.iter().for_each(|v| b.extend(v.to_le_bytes()));
    }
    for i in [0u16, 1, 2] {
        b.extend(i.to_le_bytes());
    }
    b.extend([0, 0]);
    b
}

pub fn png_2x2() -> Vec<u8> {
    let mut out = Vec::new();
    let img = image::RgbaImage::from_pixel(2, 2, image::Rgba([200, 100, 50, 255]));
    img.write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png).unwrap();
    out
}

pub fn data_uri(mime: &str, bytes: &[u8]) -> String {
    format!("data:{mime};base64,{}", base64::engine::general_purpose::STANDARD.encode(bytes))
}

/// The valid model, with its buffer as a data URI.
pub fn valid() -> Value {
    json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "children": [1]}, {"translation": [1.0, 0.0, 0.0]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 3, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
        "textures": [{"source": 0, "sampler": 0}],
        "samplers": [{"magFilter": 9729, "minFilter": 9987}],
        "images": [{"uri": data_uri("image/png", &png_2x2())}],
        "buffers": [{"byteLength": 104, "uri": data_uri("application/octet-stream", &bin())}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 36},
            {"buffer": 0, "byteOffset": 72, "byteLength": 24},
            {"buffer": 0, "byteOffset": 96, "byteLength": 6}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
            {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5123, "count": 3, "type": "SCALAR"}
        ]
    })
}

/// The valid model as a GLB: JSON chunk (buffer without uri) and BIN chunk.
pub fn glb(model: &Value, bin: &[u8]) -> Vec<u8> {
    let mut json_bytes = serde_json::to_vec(model).unwrap();
    while !json_bytes.len().is_multiple_of(4) {
        json_bytes.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json_bytes.len() + 8 + bin.len();
    let mut out = Vec::new();
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((json_bytes.len() as u32).to_le_bytes());
    out.extend(0x4E4F534Au32.to_le_bytes());
    out.extend(&json_bytes);
    out.extend((bin.len() as u32).to_le_bytes());
    out.extend(0x004E4942u32.to_le_bytes());
    out.extend(&bin);
    out
}

pub fn valid_glb() -> Vec<u8> {
    let mut model = valid();
    model["buffers"][0] = json!({"byteLength": 104});
    glb(&model, &bin())
}

/// The IBL cache settings of [`small_bake`]: a 4² specular cube with 2 mips (and a sheen cube
/// alike), 2² irradiance, a 2² LUT (the `ibl_cache` fuzz target uses the same).
pub fn small_bake_settings() -> engine::IblSettings {
    engine::IblSettings {
        specular_size: 4,
        specular_mips: 2,
        irradiance_size: 2,
        irradiance_source_size: 2,
        lut_size: 2,
        ..engine::IblSettings::default()
    }
}

/// A tiny baked environment (every texel 1.0) to encode as a cache entry.
pub fn small_bake() -> engine::ibl::BakedIbl {
    let texels = |n: usize| vec![0x3C00u16; n];
    engine::ibl::BakedIbl {
        settings: small_bake_settings(),
        specular: vec![texels(6 * 4 * 16), texels(6 * 4 * 4)],
        // The sheen cube: 4² (the specular size, under 64), 2 mips.
        sheen: vec![texels(6 * 4 * 16), texels(6 * 4 * 4)],
        irradiance: texels(6 * 4 * 4),
        lut: texels(4 * 4),
        sh: [[0.1; 3]; 9],
        procedural_sky: false,
        radiance_scale: 1.0,
        sky_panorama: None,
    }
}
