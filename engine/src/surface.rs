//! A window's swapchain: configured at the window's size, reconfigured on resize, skipped while
//! the window is minimised (0x0), and rebuilt when the surface is lost or outdated.

use crate::error::{EngineError, Result};
use crate::gpu::Gpu;

pub struct WindowSurface {
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    /// False while the window has a zero-sized client area.
    visible: bool,
}

impl std::fmt::Debug for WindowSurface {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WindowSurface").field("format", &self.config.format).field("size", &self.size()).finish()
    }
}

impl WindowSurface {
    /// Configures `surface` for `gpu` at `width` x `height`.
    ///
    /// An 8-bit format without hardware sRGB encoding is preferred, as egui blends in gamma space
    /// and asks for one; the tonemap pass then applies the sRGB transfer function itself, so the
    /// scene is encoded exactly as on an `*Srgb` target.
    pub fn new(gpu: &Gpu, surface: wgpu::Surface<'static>, width: u32, height: u32) -> Result<Self> {
        let caps = surface.get_capabilities(&gpu.adapter);
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| matches!(f, wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Rgba8Unorm))
            .or_else(|| caps.formats.first().copied())
            .ok_or_else(|| EngineError::Surface("the adapter cannot present to this window".into()))?;
        // Backends never list the automatic modes; wgpu resolves AutoVsync to FifoRelaxed or Fifo.
        let present_mode = wgpu::PresentMode::AutoVsync;
        let alpha_mode = caps.alpha_modes.first().copied().unwrap_or(wgpu::CompositeAlphaMode::Auto);
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            width: width.max(1),
            height: height.max(1),
            present_mode,
            desired_maximum_frame_latency: 2,
            alpha_mode,
            view_formats: vec![],
            color_space: Default::default(),
        };
        let mut this = Self { surface, config, visible: false };
        this.resize(gpu, width, height)?;
        Ok(this)
    }

    pub fn format(&self) -> wgpu::TextureFormat {
        self.config.format
    }

    pub fn size(&self) -> (u32, u32) {
        (self.config.width, self.config.height)
    }

    /// Whether frames can be drawn (the window is not minimised).
    pub fn is_visible(&self) -> bool {
        self.visible
    }

    /// Reconfigures for a new window size; a zero size only marks the surface hidden.
    pub fn resize(&mut self, gpu: &Gpu, width: u32, height: u32) -> Result<()> {
        if width == 0 || height == 0 {
            self.visible = false;
            return Ok(());
        }
        let max = gpu.max_texture_size();
        self.config.width = width.min(max);
        self.config.height = height.min(max);
        gpu.scoped("configuring the window surface", || self.surface.configure(&gpu.device, &self.config))?;
        self.visible = true;
        Ok(())
    }

    /// The next swapchain texture, or `None` when this frame should be skipped (minimised,
    /// occluded, timed out, or the surface had to be reconfigured).
    pub fn acquire(&mut self, gpu: &Gpu) -> Result<Option<wgpu::SurfaceTexture>> {
        if !self.visible {
            return Ok(None);
        }
        match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(frame) => Ok(Some(frame)),
            wgpu::CurrentSurfaceTexture::Suboptimal(frame) => {
                drop(frame);
                let (w, h) = self.size();
                self.resize(gpu, w, h)?;
                Ok(None)
            }
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                let (w, h) = self.size();
                self.resize(gpu, w, h)?;
                Ok(None)
            }
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => Ok(None),
            other => Err(EngineError::Surface(format!("could not acquire a frame: {other:?}"))),
        }
    }
}
