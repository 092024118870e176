//! What the reference renderer draws: the world's drawable entities flattened into world-space
//! triangles with their vertex attributes and materials (textures as the CPU copies the
//! renderer keeps), the punctual lights, the camera, the environment and the settings. Plain
//! data: no GPU types (`systems::reference` builds one from a world and a renderer).

use std::sync::Arc;

use glam::{DVec3, Mat3, Mat4, Vec2, Vec3, Vec4};

use super::anisotropic::Anisotropy;
use super::bsdf::{Clearcoat, DiffuseTransmission, Sheen};
use super::bvh::{Bvh, Ray, TriangleHit};
use super::environment::Environment;
use super::texture::sample_slot;
use super::thin_film::ThinFilm;
use crate::assets::{MeshData, TextureData};
use crate::ecs::{AlphaMode, LightKind, PbrMaterial};
use crate::settings::RenderSettings;

/// A vertex in world space.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SceneVertex {
    pub position: Vec3,
    pub normal: Vec3,
    pub tangent: Vec4,
    pub uv0: Vec2,
    pub uv1: Vec2,
    pub color: Vec4,
}

/// A material and the CPU copies of its textures, in slot order ([`crate::ecs::TEXTURE_SLOTS`]).
#[derive(Clone, Debug)]
pub struct SceneMaterial {
    /// The material's factors and texture slots.
    pub material: PbrMaterial,
    /// The CPU copy of each slot's texture; `None` where the slot has none (or its copy is missing).
    pub textures: [Option<Arc<TextureData>>; crate::ecs::TEXTURE_SLOTS.len()],
}

impl SceneMaterial {
    /// A material without textures.
    pub fn untextured(material: PbrMaterial) -> Self {
        Self { material, textures: Default::default() }
    }
}

/// A punctual light in world space (what `sample_light` in `pbr.wgsl` reads).
#[derive(Clone, Copy, Debug)]
pub struct SceneLight {
    /// Directional, point or spot (with the spot cone's angles).
    pub kind: LightKind,
    /// World-space position (unused by directional lights).
    pub position: Vec3,
    /// The direction the light travels (directional) or points (spot).
    pub direction: Vec3,
    /// Colour x intensity.
    pub radiant: Vec3,
    /// 0 = infinite.
    pub range: f32,
    /// Cosine of the spot cone's inner angle ([`crate::ecs::Light::cone_cosines`]; 1 for other kinds).
    pub cos_inner: f32,
    /// Cosine of the spot cone's outer angle (1 for other kinds).
    pub cos_outer: f32,
    /// Whether the light casts shadows ([`crate::ecs::Light::shadows`]): false, its light is not
    /// behind a shadow ray.
    pub shadows: bool,
}

impl SceneLight {
    /// A light as the renderer packs it (angles clamped, intensity non-negative).
    pub fn new(light: &crate::ecs::Light, position: Vec3, direction: Vec3) -> Self {
        let (cos_inner, cos_outer) = light.cone_cosines();
        Self {
            kind: light.kind,
            position,
            direction: direction.normalize_or(Vec3::NEG_Z),
            radiant: Vec3::from(light.color) * light.shaded_intensity(),
            range: light.shaded_range(),
            cos_inner,
            cos_outer,
            shadows: light.shadows,
        }
    }

    /// The unit vector towards the light from `p`, its irradiance there (facing the light) and
    /// the distance to it (infinite for directional lights), as `sample_light` in `pbr.wgsl`.
    pub fn at(&self, p: DVec3) -> (DVec3, DVec3, f64) {
        let radiant = self.radiant.as_dvec3();
        if matches!(self.kind, LightKind::Directional) {
            return (-self.direction.as_dvec3(), radiant, f64::INFINITY);
        }
        let to_light = self.position.as_dvec3() - p;
        let d2 = to_light.length_squared().max(1e-8);
        let l = to_light / d2.sqrt();
        // Inverse-square falloff with the smooth range window of KHR_lights_punctual.
        let mut attenuation = 1.0 / d2;
        if self.range > 0.0 {
            let r = d2 / (self.range as f64 * self.range as f64);
            attenuation *= (1.0 - r * r).clamp(0.0, 1.0);
        }
        if let LightKind::Spot { .. } = self.kind {
            let cd = self.direction.as_dvec3().dot(-l);
            let (inner, outer) = (self.cos_inner as f64, self.cos_outer as f64);
            let t = ((cd - outer) / (inner - outer).max(1e-4)).clamp(0.0, 1.0);
            attenuation *= t * t;
        }
        (l, radiant * attenuation, d2.sqrt())
    }
}

/// A pinhole camera: its position and the inverse of its view-projection.
#[derive(Clone, Copy, Debug)]
pub struct SceneCamera {
    /// The camera's world-space position.
    pub eye: Vec3,
    /// Clip space to world space.
    pub inverse_view_proj: Mat4,
}

impl SceneCamera {
    /// The camera of `world_from_camera` with `camera`'s projection for a `width` x `height` image.
    pub fn new(camera: &crate::ecs::Camera, world_from_camera: Mat4, width: u32, height: u32) -> Self {
        let aspect = width.max(1) as f32 / height.max(1) as f32;
        let inverse_view_proj = (camera.projection(aspect) * world_from_camera.inverse()).inverse();
        Self { eye: world_from_camera.w_axis.truncate(), inverse_view_proj }
    }

    /// The unit direction through image point (`x`, `y`) in pixels (0 = the left or top edge).
    pub fn ray(&self, x: f64, y: f64, width: u32, height: u32) -> Vec3 {
        let ndc = Vec3::new((x / width as f64 * 2.0 - 1.0) as f32, (1.0 - y / height as f64 * 2.0) as f32, 0.5);
        let p = self.inverse_view_proj * ndc.extend(1.0);
        (p.truncate() / p.w - self.eye).normalize_or(Vec3::NEG_Z)
    }
}

/// Everything the reference renderer draws, with the hierarchy over its triangles.
#[derive(Clone, Debug)]
pub struct ReferenceScene {
    pub(crate) vertices: Vec<SceneVertex>,
    pub(crate) triangles: Vec<[u32; 3]>,
    pub(crate) triangle_material: Vec<u32>,
    pub(crate) materials: Vec<SceneMaterial>,
    pub(crate) lights: Vec<SceneLight>,
    pub(crate) camera: SceneCamera,
    pub(crate) environment: Arc<Environment>,
    /// Towards the procedural sky's sun disc (the first directional light), for the background.
    pub(crate) sun: Option<Vec3>,
    pub(crate) settings: RenderSettings,
    pub(crate) width: u32,
    pub(crate) height: u32,
    pub(crate) bvh: Bvh,
}

/// Collects a scene's parts, then builds its hierarchy ([`SceneBuilder::build`]).
#[derive(Debug)]
pub struct SceneBuilder {
    scene: ReferenceScene,
}

impl SceneBuilder {
    /// An empty scene of `width` x `height` pixels seen by `camera`, drawn with `settings` and lit
    /// by `environment`.
    pub fn new(
        width: u32,
        height: u32,
        camera: SceneCamera,
        environment: Arc<Environment>,
        settings: RenderSettings,
    ) -> Self {
        Self {
            scene: ReferenceScene {
                vertices: Vec::new(),
                triangles: Vec::new(),
                triangle_material: Vec::new(),
                materials: Vec::new(),
                lights: Vec::new(),
                camera,
                environment,
                sun: None,
                settings,
                width: width.max(1),
                height: height.max(1),
                bvh: Bvh::default(),
            },
        }
    }

    /// Adds `mesh` placed by `world` with `material`. A mirroring matrix keeps front faces
    /// front (the raster path flips its winding the same way).
    pub fn add_mesh(&mut self, mesh: &MeshData, world: Mat4, material: SceneMaterial) {
        let s = &mut self.scene;
        let material_index = s.materials.len() as u32;
        s.materials.push(material);
        let model3 = Mat3::from_mat4(world);
        let mirrored = model3.determinant() < 0.0;
        let normal_matrix = if model3.determinant().abs() > 0.0 { model3.inverse().transpose() } else { model3 };
        let base = s.vertices.len() as u32;
        s.vertices.extend(mesh.vertices.iter().map(|v| {
            let tangent = Vec4::from(v.tangent);
            let sign = if mirrored { -1.0 } else { 1.0 };
            SceneVertex {
                position: world.transform_point3(Vec3::from(v.position)),
                normal: normal_matrix * Vec3::from(v.normal),
                tangent: (model3 * tangent.truncate()).extend(tangent.w * sign),
                uv0: Vec2::from(v.uv0),
                uv1: Vec2::from(v.uv1),
                color: Vec4::from(v.color),
            }
        }));
        let count = mesh.vertices.len() as u32;
        for t in mesh.indices.chunks_exact(3) {
            if t.iter().any(|&i| i >= count) {
                continue;
            }
            let [a, b, c] = [t[0] + base, t[1] + base, t[2] + base];
            s.triangles.push(if mirrored { [a, c, b] } else { [a, b, c] });
            s.triangle_material.push(material_index);
        }
    }

    /// Adds a punctual light; the first directional one places the sky's sun disc.
    pub fn add_light(&mut self, light: SceneLight) {
        if matches!(light.kind, LightKind::Directional) && self.scene.sun.is_none() {
            self.scene.sun = Some(-light.direction);
        }
        self.scene.lights.push(light);
    }

    /// The scene with its hierarchy built.
    pub fn build(mut self) -> ReferenceScene {
        let s = &mut self.scene;
        let corners: Vec<[Vec3; 3]> = s.triangles.iter().map(|t| t.map(|i| s.vertices[i as usize].position)).collect();
        s.bvh = Bvh::build(&corners);
        self.scene
    }
}

/// The shading inputs at a surface point, after textures and the normal map.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SurfacePoint {
    pub position: DVec3,
    /// Geometric normal of the side the ray arrived on.
    pub face_normal: DVec3,
    pub normal: DVec3,
    /// The shading normal on the surface's front side (`normal` unflipped).
    pub outward_normal: DVec3,
    pub geometric_normal: DVec3,
    pub tangent: Option<DVec3>,
    pub base: Vec4,
    pub metallic: f64,
    pub roughness: f64,
    pub occlusion: f64,
    pub emissive_color: DVec3,
    pub emissive_strength: f64,
    pub uv0: Vec2,
    pub unlit: bool,
    pub specular: f64,
    pub specular_color: DVec3,
    pub transmission: f64,
    /// `KHR_materials_volume`: the surface bounds a volume (its geometry's, light refracts into
    /// it), else it is thin-walled.
    pub volume: bool,
    /// The volume's absorption coefficient per unit length, per channel: -ln(attenuation
    /// colour) / attenuation distance (zero without absorption).
    pub absorption: DVec3,
    /// `KHR_materials_dispersion` (20 / the Abbe number of the volume).
    pub dispersion: f64,
    pub ior: f64,
    pub clearcoat: Clearcoat,
    pub anisotropy: Option<Anisotropy>,
    pub thin_film: Option<ThinFilm>,
    pub sheen: Sheen,
    pub diffuse_transmission: DiffuseTransmission,
}

impl SurfacePoint {
    /// The radiance the surface emits towards `v`: its emission under its clear coat (which
    /// keeps 1 - [`Clearcoat::weight`] of it), or for an unlit material its base colour.
    pub fn emitted(&self, v: DVec3) -> DVec3 {
        if self.unlit {
            self.base.truncate().as_dvec3()
        } else {
            self.emissive_color * self.emissive_strength * (1.0 - self.clearcoat.weight(v))
        }
    }

    /// The core BRDF's material here.
    pub fn brdf_material(&self) -> super::brdf::BrdfMaterial {
        super::brdf::BrdfMaterial {
            base_color: self.base.truncate().as_dvec3(),
            metallic: self.metallic,
            perceptual_roughness: self.roughness,
            specular: self.specular,
            ior: self.ior,
            specular_color: self.specular_color,
            anisotropy: self.anisotropy,
            thin_film: self.thin_film,
        }
    }

    /// What the BSDF at this point is built from, with `settings`' BRDF variants.
    pub fn bsdf_inputs(&self, settings: &RenderSettings) -> super::bsdf::BsdfInputs {
        super::bsdf::BsdfInputs {
            normal: self.normal,
            face_normal: self.face_normal,
            outward_normal: self.outward_normal,
            material: self.brdf_material(),
            variants: super::brdf::BrdfVariants { visibility: settings.visibility, diffuse: settings.diffuse },
            multiscatter: settings.environment.multiscatter,
            transmission: self.transmission,
            thin_walled: !self.volume,
            ior: self.ior,
            clearcoat: self.clearcoat,
            sheen: self.sheen,
            diffuse_transmission: self.diffuse_transmission,
        }
    }
}

impl ReferenceScene {
    /// Image width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The settings the scene is drawn with.
    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }

    /// Number of triangles drawn.
    pub fn triangle_count(&self) -> usize {
        self.bvh.len()
    }

    fn interpolate<T>(&self, hit: &TriangleHit, f: impl Fn(&SceneVertex) -> T) -> T
    where
        T: std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>,
    {
        let [a, b, c] = self.triangles[hit.triangle as usize].map(|i| &self.vertices[i as usize]);
        f(a) * (1.0 - hit.u - hit.v) + f(b) * hit.u + f(c) * hit.v
    }

    fn material_of(&self, hit: &TriangleHit) -> &SceneMaterial {
        &self.materials[self.triangle_material[hit.triangle as usize] as usize]
    }

    /// The base colour alpha at a hit (factor x texture x vertex colour).
    fn alpha(&self, hit: &TriangleHit) -> f32 {
        let m = self.material_of(hit);
        let uv = (self.interpolate(hit, |v| v.uv0), self.interpolate(hit, |v| v.uv1));
        let texel = sample_slot(m, 0, uv, Vec4::ONE);
        m.material.base_color[3] * texel.w * self.interpolate(hit, |v| v.color).w
    }

    /// Whether a ray stops at `hit`: back faces of single-sided materials are culled when
    /// `cull`, masked texels below the cutoff let it through, and a blended surface stops it
    /// with probability alpha (`blend_u`, the same for the whole path sample, decides).
    pub(crate) fn stops(&self, hit: &TriangleHit, cull: bool, blend_u: f64) -> bool {
        let m = &self.material_of(hit).material;
        if cull && !hit.front && !m.double_sided {
            return false;
        }
        match m.alpha_mode {
            AlphaMode::Opaque => true,
            AlphaMode::Mask { cutoff } => self.alpha(hit) >= cutoff,
            AlphaMode::Blend => {
                // One uniform per surface and path sample: hash it with the triangle.
                let u = super::sampling::mix64(blend_u.to_bits() ^ (hit.triangle as u64).wrapping_mul(0x9e37_79b9));
                ((u >> 11) as f64 / (1u64 << 53) as f64) < self.alpha(hit) as f64
            }
        }
    }

    /// The nearest surface a ray from `origin` along `direction` stops at.
    pub(crate) fn trace(&self, origin: Vec3, direction: Vec3, cull: bool, blend_u: f64) -> Option<TriangleHit> {
        self.bvh
            .intersect(&Ray::new(origin, direction, 0.0, f32::INFINITY), false, &mut |h| self.stops(h, cull, blend_u))
    }

    /// Whether anything stops a ray from `origin` along `direction` before `distance`.
    pub(crate) fn occluded(&self, origin: Vec3, direction: Vec3, distance: f32, blend_u: f64) -> bool {
        self.bvh
            .intersect(&Ray::new(origin, direction, 0.0, distance), true, &mut |h| self.stops(h, false, blend_u))
            .is_some()
    }

    /// The shading inputs at `hit` for a ray along `direction` (as `fs_main` in `pbr.wgsl`);
    /// the occlusion texture is read only `with_occlusion` (1 otherwise).
    pub(crate) fn surface(&self, hit: &TriangleHit, ray: (Vec3, Vec3), with_occlusion: bool) -> SurfacePoint {
        let (origin, direction) = ray;
        let sm = self.material_of(hit);
        let m = &sm.material;
        let uv = (self.interpolate(hit, |v| v.uv0), self.interpolate(hit, |v| v.uv1));
        let base_sample = sample_slot(sm, 0, uv, Vec4::ONE);
        let mr = sample_slot(sm, 1, uv, Vec4::ONE);
        let occlusion_sample = if with_occlusion { sample_slot(sm, 3, uv, Vec4::ONE).x } else { 1.0 };
        let emissive_sample = sample_slot(sm, 4, uv, Vec4::ONE).truncate();
        let color = self.interpolate(hit, |v| v.color);
        let base = Vec4::from(m.base_color) * base_sample * color;

        let [a, b, c] = self.triangles[hit.triangle as usize].map(|i| self.vertices[i as usize].position);
        let face = (b - a).cross(c - a).normalize_or(Vec3::Z).as_dvec3();
        let mut n = self.interpolate(hit, |v| v.normal).normalize_or(face.as_vec3()).as_dvec3();
        let t_raw = self.interpolate(hit, |v| v.tangent);
        let has_frame = t_raw.truncate().length_squared() > 1e-12;
        let (mut t, mut bt) = (DVec3::X, DVec3::Y);
        if has_frame {
            let tr = t_raw.truncate().as_dvec3();
            t = (tr - n * n.dot(tr)).normalize_or(DVec3::X);
            bt = n.cross(t) * t_raw.w as f64;
        }
        // Back faces of double-sided materials: the whole frame flips (as the raster path). So
        // does a thin wall's (transmission without a volume): a sheet is the same from either
        // side, and paths reach its back from inside a closed mesh; and a diffusely transmitting
        // surface's, whose Lambertian BTDF lets light out of its volume as into it (its
        // interface refracts by the outward normal either way).
        let mut face_normal = face;
        let mut flipped = false;
        let thin_wall = m.has_transmission() && !m.has_volume();
        if !hit.front {
            face_normal = -face;
            if m.double_sided || thin_wall || m.has_diffuse_transmission() {
                flipped = true;
                n = -n;
                t = -t;
                bt = -bt;
            }
        }
        let geometric_normal = n;
        // A tangent-space normal map's normal in this frame (`n` where the slot is empty).
        let map_normal = |slot: usize, scale: f32, neutral: DVec3| {
            if !has_frame || sm.textures[slot].is_none() || m.texture_slots()[slot].texture.is_none() {
                return neutral;
            }
            let tn = sample_slot(sm, slot, uv, Vec4::new(0.5, 0.5, 1.0, 1.0)).truncate() * 2.0 - Vec3::ONE;
            let s = scale as f64;
            let mapped = t * (tn.x as f64 * s) + bt * (tn.y as f64 * s) + geometric_normal * tn.z as f64;
            if mapped.length_squared() > 1e-12 { mapped.normalize() } else { neutral }
        };
        n = map_normal(2, m.normal_scale, n);
        // The coat has its own normal map, else the geometry's normal (not the base's map).
        let clearcoat = if m.has_clearcoat() {
            Clearcoat {
                factor: (m.clearcoat * sample_slot(sm, 7, uv, Vec4::ONE).x).clamp(0.0, 1.0) as f64,
                roughness: (m.clearcoat_roughness * sample_slot(sm, 8, uv, Vec4::ONE).y).clamp(0.0, 1.0) as f64,
                normal: map_normal(9, m.clearcoat_normal_scale, geometric_normal),
            }
        } else {
            Clearcoat::NONE
        };
        let specular_sample = sample_slot(sm, 5, uv, Vec4::ONE).w;
        let transmission_sample = if m.has_transmission() { sample_slot(sm, 15, uv, Vec4::ONE).x } else { 1.0 };
        // KHR_materials_anisotropy: the texture's RG direction (x 2 - 1) rotated by the
        // material's rotation, or the rotation alone; its B times the strength.
        let anisotropy = m.has_anisotropy().then(|| {
            let (sin, cos) = (m.anisotropy_rotation as f64).sin_cos();
            let texel = sample_slot(sm, 10, uv, Vec4::new(1.0, 0.5, 1.0, 1.0));
            let mut direction = (cos, sin);
            if sm.textures[10].is_some() && m.anisotropy_texture.texture.is_some() {
                let d = glam::DVec2::new(texel.x as f64 * 2.0 - 1.0, texel.y as f64 * 2.0 - 1.0);
                let d = if d.length_squared() > 1e-12 { d.normalize() } else { glam::DVec2::X };
                direction = (cos * d.x - sin * d.y, sin * d.x + cos * d.y);
            }
            let along = (t * direction.0 + bt * direction.1).normalize_or(DVec3::X);
            Anisotropy {
                t: along,
                b: geometric_normal.cross(along).normalize_or(DVec3::Y),
                strength: (m.anisotropy_strength * texel.z).clamp(0.0, 1.0) as f64,
            }
        });
        let specular_color = (Vec3::from(m.specular_color) * sample_slot(sm, 6, uv, Vec4::ONE).truncate()).as_dvec3();
        // KHR_materials_iridescence: the factor times the texture's R; the thickness from the
        // minimum to the maximum by the thickness texture's G, the maximum without it.
        let thin_film = m.has_iridescence().then(|| {
            let (min, max) = (m.iridescence_thickness_min as f64, m.iridescence_thickness_max as f64);
            let textured = sm.textures[12].is_some() && m.iridescence_thickness_texture.texture.is_some();
            let g = sample_slot(sm, 12, uv, Vec4::ONE).y as f64;
            ThinFilm {
                factor: (m.iridescence * sample_slot(sm, 11, uv, Vec4::ONE).x).clamp(0.0, 1.0) as f64,
                ior: (m.iridescence_ior as f64).max(1.0),
                thickness: if textured { min + (max - min) * g } else { max },
            }
        });
        // KHR_materials_sheen: the colour times the texture's RGB, the roughness times its A.
        let sheen = if m.has_sheen() {
            let color = Vec3::from(m.sheen_color) * sample_slot(sm, 13, uv, Vec4::ONE).truncate();
            let roughness = m.sheen_roughness * sample_slot(sm, 14, uv, Vec4::ONE).w;
            Sheen { color: color.as_dvec3().max(DVec3::ZERO), roughness: roughness.clamp(0.0, 1.0) as f64 }
        } else {
            Sheen::NONE
        };
        // KHR_materials_diffuse_transmission: the factor times the texture's A, the colour times
        // its RGB.
        let diffuse_transmission = if m.has_diffuse_transmission() {
            let factor = m.diffuse_transmission * sample_slot(sm, 17, uv, Vec4::ONE).w;
            let color = Vec3::from(m.diffuse_transmission_color) * sample_slot(sm, 18, uv, Vec4::ONE).truncate();
            DiffuseTransmission { factor: factor.clamp(0.0, 1.0) as f64, color: color.as_dvec3().max(DVec3::ZERO) }
        } else {
            DiffuseTransmission::NONE
        };
        let position = (origin + direction * hit.t).as_dvec3();
        SurfacePoint {
            position,
            face_normal,
            normal: n,
            outward_normal: if flipped { -n } else { n },
            geometric_normal,
            tangent: has_frame.then_some(t),
            base,
            metallic: (m.metallic * mr.z).clamp(0.0, 1.0) as f64,
            roughness: (m.roughness * mr.y).clamp(0.0, 1.0) as f64,
            occlusion: (1.0 + m.occlusion_strength * (occlusion_sample - 1.0)) as f64,
            emissive_color: (Vec3::from(m.emissive) * emissive_sample).as_dvec3(),
            emissive_strength: m.emissive_strength as f64,
            uv0: uv.0,
            unlit: m.unlit,
            specular: (m.specular * specular_sample).clamp(0.0, 1.0) as f64,
            specular_color: specular_color.max(DVec3::ZERO),
            transmission: (m.transmission * transmission_sample).clamp(0.0, 1.0) as f64,
            volume: m.has_volume(),
            absorption: absorption(m),
            dispersion: if m.has_volume() { m.dispersion.max(0.0) as f64 } else { 0.0 },
            ior: if m.ior.is_finite() { m.ior.clamp(1.0, 10.0) as f64 } else { 1.5 },
            clearcoat,
            anisotropy,
            thin_film,
            sheen,
            diffuse_transmission,
        }
    }
}

/// `KHR_materials_volume`'s absorption coefficient per unit length, by Beer-Lambert's law: light
/// through distance d keeps attenuation_color^(d / attenuation_distance) = exp(-sigma d).
fn absorption(m: &PbrMaterial) -> DVec3 {
    let d = m.attenuation_distance as f64;
    if !(m.has_volume() && d > 0.0 && d.is_finite()) {
        return DVec3::ZERO;
    }
    Vec3::from(m.attenuation_color).as_dvec3().clamp(DVec3::splat(1e-9), DVec3::ONE).map(|c| -c.ln() / d)
}
