//! Device loss: a new device, and the renderer restored onto it from its CPU copies
//! ([`Renderer::recover`]). The world needs no change: handles keep their meaning.

use crate::error::Result;
use crate::gpu::Gpu;
use crate::render::Renderer;
use crate::surface::WindowSurface;

/// After [`crate::EngineError::DeviceLost`] in a window: the old surface is let go (a window
/// holds one swapchain at a time), a new device is made for `window` with its surface at
/// `width` x `height`, and `renderer` is restored onto that device. Returns the new device and
/// surface; on an error nothing is restored and the call can be made again.
pub fn recover_window<W, D>(
    window: W,
    display: D,
    surface: WindowSurface,
    renderer: &mut Renderer,
    width: u32,
    height: u32,
) -> Result<(Gpu, WindowSurface)>
where
    W: wgpu::DisplayAndWindowHandle + Clone + 'static,
    D: wgpu::wgt::WgpuHasDisplayHandle + Clone,
{
    drop(surface);
    let (gpu, raw) = Gpu::for_window(window.clone(), display)?;
    let surface = WindowSurface::new(&gpu, raw, window, width, height)?;
    renderer.recover(&gpu)?;
    log::info!("renderer restored on a new device: {}", gpu.describe());
    Ok((gpu, surface))
}

/// After [`crate::EngineError::DeviceLost`] without a window: a new headless device, with
/// `renderer` restored onto it.
pub fn recover_headless(renderer: &mut Renderer) -> Result<Gpu> {
    let gpu = Gpu::headless()?;
    renderer.recover(&gpu)?;
    log::info!("renderer restored on a new device: {}", gpu.describe());
    Ok(gpu)
}
