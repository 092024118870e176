//! Light upload: packs every [`Light`] with its world transform into the frame's light buffer
//! (written only when something changed), points the sky's sun at the first directional light,
//! and writes the environment uniforms (background, sky, image-based-lighting look).

use glam::Vec3;

use crate::ecs::{GlobalTransform, Light, LightKind};
use crate::render::Renderer;
use crate::render::uniforms::{EnvironmentUniforms, GpuLight, LightsUniform, MAX_LIGHTS};
use crate::settings::Background;

pub fn upload_lights(world: &mut hecs::World, renderer: &mut Renderer) {
    let mut lights = LightsUniform::zeroed_default();
    let mut count = 0usize;
    let mut total = 0usize;
    let mut sun = None;
    for (light, global) in world.query::<(&Light, &GlobalTransform)>().iter() {
        total += 1;
        if count == MAX_LIGHTS {
            continue;
        }
        let direction = global.forward();
        let (kind, cos_inner, cos_outer) = match light.kind {
            LightKind::Directional => (0, 1.0, 1.0),
            LightKind::Point => (1, 1.0, 1.0),
            LightKind::Spot { inner_cone_angle, outer_cone_angle } => {
                let outer = outer_cone_angle.clamp(0.0, std::f32::consts::FRAC_PI_2);
                (2, inner_cone_angle.clamp(0.0, outer).cos(), outer.cos())
            }
        };
        if kind == 0 && sun.is_none() {
            sun = Some(-direction);
        }
        lights.lights[count] = GpuLight {
            position: global.translation().to_array(),
            range: light.range.filter(|r| r.is_finite() && *r > 0.0).unwrap_or(0.0),
            direction: direction.to_array(),
            kind,
            color: light.color,
            intensity: if light.intensity.is_finite() { light.intensity.max(0.0) } else { 0.0 },
            cos_inner,
            cos_outer,
            _pad: [0.0; 2],
        };
        count += 1;
    }
    if total > MAX_LIGHTS {
        log::warn!("{total} lights in the scene; only the first {MAX_LIGHTS} are shaded");
    }
    lights.count[0] = count as u32;
    if renderer.lights.update(&renderer.gpu.queue, lights) {
        renderer.stats.light_writes += 1;
    }
    renderer.sun_direction = sun;

    let s = &renderer.settings;
    let sky = &s.sky;
    let (mode, background) = match s.background {
        Background::Environment => (0, [0.0; 4]),
        Background::Color([r, g, b]) => (1, [r, g, b, 1.0]),
        Background::Transparent => (2, [0.0; 4]),
    };
    let sun_dir = sun.unwrap_or(Vec3::Y);
    let look = &s.environment;
    let maps = &renderer.environment_maps;
    let max_lod = (maps.settings.specular_mips.max(1) - 1) as f32;
    let blur = look.skybox_blur.clamp(0.0, 1.0);
    let skybox_cube = !maps.procedural_sky || blur > 0.0;
    let (sin, cos) = look.rotation_deg.to_radians().sin_cos();
    let intensity = if look.intensity.is_finite() { look.intensity.max(0.0) } else { 0.0 };
    let environment = EnvironmentUniforms {
        zenith: Vec3::from(sky.zenith).extend(1.0).to_array(),
        horizon: Vec3::from(sky.horizon).extend(1.0).to_array(),
        ground: Vec3::from(sky.ground).extend(1.0).to_array(),
        sun_direction: sun_dir.extend(sky.sun_angular_radius_deg.to_radians().cos()).to_array(),
        sun_radiance: Vec3::from(sky.sun_radiance).extend(0.0).to_array(),
        background,
        mode: [
            mode,
            (sun.is_some() && sky.sun_angular_radius_deg > 0.0) as u32,
            skybox_cube as u32,
            look.multiscatter as u32,
        ],
        ibl: [intensity * maps.radiance_scale, cos, sin, max_lod],
        skybox: [blur * max_lod, intensity, 0.0, 0.0],
    };
    renderer.environment.update(&renderer.gpu.queue, environment);
}

impl LightsUniform {
    fn zeroed_default() -> Self {
        bytemuck::Zeroable::zeroed()
    }
}
