//! Components: plain data attached to `hecs` entities. None of them holds a GPU object; the
//! renderer keeps those in its caches, keyed by handle or entity.

use glam::{Mat4, Quat, Vec3};

mod material;
pub use material::{
    AlphaMode, Filter, PbrMaterial, SamplerSettings, TEXTURE_SLOTS, TextureHandle, TextureSlot, UvTransform, WrapMode,
};

/// Local transform relative to the parent (or the world when the entity has no [`Parent`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Position in the parent's space.
    pub translation: Vec3,
    /// Orientation (unit quaternion).
    pub rotation: Quat,
    /// Scale along each local axis.
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    /// No translation or rotation, unit scale.
    pub const IDENTITY: Self = Self { translation: Vec3::ZERO, rotation: Quat::IDENTITY, scale: Vec3::ONE };

    /// A transform at `translation`, unrotated and unscaled.
    pub fn from_translation(translation: Vec3) -> Self {
        Self { translation, ..Self::IDENTITY }
    }

    /// A transform at `eye` whose -Z axis points at `target` (glTF cameras and lights look down -Z).
    pub fn looking_at(eye: Vec3, target: Vec3, up: Vec3) -> Self {
        let view = Mat4::look_at_rh(eye, target, up);
        let (_, rotation, _) = view.inverse().to_scale_rotation_translation();
        Self { translation: eye, rotation, scale: Vec3::ONE }
    }

    /// A transform whose -Z axis points along `direction` (for directional and spot lights).
    pub fn looking_along(direction: Vec3) -> Self {
        let rotation = Quat::from_rotation_arc(Vec3::NEG_Z, direction.normalize_or(Vec3::NEG_Z));
        Self { rotation, ..Self::IDENTITY }
    }

    /// The local matrix: translation x rotation x scale.
    pub fn matrix(&self) -> Mat4 {
        Mat4::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }
}

/// World matrix, written by [`crate::systems::propagate_transforms`]; do not set it by hand.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlobalTransform(pub Mat4);

impl Default for GlobalTransform {
    fn default() -> Self {
        Self(Mat4::IDENTITY)
    }
}

impl GlobalTransform {
    /// The world-space position (the matrix's translation).
    pub fn translation(&self) -> Vec3 {
        self.0.w_axis.truncate()
    }

    /// The direction of the local -Z axis in world space (where cameras and lights point).
    pub fn forward(&self) -> Vec3 {
        (-self.0.z_axis.truncate()).normalize_or(Vec3::NEG_Z)
    }
}

/// Makes this entity's [`Transform`] relative to another entity's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Parent(pub hecs::Entity);

/// A human-readable name (glTF node or mesh names, UI labels).
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct Name(pub String);

/// A handle into the renderer's mesh cache ([`crate::Renderer::add_mesh`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MeshHandle {
    pub(crate) index: u32,
    pub(crate) generation: u32,
}

/// The mesh an entity draws; it is drawn when the entity also has a [`PbrMaterial`] and a
/// [`Transform`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Mesh(pub MeshHandle);

/// The weights of a mesh's morph targets, one per target (glTF `weights`: from the node, else
/// the mesh, else zeros; animations write them). Carried by the entities that draw a morphed
/// mesh, beside [`Deform`].
#[derive(Clone, Debug, PartialEq, Default)]
pub struct MorphWeights(pub Vec<f32>);

/// `KHR_materials_variants` on an entity that draws: its own material (the file's default) and
/// the material each variant that changes it gives, by variant index (the figure's
/// [`crate::systems::Prefab::variants`]). [`crate::systems::select_variant`] writes the chosen
/// one into the entity's [`PbrMaterial`].
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialVariants {
    /// The material without a variant.
    pub default: PbrMaterial,
    /// (variant, material) for each variant with a material of its own.
    pub by_variant: Vec<(usize, PbrMaterial)>,
}

impl MaterialVariants {
    /// The material `variant` gives (the default for `None` or a variant that leaves it as is).
    pub fn material(&self, variant: Option<usize>) -> PbrMaterial {
        variant.and_then(|v| self.by_variant.iter().find(|(i, _)| *i == v)).map_or(self.default, |(_, m)| *m)
    }
}

/// A glTF skin on an entity that draws a skinned mesh: its joints' entities and their inverse
/// bind matrices. The joint matrices (`joint's world × inverse bind`, in the mesh entity's
/// space) are computed each frame from the joints' [`GlobalTransform`]s.
#[derive(Clone, Debug, PartialEq)]
pub struct Skin {
    /// The joint entities, in the skin's order (what the mesh's `JOINTS_n` index).
    pub joints: Vec<hecs::Entity>,
    /// One per joint: from the mesh's bind space into the joint's.
    pub inverse_bind: std::sync::Arc<[Mat4]>,
}

/// Marks an entity whose mesh is posed each frame (by its [`Skin`] and [`MorphWeights`]):
/// `source` is the mesh as the file has it (the renderer uploads its deformation with
/// [`crate::Renderer::add_deformation`]); the pose system draws the entity with a posed copy,
/// setting its [`Mesh`] to that copy's handle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Deform {
    /// The bind-pose mesh the posed copy is made from.
    pub source: MeshHandle,
}

/// The kind of a punctual light (`KHR_lights_punctual`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// Parallel rays along the entity's -Z axis; intensity in lux.
    Directional,
    /// Emits in all directions from the entity's position; intensity in candela.
    Point,
    /// A cone along the entity's -Z axis; intensity in candela. Angles in radians from the axis.
    Spot {
        /// Angle of the inner cone, where the falloff begins (radians).
        inner_cone_angle: f32,
        /// Angle of the outer cone, where the light ends (radians).
        outer_cone_angle: f32,
    },
}

/// A punctual light. Position and direction come from the entity's transform.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// Directional, point or spot.
    pub kind: LightKind,
    /// Linear RGB.
    pub color: [f32; 3],
    /// Lux for directional lights, candela for point and spot lights.
    pub intensity: f32,
    /// Point and spot lights: distance where the light's influence ends; `None` = infinite.
    pub range: Option<f32>,
    /// Whether the light casts shadows (while [`crate::ShadowSettings::enabled`] is set): true
    /// for the lights the constructors make and those a glTF file brings.
    pub shadows: bool,
}

impl Light {
    /// A directional light of `illuminance` lux.
    pub fn directional(color: [f32; 3], illuminance: f32) -> Self {
        Self { kind: LightKind::Directional, color, intensity: illuminance, range: None, shadows: true }
    }

    /// A point light of intensity `candela`, with an optional range.
    pub fn point(color: [f32; 3], candela: f32, range: Option<f32>) -> Self {
        Self { kind: LightKind::Point, color, intensity: candela, range, shadows: true }
    }

    /// The cosines of the spot cone's inner and outer angles as shading uses them (outer clamped
    /// to [0, 90°], inner to [0, outer]); (1, 1) for the other kinds.
    pub fn cone_cosines(&self) -> (f32, f32) {
        match self.kind {
            LightKind::Spot { inner_cone_angle, outer_cone_angle } => {
                let outer = outer_cone_angle.clamp(0.0, std::f32::consts::FRAC_PI_2);
                (inner_cone_angle.clamp(0.0, outer).cos(), outer.cos())
            }
            _ => (1.0, 1.0),
        }
    }

    /// The intensity as shading uses it: non-negative, 0 when not finite.
    pub fn shaded_intensity(&self) -> f32 {
        if self.intensity.is_finite() { self.intensity.max(0.0) } else { 0.0 }
    }

    /// The range as shading uses it: a finite positive range, else 0 (infinite).
    pub fn shaded_range(&self) -> f32 {
        self.range.filter(|r| r.is_finite() && *r > 0.0).unwrap_or(0.0)
    }
}

/// A perspective camera looking down its entity's -Z axis. The aspect ratio is the target's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Vertical field of view in radians.
    pub fov_y: f32,
    /// Distance to the near plane.
    pub near: f32,
    /// `None` = infinite far plane.
    pub far: Option<f32>,
}

impl Default for Camera {
    fn default() -> Self {
        Self { fov_y: 45f32.to_radians(), near: 0.05, far: None }
    }
}

impl Camera {
    /// The right-handed perspective projection (depth 0 to 1) for `aspect` = width / height (an
    /// invalid aspect counts as 1).
    pub fn projection(&self, aspect: f32) -> Mat4 {
        let aspect = if aspect.is_finite() && aspect > 0.0 { aspect } else { 1.0 };
        match self.far {
            Some(far) => Mat4::perspective_rh(self.fov_y, aspect, self.near, far),
            None => Mat4::perspective_infinite_rh(self.fov_y, aspect, self.near),
        }
    }
}
