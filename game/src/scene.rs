//! The lab's scene: the figure, one directional light and an orbit camera, spawned into a world
//! from the command-line options; the viewer edits the same entities.

use engine::ibl::LoadedSource;
use engine::{Background, Camera, IblSettings, IblTimings, Light, Mesh, OrbitCamera, PbrMaterial, Renderer, Transform};
use glam::Vec3;

use crate::cli::{BackgroundArg, Model, SceneArgs};

/// Entities the app changes after spawning.
#[derive(Clone, Debug)]
pub struct SceneEntities {
    /// The built-in sphere, or a loaded model's root entity.
    pub figure: hecs::Entity,
    /// The loaded model when the figure is one.
    pub model: Option<engine::Model>,
    pub light: hecs::Entity,
    pub camera: hecs::Entity,
}

/// Starts loading the model file `args` name, if any, on worker threads (so it overlaps device
/// and pipeline creation); [`build`] finishes it.
pub fn start_model(args: &SceneArgs) -> Option<engine::ModelLoad> {
    match &args.model {
        Model::Sphere => None,
        Model::File(path) => Some(engine::ModelLoad::start(path, None)),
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

/// Spawns the scene `args` describe and applies its render settings; `load` is the model load
/// [`start_model`] began. The environment is set apart ([`apply_environment`]).
pub fn build(
    renderer: &mut Renderer,
    args: &SceneArgs,
    load: Option<engine::ModelLoad>,
) -> engine::Result<(hecs::World, SceneEntities, OrbitCamera)> {
    let mut world = hecs::World::new();
    let mut loaded = None;
    let (figure, bounds) = match &args.model {
        Model::Sphere => {
            let mesh = renderer.add_mesh(&engine::uv_sphere(1.0, 128, 64))?;
            let material = PbrMaterial::with_factors(args.base_color.to_array(), args.metallic, args.roughness);
            let figure = world.spawn((Mesh(mesh), material, Transform::IDENTITY, engine::Name("sphere".into())));
            (figure, Some((Vec3::ZERO, 1.0)))
        }
        Model::File(path) => {
            let load = load.unwrap_or_else(|| engine::ModelLoad::start(path, None));
            let model = load.wait(renderer, &mut world)?;
            let sphere = bounding_sphere(model.bounds);
            let root = model.root;
            loaded = Some(model);
            (root, sphere)
        }
    };
    let light = world.spawn((
        Light::directional(args.light_color.to_array(), args.light_intensity),
        Transform::looking_along(args.light_dir),
        engine::Name("sun".into()),
    ));
    let orbit = frame(bounds, args);
    let camera = world.spawn((
        Camera { fov_y: args.fov.to_radians(), ..Camera::default() },
        orbit.transform(),
        engine::Name("camera".into()),
    ));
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
    Ok((world, SceneEntities { figure, model: loaded, light, camera }, orbit))
}

/// The orbit camera: from the options where given, else framing the bounding sphere
/// (centre, radius) so it fills the view (theta 0, phi 90: looking at the model's front, down -Z).
pub fn frame(bounding_sphere: Option<(Vec3, f32)>, args: &SceneArgs) -> OrbitCamera {
    let framed = frame_sphere(bounding_sphere, args.fov);
    let [theta, phi, radius] =
        args.camera_orbit.map(|o| o.to_array()).unwrap_or([framed.theta, framed.phi, framed.radius]);
    OrbitCamera { theta, phi, radius, target: args.target.unwrap_or(framed.target) }
}

/// An orbit camera at theta 0, phi 90 whose view (vertical fov in degrees) holds the sphere.
pub fn frame_sphere(bounding_sphere: Option<(Vec3, f32)>, fov_deg: f32) -> OrbitCamera {
    let (centre, radius) = bounding_sphere.unwrap_or((Vec3::ZERO, 1.0));
    let half_fov = (fov_deg.to_radians() * 0.5).clamp(0.01, 1.5);
    OrbitCamera { theta: 0.0, phi: 90.0, radius: radius / half_fov.sin() * 1.1, target: centre }
}

/// The sphere around axis-aligned bounds.
pub fn bounding_sphere(bounds: Option<(Vec3, Vec3)>) -> Option<(Vec3, f32)> {
    bounds.map(|(lo, hi)| ((lo + hi) * 0.5, ((hi - lo).length() * 0.5).max(1e-3)))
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
