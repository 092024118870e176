// Shared by the model targets: the loader reads files, so each input is written to a file of
// this process's own first.

use std::path::PathBuf;

/// Loads `bytes` as a model file with extension `ext` (through every check of the engine's
/// import: JSON, GLB, URIs, accessors, geometry, images).
pub fn load_model(bytes: &[u8], ext: &str) {
    let path: PathBuf = std::env::temp_dir().join(format!("engine-fuzz-{}.{ext}", std::process::id()));
    if std::fs::write(&path, bytes).is_ok() {
        let _ = engine::assets::gltf::parse_gltf(&path, None);
    }
}
