//! Lights beyond the sun: `--light KIND[:key=value...]` on the command line, and the viewer's
//! list of added lights, each an entity with a [`Light`] and a [`Transform`].

use engine::{Light, LightKind, Transform};
use glam::Vec3;

use crate::cli::parse_vec3;

/// A light as the command line and the viewer's panel describe it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSpec {
    pub light: Light,
    /// Point and spot lights: where the light is (in the figures' unit-sphere frame).
    pub position: Vec3,
    /// Directional and spot lights: the direction the light travels.
    pub direction: Vec3,
}

impl LightSpec {
    /// A light of `kind` ("directional", "point" or "spot") with the defaults: white; 3 lux from
    /// above and in front, or 10 cd at (1.5, 1.5, 1.5) aimed at the origin; a spot's cone 15° to
    /// 30° from its axis.
    pub fn new(kind: &str) -> Result<Self, String> {
        let position = Vec3::splat(1.5);
        let (kind, intensity) = match kind {
            "directional" => (LightKind::Directional, 3.0),
            "point" => (LightKind::Point, 10.0),
            "spot" => {
                (LightKind::Spot { inner_cone_angle: 15f32.to_radians(), outer_cone_angle: 30f32.to_radians() }, 10.0)
            }
            other => return Err(format!("'{other}' is not a light kind (directional, point or spot)")),
        };
        let light = Light { kind, color: [1.0; 3], intensity, range: None, shadows: true };
        let direction = match kind {
            LightKind::Directional => Vec3::new(-0.5, -1.0, -0.8).normalize(),
            _ => -position.normalize(),
        };
        Ok(Self { light, position, direction })
    }

    /// The kind's name, as [`LightSpec::new`] takes it.
    pub fn kind_name(&self) -> &'static str {
        match self.light.kind {
            LightKind::Directional => "directional",
            LightKind::Point => "point",
            LightKind::Spot { .. } => "spot",
        }
    }

    /// The transform that places and aims the light (lights shine down their -Z axis).
    pub fn transform(&self) -> Transform {
        Transform { translation: self.position, ..Transform::looking_along(self.direction) }
    }

    /// The light an entity carries, read back into a spec.
    pub fn from_entity(light: Light, transform: &Transform) -> Self {
        Self { light, position: transform.translation, direction: transform.rotation * Vec3::NEG_Z }
    }
}

/// `KIND[:key=value...]`: `directional:direction=X,Y,Z`, `point:position=X,Y,Z[:range=R]` or
/// `spot:position=X,Y,Z:direction=X,Y,Z[:inner=DEG][:outer=DEG]`, each with optional
/// `color=R,G,B` and `intensity=I` (lux for directional lights, candela otherwise).
pub fn parse_light(text: &str) -> Result<LightSpec, String> {
    let mut parts = text.split(':');
    let mut spec = LightSpec::new(parts.next().unwrap_or_default().trim())?;
    let kind = spec.kind_name();
    let (mut inner, mut outer) = match spec.light.kind {
        LightKind::Spot { inner_cone_angle, outer_cone_angle } => (inner_cone_angle, outer_cone_angle),
        _ => (0.0, 0.0),
    };
    for part in parts {
        let (key, value) = part.split_once('=').ok_or_else(|| format!("'{part}' is not key=value"))?;
        let number = |v: &str| -> Result<f32, String> {
            v.trim().parse::<f32>().ok().filter(|x| x.is_finite()).ok_or_else(|| format!("{key}={v} is not a number"))
        };
        let allowed = matches!(
            (key, kind),
            ("color" | "intensity", _)
                | ("direction", "directional" | "spot")
                | ("position" | "range", "point" | "spot")
                | ("inner" | "outer", "spot")
        );
        if !allowed {
            return Err(format!("a {kind} light has no {key}"));
        }
        match key {
            "color" => {
                let c = parse_vec3(value)?;
                if c.min_element() < 0.0 {
                    return Err(format!("color={value} has a negative component"));
                }
                spec.light.color = c.to_array();
            }
            "intensity" => {
                spec.light.intensity =
                    Some(number(value)?).filter(|i| *i >= 0.0).ok_or(format!("intensity={value} is negative"))?
            }
            "direction" => {
                spec.direction = Some(parse_vec3(value)?)
                    .filter(|d| d.length_squared() > 1e-12)
                    .ok_or("direction has zero length")?
                    .normalize()
            }
            "position" => spec.position = parse_vec3(value)?,
            "range" => {
                spec.light.range = Some(Some(number(value)?).filter(|r| *r > 0.0).ok_or("range must be positive")?)
            }
            "inner" => inner = number(value)?.to_radians(),
            "outer" => outer = number(value)?.to_radians(),
            _ => unreachable!("checked above"),
        }
    }
    if kind == "spot" {
        if !(0.0 <= inner && inner <= outer && outer <= std::f32::consts::FRAC_PI_2) {
            return Err(format!(
                "spot cone inner {:.1}° and outer {:.1}° must satisfy 0 <= inner <= outer <= 90",
                inner.to_degrees(),
                outer.to_degrees()
            ));
        }
        spec.light.kind = LightKind::Spot { inner_cone_angle: inner, outer_cone_angle: outer };
    }
    Ok(spec)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn light_specs_parse_with_defaults_and_name_their_errors() {
        let sun = parse_light("directional:direction=0,-2,0:intensity=5:color=1,0.5,0").unwrap();
        assert_eq!(sun.light.kind, LightKind::Directional);
        assert_eq!((sun.direction, sun.light.intensity, sun.light.color), (Vec3::NEG_Y, 5.0, [1.0, 0.5, 0.0]));
        // The transform aims the light's -Z axis along its direction.
        assert!((sun.transform().rotation * Vec3::NEG_Z).abs_diff_eq(Vec3::NEG_Y, 1e-6));
        let point = parse_light("point:position=1,2,3:range=8").unwrap();
        assert_eq!(
            (point.position, point.light.range, point.light.intensity),
            (Vec3::new(1.0, 2.0, 3.0), Some(8.0), 10.0)
        );
        let spot = parse_light("spot:inner=10:outer=20").unwrap();
        let LightKind::Spot { inner_cone_angle, outer_cone_angle } = spot.light.kind else { panic!("{spot:?}") };
        assert!(
            (inner_cone_angle.to_degrees() - 10.0).abs() < 1e-4 && (outer_cone_angle.to_degrees() - 20.0).abs() < 1e-4
        );
        // Read back from the entity's components, a spec is the same.
        let back = LightSpec::from_entity(spot.light, &spot.transform());
        assert!(back.position.abs_diff_eq(spot.position, 1e-6) && back.direction.abs_diff_eq(spot.direction, 1e-5));
        for (text, message) in [
            ("laser", "'laser' is not a light kind"),
            ("point:direction=0,0,1", "a point light has no direction"),
            ("directional:position=0,0,1", "a directional light has no position"),
            ("spot:inner=40:outer=20", "must satisfy 0 <= inner <= outer <= 90"),
            ("point:intensity=-1", "intensity=-1 is negative"),
            ("point:range=0", "range must be positive"),
            ("point:color=1,1", "not three comma-separated numbers"),
            ("spot:direction=0,0,0", "direction has zero length"),
            ("point:intensity", "'intensity' is not key=value"),
            ("point:intensity=lots", "intensity=lots is not a number"),
        ] {
            let error = parse_light(text).unwrap_err();
            assert!(error.contains(message), "{text}: {error}");
        }
    }
}
