//! The engine's error type: every failure a user can cause or meet is one of these variants.

use std::path::PathBuf;

/// Errors returned by the engine's public API.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    /// No adapter was found for the requested backends.
    #[error(
        "no GPU adapter found for backend(s) {backends} (install mesa-vulkan-drivers for software Vulkan, or set WGPU_BACKEND=gl)"
    )]
    NoAdapter {
        /// The backends that were tried.
        backends: String,
    },
    /// The adapter refused to create a device.
    #[error("the GPU adapter '{adapter}' could not create a device: {source}")]
    RequestDevice {
        /// The adapter's name.
        adapter: String,
        /// Why the device was refused.
        #[source]
        source: wgpu::RequestDeviceError,
    },
    /// A window surface could not be created or configured.
    #[error("window surface: {0}")]
    Surface(String),
    /// wgpu reported a validation or out-of-memory error while doing `context`.
    #[error("GPU error while {context}: {message}")]
    Gpu {
        /// What the engine was doing.
        context: String,
        /// wgpu's description of the error.
        message: String,
    },
    /// The device was lost (driver reset, or destroyed).
    #[error("the GPU device was lost: {0}")]
    DeviceLost(String),
    /// A size the GPU cannot provide (zero, or over the device's limits).
    #[error("invalid render size {width}x{height} (must be 1..={max} in each dimension)")]
    InvalidSize {
        /// The width asked for, in pixels.
        width: u32,
        /// The height asked for, in pixels.
        height: u32,
        /// The largest size the device allows in each dimension.
        max: u32,
    },
    /// Render targets whose memory at this size would pass the renderer's budget
    /// ([`crate::render::targets::TARGET_BUDGET_BYTES`]).
    #[error(
        "render targets of {width}x{height} at MSAA {samples}x need {} MiB, over the {} MiB budget",
        bytes >> 20,
        budget >> 20
    )]
    TargetsTooLarge {
        /// The width asked for, in pixels.
        width: u32,
        /// The height asked for, in pixels.
        height: u32,
        /// MSAA samples per pixel.
        samples: u32,
        /// The bytes the targets would take.
        bytes: u64,
        /// The budget, in bytes.
        budget: u64,
    },
    /// A handle that does not (or no longer) name a resource.
    #[error("{0}")]
    InvalidHandle(String),
    /// Reading or writing a file failed. (The OS error is part of the message, not a separate
    /// source, so error chains print it once.)
    #[error("{}: {error}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        error: std::io::Error,
    },
    /// Encoding an output image failed.
    #[error("{}: {message}", path.display())]
    Encode {
        /// The file being written.
        path: PathBuf,
        /// The encoder's error.
        message: String,
    },
    /// A model file that cannot be loaded (names the file and the place in it).
    #[error(transparent)]
    Model(#[from] GltfError),
    /// An environment (panorama or cube faces) that cannot be loaded: names the file and the problem.
    #[error("{}: {message}", path.display())]
    Environment {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// Settings out of their valid range.
    #[error("invalid settings: {0}")]
    InvalidSettings(String),
    /// An output path whose extension names no supported format.
    #[error("{}: unsupported output format (use .png or .exr)", path.display())]
    UnsupportedFormat {
        /// The path whose extension names no supported format.
        path: PathBuf,
    },
}

/// A problem with a model file: the file, where in it (a glTF JSON path such as `accessors[3]`),
/// and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}: {location}: {message}", file.display())]
pub struct GltfError {
    /// The model file.
    pub file: PathBuf,
    /// Where in the file: a glTF JSON path such as `accessors[3]`, or `file` for the whole file.
    pub location: String,
    /// What is wrong.
    pub message: String,
}

impl GltfError {
    /// A problem with the file as a whole (location `file`).
    pub fn whole_file(file: &std::path::Path, message: impl Into<String>) -> Self {
        Self { file: file.to_path_buf(), location: "file".into(), message: message.into() }
    }
}

/// Shorthand for results with [`EngineError`].
pub type Result<T, E = EngineError> = std::result::Result<T, E>;
