//! The environment around the scene: what the skybox shows behind the geometry.

/// The built-in sky: a vertical gradient plus a sun disc placed opposite the first directional
/// light's direction (so the visible sun is where the light comes from). Radiance values are linear.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProceduralSky {
    pub zenith: [f32; 3],
    pub horizon: [f32; 3],
    pub ground: [f32; 3],
    /// Radiance added inside the sun disc.
    pub sun_radiance: [f32; 3],
    /// Angular radius of the sun disc in degrees; 0 hides it.
    pub sun_angular_radius_deg: f32,
}

impl Default for ProceduralSky {
    fn default() -> Self {
        Self {
            zenith: [0.18, 0.36, 0.78],
            horizon: [0.72, 0.80, 0.90],
            ground: [0.20, 0.18, 0.16],
            sun_radiance: [40.0, 36.0, 30.0],
            sun_angular_radius_deg: 1.5,
        }
    }
}

/// What fills pixels no geometry covers.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Background {
    /// The environment (the procedural sky), drawn by the skybox pass.
    #[default]
    Environment,
    /// A constant linear RGB radiance, opaque.
    Color([f32; 3]),
    /// Alpha 0: PNG output keeps the background transparent.
    Transparent,
}
