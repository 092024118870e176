//! `KHR_texture_transform` on the normal and occlusion textures, read from a file: the `gltf`
//! crate keeps the extensions of those two slots as raw JSON, so the loader reads them itself.
//! The loaded material carries each slot's transform (and its `texCoord` override), and a render in
//! the `occlusion` and `shading-normal` modes samples through it.

use engine::assets::gltf::parse_gltf;
use engine::{Background, Camera, OrbitCamera, PbrMaterial, Renderer, ShadingMode, Tonemap, UvTransform};
use glam::Vec3;
use serde_json::{Value, json};
use tests::samples::data_uri;
use tests::{gpu, scratch_dir};

/// A 2x1 PNG: `left` then `right` (RGBA).
fn png_2x1(left: [u8; 4], right: [u8; 4]) -> Vec<u8> {
    let mut image = image::RgbaImage::new(2, 1);
    image.put_pixel(0, 0, image::Rgba(left));
    image.put_pixel(1, 0, image::Rgba(right));
    let mut out = Vec::new();
    image.write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png).unwrap();
    out
}

/// The transform every case uses: scale 0 and offset (0.75, 0.5) read the right texel of a 2x1
/// texture everywhere.
const RIGHT_TEXEL: UvTransform = UvTransform { offset: [0.75, 0.5], rotation: 0.0, scale: [0.0, 0.0] };

fn right_texel_json() -> Value {
    json!({"KHR_texture_transform": {"offset": [0.75, 0.5], "scale": [0.0, 0.0]}})
}

/// A 2x2 quad in the XY plane facing +Z (UV (0, 0) at the top left, as `tests::quad`), with an
/// occlusion texture white | black and a normal map flat | tilted towards +U, both read nearest
/// and clamped; `normal` and `occlusion` are the two textureInfo objects.
fn quad_model(normal: Value, occlusion: Value) -> Value {
    let mut bin = Vec::new();
    let corners =
        [(-1.0f32, 1.0f32, 0.0f32, 0.0f32), (-1.0, -1.0, 0.0, 1.0), (1.0, -1.0, 1.0, 1.0), (1.0, 1.0, 1.0, 0.0)];
    for (x, y, _, _) in corners {
        [x, y, 0.0].iter().for_each(|v| bin.extend(v.to_le_bytes()));
    }
    for _ in corners {
        [0.0f32, 0.0, 1.0].iter().for_each(|v| bin.extend(v.to_le_bytes()));
    }
    for (_, _, u, v) in corners {
        [u, v].iter().for_each(|c| bin.extend(c.to_le_bytes()));
    }
    for i in [0u16, 1, 2, 0, 2, 3] {
        bin.extend(i.to_le_bytes());
    }
    let occlusion_png = png_2x1([255, 255, 255, 255], [0, 0, 0, 255]);
    // Tangent-space (0, 0, 1) on the left; (1, 0, 0) on the right (G = 128 is 0.004, not 0).
    let normal_png = png_2x1([128, 128, 255, 255], [255, 128, 128, 255]);
    json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_texture_transform"],
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 3, "material": 0}]}],
        "materials": [{
            "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1.0], "metallicFactor": 0.0},
            "normalTexture": normal,
            "occlusionTexture": occlusion
        }],
        "textures": [{"source": 0, "sampler": 0}, {"source": 1, "sampler": 0}],
        "samplers": [{"magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33071}],
        "images": [{"uri": data_uri("image/png", &occlusion_png)}, {"uri": data_uri("image/png", &normal_png)}],
        "buffers": [{"byteLength": bin.len(), "uri": data_uri("application/octet-stream", &bin)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 48},
            {"buffer": 0, "byteOffset": 96, "byteLength": 32},
            {"buffer": 0, "byteOffset": 128, "byteLength": 12}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}
        ]
    })
}

fn write(name: &str, model: &Value) -> std::path::PathBuf {
    let path = scratch_dir("texture-transform").join(format!("{name}.gltf"));
    std::fs::write(&path, serde_json::to_vec(model).unwrap()).unwrap();
    path
}

#[test]
fn normal_and_occlusion_texture_transforms_are_read_from_the_file() {
    // Offset, rotation, scale and the texCoord override, different on the two slots.
    let normal = json!({"index": 1, "extensions": {"KHR_texture_transform":
        {"offset": [0.25, -0.5], "rotation": 0.5, "scale": [2.0, 3.0], "texCoord": 1}}});
    let occlusion = json!({"index": 0, "texCoord": 1, "extensions": {"KHR_texture_transform":
        {"offset": [0.75, 0.5], "scale": [0.0, 0.0], "texCoord": 0}}});
    let path = write("read", &quad_model(normal, occlusion));
    let data = parse_gltf(&path, None).unwrap_or_else(|e| panic!("{e}"));
    let textures = &data.materials[0].textures;
    let normal = textures[2].as_ref().expect("a normal texture");
    assert_eq!(normal.transform, UvTransform { offset: [0.25, -0.5], rotation: 0.5, scale: [2.0, 3.0] });
    assert_eq!(normal.uv_set, 1, "the transform's texCoord overrides the slot's");
    let occlusion = textures[3].as_ref().expect("an occlusion texture");
    assert_eq!(occlusion.transform, RIGHT_TEXEL);
    assert_eq!(occlusion.uv_set, 0, "the transform's texCoord overrides the slot's");

    // Without the extension: the identity and the slot's own set.
    let path = write("plain", &quad_model(json!({"index": 1}), json!({"index": 0, "texCoord": 1})));
    let data = parse_gltf(&path, None).unwrap_or_else(|e| panic!("{e}"));
    let textures = &data.materials[0].textures;
    assert_eq!(textures[2].as_ref().unwrap().transform, UvTransform::default());
    assert_eq!(textures[3].as_ref().unwrap().uv_set, 1);

    // A transform that does not fit the extension's schema is an error naming where it is.
    let bad = json!({"index": 0, "extensions": {"KHR_texture_transform": {"offset": "up"}}});
    let path = write("bad", &quad_model(json!({"index": 1}), bad));
    let e = parse_gltf(&path, None).expect_err("a malformed transform is refused").to_string();
    assert!(e.contains("materials[0].occlusionTexture.extensions.KHR_texture_transform"), "{e}");
    assert!(e.starts_with(&path.display().to_string()), "{e}");
}

/// The quad of `path` filling a 32x32 view, rendered in `mode`: the pixel on the left half and
/// the one on the right half (linear, before display).
fn left_and_right(renderer: &mut Renderer, world: &mut hecs::World, mode: ShadingMode) -> ([f32; 3], [f32; 3]) {
    renderer.settings.mode = mode;
    let image = engine::render_image(world, renderer).unwrap();
    let rgb = |x| {
        let p = image.hdr_pixel(x, 16);
        [p[0], p[1], p[2]]
    };
    (rgb(8), rgb(24))
}

fn load(renderer: &mut Renderer, path: &std::path::Path) -> (hecs::World, PbrMaterial) {
    let mut world = hecs::World::new();
    engine::load_model(renderer, &mut world, path).unwrap_or_else(|e| panic!("{e}"));
    let material = *world.query_mut::<&PbrMaterial>().into_iter().next().expect("a material");
    world.spawn((
        Camera { fov_y: 60f32.to_radians(), ..Camera::default() },
        OrbitCamera { theta: 0.0, phi: 90.0, radius: 1.5, target: Vec3::ZERO }.transform(),
    ));
    (world, material)
}

#[test]
fn normal_and_occlusion_textures_are_sampled_through_their_transforms() {
    let Some(gpu) = gpu() else { return };
    let mut renderer = Renderer::new(gpu, 32, 32).unwrap();
    renderer.settings.tonemap = Tonemap::None;
    renderer.settings.background = Background::Color([0.0; 3]);

    // Without transforms: occlusion 1 | 0, shading normal +Z | +X (shown as n x 0.5 + 0.5).
    let plain = write("plain-render", &quad_model(json!({"index": 1}), json!({"index": 0})));
    let (mut world, material) = load(&mut renderer, &plain);
    assert_eq!(material.normal_texture.transform, UvTransform::default());
    let (left, right) = left_and_right(&mut renderer, &mut world, ShadingMode::Occlusion);
    assert!(left[0] > 0.99 && right[0] < 0.01, "occlusion white | black: {left:?} | {right:?}");
    let (left, right) = left_and_right(&mut renderer, &mut world, ShadingMode::ShadingNormal);
    assert!(left[2] > 0.99 && (left[0] - 0.5).abs() < 0.02, "flat normal on the left: {left:?}");
    assert!(right[0] > 0.98 && (right[2] - 0.5).abs() < 0.05, "tilted normal on the right: {right:?}");

    // Each slot's transform, from the file, reads the right texel everywhere.
    let moved = write(
        "moved-render",
        &quad_model(
            json!({"index": 1, "extensions": right_texel_json()}),
            json!({"index": 0, "extensions": right_texel_json()}),
        ),
    );
    let (mut world, material) = load(&mut renderer, &moved);
    assert_eq!(material.normal_texture.transform, RIGHT_TEXEL, "the loaded material's normal slot");
    assert_eq!(material.occlusion_texture.transform, RIGHT_TEXEL, "the loaded material's occlusion slot");
    let (left, right) = left_and_right(&mut renderer, &mut world, ShadingMode::Occlusion);
    assert!(left[0] < 0.01 && right[0] < 0.01, "occlusion black everywhere: {left:?} | {right:?}");
    let (left, right) = left_and_right(&mut renderer, &mut world, ShadingMode::ShadingNormal);
    for (side, n) in [("left", left), ("right", right)] {
        assert!(n[0] > 0.98 && (n[2] - 0.5).abs() < 0.05, "tilted normal on the {side}: {n:?}");
    }
}
