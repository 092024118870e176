//! The procedural sky's radiance on the CPU (mirrors `shaders/common/sky.wgsl`).

use glam::Vec3;

use crate::settings::ProceduralSky;

/// Radiance of `sky` along `direction`, with the sun disc centred on `towards_sun` when given.
pub fn sky_radiance(sky: &ProceduralSky, towards_sun: Option<Vec3>, direction: Vec3) -> Vec3 {
    let d = direction.normalize();
    let (zenith, horizon, ground) = (Vec3::from(sky.zenith), Vec3::from(sky.horizon), Vec3::from(sky.ground));
    let mut color = if d.y >= 0.0 {
        horizon.lerp(zenith, d.y.sqrt())
    } else {
        horizon.lerp(ground, ((-d.y).sqrt() * 4.0).min(1.0))
    };
    if let Some(sun) = towards_sun
        && sky.sun_angular_radius_deg > 0.0
        && d.dot(sun.normalize()) >= sky.sun_angular_radius_deg.to_radians().cos()
    {
        color += Vec3::from(sky.sun_radiance);
    }
    color
}
