//! The parts of the lit image a reference path gathers, by where the light came from (a
//! punctual light, the environment) and by which lobe of the first surface it left through:
//! what the lab's modes show of the reference ([`super::integrator`]).

use glam::DVec3;

use super::bsdf::BsdfValue;

/// The parts of the lit image at a pixel sample.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Parts {
    pub(crate) direct_diffuse: DVec3,
    pub(crate) direct_specular: DVec3,
    pub(crate) direct_clearcoat: DVec3,
    pub(crate) direct_sheen: DVec3,
    pub(crate) direct_transmission: DVec3,
    pub(crate) direct_diffuse_transmission: DVec3,
    pub(crate) ibl_diffuse: DVec3,
    pub(crate) ibl_specular: DVec3,
    pub(crate) ibl_clearcoat: DVec3,
    pub(crate) ibl_sheen: DVec3,
    pub(crate) ibl_transmission: DVec3,
    pub(crate) ibl_diffuse_transmission: DVec3,
    pub(crate) emitted: DVec3,
}

/// Where a contribution's light came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Source {
    /// A punctual light.
    Light,
    /// The environment (and what the scene copy holds behind a transmissive surface).
    Environment,
}

/// A path's weight so far: the first surface's BSDF weight by lobe, times the rest.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Throughput {
    pub(crate) first: BsdfValue,
    pub(crate) rest: DVec3,
}

impl Throughput {
    pub(crate) fn total(&self) -> DVec3 {
        self.first.total() * self.rest
    }
}

impl Parts {
    /// The punctual lights' parts, summed.
    pub(crate) fn direct(&self) -> DVec3 {
        self.direct_diffuse
            + self.direct_specular
            + self.direct_clearcoat
            + self.direct_sheen
            + self.direct_transmission
            + self.direct_diffuse_transmission
    }

    /// The environment's parts, summed.
    pub(crate) fn indirect(&self) -> DVec3 {
        self.ibl_diffuse
            + self.ibl_specular
            + self.ibl_clearcoat
            + self.ibl_sheen
            + self.ibl_transmission
            + self.ibl_diffuse_transmission
    }

    /// Adds light `value` (by the current vertex's lobes) reaching the camera through `path`
    /// (`None` at the first surface, where `value`'s own lobes are the first surface's).
    pub(crate) fn add(&mut self, source: Source, value: BsdfValue, path: Option<&Throughput>) {
        let mut v = match path {
            None => value,
            Some(p) => p.first.times(value.total() * p.rest),
        };
        // What the first surface transmits from farther along its path is the scene behind it,
        // lit by whatever lights it: the environment's part, as the raster path's copy of that
        // scene holds it. Only the lights it transmits itself are direct.
        if path.is_some() && source == Source::Light {
            self.ibl_transmission += v.transmission;
            v.transmission = DVec3::ZERO;
        }
        match source {
            Source::Light => {
                self.direct_diffuse += v.diffuse;
                self.direct_specular += v.specular;
                self.direct_clearcoat += v.clearcoat;
                self.direct_sheen += v.sheen;
                self.direct_transmission += v.transmission;
                self.direct_diffuse_transmission += v.diffuse_transmission;
            }
            Source::Environment => {
                self.ibl_diffuse += v.diffuse;
                self.ibl_specular += v.specular;
                self.ibl_clearcoat += v.clearcoat;
                self.ibl_sheen += v.sheen;
                self.ibl_transmission += v.transmission;
                self.ibl_diffuse_transmission += v.diffuse_transmission;
            }
        }
    }
}
