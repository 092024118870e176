//! The frame, top to bottom. Every pass the engine runs is called from [`render_frame`], in order.

use glam::{Mat4, Vec3};

use super::Renderer;
use super::frame::{FramePasses, PassContext, frame_bind_group};
use super::passes::UiFrame;
use super::passes::pbr::{Draws, FrameVariant};
use super::passes::tonemap::{BackgroundKind, ToneLook};
use super::shadows::{self, ViewFrustum};
use super::uniforms::{FrameUniforms, ShadingSwitches};
use crate::error::Result;
use crate::settings::{Display, RenderSettings, ShadingMode, Wipe};

/// Where a frame goes: a swapchain texture or the offscreen target, and its format.
pub struct FrameOutput<'a> {
    /// The texture the tonemapped image (and the UI) is drawn into.
    pub view: &'a wgpu::TextureView,
    /// Format of `view` (the tonemap and UI pipelines are built per format).
    pub format: wgpu::TextureFormat,
    /// egui's output, drawn last (viewer only).
    pub ui: Option<UiFrame<'a>>,
}

/// Records and submits one frame of `world` (after the systems of [`crate::systems::run_frame`]
/// have propagated transforms and uploaded instances and lights).
pub fn render_frame(world: &hecs::World, r: &mut Renderer, output: FrameOutput<'_>) -> Result<()> {
    let gpu = r.gpu.clone();
    let (device, queue) = (&gpu.device, &gpu.queue);
    let Renderer { settings, scene, passes, stats, .. } = r;
    let frame = gpu.scoped("rendering a frame", || {
        let (eye, view_proj, frustum) = upload_camera(world, settings, passes, queue);
        let casting = !scene.shadow_casters.is_empty();
        scene.instances.prepare_draws(device, queue, view_proj, eye, casting);
        // The shadow views: each casting light's maps, fitted to the view and what is drawn.
        let (bounds, visible) = (scene.instances.bounds, scene.instances.visible_bounds);
        let mut views = std::mem::take(&mut passes.shadow_views);
        shadows::plan(&scene.shadow_casters, &frustum, bounds, visible, &settings.shadows, &mut views);
        let shadow_draws = &scene.instances.shadow_draws;
        if passes.shadow.prepare(device, queue, &settings.shadows, (&scene.shadow_casters, &views), shadow_draws) {
            passes.frame_bind_group = frame_bind_group(device, scene, &passes.frame_uniforms, &passes.shadow);
        }
        let mut encoder =
            device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame::encoder") });
        // 0. Deform: skinned and morphed meshes posed into their drawn copies (pages whose poses
        //    changed; nothing in a scene without them).
        encoder.push_debug_group("deform");
        scene.deformer.record(device, &mut encoder);
        encoder.pop_debug_group();
        // 0b. Instances: the visible instances' matrices gathered in draw order (on frames whose
        //    draws changed), the PBR pass's per-instance vertex buffer.
        encoder.push_debug_group("instances");
        scene.instances.record_gather(&mut encoder, passes.timer.as_ref().map(|t| t.compute_writes(0)));
        encoder.pop_debug_group();
        // The per-pixel variants where the settings vary within the frame (a wipe) or from one
        // frame to the next by design (the probe renders its pixel in every mode: as constants,
        // that would build some 25 variants on its first use).
        let per_pixel = settings.wipe.is_some() || passes.pixel_window.is_some();
        let casts = (!views.is_empty()).then_some(scene.shadow_casters.as_slice());
        let variant = FrameVariant::new(settings, scene.environment_maps.lights, scene.light_set, casts, per_pixel);
        passes.pbr.prepare(device, &scene.layouts, scene.instances.draws.iter().map(|d| d.key), variant);
        let look = ToneLook {
            tonemap: settings.tonemap,
            exposure_ev: settings.exposure_ev,
            display: settings.mode.display(),
            wipe: settings
                .wipe
                .map(|w| (w.tonemap, w.mode.display(), wipe_split(settings, passes.targets.width as f32))),
        };
        let background = (!per_pixel).then(|| {
            BackgroundKind::of(&scene.environment_uniforms(settings), settings.mode.display() != Display::Radiance)
        });
        passes.tonemap.prepare(device, queue, output.format, look, background);
        // Transmissive draws see the opaque scene through a copy of it, made and mip-mapped
        // between the opaque draws and them (a frame without them has neither the copy nor a
        // second scene pass).
        // The copy holds the opaque scene's light whatever the mode shows (the transmitted
        // light is a part of the full image, and of its sums): in another mode the opaque draws
        // are drawn first in the full mode for it, then again in the mode.
        let transmits = scene.instances.transmits;
        let full = ShadingMode::Full.shader_id() as u8;
        let copy_variant = (transmits && variant.shading[1] != full).then(|| {
            let [visibility, _, diffuse, multiscatter] = variant.shading;
            FrameVariant { shading: [visibility, full, diffuse, multiscatter], ..variant }
        });
        if transmits {
            let size = (passes.targets.width, passes.targets.height);
            passes.transmission.prepare(device, &scene.layouts, size);
            let opaque = &scene.instances.draws[..scene.instances.opaque_draws];
            passes.shadow.prepare_camera(device, queue, view_proj, opaque);
            let sky = BackgroundKind::of(&scene.environment_uniforms(settings), false);
            passes.tonemap.prepare_scene_copy(device, sky);
            if let Some(copy) = copy_variant {
                passes.pbr.prepare(device, &scene.layouts, opaque.iter().map(|d| d.key), copy);
            }
        }

        // 1. Shadows: every caster's depth from each shadow view, one layer of the shadow maps
        //    a view (on frames whose views or casters changed).
        encoder.push_debug_group("shadow");
        passes.shadow.record(scene, &mut encoder, &views);
        encoder.pop_debug_group();
        let ctx = PassContext { targets: &passes.targets, frame: &passes.frame_bind_group, scene };
        let timestamps = |pass: u32| passes.timer.as_ref().map(|t| t.writes(pass));
        // 2. Scene: lit opaque geometry into linear HDR with depth (over transparent black),
        //    blended geometry over it; the visible instances nearest first, one draw a batch.
        //    With transmissive geometry: the opaque first; then (2b) the copy of it over the
        //    background with its mips, its depth and the volumes' far sides; then the
        //    transmissive and blended geometry, far first.
        encoder.push_debug_group("pbr");
        if transmits {
            passes.pbr.record(&ctx, &mut encoder, (copy_variant.unwrap_or(variant), Draws::Opaque), timestamps(1));
            encoder.push_debug_group("scene copy");
            passes.transmission.record(&ctx, &mut encoder, (&passes.tonemap, &passes.shadow));
            encoder.pop_debug_group();
            if copy_variant.is_some() {
                passes.pbr.record(&ctx, &mut encoder, (variant, Draws::Opaque), None);
            }
            let late = Draws::Late(passes.transmission.bind_group());
            passes.pbr.record(&ctx, &mut encoder, (variant, late), None);
        } else {
            passes.pbr.record(&ctx, &mut encoder, (variant, Draws::All), timestamps(1));
        }
        encoder.pop_debug_group();
        // 3. Tonemap: the MSAA resolve, the background (sky, colour or transparent) under what
        //    the scene left uncovered, exposure, tone curve and sRGB encoding into the output;
        //    the resolved linear HDR beside it.
        encoder.push_debug_group("tonemap");
        passes.tonemap.record(&ctx, &mut encoder, (output.view, output.format), timestamps(2));
        if let Some(timer) = passes.timer.as_mut() {
            timer.resolve(&mut encoder);
        }
        encoder.pop_debug_group();
        // 4. UI: egui on top of the image (viewer only).
        if let Some(ui) = &output.ui {
            encoder.push_debug_group("ui");
            passes.ui_pass(device, output.format).record(device, queue, &mut encoder, output.view, ui);
            encoder.pop_debug_group();
        }
        queue.submit([encoder.finish()]);
        passes.shadow_views = views;
        stats.frames += 1;
        stats.scene_copies += transmits as u64;
        stats.draws = scene.instances.draws.len() as u32;
        stats.drawn = scene.instances.drawn;
        stats.culled = scene.instances.culled;
    });
    if frame.is_err() {
        // The frame's commands may not have run, the instance gather among them: build the
        // draws (and gather them) again next frame rather than trust the drawn buffer.
        r.scene.instances.invalidate();
        r.passes.shadow.invalidate();
        r.scene.deformer.invalidate();
    }
    frame
}

/// 1 when a side showing `mode` has no sky behind it (its values are not radiance), else 0.
fn no_sky(mode: ShadingMode) -> u32 {
    (mode.display() != Display::Radiance) as u32
}

/// The wipe's split in pixels from the left of an image `width` wide; past the width when
/// there is no wipe.
pub(crate) fn wipe_split(settings: &RenderSettings, width: f32) -> f32 {
    match settings.wipe {
        Some(w) if w.split.is_finite() => w.split.clamp(0.0, 1.0) * width,
        Some(_) => 0.5 * width,
        None => f32::MAX,
    }
}

/// Writes the frame uniforms for the first entity with a [`Camera`] (or a default orbit camera)
/// and returns the eye position, the view-projection matrix and the whole view's frustum (the
/// view's, not a probe's pixel of it: what the shadow cascades are fitted to).
fn upload_camera(
    world: &hecs::World,
    settings: &RenderSettings,
    passes: &mut FramePasses,
    queue: &wgpu::Queue,
) -> (Vec3, Mat4, ViewFrustum) {
    let (camera, world_from_camera) = crate::camera::active_camera(world);
    let (w, h) = (passes.targets.width as f32, passes.targets.height as f32);
    let view = world_from_camera.inverse();
    // A probe draws one pixel of the view: the view's projection, cropped to that pixel.
    let aspect = match passes.pixel_window {
        Some(p) => p.width as f32 / p.height as f32,
        None => w / h,
    };
    let (proj, split) = match passes.pixel_window {
        Some(p) => {
            let proj = p.crop() * camera.projection(aspect);
            let right = p.x as f32 + 0.5 >= wipe_split(settings, p.width as f32);
            (proj, if right { 0.0 } else { f32::MAX })
        }
        None => (camera.projection(aspect), wipe_split(settings, w)),
    };
    let view_proj = proj * view;
    let eye = world_from_camera.w_axis.truncate();
    let s = settings;
    let b = s.wipe.unwrap_or(Wipe::like(s));
    let uniforms = FrameUniforms {
        view,
        proj,
        view_proj,
        inv_view_proj: view_proj.inverse(),
        camera_position: eye,
        _pad0: 0.0,
        viewport_size: [w, h],
        inverse_viewport_size: [1.0 / w, 1.0 / h],
        shading: ShadingSwitches {
            visibility: s.visibility.shader_id(),
            mode: s.mode.shader_id(),
            diffuse: s.diffuse.shader_id(),
            multiscatter: s.environment.multiscatter as u32,
        },
        shading_b: ShadingSwitches {
            visibility: b.visibility.shader_id(),
            mode: b.mode.shader_id(),
            diffuse: b.diffuse.shader_id(),
            multiscatter: b.multiscatter as u32,
        },
        wipe_split: split,
        left_is_data: no_sky(s.mode),
        right_is_data: no_sky(b.mode),
        shadow_light: passes.shadow_light,
    };
    passes.frame_uniforms.update(queue, uniforms);
    (eye, view_proj, ViewFrustum { world_from_camera, camera, aspect })
}
