//! `game soak` as a user runs it, shortened: figures and environments swapped, then frames of
//! orbiting, all in one process, must end where they started (renderer counters equal, resident
//! memory within 5%). This is what caught lavapipe's per-pass leak of shaders that branch on
//! uniform values (`engine/src/render/bindings.rs`, `storage_entry`): about 1 MB a frame here.
//! The full run (1000 swaps, 10000 frames) is in docs/benchmarks.md.

use std::process::Command;

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("soak").join(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A textured triangle model (a 2x2 PNG base colour texture in a data URI), written as .gltf.
fn textured_model(dir: &std::path::Path) -> std::path::PathBuf {
    use std::fmt::Write as _;
    let mut png = Vec::new();
    image::RgbaImage::from_pixel(2, 2, image::Rgba([200, 100, 50, 255]))
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    let mut bin = Vec::new();
    for v in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        bin.extend(v.to_le_bytes());
    }
    for v in [0.0f32, 0.0, 1.0, 0.0, 0.0, 1.0] {
        bin.extend(v.to_le_bytes());
    }
    let b64 = |bytes: &[u8]| {
        const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut out = String::new();
        for chunk in bytes.chunks(3) {
            let n = chunk.iter().enumerate().fold(0u32, |n, (i, &b)| n | (b as u32) << (16 - 8 * i));
            for i in 0..4 {
                let _ = write!(
                    out,
                    "{}",
                    if i <= chunk.len() { A[(n >> (18 - 6 * i) & 63) as usize] as char } else { '=' }
                );
            }
        }
        out
    };
    let json = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
        "textures": [{"source": 0}],
        "images": [{"uri": format!("data:image/png;base64,{}", b64(&png))}],
        "buffers": [{"byteLength": bin.len(), "uri": format!("data:application/octet-stream;base64,{}", b64(&bin))}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 24}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}
        ]
    });
    let path = dir.join("textured-triangle.gltf");
    std::fs::write(&path, serde_json::to_vec(&json).unwrap()).unwrap();
    path
}

#[test]
fn a_session_of_swaps_and_frames_ends_where_it_started() {
    let dir = scratch("session");
    let model = textured_model(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_game"))
        .args(["soak", "--swaps", "60", "--frames", "1500", "--width", "64", "--height", "48", "--check"])
        .args(["--model", "sphere", "--model", model.to_str().unwrap()])
        .args(["--env", "sky", "--env", "white", "--env", "0.2,0.3,0.4"])
        .arg("--ibl-cache")
        .arg(dir.join("ibl-cache"))
        .env_remove("RUST_LOG")
        .output()
        .expect("run game soak");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    if stderr.contains("no GPU adapter") && std::env::var_os("CI").is_none() {
        eprintln!("skipping: {stderr}");
        return;
    }
    eprintln!("{stderr}{stdout}");
    assert!(out.status.success(), "game soak --check failed:\n{stderr}");
    let report: serde_json::Value = serde_json::from_str(stdout.trim()).expect("one JSON line");
    for phase in ["swaps", "orbit"] {
        let p = &report[phase];
        assert_eq!(p["within_5_percent"], true, "{phase}: {p}");
        let (start, end) = (&p["start"], &p["end"]);
        for counter in ["meshes", "textures", "materials", "gpu_mib", "cpu_copy_mib"] {
            assert_eq!(start[counter], end[counter], "{phase}: {counter} {start} -> {end}");
        }
        let first = p["rss_first_window_mib"].as_f64().unwrap();
        let last = p["rss_last_window_mib"].as_f64().unwrap();
        assert!(first > 0.0 && last <= first * 1.05, "{phase}: median resident memory {first} MiB -> {last} MiB");
    }
    // The swaps really loaded the textured model (its texture was resident at the peak).
    assert!(report["swaps"]["peak"]["textures"].as_u64().unwrap() >= 1, "{report}");
}
