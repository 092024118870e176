//! The material extensions past the core, read from small generated files: every field and
//! texture of each extension the engine renders (`KHR_materials_ior`, `_specular`, `_clearcoat`,
//! ... `_diffuse_transmission`), each default taken from its specification where a field is
//! absent, a file that requires them loads, and a malformed field is an error that names it.

use engine::assets::gltf::{ModelData, parse_gltf};
use engine::{PbrMaterial, TEXTURE_SLOTS};
use serde_json::{Value, json};
use tests::samples::{data_uri, png_2x2, valid};
use tests::scratch_dir;

/// `valid()` with `materials` (the mesh uses the first), two images (the second a 1x1 PNG) and
/// a texture of each, the extensions listed as used and required.
fn model_with(materials: Value) -> Value {
    let mut model = valid();
    let mut one = Vec::new();
    image::RgbaImage::from_pixel(1, 1, image::Rgba([10, 20, 30, 40]))
        .write_to(&mut std::io::Cursor::new(&mut one), image::ImageFormat::Png)
        .unwrap();
    model["images"] = json!([{"uri": data_uri("image/png", &png_2x2())}, {"uri": data_uri("image/png", &one)}]);
    model["textures"] = json!([{"source": 0, "sampler": 0}, {"source": 1}]);
    let count = materials.as_array().map_or(0, Vec::len);
    model["materials"] = materials;
    // One node and mesh per material, so that the scene uses every one.
    let primitive = model["meshes"][0]["primitives"][0].clone();
    model["meshes"] = Value::Array(
        (0..count)
            .map(|i| {
                let mut p = primitive.clone();
                p["material"] = json!(i);
                json!({"primitives": [p]})
            })
            .collect(),
    );
    model["nodes"] = Value::Array((0..count).map(|i| json!({"mesh": i})).collect());
    model["scenes"] = json!([{"nodes": (0..count).collect::<Vec<_>>()}]);
    let extensions =
        json!(["KHR_materials_ior", "KHR_materials_specular", "KHR_materials_clearcoat", "KHR_texture_transform"]);
    model["extensionsUsed"] = extensions.clone();
    model["extensionsRequired"] = extensions;
    model
}

fn load(name: &str, model: &Value) -> Result<ModelData, String> {
    let path = scratch_dir("material_extensions").join(format!("{name}.gltf"));
    std::fs::write(&path, serde_json::to_vec(model).unwrap()).unwrap();
    parse_gltf(&path, None).map_err(|e| e.to_string())
}

fn slot(name: &str) -> usize {
    TEXTURE_SLOTS.iter().position(|s| *s == name).unwrap()
}

#[test]
fn every_field_and_texture_of_the_three_extensions_is_read() {
    let transform = json!({"KHR_texture_transform": {"offset": [0.5, 0.25], "scale": [2.0, 2.0], "texCoord": 1}});
    let material = json!({
        "extensions": {
            "KHR_materials_ior": {"ior": 1.8},
            "KHR_materials_specular": {
                "specularFactor": 0.7,
                "specularTexture": {"index": 1},
                "specularColorFactor": [0.9, 0.5, 0.25],
                "specularColorTexture": {"index": 0, "texCoord": 1}
            },
            "KHR_materials_clearcoat": {
                "clearcoatFactor": 0.6,
                "clearcoatTexture": {"index": 0, "extensions": transform},
                "clearcoatRoughnessFactor": 0.3,
                "clearcoatRoughnessTexture": {"index": 1},
                "clearcoatNormalTexture": {"index": 1, "scale": 0.4}
            }
        }
    });
    let data = load("every-field", &model_with(json!([material]))).expect("a file that requires them loads");
    let m = &data.materials[0];
    let factors = &m.material;
    assert_eq!(factors.ior, 1.8);
    assert_eq!((factors.specular, factors.specular_color), (0.7, [0.9, 0.5, 0.25]));
    assert_eq!((factors.clearcoat, factors.clearcoat_roughness, factors.clearcoat_normal_scale), (0.6, 0.3, 0.4));
    // Each texture in its slot, with its UV set, transform and colour space.
    let texture = |name: &str| m.textures[slot(name)].unwrap_or_else(|| panic!("{name} texture read"));
    let image_of = |name: &str| &data.images[texture(name).image];
    assert_eq!((image_of("specular").width, image_of("specular").srgb), (1, false));
    assert_eq!((image_of("specular_color").width, image_of("specular_color").srgb), (2, true), "colour: sRGB");
    assert_eq!(texture("specular_color").uv_set, 1);
    assert_eq!(texture("clearcoat").uv_set, 1, "the transform's texCoord overrides");
    assert_eq!(texture("clearcoat").transform.offset, [0.5, 0.25]);
    assert_eq!(texture("clearcoat").transform.scale, [2.0, 2.0]);
    assert!(!image_of("clearcoat").srgb && !image_of("clearcoat_roughness").srgb && !image_of("clearcoat_normal").srgb);
    assert_eq!(image_of("clearcoat_roughness").width, 1);
    assert_eq!(image_of("clearcoat_normal").width, 1);
}

#[test]
fn absent_fields_take_the_specifications_defaults() {
    let empty = json!({"extensions": {
        "KHR_materials_ior": {},
        "KHR_materials_specular": {},
        "KHR_materials_clearcoat": {}
    }});
    let data = load("defaults", &model_with(json!([empty, {}]))).unwrap();
    for m in &data.materials {
        let f = &m.material;
        // KHR_materials_ior: 1.5; _specular: factor 1, colour white; _clearcoat: factor and
        // roughness 0, normal scale 1.
        assert_eq!((f.ior, f.specular, f.specular_color), (1.5, 1.0, [1.0; 3]));
        assert_eq!((f.clearcoat, f.clearcoat_roughness, f.clearcoat_normal_scale), (0.0, 0.0, 1.0));
        assert!(!f.has_clearcoat());
        assert!(m.textures[5..].iter().all(Option::is_none));
    }
    let d = PbrMaterial::default();
    assert_eq!((d.ior, d.specular, d.clearcoat), (1.5, 1.0, 0.0), "the component's defaults are the same");
}

#[test]
fn out_of_range_values_are_clamped_to_the_specifications_ranges() {
    let material = json!({"extensions": {
        "KHR_materials_ior": {"ior": 0.5},
        "KHR_materials_specular": {"specularFactor": 3.0, "specularColorFactor": [-1.0, 2.0, 0.5]},
        "KHR_materials_clearcoat": {"clearcoatFactor": -2.0, "clearcoatRoughnessFactor": 7.0}
    }});
    let data = load("clamped", &model_with(json!([material]))).unwrap();
    let f = &data.materials[0].material;
    assert_eq!(f.ior, 1.0);
    // The specular colour may exceed 1 (its F0 product is clamped), not go below 0.
    assert_eq!((f.specular, f.specular_color), (1.0, [0.0, 2.0, 0.5]));
    assert_eq!((f.clearcoat, f.clearcoat_roughness), (0.0, 1.0));
}

#[test]
fn a_malformed_extension_is_an_error_naming_the_field() {
    let cases = [
        (json!({"KHR_materials_specular": {"specularFactor": "high"}}), "KHR_materials_specular.specularFactor"),
        (json!({"KHR_materials_specular": {"specularColorFactor": [1.0, 1.0]}}), "specularColorFactor"),
        (json!({"KHR_materials_clearcoat": {"clearcoatTexture": {"index": 9}}}), "texture 9 does not exist"),
        (json!({"KHR_materials_clearcoat": {"clearcoatNormalTexture": {"scale": 1.0}}}), "clearcoatNormalTexture"),
        (json!({"KHR_materials_ior": 1.5}), "KHR_materials_ior"),
    ];
    for (i, (extensions, expected)) in cases.into_iter().enumerate() {
        let model = model_with(json!([{ "extensions": extensions }]));
        let err = load(&format!("malformed-{i}"), &model).expect_err("a malformed extension is refused");
        assert!(err.contains("materials[0]") && err.contains(expected), "case {i}: {err}");
    }
}

#[test]
fn specular_glossiness_is_converted_to_metallic_roughness_with_specular() {
    // The second image is one texel (10, 20, 30, 40): as a specular-glossiness texture, specular
    // (10, 20, 30) sRGB and glossiness 40 / 255.
    let material = json!({
        "pbrMetallicRoughness": {"baseColorFactor": [0.1, 0.1, 0.1, 1.0], "metallicFactor": 1.0},
        "extensions": {"KHR_materials_pbrSpecularGlossiness": {
            "diffuseFactor": [0.8, 0.6, 0.4, 0.5],
            "diffuseTexture": {"index": 0},
            "specularFactor": [0.04, 0.02, 0.5],
            "glossinessFactor": 0.75,
            "specularGlossinessTexture": {"index": 1, "texCoord": 1}
        }}
    });
    let untextured = json!({"extensions": {"KHR_materials_pbrSpecularGlossiness": {
        "specularFactor": [0.04, 0.04, 0.04], "glossinessFactor": 0.3
    }}});
    let mut model =
        model_with(json!([material, untextured, {"extensions": {"KHR_materials_pbrSpecularGlossiness": {}}}]));
    model["extensionsRequired"] = json!(["KHR_materials_pbrSpecularGlossiness"]);
    let data = load("specular-glossiness", &model).expect("a file that requires it loads");
    let m = &data.materials[0];
    let f = &m.material;
    // The extension replaces pbrMetallicRoughness: a dielectric of the diffuse colour.
    assert_eq!((f.base_color, f.metallic), ([0.8, 0.6, 0.4, 0.5], 0.0));
    // F0 = min(0.04 x specular colour, 1) x specular = the specular factor.
    let f0 = f.specular_color.map(|c| (0.04 * c).min(1.0) * f.specular);
    for (got, want) in f0.iter().zip([0.04, 0.02, 0.5]) {
        assert!((got - want).abs() < 1e-6, "F0 {f0:?}");
    }
    assert_eq!((f.ior, f.roughness), (1.5, 1.0), "the roughness is the made texture's alone");
    let base = m.textures[slot("base_color")].unwrap();
    assert!(data.images[base.image].srgb && data.images[base.image].width == 2);
    // Its RGB is the specular colour texture, sRGB, with the texture's UV set.
    let color = m.textures[slot("specular_color")].unwrap();
    assert_eq!((color.uv_set, data.images[color.image].srgb), (1, true));
    assert_eq!(&data.images[color.image].rgba8[..3], &[10, 20, 30]);
    // Its A makes the metallic-roughness texture: G = 1 - 0.75 x 40 / 255, B = 0 (no metal).
    let mr = m.textures[slot("metallic_roughness")].unwrap();
    assert_eq!(mr.uv_set, 1);
    let texel = &data.images[mr.image].rgba8[..4];
    let roughness = ((1.0 - 0.75 * 40.0 / 255.0) * 255.0f32).round() as u8;
    assert_eq!((texel[1], texel[2], data.images[mr.image].srgb), (roughness, 0, false), "{texel:?}");

    // Without a texture the factors alone: roughness 1 - glossiness.
    let f = &data.materials[1].material;
    assert!((f.roughness - 0.7).abs() < 1e-6 && f.metallic == 0.0);
    assert!((f.specular_color[0] - 1.0).abs() < 1e-6, "F0 0.04 is the core dielectric's");
    assert!(data.materials[1].textures.iter().all(Option::is_none));
    // The extension's defaults: diffuse white, specular white (a mirror: F0 = 1), glossiness 1.
    let f = &data.materials[2].material;
    assert_eq!((f.base_color, f.roughness, f.metallic), ([1.0; 4], 0.0, 0.0));
    assert!(f.specular_color.iter().all(|c| (0.04 * c).min(1.0) == 1.0));
}

#[test]
fn an_image_only_an_extension_texture_names_is_read_from_its_buffer() {
    // The clear coat's texture is the only user of image 1, stored in a bufferView of a second
    // buffer: that buffer must be read (buffers nothing drawn uses are not).
    let mut one = Vec::new();
    image::RgbaImage::from_pixel(1, 1, image::Rgba([200, 0, 0, 255]))
        .write_to(&mut std::io::Cursor::new(&mut one), image::ImageFormat::Png)
        .unwrap();
    let mut model = model_with(json!([{"extensions": {"KHR_materials_clearcoat": {
        "clearcoatFactor": 1.0, "clearcoatTexture": {"index": 1}
    }}}]));
    let length = one.len();
    model["buffers"]
        .as_array_mut()
        .unwrap()
        .push(json!({"byteLength": length, "uri": data_uri("application/octet-stream", &one)}));
    model["bufferViews"].as_array_mut().unwrap().push(json!({"buffer": 1, "byteOffset": 0, "byteLength": length}));
    let view = model["bufferViews"].as_array().unwrap().len() - 1;
    model["images"][1] = json!({"bufferView": view, "mimeType": "image/png"});
    let data = load("extension-image-in-buffer", &model).expect("loads");
    let coat = data.materials[0].textures[slot("clearcoat")].unwrap();
    assert_eq!(&data.images[coat.image].rgba8[..4], &[200, 0, 0, 255]);
}

/// `model_with(materials)` with three variants (the third unnamed) mapping material 1 to the
/// first and material 2 to the other two; the mesh draws material 0.
fn with_variants(mappings: Value) -> Value {
    let red = json!({"pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.0, 0.0, 1.0]}});
    let blue = json!({"pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 1.0, 1.0]}});
    let mut model = model_with(json!([{}, red, blue]));
    // One drawn primitive, of material 0 (model_with draws each material once).
    model["nodes"] = json!([{"mesh": 0}]);
    model["scenes"] = json!([{"nodes": [0]}]);
    model["meshes"] = json!([model["meshes"][0].clone()]);
    model["meshes"][0]["primitives"][0]["extensions"] = json!({"KHR_materials_variants": {"mappings": mappings}});
    model["extensions"] = json!({"KHR_materials_variants": {"variants": [{"name": "red"}, {"name": "blue"}, {}]}});
    model["extensionsUsed"] = json!(["KHR_materials_variants"]);
    model["extensionsRequired"] = json!(["KHR_materials_variants"]);
    model
}

#[test]
fn material_variants_and_their_mappings_are_read() {
    let mappings = json!([{"material": 1, "variants": [0]}, {"material": 2, "variants": [1, 2]}]);
    let data = load("variants", &with_variants(mappings)).expect("a file that requires variants loads");
    assert_eq!(data.variants, ["red", "blue", "variant 2"]);
    assert_eq!(data.primitives[0].material, Some(0));
    assert_eq!(data.primitives[0].variants, [(0, 1), (1, 2), (2, 2)]);
    // The materials only the mappings name are read too.
    assert_eq!(data.materials[1].material.base_color, [1.0, 0.0, 0.0, 1.0]);
    assert_eq!(data.materials[2].material.base_color, [0.0, 0.0, 1.0, 1.0]);
    for (mappings, expected) in [
        (json!([{"material": 9, "variants": [0]}]), "material 9 does not exist"),
        (json!([{"material": 1, "variants": [7]}]), "variant 7 does not exist"),
        (json!([{"variants": [0]}]), "has no material index"),
    ] {
        let err = load("variants-bad", &with_variants(mappings)).expect_err("refused");
        assert!(err.contains("KHR_materials_variants.mappings[0]") && err.contains(expected), "{err}");
    }
}

#[test]
fn selecting_a_variant_draws_its_materials_and_none_the_files_own() {
    let Some(gpu) = tests::gpu() else { return };
    let mappings = json!([{"material": 1, "variants": [0]}, {"material": 2, "variants": [1]}]);
    let path = scratch_dir("material_extensions").join("variants-draw.gltf");
    std::fs::write(&path, serde_json::to_vec(&with_variants(mappings)).unwrap()).unwrap();
    let mut renderer = engine::Renderer::new(gpu, 32, 32).unwrap();
    let mut world = hecs::World::new();
    let model = engine::load_model(&mut renderer, &mut world, &path).unwrap();
    let drawn = |world: &hecs::World| {
        let mut q = world.query::<&PbrMaterial>();
        let colors: Vec<[f32; 4]> = q.iter().map(|m| m.base_color).collect();
        colors
    };
    let own = drawn(&world);
    assert_eq!(own.len(), 1);
    assert_eq!(engine::systems::select_variant(&mut world, &model.entities, Some(0)), 1);
    assert_eq!(drawn(&world), [[1.0, 0.0, 0.0, 1.0]]);
    assert_eq!(engine::systems::select_variant(&mut world, &model.entities, Some(1)), 1);
    assert_eq!(drawn(&world), [[0.0, 0.0, 1.0, 1.0]]);
    // The unnamed variant maps nothing here: the primitive keeps the file's material.
    engine::systems::select_variant(&mut world, &model.entities, Some(2));
    assert_eq!(drawn(&world), own);
    engine::systems::select_variant(&mut world, &model.entities, Some(1));
    engine::systems::select_variant(&mut world, &model.entities, None);
    assert_eq!(drawn(&world), own);
}

#[test]
fn every_field_of_the_anisotropy_extension_is_read() {
    let material = json!({"extensions": {"KHR_materials_anisotropy": {
        "anisotropyStrength": 0.6, "anisotropyRotation": 1.25, "anisotropyTexture": {"index": 1, "texCoord": 1}
    }}});
    let empty = json!({"extensions": {"KHR_materials_anisotropy": {}}});
    let mut model = model_with(json!([material, empty]));
    model["extensionsRequired"] = json!(["KHR_materials_anisotropy"]);
    let data = load("anisotropy", &model).expect("a file that requires it loads");
    let m = &data.materials[0];
    assert_eq!((m.material.anisotropy_strength, m.material.anisotropy_rotation), (0.6, 1.25));
    assert!(m.material.has_anisotropy());
    let texture = m.textures[slot("anisotropy")].expect("the anisotropy texture");
    assert_eq!((texture.uv_set, data.images[texture.image].srgb), (1, false), "data, not colour");
    // The defaults: strength 0 (isotropic), rotation 0.
    let f = &data.materials[1].material;
    assert_eq!((f.anisotropy_strength, f.anisotropy_rotation, f.has_anisotropy()), (0.0, 0.0, false));
}

#[test]
fn every_field_of_the_iridescence_extension_is_read() {
    let material = json!({"extensions": {"KHR_materials_iridescence": {
        "iridescenceFactor": 0.8, "iridescenceIor": 1.45,
        "iridescenceThicknessMinimum": 150.0, "iridescenceThicknessMaximum": 650.0,
        "iridescenceTexture": {"index": 0}, "iridescenceThicknessTexture": {"index": 1, "texCoord": 1}
    }}});
    let empty = json!({"extensions": {"KHR_materials_iridescence": {}}});
    let absurd = json!({"extensions": {"KHR_materials_iridescence": {
        "iridescenceFactor": 4.0, "iridescenceIor": 0.2, "iridescenceThicknessMinimum": -50.0
    }}});
    let mut model = model_with(json!([material, empty, absurd]));
    model["extensionsRequired"] = json!(["KHR_materials_iridescence"]);
    let data = load("iridescence", &model).expect("a file that requires it loads");
    let m = &data.materials[0];
    let f = &m.material;
    assert_eq!(
        (f.iridescence, f.iridescence_ior, f.iridescence_thickness_min, f.iridescence_thickness_max),
        (0.8, 1.45, 150.0, 650.0)
    );
    assert!(f.has_iridescence());
    let factor = m.textures[slot("iridescence")].expect("the iridescence texture");
    let thickness = m.textures[slot("iridescence_thickness")].expect("the thickness texture");
    assert_eq!((factor.uv_set, thickness.uv_set), (0, 1));
    assert!(!data.images[factor.image].srgb && !data.images[thickness.image].srgb, "data, not colour");
    // The defaults: no film (factor 0), index 1.3, 100 to 400 nm.
    let d = &data.materials[1].material;
    assert_eq!(
        (d.iridescence, d.iridescence_ior, d.iridescence_thickness_min, d.iridescence_thickness_max),
        (0.0, 1.3, 100.0, 400.0)
    );
    assert!(!d.has_iridescence());
    // Clamped into range: a factor, an index of at least 1, a thickness of at least 0.
    let c = &data.materials[2].material;
    assert_eq!((c.iridescence, c.iridescence_ior, c.iridescence_thickness_min), (1.0, 1.0, 0.0));
    let err = load(
        "iridescence-bad",
        &model_with(json!([{"extensions": {"KHR_materials_iridescence": {
            "iridescenceThicknessMaximum": "thick"
        }}}])),
    )
    .expect_err("a malformed field is refused");
    assert!(err.contains("KHR_materials_iridescence.iridescenceThicknessMaximum"), "{err}");
}

#[test]
fn every_field_of_the_sheen_extension_is_read() {
    let material = json!({"extensions": {"KHR_materials_sheen": {
        "sheenColorFactor": [0.9, 0.4, 0.2], "sheenRoughnessFactor": 0.35,
        "sheenColorTexture": {"index": 0}, "sheenRoughnessTexture": {"index": 1, "texCoord": 1}
    }}});
    let empty = json!({"extensions": {"KHR_materials_sheen": {}}});
    let absurd = json!({"extensions": {"KHR_materials_sheen": {
        "sheenColorFactor": [2.0, -1.0, 0.5], "sheenRoughnessFactor": 3.0
    }}});
    let mut model = model_with(json!([material, empty, absurd]));
    model["extensionsRequired"] = json!(["KHR_materials_sheen"]);
    let data = load("sheen", &model).expect("a file that requires it loads");
    let m = &data.materials[0];
    assert_eq!((m.material.sheen_color, m.material.sheen_roughness), ([0.9, 0.4, 0.2], 0.35));
    assert!(m.material.has_sheen());
    let color = m.textures[slot("sheen_color")].expect("the sheen colour texture");
    let roughness = m.textures[slot("sheen_roughness")].expect("the sheen roughness texture");
    assert_eq!((color.uv_set, roughness.uv_set), (0, 1));
    assert!(data.images[color.image].srgb, "the colour is sRGB-encoded");
    assert!(!data.images[roughness.image].srgb, "the roughness is data");
    // The defaults: black (no sheen), roughness 0.
    let d = &data.materials[1].material;
    assert_eq!((d.sheen_color, d.sheen_roughness, d.has_sheen()), ([0.0; 3], 0.0, false));
    // Clamped into range: a colour in [0, 1], a roughness in [0, 1].
    let c = &data.materials[2].material;
    assert_eq!((c.sheen_color, c.sheen_roughness), ([1.0, 0.0, 0.5], 1.0));
    let err = load(
        "sheen-bad",
        &model_with(json!([{"extensions": {"KHR_materials_sheen": {
            "sheenColorFactor": [1.0, 1.0]
        }}}])),
    )
    .expect_err("a malformed field is refused");
    assert!(err.contains("KHR_materials_sheen.sheenColorFactor"), "{err}");
}

#[test]
fn every_field_of_the_transmission_volume_and_dispersion_extensions_is_read() {
    let material = json!({"extensions": {
        "KHR_materials_transmission": {"transmissionFactor": 0.75, "transmissionTexture": {"index": 0}},
        "KHR_materials_volume": {
            "thicknessFactor": 0.4, "attenuationDistance": 2.5, "attenuationColor": [0.9, 0.5, 0.25],
            "thicknessTexture": {"index": 1, "texCoord": 1}
        },
        "KHR_materials_dispersion": {"dispersion": 0.33}
    }});
    let empty = json!({"extensions": {
        "KHR_materials_transmission": {}, "KHR_materials_volume": {}, "KHR_materials_dispersion": {}
    }});
    let absurd = json!({"extensions": {
        "KHR_materials_transmission": {"transmissionFactor": 3.0},
        "KHR_materials_volume": {"thicknessFactor": -1.0, "attenuationDistance": 0.0, "attenuationColor": [2.0, 0.5, -1.0]},
        "KHR_materials_dispersion": {"dispersion": -2.0}
    }});
    let mut model = model_with(json!([material, empty, absurd]));
    let required = json!(["KHR_materials_transmission", "KHR_materials_volume", "KHR_materials_dispersion"]);
    model["extensionsUsed"] = required.clone();
    model["extensionsRequired"] = required;
    let data = load("transmission", &model).expect("a file that requires them loads");
    let m = &data.materials[0];
    let f = &m.material;
    assert_eq!((f.transmission, f.thickness, f.attenuation_distance), (0.75, 0.4, 2.5));
    assert_eq!((f.attenuation_color, f.dispersion), ([0.9, 0.5, 0.25], 0.33));
    assert!(f.has_transmission() && f.has_volume());
    let transmission = m.textures[slot("transmission")].expect("the transmission texture");
    let thickness = m.textures[slot("thickness")].expect("the thickness texture");
    assert_eq!((transmission.uv_set, thickness.uv_set), (0, 1));
    assert!(!data.images[transmission.image].srgb && !data.images[thickness.image].srgb, "data, not colour");
    // The defaults: nothing transmitted, thin-walled, no absorption (an infinite distance,
    // white), no dispersion.
    let d = &data.materials[1].material;
    assert_eq!((d.transmission, d.thickness, d.attenuation_distance), (0.0, 0.0, f32::INFINITY));
    assert_eq!((d.attenuation_color, d.dispersion), ([1.0; 3], 0.0));
    assert!(!d.has_transmission() && !d.has_volume());
    // Clamped into range: a factor in [0, 1], lengths of at least 0 (a distance of 0, below the
    // schema's exclusive minimum, is no absorption), a colour in [0, 1], a dispersion of at least 0.
    let c = &data.materials[2].material;
    assert_eq!((c.transmission, c.thickness, c.attenuation_distance), (1.0, 0.0, f32::INFINITY));
    assert_eq!((c.attenuation_color, c.dispersion), ([1.0, 0.5, 0.0], 0.0));
    let err = load(
        "volume-bad",
        &model_with(json!([{"extensions": {"KHR_materials_volume": {"attenuationColor": "blue"}}}])),
    )
    .expect_err("a malformed field is refused");
    assert!(err.contains("KHR_materials_volume.attenuationColor"), "{err}");
}

#[test]
fn every_field_of_the_diffuse_transmission_extension_is_read() {
    let name = "KHR_materials_diffuse_transmission";
    let material = json!({"extensions": {name: {
        "diffuseTransmissionFactor": 0.6,
        "diffuseTransmissionTexture": {"index": 1, "texCoord": 1},
        "diffuseTransmissionColorFactor": [1.0, 0.5, 0.25],
        "diffuseTransmissionColorTexture": {"index": 0}
    }}});
    let empty = json!({"extensions": {name: {}}});
    let absurd = json!({"extensions": {name: {
        "diffuseTransmissionFactor": 1.5, "diffuseTransmissionColorFactor": [2.0, -1.0, 0.5]
    }}});
    let mut model = model_with(json!([material, empty, absurd]));
    model["extensionsUsed"] = json!([name]);
    model["extensionsRequired"] = json!([name]);
    let data = load("diffuse-transmission", &model).expect("a file that requires it loads");
    let m = &data.materials[0];
    let f = &m.material;
    assert_eq!((f.diffuse_transmission, f.diffuse_transmission_color), (0.6, [1.0, 0.5, 0.25]));
    assert!(f.has_diffuse_transmission());
    let factor = m.textures[slot("diffuse_transmission")].expect("the diffuse transmission texture");
    let color = m.textures[slot("diffuse_transmission_color")].expect("the diffuse transmission colour texture");
    assert_eq!((factor.uv_set, color.uv_set), (1, 0));
    // The factor (A) is data, the colour (RGB) is sRGB-encoded.
    assert!(!data.images[factor.image].srgb && data.images[color.image].srgb);
    // The defaults: nothing transmitted, white.
    let d = &data.materials[1].material;
    assert_eq!((d.diffuse_transmission, d.diffuse_transmission_color), (0.0, [1.0; 3]));
    assert!(!d.has_diffuse_transmission());
    // Clamped into [0, 1].
    let c = &data.materials[2].material;
    assert_eq!((c.diffuse_transmission, c.diffuse_transmission_color), (1.0, [1.0, 0.0, 0.5]));
    let err = load(
        "diffuse-transmission-bad",
        &model_with(json!([{"extensions": {name: {"diffuseTransmissionFactor": "half"}}}])),
    )
    .expect_err("a malformed field is refused");
    assert!(err.contains("KHR_materials_diffuse_transmission.diffuseTransmissionFactor"), "{err}");
}
