//! `game`: the PBR material lab. `game` opens the viewer; `game render` renders headless.

mod bench;
mod cli;
mod scene;
mod viewer;

use std::process::ExitCode;

use clap::Parser as _;

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = match cli::Cli::try_parse() {
        Ok(cli) => cli,
        // Help and version go to stdout as clap prints them.
        Err(e) if !e.use_stderr() => {
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        // Usage errors: clap's own first line, alone, naming the argument and the problem.
        Err(e) => {
            let rendered = e.render().to_string();
            let line = rendered.lines().find(|l| !l.trim().is_empty()).unwrap_or("error: invalid arguments");
            eprintln!("{line} (see --help)");
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Some(cli::Command::Render(args)) => render(&args),
        Some(cli::Command::Bench(args)) => bench::run(&args),
        None => viewer::run(cli.scene),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// `game render`: one frame to a file.
fn render(args: &cli::RenderArgs) -> anyhow::Result<()> {
    // Refuse a bad output path before spending time on the GPU.
    engine::ImageFormat::from_path(&args.out)?;
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty())
        && !dir.is_dir()
    {
        anyhow::bail!("{}: the folder {} does not exist", args.out.display(), dir.display());
    }
    // The model file is parsed and its images decoded while the device and pipelines are made.
    let (gpu_and_renderer, parsed) = std::thread::scope(|s| {
        let parse = s.spawn(|| scene::parse_model(&args.scene));
        let made = engine::Gpu::headless().and_then(|gpu| {
            let mut renderer = engine::Renderer::new(&gpu, args.width, args.height)?;
            renderer.warm_up()?;
            Ok((gpu, renderer))
        });
        (made, parse.join())
    });
    let (gpu, mut renderer) = gpu_and_renderer?;
    let parsed = parsed.map_err(|_| anyhow::anyhow!("the model parser panicked"))??;
    log::info!("rendering on {}", gpu.describe());
    let (mut world, _, _) = scene::build(&mut renderer, &args.scene, parsed)?;
    let image = renderer.render_image(&mut world)?;
    image.save(&args.out)?;
    println!("wrote {} ({}x{}, {})", args.out.display(), args.width, args.height, gpu.describe());
    Ok(())
}
