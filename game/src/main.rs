//! `game`: the PBR material lab. `game` opens the viewer; `game render` renders headless.

mod assets;
mod bench;
mod cli;
mod lights;
mod reference;
mod scene;
mod soak;
mod viewer;

use std::process::ExitCode;

use clap::{CommandFactory as _, FromArgMatches as _};

/// When `main` started: benchmarks count start-up from here.
static PROCESS_START: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();

/// The instant `main` started (the process's start, to within its loading).
pub fn process_start() -> std::time::Instant {
    *PROCESS_START.get_or_init(std::time::Instant::now)
}

fn main() -> ExitCode {
    process_start();
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let parsed = cli::Cli::command().try_get_matches().and_then(|m| Ok((cli::Cli::from_arg_matches(&m)?, m)));
    let (cli, matches) = match parsed {
        Ok(parsed) => parsed,
        // Help and version go to stdout as clap prints them.
        Err(e) if !e.use_stderr() => {
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        // Usage errors: one line, naming the argument and the problem.
        Err(e) => {
            eprintln!("{} (see --help)", usage_error_line(&e.render().to_string()));
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Some(cli::Command::Render(args)) => render(&args),
        Some(cli::Command::Bench(args)) => bench::run(&args),
        Some(cli::Command::BakeIbl(args)) => bake_ibl(&args),
        Some(cli::Command::Reference(args)) => reference::reference(&args),
        Some(cli::Command::Compare(args)) => reference::compare(&args),
        Some(cli::Command::Soak(args)) => match soak::run(&args) {
            Ok(true) => Ok(()),
            Ok(false) => {
                eprintln!("error: soak: memory did not return to where it started (see above)");
                return ExitCode::FAILURE;
            }
            Err(e) => Err(e),
        },
        None => {
            // The options given on the command line win over the viewer's saved settings.
            let given = matches
                .ids()
                .filter(|id| matches.value_source(id.as_str()) == Some(clap::parser::ValueSource::CommandLine))
                .map(|id| id.to_string())
                .collect();
            let mut scene = cli.scene;
            assets::first_run(&mut scene, &given);
            viewer::run(scene, given)
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// clap's error as one line: its first line and the indented detail lines right below it (the
/// missing arguments, the possible values), up to the first blank line.
fn usage_error_line(rendered: &str) -> String {
    let mut lines = rendered.lines().skip_while(|l| l.trim().is_empty());
    let first = lines.next().unwrap_or("error: invalid arguments").trim_end().to_string();
    lines
        .take_while(|l| l.starts_with(' ') && !l.trim().is_empty())
        .fold(first, |line, detail| format!("{line} {}", detail.trim()))
}

/// Refuses what would fail a one-image command (`command`: render, reference) before any GPU
/// work: an output path of no supported format or in a missing folder, several figures, a model
/// file that cannot be opened. Returns the output's format.
pub(crate) fn check_one_frame(
    command: &str,
    out: &std::path::Path,
    scene: &cli::SceneArgs,
) -> anyhow::Result<engine::ImageFormat> {
    let format = engine::ImageFormat::from_path(out)?;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty())
        && !dir.is_dir()
    {
        anyhow::bail!("{}: the folder {} does not exist", out.display(), dir.display());
    }
    if scene.models.len() > 1 {
        anyhow::bail!("{command} draws one figure, but --model was given {} times", scene.models.len());
    }
    if let Some(engine::FigureSource::File(path)) = scene.models.first() {
        std::fs::File::open(path).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    }
    Ok(format)
}

/// `game render`: one frame to a file, or a sequence (--frames) of the clip and an orbit.
fn render(args: &cli::RenderArgs) -> anyhow::Result<()> {
    let Some(out) = &args.out else {
        print!("{}", engine::ShadingMode::listing());
        return Ok(());
    };
    check_one_frame("render", out, &args.scene)?;
    let pattern = out.to_string_lossy();
    if args.frames > 1 && !pattern.contains("{frame}") {
        anyhow::bail!("--frames {}: --out must contain {{frame}} (e.g. turntable-{{frame}}.png)", args.frames);
    }
    // The model file is parsed and its images decoded while the environment is read, the device
    // made and the pipelines of the frame built (for its settings and environment).
    let load = scene::start_model(&args.scene);
    let (gpu_and_renderer, environment) = std::thread::scope(|s| {
        let environment = s.spawn(|| scene::read_environment(&args.scene));
        let made =
            engine::Gpu::headless().and_then(|gpu| Ok((engine::Renderer::new(&gpu, args.width, args.height)?, gpu)));
        (made, environment.join())
    });
    let panicked = |what: &str| anyhow::anyhow!("the {what} reader panicked");
    let (loaded, mut timings) = environment.map_err(|_| panicked("environment"))??;
    let (mut renderer, gpu) = gpu_and_renderer?;
    log::info!("rendering on {}", gpu.describe());
    scene::apply_environment(&mut renderer, &args.scene, loaded, &mut timings)?;
    scene::apply_settings(&mut renderer, &args.scene)?;
    engine::warm_up(&mut renderer)?;
    let (mut world, _, entities, orbit) =
        scene::build(&mut renderer, &args.scene, scene::figure_list(&args.scene, false), load)?;
    if args.frames == 1 {
        let image = engine::render_image(&mut world, &mut renderer)?;
        image.save(out)?;
        println!("wrote {} ({}x{}, {})", out.display(), args.width, args.height, gpu.describe());
        return Ok(());
    }
    let digits = (args.frames - 1).to_string().len().max(4);
    let show = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let started = std::time::Instant::now();
    for frame in 0..args.frames {
        if frame > 0 {
            engine::advance_animations(&mut world, 1.0 / args.fps);
        }
        let turned =
            engine::OrbitCamera { theta: orbit.theta + args.orbit * frame as f32 / args.frames as f32, ..orbit };
        if let Ok(mut transform) = world.get::<&mut engine::Transform>(entities.camera) {
            *transform = turned.transform();
        }
        let image = engine::render_image(&mut world, &mut renderer)?;
        let path = std::path::PathBuf::from(pattern.replace("{frame}", &format!("{frame:0digits$}")));
        image.save(&path)?;
        if show {
            progress_bar(frame + 1, args.frames, started.elapsed());
        }
    }
    if show {
        eprintln!();
    }
    println!(
        "wrote {} frames to {} ({}x{}, {:.1} s, {})",
        args.frames,
        pattern,
        args.width,
        args.height,
        started.elapsed().as_secs_f64(),
        gpu.describe()
    );
    Ok(())
}

/// A sequence's progress on stderr: a bar, the frames done and the time left.
fn progress_bar(done: u32, total: u32, elapsed: std::time::Duration) {
    let fraction = done as f64 / total.max(1) as f64;
    let filled = (fraction * 30.0).round() as usize;
    let left = elapsed.as_secs_f64() * (1.0 - fraction) / fraction.max(1e-9);
    eprint!("\r[{}{}] {done}/{total} frames  {left:.0} s left ", "#".repeat(filled), " ".repeat(30 - filled.min(30)));
    let _ = std::io::Write::flush(&mut std::io::stderr());
}

/// `game bake-ibl`: an environment's maps as files.
fn bake_ibl(args: &cli::BakeIblArgs) -> anyhow::Result<()> {
    let settings = args.settings();
    settings.validate()?;
    let mut timings = engine::IblTimings::default();
    let engine::ibl::LoadedSource::Bake(source) = engine::ibl::read_source(&args.env, &settings, None, &mut timings)?
    else {
        anyhow::bail!("no cache was given, so the source must be baked");
    };
    let gpu = engine::Gpu::headless()?;
    let mut renderer = engine::Renderer::new(&gpu, 1, 1)?;
    let start = std::time::Instant::now();
    let maps = renderer.bake_environment(source, settings)?;
    let baked = renderer.download_environment(&maps)?;
    let seconds = start.elapsed().as_secs_f64();
    let files = engine::ibl::export::write_bake(&baked, &args.out, &args.env.describe())?;
    println!(
        "wrote {} files to {} (decode {:.3} s, bake and read back {seconds:.3} s, {})",
        files.len(),
        args.out.display(),
        timings.decode,
        gpu.describe()
    );
    Ok(())
}
