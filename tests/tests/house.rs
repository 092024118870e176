//! The house rules the code review keeps (issue 24), checked on the sources themselves: no file
//! under `engine/src` over 600 lines, and the renderer knowing nothing of the systems above it
//! (the README's Layers). Function length in WGSL is `tests/tests/shaders.rs`'s; parameter counts
//! are clippy's (`clippy.toml`, run by `.ci/run` with `-D warnings`).

use std::path::{Path, PathBuf};

fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    out
}

fn engine_src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../engine/src")
}

#[test]
fn no_engine_file_is_over_600_lines() {
    let files = rust_files(&engine_src());
    assert!(files.len() > 50, "found only {} files", files.len());
    for file in files {
        let lines = std::fs::read_to_string(&file).unwrap().lines().count();
        assert!(lines <= 600, "{}: {lines} lines (at most 600: split it by what it does)", file.display());
    }
}

/// The code lines of `source` (comments left out), which name `what`.
fn code_naming<'a>(source: &'a str, what: &str) -> Vec<&'a str> {
    source.lines().filter(|l| !l.trim_start().starts_with("//") && l.contains(what)).collect()
}

#[test]
fn the_renderer_imports_nothing_from_the_systems() {
    for file in rust_files(&engine_src().join("render")) {
        let source = std::fs::read_to_string(&file).unwrap();
        for what in ["crate::systems", "super::super::systems", "engine::systems"] {
            let lines = code_naming(&source, what);
            assert!(lines.is_empty(), "{} uses the systems layer: {lines:?}", file.display());
        }
    }
    // The scanner itself: a doc link is allowed, code is not.
    let sample = "/// see [`crate::systems::run_frame`]\nuse crate::systems::upload_lights;";
    assert_eq!(code_naming(sample, "crate::systems"), vec!["use crate::systems::upload_lights;"]);
}
