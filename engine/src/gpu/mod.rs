//! Device bring-up: instance, adapter and device, headless or for a window, with wgpu errors turned
//! into [`EngineError`]s instead of panics.
//!
//! The backend comes from `WGPU_BACKEND` (`vulkan`, `gl`, ...) when set; otherwise Vulkan is
//! preferred and OpenGL (EGL) is the fallback. On machines without a GPU these are Mesa's lavapipe
//! and llvmpipe.
//!
//! Below the renderer and the environment bake alike, with what both need of the device: the
//! shader sources ([`shaders`], every path into `shaders/`) and texture readback ([`readback`]).

pub mod layout;
pub mod readback;
pub mod shaders;

use std::sync::{Arc, Mutex};

use crate::error::{EngineError, Result};

/// Errors wgpu reported outside an error scope, collected by the uncaptured-error handler.
#[derive(Default, Debug)]
struct ErrorSink {
    uncaptured: Mutex<Vec<String>>,
    lost: Mutex<Option<String>>,
}

/// A GPU device and queue plus what was learned about the adapter. Cheap to clone.
#[derive(Clone)]
pub struct Gpu {
    /// The wgpu instance the adapter was enumerated from.
    pub instance: wgpu::Instance,
    /// The adapter (physical device) the device was opened on.
    pub adapter: wgpu::Adapter,
    /// The logical device, with the adapter's limits and timestamp queries where supported.
    pub device: wgpu::Device,
    /// The device's command queue.
    pub queue: wgpu::Queue,
    /// The adapter's name, backend and device type, as reported by wgpu.
    pub info: wgpu::AdapterInfo,
    errors: Arc<ErrorSink>,
}

impl std::fmt::Debug for Gpu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Gpu").field("adapter", &self.info.name).field("backend", &self.info.backend).finish()
    }
}

/// The backends that may be used: `WGPU_BACKEND` when set, else Vulkan and GL.
pub fn requested_backends() -> wgpu::Backends {
    wgpu::Backends::from_env().unwrap_or(wgpu::Backends::VULKAN | wgpu::Backends::GL)
}

/// The order backends are tried in: the requested set as one tier when `WGPU_BACKEND` is set,
/// else the native APIs first and GL only when they offer no adapter (so a Vulkan machine never
/// pays for initialising EGL).
fn backend_tiers() -> Vec<wgpu::Backends> {
    if wgpu::Backends::from_env().is_some() {
        return vec![requested_backends()];
    }
    vec![wgpu::Backends::PRIMARY, wgpu::Backends::GL]
}

fn instance_descriptor(
    backends: wgpu::Backends,
    display: Option<Box<dyn wgpu::wgt::WgpuHasDisplayHandle>>,
) -> wgpu::InstanceDescriptor {
    let mut desc = match display {
        Some(display) => wgpu::InstanceDescriptor::new_with_display_handle(display),
        None => wgpu::InstanceDescriptor::new_without_display_handle(),
    }
    .with_env();
    desc.backends = backends;
    // Driver-side debug labels only on request: Mesa 22.3's lavapipe segfaults in
    // vkCmdBeginDebugUtilsLabelEXT (wgpu enables them by default in debug builds). wgpu's own
    // error messages keep every label either way.
    if std::env::var_os("WGPU_DEBUG").is_none() {
        desc.flags.remove(wgpu::InstanceFlags::DEBUG);
    }
    desc
}

/// The best adapter of `instance` for `backends` (able to present to `surface` when given):
/// real GPUs before software ones.
fn pick_adapter(
    instance: &wgpu::Instance,
    backends: wgpu::Backends,
    surface: Option<&wgpu::Surface<'_>>,
) -> Option<wgpu::Adapter> {
    let mut adapters = pollster::block_on(instance.enumerate_adapters(backends));
    adapters.retain(|a| surface.is_none_or(|s| a.is_surface_supported(s)));
    adapters.sort_by_key(|a| {
        let info = a.get_info();
        let backend_rank = if info.backend == wgpu::Backend::Gl { 1 } else { 0 };
        let type_rank = match info.device_type {
            wgpu::DeviceType::DiscreteGpu => 0,
            wgpu::DeviceType::IntegratedGpu => 1,
            wgpu::DeviceType::VirtualGpu | wgpu::DeviceType::Other => 2,
            wgpu::DeviceType::Cpu => 3,
        };
        (backend_rank, type_rank)
    });
    adapters.into_iter().next()
}

impl Gpu {
    /// A device with no window, for offscreen rendering and tests.
    pub fn headless() -> Result<Self> {
        for backends in backend_tiers() {
            let instance = wgpu::Instance::new(instance_descriptor(backends, None));
            if let Some(adapter) = pick_adapter(&instance, backends, None) {
                return Self::with_adapter(instance, adapter);
            }
        }
        Err(EngineError::NoAdapter { backends: backend_names(requested_backends()) })
    }

    /// A device able to present to `window`, plus the surface for it.
    ///
    /// `display` is the windowing system's connection (winit's `OwnedDisplayHandle`); the OpenGL
    /// backend needs it at instance creation.
    pub fn for_window<W, D>(window: W, display: D) -> Result<(Self, wgpu::Surface<'static>)>
    where
        W: wgpu::DisplayAndWindowHandle + Clone + 'static,
        D: wgpu::wgt::WgpuHasDisplayHandle + Clone,
    {
        let mut surface_error = None;
        for backends in backend_tiers() {
            let instance = wgpu::Instance::new(instance_descriptor(backends, Some(Box::new(display.clone()))));
            let surface = match instance.create_surface(window.clone()) {
                Ok(surface) => surface,
                Err(e) => {
                    surface_error = Some(e.to_string());
                    continue;
                }
            };
            if let Some(adapter) = pick_adapter(&instance, backends, Some(&surface)) {
                return Ok((Self::with_adapter(instance, adapter)?, surface));
            }
        }
        Err(match surface_error {
            Some(e) => EngineError::Surface(e),
            None => EngineError::NoAdapter { backends: backend_names(requested_backends()) },
        })
    }

    fn with_adapter(instance: wgpu::Instance, adapter: wgpu::Adapter) -> Result<Self> {
        let info = adapter.get_info();
        log::info!("adapter: {} ({:?}, {:?})", info.name, info.backend, info.device_type);

        // Ask for what the adapter has: the renderer checks limits itself where it matters. Its
        // textures and samplers a shader stage binds bound how many texture slots one material
        // samples (`render::bindings::material_slot_budget`; 10 at the downlevel 16, 6 transmissive).
        let limits = adapter.limits();
        let required_limits = wgpu::Limits {
            max_sampled_textures_per_shader_stage: limits.max_sampled_textures_per_shader_stage,
            max_samplers_per_shader_stage: limits.max_samplers_per_shader_stage,
            ..wgpu::Limits::downlevel_defaults().using_resolution(limits.clone())
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("engine::device"),
            // Timestamp queries where the adapter has them (GPU pass timings, off by default).
            required_features: adapter.features() & wgpu::Features::TIMESTAMP_QUERY,
            required_limits,
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|source| EngineError::RequestDevice { adapter: info.name.clone(), source })?;

        let errors = Arc::new(ErrorSink::default());
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |error: wgpu::Error| {
            log::error!("uncaptured wgpu error: {error}");
            if let Ok(mut list) = sink.uncaptured.lock() {
                list.push(error.to_string());
            }
        }));
        let sink = errors.clone();
        device.set_device_lost_callback(move |reason, message| {
            if reason != wgpu::DeviceLostReason::Destroyed {
                log::error!("device lost ({reason:?}): {message}");
            }
            let reason = match reason {
                wgpu::DeviceLostReason::Destroyed => "destroyed (Device::destroy)",
                _ => "reported by the driver",
            };
            if let Ok(mut lost) = sink.lost.lock() {
                *lost = Some(if message.is_empty() { reason.to_string() } else { format!("{reason}: {message}") });
            }
        });
        Ok(Self { instance, adapter, device, queue, info, errors })
    }

    /// A one-line description: adapter name and backend.
    pub fn describe(&self) -> String {
        format!("{} ({})", self.info.name, self.info.backend)
    }

    /// Runs `f` inside validation and out-of-memory error scopes and returns its value, or the first
    /// error wgpu reported while it ran (including errors no scope caught).
    pub fn scoped<T>(&self, context: &str, f: impl FnOnce() -> T) -> Result<T> {
        self.check_lost()?;
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let value = f();
        let validation = pollster::block_on(validation.pop());
        let oom = pollster::block_on(oom.pop());
        if let Some(error) = validation.or(oom) {
            return Err(self.error(context, error.to_string()));
        }
        self.take_uncaptured(context)?;
        self.check_lost()?;
        Ok(value)
    }

    /// Returns the first error reported outside any scope since the last call, if any.
    pub fn take_uncaptured(&self, context: &str) -> Result<()> {
        let mut list = self
            .errors
            .uncaptured
            .lock()
            .map_err(|_| EngineError::Gpu { context: context.to_string(), message: "error sink poisoned".into() })?;
        let first = list.drain(..).next();
        drop(list);
        match first {
            Some(message) => Err(self.error(context, message)),
            None => Ok(()),
        }
    }

    /// The error to return for a failure wgpu reported while doing `context`:
    /// [`EngineError::DeviceLost`] when the failure is the device's loss (wgpu reports a
    /// destroyed device's loss only once its queue is polled empty, so it is polled here first),
    /// else [`EngineError::Gpu`].
    pub fn error(&self, context: &str, message: String) -> EngineError {
        let _ = self.device.poll(wgpu::PollType::Poll);
        match self.check_lost() {
            Err(lost) => lost,
            Ok(()) => EngineError::Gpu { context: context.to_string(), message },
        }
    }

    /// `DeviceLost` once the device was reported lost.
    pub(crate) fn check_lost(&self) -> Result<()> {
        match self.errors.lost.lock().ok().and_then(|l| l.clone()) {
            Some(message) => Err(EngineError::DeviceLost(message)),
            None => Ok(()),
        }
    }

    /// Blocks until the GPU has finished all submitted work.
    pub fn wait_idle(&self) -> Result<()> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| self.error("waiting for the GPU", e.to_string()))
    }

    /// Largest 2D texture side the device accepts.
    pub fn max_texture_size(&self) -> u32 {
        self.device.limits().max_texture_dimension_2d
    }
}

fn backend_names(backends: wgpu::Backends) -> String {
    let names: Vec<&str> = [
        (wgpu::Backends::VULKAN, "vulkan"),
        (wgpu::Backends::GL, "gl"),
        (wgpu::Backends::METAL, "metal"),
        (wgpu::Backends::DX12, "dx12"),
        (wgpu::Backends::BROWSER_WEBGPU, "webgpu"),
    ]
    .into_iter()
    .filter(|(b, _)| backends.contains(*b))
    .map(|(_, n)| n)
    .collect();
    if names.is_empty() { "none".into() } else { names.join("+") }
}
