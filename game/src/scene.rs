//! The lab's scene: the figure list (the figure on show spawned by the engine's swap system),
//! one directional light and an orbit camera, made from the command-line options; the viewer
//! edits the same entities.

use engine::ibl::LoadedSource;
use engine::{
    Background, Camera, FigureSource, Figures, IblSettings, IblTimings, Light, OrbitCamera, PbrMaterial, Renderer,
    Transform,
};
use glam::Vec3;

use crate::cli::{BackgroundArg, SceneArgs};

/// Entities the app changes after spawning.
#[derive(Clone, Debug)]
pub struct SceneEntities {
    /// The sun (the --light-* options).
    pub light: hecs::Entity,
    /// The lights added with --light, in order.
    pub lights: Vec<hecs::Entity>,
    pub camera: hecs::Entity,
}

/// The figure list `args` give and the one to show first. The viewer's list starts with the
/// built-in figures ([`FigureSource::BUILT_IN`]), then every file given (once each); `game render` shows just the
/// figure it was given.
pub fn figure_list(args: &SceneArgs, viewer: bool) -> (Vec<FigureSource>, usize) {
    if !viewer {
        return (args.models.iter().take(1).cloned().collect(), 0);
    }
    let mut list = FigureSource::BUILT_IN.to_vec();
    for model in &args.models {
        if !list.contains(model) {
            list.push(model.clone());
        }
    }
    let first = args.models.first().and_then(|m| list.iter().position(|l| l == m)).unwrap_or(0);
    (list, first)
}

/// Starts loading the first figure `args` name, if it is a file, on worker threads (so it
/// overlaps device and pipeline creation); [`build`] finishes it.
pub fn start_model(args: &SceneArgs) -> Option<engine::ModelLoad> {
    match args.models.first() {
        Some(FigureSource::File(path)) => Some(engine::ModelLoad::start(path, None)),
        _ => None,
    }
}

/// Reads the environment `args` name on the CPU: the cache entry, or the decoded source to bake
/// (so it can overlap device and pipeline creation).
pub fn read_environment(args: &SceneArgs) -> engine::Result<(LoadedSource, IblTimings)> {
    let mut timings = IblTimings::default();
    let loaded =
        engine::ibl::read_source(&args.env, &IblSettings::default(), args.cache_dir().as_deref(), &mut timings)?;
    Ok((loaded, timings))
}

/// Makes the environment [`read_environment`] read the renderer's: uploaded, or baked and cached.
pub fn apply_environment(
    renderer: &mut Renderer,
    args: &SceneArgs,
    loaded: LoadedSource,
    timings: &mut IblTimings,
) -> engine::Result<()> {
    let maps = renderer.environment_from(loaded, &IblSettings::default(), args.cache_dir().as_deref(), timings)?;
    renderer.set_environment(maps);
    Ok(())
}

/// Spawns the scene `args` describe with figure `selected` of `list` on show, and applies its
/// render settings; `load` is the model load [`start_model`] began. The environment is set apart
/// ([`apply_environment`]).
pub fn build(
    renderer: &mut Renderer,
    args: &SceneArgs,
    (list, selected): (Vec<FigureSource>, usize),
    load: Option<engine::ModelLoad>,
) -> engine::Result<(hecs::World, Figures, SceneEntities, OrbitCamera)> {
    let mut world = hecs::World::new();
    let mut figures = Figures::new(list, engine::systems::DEFAULT_FIGURE_BUDGET);
    figures.sphere_material = PbrMaterial::with_factors(args.base_color.to_array(), args.metallic, args.roughness);
    figures.grid_color = args.base_color.to_array();
    figures.fit = args.fit;
    figures.show_now(&mut world, renderer, selected, load)?;
    if let Some((_, shown)) = figures.shown() {
        pose(&mut world, shown.root, args)?;
    }
    if let Some(name) = &args.variant {
        let variant = variant_index(figures.variants(), name)?;
        figures.select_variant(&mut world, Some(variant));
    }
    if args.floor {
        engine::systems::spawn_floor(&mut world, renderer)?;
    }
    let light = world.spawn((
        Light::directional(args.light_color.to_array(), args.light_intensity),
        Transform::looking_along(args.light_dir),
        engine::Name("sun".into()),
    ));
    let lights = args.lights.iter().map(|spec| spawn_light(&mut world, spec)).collect();
    let orbit = frame(args, figures.bounds(selected));
    let camera = world.spawn((
        Camera { fov_y: args.fov.to_radians(), ..Camera::default() },
        orbit.transform(),
        engine::Name("camera".into()),
    ));
    apply_settings(renderer, args)?;
    Ok((world, figures, SceneEntities { light, lights, camera }, orbit))
}

/// The index of material variant `name` among `variants`, or an error naming them.
pub fn variant_index(variants: &[String], name: &str) -> engine::Result<usize> {
    variants.iter().position(|v| v == name).ok_or_else(|| {
        engine::EngineError::InvalidHandle(if variants.is_empty() {
            format!("--variant {name}: the figure has no material variants")
        } else {
            format!("--variant {name}: the figure's variants are {}", variants.join(", "))
        })
    })
}

/// Sets the figure's clip and time as `args` ask (--animation, --time): an error naming the
/// clips where --animation names none of them, or where the figure has no clips.
pub fn pose(world: &mut hecs::World, root: hecs::Entity, args: &SceneArgs) -> engine::Result<()> {
    let Ok(mut player) = world.get::<&mut engine::AnimationPlayer>(root) else {
        return match &args.animation {
            Some(name) => {
                Err(engine::EngineError::InvalidHandle(format!("--animation {name}: the figure has no animations")))
            }
            None => Ok(()),
        };
    };
    if let Some(name) = &args.animation {
        player.clip = player.find(name).ok_or_else(|| {
            let names: Vec<String> =
                player.clips.iter().enumerate().map(|(i, c)| format!("{i}: {}", c.label(i))).collect();
            engine::EngineError::InvalidHandle(format!(
                "--animation {name}: the figure's clips are {}",
                names.join(", ")
            ))
        })?;
    }
    player.time = 0.0;
    player.advance(args.time);
    Ok(())
}

/// Applies the render settings and the MSAA `args` ask for (what [`build`] does last; call it
/// earlier to warm up the variants the scene's frames will use, [`engine::warm_up`]).
pub fn apply_settings(renderer: &mut Renderer, args: &SceneArgs) -> engine::Result<()> {
    renderer.set_msaa(args.msaa)?;
    let settings = &mut renderer.settings;
    settings.tonemap = args.tonemap;
    settings.exposure_ev = args.exposure;
    settings.background = match args.background {
        BackgroundArg::Environment => Background::Environment,
        BackgroundArg::Transparent => Background::Transparent,
        BackgroundArg::Color(c) => Background::Color(c.to_array()),
    };
    settings.visibility = args.visibility;
    settings.diffuse = args.diffuse;
    settings.mode = args.mode;
    settings.environment = engine::EnvironmentLook {
        intensity: args.env_intensity,
        rotation_deg: args.env_rotation,
        multiscatter: !args.no_multiscatter,
        skybox_blur: args.skybox_blur,
    };
    settings.shadows = engine::ShadowSettings {
        enabled: !args.no_shadows,
        map_size: args.shadow_map_size,
        filter: args.shadow_filter,
        depth_bias: args.shadow_depth_bias,
        normal_bias: args.shadow_normal_bias,
        cascades: args.shadow_cascades,
    };
    Ok(())
}

/// Spawns an added light.
pub fn spawn_light(world: &mut hecs::World, spec: &crate::lights::LightSpec) -> hecs::Entity {
    world.spawn((spec.light, spec.transform(), engine::Name(format!("{} light", spec.kind_name()))))
}

/// The orbit camera: from the options where given, else from theta 0, phi 90 about the origin,
/// looking at the figure's front down -Z, at the radius that frames it: the unit sphere, or with
/// `--fit none` the bounding sphere of `bounds` (the figure's, in the file's units) seen about
/// the file's origin (the Khronos render-fidelity scenarios orbit the origin too).
pub fn frame(args: &SceneArgs, bounds: Option<(Vec3, Vec3)>) -> OrbitCamera {
    let framed = match (args.fit, bounds) {
        (engine::Fit::None, Some((lo, hi))) => {
            let (centre, radius) = ((lo + hi) * 0.5, (hi - lo).length() * 0.5);
            frame_sphere(Vec3::ZERO, centre.length() + radius, args.fov)
        }
        _ => frame_unit_sphere(args.fov),
    };
    let (theta, phi, radius) = match args.camera_orbit {
        Some(o) => (o.theta, o.phi, o.radius.unwrap_or(framed.radius)),
        None => (framed.theta, framed.phi, framed.radius),
    };
    OrbitCamera { theta, phi, radius, target: args.target.unwrap_or(framed.target) }
}

/// An orbit camera at theta 0, phi 90 whose view (vertical fov in degrees) holds the unit
/// sphere at the origin, where every figure is scaled to.
pub fn frame_unit_sphere(fov_deg: f32) -> OrbitCamera {
    frame_sphere(Vec3::ZERO, 1.0, fov_deg)
}

/// An orbit camera at theta 0, phi 90 whose view holds the sphere at `centre` of `radius` (a
/// degenerate or non-finite one frames the unit sphere at the origin).
pub fn frame_sphere(centre: Vec3, radius: f32, fov_deg: f32) -> OrbitCamera {
    let (centre, radius) =
        if centre.is_finite() && radius.is_finite() && radius > 1e-12 { (centre, radius) } else { (Vec3::ZERO, 1.0) };
    let half_fov = (fov_deg.to_radians() * 0.5).clamp(0.01, 1.5);
    OrbitCamera { theta: 0.0, phi: 90.0, radius: radius / half_fov.sin() * 1.1, target: centre }
}

/// Direction of travel for a light at `azimuth` / `elevation` degrees (elevation 90 = overhead).
pub fn light_direction(azimuth_deg: f32, elevation_deg: f32) -> Vec3 {
    let (az, el) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
    -Vec3::new(el.cos() * az.sin(), el.sin(), el.cos() * az.cos())
}

/// Inverse of [`light_direction`].
pub fn light_angles(direction: Vec3) -> (f32, f32) {
    let towards = -direction.normalize_or(Vec3::NEG_Y);
    let elevation = towards.y.clamp(-1.0, 1.0).asin().to_degrees();
    let azimuth = towards.x.atan2(towards.z).to_degrees();
    (azimuth, elevation)
}
