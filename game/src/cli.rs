//! Command-line interface: `game` (viewer) and `game render` (headless).

use std::path::PathBuf;

use clap::builder::TypedValueParser as _;
use clap::{Args, Parser, Subcommand};
use engine::{Diffuse, EnvironmentSource, IblSettings, ShadingMode, ShadowFilter, Tonemap, Visibility};
use glam::Vec3;

#[derive(Debug, Parser)]
#[command(
    name = "game",
    version,
    about = "PBR material lab: an interactive viewer (the default) and a headless renderer",
    long_about = "PBR material lab built on the engine crate.\n\n\
        With no subcommand, opens the viewer window, a PBR material lab, on the FlightHelmet that \
        ships in assets/ under the shipped beach panorama (unless --model or --env is given, or an \
        environment was saved): left-drag rotates the \
        camera, right-drag pans, the wheel zooms, a click picks a primitive whose material the panel \
        then edits (reset restores the file's values), and resting the cursor probes the pixel (its \
        radiance in every mode: the lobes it sums, the BRDF and IBL factors, the material inputs). \
        A .gltf/.glb dropped on the window joins the figure list (sphere, grid, every --model, or the \
        shipped helmet) and is \
        shown; it streams in while the old figure stays. The side panel picks the figure, the mode \
        (--list-modes of `game render`), tone curve, exposure, environment, the sun and added lights, \
        shadows and the floor, \
        the BRDF's visibility and diffuse terms and MSAA, and has an A/B wipe (another mode, BRDF or \
        tone curve right of a draggable line), screenshot (PNG) and dump (EXR) buttons. The viewer \
        saves its look (mode, tone curve, exposure, BRDF, MSAA, environment and its settings, the \
        sun, the sphere's material, shadows, the floor) when it closes, in pbr-lab/viewer.conf in the platform's config \
        folder ($XDG_CONFIG_HOME or ~/.config on Linux, ~/Library/Application Support on macOS, \
        %APPDATA% on Windows; $PBR_LAB_SETTINGS names another file, empty for none), and \
        starts from it; the scene options below, when given, win over it. A file that cannot be read \
        is kept as viewer.conf.bad and the defaults are used. The Diagnostics section shows the \
        renderer's counters and can simulate a GPU device loss, which the viewer survives by making \
        a new device.\n\n\
        `game render --out FILE.png|FILE.exr` renders one frame without a display; `game reference` \
        renders the same scene with the CPU reference renderer and `game compare A B` says how far \
        one image is from the other (RMSE, PSNR, FLIP); `game bake-ibl` \
        writes an environment's prefiltered maps as files; `game bench` times a model from file to \
        first frame, or an environment bake; `game soak` runs a long session and reports whether \
        memory stays flat.\n\n\
        Environments (--env) are baked on the GPU and cached on disk, keyed by the file's content \
        and the bake settings, so the second start with the same panorama skips the bake. A \
        .hdr/.exr dropped on the viewer replaces the environment.\n\n\
        The GPU backend comes from WGPU_BACKEND (vulkan or gl); Vulkan is preferred.",
    args_conflicts_with_subcommands = true
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    #[command(flatten)]
    pub scene: SceneArgs,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render one frame headless to a PNG (tonemapped sRGB with alpha) or EXR (linear HDR radiance,
    /// before exposure and tone mapping).
    Render(RenderArgs),
    /// Benchmark a model from file to first rendered frame (device, pipelines, parse, decode,
    /// mips, upload, first frame), or with --env an environment bake and a cached start, median
    /// of several fresh starts, printed as JSON.
    Bench(crate::bench::BenchArgs),
    /// A long session in one process: swap figures and environments (default 1000 times), then
    /// orbit (default 10000 frames), and report the renderer's counters and resident memory at
    /// the start, end and peak of each, as JSON; --check fails if either ends more than 5% above its start.
    Soak(crate::soak::SoakArgs),
    /// Bake an environment offline (like Filament's cmgen) and write the prefiltered specular
    /// cube (one linear EXR per face and mip, specular_m{mip}_{face}.exr with faces px nx py ny
    /// pz nz and roughness(mip) = mip / (mips - 1)), the Charlie-prefiltered sheen cube
    /// (sheen_m{mip}_{face}.exr, sheen roughness(mip) alike), the irradiance (faces and SH
    /// coefficients as JSON), the BRDF LUT, the sheen's Charlie LUT and directional albedo
    /// (brdf_lut.exr, charlie_lut.exr, sheen_albedo.exr; x = n.v, y = roughness) and a JSON
    /// manifest of the settings.
    BakeIbl(BakeIblArgs),
    /// Render the same scene as `render` with the CPU reference renderer: a path tracer on all
    /// cores, with the same BRDF, paths of every length (--bounces), the lights and the
    /// environment sampled at every surface by multiple importance sampling behind shadow rays,
    /// Russian roulette, progressive and deterministic for --seed. Prints a JSON summary
    /// (samples and rays per second, mean path length, mean standard error).
    Reference(ReferenceArgs),
    /// Compare two images of equal size (.png or .exr; the first is the reference): RMSE and
    /// PSNR on linear values, mean and 99th-percentile FLIP on the display colours (an EXR's
    /// through --tonemap and --exposure), and both images' mean luminance over bands of the
    /// reference's (its darkest tenth up to its brightest quarter, over the pixels it covers),
    /// as JSON; --diff writes the FLIP map in false colour.
    Compare(CompareArgs),
}

#[derive(Debug, Args)]
pub struct ReferenceArgs {
    /// Output file: .exr (linear HDR, and a .png of the same name beside it through the same
    /// tone curve as `render`) or .png.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Image width in pixels.
    #[arg(long, default_value_t = 512, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 512, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub height: u32,
    /// Samples per pixel.
    #[arg(long, value_name = "N", default_value_t = 64, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub spp: u32,
    /// Seed of the sample sequence (the same seed gives the same image).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Scattering events a light path may have: 1 is the direct light of the lights and the
    /// environment with shadow rays and occlusion; the default (1024) is in effect every bounce,
    /// Russian roulette ending paths long before. Every light is behind a shadow ray, and the
    /// material's occlusion texture is not applied (the rays are the occlusion).
    #[arg(long, value_name = "N", default_value_t = engine::reference::ALL_BOUNCES, value_parser = clap::value_parser!(u32).range(1..=1_000_000), conflicts_with = "unoccluded")]
    pub bounces: u32,
    /// The same as --bounces 1.
    #[arg(long, conflicts_with_all = ["bounces", "unoccluded"])]
    pub occlusion: bool,
    /// The raster path's own model instead of light paths: the light at the first surface only,
    /// nothing occluded, the material's occlusion texture applied to the environment's light
    /// (what the split sum approximates: `compare` against this measures the approximation
    /// alone); through a transmissive surface, what lies behind it in the same model (and the
    /// background past it), as the raster path's copy of the opaque scene holds it.
    #[arg(long)]
    pub unoccluded: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    #[command(flatten)]
    pub scene: SceneArgs,
}

#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The reference image (.png or .exr).
    #[arg(value_name = "A")]
    pub reference: PathBuf,
    /// The image compared with it, of the same size.
    #[arg(value_name = "B")]
    pub test: PathBuf,
    /// Write the per-pixel FLIP error as a false-colour PNG (black none, through red and yellow
    /// to white).
    #[arg(long, value_name = "OUT.png")]
    pub diff: Option<PathBuf>,
    /// Tone curve that makes an EXR input's display colours.
    #[arg(long, value_name = "CURVE", default_value = "neutral", value_parser = named(&Tonemap::ALL, Tonemap::name, Tonemap::description))]
    pub tonemap: Tonemap,
    /// Exposure in EV stops for an EXR input's display colours.
    #[arg(long, value_name = "EV", default_value_t = 0.0, allow_hyphen_values = true, value_parser = parse_finite)]
    pub exposure: f32,
    /// Exit with an error when the mean FLIP is above X.
    #[arg(long, value_name = "X")]
    pub max_flip: Option<f32>,
}

#[derive(Debug, Args)]
pub struct BakeIblArgs {
    /// Source: an equirectangular .hdr/.exr panorama, six cube faces as a path pattern with
    /// `{face}` (px nx py ny pz nz, or right left top bottom front back; .hdr, .exr or .png),
    /// `sky`, `white` or a linear R,G,B.
    #[arg(long, value_name = "SOURCE", value_parser = parse_env)]
    pub env: EnvironmentSource,
    /// Output folder (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Face size of the specular cube's mip 0 (a power of two).
    #[arg(long, value_name = "S", default_value_t = IblSettings::default().specular_size)]
    pub size: u32,
    /// Specular mips; mip m holds roughness m / (N - 1).
    #[arg(long, value_name = "N", default_value_t = IblSettings::default().specular_mips)]
    pub mips: u32,
    /// GGX samples per texel of specular mip 1 (coarser mips take up to 2x as many).
    #[arg(long, value_name = "K", default_value_t = IblSettings::default().specular_samples)]
    pub samples: u32,
    /// Face size of the irradiance cube.
    #[arg(long, value_name = "S", default_value_t = IblSettings::default().irradiance_size)]
    pub irradiance_size: u32,
    /// Side of the BRDF LUT.
    #[arg(long, value_name = "S", default_value_t = IblSettings::default().lut_size)]
    pub lut_size: u32,
    /// Largest channel value kept from the source (0 = no clamp), against fireflies from tiny suns.
    #[arg(long, value_name = "X", default_value_t = 0.0, allow_negative_numbers = true, value_parser = parse_non_negative)]
    pub clamp: f32,
}

impl ReferenceArgs {
    /// The light the options ask the reference to follow.
    pub fn transport(&self) -> engine::reference::Transport {
        use engine::reference::Transport;
        if self.unoccluded {
            Transport::Unoccluded
        } else if self.occlusion {
            Transport::Paths { bounces: 1 }
        } else {
            Transport::Paths { bounces: self.bounces }
        }
    }
}

impl BakeIblArgs {
    pub fn settings(&self) -> IblSettings {
        IblSettings {
            specular_size: self.size,
            specular_mips: self.mips,
            specular_samples: self.samples,
            irradiance_size: self.irradiance_size,
            lut_size: self.lut_size,
            clamp: self.clamp,
            ..IblSettings::default()
        }
    }
}

/// A value parser for one of a setting's named variants (the engine's names), listing each with
/// its description in `--help`.
fn named<T: Copy + Send + Sync + 'static>(
    all: &'static [T],
    name: fn(T) -> &'static str,
    description: fn(T) -> &'static str,
) -> impl clap::builder::TypedValueParser<Value = T> {
    let values = all.iter().map(move |&v| clap::builder::PossibleValue::new(name(v)).help(description(v)));
    clap::builder::PossibleValuesParser::new(values)
        .map(move |text| all.iter().copied().find(|&v| name(v) == text).expect("clap checked the name"))
}

/// `--shadow-filter`'s parser (the viewer, `render`, `reference` and `bench` take it).
pub fn shadow_filter() -> impl clap::builder::TypedValueParser<Value = ShadowFilter> {
    named(&ShadowFilter::ALL, ShadowFilter::name, ShadowFilter::description)
}

fn parse_env(s: &str) -> Result<EnvironmentSource, String> {
    EnvironmentSource::parse(s)
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Output file; the extension (.png or .exr) picks the format.
    #[arg(long, value_name = "FILE", required_unless_present = "list_modes")]
    pub out: Option<PathBuf>,
    /// Print every --mode, one per line (its name and what it shows), and exit.
    #[arg(long)]
    pub list_modes: bool,
    /// Image width in pixels.
    #[arg(long, default_value_t = 512, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 512, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub height: u32,
    /// Frames to render: a sequence, frame k at --time + k / --fps seconds into the clip (wrapping
    /// around as the clip loops), written to --out with `{frame}` replaced by the frame's number
    /// (zero-padded), with a progress bar.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub frames: u32,
    /// Frames per second of a sequence (--frames).
    #[arg(long, value_name = "F", default_value_t = 30.0, value_parser = parse_fps)]
    pub fps: f32,
    /// Degrees the camera turns about the target (azimuth) over a sequence: 360 is a turntable.
    #[arg(long, value_name = "DEG", default_value_t = 0.0, allow_hyphen_values = true, value_parser = parse_finite)]
    pub orbit: f32,
    #[command(flatten)]
    pub scene: SceneArgs,
}

fn parse_fps(s: &str) -> Result<f32, String> {
    let v = parse_finite(s)?;
    if v > 0.0 && v <= 1000.0 { Ok(v) } else { Err(format!("{v} is not a frame rate in (0, 1000]")) }
}

/// An orbit camera position; without a radius, the framed one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraOrbit {
    pub theta: f32,
    pub phi: f32,
    pub radius: Option<f32>,
}

/// What fills pixels no geometry covers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BackgroundArg {
    Environment,
    Transparent,
    Color(Vec3),
}

/// Scene options shared by the viewer and `render`.
#[derive(Debug, Args, Clone)]
pub struct SceneArgs {
    /// Figure to show: `sphere` (the built-in unit sphere), `grid` (the built-in 7x7 spheres,
    /// metallic 0 to 1 by row from the top, roughness 0 to 1 by column from the left),
    /// `clearcoat-grid` (7x7 spheres of a rough dielectric under a clear coat: coat factor 0 to 1
    /// by row, coat roughness 0 to 1 by column), `specular-grid` (7x7 dielectric spheres:
    /// specular strength 0 to 1 by row, index of refraction 1 to 2.5 by column),
    /// `anisotropy-grid` (7x7 brushed-metal spheres: anisotropy strength 0 to 1 by row, its
    /// rotation from the tangent 0 to 180 degrees by column), `iridescence-grid` (7x7 polished
    /// grey metal spheres under a thin film of index 1.3: iridescence factor 0 to 1 by row, film
    /// thickness 100 to 1000 nm by column), `sheen-grid` (7x7 spheres of a rough dark red
    /// dielectric under a white sheen: its intensity 0 to 1 by row, its roughness 0 to 1 by
    /// column), `transmission-grid` (7x7 turned panes of amber glass, each a volume, in front
    /// of a checkered wall: index of refraction 1.1 to 2 by row, roughness 0 to 1 by column),
    /// `diffuse-transmission-grid` (7x7 thin leaf-green sheets lit from behind by a sun the figure
    /// carries: diffuse transmission 0 to 1 by row, its colour white to amber by column), `glass`
    /// (a clear glass sphere of index 1.5, a volume: both renderers refract through both its
    /// sides, so it shows what is behind it upside down), `tentacle` (a tube skinned to a chain of
    /// joints, with a morph target and three clips: `sway`, `curl` and `glow`) or a glTF 2.0 file (.gltf or .glb). Every
    /// figure is scaled into the unit sphere at the origin, so all fill the same view (unless
    /// `--fit none`). The viewer takes it several times: each is added to its figure list (after
    /// the built-in figures) and the first is shown; given none, the viewer's
    /// list ends with the FlightHelmet that ships in assets/, shown first.
    #[arg(long = "model", value_name = "sphere|grid|clearcoat-grid|specular-grid|anisotropy-grid|iridescence-grid|sheen-grid|transmission-grid|diffuse-transmission-grid|glass|tentacle|FILE", default_value = "sphere", value_parser = engine::FigureSource::parse, action = clap::ArgAction::Append)]
    pub models: Vec<engine::FigureSource>,
    /// The figure's animation clip to pose it with (the viewer plays it): its name, or its index
    /// among the file's animations. Without it a figure that has clips is posed by its first.
    #[arg(long, value_name = "NAME|INDEX")]
    pub animation: Option<String>,
    /// The figure's material variant (`KHR_materials_variants`), by name: the viewer starts with
    /// it, render and reference draw it. Without it every primitive has its own material.
    #[arg(long, value_name = "NAME")]
    pub variant: Option<String>,
    /// Seconds into the clip (--animation) the figure is posed at (a sequence's first frame).
    #[arg(long, value_name = "SECONDS", default_value_t = 0.0, value_parser = parse_non_negative)]
    pub time: f32,
    /// Where figures are placed: `unit` scales each into the unit sphere at the origin; `none`
    /// keeps the file's own transforms and units, so that --camera-orbit, --target and light
    /// positions are in the file's units (a published scenario, such as the Khronos
    /// render-fidelity suite's orbits, reproduces as written).
    #[arg(long, value_name = "unit|none", default_value = "unit", value_parser = named(&engine::Fit::ALL, engine::Fit::name, engine::Fit::description))]
    pub fit: engine::Fit,
    /// Base colour of the sphere's material, linear RGB in [0, 1].
    #[arg(long, value_name = "R,G,B", default_value = "0.8,0.8,0.8", value_parser = parse_unit_color)]
    pub base_color: Vec3,
    /// Metalness of the sphere's material, in [0, 1].
    #[arg(long, value_name = "M", default_value_t = 0.0, allow_negative_numbers = true, value_parser = parse_unit)]
    pub metallic: f32,
    /// Perceptual roughness of the sphere's material, in [0, 1] (the BRDF uses alpha = roughness^2).
    #[arg(long, value_name = "R", default_value_t = 0.5, allow_negative_numbers = true, value_parser = parse_unit)]
    pub roughness: f32,
    /// Direction the directional light travels (from the light towards the scene), world space.
    #[arg(long, value_name = "X,Y,Z", default_value = "-1,-1,-1", allow_hyphen_values = true, value_parser = parse_direction)]
    pub light_dir: Vec3,
    /// Light colour, linear RGB (non-negative).
    #[arg(long, value_name = "R,G,B", default_value = "1,1,1", value_parser = parse_color)]
    pub light_color: Vec3,
    /// Light illuminance in lux (radiance = BRDF x intensity x N.L).
    #[arg(long, value_name = "I", default_value_t = 3.0, allow_negative_numbers = true, value_parser = parse_non_negative)]
    pub light_intensity: f32,
    /// Another light, beside the sun the --light-* options set (repeatable):
    /// `directional[:direction=X,Y,Z]`, `point[:position=X,Y,Z][:range=R]` or
    /// `spot[:position=X,Y,Z][:direction=X,Y,Z][:inner=DEG][:outer=DEG]`, each with optional
    /// `:color=R,G,B` and `:intensity=I` (lux for directional lights, candela otherwise).
    /// Positions are in the figures' frame (the unit sphere's; the file's with `--fit none`).
    /// `--light-intensity 0` turns the sun off.
    #[arg(long = "light", value_name = "KIND[:key=value...]", allow_hyphen_values = true, value_parser = crate::lights::parse_light, action = clap::ArgAction::Append)]
    pub lights: Vec<crate::lights::LightSpec>,
    /// MSAA samples per pixel of the scene: 1 (off) or 4.
    #[arg(long, value_name = "N", default_value = "4", value_parser = clap::builder::PossibleValuesParser::new(["1", "4"]).map(|s| s.parse::<u32>().expect("1 or 4")))]
    pub msaa: u32,
    /// Tone curve applied after exposure.
    #[arg(long, value_name = "CURVE", default_value = "neutral", value_parser = named(&Tonemap::ALL, Tonemap::name, Tonemap::description))]
    pub tonemap: Tonemap,
    /// Exposure in EV stops (radiance is scaled by 2^EV before the tone curve).
    #[arg(long, value_name = "EV", default_value_t = 0.0, allow_hyphen_values = true, value_parser = parse_finite)]
    pub exposure: f32,
    /// Orbit camera: azimuth THETA in degrees (0 = on +Z looking at -Z), polar PHI from +Y in
    /// degrees (90 = level), RADIUS from the target (Khronos render-fidelity convention), in the
    /// figure's frame (the unit sphere's; the file's with `--fit none`). Default: 0,90 and the
    /// radius that frames the figure, which is also kept when RADIUS is left out.
    #[arg(long, value_name = "THETA,PHI[,RADIUS]", allow_hyphen_values = true, value_parser = parse_orbit)]
    pub camera_orbit: Option<CameraOrbit>,
    /// Point the camera orbits and looks at, in the figure's frame. Default: the origin (the
    /// file's, with `--fit none`).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true, value_parser = parse_vec3)]
    pub target: Option<Vec3>,
    /// Vertical field of view in degrees.
    #[arg(long, value_name = "DEG", default_value_t = 45.0, allow_negative_numbers = true, value_parser = parse_fov)]
    pub fov: f32,
    /// Background: `env` (the environment's skybox), `transparent` (alpha 0 in PNG output) or a linear R,G,B colour.
    #[arg(long, value_name = "env|transparent|R,G,B", default_value = "env", value_parser = parse_background)]
    pub background: BackgroundArg,
    /// Specular visibility (masking-shadowing) term.
    #[arg(long, value_name = "TERM", default_value = "smith", value_parser = named(&Visibility::ALL, Visibility::name, Visibility::description))]
    pub visibility: Visibility,
    /// Diffuse lobe of the punctual lights (image-based diffuse is Lambertian).
    #[arg(long, value_name = "LOBE", default_value = "lambert", value_parser = named(&Diffuse::ALL, Diffuse::name, Diffuse::description))]
    pub diffuse: Diffuse,
    /// Environment that lights the scene and fills the skybox: `sky` (the procedural sky,
    /// without its sun disc: the directional light is the sun), `white` (radiance 1 everywhere),
    /// a linear R,G,B, an equirectangular .hdr/.exr panorama, or six faces as a `{face}` pattern.
    #[arg(long, value_name = "sky|white|R,G,B|FILE", default_value = "sky", value_parser = parse_env)]
    pub env: EnvironmentSource,
    /// Environment yaw in degrees about +Y (positive turns +Z towards +X).
    #[arg(long, value_name = "DEG", default_value_t = 0.0, allow_hyphen_values = true, value_parser = parse_finite)]
    pub env_rotation: f32,
    /// Scale of the environment's radiance, for lighting and the skybox.
    #[arg(long, value_name = "X", default_value_t = 1.0, allow_negative_numbers = true, value_parser = parse_non_negative)]
    pub env_intensity: f32,
    /// What the image shows: the lit image (`full`), one part or factor of it, or one material
    /// input (`game render --list-modes` lists them; parts and factors are shown linear in EXR).
    #[arg(long, value_name = "MODE", default_value = "full", hide_possible_values = true, value_parser = named(&ShadingMode::ALL, ShadingMode::name, ShadingMode::description))]
    pub mode: ShadingMode,
    /// Roughness of the blurred environment the skybox shows (0 = sharp).
    #[arg(long, value_name = "R", default_value_t = 0.0, allow_negative_numbers = true, value_parser = parse_unit)]
    pub skybox_blur: f32,
    /// Turn off multiple-scattering energy compensation of the environment light.
    #[arg(long)]
    pub no_multiscatter: bool,
    /// A floor under the figure that catches its shadows: a matte mid-grey disc at the figure's
    /// lowest point, 2.5 times its footprint, fading into the background at its rim (the
    /// reference renderer traces it too).
    #[arg(long)]
    pub floor: bool,
    /// No shadows: the lights shine through everything (the raster path's model before shadow
    /// maps; the reference's shadow rays are not affected).
    #[arg(long)]
    pub no_shadows: bool,
    /// Width and height of each shadow map in texels (a sun has one a cascade, a spot light one,
    /// a point light six).
    #[arg(long, value_name = "N", default_value_t = engine::ShadowSettings::default().map_size, value_parser = clap::value_parser!(u32).range(i64::from(engine::ShadowSettings::MIN_MAP_SIZE)..=i64::from(engine::ShadowSettings::MAX_MAP_SIZE)))]
    pub shadow_map_size: u32,
    /// How the shadow maps are filtered.
    #[arg(long, value_name = "FILTER", default_value = "bilinear", value_parser = shadow_filter())]
    pub shadow_filter: ShadowFilter,
    /// Cascades of a directional light's shadow map (fitted to slices of the view).
    #[arg(long, value_name = "N", default_value_t = engine::ShadowSettings::default().cascades, value_parser = clap::value_parser!(u32).range(1..=i64::from(engine::ShadowSettings::MAX_CASCADES)))]
    pub shadow_cascades: u32,
    /// The receiver's offset towards the light before the shadow test, in shadow-map texels.
    #[arg(long, value_name = "TEXELS", default_value_t = engine::ShadowSettings::default().depth_bias, value_parser = parse_bias)]
    pub shadow_depth_bias: f32,
    /// The receiver's offset along its normal before the shadow test, in shadow-map texels,
    /// scaled by the sine of the light's angle of incidence.
    #[arg(long, value_name = "TEXELS", default_value_t = engine::ShadowSettings::default().normal_bias, value_parser = parse_bias)]
    pub shadow_normal_bias: f32,
    /// Folder of baked environments (default: $PBR_IBL_CACHE, else pbr-lab/ibl in the platform's
    /// cache folder: $XDG_CACHE_HOME or ~/.cache on Linux, ~/Library/Caches on macOS,
    /// %LOCALAPPDATA% on Windows).
    #[arg(long, value_name = "DIR")]
    pub ibl_cache: Option<PathBuf>,
    /// Bake the environment without reading or writing the cache.
    #[arg(long, conflicts_with = "ibl_cache")]
    pub no_ibl_cache: bool,
}

impl SceneArgs {
    /// The environment cache folder these options name, if any.
    pub fn cache_dir(&self) -> Option<PathBuf> {
        if self.no_ibl_cache { None } else { self.ibl_cache.clone().or_else(engine::ibl::cache::default_dir) }
    }
}

fn parse_finite(s: &str) -> Result<f32, String> {
    let v: f32 = s.trim().parse().map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() { Ok(v) } else { Err(format!("'{s}' is not finite")) }
}

fn parse_non_negative(s: &str) -> Result<f32, String> {
    let v = parse_finite(s)?;
    if v >= 0.0 { Ok(v) } else { Err(format!("{v} is negative")) }
}

fn parse_bias(s: &str) -> Result<f32, String> {
    let v = parse_non_negative(s)?;
    if v <= 64.0 { Ok(v) } else { Err(format!("{v} is above 64 texels")) }
}

fn parse_unit(s: &str) -> Result<f32, String> {
    let v = parse_finite(s)?;
    if (0.0..=1.0).contains(&v) { Ok(v) } else { Err(format!("{v} is outside [0, 1]")) }
}

fn parse_fov(s: &str) -> Result<f32, String> {
    let v = parse_finite(s)?;
    if v > 0.0 && v < 180.0 { Ok(v) } else { Err(format!("{v} is outside (0, 180) degrees")) }
}

pub fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 3 {
        return Err(format!("'{s}' is not three comma-separated numbers"));
    }
    let mut v = [0.0f32; 3];
    for (slot, part) in v.iter_mut().zip(parts) {
        *slot = parse_finite(part)?;
    }
    Ok(Vec3::from(v))
}

fn parse_color(s: &str) -> Result<Vec3, String> {
    let v = parse_vec3(s)?;
    if v.min_element() >= 0.0 { Ok(v) } else { Err(format!("'{s}' has a negative component")) }
}

fn parse_unit_color(s: &str) -> Result<Vec3, String> {
    let v = parse_color(s)?;
    if v.max_element() <= 1.0 { Ok(v) } else { Err(format!("'{s}' has a component above 1")) }
}

fn parse_direction(s: &str) -> Result<Vec3, String> {
    let v = parse_vec3(s)?;
    if v.length_squared() > 1e-12 { Ok(v.normalize()) } else { Err(format!("'{s}' has zero length")) }
}

fn parse_orbit(s: &str) -> Result<CameraOrbit, String> {
    let parts: Vec<&str> = s.split(',').collect();
    let [theta, phi, radius @ ..] = parts.as_slice() else {
        return Err(format!("'{s}' is not THETA,PHI or THETA,PHI,RADIUS"));
    };
    let radius = match radius {
        [] => None,
        [r] => Some(parse_finite(r)?)
            .filter(|r| *r > 0.0)
            .map(Some)
            .ok_or_else(|| format!("radius {r} must be positive"))?,
        _ => return Err(format!("'{s}' is not THETA,PHI or THETA,PHI,RADIUS")),
    };
    Ok(CameraOrbit { theta: parse_finite(theta)?, phi: parse_finite(phi)?, radius })
}

fn parse_background(s: &str) -> Result<BackgroundArg, String> {
    match s.trim() {
        "env" => Ok(BackgroundArg::Environment),
        "transparent" => Ok(BackgroundArg::Transparent),
        other => {
            parse_color(other).map(BackgroundArg::Color).map_err(|e| format!("expected env, transparent or R,G,B: {e}"))
        }
    }
}
