//! `game soak` as a user runs it, shortened: figures and environments swapped, then frames of
//! orbiting, all in one process, must end where they started (renderer counters equal, resident
//! memory within 5%). This is what caught lavapipe's per-pass leak of shaders that branch on
//! uniform values (`engine/src/render/bindings.rs`, `storage_entry`): about 1 MB a frame here
//! (and the transmission's test for the probe's one-pixel frame branching on the uniform viewport
//! size, a shader compiled again for every transmissive draw of every frame).
//! The full run (1000 swaps, 10000 frames) is in docs/benchmarks.md.

use std::process::Command;

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("soak").join(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn a_session_of_swaps_and_frames_ends_where_it_started() {
    let dir = scratch("session");
    // The tests' small valid model: a triangle with a 2x2 PNG base colour texture, in data URIs.
    let model = dir.join("textured-triangle.gltf");
    std::fs::write(&model, serde_json::to_vec(&tests::samples::valid()).unwrap()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_game"))
        .args(["soak", "--swaps", "60", "--frames", "1500", "--width", "64", "--height", "48", "--check"])
        // A sample every 6 swaps and 150 frames on stderr: where a step happened, if one does.
        .args(["--trace", "6"])
        // The glass sphere first, so the orbit's frames are transmissive ones (the scene copy, its
        // depths and the marches): their shaders must not branch on uniforms either.
        .args(["--model", "glass", "--model", "sphere", "--model", model.to_str().unwrap()])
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
