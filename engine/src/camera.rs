//! Orbit camera parameters in the Khronos render-fidelity convention.

use glam::Vec3;

use crate::ecs::Transform;

/// `theta` = azimuth in degrees (0 puts the camera on +Z looking towards -Z, increasing towards +X),
/// `phi` = polar angle from +Y in degrees (90 = level with the target), `radius` = distance from `target`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitCamera {
    /// Azimuth in degrees: 0 on +Z, increasing towards +X.
    pub theta: f32,
    /// Polar angle from +Y in degrees (90 = level with the target).
    pub phi: f32,
    /// Distance from `target`, world units.
    pub radius: f32,
    /// The world-space point the camera orbits and looks at.
    pub target: Vec3,
}

impl Default for OrbitCamera {
    fn default() -> Self {
        Self { theta: 0.0, phi: 90.0, radius: 3.0, target: Vec3::ZERO }
    }
}

impl OrbitCamera {
    /// Camera position in world space.
    pub fn eye(&self) -> Vec3 {
        let (theta, phi) = (self.theta.to_radians(), self.phi.to_radians());
        self.target + self.radius * Vec3::new(phi.sin() * theta.sin(), phi.cos(), phi.sin() * theta.cos())
    }

    /// The camera entity's transform: at [`Self::eye`], looking at the target, +Y up.
    pub fn transform(&self) -> Transform {
        let eye = self.eye();
        // At the poles +Y is parallel to the view direction; use the azimuth's "back" as up instead.
        let forward = (self.target - eye).normalize_or(Vec3::NEG_Z);
        let up = if forward.cross(Vec3::Y).length_squared() < 1e-8 {
            let theta = self.theta.to_radians();
            -Vec3::new(theta.sin(), 0.0, theta.cos()) * forward.y.signum()
        } else {
            Vec3::Y
        };
        Transform::looking_at(eye, self.target, up)
    }

    /// Rotates by screen-space drag amounts in degrees; phi stays strictly between the poles.
    pub fn rotate(&mut self, d_theta: f32, d_phi: f32) {
        self.theta = (self.theta + d_theta).rem_euclid(360.0);
        self.phi = (self.phi + d_phi).clamp(0.5, 179.5);
    }

    /// Multiplies the radius, kept within sane bounds.
    pub fn zoom(&mut self, factor: f32) {
        if factor.is_finite() && factor > 0.0 {
            self.radius = (self.radius * factor).clamp(1e-3, 1e6);
        }
    }

    /// Moves the target in the camera's view plane by `dx`, `dy` in units of the radius.
    pub fn pan(&mut self, dx: f32, dy: f32) {
        let t = self.transform();
        let right = t.rotation * Vec3::X;
        let up = t.rotation * Vec3::Y;
        self.target += (right * dx + up * dy) * self.radius;
    }
}

/// The camera frames are drawn with and its world matrix: the first entity with a
/// [`Camera`](crate::ecs::Camera) and a world transform, else the default orbit.
pub fn active_camera(world: &hecs::World) -> (crate::ecs::Camera, glam::Mat4) {
    let mut query = world.query::<(&crate::ecs::Camera, &crate::ecs::GlobalTransform)>();
    match query.iter().next() {
        Some((camera, global)) => (*camera, global.0),
        None => (crate::ecs::Camera::default(), OrbitCamera::default().transform().matrix()),
    }
}
