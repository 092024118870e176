//! GPU mirror types: one `#[repr(C)]` + bytemuck struct per WGSL struct, with explicit padding.
//!
//! Each type's size is checked against the layout naga computes for the WGSL struct of the same
//! name (`tests/tests/shaders.rs`), so a field added on one side only fails a test.

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};

use crate::assets::Vertex;
use crate::settings::{Diffuse, Display, Tonemap, Visibility};

/// Most lights the forward pass evaluates (`MAX_LIGHTS` in `common/bindings.wgsl`).
pub const MAX_LIGHTS: usize = 16;

/// WGSL `FrameUniforms` (group 0, binding 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct FrameUniforms {
    pub view: [[f32; 4]; 4],
    pub proj: [[f32; 4]; 4],
    pub view_proj: [[f32; 4]; 4],
    pub inv_view_proj: [[f32; 4]; 4],
    pub camera_position: [f32; 4],
    pub viewport: [f32; 4],
    /// Left of the wipe (or everywhere): visibility, mode, diffuse, multiscatter.
    pub shading: [u32; 4],
    /// Right of the wipe: the same four.
    pub shading_b: [u32; 4],
    /// x = the wipe's split in pixels from the left (past the width: no wipe); y, z = 1 when the
    /// left, right side has no sky behind the figure (a data view).
    pub wipe: [f32; 4],
}

/// WGSL `GpuLight`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuLight {
    pub position: [f32; 3],
    pub range: f32,
    pub direction: [f32; 3],
    pub kind: u32,
    pub color: [f32; 3],
    pub intensity: f32,
    pub cos_inner: f32,
    pub cos_outer: f32,
    pub _pad: [f32; 2],
}

/// WGSL `LightsUniform` (group 0, binding 1).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct LightsUniform {
    pub count: [u32; 4],
    pub lights: [GpuLight; MAX_LIGHTS],
}

/// WGSL `EnvironmentUniforms` (group 1, binding 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct EnvironmentUniforms {
    pub zenith: [f32; 4],
    pub horizon: [f32; 4],
    pub ground: [f32; 4],
    pub sun_direction: [f32; 4],
    pub sun_radiance: [f32; 4],
    pub background: [f32; 4],
    pub mode: [u32; 4],
    pub ibl: [f32; 4],
    pub skybox: [f32; 4],
}

/// WGSL `InstanceData` (`shaders/instances.wgsl`): one element per drawable entity in the
/// instance buffer, and per drawn instance in the drawn buffer, the PBR pass's per-instance
/// vertex buffer ([`instance_layout`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct InstanceData {
    pub model: [[f32; 4]; 4],
    /// The columns of the inverse transpose of the model matrix's upper 3x3 (how normals
    /// transform), up to a positive scale; `normal_x[3]` is -1 where the model matrix mirrors
    /// (the tangent frame's handedness flips), else 1.
    pub normal_x: [f32; 4],
    pub normal_y: [f32; 4],
    pub normal_z: [f32; 4],
}

impl InstanceData {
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

/// WGSL `GatherParams` (`shaders/instances.wgsl`, binding 3).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GatherParams {
    /// Visible instances this frame.
    pub count: u32,
    pub _pad: [u32; 3],
}

/// WGSL `MaterialUniforms` (group 2, binding 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct MaterialUniforms {
    pub base_color: [f32; 4],
    pub emissive: [f32; 4],
    pub metallic: f32,
    pub roughness: f32,
    pub normal_scale: f32,
    pub occlusion_strength: f32,
    pub alpha_cutoff: f32,
    pub _pad: [u32; 3],
    /// Per texture slot, the two rows of its `KHR_texture_transform` 2x3 matrix.
    pub uv_transforms: [[f32; 4]; 10],
}

/// WGSL `TonemapUniforms` (tonemap pass, group 0, binding 1).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct TonemapUniforms {
    pub exposure: f32,
    pub curve: u32,
    pub _pad0: u32,
    /// How values become colours ([`Display::shader_id`]).
    pub display: u32,
    /// Right of the split: the curve and the display.
    pub curve_b: u32,
    pub display_b: u32,
    /// The wipe's split in pixels from the left (past the width: no wipe).
    pub split: f32,
    pub _pad: u32,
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
