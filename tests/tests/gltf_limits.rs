//! Memory limits of the loader, measured with a counting global allocator (this test binary has
//! one test, so nothing else allocates alongside it): a large `.glb` is held once, not twice, and
//! a DamagedHelmet load peaks close to what its decoded data takes.

use engine::assets::gltf::parse_gltf;
use serde_json::json;
use tests::counting::{Counting, peak_of};
use tests::scratch_dir;

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// A `.glb` whose BIN chunk is `bin_bytes` long: one triangle at its start, the rest padding.
fn large_glb(bin_bytes: usize) -> Vec<u8> {
    let mut bin = Vec::with_capacity(bin_bytes);
    for p in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        p.iter().for_each(|v| bin.extend(v.to_le_bytes()));
    }
    bin.resize(bin_bytes, 0);
    let model = json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "buffers": [{"byteLength": bin_bytes}],
        "bufferViews": [{"buffer": 0, "byteLength": bin_bytes}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}]
    });
    tests::samples::glb(&model, &bin)
}

#[test]
fn loads_peak_close_to_the_data_they_hold() {
    // DamagedHelmet: what the parsed model holds (vertices, indices, five RGBA8 textures with
    // their mip chains) against the most the load had allocated at once.
    if let Some(assets) = tests::assets_dir() {
        let helmet = assets.join("models/DamagedHelmet/glTF/DamagedHelmet.gltf");
        let (data, peak) = peak_of(|| parse_gltf(&helmet, None).unwrap());
        let meshes: usize = data
            .primitives
            .iter()
            .map(|p| p.mesh.vertices.len() * std::mem::size_of::<engine::Vertex>() + p.mesh.indices.len() * 4)
            .sum();
        let textures: usize =
            data.images.iter().map(|t| t.rgba8.len() + t.mips.iter().map(|m| m.rgba8.len()).sum::<usize>()).sum();
        let held = meshes + textures;
        eprintln!(
            "DamagedHelmet: peak {:.1} MB while loading, {:.1} MB held after (meshes {:.1} MB, textures {:.1} MB)",
            peak as f64 / 1e6,
            held as f64 / 1e6,
            meshes as f64 / 1e6,
            textures as f64 / 1e6
        );
        assert_eq!(data.images.len(), 5);
        // Decoders, the files' bytes and the buffer are transient; they stay a fraction of the rest.
        assert!(peak < held + held / 2, "peak {peak} bytes for {held} bytes of model data");
    }

    large_glb_is_held_once();
}

fn large_glb_is_held_once() {
    const BIN: usize = 128 << 20;
    let path = scratch_dir("gltf-limits").join("large.glb");
    std::fs::write(&path, large_glb(BIN)).unwrap();
    let size = std::fs::metadata(&path).unwrap().len() as usize;

    let (data, peak) = peak_of(|| parse_gltf(&path, None).unwrap());
    assert_eq!(data.primitives.len(), 1);
    assert_eq!(data.primitives[0].mesh.vertices.len(), 3);
    drop(data);
    let _ = std::fs::remove_file(&path);
    eprintln!("loading a {size}-byte .glb peaked at {peak} bytes ({:.2}x the file)", peak as f64 / size as f64);
    // The file is read once and its BIN chunk kept in place: a copy would make this 2x.
    assert!(peak >= BIN, "the BIN chunk is held while loading ({peak} bytes)");
    assert!(peak < size + size / 8, "a {size}-byte .glb peaked at {peak} bytes: more than one copy");
}
