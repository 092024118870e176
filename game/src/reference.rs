//! `game reference` (the CPU reference renderer on the scene `game render` would draw) and
//! `game compare` (how far one image is from another).

use std::io::Write as _;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use engine::compare::{CompareImage, DisplayTransform};
use engine::reference::{Environment, Reference, ReferenceOptions};

use crate::cli::{CompareArgs, ReferenceArgs};
use crate::scene;

/// `game reference`: the scene's reference image to a file, with a progress bar on stderr.
pub fn reference(args: &ReferenceArgs) -> anyhow::Result<()> {
    let format = crate::check_one_frame("reference", &args.out, &args.scene)?;
    if !engine::reference::supports(args.scene.mode) {
        anyhow::bail!(
            "the reference renderer has no counterpart of mode '{}' (it is a factor of the split-sum approximation)",
            args.scene.mode.name()
        );
    }
    let started = Instant::now();
    let load = scene::start_model(&args.scene);
    let source = args.scene.env.clone();
    let environment = std::thread::spawn(move || Environment::load(&source));
    // The renderer holds the figure's meshes and textures (their CPU copies are what the
    // reference reads); nothing is drawn on the GPU.
    let gpu = engine::Gpu::headless()?;
    let mut renderer = engine::Renderer::new(&gpu, args.width, args.height)?;
    let (mut world, _, _, _) = scene::build(&mut renderer, &args.scene, scene::figure_list(&args.scene, false), load)?;
    let environment = environment.join().map_err(|_| anyhow::anyhow!("the environment reader panicked"))??;
    let scene = engine::systems::reference_scene(&mut world, &renderer, &environment, args.width, args.height);
    let settings = *scene.settings();
    let triangles = scene.triangle_count();
    let prepared = started.elapsed().as_secs_f64();
    let mut reference = Reference::new(Arc::new(scene), ReferenceOptions { transport: args.transport() }, args.seed)?;

    let (cancel, progress) = (AtomicBool::new(false), AtomicU64::new(0));
    let total_rows = args.spp as u64 * args.height as u64;
    let tracing = Instant::now();
    let seconds = std::thread::scope(|s| {
        // Timed in the worker: the progress loop below only looks every 200 ms.
        let worker = s.spawn(|| {
            let started = Instant::now();
            reference.add_samples(args.spp, &cancel, &progress);
            started.elapsed().as_secs_f64()
        });
        let show = std::io::IsTerminal::is_terminal(&std::io::stderr()) && !args.quiet;
        let mut drawn = Instant::now();
        while !worker.is_finished() {
            std::thread::sleep(Duration::from_millis(20));
            if show && drawn.elapsed() >= Duration::from_millis(200) {
                progress_bar(progress.load(Ordering::Relaxed), total_rows, args.height, tracing.elapsed());
                drawn = Instant::now();
            }
        }
        if show {
            progress_bar(total_rows, total_rows, args.height, tracing.elapsed());
            eprintln!();
        }
        worker.join().map_err(|_| anyhow::anyhow!("the reference renderer panicked"))
    })?;
    let image = reference.image();
    let rendered = image.to_rendered(&settings);
    rendered.save(&args.out)?;
    let mut written = vec![args.out.display().to_string()];
    if format == engine::ImageFormat::Exr {
        let png = args.out.with_extension("png");
        rendered.save_png(&png)?;
        written.push(png.display().to_string());
    }
    let samples = args.spp as f64 * args.width as f64 * args.height as f64;
    let counts = reference.counts();
    let covered: Vec<f32> = image
        .variance
        .iter()
        .zip(image.rgba.chunks_exact(4))
        .filter(|(v, p)| p[3] > 0.0 && v.is_finite())
        .map(|(v, _)| v.sqrt())
        .collect();
    let mean_error = covered.iter().map(|&e| e as f64).sum::<f64>() / covered.len().max(1) as f64;
    let summary = serde_json::json!({
        "out": written,
        "width": args.width,
        "height": args.height,
        "spp": image.spp,
        "seed": args.seed,
        "transport": match args.transport() {
            engine::reference::Transport::Unoccluded => serde_json::json!("unoccluded"),
            engine::reference::Transport::Paths { bounces } => serde_json::json!({ "bounces": bounces }),
        },
        "mode": settings.mode.name(),
        "triangles": triangles,
        "threads": rayon::current_num_threads(),
        "prepare_s": prepared,
        "trace_s": seconds,
        "samples_per_second": samples / seconds.max(1e-9),
        "rays": counts.rays,
        "rays_per_second": counts.rays as f64 / seconds.max(1e-9),
        // Surfaces a path met: over the samples that met the scene, and over all samples.
        "mean_path_length": counts.vertices as f64 / (counts.covered as f64).max(1.0),
        "mean_path_length_all_samples": counts.vertices as f64 / samples.max(1.0),
        "mean_standard_error": mean_error,
    });
    println!("{summary}");
    Ok(())
}

fn progress_bar(rows: u64, total: u64, height: u32, elapsed: Duration) {
    let fraction = rows as f64 / total.max(1) as f64;
    let width = 30;
    let filled = (fraction * width as f64).round() as usize;
    let spp = rows / height.max(1) as u64;
    let eta = if fraction > 0.0 { elapsed.as_secs_f64() * (1.0 - fraction) / fraction } else { 0.0 };
    eprint!(
        "\r[{}{}] {:5.1}%  {spp} spp  {:.0} s left ",
        "#".repeat(filled),
        " ".repeat(width - filled.min(width)),
        fraction * 100.0,
        eta
    );
    let _ = std::io::stderr().flush();
}

/// `game compare`: the numbers as JSON on stdout, the false-colour map with --diff.
pub fn compare(args: &CompareArgs) -> anyhow::Result<()> {
    let transform =
        DisplayTransform { tonemap: args.tonemap, exposure_ev: args.exposure, ..DisplayTransform::default() };
    let reference = CompareImage::load(&args.reference, transform)?;
    let test = CompareImage::load(&args.test, transform)?;
    let comparison = engine::compare::compare(&reference, &test)?;
    if let Some(diff) = &args.diff {
        comparison.save_heat_image(diff)?;
    }
    println!("{}", comparison.to_json());
    if let Some(max) = args.max_flip
        && comparison.mean_flip > max
    {
        anyhow::bail!("mean FLIP {:.4} is over --max-flip {max}", comparison.mean_flip);
    }
    Ok(())
}
