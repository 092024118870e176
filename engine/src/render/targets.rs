//! The frame's intermediate render targets: the scene's HDR colour (multisampled when MSAA is on)
//! and depth, which the scene pass draws, and the resolved single-sample HDR texture, which the
//! tonemap pass writes beside its output (the resolve is fused into it) and EXR output copies.

use crate::error::{EngineError, Result};

/// Linear HDR colour format of the scene passes.
pub const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// Depth format of the PBR pass.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Preferred MSAA sample count.
pub const MSAA_SAMPLES: u32 = 4;
/// Most bytes the frame targets may take: 4 GiB, enough for 8192x8192 at MSAA 4x (3.5 GiB). A
/// window at the device's largest size (16384x16384: 14 GiB of targets) is refused with an error
/// rather than left to exhaust memory, which software drivers take from the system.
pub const TARGET_BUDGET_BYTES: u64 = 4 << 30;

/// Bytes of the frame targets at `width` x `height` with `samples` MSAA samples: the scene's
/// colour and depth (`samples` each a pixel) and the resolved HDR colour.
pub fn target_bytes(width: u32, height: u32, samples: u32) -> u64 {
    let pixels = width as u64 * height as u64;
    let hdr = HDR_FORMAT.block_copy_size(None).unwrap_or(8) as u64;
    let depth = DEPTH_FORMAT.block_copy_size(Some(wgpu::TextureAspect::DepthOnly)).unwrap_or(4) as u64;
    pixels * (hdr + (hdr + depth) * samples as u64)
}

/// The intermediate targets for one size and MSAA sample count (made anew when either changes).
#[derive(Debug)]
pub struct FrameTargets {
    /// Width of every target, in pixels.
    pub width: u32,
    /// Height of every target, in pixels.
    pub height: u32,
    /// MSAA samples per pixel of the scene colour and depth (1: MSAA off).
    pub samples: u32,
    /// The scene pass's HDR colour (premultiplied radiance and coverage over transparent black),
    /// `samples` a pixel; read, unresolved, by the tonemap pass (or resolved into `resolved` by
    /// the scene pass where the backend needs that).
    pub scene: wgpu::TextureView,
    /// The scene colour resolved by the scene pass itself, where the tonemap pass cannot read
    /// the multisampled texture ([`resolve_in_tonemap`] is false); `None` with MSAA off or where
    /// the tonemap pass resolves.
    pub resolved: Option<wgpu::TextureView>,
    /// The resolved linear HDR over the background, written by the tonemap pass.
    pub hdr: wgpu::Texture,
    /// View of [`hdr`](Self::hdr), the tonemap pass's second colour attachment.
    pub hdr_view: wgpu::TextureView,
    /// The PBR pass's depth buffer ([`DEPTH_FORMAT`], `samples` a pixel).
    pub depth: wgpu::TextureView,
}

/// The MSAA sample count the adapter supports for the HDR and depth formats (4, else 1).
pub fn supported_samples(adapter: &wgpu::Adapter) -> u32 {
    let ok = |f| adapter.get_texture_format_features(f).flags.sample_count_supported(MSAA_SAMPLES);
    if ok(HDR_FORMAT) && ok(DEPTH_FORMAT) { MSAA_SAMPLES } else { 1 }
}

/// Whether the tonemap pass reads the multisampled scene and resolves it itself (one pass instead
/// of a resolve and a pass). On wgpu's GL backend a multisampled colour texture that may also be
/// sampled (a GL multisample texture, not a renderbuffer) is drawn into as if empty: geometry
/// never reaches it (llvmpipe through EGL, wgpu 30; the sky, composited later, still shows). So
/// there the multisampled colour stays a render attachment only and the scene pass resolves it
/// into a single-sample texture that the tonemap pass reads.
pub fn resolve_in_tonemap(adapter: &wgpu::Adapter) -> bool {
    adapter.get_info().backend != wgpu::Backend::Gl
}

/// Checks a render size against the device's limits.
pub fn validate_size(device: &wgpu::Device, width: u32, height: u32) -> Result<()> {
    let max = device.limits().max_texture_dimension_2d;
    if width == 0 || height == 0 || width > max || height > max {
        return Err(EngineError::InvalidSize { width, height, max });
    }
    Ok(())
}

impl FrameTargets {
    /// Creates the targets for `width` x `height` pixels at `samples` MSAA samples; an error for a
    /// size the device cannot hold or targets over [`TARGET_BUDGET_BYTES`].
    pub fn new(gpu: &crate::gpu::Gpu, width: u32, height: u32, samples: u32) -> Result<Self> {
        let device = &gpu.device;
        validate_size(device, width, height)?;
        let bytes = target_bytes(width, height, samples);
        if bytes > TARGET_BUDGET_BYTES {
            return Err(EngineError::TargetsTooLarge { width, height, samples, bytes, budget: TARGET_BUDGET_BYTES });
        }
        let size = wgpu::Extent3d { width, height, depth_or_array_layers: 1 };
        let texture = |label, format, sample_count, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let hdr = texture(
            "targets::hdr",
            HDR_FORMAT,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        );
        // Where the tonemap pass cannot read the multisampled scene, the scene pass resolves it
        // into a single-sample texture, and the multisampled one is only ever drawn into.
        let fused = samples == 1 || resolve_in_tonemap(&gpu.adapter);
        let scene_usage = if fused {
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING
        } else {
            wgpu::TextureUsages::RENDER_ATTACHMENT
        };
        let scene = texture("targets::scene", HDR_FORMAT, samples, scene_usage).create_view(&Default::default());
        let resolved = (!fused).then(|| {
            let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
            texture("targets::scene_resolved", HDR_FORMAT, 1, usage).create_view(&Default::default())
        });
        let depth = texture("targets::depth", DEPTH_FORMAT, samples, wgpu::TextureUsages::RENDER_ATTACHMENT)
            .create_view(&Default::default());
        let hdr_view = hdr.create_view(&Default::default());
        Ok(Self { width, height, samples, scene, resolved, hdr, hdr_view, depth })
    }

    /// What the tonemap pass reads, and whether it is multisampled.
    pub fn tonemap_input(&self) -> (&wgpu::TextureView, bool) {
        match &self.resolved {
            Some(resolved) => (resolved, false),
            None => (&self.scene, self.samples > 1),
        }
    }
}
