//! The frame, top to bottom. Every pass the engine runs is called from [`render_frame`], in order.

use glam::{Mat4, Vec3};

use super::Renderer;
use super::passes::UiFrame;
use super::passes::pbr::FrameVariant;
use super::passes::tonemap::BackgroundKind;
use super::uniforms::FrameUniforms;
use crate::error::Result;
use crate::settings::{Display, RenderSettings, ShadingMode, Wipe};

/// Where a frame goes: a swapchain texture or the offscreen target, and its format.
pub struct FrameOutput<'a> {
    pub view: &'a wgpu::TextureView,
    pub format: wgpu::TextureFormat,
    /// egui's output, drawn last (viewer only).
    pub ui: Option<UiFrame<'a>>,
}

/// Records and submits one frame of `world` (after the systems in [`crate::systems::run_frame`]
/// have propagated transforms and uploaded materials and lights).
pub fn render_frame(world: &hecs::World, r: &mut Renderer, output: FrameOutput<'_>) -> Result<()> {
    let gpu = r.gpu.clone();
    let (device, queue) = (&gpu.device, &gpu.queue);
    let frame = gpu.scoped("rendering a frame", || {
        let (eye, view_proj) = upload_camera(world, r);
        r.instances.prepare_draws(device, queue, view_proj, eye);
        let mut encoder =
            device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame::encoder") });
        // 0. Instances: the visible instances' matrices gathered in draw order (on frames whose
        //    draws changed), the PBR pass's per-instance vertex buffer.
        encoder.push_debug_group("instances");
        r.instances.record_gather(&mut encoder, r.timer.as_ref().map(|t| t.compute_writes(0)));
        encoder.pop_debug_group();
        let draws = &r.instances.draws;
        // The per-pixel variants where the settings vary within the frame (a wipe) or from one
        // frame to the next by design (the probe renders its pixel in every mode: as constants,
        // that would build some 25 variants on its first use).
        let per_pixel = r.settings.wipe.is_some() || r.pixel_window.is_some();
        let variant = FrameVariant::new(&r.settings, r.environment_maps.lights, r.light_set, per_pixel);
        r.pbr.prepare(device, draws.iter().map(|d| d.key), variant);
        let wipe =
            r.settings.wipe.map(|w| (w.tonemap, w.mode.display(), wipe_split(&r.settings, r.targets.width as f32)));
        r.tonemap.prepare(
            device,
            queue,
            output.format,
            r.settings.tonemap,
            r.settings.exposure_ev,
            r.settings.mode.display(),
            wipe,
            (!per_pixel).then(|| {
                BackgroundKind::of(r.environment_uniforms().mode, r.settings.mode.display() != Display::Radiance)
            }),
        );

        let timestamps = |pass: u32| r.timer.as_ref().map(|t| t.writes(pass));
        // 1. Scene: lit opaque geometry into linear HDR with depth (over transparent black),
        //    blended geometry over it; the visible instances nearest first, one draw a batch.
        encoder.push_debug_group("pbr");
        r.pbr.record(
            &mut encoder,
            &r.targets,
            &r.frame_bind_group,
            &r.environment_bind_group,
            r.instances.drawn_buffer(),
            draws,
            &r.meshes,
            &r.materials,
            variant,
            timestamps(1),
        );
        encoder.pop_debug_group();
        // 2. Tonemap: the MSAA resolve, the background (sky, colour or transparent) under what
        //    the scene left uncovered, exposure, tone curve and sRGB encoding into the output;
        //    the resolved linear HDR beside it.
        encoder.push_debug_group("tonemap");
        r.tonemap.record(
            &mut encoder,
            output.view,
            output.format,
            &r.targets,
            &r.frame_bind_group,
            &r.environment_bind_group,
            timestamps(2),
        );
        if let Some(timer) = r.timer.as_mut() {
            timer.resolve(&mut encoder);
        }
        encoder.pop_debug_group();
        // 3. UI: egui on top of the image (viewer only).
        if let Some(ui) = &output.ui {
            encoder.push_debug_group("ui");
            r.ui_pass(output.format).record(device, queue, &mut encoder, output.view, ui);
            encoder.pop_debug_group();
        }
        queue.submit([encoder.finish()]);
        r.stats.frames += 1;
        r.stats.draws = r.instances.draws.len() as u32;
        r.stats.drawn = r.instances.drawn;
        r.stats.culled = r.instances.culled;
    });
    if frame.is_err() {
        // The frame's commands may not have run, the instance gather among them: build the
        // draws (and gather them) again next frame rather than trust the drawn buffer.
        r.instances.invalidate();
    }
    frame
}

/// 1 when a side showing `mode` has no sky behind it (its values are not radiance), else 0.
fn no_sky(mode: ShadingMode) -> f32 {
    if mode.display() == Display::Radiance { 0.0 } else { 1.0 }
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
/// and returns the eye position and the view-projection matrix.
fn upload_camera(world: &hecs::World, r: &mut Renderer) -> (Vec3, Mat4) {
    let (camera, world_from_camera) = crate::camera::active_camera(world);
    let (w, h) = (r.targets.width as f32, r.targets.height as f32);
    let view = world_from_camera.inverse();
    // A probe draws one pixel of the view: the view's projection, cropped to that pixel.
    let (proj, split) = match r.pixel_window {
        Some(p) => {
            let proj = p.crop() * camera.projection(p.width as f32 / p.height as f32);
            let right = p.x as f32 + 0.5 >= wipe_split(&r.settings, p.width as f32);
            (proj, if right { 0.0 } else { f32::MAX })
        }
        None => (camera.projection(w / h), wipe_split(&r.settings, w)),
    };
    let view_proj = proj * view;
    let eye = world_from_camera.w_axis.truncate();
    let s = &r.settings;
    let b = s.wipe.unwrap_or(Wipe::like(s));
    let uniforms = FrameUniforms {
        view: view.to_cols_array_2d(),
        proj: proj.to_cols_array_2d(),
        view_proj: view_proj.to_cols_array_2d(),
        inv_view_proj: view_proj.inverse().to_cols_array_2d(),
        camera_position: eye.extend(1.0).to_array(),
        viewport: [w, h, 1.0 / w, 1.0 / h],
        shading: [
            s.visibility.shader_id(),
            s.mode.shader_id(),
            s.diffuse.shader_id(),
            s.environment.multiscatter as u32,
        ],
        shading_b: [b.visibility.shader_id(), b.mode.shader_id(), b.diffuse.shader_id(), b.multiscatter as u32],
        wipe: [split, no_sky(s.mode), no_sky(b.mode), 0.0],
    };
    r.frame_uniforms.update(&r.gpu.queue, uniforms);
    (eye, view_proj)
}
