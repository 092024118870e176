//! Where each shadow map looks from: the frame's shadow views, planned on the CPU from the
//! lights that cast ([`ShadowCaster`], assigned their views by the light upload), the camera and
//! the bounds of what is drawn. The shadow pass ([`super::passes::ShadowPass`]) draws the casters
//! into one depth-array layer a view; the PBR pass reads them through `ShadowUniforms`.
//!
//! - **Directional lights: cascades.** The view depths the scene's bounds span are split by the
//!   practical scheme (Zhang et al. 2006, λ = [`SPLIT_LAMBDA`]: a blend of logarithmic splits,
//!   which give each cascade the same texels per screen pixel, and uniform ones, which keep the
//!   near cascades from being too thin when the near plane is close), each slice of the view
//!   frustum enclosed in its bounding sphere (no larger than the scene's), and the sphere's
//!   orthographic map made stable: its radius rounded up to steps of 2^(1/8), so that small
//!   camera moves keep the texel size, and its centre snapped to whole texels in the light's
//!   frame, so that the map's texels stay put in the world as the camera moves and rotates
//!   (Valient 2008, "stable cascaded shadow maps"). The map's depth spans the whole scene, so a
//!   caster outside the slice still shadows it.
//! - **Spot lights:** a perspective map over the outer cone, its depth range the scene's.
//! - **Point lights:** six perspective maps, a cube's faces, each a little wider than 90° so that
//!   the filter's taps near a face's edge stay on that face.

use glam::{Mat4, Vec3};

use super::uniforms::{MAX_SHADOW_VIEWS, NO_SHADOW, ShadowView};
use crate::ecs::{Camera, LightKind};
use crate::settings::ShadowSettings;

/// λ of the practical split scheme: 1 is logarithmic, 0 uniform.
pub const SPLIT_LAMBDA: f32 = 0.75;

/// Texels of margin a point light's cube faces keep beyond 90° (the filter reads 1.5 texels out,
/// beside the receiver's normal offset).
const FACE_MARGIN_TEXELS: f32 = 3.0;

/// A light that casts, as the light upload assigned it its views.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowCaster {
    /// The light's index in the light buffer.
    pub light: u32,
    /// Directional, point or spot.
    pub kind: LightKind,
    /// World position (point and spot).
    pub position: Vec3,
    /// The direction the light travels (directional, spot).
    pub direction: Vec3,
    /// A spot light's outer cone half-angle, in radians.
    pub outer_angle: f32,
    /// The first of its views.
    pub first_view: u32,
    /// How many views it has.
    pub views: u32,
}

impl ShadowCaster {
    /// The number of views a light of `kind` needs with `cascades` cascades.
    pub fn views_for(kind: LightKind, cascades: u32) -> u32 {
        match kind {
            LightKind::Directional => cascades,
            LightKind::Spot { .. } => 1,
            LightKind::Point => 6,
        }
    }
}

/// Gives each light of `lights` that casts its views, in order, while they fit in
/// [`MAX_SHADOW_VIEWS`]: its first view and count for its `GpuLight`, or ([`NO_SHADOW`], 0).
/// Returns the views used and whether a light was left without shadows.
pub fn assign_views(
    lights: impl Iterator<Item = (LightKind, bool)>,
    settings: &ShadowSettings,
    mut assign: impl FnMut(usize, u32, u32),
) -> (u32, bool) {
    let mut used = 0u32;
    let mut left_out = false;
    for (i, (kind, casts)) in lights.enumerate() {
        let views = ShadowCaster::views_for(kind, settings.cascade_count());
        if !(settings.enabled && casts) {
            assign(i, NO_SHADOW, 0);
        } else if used + views <= MAX_SHADOW_VIEWS as u32 {
            assign(i, used, views);
            used += views;
        } else {
            assign(i, NO_SHADOW, 0);
            left_out = true;
        }
    }
    (used, left_out)
}

/// The camera a frame's cascades are fitted to.
#[derive(Clone, Copy, Debug)]
pub struct ViewFrustum {
    /// The camera's world transform (it looks down its -Z).
    pub world_from_camera: Mat4,
    /// Its lens.
    pub camera: Camera,
    /// Width over height of the image.
    pub aspect: f32,
}

/// The bounding sphere (centre, radius) of a world box (lo, hi), or `None` when it is not finite.
fn sphere_of((lo, hi): (Vec3, Vec3)) -> Option<(Vec3, f32)> {
    let (centre, radius) = ((lo + hi) * 0.5, (hi - lo).length() * 0.5);
    (centre.is_finite() && radius.is_finite()).then_some((centre, radius.max(1e-4)))
}

/// A unit vector not parallel to `direction`, as a view's up.
fn up_for(direction: Vec3) -> Vec3 {
    if direction.y.abs() > 0.99 { Vec3::Z } else { Vec3::Y }
}

/// `r` rounded up to the next power of 2^(1/8): a cascade's radius holds still under small
/// changes of the view.
fn quantize_radius(r: f32) -> f32 {
    ((r.max(1e-6).log2() * 8.0).ceil() / 8.0).exp2()
}

/// The view depths of the `count` cascades' far ends over [`near`, `far`] (practical split
/// scheme, [`SPLIT_LAMBDA`]): the first `count` entries, the last of them `far` (as are the
/// entries past them).
pub fn cascade_splits(near: f32, far: f32, count: u32) -> [f32; ShadowSettings::MAX_CASCADES as usize] {
    let (n, f) = (near.max(1e-4), far.max(near.max(1e-4) * 1.0001));
    let count = count.clamp(1, ShadowSettings::MAX_CASCADES);
    let mut splits = [f; ShadowSettings::MAX_CASCADES as usize];
    for (i, split) in splits.iter_mut().enumerate().take(count as usize) {
        let t = (i + 1) as f32 / count as f32;
        let log = n * (f / n).powf(t);
        let uniform = n + (f - n) * t;
        *split = SPLIT_LAMBDA * log + (1.0 - SPLIT_LAMBDA) * uniform;
    }
    splits
}

/// The frame's shadow views for `casters`, seen from `view`, with maps `settings.size()` texels
/// wide: one a caster's view, at its `first_view`. `bounds` is the world box around everything
/// drawn (what may cast: the maps' depth ranges span it), `visible` the box around what is in
/// view (what receives: the cascades are fitted to it, so that a far-off entity does not coarsen
/// them). Written into `views` (cleared first, so that a frame reuses its allocation); empty when
/// nothing is drawn.
pub fn plan(
    casters: &[ShadowCaster],
    view: &ViewFrustum,
    bounds: Option<(Vec3, Vec3)>,
    visible: Option<(Vec3, Vec3)>,
    settings: &ShadowSettings,
    views: &mut Vec<ShadowView>,
) {
    views.clear();
    let Some(scene) = bounds.and_then(sphere_of) else { return };
    let receivers = visible.and_then(sphere_of).unwrap_or(scene);
    let size = settings.size() as f32;
    for caster in casters {
        debug_assert_eq!(caster.first_view as usize, views.len());
        match caster.kind {
            LightKind::Directional => cascades(caster, view, scene, receivers, size, views),
            LightKind::Spot { .. } => {
                let fov = (2.0 * caster.outer_angle).clamp(1f32.to_radians(), 170f32.to_radians());
                views.push(perspective(caster.position, caster.direction, fov, scene, size));
            }
            LightKind::Point => {
                let half = (1.0 + FACE_MARGIN_TEXELS * 2.0 / size).atan();
                for direction in [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z] {
                    views.push(perspective(caster.position, direction, 2.0 * half, scene, size));
                }
            }
        }
    }
}

/// A perspective map from `position` along `direction` with a square `fov`, its depth range
/// the part of the scene sphere in front of it.
fn perspective(position: Vec3, direction: Vec3, fov: f32, (centre, radius): (Vec3, f32), size: f32) -> ShadowView {
    let direction = direction.normalize_or(Vec3::NEG_Z);
    let distance = position.distance(centre);
    let far = (distance + radius).max(1e-3);
    // Not nearer than needed: a light inside the scene keeps its near plane at a hundredth of
    // the scene's radius (what lies nearer to it casts no shadow), so that the depth range holds
    // precision on every backend (OpenGL's depth conversion loses bits near 1).
    let near = (distance - radius).max(radius * 0.01).min(far * 0.5);
    let view = Mat4::look_to_rh(position, direction, up_for(direction));
    let proj = Mat4::perspective_rh(fov, 1.0, near, far);
    ShadowView {
        view_proj: proj * view,
        texel: 2.0 * (fov * 0.5).tan() / size,
        split: f32::MAX,
        perspective: 1,
        _pad0: 0,
    }
}

/// A directional light's cascades over the view depths the receivers span, each map's depth
/// over the whole scene.
fn cascades(
    caster: &ShadowCaster,
    view: &ViewFrustum,
    scene: (Vec3, f32),
    receivers: (Vec3, f32),
    size: f32,
    out: &mut Vec<ShadowView>,
) {
    let (scene_centre, scene_radius) = receivers;
    let eye = view.world_from_camera.w_axis.truncate();
    let forward = (-view.world_from_camera.z_axis.truncate()).normalize_or(Vec3::NEG_Z);
    let centre_depth = (scene_centre - eye).dot(forward);
    let far = (centre_depth + scene_radius).max(view.camera.near * 2.0);
    let far = view.camera.far.map_or(far, |f| far.min(f));
    let near = (centre_depth - scene_radius).max(view.camera.near).min(far * 0.5);
    let splits = cascade_splits(near, far, caster.views);
    let direction = caster.direction.normalize_or(Vec3::NEG_Y);
    let light_view = Mat4::look_to_rh(Vec3::ZERO, direction, up_for(direction));
    let ty = (view.camera.fov_y * 0.5).tan();
    let tx = ty * view.aspect;
    let k2 = tx * tx + ty * ty;
    let (rotation, _, _) = view.world_from_camera.to_scale_rotation_translation();
    let mut start = near;
    for &end in &splits[..caster.views.clamp(1, ShadowSettings::MAX_CASCADES) as usize] {
        // The slice's bounding sphere: its centre on the axis where the near and far corners
        // are equally far, or at the far face's centre when that is nearer.
        let z = ((start + end) * 0.5 * (1.0 + k2)).min(end);
        let radius = ((z - start).powi(2) + k2 * start * start).sqrt().max(((end - z).powi(2) + k2 * end * end).sqrt());
        let (mut centre, mut radius) = (eye + rotation * Vec3::new(0.0, 0.0, -z), radius);
        if radius > scene_radius {
            (centre, radius) = (scene_centre, scene_radius);
        }
        let radius = quantize_radius(radius);
        let texel = 2.0 * radius / size;
        // Snapped to whole texels in the light's frame: the map moves by texels, not fractions.
        let c = light_view.transform_point3(centre);
        let (x, y) = ((c.x / texel).floor() * texel, (c.y / texel).floor() * texel);
        // Depth: the whole scene along the light, so that every caster is in front of the map.
        let s = light_view.transform_point3(scene.0);
        let margin = scene.1 * 0.01 + texel;
        let (z_near, z_far) = (-(s.z + scene.1) - margin, -(s.z - scene.1) + margin);
        let proj = Mat4::orthographic_rh(x - radius, x + radius, y - radius, y + radius, z_near, z_far);
        out.push(ShadowView { view_proj: proj * light_view, texel, split: end, perspective: 0, _pad0: 0 });
        start = end;
    }
    // The last cascade ends nowhere: what lies past the scene's far side is shaded by it too.
    if let Some(last) = out.last_mut() {
        last.split = f32::MAX;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frustum(eye: Vec3) -> ViewFrustum {
        ViewFrustum {
            world_from_camera: Mat4::look_at_rh(eye, Vec3::ZERO, Vec3::Y).inverse(),
            camera: Camera::default(),
            aspect: 1.0,
        }
    }

    fn sun(views: u32) -> ShadowCaster {
        ShadowCaster {
            light: 0,
            kind: LightKind::Directional,
            position: Vec3::ZERO,
            direction: Vec3::new(-0.3, -1.0, -0.5).normalize(),
            outer_angle: 0.0,
            first_view: 0,
            views,
        }
    }

    #[test]
    fn splits_rise_to_the_far_end_between_logarithmic_and_uniform() {
        let splits = cascade_splits(1.0, 100.0, 4);
        assert!((splits[3] - 100.0).abs() < 1e-3);
        assert!(splits.windows(2).all(|w| w[0] < w[1]));
        // Between the logarithmic (3.16) and uniform (25.75) first split.
        assert!(splits[0] > 100f32.powf(0.25) && splits[0] < 25.75, "{splits:?}");
    }

    #[test]
    fn every_point_of_the_scene_lies_inside_each_cascade_depth_range() {
        let bounds = (Vec3::splat(-1.0), Vec3::splat(1.0));
        let mut views = Vec::new();
        plan(&[sun(3)], &frustum(Vec3::new(0.0, 0.5, 3.0)), Some(bounds), None, &ShadowSettings::default(), &mut views);
        assert_eq!(views.len(), 3);
        for view in &views {
            for corner in 0..8 {
                let p = Vec3::new(
                    if corner & 1 == 0 { -1.0 } else { 1.0 },
                    if corner & 2 == 0 { -1.0 } else { 1.0 },
                    if corner & 4 == 0 { -1.0 } else { 1.0 },
                );
                let z = view.view_proj.project_point3(p).z;
                assert!((0.0..=1.0).contains(&z), "{p} at depth {z}");
            }
        }
        // The first cascade is the finest.
        assert!(views[0].texel <= views[2].texel);
    }

    #[test]
    fn a_small_camera_move_keeps_the_cascades_texel_grid() {
        let bounds = Some((Vec3::splat(-1.0), Vec3::splat(1.0)));
        let settings = ShadowSettings::default();
        let (mut a, mut b) = (Vec::new(), Vec::new());
        plan(&[sun(3)], &frustum(Vec3::new(0.0, 0.5, 3.0)), bounds, bounds, &settings, &mut a);
        plan(&[sun(3)], &frustum(Vec3::new(0.01, 0.5, 3.0)), bounds, bounds, &settings, &mut b);
        for (a, b) in a.iter().zip(&b) {
            assert_eq!(a.texel, b.texel);
            // The same world point lands on the same texel fraction in both maps.
            let p = Vec3::new(0.3, -0.2, 0.1);
            let (pa, pb) = (a.view_proj.project_point3(p), b.view_proj.project_point3(p));
            let texels = (pa - pb).truncate() * 0.5 * settings.size() as f32;
            assert!((texels - texels.round()).abs().max_element() < 1e-2, "{texels}");
        }
    }

    #[test]
    fn views_are_assigned_in_order_until_the_budget_runs_out() {
        let settings = ShadowSettings { cascades: 4, ..Default::default() };
        let lights = [(LightKind::Directional, true), (LightKind::Point, false), (LightKind::Point, true)]
            .into_iter()
            .chain(std::iter::repeat_n((LightKind::Point, true), 3));
        let mut got = Vec::new();
        let (used, left_out) = assign_views(lights, &settings, |i, first, count| got.push((i, first, count)));
        assert_eq!(got[0], (0, 0, 4));
        assert_eq!(got[1], (1, NO_SHADOW, 0));
        assert_eq!(got[2], (2, 4, 6));
        assert_eq!(got[3], (3, 10, 6));
        assert_eq!(got[4], (4, 16, 6));
        assert_eq!(got[5], (5, NO_SHADOW, 0));
        assert_eq!((used, left_out), (22, true));
        let off = ShadowSettings { enabled: false, ..settings };
        let (used, _) = assign_views([(LightKind::Directional, true)].into_iter(), &off, |_, first, _| {
            assert_eq!(first, NO_SHADOW)
        });
        assert_eq!(used, 0);
    }
}
