//! The pixel probe: one pixel of the current view rendered again in every shading mode, so its
//! radiance can be read with the parts and factors it is made of and the material inputs there.
//!
//! Each mode renders the pixel's own sub-frustum (the projection cropped to the pixel) into 1x1
//! targets with the same MSAA samples, so a probe sees the same sample positions as the frame
//! and costs a few tiny frames, not full ones.

use glam::{Mat4, Vec4};

use super::targets::FrameTargets;
use super::{OFFSCREEN_FORMAT, Offscreen, Renderer, graph};
use crate::error::{EngineError, Result};
use crate::gpu::readback;
use crate::settings::ShadingMode;

/// One pixel's values in every shading mode (linear, as `game render --mode NAME` writes EXR).
#[derive(Clone, Debug, PartialEq)]
pub struct Probe {
    /// Column of the probed pixel, in pixels from the left.
    pub x: u32,
    /// Row of the probed pixel, in pixels from the top.
    pub y: u32,
    /// RGBA per mode, in [`ShadingMode::ALL`] order.
    pub values: Vec<(ShadingMode, [f32; 4])>,
    /// Each light's visibility past its shadow casters, in the order the lights were uploaded
    /// (the first is the `shadow` mode's value).
    pub light_visibility: Vec<f32>,
}

impl Probe {
    /// The pixel's value in `mode`.
    pub fn value(&self, mode: ShadingMode) -> [f32; 4] {
        self.values.iter().find(|(m, _)| *m == mode).map(|(_, v)| *v).unwrap_or_default()
    }
}

/// The pixel a probe renders, of a `width` x `height` view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PixelWindow {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

impl PixelWindow {
    /// Maps the pixel's square of clip space onto the whole of it: x' = (x - c w) / s, the
    /// same for y, with c the pixel's centre and s its half-size in NDC.
    pub fn crop(&self) -> Mat4 {
        let (w, h) = (self.width as f32, self.height as f32);
        let (cx, cy) = ((self.x as f32 + 0.5) / w * 2.0 - 1.0, 1.0 - (self.y as f32 + 0.5) / h * 2.0);
        let (sx, sy) = (1.0 / w, 1.0 / h);
        Mat4::from_cols(
            Vec4::new(1.0 / sx, 0.0, 0.0, 0.0),
            Vec4::new(0.0, 1.0 / sy, 0.0, 0.0),
            Vec4::Z,
            Vec4::new(-cx / sx, -cy / sy, 0.0, 1.0),
        )
    }
}

/// The 1x1 targets probes render into, kept between probes.
#[derive(Debug)]
pub(crate) struct ProbeTargets {
    targets: FrameTargets,
    output: Offscreen,
}

impl Renderer {
    /// Renders pixel (`x`, `y`) of the current view once per shading mode and reads its linear
    /// value back. Run the frame's systems first (as [`crate::systems::probe_pixel`] does); the
    /// settings and the frame's targets are as they were afterwards. A pixel right of the wipe's
    /// split is probed with the right side's settings.
    pub fn probe(&mut self, world: &hecs::World, x: u32, y: u32) -> Result<Probe> {
        let (width, height) = self.size();
        if x >= width || y >= height {
            return Err(EngineError::InvalidHandle(format!("pixel ({x}, {y}) outside the {width}x{height} view")));
        }
        let gpu = self.gpu.clone();
        let probe = match self.passes.probe.take() {
            Some(p) => p,
            None => {
                let targets = FrameTargets::new(&gpu, 1, 1, self.passes.targets.samples)?;
                let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
                    label: Some("probe::output"),
                    size: wgpu::Extent3d { width: 1, height: 1, depth_or_array_layers: 1 },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: OFFSCREEN_FORMAT,
                    usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                    view_formats: &[],
                });
                let view = texture.create_view(&Default::default());
                ProbeTargets { targets, output: Offscreen { texture, view } }
            }
        };
        let ProbeTargets { targets, output } = probe;
        let frame_targets = std::mem::replace(&mut self.passes.targets, targets);
        self.passes.tonemap.resize(&gpu.device, &self.passes.targets);
        self.passes.pixel_window = Some(PixelWindow { x, y, width, height });
        let (settings, stats) = (self.settings, self.stats);
        let mut values = Vec::with_capacity(ShadingMode::ALL.len());
        let mut visibility = Vec::new();
        // Every mode, then the shadow mode once more for each light after the first.
        let lights = self.scene.light_count;
        let runs = ShadingMode::ALL.into_iter().map(|m| (m, 0)).chain((1..lights).map(|i| (ShadingMode::Shadow, i)));
        let mut result = Ok(());
        for (mode, light) in runs {
            self.settings.mode = mode;
            if let Some(wipe) = self.settings.wipe.as_mut() {
                wipe.mode = mode;
            }
            self.passes.shadow_light = light as u32;
            let frame = graph::render_frame(
                world,
                self,
                graph::FrameOutput { view: &output.view, format: OFFSCREEN_FORMAT, ui: None },
            )
            .and_then(|()| readback::read_texture(&gpu, &self.passes.targets.hdr, 8));
            match frame {
                Ok(bytes) => {
                    let texel: Vec<f32> = bytes
                        .chunks_exact(2)
                        .take(4)
                        .map(|h| half::f16::from_le_bytes([h[0], h[1]]).to_f32())
                        .collect();
                    let texel = [texel[0], texel[1], texel[2], texel[3]];
                    if mode == ShadingMode::Shadow {
                        visibility.push(texel[0]);
                    }
                    if light == 0 {
                        values.push((mode, texel));
                    }
                }
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
        }
        self.passes.shadow_light = 0;
        (self.settings, self.stats) = (settings, stats);
        self.passes.pixel_window = None;
        let targets = std::mem::replace(&mut self.passes.targets, frame_targets);
        self.passes.tonemap.resize(&gpu.device, &self.passes.targets);
        self.passes.probe = Some(ProbeTargets { targets, output });
        result.map(|()| Probe { x, y, values, light_visibility: visibility })
    }
}
