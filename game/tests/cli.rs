//! The `game` binary as a user runs it: help text, argument errors, output errors, a real render.

use std::process::Command;

fn game(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_game")).args(args).output().expect("run game")
}

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// stderr without the noise Mesa prints on machines without a Wayland session.
fn error_lines(out: &std::process::Output) -> Vec<String> {
    stderr(out)
        .lines()
        .filter(|l| l.starts_with("error"))
        .filter(|l| !l.contains("XDG_RUNTIME_DIR"))
        .map(String::from)
        .collect()
}

#[test]
fn help_describes_the_viewer_and_the_render_subcommand() {
    let out = game(&["--help"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in ["render", "--base-color", "--light-dir", "--tonemap", "--camera-orbit", "WGPU_BACKEND"] {
        assert!(text.contains(needle), "--help lacks {needle}:\n{text}");
    }
    let out = game(&["render", "--help"]);
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in ["--out", "--width", "--height", "--background", "--exposure", "--fov", "--target", "neutral", "aces"]
    {
        assert!(text.contains(needle), "render --help lacks {needle}:\n{text}");
    }
}

#[test]
fn bad_arguments_give_one_line_and_exit_code_2() {
    for args in [
        &["render", "--out", "x.png", "--metallic", "1.5"][..],
        &["render", "--out", "x.png", "--base-color", "1,2"],
        &["render", "--out", "x.png", "--tonemap", "filmic"],
        &["render", "--out", "x.png", "--width", "0"],
        &["render", "--out", "x.png", "--camera-orbit", "0,90,-1"],
        &["render", "--out", "x.png", "--light-dir", "0,0,0"],
        &["render"],
    ] {
        let out = game(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        let text = stderr(&out);
        let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
        assert_eq!(lines.len(), 1, "{args:?}: {lines:?}");
        assert!(lines[0].starts_with("error:"), "{args:?}: {lines:?}");
    }
}

#[test]
fn bad_output_paths_fail_before_rendering() {
    let out = game(&["render", "--out", "picture.bmp"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(error_lines(&out).iter().any(|l| l.contains("use .png or .exr")), "{}", stderr(&out));
    let out = game(&["render", "--out", "/no/such/folder/x.png"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(error_lines(&out).iter().any(|l| l.contains("/no/such/folder")), "{}", stderr(&out));
}

#[test]
fn a_missing_adapter_is_a_one_line_error() {
    // No Metal adapter exists on Linux: the same path as a machine without any driver.
    let out = Command::new(env!("CARGO_BIN_EXE_game"))
        .args(["render", "--out", "x.png"])
        .env("WGPU_BACKEND", "metal")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let lines = error_lines(&out);
    assert_eq!(lines.len(), 1, "{}", stderr(&out));
    assert!(lines[0].contains("no GPU adapter"), "{lines:?}");
}

#[test]
fn render_writes_the_expected_png() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("sphere.png");
    let _ = std::fs::remove_file(&path);
    let out = game(&[
        "render",
        "--out",
        path.to_str().unwrap(),
        "--width",
        "96",
        "--height",
        "64",
        "--base-color",
        "0.9,0.1,0.1",
        "--background",
        "transparent",
    ]);
    if !out.status.success() && std::env::var_os("CI").is_none() && stderr(&out).contains("no GPU adapter") {
        eprintln!("skipping: no GPU adapter");
        return;
    }
    assert!(out.status.success(), "{}", stderr(&out));
    let image = image::open(&path).unwrap().to_rgba8();
    assert_eq!(image.dimensions(), (96, 64));
    assert_eq!(image.get_pixel(1, 1)[3], 0, "transparent corner");
    let centre = image.get_pixel(48, 32);
    assert_eq!(centre[3], 255);
    assert!(centre[0] > 100 && centre[1] < 60 && centre[2] < 60, "a lit red sphere: {centre:?}");
}

#[test]
fn negative_comma_separated_values_parse() {
    // The .bmp extension fails after parsing (exit 1), so exit 1 proves the values were accepted.
    let out = game(&[
        "render",
        "--out",
        "x.bmp",
        "--light-dir",
        "-1,-1,-1",
        "--camera-orbit",
        "-30,95,3",
        "--target",
        "-0.5,0,0",
        "--exposure",
        "-1.5",
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
}

fn shared_model(rel: &str) -> Option<std::path::PathBuf> {
    let assets = std::env::var_os("PBR_ASSETS")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/assets"));
    let path = assets.join("models").join(rel);
    if path.is_file() {
        return Some(path);
    }
    assert!(std::env::var_os("CI").is_none(), "CI is set but {} is missing", path.display());
    eprintln!("skipping: {} is missing", path.display());
    None
}

#[test]
fn render_frames_a_gltf_model_and_bench_reports_json() {
    let Some(model) = shared_model("Box/glTF-Binary/Box.glb") else { return };
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("box.png");
    let out = game(&[
        "render",
        "--out",
        path.to_str().unwrap(),
        "--model",
        model.to_str().unwrap(),
        "--width",
        "64",
        "--height",
        "64",
        "--light-dir",
        "0,0,-1",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let image = image::open(&path).unwrap().to_rgba8();
    let centre = image.get_pixel(32, 32);
    assert!(centre[0] > 2 * centre[1].max(centre[2]) && centre[0] > 60, "the red box fills the centre: {centre:?}");

    let out = game(&["bench", "--runs", "1", "--size", "32", "--model", model.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let json = String::from_utf8_lossy(&out.stdout);
    for key in ["\"load_to_first_frame\":", "\"decode\":", "\"upload\":", "\"first_frame\":"] {
        assert!(json.contains(key), "bench output lacks {key}: {json}");
    }
}

#[test]
fn a_broken_model_path_is_a_one_line_error() {
    let out = game(&["render", "--out", "x.png", "--model", "/no/such/model.gltf"]);
    assert_eq!(out.status.code(), Some(1));
    let lines = error_lines(&out);
    assert_eq!(lines.len(), 1, "{}", stderr(&out));
    assert!(lines[0].contains("/no/such/model.gltf"), "{lines:?}");
}
