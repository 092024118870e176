//! Shared test harness: one GPU device per test binary, and the CPU-side helpers the pixel tests
//! compare renders with.

use std::sync::OnceLock;

use engine::Gpu;

/// The test binary's device, created once. Without an adapter the GPU tests are skipped locally
/// with a message; when `CI` is set that is a failure.
pub fn gpu() -> Option<&'static Gpu> {
    static GPU: OnceLock<Option<Gpu>> = OnceLock::new();
    let gpu = GPU.get_or_init(|| match Gpu::headless() {
        Ok(gpu) => {
            eprintln!("GPU tests on {}", gpu.describe());
            Some(gpu)
        }
        Err(e) => {
            if std::env::var_os("CI").is_some() {
                panic!("CI is set but no GPU adapter is available: {e}");
            }
            eprintln!("skipping GPU test: {e}");
            None
        }
    });
    gpu.as_ref()
}

/// Relative difference |a - b| / max(|b|, floor), per component, the largest of three.
pub fn relative_error(actual: [f32; 3], expected: [f32; 3], floor: f32) -> f32 {
    (0..3).map(|i| (actual[i] - expected[i]).abs() / expected[i].abs().max(floor)).fold(0.0, f32::max)
}

/// A scratch folder for files a test writes (under `target/`, so `cargo clean` removes it).
pub fn scratch_dir(name: &str) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/test-scratch").join(name);
    std::fs::create_dir_all(&dir).expect("create scratch dir");
    dir
}
