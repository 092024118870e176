//! The `game` binary as a user runs it: help text, argument errors, output errors, a real render.

use std::process::Command;

/// Runs the binary with its environment cache in the test's own folder (not the user's).
fn game(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_game"))
        .args(args)
        .env("PBR_IBL_CACHE", scratch("ibl-cache"))
        .output()
        .expect("run game")
}

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli").join(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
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
    for needle in [
        "--out",
        "--width",
        "--height",
        "--background",
        "--exposure",
        "--fov",
        "--target",
        "neutral",
        "aces",
        "--env",
        "--env-rotation",
        "--env-intensity",
        "--mode",
        "--list-modes",
        "aces-narkowicz",
        "agx",
        "--visibility",
        "--diffuse",
        "burley",
    ] {
        assert!(text.contains(needle), "render --help lacks {needle}:\n{text}");
    }
    let out = game(&["bake-ibl", "--help"]);
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in ["--env", "--out", "--size", "--mips", "--samples", "{face}", "px nx py ny pz nz"] {
        assert!(text.contains(needle), "bake-ibl --help lacks {needle}:\n{text}");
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
        &["render", "--out", "x.png", "--camera-orbit", "0"],
        &["render", "--out", "x.png", "--camera-orbit", "0,90,3,4"],
        &["render", "--out", "x.png", "--light-dir", "0,0,0"],
        &["render"],
        &["render", "--out", "x.png", "--mode", "specular"],
        &["render", "--out", "x.png", "--diffuse", "oren-nayar"],
        &["render", "--out", "x.png", "--light", "laser"],
        &["render", "--out", "x.png", "--light", "spot:inner=40:outer=20"],
        &["render", "--out", "x.png", "--msaa", "2"],
        &["render", "--out", "x.png", "--shadow-map-size", "16"],
        &["render", "--out", "x.png", "--shadow-filter", "pcss"],
        &["render", "--out", "x.png", "--shadow-cascades", "5"],
        &["render", "--out", "x.png", "--shadow-normal-bias", "-1"],
        &["reference", "--out", "x.png", "--shadow-depth-bias", "100"],
    ] {
        let out = game(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        let text = stderr(&out);
        let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
        assert_eq!(lines.len(), 1, "{args:?}: {lines:?}");
        assert!(lines[0].starts_with("error:"), "{args:?}: {lines:?}");
    }
    // The line keeps clap's details: what is missing, and what would be accepted.
    let missing = stderr(&game(&["render"]));
    assert!(missing.contains("--out"), "{missing}");
    let unknown = stderr(&game(&["render", "--out", "x.png", "--tonemap", "filmic"]));
    assert!(unknown.contains("possible values") && unknown.contains("neutral"), "{unknown}");
    // A negative number reaches the option's own check instead of reading as a flag.
    let negative = stderr(&game(&["render", "--out", "x.png", "--env-intensity", "-2"]));
    assert!(negative.contains("-2 is negative"), "{negative}");
}

#[test]
fn list_modes_prints_one_line_per_mode_and_every_name_is_accepted() {
    let out = game(&["render", "--list-modes"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    let names: Vec<&str> = text.lines().filter_map(|l| l.split_whitespace().next()).collect();
    assert_eq!(names.len(), engine::ShadingMode::ALL.len(), "{text}");
    for mode in engine::ShadingMode::ALL {
        let line = text.lines().find(|l| l.split_whitespace().next() == Some(mode.name()));
        assert!(line.is_some_and(|l| l.contains(mode.description())), "{}: {text}", mode.name());
    }
    // An unknown mode's error names the accepted ones.
    let unknown = stderr(&game(&["render", "--out", "x.png", "--mode", "specular"]));
    assert!(unknown.contains("direct-specular") && unknown.contains("shading-normal"), "{unknown}");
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
        "--mode",
        "direct",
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
fn render_draws_the_sphere_grid_and_an_orbit_without_radius_keeps_the_framed_one() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli");
    std::fs::create_dir_all(&dir).unwrap();
    let render = |name: &str, extra: &[&str]| {
        let path = dir.join(name);
        let mut args = vec!["render", "--out", path.to_str().unwrap(), "--width", "112", "--height", "112"];
        args.extend(["--background", "transparent", "--light-dir", "0,0,-1"]);
        args.extend_from_slice(extra);
        let out = game(&args);
        assert!(out.status.success(), "{args:?}: {}", stderr(&out));
        image::open(&path).unwrap().to_rgba8()
    };
    let grid = render("grid.png", &["--model", "grid"]);
    // Seven rows and seven columns of spheres: a scan line through a row's centres crosses
    // seven covered spans with transparent background between them.
    let spans = |y: u32| {
        let lit: Vec<bool> = (0..112).map(|x| grid.get_pixel(x, y)[3] > 0).collect();
        lit.windows(2).filter(|w| !w[0] && w[1]).count() + usize::from(lit[0])
    };
    let counts: Vec<usize> = (0..112).map(spans).collect();
    assert_eq!(counts.iter().max(), Some(&7), "spheres along the scan lines of the grid: {counts:?}");
    // And seven bands of rows: scan lines through spheres alternate with empty ones.
    let rows = counts.windows(2).filter(|w| w[0] == 0 && w[1] > 0).count() + usize::from(counts[0] > 0);
    assert_eq!(rows, 7, "{counts:?}");
    // `THETA,PHI` keeps the framed radius: the same image as giving it (1.1 / sin 22.5°).
    let radius = 1.1 / (22.5f32.to_radians()).sin();
    let short = render("orbit-short.png", &["--camera-orbit", "25,80"]);
    let full = render("orbit-full.png", &["--camera-orbit", &format!("25,80,{radius}")]);
    assert!(short.as_raw().iter().zip(full.as_raw()).all(|(a, b)| a.abs_diff(*b) <= 1));
    assert_ne!(short.as_raw(), render("orbit-near.png", &["--camera-orbit", "25,80,2"]).as_raw());
}

#[test]
fn the_floor_catches_the_suns_shadow_and_no_shadows_turns_it_off() {
    let dir = scratch("floor");
    let render = |name: &str, extra: &[&str]| {
        let path = dir.join(name);
        let mut args = vec!["render", "--out", path.to_str().unwrap(), "--width", "64", "--height", "64"];
        args.extend(["--floor", "--mode", "shadow", "--light-dir", "0.4,-0.8,0.4", "--camera-orbit", "0,60"]);
        args.extend(["--background", "transparent"]);
        args.extend_from_slice(extra);
        let out = game(&args);
        assert!(out.status.success(), "{args:?}: {}", stderr(&out));
        image::open(&path).unwrap().to_rgba8()
    };
    // The shadow mode is the sun's visibility: the sphere's shadow on the floor is black where
    // shadows are on, and nothing is shadowed with --no-shadows.
    let dark = |image: &image::RgbaImage| image.pixels().filter(|p| p[3] == 255 && p[0] < 10).count();
    let shadowed = render("shadowed.png", &["--shadow-filter", "tent", "--shadow-map-size", "512"]);
    let unshadowed = render("unshadowed.png", &["--no-shadows"]);
    assert!(dark(&shadowed) > 100, "{} shadowed pixels", dark(&shadowed));
    assert_eq!(dark(&unshadowed), 0);
}

#[test]
fn added_lights_light_the_figure_and_msaa_1_has_hard_edges() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli");
    std::fs::create_dir_all(&dir).unwrap();
    let render = |name: &str, extra: &[&str]| {
        let path = dir.join(name);
        let mut args = vec!["render", "--out", path.to_str().unwrap(), "--width", "64", "--height", "64"];
        args.extend(["--background", "transparent", "--env", "0,0,0", "--light-intensity", "0"]);
        args.extend_from_slice(extra);
        let out = game(&args);
        assert!(out.status.success(), "{args:?}: {}", stderr(&out));
        image::open(&path).unwrap().to_rgba8()
    };
    // No sun and a black environment: a black sphere; a point light in front lights its centre.
    let dark = render("dark.png", &[]);
    assert!(dark.get_pixel(32, 32).0[..3].iter().all(|&c| c < 3), "{:?}", dark.get_pixel(32, 32));
    let lit = render("point.png", &["--light", "point:position=0,0,2.5:intensity=20", "--msaa", "1"]);
    assert!(lit.get_pixel(32, 32)[0] > 100, "{:?}", lit.get_pixel(32, 32));
    // Two lights add up; a spot aimed away from the figure adds nothing.
    let away = render(
        "spot-away.png",
        &[
            "--light",
            "point:position=0,0,2.5:intensity=20",
            "--light",
            "spot:position=0,0,2.5:direction=0,0,1",
            "--msaa",
            "1",
        ],
    );
    assert_eq!(away.as_raw(), lit.as_raw());
    // Without MSAA the silhouette is hard: every pixel is covered or not.
    assert!(lit.pixels().all(|p| p[3] == 0 || p[3] == 255));
    let soft = render("point-msaa.png", &["--light", "point:position=0,0,2.5:intensity=20"]);
    assert!(soft.pixels().any(|p| p[3] > 0 && p[3] < 255), "MSAA 4x blends the edge");
}

#[test]
fn bench_scene_prints_one_json_line_per_run_with_every_field() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli");
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("frames.jsonl");
    let _ = std::fs::remove_file(&json);
    let args = ["bench", "--scene", "many-dynamic", "--n", "27", "--frames", "3", "--width", "48", "--height", "32"];
    let out = game(&[&args[..], &["--runs", "2", "--json-out", json.to_str().unwrap()]].concat());
    assert!(out.status.success(), "{}", stderr(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 2, "{stdout}");
    for line in &lines {
        for field in [
            "\"scene\":\"many-dynamic\"",
            "\"n\":27",
            "\"frames\":3",
            "\"width\":48",
            "\"height\":32",
            "\"msaa\":",
            "\"adapter\":",
            "\"backend\":",
            "\"median_frame_ms\":",
            "\"p90_frame_ms\":",
            "\"cpu_frame_ms\":",
            "\"gpu_frame_ms\":",
            "\"gpu_pass_ms\":",
            "\"startup_ms\":",
        ] {
            assert!(line.contains(field), "{field} missing from {line}");
        }
    }
    assert_eq!(
        std::fs::read_to_string(&json).unwrap().lines().collect::<Vec<_>>(),
        lines,
        "--json-out holds the same lines"
    );
    // A window is one run per process.
    let out = game(&["bench", "--scene", "helmet", "--window", "--runs", "2"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("--window runs once per process"), "{}", stderr(&out));
}

#[test]
fn render_takes_one_figure() {
    let out = game(&["render", "--out", "x.png", "--model", "sphere", "--model", "grid"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("render draws one figure, but --model was given 2 times"), "{}", stderr(&out));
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
    for key in ["\"file_to_first_frame\":", "\"decode\":", "\"upload\":", "\"first_frame\":", "\"next_frame\":"] {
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
    // Reported before any GPU work: on a machine without an adapter it is still the model's error.
    let out = Command::new(env!("CARGO_BIN_EXE_game"))
        .args(["render", "--out", "x.png", "--model", "/no/such/model.gltf"])
        .env("WGPU_BACKEND", "metal")
        .output()
        .unwrap();
    let lines = error_lines(&out);
    assert!(lines.len() == 1 && lines[0].contains("/no/such/model.gltf"), "{}", stderr(&out));
}

#[test]
fn a_model_path_that_is_a_folder_and_conflicting_options_are_one_line_errors() {
    let folder = scratch("a-folder");
    let out = game(&["render", "--out", "x.png", "--model", folder.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let lines = error_lines(&out);
    assert_eq!(lines.len(), 1, "{}", stderr(&out));
    assert!(lines[0].contains(&format!("{} is not a file", folder.display())), "{lines:?}");

    let out = game(&["render", "--out", "x.png", "--ibl-cache", "/tmp", "--no-ibl-cache"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let lines = error_lines(&out);
    assert_eq!(lines.len(), 1, "{}", stderr(&out));
    assert!(lines[0].contains("cannot be used with") && lines[0].ends_with("(see --help)"), "{lines:?}");
}

#[test]
fn invalid_bake_settings_are_one_line_errors() {
    let out_dir = scratch("bake-invalid");
    for (flag, value, expected) in [
        ("--size", "100", "error: invalid settings: specular size 100 must be a power of two in 1..=4096"),
        ("--samples", "0", "error: invalid settings: specular samples 0 must be in 1..=65536"),
        ("--mips", "1", "error: invalid settings: specular mips 1 must be in 2..=9 for size 256"),
    ] {
        let out = game(&["bake-ibl", "--env", "sky", "--out", out_dir.to_str().unwrap(), flag, value]);
        assert_eq!(out.status.code(), Some(1), "{flag} {value}: {}", stderr(&out));
        assert_eq!(error_lines(&out), vec![expected.to_string()], "{flag} {value}");
    }
}

/// Linear RGBA of pixel (x, y) of an EXR file.
fn exr_pixel(path: &std::path::Path, x: usize, y: usize) -> [f32; 4] {
    let image = exr::prelude::read_first_rgba_layer_from_file(
        path,
        |size, _| (size.width(), vec![[0.0f32; 4]; size.area()]),
        |(w, pixels): &mut (usize, Vec<[f32; 4]>), p, (r, g, b, a): (f32, f32, f32, f32)| {
            pixels[p.y() * *w + p.x()] = [r, g, b, a]
        },
    )
    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let (w, pixels) = &image.layer_data.channel_data.pixels;
    pixels[y * w + x]
}

#[test]
fn a_white_environment_renders_a_white_furnace() {
    let path = scratch("furnace").join("furnace.exr");
    let out = game(&[
        "render",
        "--out",
        path.to_str().unwrap(),
        "--width",
        "64",
        "--height",
        "64",
        "--env",
        "white",
        "--mode",
        "indirect",
        "--tonemap",
        "none",
        "--base-color",
        "1,1,1",
        "--metallic",
        "1",
        "--roughness",
        "0.7",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    // Centre of the sphere and a background corner: radiance 1 (within the furnace test's 2%).
    for (x, y) in [(32, 32), (1, 1)] {
        let [r, g, b, _] = exr_pixel(&path, x, y);
        for c in [r, g, b] {
            assert!((c - 1.0).abs() < 0.02, "pixel ({x}, {y}) = {r}, {g}, {b}");
        }
    }
}

#[test]
fn bake_ibl_writes_faces_mips_sh_luts_sheen_and_manifest_and_reads_faces_back() {
    let dir = scratch("bake");
    let _ = std::fs::remove_dir_all(&dir);
    let out = game(&["bake-ibl", "--env", "0.5,1,2", "--out", dir.to_str().unwrap(), "--size", "16", "--mips", "3"]);
    assert!(out.status.success(), "{}", stderr(&out));
    for mip in 0..3 {
        for face in ["px", "nx", "py", "ny", "pz", "nz"] {
            let path = dir.join(format!("specular_m{mip}_{face}.exr"));
            let [r, g, b, _] = exr_pixel(&path, 0, 0);
            // A uniform environment prefilters to itself at every roughness.
            assert!(
                (r - 0.5).abs() < 0.01 && (g - 1.0).abs() < 0.01 && (b - 2.0).abs() < 0.02,
                "{path:?}: {r} {g} {b}"
            );
        }
    }
    let [r, _, _, _] = exr_pixel(&dir.join("irradiance_py.exr"), 3, 3);
    assert!((r - 0.5).abs() < 0.01, "irradiance / pi of uniform 0.5 is 0.5: {r}");
    let [a, b, e, _] = exr_pixel(&dir.join("brdf_lut.exr"), 127, 0);
    assert!(a > 0.9 && b < 0.1 && (a + b - e).abs() < 1e-3, "LUT at n.v = 1, roughness 0: {a} {b} {e}");
    // The sheen's Charlie-prefiltered cube: a uniform environment prefilters to itself too.
    for mip in 0..3 {
        for face in ["px", "nz"] {
            let path = dir.join(format!("sheen_m{mip}_{face}.exr"));
            let [r, g, b, _] = exr_pixel(&path, 1, 1);
            assert!(
                (r - 0.5).abs() < 0.01 && (g - 1.0).abs() < 0.01 && (b - 2.0).abs() < 0.02,
                "{path:?}: {r} {g} {b}"
            );
        }
    }
    // Its tables: the same E_sheen in both files, grey, in [0, 1), at every n.v and roughness;
    // a smooth sheen reflects only at grazing view (0 head-on), a rough one more towards grazing
    // (measured: 0.16 head-on, 0.35 at n.v 0.5, 0.71 at 0.07).
    let e = |x: usize, y: usize| exr_pixel(&dir.join("sheen_albedo.exr"), x, y)[0];
    assert!(e(127, 8) < 1e-3 && e(8, 8) > e(127, 8));
    assert!(e(127, 127) > 0.1 && e(64, 127) > e(127, 127) && e(8, 127) > e(64, 127));
    for (x, y) in [(127, 127), (127, 64), (64, 127), (8, 127), (127, 8)] {
        let charlie = exr_pixel(&dir.join("charlie_lut.exr"), x, y);
        let albedo = exr_pixel(&dir.join("sheen_albedo.exr"), x, y);
        eprintln!("E_sheen at texel ({x}, {y}): {charlie:?}");
        assert_eq!(charlie, albedo, "({x}, {y})");
        assert!(charlie[0] == charlie[1] && charlie[1] == charlie[2], "({x}, {y}): {charlie:?}");
        assert!(charlie[0] >= 0.0 && charlie[0] < 1.0, "({x}, {y}): {charlie:?}");
    }
    let manifest = std::fs::read_to_string(dir.join("manifest.json")).unwrap();
    let manifest: serde_json::Value = serde_json::from_str(&manifest).unwrap();
    assert_eq!(manifest["specular"]["mips"], 3);
    assert_eq!(manifest["specular"]["roughness"][2], 1.0);
    assert_eq!((manifest["sheen"]["mips"].clone(), manifest["sheen"]["size"].clone()), (3.into(), 16.into()));
    assert_eq!(manifest["charlie_lut"]["file"], "charlie_lut.exr");
    let sh: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("irradiance_sh.json")).unwrap()).unwrap();
    assert_eq!(sh["coefficients"].as_array().map(Vec::len), Some(9));

    // The faces just written are a valid cube-face source.
    let again = scratch("bake-again");
    let pattern = format!("{}/specular_m0_{{face}}.exr", dir.display());
    let out = game(&["bake-ibl", "--env", &pattern, "--out", again.to_str().unwrap(), "--size", "16", "--mips", "2"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let [r, g, b, _] = exr_pixel(&again.join("specular_m1_nz.exr"), 5, 6);
    assert!((r - 0.5).abs() < 0.01 && (g - 1.0).abs() < 0.01 && (b - 2.0).abs() < 0.02, "{r} {g} {b}");
}

#[test]
fn bad_environments_are_one_line_errors() {
    let garbage = scratch("bad-env").join("garbage.hdr");
    std::fs::write(&garbage, b"#?RADIANCE\nthis is not a panorama").unwrap();
    for env in ["/no/such/panorama.hdr", garbage.to_str().unwrap()] {
        let out = game(&["render", "--out", "x.png", "--env", env]);
        assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
        let lines = error_lines(&out);
        assert_eq!(lines.len(), 1, "{}", stderr(&out));
        assert!(lines[0].contains(env), "{lines:?}");
    }
    // Out-of-range values are usage errors.
    for args in [["--env", "1,-1,0"], ["--env-intensity", "-2"], ["--mode", "sideways"]] {
        let out = game(&["render", "--out", "x.png", args[0], args[1]]);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
    }
}

#[test]
fn a_second_render_with_the_same_panorama_uses_the_cache() {
    let Some(panorama) = shared_model("../env/spiaggia_di_mondello_1k.hdr") else { return };
    let cache = scratch("own-cache");
    for entry in std::fs::read_dir(&cache).unwrap() {
        std::fs::remove_file(entry.unwrap().path()).unwrap();
    }
    let out_path = scratch("own-cache-out").join("beach.png");
    let args = [
        "render",
        "--out",
        out_path.to_str().unwrap(),
        "--width",
        "48",
        "--height",
        "48",
        "--env",
        panorama.to_str().unwrap(),
        "--ibl-cache",
        cache.to_str().unwrap(),
        "--env-rotation",
        "-90",
    ];
    assert!(game(&args).status.success());
    let entries: Vec<_> = std::fs::read_dir(&cache).unwrap().collect();
    assert_eq!(entries.len(), 1, "one cache entry per source and settings");
    let first = image::open(&out_path).unwrap().to_rgba8();
    assert!(game(&args).status.success());
    assert_eq!(std::fs::read_dir(&cache).unwrap().count(), 1);
    let second = image::open(&out_path).unwrap().to_rgba8();
    let diff = first.pixels().zip(second.pixels()).map(|(a, b)| a[0].abs_diff(b[0]) as u32).max().unwrap_or(0);
    assert!(diff <= 1, "a cached start renders what the bake rendered (max difference {diff})");
}

/// The JSON object on the last line of stdout.
fn json_line(out: &std::process::Output) -> serde_json::Value {
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout.lines().last().unwrap_or_default();
    serde_json::from_str(line).unwrap_or_else(|e| panic!("not JSON ({e}): {stdout}"))
}

#[test]
fn reference_and_compare_measure_the_raster_frame() {
    let dir = scratch("reference");
    let path = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let scene = ["--width", "64", "--height", "48", "--model", "grid", "--env", "0.5,0.6,0.7", "--no-ibl-cache"];
    let (raster_path, truth_path) = (path("raster.exr"), path("truth.exr"));
    let raster = [&["render", "--out", raster_path.as_str()][..], &scene].concat();
    let out = game(&raster);
    if !out.status.success() && std::env::var_os("CI").is_none() && stderr(&out).contains("no GPU adapter") {
        eprintln!("skipping: no GPU adapter");
        return;
    }
    assert!(out.status.success(), "{}", stderr(&out));
    let reference = [&["reference", "--out", truth_path.as_str(), "--spp", "16", "--seed", "3"][..], &scene].concat();
    let out = game(&reference);
    assert!(out.status.success(), "{}", stderr(&out));
    let summary = json_line(&out);
    assert_eq!(summary["spp"], 16);
    assert!(summary["samples_per_second"].as_f64().unwrap() > 0.0, "{summary}");
    assert!(summary["triangles"].as_u64().unwrap() > 1000, "{summary}");
    // Every bounce by default: a path meets more surfaces than the camera rays do, and traces
    // more rays than samples (shadow rays at every surface).
    assert_eq!(summary["transport"]["bounces"], engine::reference::ALL_BOUNCES, "{summary}");
    assert!(summary["mean_path_length"].as_f64().unwrap() > 1.0, "{summary}");
    assert!(
        summary["rays_per_second"].as_f64().unwrap() > summary["samples_per_second"].as_f64().unwrap(),
        "{summary}"
    );
    for (options, transport) in [
        (&["--bounces", "2"][..], serde_json::json!({"bounces": 2})),
        (&["--occlusion"], serde_json::json!({"bounces": 1})),
        (&["--unoccluded"], serde_json::json!("unoccluded")),
    ] {
        let other = path("other.exr");
        let run = [&["reference", "--out", other.as_str(), "--spp", "2"][..], options, &scene].concat();
        let out = game(&run);
        assert!(out.status.success(), "{options:?}: {}", stderr(&out));
        let summary = json_line(&out);
        assert_eq!(summary["transport"], transport, "{summary}");
        let length = summary["mean_path_length"].as_f64().unwrap();
        if transport == serde_json::json!("unoccluded") {
            // Nothing is traced past the camera rays.
            assert_eq!(length, 1.0, "{summary}");
            assert_eq!(summary["rays"], 64 * 48 * 2, "{summary}");
        } else {
            assert!(length > 1.0, "{summary}");
        }
    }
    // No bounce at all, and two light models at once, are refused by the parser.
    for options in [&["--bounces", "0"][..], &["--occlusion", "--unoccluded"], &["--bounces", "3", "--unoccluded"]] {
        let out = game(&[&["reference", "--out", "x.png"][..], options].concat());
        assert_eq!(out.status.code(), Some(2), "{options:?}: {}", stderr(&out));
    }
    // The EXR comes with a PNG through the same tone curve.
    let png = image::open(dir.join("truth.png")).unwrap().to_rgba8();
    assert_eq!(png.dimensions(), (64, 48));

    let out = game(&["compare", &path("truth.exr"), &path("raster.exr"), "--diff", &path("flip.png")]);
    assert!(out.status.success(), "{}", stderr(&out));
    let result = json_line(&out);
    let mean = result["mean_flip"].as_f64().unwrap();
    assert!(mean > 0.0 && mean < 0.15, "{result}");
    assert!(result["p99_flip"].as_f64().unwrap() >= mean, "{result}");
    assert_eq!(image::open(dir.join("flip.png")).unwrap().to_rgba8().dimensions(), (64, 48));
    // An image against itself: no error at all.
    let out = game(&["compare", &path("truth.png"), &path("truth.png")]);
    let same = json_line(&out);
    assert_eq!(same["mean_flip"].as_f64(), Some(0.0), "{same}");
    assert_eq!(same["rmse"].as_f64(), Some(0.0), "{same}");
    assert_eq!(same["psnr_db"], "inf", "{same}");
    // --max-flip turns the number into an exit code.
    let out = game(&["compare", &path("truth.exr"), &path("raster.exr"), "--max-flip", "0.0001"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(error_lines(&out).iter().any(|l| l.contains("over --max-flip")), "{}", stderr(&out));
}

#[test]
fn compare_and_reference_refuse_bad_input_in_one_line() {
    let dir = scratch("compare-bad");
    let small = dir.join("small.png");
    let large = dir.join("large.png");
    image::RgbaImage::new(8, 8).save(&small).unwrap();
    image::RgbaImage::new(9, 8).save(&large).unwrap();
    let garbage = dir.join("garbage.exr");
    std::fs::write(&garbage, b"not an exr").unwrap();
    let cases: [(&[&str], &str); 5] = [
        (&["compare", small.to_str().unwrap(), large.to_str().unwrap()], "differ in size"),
        (&["compare", small.to_str().unwrap(), "/no/such/image.png"], "/no/such/image.png"),
        (&["compare", small.to_str().unwrap(), garbage.to_str().unwrap()], "garbage.exr"),
        (&["reference", "--out", "x.bmp"], "use .png or .exr"),
        (&["reference", "--out", "x.png", "--mode", "prefiltered"], "no counterpart of mode 'prefiltered'"),
    ];
    for (args, expected) in cases {
        let out = game(args);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {}", stderr(&out));
        let lines = error_lines(&out);
        assert_eq!(lines.len(), 1, "{args:?}: {}", stderr(&out));
        assert!(lines[0].contains(expected), "{args:?}: {lines:?}");
    }
}

/// A folder for `name` whose own name holds a double quote, a backslash, a non-ASCII letter and a
/// zero-width space (U+200B): JSON escapes the quote and the backslash and may keep the rest as
/// they are, where Rust's `{:?}` writes U+200B as `\u{200b}`, which is not JSON.
fn odd_folder(name: &str) -> std::path::PathBuf {
    let dir = scratch(name).join("he\"lm \\ é\u{200b}");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// An 8x4 equirectangular EXR of one colour.
fn write_panorama(path: &std::path::Path) {
    exr::prelude::write_rgba_file(path, 8, 4, |_, _| (0.5f32, 0.6f32, 0.7f32, 1.0f32)).unwrap();
}

#[test]
fn json_output_holds_paths_with_quotes_and_non_ascii_exactly() {
    let dir = odd_folder("odd-paths");
    let model = dir.join("he\"lm é.glb");
    std::fs::write(&model, tests::samples::valid_glb()).unwrap();
    let out = game(&["bench", "--runs", "1", "--size", "16", "--model", model.to_str().unwrap()]);
    if !out.status.success() && std::env::var_os("CI").is_none() && stderr(&out).contains("no GPU adapter") {
        eprintln!("skipping: no GPU adapter");
        return;
    }
    assert!(out.status.success(), "{}", stderr(&out));
    let summary = json_line(&out);
    assert_eq!(summary["bench"], "load", "{summary}");
    assert_eq!(summary["model"].as_str(), model.to_str(), "{summary}");
    assert!(summary["median_s"]["file_to_first_frame"].as_f64().unwrap() > 0.0, "{summary}");

    // The environment bench and the bake's manifest name their source the same way.
    let panorama = dir.join("pano \"é\".exr");
    write_panorama(&panorama);
    let out = game(&["bench", "--runs", "1", "--env", panorama.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let summary = json_line(&out);
    assert_eq!(summary["env"].as_str(), panorama.to_str(), "{summary}");
    assert!(summary["settings"].as_str().is_some_and(|s| s.contains("specular_size")), "{summary}");

    let baked = dir.join("baked");
    let args = ["--size", "16", "--mips", "2", "--samples", "8", "--irradiance-size", "4", "--lut-size", "8"];
    let out = game(
        &[&["bake-ibl", "--env", panorama.to_str().unwrap(), "--out", baked.to_str().unwrap()][..], &args].concat(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(baked.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["source"].as_str(), panorama.to_str(), "{manifest}");
    assert_eq!(manifest["specular"]["roughness"], serde_json::json!([0.0, 1.0]), "{manifest}");
}

#[test]
fn bench_scenes_name_the_missing_asset_before_any_window_or_device() {
    // Run where ../shared/assets does not resolve, and with $PBR_ASSETS pointing nowhere.
    let cwd = scratch("no-assets/deeper/still");
    for assets in [None, Some("/no/such/assets")] {
        let expected = match assets {
            Some(a) => format!("{a}/models/DamagedHelmet/glTF/DamagedHelmet.gltf"),
            None => "../shared/assets/models/DamagedHelmet/glTF/DamagedHelmet.gltf".to_string(),
        };
        for window in [false, true] {
            let mut command = Command::new(env!("CARGO_BIN_EXE_game"));
            command.args(["bench", "--scene", "helmet", "--frames", "1", "--width", "32", "--height", "32"]);
            if window {
                command.arg("--window");
            }
            // No display: a window could not be made, so the error must come before one is tried.
            command.current_dir(&cwd).env_remove("DISPLAY").env_remove("WAYLAND_DISPLAY");
            match assets {
                Some(a) => command.env("PBR_ASSETS", a),
                None => command.env_remove("PBR_ASSETS"),
            };
            let out = command.env("PBR_IBL_CACHE", scratch("ibl-cache")).output().unwrap();
            assert_eq!(out.status.code(), Some(1), "window {window}: {}", stderr(&out));
            let lines = error_lines(&out);
            assert_eq!(lines.len(), 1, "window {window}: {}", stderr(&out));
            assert!(lines[0].contains(&expected), "window {window}: {lines:?}");
            assert!(lines[0].contains("scene helmet reads it"), "window {window}: {lines:?}");
        }
    }
    // The sphere grid needs only the panorama.
    let out = Command::new(env!("CARGO_BIN_EXE_game"))
        .args(["bench", "--scene", "spheres", "--window"])
        .current_dir(&cwd)
        .env("PBR_ASSETS", "/no/such/assets")
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let lines = error_lines(&out);
    assert!(lines.len() == 1 && lines[0].contains("/no/such/assets/env/spiaggia_di_mondello_1k.hdr"), "{lines:?}");
}

/// The positions of `gltf`'s first mesh primitive, read straight from its JSON and buffer (a
/// float VEC3 accessor, as DamagedHelmet's is), and its one node's rotation quaternion.
fn first_primitive_positions(gltf: &std::path::Path) -> (Vec<glam::Vec3>, glam::Quat) {
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(gltf).unwrap()).unwrap();
    let accessor =
        &doc["accessors"][doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"].as_u64().unwrap() as usize];
    assert_eq!((accessor["componentType"].as_u64(), accessor["type"].as_str()), (Some(5126), Some("VEC3")));
    let view = &doc["bufferViews"][accessor["bufferView"].as_u64().unwrap() as usize];
    let bin = std::fs::read(gltf.with_file_name(doc["buffers"][0]["uri"].as_str().unwrap())).unwrap();
    let start = (view["byteOffset"].as_u64().unwrap_or(0) + accessor["byteOffset"].as_u64().unwrap_or(0)) as usize;
    let stride = view["byteStride"].as_u64().unwrap_or(12) as usize;
    let positions = (0..accessor["count"].as_u64().unwrap() as usize)
        .map(|i| {
            let at = start + i * stride;
            let f = |k: usize| f32::from_le_bytes(bin[at + 4 * k..at + 4 * k + 4].try_into().unwrap());
            glam::Vec3::new(f(0), f(1), f(2))
        })
        .collect();
    let r = &doc["nodes"][0]["rotation"];
    let q = |i: usize| r[i].as_f64().unwrap_or(if i == 3 { 1.0 } else { 0.0 }) as f32;
    (positions, glam::Quat::from_xyzw(q(0), q(1), q(2), q(3)))
}

/// The pixel bounds (x0, y0, x1, y1, inclusive) of the pixels with alpha over half.
fn covered_bounds(image: &image::RgbaImage) -> (u32, u32, u32, u32) {
    let mut b = (u32::MAX, u32::MAX, 0, 0);
    for (x, y, p) in image.enumerate_pixels() {
        if p[3] > 127 {
            b = (b.0.min(x), b.1.min(y), b.2.max(x), b.3.max(y));
        }
    }
    b
}

#[test]
fn fit_none_frames_damaged_helmet_as_its_render_fidelity_scenario() {
    // The Khronos render-fidelity scenario for DamagedHelmet: an orbit of radius 3 about the
    // file's origin, theta 0, phi 90, a 45-degree vertical field of view, in the file's units.
    let Some(model) = shared_model("DamagedHelmet/glTF/DamagedHelmet.gltf") else { return };
    const SIZE: u32 = 96;
    let render = |fit: &str| {
        let path = scratch("fit").join(format!("helmet-{fit}.png"));
        let size = SIZE.to_string();
        let out = game(&[
            "render",
            "--out",
            path.to_str().unwrap(),
            "--model",
            model.to_str().unwrap(),
            "--fit",
            fit,
            "--camera-orbit",
            "0,90,3",
            "--fov",
            "45",
            "--background",
            "transparent",
            "--env",
            "white",
            "--width",
            &size,
            "--height",
            &size,
            "--msaa",
            "1",
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        covered_bounds(&image::open(&path).unwrap().to_rgba8())
    };
    // Where the helmet's vertices land: the node's rotation, then the camera at (0, 0, 3)
    // looking down -Z (glTF: +Y up), written here from the scenario, not from the engine.
    let (positions, rotation) = first_primitive_positions(&model);
    let focal = 1.0 / (22.5f32.to_radians()).tan();
    let half = SIZE as f32 * 0.5;
    let mut expected = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
    for p in positions {
        let w = rotation * p;
        let depth = 3.0 - w.z;
        let (x, y) = (half + half * focal * w.x / depth, half - half * focal * w.y / depth);
        expected = (expected.0.min(x), expected.1.min(y), expected.2.max(x), expected.3.max(y));
    }
    let clamp = |v: f32| v.clamp(0.0, SIZE as f32 - 1.0);
    let expected = [clamp(expected.0), clamp(expected.1), clamp(expected.2 - 1.0), clamp(expected.3 - 1.0)];
    let none = render("none");
    let got = [none.0, none.1, none.2, none.3].map(|v| v as f32);
    for (g, e) in got.iter().zip(expected) {
        assert!((g - e).abs() <= 1.5, "--fit none covers {got:?}; the scenario's projection is {expected:?}");
    }
    // The default fit does not: the helmet is scaled into the unit sphere, about 1.6 times
    // smaller, and its bounds' centre moved to the origin.
    let unit = render("unit");
    let (width_none, width_unit) = (none.2 - none.0, unit.2 - unit.0);
    assert!(width_unit * 5 < width_none * 4, "unit fit {unit:?} vs none {none:?}");
}

#[test]
fn render_poses_a_clip_writes_a_sequence_and_bench_times_skinned_figures() {
    let dir = scratch("animation");
    let pattern = dir.join("curl-{frame}.png");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let size = ["--width", "64", "--height", "64", "--background", "0.2,0.2,0.2"];
    let clip = ["--model", "tentacle", "--animation", "curl", "--time", "0.5"];
    let out = game(
        &[&["render", "--out", pattern.to_str().unwrap(), "--frames", "3", "--fps", "1"], &size[..], &clip].concat(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let frames: Vec<image::RgbaImage> =
        (0..3).map(|k| image::open(dir.join(format!("curl-{k:04}.png"))).unwrap().to_rgba8()).collect();
    // 0.5, 1.5 and 2.5 s into the 3 s curl: the middle frame bends furthest, the outer two alike.
    assert_ne!(frames[0], frames[1], "the pose changes between frames");
    let differing =
        |a: &image::RgbaImage, b: &image::RgbaImage| a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count();
    assert!(
        differing(&frames[0], &frames[2]) < differing(&frames[0], &frames[1]),
        "0.5 s and 2.5 s mirror each other in time"
    );
    // The one-frame render at the middle time is the sequence's middle frame.
    let single = dir.join("single.png");
    let one = ["--model", "tentacle", "--animation", "1", "--time", "1.5"];
    let out = game(&[&["render", "--out", single.to_str().unwrap()], &size[..], &one].concat());
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(image::open(&single).unwrap().to_rgba8(), frames[1], "--animation by index, --time");

    // Bad requests are one line each.
    let cases: [(&[&str], &str); 4] = [
        (&["render", "--out", "x.png", "--frames", "2"], "--out must contain {frame}"),
        (&["render", "--out", "x.png", "--model", "sphere", "--variant", "red"], "the figure has no material variants"),
        (
            &["render", "--out", "x.png", "--model", "tentacle", "--animation", "walk"],
            "the figure's clips are 0: sway, 1: curl, 2: glow",
        ),
        (&["render", "--out", "x.png", "--model", "sphere", "--animation", "0"], "the figure has no animations"),
    ];
    for (args, expected) in cases {
        let out = game(args);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let lines = error_lines(&out);
        assert!(lines.len() == 1 && lines[0].contains(expected), "{args:?}: {lines:?}");
    }

    let out = game(&["bench", "--scene", "skinned", "--n", "3", "--frames", "2", "--width", "48", "--height", "32"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let line = json_line(&out);
    assert_eq!(line["scene"], "skinned");
    assert_eq!(line["skinned"]["entities"], 3);
    for field in ["cpu_us_per_entity", "systems_us_per_entity", "wall_ns_per_vertex"] {
        assert!(line["skinned"][field].as_f64().is_some_and(|v| v > 0.0), "{field}: {line}");
    }
    // GPU time per vertex where the adapter has timestamps (null where it has none).
    let gpu = &line["skinned"]["gpu_ns_per_vertex"];
    assert!(
        gpu.is_null() == line["gpu_frame_ms"].is_null() && (gpu.is_null() || gpu.as_f64().unwrap() > 0.0),
        "{line}"
    );
}
