//! A window's swapchain: configured at the window's size, reconfigured on resize (or when a
//! frame finds the window's size changed), skipped while the window is minimised (0x0),
//! reconfigured when outdated and made anew from the window when lost.

use crate::error::{EngineError, Result};
use crate::gpu::Gpu;

/// Makes a new surface for the same window (after [`wgpu::CurrentSurfaceTexture::Lost`]).
type MakeSurface = Box<dyn Fn(&wgpu::Instance) -> std::result::Result<wgpu::Surface<'static>, String>>;

/// A window's surface and its configuration: hands out the swapchain textures frames are drawn
/// into ([`WindowSurface::acquire`]), reconfiguring or remaking itself as the module describes.
pub struct WindowSurface {
    surface: wgpu::Surface<'static>,
    make_surface: MakeSurface,
    config: wgpu::SurfaceConfiguration,
    /// False while the window has a zero-sized client area.
    visible: bool,
    /// Surfaces made anew after being lost, since creation.
    recreated: u32,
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
    ///
    /// `window` is the window `surface` was made for (what [`Gpu::for_window`] was given), kept
    /// to make a new surface if this one is lost.
    pub fn new<W>(gpu: &Gpu, surface: wgpu::Surface<'static>, window: W, width: u32, height: u32) -> Result<Self>
    where
        W: wgpu::DisplayAndWindowHandle + Clone + 'static,
    {
        let make_surface: MakeSurface =
            Box::new(move |instance| instance.create_surface(window.clone()).map_err(|e| e.to_string()));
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
        let mut this = Self { surface, make_surface, config, visible: false, recreated: 0 };
        this.resize(gpu, width, height)?;
        Ok(this)
    }

    /// The swapchain's texture format.
    pub fn format(&self) -> wgpu::TextureFormat {
        self.config.format
    }

    /// The configured size in pixels (unchanged while the window is minimised).
    pub fn size(&self) -> (u32, u32) {
        (self.config.width, self.config.height)
    }

    /// Presents without waiting for the display's refresh when `on` is false (`AutoNoVsync`: mailbox or
    /// immediate where the surface has them, else FIFO), or with vsync (the default).
    pub fn set_vsync(&mut self, gpu: &Gpu, on: bool) -> Result<()> {
        self.config.present_mode = if on { wgpu::PresentMode::AutoVsync } else { wgpu::PresentMode::AutoNoVsync };
        if self.visible {
            gpu.scoped("configuring the window surface", || self.surface.configure(&gpu.device, &self.config))?;
        }
        Ok(())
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

    /// Times the surface was lost and made anew.
    pub fn recreated(&self) -> u32 {
        self.recreated
    }

    /// The next swapchain texture for a window now `width` x `height` (its current inner size;
    /// a change since the last configuration reconfigures first, so a missed resize event costs
    /// nothing), or `None` when this frame should be skipped: minimised, occluded, timed out, or
    /// the surface was outdated or lost and has been reconfigured or made anew.
    pub fn acquire(&mut self, gpu: &Gpu, width: u32, height: u32) -> Result<Option<wgpu::SurfaceTexture>> {
        let max = gpu.max_texture_size();
        if width == 0 || height == 0 || (width.min(max), height.min(max)) != self.size() || !self.visible {
            self.resize(gpu, width, height)?;
        }
        if !self.visible {
            return Ok(None);
        }
        let status = self.surface.get_current_texture();
        self.handle(gpu, status)
    }

    /// What [`Self::acquire`] does with the status of `get_current_texture` (public so that the
    /// fault paths, which drivers rarely take on demand, can be tested).
    pub fn handle(&mut self, gpu: &Gpu, status: wgpu::CurrentSurfaceTexture) -> Result<Option<wgpu::SurfaceTexture>> {
        let (w, h) = self.size();
        match status {
            wgpu::CurrentSurfaceTexture::Success(frame) => Ok(Some(frame)),
            wgpu::CurrentSurfaceTexture::Suboptimal(frame) => {
                drop(frame);
                self.resize(gpu, w, h)?;
                Ok(None)
            }
            wgpu::CurrentSurfaceTexture::Outdated => {
                self.resize(gpu, w, h)?;
                Ok(None)
            }
            wgpu::CurrentSurfaceTexture::Lost => {
                log::warn!("the window surface was lost; making a new one");
                self.surface = (self.make_surface)(&gpu.instance).map_err(EngineError::Surface)?;
                self.recreated += 1;
                self.resize(gpu, w, h)?;
                Ok(None)
            }
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => Ok(None),
            wgpu::CurrentSurfaceTexture::Validation => {
                // The handler has the message (a lost device's frames fail this way too).
                gpu.take_uncaptured("acquiring a frame")?;
                Err(match gpu.error("acquiring a frame", String::new()) {
                    lost @ EngineError::DeviceLost(_) => lost,
                    _ => EngineError::Surface("could not acquire a frame: validation error".into()),
                })
            }
        }
    }
}
