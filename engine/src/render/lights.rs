//! The frame's lights as the GPU reads them: punctual lights packed into the light buffer
//! (written only when something changed), the procedural sky's sun pointed along the first
//! directional light, and the environment uniforms (background, sky, image-based-lighting look).
//! The light system hands the world's lights over through [`Renderer::upload_lights`].

use glam::{Vec3, Vec4};

use super::Renderer;
use super::passes::pbr::LightSet;
use super::passes::tonemap::{
    BACKGROUND_COLOR, BACKGROUND_SKY, BACKGROUND_TRANSPARENT, SKYBOX_CUBE, SKYBOX_PROCEDURAL,
};
use super::scene::GpuScene;
use super::shadows::{self, ShadowCaster};
use super::uniforms::{EnvironmentUniforms, GpuLight, LightsUniform, MAX_LIGHTS, MAX_SHADOW_VIEWS, NO_SHADOW};
use crate::ecs::{GlobalTransform, Light, LightKind};
use crate::settings::{Background, RenderSettings};

impl Renderer {
    /// Packs `lights` (each with its world transform) into the light buffer, writing it only when
    /// it changed, points the sky's sun at the first directional light, and writes the
    /// environment uniforms for the current settings. The first [`MAX_LIGHTS`] are shaded.
    pub fn upload_lights<'a>(&mut self, lights: impl Iterator<Item = (&'a Light, &'a GlobalTransform)>) {
        self.scene.upload_lights(lights, &self.settings);
    }
}

impl GpuScene {
    /// [`Renderer::upload_lights`], for the look in `settings`.
    pub(crate) fn upload_lights<'a>(
        &mut self,
        lights: impl Iterator<Item = (&'a Light, &'a GlobalTransform)>,
        settings: &RenderSettings,
    ) {
        let mut packed: LightsUniform = bytemuck::Zeroable::zeroed();
        let mut count = 0usize;
        let mut total = 0usize;
        let mut sun = None;
        let mut casts = [false; MAX_LIGHTS];
        let mut kinds = [LightKind::Directional; MAX_LIGHTS];
        for (light, global) in lights {
            total += 1;
            if count == MAX_LIGHTS {
                continue;
            }
            let direction = global.forward();
            let kind = match light.kind {
                LightKind::Directional => 0,
                LightKind::Point => 1,
                LightKind::Spot { .. } => 2,
            };
            let (cos_inner, cos_outer) = light.cone_cosines();
            if kind == 0 && sun.is_none() {
                sun = Some(-direction);
            }
            packed.lights[count] = GpuLight {
                position: global.translation().to_array(),
                range: light.shaded_range(),
                direction: direction.to_array(),
                kind,
                color: light.color,
                intensity: light.shaded_intensity(),
                cos_inner,
                cos_outer,
                shadow_view: NO_SHADOW,
                shadow_views: 0,
            };
            casts[count] = light.shadows && light.shaded_intensity() > 0.0;
            kinds[count] = light.kind;
            count += 1;
        }
        self.shadow_casters.clear();
        let casters = &mut self.shadow_casters;
        let lights_in = kinds.iter().copied().zip(casts).take(count);
        let (_, left_out) = shadows::assign_views(lights_in, &settings.shadows, |i, first, views| {
            let gpu = &mut packed.lights[i];
            (gpu.shadow_view, gpu.shadow_views) = (first, views);
            if first != NO_SHADOW {
                casters.push(ShadowCaster {
                    light: i as u32,
                    kind: kinds[i],
                    position: Vec3::from(gpu.position),
                    direction: Vec3::from(gpu.direction),
                    outer_angle: gpu.cos_outer.clamp(-1.0, 1.0).acos(),
                    first_view: first,
                    views,
                });
            }
        });
        if left_out && !self.shadow_budget_warned {
            log::warn!("more shadow maps than the {MAX_SHADOW_VIEWS} a frame holds: the last lights cast no shadow");
        }
        self.shadow_budget_warned = left_out;
        if total > MAX_LIGHTS {
            log::warn!("{total} lights in the scene; only the first {MAX_LIGHTS} are shaded");
        }
        packed.count = count as u32;
        self.light_count = count;
        self.light_set = LightSet::of(packed.lights[..count].iter().map(|l| l.kind));
        if self.lights.update(&self.gpu.queue, packed) {
            self.light_writes += 1;
        }
        self.sun_direction = sun;
        let environment = self.environment_uniforms(settings);
        self.environment.update(&self.gpu.queue, environment);
    }

    /// Group 1's uniforms from `settings`, the baked maps and the sun.
    pub(super) fn environment_uniforms(&self, settings: &RenderSettings) -> EnvironmentUniforms {
        let s = settings;
        let sky = &s.sky;
        let (mode, background) = match s.background {
            Background::Environment => (BACKGROUND_SKY, Vec4::ZERO),
            Background::Color([r, g, b]) => (BACKGROUND_COLOR, Vec4::new(r, g, b, 1.0)),
            Background::Transparent => (BACKGROUND_TRANSPARENT, Vec4::ZERO),
        };
        let sun = self.sun_direction;
        let sun_dir = sun.unwrap_or(Vec3::Y);
        let look = &s.environment;
        let maps = &self.environment_maps;
        let max_lod = (maps.settings.specular_mips.max(1) - 1) as f32;
        let blur = look.skybox_blur.clamp(0.0, 1.0);
        let skybox_cube = !maps.procedural_sky || blur > 0.0;
        // A panorama source's skybox shows the panorama itself, unless it is blurred.
        let panorama = maps.sky_panorama.as_ref().filter(|_| blur == 0.0).map(|(texture, _)| texture);
        let (panorama_lods, texels_per_radian) = panorama.map_or((0.0, 0.0), |t| {
            ((t.mip_level_count().max(1) - 1) as f32, t.width() as f32 / std::f32::consts::TAU)
        });
        let (sin, cos) = look.rotation_deg.to_radians().sin_cos();
        let intensity = if look.intensity.is_finite() { look.intensity.max(0.0) } else { 0.0 };
        EnvironmentUniforms {
            zenith: Vec3::from(sky.zenith),
            _pad0: 0.0,
            horizon: Vec3::from(sky.horizon),
            _pad1: 0.0,
            ground: Vec3::from(sky.ground),
            _pad2: 0.0,
            sun_direction: sun_dir,
            sun_cos_radius: sky.sun_angular_radius_deg.to_radians().cos(),
            sun_radiance: Vec3::from(sky.sun_radiance),
            _pad3: 0.0,
            background,
            background_mode: mode,
            sun_disc: (sun.is_some() && sky.sun_angular_radius_deg > 0.0) as u32,
            skybox_source: if skybox_cube { SKYBOX_CUBE } else { SKYBOX_PROCEDURAL },
            skybox_panorama: panorama.is_some() as u32,
            ibl_scale: intensity * maps.radiance_scale,
            yaw_cos: cos,
            yaw_sin: sin,
            specular_max_mip: max_lod,
            skybox_mip: blur * max_lod,
            sky_intensity: intensity,
            panorama_max_mip: panorama_lods,
            panorama_texels_per_radian: texels_per_radian,
        }
    }
}
