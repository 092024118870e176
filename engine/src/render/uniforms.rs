//! GPU mirror types: one struct with named fields per WGSL struct, declared with
//! [`gpu_struct!`](crate::gpu_struct) (`#[repr(C)]` + bytemuck, explicit padding named `_pad*`).
//!
//! Each field's offset and each type's size are checked against the layout naga computes for the
//! WGSL struct of the same name (`tests/tests/shaders.rs`), so a field added or moved on one side
//! only fails a test.

use glam::{Mat4, Vec3, Vec4};

use crate::assets::Vertex;
use crate::gpu_struct;
use crate::settings::{Diffuse, Display, Tonemap, Visibility};

/// Most lights the forward pass evaluates (`MAX_LIGHTS` in `common/bindings.wgsl`).
pub const MAX_LIGHTS: usize = 16;

gpu_struct! {
    /// WGSL `ShadingSwitches`: the BRDF variants and the output of one side of the wipe.
    pub struct ShadingSwitches {
        /// The visibility term: `VISIBILITY_*` in `common/brdf.wgsl` ([`Visibility::shader_id`]).
        pub visibility: u32,
        /// What the PBR pass outputs: `MODE_*` in `pbr.wgsl` (`ShadingMode::shader_id`).
        pub mode: u32,
        /// The diffuse lobe: `DIFFUSE_*` in `common/brdf.wgsl` ([`Diffuse::shader_id`]).
        pub diffuse: u32,
        /// 1 for multiple-scattering energy compensation, else 0.
        pub multiscatter: u32,
    }
}

gpu_struct! {
    /// WGSL `FrameUniforms` (group 0, binding 0 and 2): the camera and the frame's switches.
    pub struct FrameUniforms {
        /// World to view space.
        pub view: Mat4,
        /// View to clip space (cropped to one pixel while a probe renders).
        pub proj: Mat4,
        /// `proj * view`.
        pub view_proj: Mat4,
        /// The inverse of `view_proj`.
        pub inv_view_proj: Mat4,
        /// The camera's position in world space.
        pub camera_position: Vec3,
        /// Padding.
        pub _pad0: f32,
        /// The render target's size in pixels.
        pub viewport_size: [f32; 2],
        /// One over `viewport_size`.
        pub inverse_viewport_size: [f32; 2],
        /// Left of the wipe, or everywhere without one.
        pub shading: ShadingSwitches,
        /// Right of the wipe.
        pub shading_b: ShadingSwitches,
        /// The wipe's split in pixels from the left (past the width: no wipe).
        pub wipe_split: f32,
        /// 1 when the left side shows values, not radiance (no sky behind the figure), else 0.
        pub left_is_data: u32,
        /// The same for the right side.
        pub right_is_data: u32,
        /// The light whose visibility the `shadow` mode shows (0 but in a probe).
        pub shadow_light: u32,
    }
}

gpu_struct! {
    /// WGSL `GpuLight`: one punctual light (`KHR_lights_punctual`).
    pub struct GpuLight {
        /// World-space position (point and spot lights).
        pub position: [f32; 3],
        /// Distance at which a point or spot light's attenuation reaches zero; 0 = infinite.
        pub range: f32,
        /// Direction the light travels (world space, unit length).
        pub direction: [f32; 3],
        /// `LIGHT_DIRECTIONAL`, `LIGHT_POINT` or `LIGHT_SPOT` (`common/bindings.wgsl`).
        pub kind: u32,
        /// Linear RGB colour.
        pub color: [f32; 3],
        /// Directional: illuminance (lux); point and spot: luminous intensity (candela).
        pub intensity: f32,
        /// Cosine of a spot light's inner cone angle.
        pub cos_inner: f32,
        /// Cosine of a spot light's outer cone angle.
        pub cos_outer: f32,
        /// The light's first shadow view in `ShadowUniforms::views` and the shadow map array,
        /// or [`NO_SHADOW`].
        pub shadow_view: u32,
        /// Its shadow views: a directional light's cascades, 1 for a spot light, 6 for a point
        /// light's cube faces (+X, -X, +Y, -Y, +Z, -Z); 0 without shadows.
        pub shadow_views: u32,
    }
}

/// `GpuLight::shadow_view` of a light that casts no shadow (`NO_SHADOW` in `common/bindings.wgsl`).
pub const NO_SHADOW: u32 = u32::MAX;

/// Most shadow views (maps) a frame holds, over all lights (`MAX_SHADOW_VIEWS` in
/// `common/bindings.wgsl`): a sun's cascades, a spot light's map, a point light's six faces.
pub const MAX_SHADOW_VIEWS: usize = 24;

gpu_struct! {
    /// WGSL `ShadowView`: one shadow map as the PBR pass reads it.
    pub struct ShadowView {
        /// World to the map's clip space (depth 0 to 1).
        pub view_proj: Mat4,
        /// A texel's width in world units: as is for an orthographic map, per unit of clip w
        /// (distance along the map's axis) for a perspective one.
        pub texel: f32,
        /// A cascade's far end, in view depth from the camera (cascades only).
        pub split: f32,
        /// 1 for a perspective map (spot, point), 0 for an orthographic one.
        pub perspective: u32,
        /// Padding.
        pub _pad0: u32,
    }
}

gpu_struct! {
    /// WGSL `ShadowUniforms` (group 0, binding 4): the frame's shadow views and biases.
    pub struct ShadowUniforms {
        /// The constant bias towards the light, in texels ([`crate::ShadowSettings::depth_bias`]).
        pub depth_bias: f32,
        /// The normal-offset bias, in texels ([`crate::ShadowSettings::normal_bias`]).
        pub normal_bias: f32,
        /// One over the map size (a texel in uv).
        pub texel_uv: f32,
        /// Padding.
        pub _pad0: f32,
        /// Per light (by its index in the light buffer), the view depths where its first three
        /// cascades end (the fourth ends nowhere); read by light index, so that the cascade's
        /// choice reads no per-pixel index.
        pub splits: [Vec4; MAX_LIGHTS],
        /// The views in use (the lights name theirs).
        pub views: [ShadowView; MAX_SHADOW_VIEWS],
    }
}

gpu_struct! {
    /// WGSL `CasterView` (`shadow.wgsl`, group 0): the view a shadow map is drawn from; one
    /// every [`CASTER_VIEW_STRIDE`] bytes of its buffer, bound at a dynamic offset.
    pub struct CasterView {
        /// World to the map's clip space.
        pub view_proj: Mat4,
    }
}

/// Bytes from one [`CasterView`] to the next in their buffer (the dynamic-offset alignment).
pub const CASTER_VIEW_STRIDE: u64 = 256;

gpu_struct! {
    /// WGSL `LightsUniform` (group 0, binding 1 and 3).
    pub struct LightsUniform {
        /// Lights in use, at most [`MAX_LIGHTS`].
        pub count: u32,
        /// Padding.
        pub _pad0: u32,
        /// Padding.
        pub _pad1: u32,
        /// Padding.
        pub _pad2: u32,
        /// The first `count` are shaded.
        pub lights: [GpuLight; MAX_LIGHTS],
    }
}

gpu_struct! {
    /// WGSL `EnvironmentUniforms` (group 1, binding 0 and 7): the sky, the background and how the
    /// baked maps are read.
    pub struct EnvironmentUniforms {
        /// The procedural sky's radiance straight up (linear RGB).
        pub zenith: Vec3,
        /// Padding.
        pub _pad0: f32,
        /// Its radiance at the horizon.
        pub horizon: Vec3,
        /// Padding.
        pub _pad1: f32,
        /// Its radiance below the horizon.
        pub ground: Vec3,
        /// Padding.
        pub _pad2: f32,
        /// Unit direction towards the sun.
        pub sun_direction: Vec3,
        /// Cosine of the sun disc's angular radius.
        pub sun_cos_radius: f32,
        /// Radiance of the sun disc (linear RGB).
        pub sun_radiance: Vec3,
        /// Padding.
        pub _pad3: f32,
        /// The background when `background_mode` is `BACKGROUND_COLOR` (linear RGBA).
        pub background: Vec4,
        /// `BACKGROUND_*` in `common/bindings.wgsl`.
        pub background_mode: u32,
        /// 1 when a sun disc is drawn.
        pub sun_disc: u32,
        /// What the skybox shows: `SKYBOX_*` in `common/bindings.wgsl`.
        pub skybox_source: u32,
        /// 1 when the skybox shows `sky_panorama` (a panorama source, unblurred) instead of the cube.
        pub skybox_panorama: u32,
        /// The environment's intensity times the maps' radiance scale (what texels are multiplied by).
        pub ibl_scale: f32,
        /// Cosine of the environment's yaw about +Y.
        pub yaw_cos: f32,
        /// Sine of the environment's yaw about +Y.
        pub yaw_sin: f32,
        /// Mip level of roughness 1 in the specular cube.
        pub specular_max_mip: f32,
        /// Mip level of the specular cube the skybox shows (0 = sharp).
        pub skybox_mip: f32,
        /// The environment's intensity (the procedural sky's scale).
        pub sky_intensity: f32,
        /// `sky_panorama`'s last mip level.
        pub panorama_max_mip: f32,
        /// `sky_panorama`'s texels per radian along u (width / 2 pi).
        pub panorama_texels_per_radian: f32,
    }
}

gpu_struct! {
    /// WGSL `InstanceData` (`shaders/instances.wgsl`): one element per drawable entity in the
    /// instance buffer, and per drawn instance in the drawn buffer, the PBR pass's per-instance
    /// vertex buffer ([`instance_layout`]).
    pub struct InstanceData {
        /// The model (world from object) matrix's columns.
        pub model: [[f32; 4]; 4],
        /// The columns of the inverse transpose of the model matrix's upper 3x3 (how normals
        /// transform), up to a positive scale; `normal_x[3]` is -1 where the model matrix mirrors
        /// (the tangent frame's handedness flips), else 1.
        pub normal_x: [f32; 4],
        /// The second column.
        pub normal_y: [f32; 4],
        /// The third column.
        pub normal_z: [f32; 4],
    }
}

impl InstanceData {
    /// The instance data of an entity with world matrix `world`.
    pub fn from_world(world: Mat4) -> Self {
        let (x, y, z) = (world.x_axis.truncate(), world.y_axis.truncate(), world.z_axis.truncate());
        // The inverse transpose of the 3x3 with columns x, y, z is [y×z, z×x, x×y] / det; the
        // shader normalises normals, so |det| is dropped and only its sign kept (no division).
        // A degenerate (zero-scale) or non-finite matrix keeps identity normals.
        let (a, b, c) = (y.cross(z), z.cross(x), x.cross(y));
        let det = x.dot(a);
        let sign = if det < 0.0 { -1.0 } else { 1.0 };
        let (a, b, c) = if det.abs() > f32::MIN_POSITIVE && det.is_finite() {
            (a * sign, b * sign, c * sign)
        } else {
            (Vec3::X, Vec3::Y, Vec3::Z)
        };
        Self {
            model: world.to_cols_array_2d(),
            normal_x: a.extend(sign).to_array(),
            normal_y: b.extend(0.0).to_array(),
            normal_z: c.extend(0.0).to_array(),
        }
    }

    /// The model matrix mirrors (negative determinant): front faces wind clockwise.
    pub fn mirrored(&self) -> bool {
        self.normal_x[3] < 0.0
    }
}

gpu_struct! {
    /// WGSL `DeformParams` (`shaders/deform.wgsl`, at the head of each copy's pose slot).
    pub struct DeformParams {
        /// Vertices of the mesh.
        pub vertex_count: u32,
        /// Morph targets.
        pub target_count: u32,
        /// Four-joint influence sets per vertex (0: not skinned).
        pub sets: u32,
        /// vec4 rows per (target, vertex) of the deform buffer.
        pub rows: u32,
        /// The normal delta's row within them (0: none).
        pub normal_row: u32,
        /// The tangent delta's row within them (0: none).
        pub tangent_row: u32,
        /// Where the influences start in the deform buffer, in vec4s.
        pub skin_offset: u32,
        /// Where the joint matrices start in the pose's data, in vec4s.
        pub joint_offset: u32,
        /// Joint matrices in the pose.
        pub joint_count: u32,
        /// vec4 rows of every pose slot of the page (the same in each: copy c's is at c × this).
        pub pose_rows: u32,
        /// Padding.
        pub _pad1: u32,
        /// Padding.
        pub _pad2: u32,
    }
}

gpu_struct! {
    /// WGSL `GatherParams` (`shaders/instances.wgsl`, binding 3).
    pub struct GatherParams {
        /// Visible instances this frame.
        pub count: u32,
        /// Padding.
        pub _pad0: u32,
        /// Padding.
        pub _pad1: u32,
        /// Padding.
        pub _pad2: u32,
    }
}

gpu_struct! {
    /// WGSL `UvTransformRows`: a texture slot's `KHR_texture_transform` as the two rows of its
    /// 2x3 matrix (uv' = (u . (uv, 1), v . (uv, 1))).
    pub struct UvTransformRows {
        /// The row that gives u'.
        pub u: [f32; 3],
        /// Padding.
        pub _pad0: f32,
        /// The row that gives v'.
        pub v: [f32; 3],
        /// Padding.
        pub _pad1: f32,
    }
}

gpu_struct! {
    /// WGSL `MaterialUniforms` (group 2, binding 0): a glTF metallic-roughness material's factors.
    pub struct MaterialUniforms {
        /// Linear RGBA base colour factor.
        pub base_color: [f32; 4],
        /// Linear RGB emissive factor.
        pub emissive: [f32; 3],
        /// `KHR_materials_emissive_strength` (1 without it).
        pub emissive_strength: f32,
        /// Metalness factor.
        pub metallic: f32,
        /// Perceptual roughness factor.
        pub roughness: f32,
        /// The normal texture's XY scale.
        pub normal_scale: f32,
        /// How much the occlusion texture attenuates indirect light.
        pub occlusion_strength: f32,
        /// Alpha below which a masked material discards.
        pub alpha_cutoff: f32,
        /// `KHR_materials_ior`: the dielectric's index of refraction.
        pub ior: f32,
        /// `KHR_materials_specular`'s strength.
        pub specular: f32,
        /// `KHR_materials_clearcoat`'s factor (0: no coat).
        pub clearcoat: f32,
        /// `KHR_materials_specular`'s linear F0 tint.
        pub specular_color: [f32; 3],
        /// The coat's perceptual roughness.
        pub clearcoat_roughness: f32,
        /// The coat's normal texture's XY scale.
        pub clearcoat_normal_scale: f32,
        /// `KHR_materials_anisotropy`'s strength (0: isotropic).
        pub anisotropy_strength: f32,
        /// Its rotation from the tangent, radians.
        pub anisotropy_rotation: f32,
        /// `KHR_materials_iridescence`'s factor (0: no film).
        pub iridescence: f32,
        /// The film's index of refraction.
        pub iridescence_ior: f32,
        /// The film's thickness (nm) where its thickness texture's G is 0.
        pub iridescence_thickness_min: f32,
        /// The film's thickness (nm) where that G is 1, and without the texture.
        pub iridescence_thickness_max: f32,
        /// `KHR_materials_sheen`'s perceptual roughness.
        pub sheen_roughness: f32,
        /// `KHR_materials_sheen`'s linear colour (black: no sheen).
        pub sheen_color: [f32; 3],
        /// `KHR_materials_transmission`'s factor.
        pub transmission: f32,
        /// `KHR_materials_volume`'s attenuation colour (linear).
        pub attenuation_color: [f32; 3],
        /// The volume's thickness (0: thin-walled).
        pub thickness: f32,
        /// The volume's attenuation distance (0: infinite, no absorption).
        pub attenuation_distance: f32,
        /// `KHR_materials_dispersion` (20 / the Abbe number).
        pub dispersion: f32,
        /// Padding.
        pub _pad0: [f32; 2],
        /// `KHR_materials_diffuse_transmission`'s linear colour.
        pub diffuse_transmission_color: [f32; 3],
        /// `KHR_materials_diffuse_transmission`'s factor (0: none).
        pub diffuse_transmission: f32,
        /// Per texture slot ([`crate::ecs::TEXTURE_SLOTS`] order).
        pub uv_transforms: [UvTransformRows; 19],
    }
}

gpu_struct! {
    /// WGSL `TonemapUniforms` (tonemap pass, group 2, binding 1 and 2).
    pub struct TonemapUniforms {
        /// Linear scale 2^EV applied before the curve.
        pub exposure: f32,
        /// The tone curve ([`Tonemap::shader_id`]).
        pub curve: u32,
        /// Padding.
        pub _pad0: u32,
        /// How values become colours ([`Display::shader_id`]).
        pub display: u32,
        /// Right of the split: the curve.
        pub curve_b: u32,
        /// Right of the split: the display.
        pub display_b: u32,
        /// The wipe's split in pixels from the left (past the width: no wipe).
        pub split: f32,
        /// Padding.
        pub _pad1: u32,
    }
}

/// The PBR pipeline's vertex attributes: [`Vertex`]'s fields at locations 0-5 of `pbr.wgsl`.
pub const VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 6] = wgpu::vertex_attr_array![
    0 => Float32x3, 1 => Float32x3, 2 => Float32x4, 3 => Float32x2, 4 => Float32x2, 5 => Float32x4
];

/// The PBR pipeline's per-instance attributes: [`InstanceData`]'s seven columns at locations 6-12.
pub const INSTANCE_ATTRIBUTES: [wgpu::VertexAttribute; 7] = wgpu::vertex_attr_array![
    6 => Float32x4, 7 => Float32x4, 8 => Float32x4, 9 => Float32x4, 10 => Float32x4, 11 => Float32x4, 12 => Float32x4
];

/// How the PBR pipeline reads the drawn instances' buffer, one [`InstanceData`] an instance.
pub fn instance_layout() -> wgpu::VertexBufferLayout<'static> {
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<InstanceData>() as wgpu::BufferAddress,
        step_mode: wgpu::VertexStepMode::Instance,
        attributes: &INSTANCE_ATTRIBUTES,
    }
}

/// How the PBR pipeline reads a mesh's vertex buffer of [`Vertex`]es.
pub fn vertex_layout() -> wgpu::VertexBufferLayout<'static> {
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<Vertex>() as wgpu::BufferAddress,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &VERTEX_ATTRIBUTES,
    }
}

// The WGSL constant of each setting variant, kept here beside the structs that carry them.

impl Tonemap {
    /// The value of `TONEMAP_*` in `tonemap.wgsl`.
    pub fn shader_id(self) -> u32 {
        match self {
            Tonemap::None => 0,
            Tonemap::Reinhard => 1,
            Tonemap::AcesFitted => 2,
            Tonemap::PbrNeutral => 3,
            Tonemap::AcesNarkowicz => 4,
            Tonemap::Agx => 5,
        }
    }
}

impl Visibility {
    /// The value of `VISIBILITY_*` in `common/brdf.wgsl`.
    pub fn shader_id(self) -> u32 {
        match self {
            Visibility::SmithCorrelated => 0,
            Visibility::SchlickGgx => 1,
        }
    }
}

impl Diffuse {
    /// The value of `DIFFUSE_*` in `common/brdf.wgsl`.
    pub fn shader_id(self) -> u32 {
        match self {
            Diffuse::Lambert => 0,
            Diffuse::Burley => 1,
        }
    }
}

impl Display {
    /// The value of `DISPLAY_*` in `tonemap.wgsl`.
    pub fn shader_id(self) -> u32 {
        match self {
            Display::Radiance => 0,
            Display::Color => 1,
            Display::Raw => 2,
        }
    }
}
